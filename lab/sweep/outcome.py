"""A sweep row from one finished run: the `ugv sim` summary, the ground-truth frames, the case.

Whatever drives the run (in-process, see :mod:`lab.sweep.runner`) hands its summary
(``ugv.outcome.summarise_run``) and the trace's ``frame`` records here; the row schema is
in :mod:`lab.sweep.rows`.
"""

from __future__ import annotations

from hil_emulator.scenario import Scenario
from lab.sweep.cases import Case
from lab.sweep.contact import first_contact
from lab.sweep.options import RunOptions
from lab.sweep.rows import PATH_STEP_S
from ugv.outcome import controlled_frames, path_length_m

TIMEOUT_SLACK_S = 1.0
"""A run that ends without the goal this close (s) to its time limit, or later, timed out."""


def classify(collided: bool, reached: bool, time_s: float, time_limit_s: float) -> str:
    """The outcome of a run (see :data:`lab.sweep.rows.OUTCOMES`)."""
    if collided:
        return "collision"
    if reached:
        return "success"
    return "timeout" if time_s >= time_limit_s - TIMEOUT_SLACK_S else "gave_up"


def sampled_path(frames: list[dict], step_s: float = PATH_STEP_S) -> list[list[float]]:
    """The true pose reference point [x, y] (m, world) every ``step_s`` and at the end."""
    path, due = [], 0.0
    for frame in frames:
        if frame["t"] >= due:
            pose = frame["truth"]["pose"]
            path.append([round(pose["x"], 3), round(pose["y"], 3)])
            due = frame["t"] + step_s
    if frames:
        pose = frames[-1]["truth"]["pose"]
        last = [round(pose["x"], 3), round(pose["y"], 3)]
        if path[-1] != last:
            path.append(last)
    return path


def _base(case: Case, options: RunOptions) -> dict:
    return {"case": case.name, "family": case.family, "seed": case.seed, "index": case.index,
            "scenario_seed": case.table.get("seed", 0), "navigator": options.navigator,
            "profile": options.profile, "faults": list(options.faults),
            "side_rangers": options.side_rangers,
            "shortest_path_m": case.shortest_path_m,
            "time_limit_s": case.table["time_limit_s"]}


def run_row(case: Case, options: RunOptions, scenario: Scenario, summary: dict,
            frames: list[dict]) -> dict:
    """The row of a finished run: outcome, contact, clearance and path from the ground truth
    while the controller drove (:func:`controlled_frames`), time, mode switches and pose error
    from its log (the summary)."""
    frames = controlled_frames(frames)
    truth = frames[-1]["truth"]
    contact = first_contact(scenario, frames)
    outcome = classify(truth["collided"], truth["goal"]["reached"], summary["time_s"],
                       scenario.time_limit_s)
    path_m = path_length_m(frames)
    return {**_base(case, options), "outcome": outcome, "contact": contact,
            "at_fault": None if contact is None else contact["at_fault"],
            "min_clearance_m": truth["min_clearance_m"], "path_length_m": path_m,
            "path_ratio": path_m / case.shortest_path_m, "time_s": summary["time_s"],
            "mode_switches": summary["mode_switches"], "pose_error_m": summary["pose_error_m"],
            "governor_interventions": summary.get("governor_interventions"),
            "recoveries": summary.get("recoveries"), "path": sampled_path(frames),
            "error": None}


def error_row(case: Case, options: RunOptions, error: str) -> dict:
    """The row of a run that gave no result, saying why."""
    return {**_base(case, options), "outcome": "error", "contact": None, "at_fault": None,
            "min_clearance_m": None, "path_length_m": None, "path_ratio": None,
            "time_s": None, "mode_switches": None, "pose_error_m": None,
            "governor_interventions": None, "recoveries": None, "path": [], "error": error}
