"""The comparison report's tables from sweep rows: outcomes, pairwise figures, scenarios."""

import pytest

from lab.anfis.compare import (
    build_parser,
    outcome_section,
    paired_section,
    report,
    scenario_section,
)


def row(case: str, navigator: str, outcome: str, path: float, time: float,
        family: str = "room", at_fault: bool | None = None) -> dict:
    return {"case": case, "family": family, "navigator": navigator, "outcome": outcome,
            "at_fault": at_fault, "min_clearance_m": 0.3 if outcome == "success" else 0.0,
            "contact": None if at_fault is None else {"kind": "static", "at_fault": at_fault},
            "path_length_m": path, "time_s": time, "path_ratio": path / 5.0,
            "mode_switches": 3, "error": None}


ROWS = [row("a", "switch", "success", 6.0, 12.0), row("a", "anfis", "success", 6.6, 13.2),
        row("b", "switch", "success", 5.0, 10.0), row("b", "anfis", "collision", 2.0, 4.0,
                                                     at_fault=True),
        row("c", "switch", "timeout", 9.0, 60.0, family="trap"),
        row("c", "anfis", "success", 8.0, 20.0, family="trap")]


def test_outcomes_per_family_and_all_together() -> None:
    lines = outcome_section(ROWS, ("switch", "anfis"))
    table = [[c.strip() for c in line.strip("|").split("|")] for line in lines[2:]]
    cells = {(c[0], c[1]): c[2:] for c in table}
    assert [k for k in cells] == [("room", "switch"), ("room", "anfis"), ("trap", "switch"),
                                  ("trap", "anfis"), ("all", "switch"), ("all", "anfis")]
    assert cells["room", "anfis"][:2] == ["2", "50.0 %"]
    assert cells["room", "anfis"][3:5] == ["1", "0"]      # the contact, at fault
    assert cells["trap", "switch"][:2] == ["1", "0.0 %"] and cells["trap", "switch"][5] == "1"
    assert cells["all", "switch"][:2] == ["3", "66.7 %"]
    assert cells["all", "anfis"][:2] == ["3", "66.7 %"]


def test_path_and_time_are_compared_on_the_layouts_both_solved() -> None:
    lines = paired_section(ROWS, "switch", "anfis")
    assert lines[0] == "Layouts both solved: 1 of 3."
    path = next(line for line in lines if line.startswith("| path length"))
    assert path == "| path length, m | 6.00 | 6.60 | 1.100 |"
    time = next(line for line in lines if line.startswith("| time"))
    assert time == "| time, s | 12.00 | 13.20 | 1.100 |"


def test_scenario_table_has_a_line_per_scenario_and_navigator() -> None:
    lines = scenario_section(ROWS, ("switch", "anfis"))
    assert len(lines) == 2 + 6
    assert lines[3] == "| a | anfis | success | 0.30 | 6.60 | 13.2 | 3 |"


def test_navigators_are_policy_names() -> None:
    assert build_parser().parse_args(["--anfis", "anfis-blend"]).anfis == "anfis-blend"
    with pytest.raises(SystemExit):
        build_parser().parse_args(["--anfis", "neural"])


def test_the_report_names_its_command_and_a_small_run_says_how_to_make_the_full_one() -> None:
    args = build_parser().parse_args(["--count", "2"])
    text = report(args, ROWS[:2], ROWS, ["| navigator | median µs |"])
    assert "`ugv anfis-compare --fis switch --anfis anfis --families all --count 2 --seed 0`" \
        in text
    assert "## 3 sweep layouts (2 per family, sweep seed 0)" in text
    assert "the comparison on 500 layouts is `ugv anfis-compare --count 100`" in text
    full = report(build_parser().parse_args([]),
                  ROWS[:2], [dict(r, case=f"{r['case']}{k}") for k in range(200) for r in ROWS],
                  [])
    assert "## 600 sweep layouts" in full and "A small run" not in full
