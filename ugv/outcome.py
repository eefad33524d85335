"""The outcome of a simulated run, from the emulator's ground truth and the controller's log."""

import itertools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hil_emulator.scenario import Scenario
from hil_emulator.trace import Trace, read_trace
from lab.sweep.contact import first_contact
from pi_controller.config import Config
from pi_controller.control.policy import FINAL_MODES, Mode
from pi_controller.logs.fieldlog import LogContents, read_log
from pi_controller.logs.summary import NAVIGATING_MODES, last_of
from pi_controller.tracking.placement import Placement
from pi_controller.tracking.references import trajectory


def rms_rate(values: list[float], times: list[float]) -> float:
    """Root mean square of the time derivative of ``values`` sampled at ``times`` (s)."""
    rates = [(b - a) / (tb - ta) for a, b, ta, tb
             in zip(values, values[1:], times, times[1:], strict=False) if tb > ta]
    return math.sqrt(sum(r * r for r in rates) / len(rates)) if rates else 0.0


def controlled_frames(frames: list[dict]) -> list[dict]:
    """The frames up to the first one after the controller's last command.

    Once the controller has finished, the emulator runs on until it is stopped, for however
    long that takes on the wall clock over a pty (two frame periods in-process); that tail is
    no part of the run, so both ways of running give the same outcome and path. A trace whose
    frames do not know the last command (the real firmware in the loop: the world cannot read
    the UART's bytes) is taken whole.
    """
    if not frames or "last_command_t" not in frames[-1]:
        return frames
    last = frames[-1]["last_command_t"]
    end = next(k for k, f in enumerate(frames) if f["last_command_t"] == last)
    return frames[:end + 1]


def path_length_m(frames: list[dict]) -> float:
    """Distance (m) the pose reference point travelled over the frames (ground truth)."""
    points = [(f["truth"]["pose"]["x"], f["truth"]["pose"]["y"]) for f in frames]
    return sum(math.dist(a, b) for a, b in itertools.pairwise(points))


MATCH_WINDOW = 64
"""How many cycles ahead a trace frame's seq is looked for (frames lost on the wire have no
cycle; sequence numbers restart at a firmware reset, so the match walks forward in order)."""


def modes_of_frames(frames: Sequence[dict[str, Any]],
                    cycles: Sequence[dict[str, Any]]) -> tuple[list[str | None], list[int | None]]:
    """For each trace frame, the controller's mode in force and the index of the cycle that
    answered it (None if none did). Both are walked in order; a frame without its cycle keeps
    the previous mode (the vehicle still drives on the previous command); before the first
    answered frame the mode is None."""
    modes: list[str | None] = []
    matched: list[int | None] = []
    mode, next_cycle = None, 0
    for frame in frames:
        found = None
        if frame.get("seq") is not None:
            window = range(next_cycle, min(len(cycles), next_cycle + MATCH_WINDOW))
            found = next((k for k in window if cycles[k]["frame"]["seq"] == frame["seq"]), None)
        if found is not None:
            mode, next_cycle = cycles[found]["mode"], found + 1
        modes.append(mode)
        matched.append(found)
    return modes, matched


def clock_offset_s(frames: Sequence[dict[str, Any]], matched: Sequence[int | None],
                   cycles: Sequence[dict[str, Any]]) -> float:
    """Emulator time minus controller time, s, at the first trace frame a cycle answered
    (the emulator's clock starts at its port's open, the controller's at its first frame; the
    boot delay and the handshake lie between); 0 when no frame was answered."""
    first = next((k for k, c in enumerate(matched) if c is not None), None)
    return 0.0 if first is None else frames[first]["t"] - cycles[matched[first]]["t"]


def contact_phrase(summary: dict) -> str:
    """"CONTACT with obstacles[0] at t = 3.8 s" (controller time) or "no contact"."""
    contact = summary["first_contact"]
    if contact is None:
        return "no contact"
    return f"CONTACT with {contact['with']} at t = {contact['t_s']:.1f} s"


def summarise(scenario: Scenario, trace_path: Path, log_path: Path) -> dict:
    """The `ugv sim` summary of a run's trace and log files (see :func:`summarise_run`)."""
    return summarise_run(scenario, read_trace(trace_path), read_log(log_path))


def summarise_run(scenario: Scenario, trace: Trace, log: LogContents) -> dict:
    """The `ugv sim` summary: outcome, contact, clearance and path from the ground truth while
    the controller drove (:func:`controlled_frames`), behaviour from the controller's log, the
    emulator's counters (frames, failsafe entries, bad lines) from its closing summary record;
    read from files or kept in memory."""
    every_frame = trace.of_type("frame")
    frames = controlled_frames(every_frame)
    end = trace.of_type("summary")[-1]
    truth = frames[-1]["truth"] if frames else {
        "goal": {"reached": end["goal_reached"]}, "collided": end["collided"],
        "min_clearance_m": end["min_clearance_m"]}
    cycles = log.cycles
    contact = first_contact(scenario, frames)
    if contact is not None:  # its time in controller time, as every other time of the summary
        offset = clock_offset_s(frames, modes_of_frames(frames, cycles)[1], cycles)
        contact["t_s"] -= offset
    modes = [c["mode"] for c in cycles if c["mode"] in NAVIGATING_MODES]
    switches = sum(1 for a, b in itertools.pairwise(modes) if a != b)
    finished = [e for e in log.events if e["name"] in FINAL_MODES]
    time_s = finished[-1]["t"] if finished else (cycles[-1]["t"] if cycles else 0.0)
    pose_error = math.nan
    if cycles:
        last = cycles[-1]
        # the truth when the last cycle's frame was sent (from every frame: that cycle's
        # command may have been lost on the wire, so its frame lies past the controlled ones)
        seen = next((f["truth"] for f in reversed(every_frame)
                     if f["seq"] == last["frame"]["seq"]), None)
        if seen is not None:
            pose_error = math.dist((last["pose"]["x"], last["pose"]["y"]),
                                   (seen["pose"]["x"], seen["pose"]["y"]))
    times = [f["t"] for f in frames]
    speeds = [f["truth"]["v"] for f in frames]
    accelerations = [(b - a) / (tb - ta) for a, b, ta, tb
                     in zip(speeds, speeds[1:], times, times[1:], strict=False)]
    steering = [c["wheels"][0] - c["wheels"][1] for c in cycles]
    link_counts = [e for e in log.events if e["name"] == "link_counters"]
    host_bad = link_counts[-1]["bad_lines"] if link_counts else 0
    firmware_rx = end.get("firmware_rx", {})
    firmware_bad = sum(n for k, n in firmware_rx.items() if k not in ("ok", "empty", "crlf"))
    return {
        "scenario": scenario.name,
        "reached": bool(truth["goal"]["reached"]),
        "collided": bool(truth["collided"]),
        "first_contact": contact,
        "at_fault": None if contact is None else contact["at_fault"],
        "min_clearance_m": truth["min_clearance_m"],
        "time_s": time_s,
        "path_length_m": path_length_m(frames),
        "frames": end["firmware"]["frames"],
        "cycles": len(cycles),
        "bad_lines": host_bad + firmware_bad,
        "bad_lines_host": host_bad,
        "bad_lines_firmware": firmware_bad,
        "mode_switches": switches,
        "governor_interventions": last_of(cycles, "guard", "interventions"),
        "recoveries": last_of(cycles, "recoveries"),
        "pose_error_m": pose_error,
        "rms_jerk_mps3": rms_rate(accelerations, times[1:]),
        "rms_steering_rate_radps2": rms_rate(steering, [c["t"] for c in cycles]),
        "reconnects": sum(1 for e in log.events if e["name"] == "reconnect"),
        "failsafe_entries": end["firmware"]["failsafe_entries"],
        "log_truncated": log.truncated,
    }


def tracking_errors(trace_path: Path, log_path: Path) -> dict:
    """How far the TRUE pose was from the reference in a tracking run: the reference the log
    header's ``[tracker]`` names, laid (its frame) from the true pose of the first frame the
    controller answered and timed from that frame (the controller's t_s = 0), compared with
    every ground-truth frame over the reference's span; and how far the controller's own
    estimate strayed from the truth meanwhile (its share of the error). Errors in metres."""
    frames = read_trace(trace_path).of_type("frame")
    log = read_log(log_path)
    settings = Config.from_dict(log.header["config"], source=f"{log_path} header").tracker
    reference = trajectory(settings.trajectory)
    first = log.cycles[0]["frame"]["seq"] if log.cycles else None
    start = next((k for k, f in enumerate(frames) if f["seq"] == first), None)
    finished = any(e["name"] == Mode.GOAL.value for e in log.events)
    result = {"trajectory": settings.trajectory, "controller": settings.controller,
              "tracking_finished": finished, "tracked_s": 0.0,
              "rms_position_error_m": math.nan, "max_position_error_m": math.nan,
              "max_estimate_error_m": math.nan}
    if start is None:
        return result
    t0 = frames[start]["t"]
    pose = frames[start]["truth"]["pose"]
    placement = Placement.at(pose["x"], pose["y"], pose["theta"], settings.frame)
    span = [f for f in frames[start:] if f["t"] - t0 <= reference.duration_s + 1e-9]
    t = np.array([f["t"] - t0 for f in span])
    xr, yr, *_ = reference.at(t)
    xw, yw = placement.to_world(xr, yr)
    error = np.hypot(np.array([f["truth"]["pose"]["x"] for f in span]) - xw,
                     np.array([f["truth"]["pose"]["y"] for f in span]) - yw)
    truth_at: dict[int, dict] = {}
    for f in span:
        truth_at.setdefault(f["seq"], f["truth"]["pose"])
    strays = [math.dist((c["pose"]["x"], c["pose"]["y"]), (truth["x"], truth["y"]))
              for c in log.cycles if (truth := truth_at.get(c["frame"]["seq"])) is not None]
    result.update(tracked_s=float(t[-1]), rms_position_error_m=float(np.sqrt(np.mean(error**2))),
                  max_position_error_m=float(error.max()), max_estimate_error_m=max(strays))
    return result
