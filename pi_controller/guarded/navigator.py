"""The ``guarded`` navigator, and the governor beneath any other policy.

:class:`Guard` keeps the memory and the safety governor of a run: every frame it feeds the
ranges and the pose into the evidence grid (moving the map with the estimate when the pose
jumps further than the vehicle could have moved, as after an estimate correction) and governs
the wheel command against it.

:class:`GuardedNavigator` (``guarded``) drives to a list of waypoints, with, in order of
precedence each cycle:

1. the goal reached (within ``goal_tolerance_m`` of the last waypoint) or the time limit: stop;
2. **yield** while a mover closes in (:mod:`~pi_controller.guarded.movers`) and for
   ``yield_hold_s`` after: back off from one closing head-on in the front cone, stand still for
   one crossing a side cone (it passes ahead of the body);
3. **recover** while an escape runs (:mod:`~pi_controller.guarded.escape`); one the
   governor has held stopped for ``held_restart_s`` starts afresh (back off, a new freest
   direction), since what it asks for is not safe where it is;
4. **seek** the route's aim (:mod:`~pi_controller.guarded.route`: the goal, or, on a detour
   the route may start after the stuck watch has fired, a point on the way round what the
   vehicle remembers) by the map's vector-field-histogram steering
   (:mod:`~pi_controller.guarded.steering`): ``tr`` mode when heading for the aim's bearing,
   ``oa`` when detouring. A recovery that has backed off hands over to a detour at once.

The governor (:mod:`~pi_controller.guarded.governor`) checks whatever was chosen. The stuck
detector watches the governed commands and the way made good along the route while seeking;
when it fires, an escape starts.

Why the map's steering rather than the thesis' fuzzy navigator as the base: its OA-FIS reads
the three ranges of this frame only, so it turns back into an obstacle the moment that has
left a cone, and its rule base cannot use what the map remembers beside and behind the body.
The histogram steering reads the map itself, the governor then needs to intervene rarely, and
the thesis' navigators keep running under the governor as an option (:class:`Governed`).

:class:`Governed` puts the same guard beneath any :class:`~pi_controller.control.policy.Policy`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pi_controller.control.policy import Decision, Mode, Policy, Ranges
from pi_controller.estimation.estimator import Pose
from pi_controller.guarded.escape import Escape, EscapeParams, Phase
from pi_controller.guarded.evidence_grid import EvidenceGrid, GridParams
from pi_controller.guarded.geometry import VehicleGeometry
from pi_controller.guarded.governor import Action, Governor, GovernorParams, Verdict
from pi_controller.guarded.movers import MoverParams, MoverWatch, Threat
from pi_controller.guarded.pings import PingFilter
from pi_controller.guarded.route import Route, RouteParams
from pi_controller.guarded.steering import Steering, SteeringParams
from pi_controller.guarded.stuck import StuckDetector, StuckParams, StuckReason
from pi_controller.guarded.trail import Trail

MAP_SUMMARY_RADIUS_M = 1.0
MAP_SUMMARY_POINTS = 48
_JUMP_SLACK_M = 0.05
_JUMP_SLACK_RAD = 0.2


@dataclass(frozen=True, slots=True)
class GuardParams:
    """Settings of the memory and the governor."""

    grid: GridParams = field(default_factory=GridParams)
    governor: GovernorParams = field(default_factory=GovernorParams)


class Guard:
    """The evidence grid and the governor of one run."""

    def __init__(self, geometry: VehicleGeometry, params: GuardParams | None = None) -> None:
        self.geometry = geometry
        self.params = params or GuardParams()
        self.grid = EvidenceGrid(geometry, self.params.grid)
        self.governor = Governor(geometry, self.grid, self.params.governor)
        self.rebases = 0
        self._last: tuple[float, Pose] | None = None
        self._pings = PingFilter(len(geometry.rangers), geometry.sweep_period_s)

    def observe(self, t_s: float, pose: Pose, ranges: Ranges) -> tuple[float | None, ...]:
        """Take one frame into the map (its new pings only: a held repeat was taken where
        the vehicle was at its ping); the readings in mount order (m, ``None`` = no echo)."""
        if self._last is not None and self._jumped(t_s, pose):
            self.grid.rebase(self._last[1], pose)
            self.rebases += 1
        self._last = (t_s, pose)
        readings = tuple(getattr(ranges, f"{m.name}_m") for m in self.geometry.rangers)
        self.grid.update(t_s, pose, readings, self._pings.fresh(t_s, readings))
        return readings

    def _jumped(self, t_s: float, pose: Pose) -> bool:
        """True if the pose moved further since the last frame than the vehicle can."""
        g = self.geometry
        last_t, last = self._last
        dt = max(0.0, t_s - last_t)
        top = g.max_wheel_speed_radps * g.wheel_radius_m
        top_yaw = top / g.half_track_m
        moved = math.hypot(pose.x_m - last.x_m, pose.y_m - last.y_m)
        turned = abs(math.remainder(pose.theta_rad - last.theta_rad, 2.0 * math.pi))
        return moved > top * dt + _JUMP_SLACK_M or turned > top_yaw * dt + _JUMP_SLACK_RAD

    def govern(self, pose: Pose, wr_radps: float, wl_radps: float) -> Verdict:
        """The governed command for a request (rad/s) at ``pose``."""
        return self.governor.govern(pose, wr_radps, wl_radps)

    def summary(self, pose: Pose) -> list[list[float]]:
        """The occupied cells within 1 m of the body, nearest first, at most 48, as world
        [x, y] rounded to the centimetre: the map's part of a field-log record."""
        points = self.grid.occupied_points(pose.x_m, pose.y_m, MAP_SUMMARY_RADIUS_M)
        if len(points) == 0:
            return []
        d = (points[:, 0] - pose.x_m) ** 2 + (points[:, 1] - pose.y_m) ** 2
        keep = np.nonzero(d <= MAP_SUMMARY_RADIUS_M ** 2)[0]
        nearest = points[keep[d[keep].argsort(kind="stable")[:MAP_SUMMARY_POINTS]]]
        return np.round(nearest, 2).tolist()


@dataclass(frozen=True, slots=True)
class GovernedDecision(Decision):
    """A decision under the governor: the command sent, the request, what the governor did,
    its running count of interventions and the map near the body."""

    request: tuple[float, float] = (0.0, 0.0)   # (right, left) asked for, rad/s
    action: Action = Action.PASS
    interventions: int = 0
    clearance_m: float = math.inf               # smallest clearance of the rollout, m
    map_near: tuple[tuple[float, float], ...] = ()
    inner: dict[str, Any] = field(default_factory=dict)

    def record(self) -> dict[str, Any]:
        """The inner policy's record with the governed command and the governor's part."""
        out = dict(self.inner)
        out.update(super(GovernedDecision, self).record())
        clearance = self.clearance_m if math.isfinite(self.clearance_m) else None
        out["guard"] = {"request": list(self.request), "action": self.action.value,
                        "interventions": self.interventions, "clearance": clearance,
                        "map": [list(p) for p in self.map_near]}
        return out


def _governed(guard: Guard, pose: Pose, mode: Mode, wr_radps: float, wl_radps: float,
              inner: dict[str, Any], **extra: Any) -> dict[str, Any]:
    """The fields of a governed decision for a request in ``mode`` (final modes stop)."""
    if mode.final:
        verdict = Verdict(0.0, 0.0, Action.PASS, math.inf, 0.0)
    else:
        verdict = guard.govern(pose, wr_radps, wl_radps)
    return dict(wr_radps=verdict.wr_radps, wl_radps=verdict.wl_radps, mode=mode,
                request=(wr_radps, wl_radps), action=verdict.action,
                interventions=guard.governor.interventions, clearance_m=verdict.clearance_m,
                map_near=tuple(map(tuple, guard.summary(pose))), inner=inner, **extra)


class Governed:
    """Any policy with the guard beneath it: the same decisions, never a command into what
    the map holds."""

    def __init__(self, policy: Policy, guard: Guard) -> None:
        self.policy = policy
        self.guard = guard

    def step(self, t_s: float, pose: Pose, ranges: Ranges) -> GovernedDecision:
        """The inner policy's decision for this frame, governed."""
        self.guard.observe(t_s, pose, ranges)
        decision = self.policy.step(t_s, pose, ranges)
        return GovernedDecision(**_governed(self.guard, pose, decision.mode,
                                            decision.wr_radps, decision.wl_radps,
                                            decision.record()))


@dataclass(frozen=True, slots=True)
class GuardedParams:
    """Settings of the guarded navigator (units in the names)."""

    goal_tolerance_m: float = 0.2
    time_limit_s: float = 300.0
    yield_hold_s: float = 0.6
    yield_back_mps: float = 0.2
    held_restart_s: float = 1.0
    guard: GuardParams = field(default_factory=GuardParams)
    steering: SteeringParams = field(default_factory=SteeringParams)
    route: RouteParams = field(default_factory=RouteParams)
    movers: MoverParams = field(default_factory=MoverParams)
    stuck: StuckParams = field(default_factory=StuckParams)
    escape: EscapeParams = field(default_factory=EscapeParams)


@dataclass(frozen=True, slots=True)
class GuardedDecision(GovernedDecision):
    """The guarded navigator's decision: the governed command and what led to it."""

    waypoint: int = 0
    goal_distance_m: float = 0.0
    recovery: str = "done"                     # the escape's phase
    stuck: StuckReason | None = None           # set on the cycle the detector fired
    threat: Threat | None = None
    recoveries: int = 0                        # recoveries started so far in the run
    aim: tuple[float, float] | None = None     # the route's aim while seeking (world, m)

    def record(self) -> dict[str, Any]:
        """The field-log record: mode, wheels, the guard's part and the navigator's state."""
        out = super(GuardedDecision, self).record()
        threat = self.threat
        out.update({
            "waypoint": self.waypoint, "goal_distance": self.goal_distance_m,
            "recovery": self.recovery, "recoveries": self.recoveries,
            "aim": None if self.aim is None else [round(a, 2) for a in self.aim],
            "stuck": self.stuck.value if self.stuck else None,
            "threat": None if threat is None else {
                "ranger": threat.ranger, "range": threat.range_m,
                "closing": threat.closing_mps, "ttc": threat.ttc_s},
        })
        return out


class GuardedNavigator:
    """The ``guarded`` navigator of one run (see the module docstring)."""

    name = "guarded"

    def __init__(self, geometry: VehicleGeometry, waypoints: list[tuple[float, float]],
                 params: GuardedParams | None = None) -> None:
        if not waypoints:
            raise ValueError("a navigator needs at least one waypoint")
        self.geometry = geometry
        self.waypoints = list(waypoints)
        self.params = params or GuardedParams()
        p = self.params
        self.guard = Guard(geometry, p.guard)
        self.steering = Steering(geometry, self.guard.grid, p.steering)
        self.route = Route(geometry, self.guard.grid, p.route)
        self.movers = MoverWatch(geometry, p.movers)
        self.stuck = StuckDetector(p.stuck)
        self.trail = Trail()
        self.escape = Escape(geometry, self.guard.grid, self.trail, p.escape)
        self.index = 0
        self.recoveries = 0
        self._start_s: float | None = None
        self._done: Mode | None = None
        self._yield_until_s = -math.inf
        self._yield_back = False
        self._held_since_s = -math.inf
        self._last_xy: tuple[float, float] | None = None
        self._to_go_m = 0.0   # the way still to go, as the route made good so far (m)
        self._aim: tuple[float, float] | None = None

    def step(self, t_s: float, pose: Pose, ranges: Ranges) -> GuardedDecision:
        """The governed command for the frame at ``t_s`` (s)."""
        p = self.params
        if self._start_s is None:
            self._start_s = t_s
            self.stuck.restart(t_s)
        rebases = self.guard.rebases
        readings = self.guard.observe(t_s, pose, ranges)
        if self.guard.rebases != rebases:
            self.trail.clear()
            self.route.reset()
        self.trail.add(pose)
        threat = self.movers.update(t_s, pose, readings)
        goal, distance = self._goal(t_s, pose)
        self.route.update(t_s, pose, goal)
        if self._done is None and distance < p.goal_tolerance_m:
            self._done = Mode.GOAL
        elif self._done is None and t_s - self._start_s > p.time_limit_s:
            self._done = Mode.GAVE_UP
        fired: StuckReason | None = None
        self._aim = None
        if threat is not None:
            self._yield_until_s = t_s + p.yield_hold_s
            self._yield_back = threat.ranger == "front"
        if self._done is not None:
            mode, (wr, wl) = self._done, (0.0, 0.0)
        elif t_s < self._yield_until_s:
            mode = Mode.YIELD
            wr, wl = self.geometry.wheels(-p.yield_back_mps if self._yield_back else 0.0, 0.0)
            self.stuck.restart(t_s)
        elif self.escape.active:
            mode = Mode.RECOVER
            wr, wl = self.escape.step(t_s, pose, goal)
            if self.route.detour and self.escape.phase is not Phase.BACK_OFF:
                self.escape.stop(t_s, pose)   # backed off: the route knows the way round
            if not self.escape.active:
                self.stuck.restart(t_s)
                mode, (wr, wl) = self._seek(pose, goal)
        else:
            mode, (wr, wl) = self._seek(pose, goal)
        fields = _governed(self.guard, pose, mode, wr, wl, {})
        if mode is Mode.RECOVER and fields["action"] is Action.STOP:
            if t_s - self._held_since_s >= p.held_restart_s:
                self.escape.start(t_s, pose, distance)
                self.recoveries += 1
                self._held_since_s = t_s
        else:
            self._held_since_s = t_s
        if self._last_xy is not None:
            self._to_go_m -= self.route.gain(self._last_xy, (pose.x_m, pose.y_m))
        self._last_xy = (pose.x_m, pose.y_m)
        if mode in (Mode.TARGET, Mode.AVOID):
            fired = self.stuck.update(t_s, self._to_go_m, fields["wr_radps"],
                                      fields["wl_radps"])
            if fired is not None:
                self.escape.start(t_s, pose, distance)
                self.recoveries += 1
                self.route.arm(t_s)
        return GuardedDecision(**fields, waypoint=self.index, goal_distance_m=distance,
                               recovery=self.escape.phase.value, stuck=fired, threat=threat,
                               recoveries=self.recoveries, aim=self._aim)

    def _goal(self, t_s: float, pose: Pose) -> tuple[tuple[float, float], float]:
        """The waypoint being driven to (advancing past reached ones) and its distance, m."""
        tolerance = self.params.goal_tolerance_m
        while True:
            goal = self.waypoints[self.index]
            distance = math.hypot(goal[0] - pose.x_m, goal[1] - pose.y_m)
            if distance >= tolerance or self.index == len(self.waypoints) - 1:
                return goal, distance
            self.index += 1
            self.stuck.restart(t_s)

    def _seek(self, pose: Pose, goal: tuple[float, float]) -> tuple[Mode, tuple[float, float]]:
        self._aim = self.route.aim(pose)
        heading = self.steering.steer(pose, goal, self._aim)
        mode = Mode.AVOID if heading.detour else Mode.TARGET
        return mode, (heading.wr_radps, heading.wl_radps)
