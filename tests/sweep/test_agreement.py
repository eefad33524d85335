"""Agreement: the in-process lock-step run and `ugv sim` over a pty (two processes) give the
same outcome and the same path for the same scenario and seed.

Over the pty at `--speed max` a command can meet the emulator a frame later than in lock-step,
which moves the path by millimetres; a run that ends within BOUNDARY_M of the goal's
tolerance (room 8 with `switch`: 1 mm outside it) can then end on either side. For such a run
the two end distances must agree within BOUNDARY_M instead."""

import dataclasses

import pytest

from hil_emulator.scenario import Scenario, load_scenario
from hil_emulator.trace import Trace, read_trace
from lab.sweep.cases import make_case, sweep_keys, write_case
from ugv.inprocess import run_inprocess
from ugv.outcome import controlled_frames
from ugv.sim import run_sim

SEEDS = 20
RUN_LIMIT_S = 8.0
"""Time limit of each run (s): long enough to cross most small rooms, short for a unit test."""
PATH_TOLERANCE = 0.02
"""Path lengths agree within this share."""
BOUNDARY_M = 0.02
"""An end this near the goal's tolerance (m) is on the boundary (module docstring)."""


def short_room(index: int, folder):
    """Room ``index`` of a seeded sweep with a short time limit, written and loaded back."""
    case = make_case(sweep_keys(["room"], SEEDS, 21)[index])
    case = dataclasses.replace(case, table={**case.table, "time_limit_s": RUN_LIMIT_S})
    return load_scenario(write_case(case, folder / f"{case.name}.toml"))


def end_margin_m(scenario: Scenario, trace: Trace) -> float:
    """How far (m) the vehicle ended outside the goal's tolerance (negative: inside) at the
    last frame the controller drove, the frame the summary's ``reached`` is read from."""
    end = controlled_frames(trace.of_type("frame"))[-1]
    return end["truth"]["goal"]["distance_m"] - scenario.goal_tolerance_m


@pytest.mark.parametrize("navigator", ["switch", "guarded"])
@pytest.mark.parametrize("index", range(SEEDS))
def test_in_process_and_pty_runs_agree(tmp_path, index: int, navigator: str) -> None:
    scenario = short_room(index, tmp_path)
    run = run_inprocess(scenario, navigator=navigator)
    mine = run.summary
    theirs = run_sim(scenario, tmp_path / "pty", navigator=navigator)
    assert mine["collided"] == theirs["collided"]
    margin = end_margin_m(scenario, run.trace)
    if abs(margin) < BOUNDARY_M:
        pty_margin = end_margin_m(scenario, read_trace(tmp_path / "pty" / "trace.jsonl"))
        assert pty_margin == pytest.approx(margin, abs=BOUNDARY_M)
    else:
        assert mine["reached"] == theirs["reached"]
    assert (mine["first_contact"] is None) == (theirs["first_contact"] is None)
    assert mine["path_length_m"] > 0.02  # it moved
    assert mine["path_length_m"] == pytest.approx(theirs["path_length_m"], rel=PATH_TOLERANCE)
    assert mine["cycles"] == pytest.approx(theirs["cycles"], abs=2)
    assert mine["bad_lines"] == theirs["bad_lines"] == 0
