"""`ugv log replay`: the recorded lines of a run fed back through a fresh link session and
controller core.

:class:`~pi_controller.control.core.ControlCore` is deterministic given its config and its
input lines, so a run's log holds everything needed to reproduce its commands: the header's
config, waypoints and start pose build the core, the raw rx lines feed a
:class:`~pi_controller.link.session.LinkSession` (the same handshake, firmware-reset and
sequence rules as on the vehicle) in the order they were logged, and every recorded ``M``
line must come out again byte for byte when the replayed cycle's command is encoded with the
recorded line's own sequence number (the link's counter). A field bug thus becomes a
regression test: keep the log, replay it after the fix.

What the live loop did with the session's events is read back from the log: it logged, per
frame, the rx line, then the line answering it (``M``, or ``X`` while the e-stop holds), then
the cycle record, so each cycle record hands the core the session's events up to its next
frame; the time the estimate coasted through at a firmware reset or reconnect is the
``coast_s`` of that event. At a ``link_lost`` event the first frame still queued was being
answered when the port failed (the core saw it, its command never went out, and no cycle was
recorded); the frames after it never reached the core, and the session begins a new handshake.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from pathlib import Path
from typing import Any

from pi_controller.config import Config
from pi_controller.control.core import ControlCore, Cycle, with_heading
from pi_controller.errors import UGVError
from pi_controller.estimation.estimator import Pose
from pi_controller.link.session import (
    Connected,
    FirmwareReset,
    HandshakeError,
    Item,
    LineIn,
    LinkSession,
    Received,
    Transmit,
    message_set,
)
from pi_controller.logs.fieldlog import FLOAT_DECIMALS, LogContents, plain, read_log
from protocol import Motor, ProtocolError, SensorFrame, decode, encode


class ReplayError(UGVError, ValueError):
    """A log that cannot be replayed at all (no header config, no waypoints, ...)."""


@dataclasses.dataclass(frozen=True, slots=True)
class Divergence:
    """The first command the replay did not reproduce."""

    index: int                   # 0-based index of the cycle record in the log
    frame_seq: int | None        # seq of the frame the command answers (None: no frame)
    recorded: bytes              # the M line in the log (empty: none recorded)
    replayed: bytes | None       # the line the replay encodes (None: no replayed cycle)
    fields: dict[str, tuple[Any, Any]]  # Motor field → (recorded, replayed) where they differ
    record_fields: list[str]     # keys of the cycle record that differ (mode, pose, wheels...)
    reason: str = ""             # why there is nothing to compare field by field, if so

    def describe(self) -> str:
        """A few lines for people."""
        replayed = self.replayed.decode("latin-1") if self.replayed is not None else "(none)"
        lines = [f"cycle {self.index} (frame seq {self.frame_seq}) diverges:",
                 f"  recorded {self.recorded.decode('latin-1')}",
                 f"  replayed {replayed}"]
        if self.reason:
            lines.append(f"  {self.reason}")
        if self.fields:
            lines.append("  command fields: " + ", ".join(
                f"{name} {a} -> {b}" for name, (a, b) in self.fields.items()))
        if self.record_fields:
            lines.append("  cycle record differs in: " + ", ".join(self.record_fields))
        return "\n".join(lines)


@dataclasses.dataclass(frozen=True, slots=True)
class ReplayResult:
    """The outcome of a replay: ``ok`` when every recorded motor command came out again."""

    path: Path
    compared: int                   # recorded M lines reproduced (before the divergence, if any)
    held: int                       # cycles answered by a stop (e-stop latched), not compared
    divergence: Divergence | None
    truncated: bool                 # the log ends mid-line (the controller was killed)

    @property
    def ok(self) -> bool:
        """True when no command diverged."""
        return self.divergence is None


def core_from_header(header: dict[str, Any]) -> ControlCore:
    """A fresh ControlCore built as `ugv run` built the recorded one (see its header)."""
    try:
        config = Config.from_dict(header["config"], source="log header")
        waypoints = [(float(x), float(y)) for x, y in header["waypoints"]]
        x, y, theta = header["start"]
    except (KeyError, TypeError, ValueError) as error:
        raise ReplayError(f"the log header cannot rebuild the controller: {error}") from None
    return ControlCore.from_config(config, waypoints,
                                   Pose(float(x), float(y), start_heading_rad(theta)))


def start_heading_rad(logged_rad: float) -> float:
    """The start heading `ugv run` used, from the header's value rounded to µrad.

    ``--start`` takes the heading in degrees and the log rounds the radians to
    :data:`~pi_controller.logs.fieldlog.FLOAT_DECIMALS` decimals, which shifts every later estimate
    by up to 0.5 µrad. The operator's value is the shortest decimal number of degrees that
    rounds to the logged radians (45 for 0.785398); if none within 6 decimals does, the logged
    value is used as it is.
    """
    for digits in range(FLOAT_DECIMALS + 1):
        degrees = round(math.degrees(logged_rad), digits)
        if round(math.radians(degrees), FLOAT_DECIMALS) == logged_rad:
            return math.radians(degrees)
    return float(logged_rad)


def replay(log: LogContents, path: Path) -> ReplayResult:
    """Replay a read log (``path`` names it in the result)."""
    core = core_from_header(log.header)
    pi_compass = core.config.estimator.compass == "pi-i2c"  # headings came from the Pi's bus
    session = LinkSession(core.config.link, messages=message_set(core.config.rangers))
    session.open(0.0)
    queue: deque[Item] = deque()  # the session's events, not yet taken by the core
    answer: bytes | None = None  # the last line sent since the previous cycle record
    compared = held = cycles = 0
    for record in log.records:
        kind = record["kind"]
        if kind == "raw" and record.get("dir") == "rx":
            line = record["line"].encode("latin-1") + b"\n"
            try:
                items = session.receive(line, float(record.get("t_host") or 0.0))
            except HandshakeError as error:
                raise ReplayError(f"the logged handshake fails again: {error}") from None
            queue.extend(item for item in items if not isinstance(item, LineIn | Transmit))
        elif kind == "raw":
            answer = record["line"].encode("latin-1")
        elif kind == "event" and record.get("name") in ("reconnect", "firmware_reset"):
            _relink(core, queue, record.get("coast_s", 0.0))
        elif kind == "event" and record.get("name") in ("link_lost", "reconnect_failed"):
            if record["name"] == "link_lost":
                _next_cycle(core, queue)  # the frame being answered when the port failed
            queue.clear()                 # the rest of that batch never reached the core
            session.open(0.0)
        elif kind == "cycle":
            cycle = _next_cycle(core, queue, record if pi_compass else None)
            if answer is not None and answer.startswith(b"$X,"):
                held += 1  # the e-stop answered this frame with a stop
            else:
                divergence = _compare(cycles, answer, cycle, record)
                if divergence is not None:
                    return ReplayResult(path, compared, held, divergence, log.truncated)
                compared += 1
            cycles += 1
            answer = None
    return ReplayResult(path, compared, held, None, log.truncated)


def _relink(core: ControlCore, queue: deque[Item], coast_s: float) -> None:
    """Hand the core the session's events up to the (re)connect or firmware reset that a
    logged event reports, with the ``coast_s`` the live run used."""
    while queue:
        item = queue.popleft()
        if isinstance(item, Connected | FirmwareReset):
            core.relink(isinstance(item, FirmwareReset) or item.reset, coast_s)
            return


def _next_cycle(core: ControlCore, queue: deque[Item],
                cycle_record: dict[str, Any] | None = None) -> Cycle | None:
    """Hand the session's queued events to the core up to its next frame; that frame's cycle.

    With ``cycle_record`` the frame takes the heading that record logged (the Pi's own
    compass, read during the run and not on the wire).
    """
    while queue:
        item = queue.popleft()
        if isinstance(item, Connected | FirmwareReset):
            core.relink(isinstance(item, FirmwareReset) or item.reset, item.coast_s)
        elif isinstance(item, Received) and isinstance(item.message, SensorFrame):
            frame = item.message
            if cycle_record is not None:
                frame = with_heading(frame, cycle_record["frame"]["heading_decideg"])
            return core.on_frame(frame, item.side)
    return None


def replay_log(path: str | Path) -> ReplayResult:
    """Read the log at ``path`` (any file of the run) and replay it."""
    return replay(read_log(path), Path(path))


def _compare(index: int, recorded: bytes | None, cycle: Cycle | None,
             cycle_record: dict[str, Any]) -> Divergence | None:
    """None if ``cycle`` reproduces the ``recorded`` M line, else what differs."""
    frame_seq = cycle_record.get("frame", {}).get("seq")
    if recorded is None:
        return Divergence(index, frame_seq, b"", None, {}, [], "the log holds no command "
                          "sent for this cycle (a lost or damaged tx line?)")
    if cycle is None:
        return Divergence(index, frame_seq, recorded, None, {}, [], "the logged rx lines "
                          "before this cycle hold no sensor frame to replay (a lost or damaged "
                          "rx line?)")
    try:
        motor = decode(recorded)
    except ProtocolError as error:
        motor = error
    seq = motor.seq if isinstance(motor, Motor) else 0
    ours = cycle.command(seq)
    replayed = encode(ours)[:-1]
    if replayed == recorded:
        return None
    if isinstance(motor, Motor):
        fields = {name: (getattr(motor, name), getattr(ours, name))
                  for name in ("ack", "s1_us", "s2_us")
                  if getattr(motor, name) != getattr(ours, name)}
        reason = ""
    else:
        fields, reason = {}, f"the recorded line is not a motor command: {motor}"
    record = plain(cycle.record())
    differing = [key for key, value in record.items() if cycle_record.get(key) != value]
    return Divergence(index, frame_seq, recorded, replayed, fields, differing, reason)
