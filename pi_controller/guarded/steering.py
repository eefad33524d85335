"""Goal seeking on the evidence grid: a vector-field-histogram steering law.

In the spirit of Borenstein and Koren's VFH+: the occupied cells within ``look_m`` of the axle
are binned by world bearing into ``sectors`` sectors, each cell widened by the angle under which
it would touch the body's side, γ = asin((w/2 + ``pass_margin_m``) / d) for a cell d metres
away (w the footprint width). A sector's *free run* is the distance to the nearest cell that
blocks it, less the reach of the body's front. "The goal" here is the aim the route gives
(:mod:`~pi_controller.guarded.route`: the goal itself, or a point on the way round a trap);
only the slow-down near the goal reads the goal's own distance. The direction driven to is the
free sector (free run at least ``min(aim distance, free_need_m)``) nearest its bearing, with a small
preference (``turn_weight``) for the current heading; when no sector is free, the one with the
longest free run. (VFH+'s third term, a preference for the direction chosen the cycle before,
was tried and left out: it kept the vehicle on a committed detour into the path of movers in
three of the four ch. 6 scenarios, and so did keeping to a detour's side outright.) What it is
for, not dithering between the two ways round an obstacle straight ahead, is kept by a weaker
rule: once a detour has taken one side of the goal bearing, the other side's best sector is
taken only if it costs ``side_hysteresis_rad`` less than the best free one on the kept side
within ``side_keep_rad`` of the goal bearing (a wider detour may change sides freely); the side
is forgotten when the goal sector is free.

The geometry of every cell offset around the vehicle's cell is worked out once (a table of
sectors × offsets); each cycle only gathers the columns of the occupied cells.

In a cramped place no sector may have ``free_need_m`` of free run; the choice among the longest
free runs then jumps from cycle to cycle. So the need steps down through ``need_shares`` of
``free_need_m`` until some sector within ``ahead_rad`` of the goal bearing is free at that need
(open fields keep the full need; a small room gets the share that fits it).

The command follows the direction with a proportional yaw rate (``turn_gain`` per radian,
at most ``max_turn_radps``), turns in place beyond ``spin_rad`` of heading error, and slows
down with the heading error (cos²), with the free run ahead (full ``cruise_mps`` at
``slow_m`` beyond ``stop_m``) and near the goal (``approach_gain`` × distance, m/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pi_controller.estimation.estimator import Pose, wrap_angle
from pi_controller.guarded.evidence_grid import EvidenceGrid
from pi_controller.guarded.geometry import VehicleGeometry


@dataclass(frozen=True, slots=True)
class SteeringParams:
    """Settings of the steering law (units in the names)."""

    cruise_mps: float = 0.628
    look_m: float = 1.5
    sectors: int = 48
    pass_margin_m: float = 0.08
    free_need_m: float = 1.2
    turn_weight: float = 0.2
    turn_gain: float = 3.0
    max_turn_radps: float = 2.5
    spin_rad: float = math.radians(60.0)
    stop_m: float = 0.1
    slow_m: float = 0.6
    approach_gain: float = 0.8
    side_hysteresis_rad: float = math.radians(30.0)
    side_keep_rad: float = math.radians(60.0)
    need_shares: tuple[float, ...] = (1.0, 0.75, 0.5, 0.35)
    ahead_rad: float = math.radians(90.0)


@dataclass(frozen=True, slots=True)
class Heading:
    """The steering's choice for one cycle."""

    direction_rad: float   # world direction chosen, rad
    goal_rad: float        # world bearing of the aim (the goal, or the route's way point), rad
    free_m: float          # free run along the chosen direction, m
    detour: bool           # the direction is not the goal bearing's sector
    wr_radps: float
    wl_radps: float


class Steering:
    """The steering law over one vehicle's geometry and map (see the module docstring)."""

    def __init__(self, geometry: VehicleGeometry, grid: EvidenceGrid,
                 params: SteeringParams | None = None) -> None:
        self.geometry = geometry
        self.grid = grid
        self.params = params or SteeringParams()
        p = self.params
        self._width = 2.0 * math.pi / p.sectors
        self._centres = np.arange(p.sectors) * self._width - math.pi
        self._front_m = geometry.footprint_offset_m + geometry.footprint_length_m / 2.0
        self._reach_cells = math.ceil(p.look_m / grid.params.cell_m)
        self._blocking = self._blocking_table()
        self._needs = np.array([share * p.free_need_m for share in p.need_shares])
        self._side = 0.0  # the side of the goal bearing a detour keeps to: +1 left, −1 right

    def _blocking_table(self) -> np.ndarray:
        """Free run (m) each cell offset from the vehicle's cell leaves each sector, if
        occupied: offsets × sectors (one offset's sectors side by side in memory, so a cycle
        reads a few cache lines per occupied cell), ``inf`` where the offset does not block
        the sector. The offsets (di, dj) within ``look_m`` are numbered
        (di + n)(2n + 1) + (dj + n)."""
        p, g, c, n = self.params, self.geometry, self.grid.params.cell_m, self._reach_cells
        di, dj = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1), indexing="ij")
        dx, dy = (di * c).ravel(), (dj * c).ravel()
        d = np.hypot(dx, dy)
        with np.errstate(divide="ignore"):
            widen = np.arcsin(np.minimum(1.0, (g.footprint_width_m / 2.0 + p.pass_margin_m)
                                         / d)) + self._width / 2.0
        blocked = angle_apart(self._centres[:, None], np.arctan2(dy, dx)[None, :]) <= widen
        blocked &= ((d > 0.0) & (d <= p.look_m))[None, :]
        run = np.maximum(d - self._front_m, 0.0)
        return np.ascontiguousarray(np.where(blocked, run[None, :], np.inf).T, dtype=np.float32)

    def free_runs(self, pose: Pose) -> np.ndarray:
        """Free run (m) of every sector (centres from −π in steps of 2π / sectors), taking the
        vehicle at the centre of its cell and each occupied cell at its centre."""
        p, n = self.params, self._reach_cells
        cells = self.grid.occupied_cells(pose.x_m, pose.y_m, p.look_m)
        free = np.full(p.sectors, p.look_m)
        if len(cells) == 0:
            return free
        offsets = cells - self.grid.index(pose.x_m, pose.y_m)
        near = np.abs(offsets) <= n
        inside = near[:, 0] & near[:, 1]
        if not inside.any():
            return free
        offsets = offsets[inside]
        columns = offsets[:, 0] * (2 * n + 1) + offsets[:, 1] + (n * (2 * n + 1) + n)
        return np.minimum(free, self._blocking[columns].min(axis=0))

    def steer(self, pose: Pose, goal: tuple[float, float],
              aim: tuple[float, float] | None = None) -> Heading:
        """The command (right, left rad/s) from ``pose`` towards ``aim`` (world, m; the
        route's way point, :mod:`~pi_controller.guarded.route`), slowing down for ``goal``
        (world, m); ``aim`` defaults to the goal."""
        p, g = self.params, self.geometry
        aim = goal if aim is None else aim
        goal_distance = math.hypot(goal[0] - pose.x_m, goal[1] - pose.y_m)
        aim_distance = math.hypot(aim[0] - pose.x_m, aim[1] - pose.y_m)
        goal_rad = math.atan2(aim[1] - pose.y_m, aim[0] - pose.x_m)
        free = self.free_runs(pose)
        off_goal = angle_apart(self._centres, goal_rad)
        off_heading = angle_apart(self._centres, pose.theta_rad)
        # the open sectors at each need at once; the first need with one ahead (else the last)
        opens = free >= np.minimum(aim_distance, self._needs)[:, None]
        ahead_open = (opens & (off_goal <= p.ahead_rad)).any(axis=1)
        open_ = opens[int(np.argmax(ahead_open)) if ahead_open.any() else -1]
        goal_sector = int(np.argmin(off_goal))
        if open_[goal_sector]:
            self._side = 0.0
        if open_.any():
            cost = off_goal + p.turn_weight * off_heading
            best = int(np.argmin(np.where(open_, cost, np.inf)))
            if self._side or best != goal_sector:
                side = np.sign(wrap_angle_array(self._centres - goal_rad))
                if self._side:
                    kept = open_ & (side == self._side) & (off_goal <= p.side_keep_rad)
                    if kept.any():
                        on_side = int(np.argmin(np.where(kept, cost, np.inf)))
                        if cost[on_side] <= cost[best] + p.side_hysteresis_rad:
                            best = on_side
                if best != goal_sector:
                    self._side = float(side[best])
        else:
            best = int(np.argmax(free))
        direction = goal_rad if best == goal_sector else float(self._centres[best])
        error = wrap_angle(direction - pose.theta_rad)
        ahead = float(free[int(np.argmin(off_heading))])
        omega = max(-p.max_turn_radps, min(p.max_turn_radps, p.turn_gain * error))
        if abs(error) > p.spin_rad:
            v = 0.0
        else:
            room = min(1.0, max(0.0, (ahead - p.stop_m) / p.slow_m))
            v = min(p.cruise_mps * math.cos(error) ** 2 * room, p.approach_gain * goal_distance)
        wr, wl = g.wheels(v, omega)
        top = p.cruise_mps / g.wheel_radius_m
        peak = max(abs(wr), abs(wl))
        if peak > top:
            wr, wl = wr * top / peak, wl * top / peak
        return Heading(direction, goal_rad, float(free[best]), best != goal_sector, wr, wl)


def wrap_angle_array(a_rad: np.ndarray) -> np.ndarray:
    """Angles wrapped to [−π, π), radians, element-wise."""
    return np.mod(a_rad + math.pi, 2.0 * math.pi) - math.pi


def angle_apart(a_rad: np.ndarray | float, b_rad: np.ndarray | float) -> np.ndarray:
    """|a − b| wrapped to [0, π], radians, element-wise."""
    return np.abs(np.mod(np.subtract(a_rad, b_rad) + math.pi, 2.0 * math.pi) - math.pi)
