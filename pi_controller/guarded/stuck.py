"""Stuck detection: no progress towards the goal, or a turn command that keeps flipping.

Two tests, either of which calls for a recovery:

- **no progress:** the way still to go has not fallen by ``min_progress_m`` below its best
  value for ``window_s`` seconds (a vehicle pressed on a box corner, or circling). The
  navigator gives it as the route makes the way good (:meth:`Route.gain
  <pi_controller.guarded.route.Route.gain>`): towards the goal in a straight line, or down the
  route's field on a detour, so leaving a U the long way round counts as progress;
- **oscillation:** the turn command (ωr − ωl, rad/s) changed sign ``max_flips`` times within
  ``flip_window_s`` seconds, counting only turns of at least ``min_turn_radps`` (the left/right
  dither in front of an obstacle that the thesis' switch can fall into).

:meth:`StuckDetector.restart` begins a fresh watch (after a recovery, a yield, a new waypoint).
"""

from __future__ import annotations

import enum
import math
from collections import deque
from dataclasses import dataclass


class StuckReason(enum.StrEnum):
    """Why the detector fired; the value is what the field log records."""

    NO_PROGRESS = "no_progress"
    OSCILLATING = "oscillating"


@dataclass(frozen=True, slots=True)
class StuckParams:
    """Settings of the stuck detector (units in the names)."""

    window_s: float = 5.0
    min_progress_m: float = 0.15
    flip_window_s: float = 3.0
    max_flips: int = 6
    min_turn_radps: float = 2.0


class StuckDetector:
    """Watches the goal distance and the turn command of each cycle."""

    def __init__(self, params: StuckParams | None = None) -> None:
        self.params = params or StuckParams()
        self._best_m = math.inf
        self._best_s: float | None = None
        self._flips: deque[float] = deque()
        self._turn_sign = 0

    def restart(self, t_s: float) -> None:
        """Forget the history: the watch starts again at ``t_s`` (s)."""
        self._best_m = math.inf
        self._best_s = t_s
        self._flips.clear()
        self._turn_sign = 0

    def update(self, t_s: float, goal_distance_m: float, wr_radps: float,
               wl_radps: float) -> StuckReason | None:
        """Take one cycle (time s, the way still to go m, the wheel command rad/s sent); the
        reason if the vehicle is stuck, else ``None``."""
        p = self.params
        if self._best_s is None:
            self._best_s = t_s
        if goal_distance_m < self._best_m - p.min_progress_m:
            self._best_m, self._best_s = goal_distance_m, t_s
        turn = wr_radps - wl_radps
        if abs(turn) >= p.min_turn_radps:
            sign = 1 if turn > 0.0 else -1
            if self._turn_sign and sign != self._turn_sign:
                self._flips.append(t_s)
            self._turn_sign = sign
        while self._flips and t_s - self._flips[0] > p.flip_window_s:
            self._flips.popleft()
        if len(self._flips) >= p.max_flips:
            return StuckReason.OSCILLATING
        if t_s - self._best_s > p.window_s:
            return StuckReason.NO_PROGRESS
        return None
