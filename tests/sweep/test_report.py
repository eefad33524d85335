"""The report: a table row per family × navigator, the worst runs, a dashboard PNG."""

from lab.sweep.cases import CaseKey, make_case
from lab.sweep.planner import widest_clearance_m
from lab.sweep.report import markdown, write_report
from lab.sweep.rows import ROW_FIELDS


def row(case, navigator: str, outcome: str, at_fault=None, clearance=0.3,
        kind: str = "static") -> dict:
    plan = case.plan
    contact = None if at_fault is None else {"t_s": 4.0, "with": "obstacles[0]",
                                             "kind": kind, "point": list(plan[1]),
                                             "at_fault": at_fault}
    return {**dict.fromkeys(ROW_FIELDS), "case": case.name, "family": case.family,
            "navigator": navigator, "outcome": outcome, "contact": contact,
            "at_fault": at_fault, "min_clearance_m": 0.0 if contact else clearance,
            "path_ratio": 1.1 if outcome == "success" else None, "faults": [],
            "profile": "field",
            "path": [list(p) for p in plan[:2]]}


def test_table_and_worst_runs_and_dashboard(tmp_path) -> None:
    rooms = [make_case(CaseKey("room", 2, i)) for i in range(8)]
    traps = [make_case(CaseKey("trap", 2, i)) for i in range(6)]
    rows = [row(c, "switch", "success") for c in rooms[:6]]
    rows += [row(rooms[6], "switch", "collision", True), row(rooms[7], "switch", "timeout")]
    rows += [row(c, "blend", "collision", i % 2 == 0, kind="mover" if i == 0 else "static")
             for i, c in enumerate(traps)]
    cases = {c.name: c for c in rooms + traps}
    text = markdown(rows, cases)
    assert "| room | switch | 8 | 75.0 % | 40.9–92.9 % | 1 | 0 | 1 | 0 | 0 |" in text
    assert "| trap | blend | 6 | 0.0 % | 0.0–39.0 % | 3 | 3 | 0 | 0 | 0 |" in text
    # over all families, at-fault contacts split by what was hit, each with its share of runs
    assert ("| switch | 8 | 75.0 % | 40.9–92.9 % | 1 (12.5 %) | 0 (0.0 %) | 0 | 1 | 0 | 0 | "
            "1.10 |") in text
    assert ("| blend | 6 | 0.0 % | 0.0–39.0 % | 2 (33.3 %) | 1 (16.7 %) | 3 | 0 | 0 | 0 | "
            "– |") in text
    worst = [line for line in text.splitlines() if line.startswith("- `")]
    assert len(worst) == 12
    assert worst[0].startswith(f"- `{rooms[6].name}` switch: collision, contact with "
                               "obstacles[0] (static) at 4.0 s, at fault")
    assert worst[-1].endswith(f"`ugv sim cases/{worst[-1][3:].split('`')[0]}.toml "
                              "--inprocess --navigator switch --profile field`")
    write_report(rows, cases, tmp_path / "report")
    assert (tmp_path / "report" / "dashboard.png").stat().st_size > 50_000
    assert len(list((tmp_path / "report" / "cases").glob("*.toml"))) == 12


def test_outcomes_by_the_room_to_spare() -> None:
    rooms = [make_case(CaseKey("room", 2, i)) for i in range(8)]
    traps = [make_case(CaseKey("trap", 2, i)) for i in range(4)]
    for case in rooms + traps:
        assert abs(case.spare_m - (widest_clearance_m(case.scenario()) - 0.225)) < 1e-12
    spares = [round(c.spare_m, 2) for c in rooms]
    assert spares == [0.16, 0.17, 0.14, 0.07, 0.16, 0.18, 0.06, 0.18]
    assert [round(c.spare_m, 2) for c in traps] == [0.58, 0.58, 0.58, 0.45]
    rows = [row(c, "switch", "success") for c in rooms[:6]]
    rows += [row(rooms[6], "switch", "collision", True), row(rooms[7], "switch", "timeout")]
    rows += [row(c, "blend", "collision", i != 1) for i, c in enumerate(traps)]
    table = [line for line in markdown(rows, {c.name: c for c in rooms + traps}).splitlines()
             if line.startswith(("| switch | 0.", "| switch | ≥", "| blend | 0.",
                                 "| blend | ≥"))]
    # in order of room to spare, each bin with its runs, success, at fault, not, timeouts
    assert [line.split(" | ")[1:4] + line.split(" | ")[5:8] for line in table] == [
        ["0.05–0.10", "2", "50.0 %", "1", "0", "0"],
        ["0.10–0.15", "1", "100.0 %", "0", "0", "0"],
        ["0.15–0.20", "5", "80.0 %", "0", "0", "1"],
        ["0.30–0.50", "1", "0.0 %", "1", "0", "0"],
        ["≥ 0.50", "3", "0.0 %", "2", "1", "0"],
    ]
