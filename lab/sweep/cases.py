"""Sweep cases: (family, seed, index) → a checked, solvable scenario, and its TOML file.

Each case draws from its own generator, seeded with ``numpy.random.SeedSequence((family id,
seed, index))``: a case is the same whichever worker makes it and whatever else is drawn. A
draw is accepted when the real scenario loader takes it (``hil_emulator.scenario``: every key
in range, obstacles inside the bounds, the start footprint clear) and the grid search of
:mod:`lab.sweep.planner` finds a way from start to goal; otherwise the same generator draws
again, up to ``MAX_ATTEMPTS`` times. The case records how many draws it took and the length of
the shortest way, the reference for the path-length ratio in the report.

The scenario's own ``seed`` (random walks, sensor noise) comes from the same seed sequence.
Its time limit is ``TIME_BASE_S`` + ``TIME_PER_PATH`` × the shortest way's length over the
cruise speed, at least ``TIME_MIN_S``: three times what driving the shortest way at cruise
speed takes, plus time to turn and wait.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hil_emulator.motor import MotorParams
from hil_emulator.sabertooth import SabertoothParams
from hil_emulator.scenario import Scenario, ScenarioError, load_scenario, parse_scenario
from hil_emulator.vehicle import VehicleParams
from lab.sweep.families import FAMILIES, LayoutError
from lab.sweep.planner import Plan, plan, spare_m
from lab.sweep.toml_writer import dumps
from pi_controller.config import NavigatorConfig
from pi_controller.errors import UGVError

MAX_ATTEMPTS = 200
"""Draws tried for one case before it is reported as impossible."""

TIME_BASE_S = 20.0
TIME_PER_PATH = 3.0
TIME_MIN_S = 30.0


class CaseError(UGVError, ValueError):
    """A case cannot be made: an unknown family, or no solvable draw in ``MAX_ATTEMPTS``."""


@dataclass(frozen=True)
class CaseKey:
    """What names a generated case: family, sweep seed and index within the sweep."""

    family: str
    seed: int
    index: int


@dataclass(frozen=True)
class Case:
    """One scenario of a sweep, ready to run.

    ``table`` is the scenario as a TOML-able table; ``attempts`` the draws it took (1 = the
    first was solvable) and ``redraws`` why the others were dropped (``placement``: an
    obstacle found no place, ``loader``: the scenario loader refused it, ``blocked``: no way
    for the footprint); ``shortest_path_m`` the planner's shortest way (m), ``plan`` its
    vertices (m, world) and ``spare_m`` the room the layout leaves the body on each side
    where it is tightest (m, :func:`~lab.sweep.planner.spare_m`).
    """

    family: str
    seed: int
    index: int
    name: str
    table: dict
    attempts: int
    shortest_path_m: float
    plan: tuple[tuple[float, float], ...]
    spare_m: float
    redraws: tuple[tuple[str, int], ...] = ()

    def scenario(self, profile: str | None = None) -> Scenario:
        """The scenario, through the real loader; ``profile`` (ideal, field) replaces the
        table's realism profile."""
        return parse_scenario(self.table, f"{self.name}.toml", profile)


def cruise_speed_m_s() -> float:
    """The vehicle's cruise speed (m/s): the navigator's share of the top wheel speed at the
    battery voltage (defaults of the emulator and of the controller config), times the wheel
    radius."""
    top_radps = MotorParams().steady_state(SabertoothParams().battery_v)[0]
    return NavigatorConfig().speed_fraction * top_radps * VehicleParams().wheel_radius_m


def time_limit_s(shortest_path_m: float) -> float:
    """The run's time limit (s) for a shortest way of this length (m); see the module doc."""
    limit = TIME_BASE_S + TIME_PER_PATH * shortest_path_m / cruise_speed_m_s()
    return float(max(TIME_MIN_S, math.ceil(limit)))


def case_seed_sequence(key: CaseKey) -> np.random.SeedSequence:
    """The seed sequence of a case: (family id, seed, index)."""
    if key.family not in FAMILIES:
        raise CaseError(f"unknown layout family {key.family!r} (known: {', '.join(FAMILIES)})")
    if key.seed < 0 or key.index < 0:
        raise CaseError(f"seed and index must be >= 0, got {key.seed}, {key.index}")
    return np.random.SeedSequence((FAMILIES[key.family][0], key.seed, key.index))


def make_case(key: CaseKey) -> Case:
    """Draw the case ``key`` (see the module docstring)."""
    sequence = case_seed_sequence(key)
    layout_seq, scenario_seq = sequence.spawn(2)
    rng = np.random.default_rng(layout_seq)
    scenario_seed = int(scenario_seq.generate_state(1, np.uint64)[0] % (2**63))
    draw = FAMILIES[key.family][1]
    name = f"{key.family}-s{key.seed}-i{key.index}"
    cruise = cruise_speed_m_s()
    redraws = {"placement": 0, "loader": 0, "blocked": 0}
    for attempt in range(1, MAX_ATTEMPTS + 1):
        try:
            layout = draw(rng, cruise)
        except LayoutError:
            redraws["placement"] += 1
            continue
        table = {"name": name,
                 "description": f"sweep case: family {key.family}, seed {key.seed}, "
                                f"index {key.index}",
                 "seed": scenario_seed, "time_limit_s": TIME_MIN_S, **layout}
        try:
            scenario = parse_scenario(table, f"{name}.toml")
        except ScenarioError:
            redraws["loader"] += 1
            continue
        way = plan(scenario)
        if way is None:
            redraws["blocked"] += 1
            continue
        table["time_limit_s"] = time_limit_s(way.length_m)
        return Case(key.family, key.seed, key.index, name, table, attempt, way.length_m,
                    way.waypoints, spare_m(scenario), tuple(redraws.items()))
    raise CaseError(f"{name}: no solvable layout in {MAX_ATTEMPTS} draws ({redraws})")


def sweep_keys(families: list[str], count: int, seed: int) -> list[CaseKey]:
    """``count`` cases of each family, indices 0 … count − 1, family after family."""
    return [CaseKey(family, seed, index) for family in families for index in range(count)]


def case_from_file(path: Path, index: int) -> Case:
    """A case from a scenario file: family is the file's folder name, seed its own seed."""
    try:
        scenario = load_scenario(path)
    except ScenarioError as error:
        raise CaseError(str(error)) from None
    way: Plan | None = plan(scenario)
    if way is None:
        raise CaseError(f"{path}: no way from start to goal for the footprint")
    table = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    # the defaults the loader filled in, written out so the row and the copy carry them
    table.update(name=scenario.name, seed=scenario.seed, time_limit_s=scenario.time_limit_s)
    return Case(Path(path).resolve().parent.name, scenario.seed, index, scenario.name, table, 1,
                way.length_m, way.waypoints, spare_m(scenario))


def write_case(case: Case, path: Path) -> Path:
    """Write the case's scenario to ``path`` (TOML) so ``ugv sim PATH`` reproduces it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    header = (f"# sweep case {case.name}: family {case.family}, seed {case.seed}, index "
              f"{case.index}; shortest way {case.shortest_path_m:.2f} m, "
              f"draw {case.attempts}\n")
    path.write_text(header + dumps(case.table), encoding="utf-8")
    return path

