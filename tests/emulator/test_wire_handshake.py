"""Handshake over the pty: hello after the boot delay, on V, and again after a reopen."""

import time

from wire_host import BOOT_S, Host, wait_for_event

from hil_emulator.emulator import Emulator
from protocol import MESSAGE_SET_HASH, Hello, SensorFrame


def test_hello_arrives_after_the_boot_delay(tmp_path, lab):
    with Emulator(lab, speed="realtime", link=str(tmp_path / "tty"), boot_delay_s=0.3) as emu:
        opened = time.monotonic()
        host = Host(emu.path)
        got = host.until(lambda m: isinstance(m, Hello))
        delay = time.monotonic() - opened
        first = host.until(lambda m: isinstance(m, SensorFrame))[-1]
        host.close()
    hello = got[-1]
    assert got == [hello]                      # nothing before the hello
    assert (hello.firmware, hello.version) == ("ugv-fw", "1.0.0")
    assert (hello.protocol, hello.msgset) == (1, MESSAGE_SET_HASH) == (1, 0xEA40)
    assert (hello.seq, hello.boot) == (0, 1)
    assert 0.3 <= delay < 0.3 + 0.15
    assert (first.seq, first.t_ms) == (1, 300)  # the first frame right after the boot


def test_host_hello_is_answered_and_reopening_resets_the_board(tmp_path, lab):
    with Emulator(lab, speed="max", link=str(tmp_path / "tty"), boot_delay_s=BOOT_S) as emu:
        host = Host(emu.path)
        boot = host.until(lambda m: isinstance(m, Hello))[-1].boot
        host.until(lambda m: isinstance(m, SensorFrame) and m.seq >= 5)
        host.hello()
        answer = host.until(lambda m: isinstance(m, Hello))[-1]
        assert answer.boot == boot and answer.seq > 5      # same boot, sequence goes on
        host.close()
        wait_for_event(emu, "host_close")  # a reopen faster than the loop's poll is not seen
        host = Host(emu.path)
        hello = host.until(lambda m: isinstance(m, Hello))[-1]  # a frame may be in flight
        frame = host.until(lambda m: True)[-1]
        host.close()
    assert isinstance(frame, SensorFrame)
    assert (hello.seq, hello.boot) == (0, boot + 1)
    assert (frame.seq, frame.t_ms) == (1, round(BOOT_S * 1000))
