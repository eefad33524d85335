"""Real runs: a case of every family through `ugv sim FILE --json`, and sweep rows with the
first contact and who was at fault, from the emulator's ground truth."""

import dataclasses
import json
import subprocess
import sys

import pytest

from hil_emulator.scenario import load_scenario
from lab.sweep.cases import CaseKey, case_from_file, make_case, write_case
from lab.sweep.cli import main
from lab.sweep.families import FAMILIES
from lab.sweep.options import RunOptions
from lab.sweep.rows import ROW_FIELDS, read_rows
from lab.sweep.runner import RunnerError, run_case

SHORT_LIMIT_S = 5.0
"""Time limit of the family runs (s): enough to see each drive, short enough for a unit test."""


@pytest.mark.parametrize("family", list(FAMILIES))
def test_a_written_case_runs_with_ugv_sim(tmp_path, family: str) -> None:
    case = make_case(CaseKey(family, 5, 1))
    case = dataclasses.replace(case, table={**case.table, "time_limit_s": SHORT_LIMIT_S})
    path = write_case(case, tmp_path / f"{case.name}.toml")
    proc = subprocess.run([sys.executable, "-m", "ugv", "sim", str(path), "--json",
                           "--out", str(tmp_path / "run")],
                          capture_output=True, text=True, timeout=300, check=False)
    assert proc.stdout, proc.stderr[-2000:]
    summary = json.loads(proc.stdout.splitlines()[-1])
    assert summary["scenario"] == case.name
    assert summary["cycles"] > 0.9 * (summary["time_s"] / 0.02) > 0
    assert summary["path_length_m"] > 0.3  # it drove
    assert summary["time_s"] <= SHORT_LIMIT_S + 0.5
    assert (summary["first_contact"] is None) is (not summary["collided"])
    assert summary["at_fault"] is (None if summary["first_contact"] is None
                                   else summary["first_contact"]["at_fault"])


SCENE = """\
name = "{name}"
seed = 4
time_limit_s = {limit}
[bounds]
min = [0.0, 0.0]
max = [8.0, 4.0]
[start]
x = {start_x}
y = 2.0
heading_deg = 0.0
[goal]
waypoints = [[7.0, 2.0]]
[[obstacles]]
shape = "circle"
{obstacle}
"""


def scene_case(tmp_path, name: str, obstacle: str, start_x: float = 1.0, limit: float = 6.0):
    path = tmp_path / "scenes" / f"{name}.toml"
    path.parent.mkdir(exist_ok=True)
    path.write_text(SCENE.format(name=name, obstacle=obstacle, start_x=start_x, limit=limit))
    return case_from_file(path, 0)


def test_ugv_sweep_on_a_folder_writes_rows_and_a_report(tmp_path, capsys) -> None:
    # a thin pole 0.5 m ahead, 0.18 m left of the centre line: between the ideal front
    # ranger's 15° cone and the side rangers, but in the 0.45 m wide footprint's way
    scene_case(tmp_path, "pole", "centre = [1.6, 2.18]\nradius = 0.02")
    out, report = tmp_path / "rows.jsonl", tmp_path / "report"
    code = main([str(tmp_path / "scenes"), "--workers", "1", "--json", "--out", str(out),
                 "--report", str(report), "--profile", "ideal"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["runs"] == 1 and summary["groups"][0]["collisions_at_fault"] == 1
    (row,) = read_rows(out)
    assert set(row) == set(ROW_FIELDS)
    assert row["outcome"] == "collision", row["error"]
    contact = row["contact"]
    assert contact["with"] == "obstacles[0]" and contact["kind"] == "static"
    assert contact["at_fault"] is True and row["at_fault"] is True
    assert contact["approach_speed_m_s"] > 0.05
    assert 1.1 < contact["point"][0] < 1.6 and 1.0 < contact["t_s"] < 3.0
    assert row["min_clearance_m"] == 0.0 and row["path"][0] == [1.0, 2.0]
    text = (report / "report.md").read_text()
    assert "| scenes | switch | 1 | 0.0 % | 0.0–79.3 % | 1 | 0 | 0 | 0 | 0 |" in text
    assert (report / "dashboard.png").stat().st_size > 10_000
    assert load_scenario(report / "cases" / "pole.toml").name == "pole"
    # a second scene joins the folder: --resume keeps the first row and runs only the new one
    first = out.read_text()
    scene_case(tmp_path, "rear", 'centre = [0.4, 2.0]\nradius = 0.2\nmotion = "constant"'
                                 "\nvelocity = [1.5, 0.0]", limit=3.0)
    assert main([str(tmp_path / "scenes"), "--workers", "1", "--out", str(out),
                 "--resume", "--profile", "ideal"]) == 0
    assert "  scenes switch: 2 runs" in capsys.readouterr().out
    assert out.read_text().startswith(first)
    assert [r["case"] for r in read_rows(out)] == ["pole", "rear"]


@pytest.mark.parametrize(("start_x", "after_first_frame"), [(3.0, True), (1.0, False)])
def test_a_mover_running_in_from_behind_is_a_contact_not_at_fault(
        tmp_path, start_x: float, after_first_frame: bool) -> None:
    # a disc coming from behind at 1.5 m/s, faster than the vehicle can go: it catches up
    # with the driving vehicle (start 3 m) or hits it at rest while the firmware boots (1 m)
    case = scene_case(tmp_path, "rear", 'centre = [0.4, 2.0]\nradius = 0.2\nmotion = "constant"'
                                        "\nvelocity = [1.5, 0.0]", start_x)
    row = run_case(case, RunOptions("blend"))
    assert row["outcome"] == "collision", row["error"]
    contact = row["contact"]
    assert contact["kind"] == "mover" and contact["at_fault"] is False
    # driving away from it (the footprint's back moves forward), or at rest
    approach = contact["approach_speed_m_s"]
    assert approach < -0.1 if after_first_frame else approach == 0.0
    assert contact["closing_speed_m_s"] > 0.5
    assert (contact["t_s"] > 1.0) is after_first_frame  # the first frame comes at 1 s
    back = start_x - 0.125  # the footprint's back edge at the start
    x, y = contact["point"]
    assert (x > back + 0.05) if after_first_frame else x == pytest.approx(back, abs=0.01)
    assert y == pytest.approx(2.0, abs=0.05)
    assert row["navigator"] == "blend" and row["family"] == "scenes"


def test_a_profile_the_emulator_lacks_is_refused(tmp_path) -> None:
    case = scene_case(tmp_path, "free", "centre = [4.0, 3.5]\nradius = 0.2")
    with pytest.raises(RunnerError, match="profile 'mud'"):
        run_case(case, RunOptions("switch", "mud"))



def test_a_governed_thesis_navigator_runs_under_its_own_name(tmp_path) -> None:
    """``switch+governor`` is the thesis' switch with the guard beneath it: its rows carry its
    name and the governor's intervention count, which the plain switch has none of."""
    case = scene_case(tmp_path, "box", "centre = [2.4, 2.0]\nradius = 0.3", limit=3.0)
    plain, governed = (run_case(case, RunOptions(name, "ideal"))
                       for name in ("switch", "switch+governor"))
    assert (plain["navigator"], plain["governor_interventions"]) == ("switch", None)
    assert governed["navigator"] == "switch+governor"
    assert isinstance(governed["governor_interventions"], int)
    assert governed["outcome"] == plain["outcome"] == "timeout"  # 3 s is too short for 6 m
