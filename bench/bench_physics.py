"""Benchmark of the emulator's plant: how much faster than real time the physics runs.

Runs ch6_scenario_1 (its walls and six moving obstacles, the vehicle started in a free cell)
under a fixed, repeating command pattern that keeps it driving without a collision (one
Sabertooth update per 20 ms frame, as the firmware's servo output would change), and times:

1. the vehicle + motors alone (``Vehicle.run``),
2. the plant without sensors ("physics alone": vehicle, motors, Sabertooth, obstacle motion,
   collision and clearance tracking),
3. the full plant: as 2 plus the ranger schedule and a sensor read every frame,
4. a reference: the same model integrated with ``scipy.integrate.solve_ivp`` (DOP853,
   rtol 1e-8) over the same commands, the way a straightforward simulator would do it.

Usage: ``.venv/bin/python bench/bench_physics.py [--seconds 120]``. Prints the simulated
seconds per wall-clock second (× real time) for each, and the speed-up of 2 over 4. Target:
physics alone ≥ 500× real time.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from collections.abc import Callable

from hil_emulator.plant import Plant
from hil_emulator.scenario import Pose, Scenario, load_scenario

FRAME_S = 0.02
TARGET = 500.0
# (S1 µs, S2 µs, seconds): forward fast, gentle turns both ways, a spin, a stop
PATTERN = [
    (1000, 1000, 0.6),
    (1500, 1500, 0.4),
    (1100, 1350, 1.5),
    (1500, 1500, 0.4),
    (2000, 2000, 0.6),
    (1500, 1500, 0.4),
    (1900, 1650, 1.5),
    (1500, 1500, 0.4),
]
"""(S1 µs, S2 µs, seconds): full speed ahead, curves, full speed back, idle: back and forth
around the start, so the whole run is driving (not pinned against a wall after a collision)."""

START = Pose(5.8, 5.3, 0.0)
"""A free cell of ch6_scenario_1 between the movers' bands, where the pattern stays clear."""


def bench_scenario() -> Scenario:
    """ch6_scenario_1 (its walls and six moving obstacles) with the vehicle at START."""
    return dataclasses.replace(load_scenario("ch6_scenario_1"), start=START)


def commands(seconds: float) -> list[tuple[int, int]]:
    """Pulse pair per frame for ``seconds`` of simulated time."""
    out: list[tuple[int, int]] = []
    while len(out) * FRAME_S < seconds:
        for s1, s2, dur in PATTERN:
            out.extend([(s1, s2)] * round(dur / FRAME_S))
    return out[: round(seconds / FRAME_S)]


def best_of(repeats: int, fn: Callable[[], object]) -> float:
    """Smallest wall time (s) of ``repeats`` calls."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def run_plant(seconds: float, sensors: bool) -> Plant:
    plant = Plant(bench_scenario(), sensors_enabled=sensors)
    for s1, s2 in commands(seconds):
        plant.set_pulses(s1, s2)
        plant.advance(FRAME_S)
        if sensors:
            plant.sensors()
    return plant


def run_vehicle(seconds: float) -> None:
    plant = Plant(bench_scenario(), sensors_enabled=False)
    veh, st = plant.vehicle, plant.sabertooth
    n = round(FRAME_S / veh.params.step_s)
    for k, (s1, s2) in enumerate(commands(seconds)):
        st.set_pulses(s1, s2, k * FRAME_S)
        veh.set_voltages(*st.side_voltages(k * FRAME_S))
        veh.run(n)


def run_reference(seconds: float) -> None:
    plant = Plant(bench_scenario(), sensors_enabled=False)
    veh, st = plant.vehicle, plant.sabertooth
    state = veh.state_vector()
    for k, (s1, s2) in enumerate(commands(seconds)):
        st.set_pulses(s1, s2, k * FRAME_S)
        el, er = st.side_voltages(k * FRAME_S)
        state = veh.reference_step(state, el, er, FRAME_S, rtol=1e-8, atol=1e-10)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=120.0, help="simulated seconds per run")
    ap.add_argument("--repeats", type=int, default=3, help="best of this many runs")
    args = ap.parse_args(argv)
    sim = args.seconds
    ref_sim = min(sim, 10.0)
    print(
        f"ch6_scenario_1, {sim:g} s simulated, {FRAME_S * 1000:g} ms command frames, "
        f"step {load_scenario('ch6_scenario_1').vehicle.step_s * 1000:g} ms, "
        f"best of {args.repeats}"
    )
    rows = [
        ("vehicle + motors only", sim, best_of(args.repeats, lambda: run_vehicle(sim))),
        (
            "physics alone (plant, no sensors)",
            sim,
            best_of(args.repeats, lambda: run_plant(sim, False)),
        ),
        ("plant with sensors", sim, best_of(args.repeats, lambda: run_plant(sim, True))),
        ("reference: solve_ivp DOP853", ref_sim, best_of(1, lambda: run_reference(ref_sim))),
    ]
    ratios = {}
    for name, simulated, wall in rows:
        ratios[name] = simulated / wall
        print(
            f"  {name:36s} {wall * 1000:9.1f} ms wall  {ratios[name]:9.0f}x real time  "
            f"{wall / simulated * 1e3:7.2f} µs CPU per simulated ms"
        )
    physics = ratios["physics alone (plant, no sensors)"]
    speedup = physics / ratios["reference: solve_ivp DOP853"]
    print(f"  physics alone vs reference integrator: {speedup:.0f}x faster")
    plant = run_plant(sim, True)
    print(
        f"  run check: collided={plant.collided} min_clearance={plant.min_clearance_m:.3f} m "
        f"t={plant.t_s:.2f} s"
    )
    ok = physics >= TARGET
    verdict = "meets" if ok else "MISSES"
    print(f"physics alone {physics:.0f}x real time: {verdict} the {TARGET:g}x target")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
