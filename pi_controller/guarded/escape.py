"""Recovery after being stuck: back off, turn to the freest direction, follow the boundary.

A state machine in the spirit of the Bug algorithms, driven by the evidence grid (what the
vehicle remembers, not only what its three cones see now):

``BACK_OFF``
    Reverse straight at ``back_mps`` while the map shows ``rear_free_m`` free behind the rear
    edge and the rear edge stays on the trail (its middle within half the body's width of a
    trail point, its corners within that and one trail spacing;
    :mod:`~pi_controller.guarded.trail`: behind the body only where it has been is known
    free), for at most ``back_m`` metres or ``back_max_s`` seconds.
``TURN``
    Turn in place to the freest remembered direction: of ``directions`` evenly spaced world
    headings, the one with the longest free run in the map (out to ``look_m``), ties going to
    the one nearest the goal bearing. The side the obstacle is left on (the turn's opposite:
    turning clockwise leaves it on the left) is the side followed next. Done within
    ``aligned_rad``.
``FOLLOW``
    Drive at ``follow_mps`` keeping the obstacle on that side at ``follow_gap_m`` from the body
    (a proportional turn on the side gap, as the map gives it along the body's side axis);
    turn away in place when the way ahead is shorter than ``front_stop_m``; swing back towards
    the side when the boundary is lost (a convex corner). It ends when the goal bearing is free
    for ``min(goal distance, goal_free_m)`` and the goal is nearer than when the recovery
    began (the Bug2 leave condition), when the boundary has stayed lost for ``lost_max_s``
    (there is nothing left to follow: swinging on would circle in the open), or after
    ``follow_max_s`` seconds.
``DONE``
    Hand back to goal seeking.

Commands are right/left wheel speeds, rad/s; the governor still sits beneath them.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from pi_controller.estimation.estimator import Pose, wrap_angle
from pi_controller.guarded.evidence_grid import EvidenceGrid
from pi_controller.guarded.geometry import VehicleGeometry
from pi_controller.guarded.steering import angle_apart
from pi_controller.guarded.trail import Trail


class Phase(enum.StrEnum):
    """Where the recovery is; the value is what the field log records."""

    BACK_OFF = "back_off"
    TURN = "turn"
    FOLLOW = "follow"
    DONE = "done"


@dataclass(frozen=True, slots=True)
class EscapeParams:
    """Settings of the recovery (units in the names)."""

    back_mps: float = 0.15
    back_m: float = 0.3
    back_max_s: float = 3.0
    rear_free_m: float = 0.15
    directions: int = 24
    look_m: float = 2.0
    turn_radps: float = 1.5
    aligned_rad: float = math.radians(10.0)
    follow_mps: float = 0.2
    follow_gap_m: float = 0.2
    follow_gain: float = 4.0
    front_stop_m: float = 0.3
    lost_m: float = 0.8
    lost_max_s: float = 2.5
    goal_free_m: float = 1.0
    follow_max_s: float = 20.0


class Escape:
    """One recovery, from :meth:`start` until :attr:`phase` is ``DONE``."""

    def __init__(self, geometry: VehicleGeometry, grid: EvidenceGrid, trail: Trail,
                 params: EscapeParams | None = None) -> None:
        self.geometry = geometry
        self.grid = grid
        self.trail = trail
        self.params = params or EscapeParams()
        self.phase = Phase.DONE
        self.side = 1
        """The side the obstacle is kept on while following: +1 left, −1 right."""
        self.target_rad = 0.0
        """World heading the TURN phase turns to, rad."""
        self._since_s = 0.0
        self._from: Pose | None = None
        self._start_goal_m = math.inf
        self._boundary_s = 0.0

    @property
    def active(self) -> bool:
        """True while the recovery drives the wheels."""
        return self.phase is not Phase.DONE

    def start(self, t_s: float, pose: Pose, goal_distance_m: float) -> None:
        """Begin a recovery at ``t_s`` (s) from ``pose``, ``goal_distance_m`` from the goal."""
        self._start_goal_m = goal_distance_m
        self._enter(Phase.BACK_OFF, t_s, pose)

    def stop(self, t_s: float, pose: Pose) -> None:
        """End the recovery now (another way out is known)."""
        self._enter(Phase.DONE, t_s, pose)

    def _enter(self, phase: Phase, t_s: float, pose: Pose) -> None:
        self.phase, self._since_s, self._from = phase, t_s, pose
        self._boundary_s = t_s

    def step(self, t_s: float, pose: Pose, goal: tuple[float, float]) -> tuple[float, float]:
        """The wheel command (right, left rad/s) for this cycle; advances the phase first."""
        if self.phase is Phase.BACK_OFF and self._back_off_over(t_s, pose):
            self._choose_direction(pose, goal)
            self._enter(Phase.TURN, t_s, pose)
        if self.phase is Phase.TURN and abs(wrap_angle(self.target_rad - pose.theta_rad)) \
                <= self.params.aligned_rad:
            self._enter(Phase.FOLLOW, t_s, pose)
        if self.phase is Phase.FOLLOW and self._follow_over(t_s, pose, goal):
            self._enter(Phase.DONE, t_s, pose)
        g = self.geometry
        if self.phase is Phase.BACK_OFF:
            return g.wheels(-self.params.back_mps, 0.0)
        if self.phase is Phase.TURN:
            turn = math.copysign(self.params.turn_radps,
                                 wrap_angle(self.target_rad - pose.theta_rad))
            return g.wheels(0.0, turn)
        if self.phase is Phase.FOLLOW:
            return self._follow(t_s, pose)
        return 0.0, 0.0

    # -- phases ---------------------------------------------------------------------------
    def _rear_m(self, pose: Pose, side_m: float = 0.0) -> tuple[float, float]:
        """The point of the rear edge ``side_m`` left of its middle, world frame, m."""
        g = self.geometry
        rear = g.footprint_offset_m - g.footprint_length_m / 2.0
        c, s = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
        return pose.x_m + rear * c - side_m * s, pose.y_m + rear * s + side_m * c

    def _off_trail(self, pose: Pose) -> bool:
        """True once the rear edge leaves the trail: its middle farther than half the width
        from every trail point, or a rear corner farther than half the width and one trail
        spacing (the swath the body swept, as the trail's points give it)."""
        half = self.geometry.footprint_width_m / 2.0
        corner = half + self.trail.spacing_m
        return not (self.trail.near(*self._rear_m(pose), half)
                    and self.trail.near(*self._rear_m(pose, half), corner)
                    and self.trail.near(*self._rear_m(pose, -half), corner))

    def _rear_free_m(self, pose: Pose) -> float:
        """Free run (m) behind the rear edge along the body's −x axis, per the map."""
        x, y = self._rear_m(pose)
        return self.grid.distance_along(x, y, pose.theta_rad + math.pi, self.params.look_m)

    def _back_off_over(self, t_s: float, pose: Pose) -> bool:
        p, start = self.params, self._from
        backed = math.hypot(pose.x_m - start.x_m, pose.y_m - start.y_m)
        return (backed >= p.back_m or t_s - self._since_s >= p.back_max_s
                or self._rear_free_m(pose) < p.rear_free_m or self._off_trail(pose))

    def _choose_direction(self, pose: Pose, goal: tuple[float, float]) -> None:
        p = self.params
        headings = pose.theta_rad + np.arange(p.directions) * (2.0 * math.pi / p.directions)
        free = self.grid.distances_along(pose.x_m, pose.y_m, headings, p.look_m)
        bearing = math.atan2(goal[1] - pose.y_m, goal[0] - pose.x_m)
        off_goal = angle_apart(headings, bearing)
        # longest free run first, then nearest the goal bearing
        best = np.lexsort((off_goal, -free))[0]
        self.target_rad = wrap_angle(float(headings[best]))
        turn = wrap_angle(self.target_rad - pose.theta_rad)
        self.side = 1 if turn < 0.0 else -1

    def _side_gap_m(self, pose: Pose) -> float:
        """Free run (m) from the body's side edge on the followed side, per the map."""
        g = self.geometry
        half_w = g.footprint_width_m / 2.0
        return self.grid.distance_along(pose.x_m, pose.y_m,
                                        pose.theta_rad + self.side * math.pi / 2.0,
                                        half_w + self.params.look_m) - half_w

    def _follow(self, t_s: float, pose: Pose) -> tuple[float, float]:
        p, g = self.params, self.geometry
        front_edge = g.footprint_offset_m + g.footprint_length_m / 2.0
        ahead = self.grid.distance_along(pose.x_m, pose.y_m, pose.theta_rad,
                                         front_edge + p.look_m) - front_edge
        if ahead < p.front_stop_m:
            self._boundary_s = t_s
            return g.wheels(0.0, -self.side * p.turn_radps)
        gap = self._side_gap_m(pose)
        if gap <= p.lost_m:
            self._boundary_s = t_s
        else:
            # the boundary fell away: swing round towards it
            return g.wheels(p.follow_mps, self.side * p.turn_radps)
        omega = self.side * p.follow_gain * (gap - p.follow_gap_m)
        omega = max(-p.turn_radps, min(p.turn_radps, omega))
        return g.wheels(p.follow_mps, omega)

    def _follow_over(self, t_s: float, pose: Pose, goal: tuple[float, float]) -> bool:
        p = self.params
        if t_s - self._since_s >= p.follow_max_s or t_s - self._boundary_s >= p.lost_max_s:
            return True
        distance = math.hypot(goal[0] - pose.x_m, goal[1] - pose.y_m)
        if distance >= self._start_goal_m:
            return False
        bearing = math.atan2(goal[1] - pose.y_m, goal[0] - pose.x_m)
        need = min(distance, p.goal_free_m)
        return self.grid.distance_along(pose.x_m, pose.y_m, bearing, need) >= need
