"""Sweeps with the side ranger pair: the option reaches the run (the case's vehicle carries the
pair, the row says so), the report's command reproduces it, resuming tells the two apart (with
the firmware in the loop: tests/sweep/test_firmware_sweep.py)."""

import dataclasses
from pathlib import Path

from lab.sweep.cases import CaseKey, case_from_file, make_case
from lab.sweep.cli import row_key, run_key
from lab.sweep.options import RunOptions
from lab.sweep.report import markdown
from lab.sweep.rows import ROW_FIELDS
from lab.sweep.runner import run_case

CORRIDOR = Path(__file__).parents[1] / "hil" / "scenarios" / "straight_corridor.toml"


def test_a_side_ranger_run_maps_with_the_pair_and_its_row_says_so() -> None:
    case = case_from_file(CORRIDOR, 0)
    case = dataclasses.replace(case, table={**case.table, "time_limit_s": 6.0})
    side = run_case(case, RunOptions("guarded", "field", side_rangers=True))
    three = run_case(case, RunOptions("guarded", "field"))
    assert (side["side_rangers"], three["side_rangers"]) == (True, False)
    assert side["error"] is None and three["error"] is None
    assert side["outcome"] != "collision" and side["path_length_m"] > 1.0
    assert row_key(side) == run_key(case, RunOptions("guarded", "field", side_rangers=True))
    assert row_key(side) != row_key(three)


def test_a_row_from_before_the_side_rangers_resumes_as_three_rangers() -> None:
    case = make_case(CaseKey("corridor", 0, 0))
    row = {"case": case.name, "navigator": "switch", "profile": "field", "faults": []}
    assert row_key(row) == run_key(case, RunOptions("switch", "field"))


def test_the_report_command_carries_side_rangers() -> None:
    case = make_case(CaseKey("corridor", 0, 0))
    row = {**dict.fromkeys(ROW_FIELDS), "case": case.name, "family": "corridor",
           "navigator": "guarded", "outcome": "timeout", "min_clearance_m": 0.1,
           "profile": "field", "faults": [], "side_rangers": True}
    assert ("`ugv sim cases/corridor-s0-i0.toml --inprocess --navigator guarded --profile "
            "field --side-rangers`") in markdown([row], {case.name: case})

