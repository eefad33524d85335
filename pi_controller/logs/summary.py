"""`ugv log summary`: one run's field log condensed into numbers a person can check.

Everything comes from the log alone (no ground truth): the controller's cycle records, its
events and the raw lines of the serial link, re-decoded here with the same
:class:`~protocol.StreamDecoder` the link uses.
"""

from __future__ import annotations

import itertools
import math
from collections import Counter
from collections.abc import Iterable, Sequence
from typing import Any

from pi_controller.config import RangersConfig
from pi_controller.control.policy import DRIVING_MODES, FINAL_MODES
from pi_controller.link.session import message_set
from pi_controller.logs.fieldlog import LogContents, RawLine
from protocol import BASE, Hello, Message, MessageSet, Sender, StreamDecoder, seq_distance
from protocol.stream import CRLF, EMPTY, OK

NAVIGATING_MODES = DRIVING_MODES
"""Modes counted in ``mode_switches`` (as `ugv sim` counts them): the vehicle is driving."""

TRUNCATED_NOTE = "log ends mid-line: the controller was killed"


def percentile(values: Sequence[float], fraction: float) -> float:
    """The nearest-rank percentile: the smallest value with ``fraction`` (0..1] of the values
    at or below it. ``values`` must not be empty."""
    ordered = sorted(values)
    rank = max(1, math.ceil(fraction * len(ordered)))
    return ordered[rank - 1]


def statistics(values: Sequence[float]) -> dict[str, float | int | None]:
    """``n``, ``median``, ``p99`` (nearest rank) and ``max`` of ``values``, None when empty."""
    if not values:
        return {"n": 0, "median": None, "p99": None, "max": None}
    ordered = sorted(values)
    middle = len(ordered) // 2
    median = ordered[middle] if len(ordered) % 2 else (ordered[middle - 1] + ordered[middle]) / 2
    return {"n": len(ordered), "median": median, "p99": percentile(ordered, 0.99),
            "max": ordered[-1]}


def logged_message_set(header: dict[str, Any]) -> MessageSet:
    """The message set the logged run's link spoke: its config's ``rangers.side``."""
    rangers = header.get("config", {}).get("rangers", {})
    return message_set(RangersConfig(side=rangers.get("side", False) is True))


def decode_rx(raws: Iterable[RawLine], messages: MessageSet = BASE
              ) -> tuple[list[tuple[RawLine, Message]], Counter[str]]:
    """The received lines re-decoded as the link decoded them (in ``messages``): (raw,
    message) for the valid ones, in order, and the decoder's counters by outcome (``ok``,
    ``crc``, ``framing``, ...)."""
    decoder = StreamDecoder(accept=messages.types_sent_by(Sender.FIRMWARE), messages=messages)
    decoded = []
    for raw in raws:
        if raw.direction != "rx":
            continue
        for received in decoder.feed(raw.line + b"\n"):
            if received.message is not None:
                decoded.append((raw, received.message))
    return decoded, decoder.counters


def sequence_gaps(messages: Iterable[Message]) -> dict[str, int]:
    """Lines the firmware sent that never arrived whole, from its sequence numbers.

    The firmware numbers every line it sends (frames, hellos, events), so a jump of ``d`` > 1
    between two consecutive valid lines means ``d - 1`` lines lost or corrupted in between. A
    hello with seq 0 is a firmware (re)start, where the numbering begins again.
    """
    gaps, missing, largest = 0, 0, 0
    previous: int | None = None
    for msg in messages:
        restart = isinstance(msg, Hello) and msg.seq == 0
        if previous is not None and not restart:
            lost = seq_distance(msg.seq, previous) - 1
            if lost > 0:
                gaps += 1
                missing += lost
                largest = max(largest, lost)
        previous = msg.seq
    return {"gaps": gaps, "missing": missing, "largest": largest}


def mode_statistics(cycles: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Time share per mode (each cycle's mode holds until the next cycle's controller time),
    cycles per mode, switches between the driving modes and every transition by pair."""
    seconds: Counter[str] = Counter()
    for cycle, following in itertools.pairwise(cycles):
        seconds[cycle["mode"]] += max(0.0, following["t"] - cycle["t"])
    total = sum(seconds.values())
    driving = [c["mode"] for c in cycles if c["mode"] in NAVIGATING_MODES]
    transitions = Counter(f"{a}->{b}" for a, b in itertools.pairwise(c["mode"] for c in cycles)
                          if a != b)
    return {
        "time_s": dict(seconds),
        "share": {mode: s / total for mode, s in seconds.items()} if total > 0 else {},
        "cycles": dict(Counter(c["mode"] for c in cycles)),
        "switches": sum(1 for a, b in itertools.pairwise(driving) if a != b),
        "transitions": dict(transitions),
    }


def path_length_m(cycles: Sequence[dict[str, Any]]) -> float:
    """Distance travelled by the pose estimate, m: the sum of its steps between cycles."""
    points = [(c["pose"]["x"], c["pose"]["y"]) for c in cycles]
    return sum(math.dist(a, b) for a, b in itertools.pairwise(points))


def outcome(log: LogContents) -> str:
    """How the run ended: ``goal``, ``gave_up``, ``stopped`` (closed without either), or
    ``killed`` (no end record: the process died)."""
    finished = [e["name"] for e in log.events if e["name"] in FINAL_MODES]
    if finished:
        return finished[-1]
    return "stopped" if log.complete else "killed"


def last_of(cycles: list[dict[str, Any]], *keys: str) -> Any:
    """The value under ``keys`` (nested) in the last cycle record, None if it is not there
    (the guarded navigator's counts in a thesis navigator's log)."""
    value: Any = cycles[-1] if cycles else None
    for key in keys:
        value = value.get(key) if isinstance(value, dict) else None
    return value


def summarise_log(log: LogContents) -> dict[str, Any]:
    """The summary of a read log as plain JSON data (times in s, latencies in µs)."""
    cycles = log.cycles
    events = Counter(e["name"] for e in log.events)
    host_times = [r.t_host for r in log.raws if r.t_host is not None]
    decoded, counters = decode_rx(log.raws, logged_message_set(log.header))
    bad = {reason: n for reason, n in counters.items() if reason not in (OK, EMPTY, CRLF)}
    link_counters = [e for e in log.events if e["name"] == "link_counters"]
    finished = [e for e in log.events if e["name"] in FINAL_MODES]
    ending = outcome(log)
    modes = mode_statistics(cycles)
    return {
        "run": log.header.get("run"),
        "files": [str(f) for f in log.files],
        "outcome": ending,
        "goal_reached": ending == "goal",
        "gave_up": ending == "gave_up",
        "final_pose": finished[-1].get("pose") if finished else None,
        "duration_s": host_times[-1] - host_times[0] if host_times else 0.0,
        "controller_time_s": cycles[-1]["t"] if cycles else 0.0,
        "cycles": len(cycles),
        "distance_m": path_length_m(cycles),
        "modes": modes,
        "mode_switches": modes["switches"],
        "governor_interventions": last_of(cycles, "guard", "interventions"),
        "recoveries": last_of(cycles, "recoveries"),
        "handshakes": events["handshake"],
        "reconnects": events["reconnect"],
        "reconnect_failures": events["reconnect_failed"],
        "link_lost": events["link_lost"],
        "stale_periods": events["link_stale"],
        "firmware_resets": events["firmware_reset"],
        "firmware_events": dict(Counter(e.get("code") for e in log.events
                                        if e["name"] == "firmware_event")),
        "rx_lines": counters[OK] + counters[EMPTY] + sum(bad.values()),
        "bad_lines": sum(bad.values()),
        "bad_lines_by_reason": bad,
        "link_bad_lines": link_counters[-1].get("bad_lines") if link_counters else None,
        "frame_gaps": sequence_gaps(msg for _, msg in decoded),
        "latency_us": statistics([c["latency_us"] for c in cycles if "latency_us" in c]),
        "compute_us": statistics([c["compute_us"] for c in cycles if "compute_us" in c]),
        "truncated": log.truncated,
        "complete": log.complete,
        "notes": [TRUNCATED_NOTE] if log.truncated else [],
        "problems": [str(p) for p in log.problems],
    }


def _stat_line(name: str, stats: dict[str, Any], unit: str) -> str:
    if not stats["n"]:
        return f"{name}: none recorded"
    return (f"{name}: median {stats['median']:.0f} {unit}, p99 {stats['p99']:.0f} {unit}, "
            f"max {stats['max']:.0f} {unit} ({stats['n']} cycles)")


def format_summary(summary: dict[str, Any]) -> str:
    """The summary as text for people, one topic a line."""
    modes = summary["modes"]
    share = ", ".join(f"{mode} {100 * s:.0f} %" for mode, s in
                      sorted(modes["share"].items(), key=lambda kv: -kv[1])) or "-"
    bad = ", ".join(f"{r} {n}" for r, n in sorted(summary["bad_lines_by_reason"].items()))
    gaps = summary["frame_gaps"]
    end = {"goal": "goal reached", "gave_up": "GAVE UP", "stopped": "stopped before the goal",
           "killed": "no end record (process killed?)"}[summary["outcome"]]
    lines = [
        f"run {summary['run']}: {end}",
        f"duration {summary['duration_s']:.2f} s host, {summary['controller_time_s']:.2f} s "
        f"controller; {summary['cycles']} cycles; estimated distance "
        f"{summary['distance_m']:.2f} m",
        f"modes: {share}; {summary['mode_switches']} switches"
        + (f"; governor stepped in {summary['governor_interventions']} times"
           if summary["governor_interventions"] is not None else "")
        + (f"; {summary['recoveries']} recoveries" if summary["recoveries"] is not None else ""),
        f"link: {summary['handshakes']} handshakes, {summary['reconnects']} reconnects, "
        f"{summary['link_lost']} losses, {summary['stale_periods']} stale periods, "
        f"{summary['firmware_resets']} firmware resets",
        f"received {summary['rx_lines']} lines, {summary['bad_lines']} bad"
        + (f" ({bad})" if bad else ""),
        f"sequence gaps: {gaps['gaps']} ({gaps['missing']} lines missing, largest "
        f"{gaps['largest']})",
        _stat_line("frame->command latency", summary["latency_us"], "us"),
        _stat_line("compute time", summary["compute_us"], "us"),
    ]
    lines += [f"note: {note}" for note in summary["notes"]]
    lines += [f"problem: {problem}" for problem in summary["problems"]]
    return "\n".join(lines)
