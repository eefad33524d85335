"""Benchmark of firmware in the loop: the real ELF under the simavr harness (fil), both boards.

Measured in one run, per board:

1. **harness alone**: ``fil`` fed constant world records as fast as it takes them (a writer
   thread keeps the channel full), no host on the pty: simulated seconds per wall second and
   per CPU second of the harness;
2. **in the loop**: ``FirmwareLoop`` (hil_emulator/firmware_loop.py) on ch6_scenario_1 at
   lock-step, the emulator's plant answering every step, no controller (the firmware holds its
   failsafe): simulated seconds per wall second, and per CPU second of the harness and of the
   world. The channel is pipelined, so harness and world run on a core each: the loop's
   *capacity* is simulated seconds over the larger of the two CPU times. On a shared machine
   the wall-clock figures say how busy it is; the CPU figures say what the loop needs;
3. **realtime**: the same for ``--realtime-seconds`` at realtime pacing: the wall time it took
   against the simulated time (≥ 1: the harness held the wall clock; a lag says the machine
   cannot keep real time and the firmware's timeouts run slow on the wall clock);
4. **cycles**: the worst main-loop pass and the longest interrupts-off stretch (the worst-case
   latency of the echo-timing pin-change interrupt), in simulated cycles, from the smoke
   harness' ``basic`` scenario (arduino_firmware/tools/simavr/smoke.c);
5. **ranger error** over 2 cm – 4 m: each distance held in the world records 150 ms, the left
   ranger's readings in the frames the firmware sends on the pty against it.

Usage: ``.venv/bin/python bench/bench_firmware_loop.py [--seconds 5] [--realtime-seconds 2]``
(builds with ``make -C arduino_firmware simavr`` first). Targets: the harness alone and the loop
≥ 1× real time on the wall clock, and the capacity ≥ 1× (so realtime pacing is honest on a
machine with two free cores; the wall-clock ratios fall with the machine's load, the capacity
does not), ranger error ≤ 2 mm. Exits 1 when one is missed.
"""

from __future__ import annotations

import argparse
import re
import resource
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import serial

from hil_emulator.firmware_loop import FIRMWARE_DIR, HARNESS, OUT, WORLD, FirmwareLoop
from hil_emulator.scenario import load_scenario
from protocol import SensorFrame, StreamDecoder, types_sent_by
from protocol.messages import Sender

BOARDS = ("uno", "mega")
SMOKE = HARNESS.parent / "smoke"
SCENARIO = "ch6_scenario_1"
RANGES_MM = (20, 30, 50, 100, 200, 300, 500, 750, 1000, 1500, 2000, 2500, 3000, 3500, 3990)
HOLD_STEPS = 200
"""Steps (ms) each distance of the ranger sweep is held."""
SETTLE_STEPS = 140
"""The first frames after a change may carry the previous echo: a sweep (up to 93 ms: pings
30-31 ms apart), the echo (up to 23.5 ms) and a frame (20 ms) pass before the new distance is
sure to be in a frame. Read the last 60 ms only."""
TARGET_REAL_TIME = 1.0
TARGET_RANGE_MM = 2
VALUE = re.compile(r"(\w+)=(\S+)")


def elf(board: str) -> Path:
    return FIRMWARE_DIR / "build" / board / f"ugv-fw-{board}.elf"


def cpu_s(who: int) -> float:
    """User + system CPU seconds so far of ``who`` (RUSAGE_SELF, or RUSAGE_CHILDREN: the
    children waited for)."""
    usage = resource.getrusage(who)
    return usage.ru_utime + usage.ru_stime


def start_harness(board: str, link: Path) -> tuple[socket.socket, subprocess.Popen]:
    """The harness on ``board``'s ELF with its pty at ``link``: our end of its world channel
    and the process."""
    ours, theirs = socket.socketpair()
    proc = subprocess.Popen([str(HARNESS), str(elf(board)), "--board", board, "--link",
                             str(link), "--world-fd", str(theirs.fileno())],
                            pass_fds=[theirs.fileno()], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    theirs.close()
    return ours, proc


def harness_alone(board: str, seconds: float, link: Path) -> tuple[float, float]:
    """(wall s, harness CPU s) of fil fed constant records for ``seconds`` simulated."""
    cpu0 = cpu_s(resource.RUSAGE_CHILDREN)
    steps = round(seconds * 1000)
    ours, proc = start_harness(board, link)

    def feed() -> None:
        for k in range(steps):
            ours.sendall(WORLD.pack(k, 1000, 1500, 0, 900, 1, 0, 0, int(k == steps - 1), 0))

    start = time.monotonic()
    threading.Thread(target=feed, daemon=True).start()
    need, got = steps * OUT.size, 0
    while got < need:
        chunk = ours.recv(65536)
        if not chunk:
            break
        got += len(chunk)
    wall = time.monotonic() - start
    proc.wait(timeout=30)
    ours.close()
    return wall, cpu_s(resource.RUSAGE_CHILDREN) - cpu0


def in_loop(board: str, seconds: float, speed: str,
            link: Path) -> tuple[float, float, float, float]:
    """(simulated s, wall s, harness CPU s, world CPU s) of FirmwareLoop on the scenario."""
    harness0, world0 = cpu_s(resource.RUSAGE_CHILDREN), cpu_s(resource.RUSAGE_SELF)
    loop = FirmwareLoop(load_scenario(SCENARIO), elf(board), board=board, speed=speed,
                        link=str(link), until_s=seconds)
    result = loop.run()
    return (result.sim_s, result.wall_s, cpu_s(resource.RUSAGE_CHILDREN) - harness0,
            cpu_s(resource.RUSAGE_SELF) - world0)


def smoke_values(board: str, scenario: str) -> dict[str, str]:
    """The ``value`` lines of one smoke-harness run."""
    with tempfile.TemporaryDirectory() as tmp:
        done = subprocess.run([str(SMOKE), str(elf(board)), "--board", board, "--scenario",
                               scenario, "--uart-log", str(Path(tmp) / "uart.log")],
                              capture_output=True, text=True, timeout=600, check=False)
    return {k: v for line in done.stdout.splitlines() if line.startswith("value ")
            for k, v in VALUE.findall(line)}


def ranger_sweep(board: str, link: Path) -> dict[int, int]:
    """Worst |reading − distance| (mm) of the left ranger per distance, through the channel."""
    steps = HOLD_STEPS * len(RANGES_MM) + 100
    ours, proc = start_harness(board, link)
    decoder = StreamDecoder(accept=types_sent_by(Sender.FIRMWARE))
    worst: dict[int, int] = {}
    port = None
    try:
        for k in range(steps):
            segment = min(k // HOLD_STEPS, len(RANGES_MM) - 1)
            mm = RANGES_MM[segment]
            ours.sendall(WORLD.pack(k, mm, 1500, 0, 900, 1, 0, 0, int(k == steps - 1), 0))
            _recv(ours, OUT.size)
            if port is None:
                port = serial.Serial(str(link), 115200, timeout=0)
                continue
            if k >= steps - 2:
                break  # the last record is out: the harness may have closed its pty
            for received in decoder.feed(port.read(4096)):
                frame = received.message
                if not isinstance(frame, SensorFrame) or k % HOLD_STEPS < SETTLE_STEPS:
                    continue
                error = 10_000 if frame.left_mm is None else abs(frame.left_mm - mm)
                worst[mm] = max(worst.get(mm, 0), error)  # 10 000: no echo where one was due
    finally:
        if port is not None:
            port.close()
        ours.close()
        proc.wait(timeout=30)
    return worst


def _recv(sock: socket.socket, n: int) -> bytes:
    data = b""
    while len(data) < n:
        chunk = sock.recv(n - len(data))
        if not chunk:
            raise RuntimeError("the harness hung up")
        data += chunk
    return data


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--realtime-seconds", type=float, default=2.0)
    args = parser.parse_args(argv)
    built = subprocess.run(["make", "-C", str(FIRMWARE_DIR), "simavr"], capture_output=True,
                           text=True, check=False)
    if built.returncode != 0:
        print(built.stdout[-2000:] + built.stderr[-2000:])
        return 1
    ok = True
    with tempfile.TemporaryDirectory() as tmp:
        link = Path(tmp) / "tty"
        for board in BOARDS:
            alone_wall, alone_cpu = harness_alone(board, args.seconds, link)
            sim_s, wall_s, harness_cpu, world_cpu = in_loop(board, args.seconds, "max", link)
            rt_sim, rt_wall, _, _ = in_loop(board, args.realtime_seconds, "realtime", link)
            alone, looped = args.seconds / alone_wall, sim_s / wall_s
            # With the channel pipelined, harness and world each use a core: the loop keeps
            # real time when each needs less than one CPU second per simulated second.
            capacity = sim_s / max(harness_cpu, world_cpu)
            share = world_cpu / harness_cpu
            basic = smoke_values(board, "basic")
            sweep = ranger_sweep(board, link)
            worst_mm = max(sweep.values()) if len(sweep) == len(RANGES_MM) else 10_000
            print(f"{board}: harness alone {alone:5.2f}x real time on the wall clock, "
                  f"{args.seconds / alone_cpu:5.2f} simulated s per CPU s")
            print(f"{board}: in the loop (lock-step, {SCENARIO}) {looped:5.2f}x real time on "
                  f"the wall clock; harness {sim_s / harness_cpu:5.2f}, world "
                  f"{sim_s / world_cpu:5.2f} simulated s per CPU s (world/harness CPU "
                  f"{share:4.0%}); capacity with a core each {capacity:5.2f}x real time")
            print(f"{board}: realtime pacing {rt_sim:.3f} s simulated in {rt_wall:.3f} s wall "
                  f"(wall/simulated {rt_wall / rt_sim:4.2f})")
            print(f"{board}: worst main-loop pass {basic.get('pass_max_cycles')} cycles "
                  f"({basic.get('pass_max_us')} µs); longest interrupts off (echo-timing "
                  f"latency) {basic.get('irq_off_max_cycles')} cycles "
                  f"({basic.get('irq_off_max_us')} µs)")
            print(f"{board}: ranger error 20-3990 mm through the channel: worst {worst_mm} mm; "
                  + ", ".join(f"{mm}:{sweep.get(mm, '-')}" for mm in RANGES_MM))
            met = (alone >= TARGET_REAL_TIME, looped >= TARGET_REAL_TIME,
                   capacity >= TARGET_REAL_TIME, worst_mm <= TARGET_RANGE_MM)
            print(f"{board}: targets  harness alone >= real time {'PASS' if met[0] else 'FAIL'}, "
                  f"in the loop >= real time {'PASS' if met[1] else 'FAIL'}, capacity >= real "
                  f"time {'PASS' if met[2] else 'FAIL'}, ranger error "
                  f"{'PASS' if met[3] else 'FAIL'}")
            ok = ok and all(met)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
