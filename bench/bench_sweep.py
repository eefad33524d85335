"""Benchmark of an in-process sweep: how many times faster than real time one core simulates.

Each run is a whole case in one process (ugv/inprocess.py): plant, sensors, the firmware's wire
behaviour, the protocol codec both ways and the controller (estimator, navigator, pulse
mapping, link session, field log in memory), lock-step in simulated time. Timed in one run,
for the thesis' navigator ``switch`` (the one the target is judged on) and for our default
``guarded`` beside it:

1. the in-process sweep of ``--count`` seeded cases (room and open families, time limit cut to
   ``--limit`` s) on 1 worker, then the same on 2 workers (a local process pool);
2. the ceiling the controller alone imposes: its mean cycle (decode, ``ControlCore``, encode;
   bench_emulator.py's measure) on the frames of the first case; however cheap the emulated
   vehicle, the sweep cannot pass one frame period over that cycle;
3. the reference, once: `ugv sim --speed max` over the pty (emulator and controller as two
   processes, its default navigator) on the first of those cases.

Usage: ``.venv/bin/python bench/bench_sweep.py [--count 6] [--limit 15]``. Prints simulated
seconds per wall second (× real time) of each, their ratio to the pty, the 2-worker speed-up
and, for 1 worker, per CPU second: the figure per core on a machine other work shares.
Target: ≥ 300× real time per core in-process with ``switch``.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
import time
from pathlib import Path

from bench_emulator import controller_cycle_us

from hil_emulator.firmware import FRAME_PERIOD_S
from hil_emulator.scenario import load_scenario
from hil_emulator.trace import read_trace
from lab.sweep.cases import Case, make_case, sweep_keys, write_case
from lab.sweep.executors import run_cases
from ugv.inprocess import run_inprocess
from ugv.sim import run_sim

TARGET = 300.0
TARGET_NAVIGATOR = "switch"
NAVIGATORS = (TARGET_NAVIGATOR, "guarded")
FAMILIES = ["room", "open"]
SEED = 1


def simulated_s(item: tuple[Case, str]) -> float:
    """Run the case with the navigator of ``item`` in-process; the simulated seconds it took."""
    case, navigator = item
    return run_inprocess(case.scenario(), navigator=navigator).trace.of_type("summary")[-1]["t"]


def cases(count: int, limit_s: float) -> list[Case]:
    """The benchmark's cases, their time limits cut to ``limit_s``."""
    out = []
    for key in sweep_keys(FAMILIES, (count + 1) // 2, SEED)[:count]:
        case = make_case(key)
        out.append(dataclasses.replace(case, table={**case.table, "time_limit_s": limit_s}))
    return out


def sweep_rate(items: list[Case], navigator: str, workers: int) -> tuple[float, float, float]:
    """(simulated s per wall s, simulated s per CPU s of this process, simulated s) of the
    cases with ``navigator`` on ``workers`` workers (the CPU figure means something for 1
    worker only: the runs are in this process; on a machine other work shares, it is the
    figure per core)."""
    start, cpu = time.perf_counter(), time.process_time()
    sim_s = sum(run_cases([(case, navigator) for case in items], simulated_s, workers=workers,
                          progress=False))
    return (sim_s / (time.perf_counter() - start), sim_s / (time.process_time() - cpu),
            sim_s)


def pty_rate(case: Case) -> float:
    """Simulated s per wall s of `ugv sim --speed max` over the pty on ``case`` (process
    start-up included, as a sweep over the pty would pay it)."""
    with tempfile.TemporaryDirectory() as tmp:
        scenario = load_scenario(write_case(case, Path(tmp) / f"{case.name}.toml"))
        start = time.perf_counter()
        run_sim(scenario, Path(tmp) / "run")
        wall_s = time.perf_counter() - start
        sim_s = read_trace(Path(tmp) / "run" / "trace.jsonl").of_type("summary")[-1]["t"]
    return sim_s / wall_s


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=6, help="cases (default 6)")
    parser.add_argument("--limit", type=float, default=15.0,
                        help="time limit of each case, simulated s (default 15)")
    args = parser.parse_args(argv)
    items = cases(args.count, args.limit)
    reference = pty_rate(items[0])
    print(f"{len(items)} cases ({', '.join(FAMILIES)}, seed {SEED})")
    print(f"  pty reference (ugv sim --speed max, {items[0].name}): {reference:8.1f}x real time")
    per_core = {}
    for navigator in NAVIGATORS:
        one, one_cpu, sim_s = sweep_rate(items, navigator, 1)
        two, _, _ = sweep_rate(items, navigator, 2)
        cycle_us = controller_cycle_us(items[0].scenario(), navigator)
        per_core[navigator] = one_cpu
        print(f"  {navigator}, {sim_s:.0f} s simulated:")
        print(f"    in-process, 1 worker  : {one:8.1f}x real time ({one_cpu:.1f} sim-s per "
              f"CPU-s of the core it ran on)")
        print(f"    in-process, 2 workers : {two:8.1f}x real time (speed-up {two / one:.2f})")
        print(f"    ratio in-process/pty  : {one / reference:8.2f}")
        print(f"    ceiling               : {FRAME_PERIOD_S * 1e6 / cycle_us:8.1f}x real time "
              f"(controller cycle alone, {cycle_us:.0f} µs per frame); per core the sweep "
              f"spends {FRAME_PERIOD_S * 1e6 / one_cpu:.0f} µs per frame")
    met = per_core[TARGET_NAVIGATOR] >= TARGET
    print(f"  {'meets' if met else 'MISSES'} the target of {TARGET:g}x real time per core "
          f"({TARGET_NAVIGATOR}: {per_core[TARGET_NAVIGATOR]:.1f}x)")
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
