"""HIL: the real controller process and the real emulator process on a pseudo-terminal.

Each run is `ugv sim` at --speed max; outcomes come from the emulator's ground truth.
"""

import json
import subprocess
import sys

import pytest

from pi_controller.logs.fieldlog import read_log
from pi_controller.logs.replay import replay_log

CH6_SCENARIOS = ["ch6_scenario_1", "ch6_scenario_2", "ch6_scenario_3", "ch6_scenario_4"]
SCENARIOS = [*CH6_SCENARIOS, "ch7_case_1", "lab"]


def sim(tmp_path, scenario: str, *args: str) -> dict:
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "ugv", "sim", scenario, "--json",
                           "--out", str(out), *args],
                          capture_output=True, text=True, timeout=600, check=False)
    assert proc.stdout, proc.stderr[-2000:]
    summary = json.loads(proc.stdout.splitlines()[-1])
    summary["out"] = out
    summary["returncode"] = proc.returncode
    return summary


def assert_safe_arrival(summary: dict) -> None:
    assert summary["reached"], summary
    assert not summary["collided"], summary
    assert summary["min_clearance_m"] > 0.0, summary
    assert summary["returncode"] == 0
    assert summary["pose_error_m"] < 0.3, summary


@pytest.mark.parametrize("navigator", ["switch", "blend"])
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_reaches_goal_without_collision(tmp_path, scenario: str, navigator: str) -> None:
    summary = sim(tmp_path, scenario, "--navigator", navigator)
    assert_safe_arrival(summary)
    assert summary["bad_lines"] == 0
    assert summary["frames"] >= summary["cycles"] > 0


@pytest.mark.parametrize("scenario", CH6_SCENARIOS)
def test_the_thesis_ch6_rule_base_reaches_the_ch6_goals_without_contact(tmp_path,
                                                                        scenario: str) -> None:
    """The ch. 6 controller (rule base "simulation") on the ch. 6 scenarios, with the switch
    threshold that matches its own Near sets (0.40 m), as the log records."""
    summary = sim(tmp_path, scenario, "--navigator", "switch", "--rulebase", "simulation")
    assert_safe_arrival(summary)
    assert summary["first_contact"] is None
    log = read_log(next((summary["out"] / "log").glob("ugv-*.jsonl")))
    navigator = log.header["config"]["navigator"]
    assert (navigator["rulebase"], navigator["obstacle_threshold_m"]) == ("simulation", 0.40)


@pytest.mark.parametrize("scenario", ["ch7_case_1", "lab"])
def test_the_thesis_ch6_rule_base_with_the_governor_beneath_reaches_the_cluttered_goals(
        tmp_path, scenario: str) -> None:
    """Among boxes the ch. 6 controller alone touches one with its flank (the test below); with
    the guarded navigator's footprint governor beneath it, it arrives without contact."""
    summary = sim(tmp_path, scenario, "--navigator", "switch+governor", "--rulebase",
                  "simulation")
    assert_safe_arrival(summary)
    assert summary["first_contact"] is None
    log = read_log(next((summary["out"] / "log").glob("ugv-*.jsonl")))
    navigator = log.header["config"]["navigator"]
    assert (navigator["kind"], navigator["governor"], navigator["rulebase"]) == (
        "switch", True, "simulation")


@pytest.mark.xfail(strict=True, reason="the ch. 6 rule base's Near sets end 0.40 m from the "
                   "rangers: the 0.45 m-wide body turns too late and sweeps a box with its flank "
                   "once the box has left the 45-degree cone (docs/DEVIATIONS.md)")
@pytest.mark.parametrize("scenario", ["ch7_case_1", "lab"])
def test_the_thesis_ch6_rule_base_alone_reaches_the_cluttered_goals(tmp_path,
                                                                     scenario: str) -> None:
    summary = sim(tmp_path, scenario, "--navigator", "switch", "--rulebase", "simulation")
    assert summary["first_contact"] is None


@pytest.mark.parametrize("navigator", ["switch", "blend"])
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_reaches_goal_with_one_percent_of_bytes_corrupted(tmp_path, scenario: str,
                                                          navigator: str) -> None:
    summary = sim(tmp_path, scenario, "--navigator", navigator, "--fault", "flip=0.01")
    assert_safe_arrival(summary)
    assert summary["bad_lines_host"] > 20 and summary["bad_lines_firmware"] > 10


THESIS_LAB_PASSES = [("thesis_lab_1", "switch"), ("thesis_lab_1", "blend"),
                     ("thesis_lab_2", "blend")]
"""The ch. 8 lab cases the thesis' navigators pass with the `vehicle` rule base; `switch` on
case II circles the box until the time limit, and both stall in case III (SCENARIOS.md)."""


@pytest.mark.parametrize(("scenario", "navigator"), THESIS_LAB_PASSES)
def test_thesis_lab_case_reached_without_contact(tmp_path, scenario: str, navigator: str) -> None:
    summary = sim(tmp_path, scenario, "--navigator", navigator)
    assert_safe_arrival(summary)
    assert summary["bad_lines"] == 0
    # the straight line is 2.35 m; the goal tolerance 0.15 m: a detour, not a tour of the room
    assert 2.1 < summary["path_length_m"] < 3.2, summary
    assert summary["time_s"] < 20.0, summary


FIELD_FAILURES = {
    "lab": "field: the goal is not reached within the 60 s limit; among the boxes the reactive "
           "switch forgets what left its cones (pose error 0.03 m: not the estimate)",
}
"""Shipped scenarios the thesis' switch fails under the field profile, as measured: the
navigation work that follows must make them pass (strict: a pass is news)."""


@pytest.mark.parametrize("scenario", [
    pytest.param(s, marks=pytest.mark.xfail(strict=True, reason=FIELD_FAILURES[s]))
    if s in FIELD_FAILURES else s for s in SCENARIOS])
def test_reaches_goal_without_collision_under_the_field_profile(tmp_path, scenario: str) -> None:
    summary = sim(tmp_path, scenario, "--navigator", "switch", "--profile", "field")
    assert summary["reached"], summary
    assert not summary["collided"], summary
    assert summary["min_clearance_m"] > 0.0, summary
    assert summary["returncode"] == 0
    assert summary["bad_lines"] == 0


def test_reaches_goal_when_the_device_vanishes_for_two_seconds(tmp_path) -> None:
    summary = sim(tmp_path, "lab", "--navigator", "switch", "--fault", "vanish=2@4")
    assert_safe_arrival(summary)
    log = read_log(next((summary["out"] / "log").glob("ugv-*.jsonl")))
    names = [e["name"] for e in log.events]
    assert "link_lost" in names and "reconnect" in names
    assert names.index("link_lost") < names.index("reconnect") < names.index("goal")
    assert summary["reconnects"] == 1


def test_reaches_goal_through_a_firmware_reset_and_the_run_replays(tmp_path) -> None:
    summary = sim(tmp_path, "lab", "--navigator", "switch", "--fault", "reset@5")
    assert_safe_arrival(summary)
    path = next((summary["out"] / "log").glob("ugv-*.jsonl"))
    resets = [e for e in read_log(path).events if e["name"] == "firmware_reset"]
    assert len(resets) == 1 and resets[0]["boot"] == 2
    assert 0.9 < resets[0]["coast_s"] < 3.0  # the boot delay, on the wall clock
    result = replay_log(path)
    assert result.ok and result.compared == summary["cycles"]


ANFIS_SCENARIOS = ["ch6_scenario_1", "ch6_scenario_2", "ch6_scenario_3", "ch6_scenario_4",
                   "ch7_case_1"]
"""Where the thesis drives its ANFIS navigator (ch. 7) and its fuzzy one (ch. 6)."""


@pytest.mark.parametrize("scenario", ANFIS_SCENARIOS)
def test_anfis_reaches_goal_without_contact(tmp_path, scenario: str) -> None:
    """The switch navigator on the `vehicle` rule base's shipped ANFIS networks."""
    summary = sim(tmp_path, scenario, "--navigator", "anfis")
    assert_safe_arrival(summary)
    assert summary["bad_lines"] == 0
    assert summary["frames"] >= summary["cycles"] > 0
