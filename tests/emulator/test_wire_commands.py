"""C commands and pings over the pty, and the baud rate the firmware is built for."""

import time

from wire_host import BOOT_S, Host, answer_with

from hil_emulator.emulator import Emulator
from protocol import Command, Event, Ping, Pong, Status, StreamDecoder

IDLE_US = (1500, 1500)
"""The vehicle stands still, so its ranges stay put."""

SCHEDULE = {
    400: (Command, "CAL", 1),
    500: (Command, "CAL", 2),
    600: (Command, "CAL", 3),
    700: (Command, "CAL", 4),
    800: (Command, "MAXRANGE", 1000),
    900: (Command, "MEDIAN", 1),
    1000: (Command, "GAIN", 7),
    1100: (Command, "MAXRANGE", 50),
    1200: (Ping, 4242),
}


def test_commands_are_carried_out_and_answered(session):
    run = session(until_s=1.5, answer=answer_with(SCHEDULE, pulses_us=IDLE_US))
    events = [(m.code, m.value) for _, m in run.received if isinstance(m, Event)]
    assert [e for e in events if e[0] != "FAILSAFE"] == [
        ("CAL", 1), ("CAL", 2), ("CAL", 3), ("CAL", 4), ("SET", 1000), ("SET", 1),
        ("BADKEY", 7), ("BADVAL", 50)]
    calibrating = {f.t_ms for f in run.frames if f.flags & Status.CALIBRATING}
    assert calibrating == set(range(420, 720, 20))   # from the frame after CAL 1 to CAL 4
    before = [f.left_mm for f in run.frames if f.t_ms <= 800]
    after = [f.left_mm for f in run.frames if f.t_ms >= 900]
    assert all(mm is not None and mm > 1000 for mm in before)  # the lab's left wall ≈ 3.3 m
    assert set(after) == {None}                      # beyond MAXRANGE 1000: no echo
    (pong,) = [m for _, m in run.received if isinstance(m, Pong)]
    assert pong.token == 4242 and 1200 < pong.t_ms < 1220


def test_a_host_at_the_wrong_baud_rate_gets_no_valid_frame(tmp_path, lab):
    trace = tmp_path / "trace.jsonl"
    with Emulator(lab, speed="max", link=str(tmp_path / "tty"), boot_delay_s=BOOT_S,
                  trace_path=str(trace)) as emu:
        host = Host(emu.path, baud=9600)
        deadline = time.monotonic() + 1.0
        data = b""
        while time.monotonic() < deadline:
            data += host.port.read(4096)
        host.close()
        mismatch = [e for e in emu.events if e["event"] == "baud_mismatch"]
    assert len(data) > 1000                       # ≥ 1 s of frames and the hello arrived …
    assert not any(r.message for r in StreamDecoder().feed(data))  # … none of them valid
    assert mismatch[0]["host_baud"] == 9600 and mismatch[0]["baud"] == 115200
