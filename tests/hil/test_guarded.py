"""HIL: the guarded navigator (the default of `ugv sim`) over the pty, on every shipped
scenario, the thesis' lab cases from the thesis' start with the lab robot, and a box beside the
path that leaves the 45° cone as the vehicle passes it. Outcomes are the emulator's truth."""

import pytest
from test_navigation import SCENARIOS, assert_safe_arrival, sim

from pi_controller.logs.fieldlog import read_log

THESIS_LAB = ["thesis_lab_1", "thesis_lab_2", "thesis_lab_3"]

FLANK_BOX = """\
name = "flank_box"
description = "a box 6 cm beside the lab robot's flank as it passes"
seed = 7
time_limit_s = 30.0
[bounds]
min = [0.0, 0.0]
max = [3.0, 1.4]
[start]
x = 0.4
y = 0.6
heading_deg = 0.0
[goal]
waypoints = [[2.6, 0.6]]
tolerance_m = 0.15
[vehicle]
profile = "lab"
# 0.2 m square, its near face 0.06 m beyond the 0.25 m-wide robot's left flank on the straight
# line: the left cone (45°, 15° wide) sees it from about 0.6 m out and loses it 0.2 m before
# the front edge comes level with it
[[obstacles]]
shape = "polygon"
vertices = [[1.2, 0.785], [1.4, 0.785], [1.4, 0.985], [1.2, 0.985]]
"""


@pytest.mark.parametrize("scenario", SCENARIOS + THESIS_LAB)
def test_guarded_reaches_every_shipped_goal_without_contact(tmp_path, scenario: str) -> None:
    summary = sim(tmp_path, scenario)
    assert_safe_arrival(summary)
    assert summary["bad_lines"] == 0
    cycles = read_log(next((summary["out"] / "log").glob("ugv-*.jsonl"))).cycles
    assert {c["mode"] for c in cycles} <= {"tr", "oa", "recover", "yield", "goal"}
    assert all("guard" in c and "interventions" in c["guard"] for c in cycles)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_guarded_reaches_every_shipped_goal_without_contact_under_the_field_profile(
        tmp_path, scenario: str) -> None:
    """Under slip, HC-SR04 acoustics, drive mismatch and battery sag: the estimate stays
    within 0.3 m of the truth (the compass fusion earns its keep) and the goal is reached."""
    summary = sim(tmp_path, scenario, "--profile", "field")
    assert_safe_arrival(summary)
    assert summary["bad_lines"] == 0


@pytest.mark.parametrize("scenario", SCENARIOS + THESIS_LAB)
def test_guarded_reaches_every_shipped_goal_with_one_percent_of_bytes_corrupted(
        tmp_path, scenario: str) -> None:
    summary = sim(tmp_path, scenario, "--fault", "flip=0.01")
    assert_safe_arrival(summary)
    assert summary["bad_lines_host"] > 5 and summary["bad_lines_firmware"] > 2


def test_guarded_passes_a_box_beside_its_flank_without_contact(tmp_path) -> None:
    scenario = tmp_path / "flank_box.toml"
    scenario.write_text(FLANK_BOX)
    summary = sim(tmp_path, str(scenario))
    assert_safe_arrival(summary)
    assert summary["min_clearance_m"] >= 0.02, summary
    assert summary["path_length_m"] < 1.5 * 2.2, summary  # past the box, not round the room
