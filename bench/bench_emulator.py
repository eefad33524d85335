"""Benchmark of the whole emulator on its pty: how much faster than real time ``--speed max`` runs.

The emulator runs ch6_scenario_1 in this process; a trivial controller runs in a separate
process on the other end of the pseudo-terminal (opened with pyserial, as the controller opens
/dev/ttyACM0) and answers every sensor frame at once with the same M. Timed:

1. ``--speed max`` (lock-step) for ``--seconds`` of simulated time,
2. the reference, measured in the same run: ``--speed realtime`` for ``--realtime-seconds``,
3. the limit, measured in the same run: what one frame costs apart from the pacing loop —
   the rig's own work (plant, sensors, firmware model, wires, codec; the same seconds without
   any I/O), a pty round trip (a frame line written to the responder, its M read back) and a
   controller cycle (`ControlCore` on the frames of an in-process lab run, decode to encode).
   ``--speed max`` cannot beat 20 ms over rig + round trip with this responder, nor over rig +
   round trip + controller cycle with the real controller (`ugv sim`).

Usage: ``.venv/bin/python bench/bench_emulator.py [--seconds 60] [--realtime-seconds 2]``.
Prints simulated seconds per wall second (× real time) of each, their ratio, the limits, and
the share of frames answered. Target: ``--speed max`` ≥ 80× real time.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from hil_emulator.emulator import Emulator
from hil_emulator.firmware import FRAME_PERIOD_S
from hil_emulator.pty_port import PtyPort
from hil_emulator.rig import Rig
from hil_emulator.scenario import Scenario, load_scenario
from pi_controller.config import Config
from pi_controller.control.core import ControlCore
from pi_controller.estimation.estimator import Pose
from protocol import Motor, SensorFrame, StreamDecoder, decode, encode, types_sent_by
from protocol.messages import Sender
from ugv.inprocess import run_inprocess

SCENARIO = "ch6_scenario_1"
TARGET = 80.0
ROUND_TRIPS = 300
BOOT_DELAY_S = 0.1
"""The bootloader's wait after the port opens passes on the wall clock even at max speed (so the
controller's handshake timeouts mean what they say): a fixed start-up cost, kept short here
so the figure is the emulator's throughput."""

COMMAND_US = (1450, 1450)
"""The responder's fixed command, µs on S1 and S2: slow ahead, clear of everything for the run."""


def respond(path: str) -> int:
    """The trivial controller: answer each sensor frame at once with the same M, until EOF."""
    import serial

    from protocol import Motor, SensorFrame, StreamDecoder, encode, types_sent_by
    from protocol.messages import SEQ_MODULO, Sender

    port = serial.Serial(path, 115200, timeout=0.5)
    decoder = StreamDecoder(accept=types_sent_by(Sender.FIRMWARE))
    seq = 0
    try:
        while True:
            data = port.read(port.in_waiting or 1)
            answers = b""
            for received in decoder.feed(data):
                if isinstance(received.message, SensorFrame):
                    answers += encode(Motor(seq, received.message.seq, *COMMAND_US))
                    seq = (seq + 1) % SEQ_MODULO
            if answers:
                port.write(answers)
    except (serial.SerialException, OSError):  # the emulator ended and closed its pty
        return 0


def timed_run(speed: str, seconds: float, link: Path) -> tuple[float, dict]:
    """Run the emulator for ``seconds`` simulated with the responder; (× real time, summary)."""
    emulator = Emulator(load_scenario(SCENARIO), speed=speed, link=str(link), until_s=seconds,
                        boot_delay_s=BOOT_DELAY_S)
    responder = subprocess.Popen([sys.executable, __file__, "--respond", emulator.path])
    try:
        while not emulator.port.host_connected():  # the responder has the port open
            if responder.poll() is not None:
                raise RuntimeError("the responder process ended before opening the port")
            time.sleep(0.01)
        start = time.perf_counter()
        summary = emulator.run()
        wall_s = time.perf_counter() - start
    finally:
        responder.wait(timeout=10)
    return summary["t"] / wall_s, summary


def rig_us_per_frame(seconds: float) -> float:
    """Wall µs per frame of the rig alone (no I/O), answered at once by the same M."""
    rig = Rig(load_scenario(SCENARIO), boot_delay_s=BOOT_DELAY_S)
    rig.host_open(0.0)
    decoder = StreamDecoder(accept=types_sent_by(Sender.FIRMWARE))
    frames = 0
    start = time.perf_counter()
    while rig.t_s < seconds:
        rig.advance_to(rig.next_event_s())
        for received in decoder.feed(b"".join(r.data for r in rig.release_all())):
            if isinstance(received.message, SensorFrame):
                answer = encode(Motor(frames, received.message.seq, *COMMAND_US))
                rig.deliver(answer, max(rig.t_s, rig.tx.idle_at_s))
                frames += 1
    return (time.perf_counter() - start) * 1e6 / frames


def round_trip_us(link: Path) -> float:
    """Mean wall µs from a frame line written on the pty to the responder's M read back (the
    mean, as throughput pays every slow one)."""
    rig = Rig(load_scenario(SCENARIO), boot_delay_s=0.0)
    rig.host_open(0.0)
    rig.advance_to(0.1)
    line = next(r.data for r in rig.release_all() if r.data.startswith(b"$S"))
    port = PtyPort(str(link))
    responder = subprocess.Popen([sys.executable, __file__, "--respond", str(link)])
    samples = []
    try:
        while not port.host_connected():
            time.sleep(0.01)
        time.sleep(0.2)  # the responder has set its end raw
        for _ in range(ROUND_TRIPS):
            start = time.perf_counter()
            port.write(line)
            answer = b""
            while not answer.endswith(b"\n"):
                port.wait_readable(1.0)
                answer += port.read()
            samples.append((time.perf_counter() - start) * 1e6)
    finally:
        port.close()
        responder.wait(timeout=10)
    return statistics.fmean(samples)


def controller_cycle_us(scenario: str | Scenario = "lab", navigator: str = "guarded") -> float:
    """Mean wall µs of a controller cycle (decode, ControlCore with ``navigator``, encode) on
    the frames of an in-process run of ``scenario`` (a name or a loaded one)."""
    if isinstance(scenario, str):
        scenario = load_scenario(scenario)
    run = run_inprocess(scenario, navigator=navigator)
    lines = [raw.line for raw in run.log.raws if raw.direction == "rx" and raw.line[1:2] == b"S"]
    header = run.log.header
    core = ControlCore.from_config(Config.from_dict(header["config"], "log header"),
                                   [tuple(p) for p in header["waypoints"]],
                                   Pose(*header["start"]))
    samples = []
    for line in lines:
        start = time.perf_counter()
        encode(core.on_frame(decode(line)).command(0))
        samples.append((time.perf_counter() - start) * 1e6)
    return statistics.fmean(samples)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0,
                        help="simulated seconds of the max-speed run (default 60)")
    parser.add_argument("--realtime-seconds", type=float, default=2.0,
                        help="seconds of the realtime reference run (default 2)")
    parser.add_argument("--respond", metavar="PATH", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.respond:
        return respond(args.respond)
    with tempfile.TemporaryDirectory() as tmp:
        reference, _ = timed_run("realtime", args.realtime_seconds, Path(tmp) / "rt")
        fast, summary = timed_run("max", args.seconds, Path(tmp) / "max")
        rtt_us = round_trip_us(Path(tmp) / "rtt")
    rig_us = rig_us_per_frame(args.seconds)
    cycle_us = controller_cycle_us()
    limit = FRAME_PERIOD_S * 1e6 / (rig_us + rtt_us)
    limit_controller = FRAME_PERIOD_S * 1e6 / (rig_us + rtt_us + cycle_us)
    fw = summary["firmware"]
    print(f"{SCENARIO}, responder in a separate process on the pty")
    print(f"  realtime reference : {reference:8.2f}x real time ({args.realtime_seconds:g} s)")
    print(f"  --speed max        : {fast:8.2f}x real time ({summary['t']:.1f} s simulated, "
          f"{fw['frames']} frames, {fw['commands']} commands)")
    print(f"  ratio max/realtime : {fast / reference:8.2f}")
    print(f"  limit              : {limit:8.2f}x real time (rig {rig_us:.0f} µs + pty round trip "
          f"{rtt_us:.0f} µs per frame); {limit_controller:.2f}x with a controller cycle "
          f"({cycle_us:.0f} µs); --speed max reaches {fast / limit:.0%} of it")
    verdict = "meets" if fast >= TARGET else "MISSES"
    print(f"  {verdict} the target of {TARGET:g}x real time")
    return 0 if fast >= TARGET else 1


if __name__ == "__main__":
    sys.exit(main())
