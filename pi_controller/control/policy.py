"""The one interface anything that drives the vehicle implements: navigators and trackers.

:class:`~pi_controller.control.core.ControlCore` calls :meth:`Policy.step` once per sensor
frame with the controller time, the pose estimate (world frame) and the ranger readings (body
frame: the three forward rangers, and the optional side pair), and turns the returned
:class:`Decision` into Sabertooth pulses at the edge. Wheel speeds are rad/s, forward
positive, end to end: a policy whose rule base speaks µs converts once, inside itself.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any, Protocol

from pi_controller.estimation.estimator import Pose

RANGER_MAX_M = 4.0
"""The HC-SR04's maximum range, metres: what a ranger without echo is taken to see up to."""


class Mode(enum.StrEnum):
    """What is driving the wheels in a cycle; the value is what the field log records."""

    TARGET = "tr"          # target reaching (TR-FIS, or a tracker's own goal law)
    AVOID = "oa"           # obstacle avoidance (OA-FIS)
    BLEND = "blend"        # a weighted mix of the two
    BOXED = "boxed"        # every way blocked: stopped, waiting for it to clear
    TRACK = "track"        # following a reference trajectory
    RECOVER = "recover"    # escaping after being stuck (back off, turn, follow a boundary)
    YIELD = "yield"        # giving way to something closing in
    GOAL = "goal"          # the last waypoint (or the trajectory's end) reached: stopped
    GAVE_UP = "gave_up"    # the time limit passed: stopped

    @property
    def final(self) -> bool:
        """True for the modes that end a run."""
        return self in (Mode.GOAL, Mode.GAVE_UP)

    @property
    def driving(self) -> bool:
        """True for the modes in which the vehicle is under way (not stopped or done)."""
        return not self.final and self is not Mode.BOXED


FINAL_MODES = frozenset(mode for mode in Mode if mode.final)
"""The modes that end a run; the field log names its final event after one of them."""
DRIVING_MODES = frozenset(mode for mode in Mode if mode.driving)
"""The modes in which the vehicle is under way (what ``mode_switches`` counts)."""


@dataclass(frozen=True, slots=True)
class Ranges:
    """One frame's ranger readings, metres from each ranger along its axis (body frame);
    ``None`` is "no echo" (nothing within :data:`RANGER_MAX_M`). ``side_left_m`` and
    ``side_right_m`` are the optional side pair's (±90°; None on a vehicle without them, and
    for a frame whose side readings did not arrive); the thesis' navigators read only the
    forward three."""

    left_m: float | None
    front_m: float | None
    right_m: float | None
    side_left_m: float | None = None
    side_right_m: float | None = None

    def or_max(self, max_m: float = RANGER_MAX_M) -> tuple[float, float, float]:
        """(left, front, right), the forward three, with "no echo" read as ``max_m``, metres."""
        left, front, right = (max_m if r is None else r
                              for r in (self.left_m, self.front_m, self.right_m))
        return left, front, right


@dataclass(frozen=True, slots=True)
class Decision:
    """A policy's command for one frame: right and left wheel speeds, rad/s, forward
    positive, and the mode that chose them. Policies return subclasses that add their own
    fields and extend :meth:`record`."""

    wr_radps: float
    wl_radps: float
    mode: Mode

    @property
    def finished(self) -> bool:
        """True once the run is over (goal reached or given up)."""
        return self.mode.final

    def record(self) -> dict[str, Any]:
        """The decision's part of the field log's cycle record (JSON-serialisable)."""
        return {"mode": self.mode.value, "wheels": [self.wr_radps, self.wl_radps]}


class Policy(Protocol):
    """Anything that drives the vehicle: one call per sensor frame."""

    def step(self, t_s: float, pose: Pose, ranges: Ranges) -> Decision:
        """The command for the frame at controller time ``t_s`` (seconds since the first
        frame, continuous across firmware resets) given the pose estimate and the ranges."""
        ...
