"""Per-cycle compute of the guarded navigator's step, against the thesis navigator's step.

Records closed-loop runs first (`ugv sim lab`, `ugv sim ch6_scenario_1` and the lab robot in
`ugv sim thesis_lab_2` and `thesis_lab_3`, the thesis' switch navigator driving), turns their
sensor frames into poses with the controller's own estimator, and feeds the same (time, pose,
ranges) sequence to a fresh guarded navigator (the run's vehicle from its config: map update,
movers, stuck watch, steering, governor) and to the thesis navigator (both fuzzy controllers
and the switch). Open loop: the recorded vehicle drives as the thesis navigator steered it,
close past boxes, walls and movers (and pressed on a box corner in the small room), so the
governor has work to do; the cycles in which it stepped in (its search of the dynamic window)
are timed apart as well. Target: the guarded step's p99 ≤ 1 ms here, in CPU time of the
calling thread (``time.thread_time_ns``): on a shared machine the wall-clock tail measures the
other processes' scheduling, not this code; both are printed. Memory is bounded by
construction (a fixed-size grid, one filter per ranger); the grid's size is printed.

With ``--replays N`` each sequence is replayed N times, each time through a fresh guarded
navigator (the decisions must agree exactly), and each cycle counts with the least CPU time
of its N replays: on a machine whose other core runs long jobs a single replay's tail is
mostly their cache traffic, and the least of a few replays measures the code.

    .venv/bin/python bench/bench_guarded.py [--replays N]
"""

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from timing import percentile, summary

from pi_controller.config import Config
from pi_controller.control.policy import Ranges
from pi_controller.estimation.estimator import Pose, PoseEstimator
from pi_controller.guarded.geometry import geometry_from_config
from pi_controller.guarded.governor import Action
from pi_controller.guarded.navigator import GuardedNavigator
from pi_controller.logs.fieldlog import read_log
from pi_controller.navigation.fuzzy import load_rulebase
from pi_controller.navigation.navigator import Navigator, NavigatorParams
from protocol import SensorFrame, decode

TARGET_P99_US = 1000.0
SCENARIOS = ("lab", "ch6_scenario_1", "thesis_lab_2", "thesis_lab_3")


def recorded_inputs(scenario: str, out: Path) -> tuple[Config, list, list]:
    """Run `ugv sim SCENARIO`; its config, waypoints and (t, pose, ranges) per frame."""
    subprocess.run([sys.executable, "-m", "ugv", "sim", scenario, "--navigator", "switch",
                    "--json", "--out", str(out)], check=False, capture_output=True)
    log = read_log(next((out / "log").glob("ugv-*.jsonl")))
    header = log.header
    config = Config.from_dict(header["config"], "log header")
    estimator = PoseEstimator.from_config(config, Pose(*header["start"]))
    inputs, t_s, last_ms = [], 0.0, None
    for raw in log.raws:
        if raw.direction != "rx":
            continue
        frame = decode(raw.line)
        if not isinstance(frame, SensorFrame):
            continue
        if last_ms is not None:
            t_s += ((frame.t_ms - last_ms) % 2**32) / 1000.0
        last_ms = frame.t_ms
        pose = estimator.update(frame)
        mm = (frame.left_mm, frame.front_mm, frame.right_mm)
        inputs.append((t_s, pose, Ranges(*(None if r is None else r / 1000.0 for r in mm))))
    return config, [tuple(p) for p in header["waypoints"]], inputs


def sample_cpu_wall_us(call: Callable[[], object], repeats: int) -> tuple[list[float],
                                                                          list[float], list]:
    """Thread CPU time and wall time (µs) of each of ``repeats`` calls, and their results."""
    cpu, wall, results = [], [], []
    for _ in range(repeats):
        c0, w0 = time.thread_time_ns(), time.perf_counter_ns()
        results.append(call())
        cpu.append((time.thread_time_ns() - c0) / 1000.0)
        wall.append((time.perf_counter_ns() - w0) / 1000.0)
    return cpu, wall, results


def least_over_replays(config: Config, waypoints: list, inputs: list, replays: int
                       ) -> tuple[list[float], list[float], list, GuardedNavigator]:
    """Per-cycle CPU and wall time (µs), the least over ``replays`` replays of ``inputs``
    through fresh guarded navigators, the decisions and the last navigator."""
    cpu_best: list[float] = []
    wall_best: list[float] = []
    first: list | None = None
    for _ in range(replays):
        guarded = GuardedNavigator(geometry_from_config(config), waypoints)
        feed = iter(inputs)
        cpu, wall, decisions = sample_cpu_wall_us(
            lambda feed=feed, g=guarded: g.step(*next(feed)), len(inputs))
        records = [d.record() for d in decisions]
        if first is None:
            first, cpu_best, wall_best = records, cpu, wall
        else:
            if records != first:
                raise SystemExit("bench_guarded: a replay decided differently")
            cpu_best = [min(a, b) for a, b in zip(cpu_best, cpu, strict=True)]
            wall_best = [min(a, b) for a, b in zip(wall_best, wall, strict=True)]
    return cpu_best, wall_best, decisions, guarded


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replays", type=int, default=1,
                        help="replays per sequence; each cycle counts with its least time")
    args = parser.parse_args(argv)
    if args.replays < 1:
        parser.error("--replays must be at least 1")
    ours: list[float] = []
    ours_wall: list[float] = []
    thesis: list[float] = []
    thesis_wall: list[float] = []
    stepped_in: list[float] = []
    interventions = cycles = 0
    for scenario in SCENARIOS:
        with tempfile.TemporaryDirectory() as tmp:
            config, waypoints, inputs = recorded_inputs(scenario, Path(tmp))
        nav = config.navigator
        cpu, wall, decisions, guarded = least_over_replays(config, waypoints, inputs,
                                                           args.replays)
        reference = Navigator(load_rulebase(nav.rulebase), waypoints, NavigatorParams(
            kind=nav.kind, obstacle_threshold_m=nav.obstacle_threshold_m,
            goal_tolerance_m=nav.goal_tolerance_m, time_limit_s=nav.time_limit_s,
            speed_fraction=nav.speed_fraction,
            max_wheel_speed_radps=config.vehicle.max_wheel_speed_radps))
        ours += cpu
        ours_wall += wall
        stepped_in += [us for us, d in zip(cpu, decisions, strict=True)
                       if d.action is not Action.PASS]
        feed = iter(inputs)
        cpu, wall, _ = sample_cpu_wall_us(lambda feed=feed, r=reference: r.step(*next(feed)),
                                       len(inputs))
        thesis += cpu
        thesis_wall += wall
        interventions += guarded.guard.governor.interventions
        cycles += len(inputs)
        grid_bytes = guarded.guard.grid.evidence.nbytes
    p99 = percentile(ours, 99)
    p99_in = percentile(stepped_in, 99)
    print(f"cycles: {cycles} from `ugv sim` {', '.join(SCENARIOS)}; governor interventions "
          f"{interventions} ({100.0 * interventions / cycles:.1f} %); grid {grid_bytes} bytes; "
          f"least of {args.replays} replay(s) per cycle")
    print(f"guarded navigator step, CPU:            {summary(ours)}")
    print(f"  of which the governor stepped in, CPU: {summary(stepped_in)}")
    print(f"thesis navigator step, CPU (reference): {summary(thesis)}")
    print(f"guarded navigator step, wall:           {summary(ours_wall)}")
    print(f"thesis navigator step, wall:            {summary(thesis_wall)}")
    ratio = statistics.median(ours) / statistics.median(thesis)
    print(f"ratio guarded / thesis (CPU): median {ratio:.1f}, "
          f"p99 {p99 / percentile(thesis, 99):.1f}")
    verdict = "PASS" if max(p99, p99_in) <= TARGET_P99_US else "FAIL"
    print(f"target p99 <= {TARGET_P99_US:.0f} µs (CPU), all cycles and those the governor "
          f"stepped in: {verdict} ({p99:.1f} µs, {p99_in:.1f} µs)")
    print(json.dumps({"median_us": statistics.median(ours), "p99_us": p99,
                      "thesis_median_us": statistics.median(thesis),
                      "thesis_p99_us": percentile(thesis, 99),
                      "wall_p99_us": percentile(ours_wall, 99),
                      "stepped_in_cycles": len(stepped_in), "stepped_in_p99_us": p99_in}))
    return 0 if verdict == "PASS" else 1


if __name__ == "__main__":
    sys.exit(main())
