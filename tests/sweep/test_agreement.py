"""Agreement: the in-process lock-step run and `ugv sim` over a pty (two processes) give the
same outcome and the same path for the same scenario and seed."""

import dataclasses

import pytest

from hil_emulator.scenario import load_scenario
from lab.sweep.cases import make_case, sweep_keys, write_case
from ugv.inprocess import run_inprocess
from ugv.sim import run_sim

SEEDS = 20
RUN_LIMIT_S = 8.0
"""Time limit of each run (s): long enough to cross most small rooms, short for a unit test."""
PATH_TOLERANCE = 0.02
"""Path lengths agree within this share."""


def short_room(index: int, folder):
    """Room ``index`` of a seeded sweep with a short time limit, written and loaded back."""
    case = make_case(sweep_keys(["room"], SEEDS, 21)[index])
    case = dataclasses.replace(case, table={**case.table, "time_limit_s": RUN_LIMIT_S})
    return load_scenario(write_case(case, folder / f"{case.name}.toml"))


@pytest.mark.parametrize("navigator", ["switch", "guarded"])
@pytest.mark.parametrize("index", range(SEEDS))
def test_in_process_and_pty_runs_agree(tmp_path, index: int, navigator: str) -> None:
    scenario = short_room(index, tmp_path)
    mine = run_inprocess(scenario, navigator=navigator).summary
    theirs = run_sim(scenario, tmp_path / "pty", navigator=navigator)
    assert (mine["reached"], mine["collided"]) == (theirs["reached"], theirs["collided"])
    assert (mine["first_contact"] is None) == (theirs["first_contact"] is None)
    assert mine["path_length_m"] > 0.02  # it moved
    assert mine["path_length_m"] == pytest.approx(theirs["path_length_m"], rel=PATH_TOLERANCE)
    assert mine["cycles"] == pytest.approx(theirs["cycles"], abs=2)
    assert mine["bad_lines"] == theirs["bad_lines"] == 0
