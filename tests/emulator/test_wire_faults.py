"""Every injected fault, seen where the controller or the trace would see it."""

import time

import pytest
import serial
from wire_host import BOOT_S, Host, answer_with, wait_for_event

from hil_emulator.emulator import Emulator
from hil_emulator.faults import FaultPlan
from hil_emulator.wire import Wire, WireFaults
from protocol import Hello, Ping, Pong, SensorFrame, Status

WIRE_FAULTS = [("drop", 0.01, "bytes_dropped"), ("flip", 0.005, "bits_flipped"),
               ("garbage", 0.2, "garbage_bursts")]
NOT_BAD = {"ok", "empty", "crlf"}


@pytest.mark.parametrize(("fault", "rate", "counter"), WIRE_FAULTS)
def test_faults_towards_the_host_show_as_bad_lines(session, fault, rate, counter):
    run = session(f"{fault}-tx={rate}", until_s=2.0)
    assert run.summary["wire_tx"][counter] > 0
    assert run.decoder.bad_lines > 0
    assert run.summary["wire_rx"][counter] == 0


@pytest.mark.parametrize(("fault", "rate", "counter"), WIRE_FAULTS)
def test_faults_towards_the_firmware_are_counted_and_reported(session, fault, rate, counter):
    run = session(f"{fault}-rx={rate}", until_s=3.0)
    assert run.summary["wire_rx"][counter] > 0
    bad = sum(n for key, n in run.summary["firmware_rx"].items() if key not in NOT_BAD)
    assert bad > 0
    assert any(f.flags & Status.RX_ERROR for f in run.frames)
    reports = [e.value for e in run.events("RXERR")]
    assert 1 <= len(reports) <= 3                    # at most once a second
    assert reports == sorted(set(reports)) and reports[-1] <= bad
    assert run.decoder.bad_lines == 0


def round_trips_ms(session, *words: str) -> list[int]:
    """Ping round trips in firmware time: a ping sent at once on frames 1000, 1100, …"""
    schedule = {t: (Ping, t) for t in range(1000, 3000, 100)}
    run = session(*words, until_s=3.0, answer=answer_with(schedule), name="+".join(words))
    return [m.t_ms - m.token for _, m in run.received if isinstance(m, Pong)]


def test_latency_and_jitter_lengthen_the_round_trip(session):
    base = round_trips_ms(session)
    slow = round_trips_ms(session, "latency-tx=0.03", "latency-rx=0.02")
    jittery = round_trips_ms(session, "jitter=0.02")
    assert len(base) == len(slow) == len(jittery) == 20
    assert max(base) - min(base) <= 1                # only the wire's own time
    assert all(abs(s - b - 50) <= 1 for s, b in zip(slow, base, strict=True))
    assert all(b - 1 <= j <= b + 40 + 1 for j, b in zip(jittery, base, strict=True))
    assert max(jittery) - min(jittery) > 5


def test_sensor_faults_show_in_the_frames(session):
    run = session("ranger-noecho=front@1", "ranger-stuck=left@1-2", "compass@1-2",
                  "encoder-stuck=right@1", until_s=3.0)

    def seen(field, t0_ms, t1_ms):
        return [getattr(f, field) for f in run.frames if t0_ms <= f.t_ms < t1_ms]

    sweep_ms = 90  # each ranger is read once per 90 ms sweep
    assert None not in seen("front_mm", 0, 1000)
    assert set(seen("front_mm", 1000 + sweep_ms, 3000)) == {None}
    assert len(set(seen("left_mm", 0, 1000))) > 1              # noise: readings change
    assert len(set(seen("left_mm", 1000 + sweep_ms, 2000))) == 1
    assert len(set(seen("left_mm", 2000 + sweep_ms, 3000))) > 1
    assert set(seen("heading_decideg", 1000, 2000)) == {None}
    assert None not in seen("heading_decideg", 0, 1000) + seen("heading_decideg", 2000, 3000)
    faulted = {f.t_ms for f in run.frames if f.flags & Status.COMPASS_FAULT}
    assert faulted == set(range(1000, 2000, 20))
    right, left = seen("enc_right", 1000, 3000), seen("enc_left", 1000, 3000)
    assert len(set(right)) == 1 and right[0] != 0    # frozen where it stopped
    assert abs(left[-1] - left[0]) > 1000            # while the other wheel turns


def test_firmware_reset_says_hello_again_with_the_watchdog_flag(session):
    run = session("reset@1.5", until_s=3.0)
    first, second = run.hellos
    assert second.boot == first.boot + 1 and second.seq == 0
    assert [e.value for e in run.events("WDT")] == [1]
    split = [m for _, m in run.received].index(second)
    before = [m for _, m in run.received[:split] if isinstance(m, SensorFrame)]
    after = [m for _, m in run.received[split:] if isinstance(m, SensorFrame)]
    assert not any(f.flags & Status.WATCHDOG_RESET for f in before)
    assert after and all(f.flags & Status.WATCHDOG_RESET for f in after)
    assert after[0].seq == 2 and after[0].t_ms == round(BOOT_S * 1000)  # H, E,WDT, then S
    assert [e["fault"] for e in run.trace_events("fault_start")] == ["reset"]
    # the encoder totals restart at the boot: what the wheels turned since, not since power-on
    assert abs(before[-1].enc_left) > 1000
    assert abs(after[0].enc_left) < abs(before[-1].enc_left) / 4


def test_vanished_device_comes_back_and_boots_again(tmp_path, lab):
    link = tmp_path / "tty"
    with Emulator(lab, speed="max", link=str(link), boot_delay_s=BOOT_S,
                  faults=FaultPlan.parse(["vanish=1@1"])) as emu:
        host = Host(emu.path)
        before = host.until(lambda m: isinstance(m, Hello))[-1]
        frames = [m for _, m in host.messages() if isinstance(m, SensorFrame)]  # until it fails
        gone = time.monotonic()
        assert not link.exists()
        with pytest.raises(serial.SerialException):
            host.port.read(1)
        host.close()
        wait_for_event(emu, "fault_end")
        back_s = time.monotonic() - gone
        assert link.exists()
        host = Host(emu.path)
        after = host.until(lambda m: isinstance(m, Hello))[-1]
        host.close()
    assert 0.9 <= frames[-1].t_ms / 1000.0 < 1.0      # frames until the cable is pulled
    assert 0.9 <= back_s < 1.0 + 0.3                  # … and back after 1 s
    assert after.boot == before.boot + 1 and after.seq == 0


def test_wire_says_whether_a_chunk_crossed_readable() -> None:
    clean = Wire(115200)
    assert clean.send(b"$X,1*0000\n", 0.0) and clean.send(b"$X,2*0000\n", 0.0)
    lossy = Wire(115200, WireFaults(drop=1.0))
    assert not lossy.send(b"$X,1*0000\n", 0.0)
    flipping = Wire(115200, WireFaults(flip=0.5), seed=3)
    results = [flipping.send(b"$S,1,2,3*0000\n", 0.0) for _ in range(20)]
    assert not all(results)


def test_echo_stuck_high_reads_no_echo_and_sets_the_ranger_fault_flag(session):
    run = session("echo-stuck-high=left@1-2", until_s=3.0)
    during = [f for f in run.frames if 1090 <= f.t_ms < 2000]
    outside = [f for f in run.frames if f.t_ms < 1000 or f.t_ms >= 2100]
    assert during and all(f.left_mm is None and f.flags & Status.RANGER_FAULT for f in during)
    assert outside and not any(f.flags & Status.RANGER_FAULT for f in outside)
    assert all(f.left_mm is not None for f in outside if f.t_ms >= 2200 or f.t_ms < 1000)
