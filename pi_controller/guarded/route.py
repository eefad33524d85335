"""A route to the goal over what the vehicle remembers: a cost-to-go field, kept by value
iteration, and the aim point it gives the steering.

The steering (:mod:`~pi_controller.guarded.steering`) looks 1.5 m around the body and heads
for the goal bearing; alone it walks into a U open towards it, or into a pocket of clutter, and
circles there. The route looks over the whole remembered neighbourhood and says which way
round.

- **Memory.** A window of ``size_m`` × ``size_m`` in cells ``cell_m`` wide, aligned to
  multiples of ``cell_m`` in the odometry (world) frame and kept centred on the vehicle (it
  shifts by whole cells once the vehicle is ``recentre_m`` from its centre). A cell is
  *remembered* for ``memory_s`` after the evidence grid last held an occupied cell in it,
  longer than the grid's own decay, so the walls of a trap still count after the vehicle has
  turned its back on them; a remembered cell the body passes over is forgotten (nothing solid
  is where the vehicle is), and so is one the sound of a return passed through (the grid's
  cells before the return's arc, :meth:`EvidenceGrid.take_passed`): what moved away is
  forgotten once a cone hears past where it was. "No echo" forgets nothing here: a wall at a
  slant gives it too, and the walls of a trap are what the memory is for. A cell the axle
  has been in within ``memory_s`` is *driven*: the body fitted there.
- **Cost.** Crossing a cell costs its width times ``1 + near_cost · (1 − d / near_m)`` within
  ``near_m`` of a remembered cell (d the chessboard distance between centres, the larger of
  the two axis offsets: cheap to grow, and a little wider than round), and ``blocked_cost`` times
  its width within ``block_m`` (the body's half-width: its axle there would put it on the
  cell). Every cost is finite: a gap the map's 15° arcs have smeared shut is still a way, only
  a dear one; the governor and the steering decide whether the body fits. What the vehicle has
  never seen is free (the free-space assumption of incremental planners). A driven cell costs
  its width alone and is never blocked, whatever is remembered near it: the way the body came
  in stays a way out. Without that, a dead end whose smeared walls put every cell of it within
  the half-width of a wall is as dear to leave as to break through its end wall, and the
  field points at the wall.
- **Cost to go.** ``V`` (m of weighted way) obeys V(cell) = min over its 8 neighbours of
  V(neighbour) + step · cost(cell), V(goal cell) = 0, and outside the window the straight-line
  distance to the goal. ``sweeps_per_cycle`` Jacobi sweeps of that equation run each cycle
  (one: the field's changes travel 5 m/s, eight times the cruise speed),
  from the last cycle's field: the field follows the map with a lag of about one cell per
  sweep, it rises where a new wall cuts a way as surely as it falls where one opens (each sweep
  recomputes every cell from its neighbours alone), and a cycle costs the same whatever the
  map.
- **Aim.** The goal itself, unless the vehicle is on a detour. Detours start only within
  ``armed_s`` of :meth:`Route.arm` (the stuck watch has fired: the steering alone has failed
  here; started unprompted, a detour round the smeared arcs of a small room or round where a
  mover was costs more than it saves): one starts when the straight segment to the goal crosses
  a cell within ``block_m`` of a remembered one and, priced cell by cell at the same costs, is
  dearer than ``detour_share`` times the field's best way plus ``detour_extra_m`` (a trap, a
  wall across, a pocket of clutter: while the straight way is about as good as any, even through
  a crowded small room, the steering passes what is in it, as without a route), and ends when it
  is back within ``leave_share`` times it plus ``leave_extra_m``. On a detour, from the
  vehicle's cell, steepest descent of V for up to ``aim_m``; the aim is the farthest of the
  descent's end (the goal if it reaches it), middle and first cell that the straight segment
  from the vehicle reaches without crossing a cell within ``block_m`` of a remembered one. An
  aim is held for ``aim_hold_s`` while it stays in sight and farther than ``aim_reached_m`` (the
  field moves a little every cycle; the steering should not chase it).

All positions are world frame, metres; times seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pi_controller.estimation.estimator import Pose
from pi_controller.guarded.evidence_grid import EvidenceGrid, shifted
from pi_controller.guarded.geometry import VehicleGeometry

_DIAGONAL = math.sqrt(2.0)
_NEIGHBOURS = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1))
"""The 8 neighbours (di, dj) of a cell."""


@dataclass(frozen=True, slots=True)
class RouteParams:
    """Settings of the route (units in the names; costs are dimensionless factors)."""

    size_m: float = 8.0
    cell_m: float = 0.1
    recentre_m: float = 1.0
    memory_s: float = 30.0
    near_m: float = 0.35
    near_cost: float = 3.0
    blocked_cost: float = 25.0
    sweeps_per_cycle: int = 1
    aim_m: float = 1.0
    aim_hold_s: float = 1.0
    aim_reached_m: float = 0.25
    armed_s: float = 30.0
    detour_share: float = 1.3
    detour_extra_m: float = 0.5
    leave_share: float = 1.1
    leave_extra_m: float = 0.2
    cost_period_s: float = 0.1

    def __post_init__(self) -> None:
        if not 0.0 < self.cell_m <= self.size_m / 8.0:
            raise ValueError(f"route: cell_m must be in (0, size_m / 8], got {self.cell_m}")
        if self.sweeps_per_cycle < 1 or self.memory_s <= 0.0 or self.aim_m <= 0.0:
            raise ValueError("route: sweeps_per_cycle ≥ 1, memory_s > 0 and aim_m > 0")


class Route:
    """The remembered map, cost-to-go field and aim of one run (see the module docstring)."""

    def __init__(self, geometry: VehicleGeometry, grid: EvidenceGrid,
                 params: RouteParams | None = None) -> None:
        self.geometry = geometry
        self.grid = grid
        self.params = params or RouteParams()
        p = self.params
        self.cells = round(p.size_m / p.cell_m)
        self.block_m = geometry.footprint_width_m / 2.0
        self._reach = math.floor(max(p.near_m, self.block_m) / p.cell_m)
        self._ratio = round(p.cell_m / grid.params.cell_m)
        if not math.isclose(self._ratio * grid.params.cell_m, p.cell_m) or self._ratio < 1:
            raise ValueError(f"route: cell_m ({p.cell_m} m) must be a whole number of the "
                             f"evidence grid's cells ({grid.params.cell_m} m)")
        n = self.cells
        self._seen_s = np.full((n, n), -math.inf)
        self._driven_s = np.full((n, n), -math.inf)
        self._value = np.zeros((n + 2, n + 2), dtype=np.float32)   # a ring outside the window
        self._step_cost = np.full((n, n), p.cell_m, dtype=np.float32)
        self._diagonal_cost = _DIAGONAL * self._step_cost
        self._side_buf = np.empty((n, n), dtype=np.float32)
        self._diagonal_buf = np.empty((n, n), dtype=np.float32)
        self._blocked = np.zeros((n, n), dtype=bool)
        self._cost_s = -math.inf
        self._recost_due = False
        self._goal: tuple[float, float] | None = None
        self.x0_m = 0.0
        self.y0_m = 0.0
        self._placed = False
        self.detour = False
        """True while the straight way is much dearer than the field's best one."""
        self._held: tuple[tuple[float, float], float] | None = None   # (aim, since when, s)
        self._t_s = 0.0
        self._armed_until_s = -math.inf
        self._unsettled = False

    # -- window -------------------------------------------------------------------------
    def _corner_for(self, x_m: float, y_m: float) -> tuple[float, float]:
        c = self.params.cell_m
        half = self.cells // 2
        return (math.floor(x_m / c) - half) * c, (math.floor(y_m / c) - half) * c

    def _follow(self, x_m: float, y_m: float) -> None:
        """Centre the window on the vehicle when it has left the middle ``recentre_m``."""
        c, half = self.params.cell_m, self.cells * self.params.cell_m / 2.0
        if self._placed and (abs(x_m - self.x0_m - half) <= self.params.recentre_m
                             and abs(y_m - self.y0_m - half) <= self.params.recentre_m):
            return
        x0, y0 = self._corner_for(x_m, y_m)
        if self._placed:
            di, dj = round((x0 - self.x0_m) / c), round((y0 - self.y0_m) / c)
            self._seen_s = shifted(self._seen_s, di, dj, -math.inf)
            self._driven_s = shifted(self._driven_s, di, dj, -math.inf)
            inner = shifted(self._value[1:-1, 1:-1], di, dj, math.nan)
        else:
            inner = np.full((self.cells, self.cells), math.nan)
        self.x0_m, self.y0_m, self._placed = x0, y0, True
        self._reset_value(inner)
        self._cost_s = -math.inf

    def _centres(self, lo: int, hi: int, origin_m: float) -> np.ndarray:
        return origin_m + (np.arange(lo, hi) + 0.5) * self.params.cell_m

    def _settle(self) -> None:
        """As many sweeps as the window is wide: the field priced from scratch (a new goal, a
        forgotten map), once, so that no cycle reads a half-made one."""
        for _ in range(self.cells):
            self._sweep()

    def _reset_value(self, inner: np.ndarray) -> None:
        """The field with the ring outside the window at the straight-line distance to the
        goal, and the cells of ``inner`` that are NaN (new to the window) at it too."""
        goal = self._goal or (0.0, 0.0)
        x = self._centres(-1, self.cells + 1, self.x0_m)
        y = self._centres(-1, self.cells + 1, self.y0_m)
        straight = np.hypot(x[:, None] - goal[0], y[None, :] - goal[1])
        inside = straight[1:-1, 1:-1]
        straight[1:-1, 1:-1] = np.where(np.isnan(inner), inside, inner)
        self._value = straight.astype(np.float32)
        self._unsettled = bool(np.isnan(inner).all())

    def index(self, x_m: float, y_m: float) -> tuple[int, int]:
        """The (i, j) cell of world point (``x_m``, ``y_m``) (may lie outside the window)."""
        c = self.params.cell_m
        return math.floor((x_m - self.x0_m) / c), math.floor((y_m - self.y0_m) / c)

    def _inside(self, i: int, j: int) -> bool:
        return 0 <= i < self.cells and 0 <= j < self.cells

    def reset(self) -> None:
        """Forget everything remembered (the estimate jumped: the map no longer matches)."""
        self._seen_s[:] = -math.inf
        self._driven_s[:] = -math.inf
        self.detour = False
        self._held = None
        if self._placed:
            self._reset_value(np.full((self.cells, self.cells), math.nan))
        self._cost_s = -math.inf

    # -- each cycle ---------------------------------------------------------------------
    def update(self, t_s: float, pose: Pose, goal: tuple[float, float]) -> None:
        """Take the map at ``t_s`` (s) with the vehicle at ``pose`` and the goal at ``goal``
        (world, m): mark the axle's cell driven, remember (every ``cost_period_s``), recost
        (the cycle after), sweep."""
        p = self.params
        self._t_s = t_s
        if goal != self._goal:
            self._goal = goal
            if self._placed:
                self._reset_value(np.full((self.cells, self.cells), math.nan))
        self._follow(pose.x_m, pose.y_m)
        i, j = self.index(pose.x_m, pose.y_m)
        if self._inside(i, j):
            self._driven_s[i, j] = t_s
        if t_s - self._cost_s >= p.cost_period_s:   # the two halves in different cycles
            self._remember(t_s, pose)
            self._cost_s = t_s
            self._recost_due = True
        elif self._recost_due:
            self._recost(t_s)
            self._recost_due = False
        if self._unsettled:
            self._settle()
            self._unsettled = False
        for _ in range(p.sweeps_per_cycle):
            self._sweep()
        self._track_detour(pose)

    def _remember(self, t_s: float, pose: Pose) -> None:
        """Forget the cells a return's sound passed through since the last time; stamp those
        holding occupied grid cells with ``t_s``; forget those whose centres lie within the
        body's half-width of the axle (the body is there)."""
        grid = self.grid
        i, j = self._from_grid(grid.take_passed())
        self._seen_s[i, j] = -math.inf
        half = self.cells * self.params.cell_m / 2.0
        i, j = self._from_grid(grid.occupied_cells(pose.x_m, pose.y_m, half))
        self._seen_s[i, j] = t_s
        body = self.geometry.footprint_width_m / 2.0
        ci, cj = self.index(pose.x_m, pose.y_m)
        reach = math.ceil(body / self.params.cell_m)
        i0, i1 = max(0, ci - reach), min(self.cells, ci + reach + 1)
        j0, j1 = max(0, cj - reach), min(self.cells, cj + reach + 1)
        if i0 < i1 and j0 < j1:
            dx = self._centres(i0, i1, self.x0_m) - pose.x_m
            dy = self._centres(j0, j1, self.y0_m) - pose.y_m
            under = np.hypot(dx[:, None], dy[None, :]) <= body
            self._seen_s[i0:i1, j0:j1][under] = -math.inf

    def _from_grid(self, cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The window's (i, j) of the evidence grid's cells (K × 2) that lie in it (both
        windows are aligned to multiples of the grid's cell, and a route cell is a whole
        number of grid cells: integer arithmetic)."""
        g = self.grid.params.cell_m
        off_i = round((self.grid.x0_m - self.x0_m) / g)
        off_j = round((self.grid.y0_m - self.y0_m) / g)
        i = (cells[:, 0] + off_i) // self._ratio
        j = (cells[:, 1] + off_j) // self._ratio
        keep = (i >= 0) & (i < self.cells) & (j >= 0) & (j < self.cells)
        return i[keep], j[keep]

    def remembered(self, t_s: float) -> np.ndarray:
        """Which cells of the window are remembered occupied at ``t_s`` (s), [i (x), j (y)]."""
        return t_s - self._seen_s < self.params.memory_s

    def _recost(self, t_s: float) -> None:
        """The step costs from what is remembered at ``t_s`` (s): the remembered cells grown
        one ring of 8 neighbours at a time (two passes of three-cell ORs, along i then j),
        so a cell k rings out lies k cells off in chessboard distance (the larger of the two
        axis offsets: cheap to grow, a little wider than round); each ring priced as the
        module docstring says, the nearest ring winning."""
        p, c = self.params, self.params.cell_m
        grown = self.remembered(t_s)
        cost = np.full(grown.shape, c, dtype=np.float32)
        self._blocked = np.zeros(grown.shape, dtype=bool)
        if grown.any():
            rings = [grown.copy()]
            along = np.empty_like(grown)
            for _ in range(self._reach):
                along[:] = grown
                along[1:] |= grown[:-1]
                along[:-1] |= grown[1:]
                grown[:] = along
                grown[:, 1:] |= along[:, :-1]
                grown[:, :-1] |= along[:, 1:]
                rings.append(grown.copy())
            for k in range(self._reach, -1, -1):          # farthest first: the nearest wins
                d = k * c
                if d <= self.block_m:
                    np.copyto(cost, c * p.blocked_cost, where=rings[k])
                    self._blocked |= rings[k]
                elif d < p.near_m:
                    np.copyto(cost, c * (1.0 + p.near_cost * (1.0 - d / p.near_m)),
                              where=rings[k])
        driven = t_s - self._driven_s < p.memory_s
        np.copyto(cost, c, where=driven)
        self._blocked &= ~driven
        self._step_cost = cost
        self._diagonal_cost = np.float32(_DIAGONAL) * cost

    def _sweep(self) -> None:
        """One Jacobi sweep of the cost-to-go equation over the window: the lowest of the
        four side neighbours plus a step, against the lowest diagonal one plus √2 steps."""
        v = self._value
        side, diagonal = self._side_buf, self._diagonal_buf
        np.minimum(v[2:, 1:-1], v[:-2, 1:-1], out=side)
        np.minimum(side, v[1:-1, 2:], out=side)
        np.minimum(side, v[1:-1, :-2], out=side)
        np.minimum(v[2:, 2:], v[2:, :-2], out=diagonal)
        np.minimum(diagonal, v[:-2, 2:], out=diagonal)
        np.minimum(diagonal, v[:-2, :-2], out=diagonal)
        side += self._step_cost
        diagonal += self._diagonal_cost
        np.minimum(side, diagonal, out=v[1:-1, 1:-1])
        gi, gj = self.index(*self._goal)
        if self._inside(gi, gj):
            v[gi + 1, gj + 1] = 0.0

    # -- aim ----------------------------------------------------------------------------
    def value_at(self, x_m: float, y_m: float) -> float:
        """Cost to go (m of weighted way) of the cell holding (``x_m``, ``y_m``); the straight
        distance to the goal outside the window."""
        i, j = self.index(x_m, y_m)
        if self._inside(i, j):
            return float(self._value[i + 1, j + 1])
        return math.hypot(self._goal[0] - x_m, self._goal[1] - y_m)

    def _track_detour(self, pose: Pose) -> None:
        """Start a detour when the straight way to the goal, priced cell by cell on the
        current costs, is dearer than ``detour_share`` × the field's best way +
        ``detour_extra_m``; end it when it is back within ``leave_share`` × it +
        ``leave_extra_m``."""
        p = self.params
        i, j = self.index(pose.x_m, pose.y_m)
        if not self._inside(i, j):
            self.detour = False
            return
        best = float(self._value[i + 1, j + 1])
        if self.detour:
            self.detour = self._straight_price(pose)[0] > p.leave_share * best + p.leave_extra_m
        elif self._t_s < self._armed_until_s:
            price, blocked = self._straight_price(pose)
            self.detour = blocked and price > p.detour_share * best + p.detour_extra_m

    def arm(self, t_s: float) -> None:
        """Allow detours to start for ``armed_s`` from ``t_s`` (s): the steering alone has
        just failed (the stuck watch fired)."""
        self._armed_until_s = t_s + self.params.armed_s

    def _straight_price(self, pose: Pose) -> tuple[float, bool]:
        """The price (m of weighted way) of the straight segment from the vehicle to the goal
        (each half-cell sample at the step cost of its cell, per metre; unit price outside
        the window), and whether it crosses a blocked cell."""
        c, n, cost = self.params.cell_m, self.cells, self._step_cost
        goal = self._goal
        dx, dy = goal[0] - pose.x_m, goal[1] - pose.y_m
        length = math.hypot(dx, dy)
        if length == 0.0:
            return 0.0, False
        step = c / 2.0
        s = np.arange(step / 2.0, length, step)
        i = np.floor((pose.x_m + s * (dx / length) - self.x0_m) / c).astype(np.intp)
        j = np.floor((pose.y_m + s * (dy / length) - self.y0_m) / c).astype(np.intp)
        inside = (i >= 0) & (i < n) & (j >= 0) & (j < n)
        i, j = i[inside], j[inside]
        priced = float(cost[i, j].sum()) * step / c
        return priced + (len(s) - len(i)) * step, bool(self._blocked[i, j].any())

    def gain(self, before: tuple[float, float], after: tuple[float, float]) -> float:
        """The way made good (m) moving from ``before`` to ``after`` (world, m): down the
        current field during a detour (a change of the field, a wall seen, is not a step
        backwards, only motion is), else towards the goal in a straight line."""
        if self.detour:
            return self.value_at(*before) - self.value_at(*after)
        goal = self._goal
        return (math.hypot(goal[0] - before[0], goal[1] - before[1])
                - math.hypot(goal[0] - after[0], goal[1] - after[1]))

    def aim(self, pose: Pose) -> tuple[float, float]:
        """The point (world, m) the steering should head for (see the module docstring)."""
        p = self.params
        if not self.detour:
            self._held = None
            return self._goal
        if self._held is not None:
            point, since = self._held
            if (self._t_s - since < p.aim_hold_s and self._clear(pose, point)
                    and math.hypot(point[0] - pose.x_m, point[1] - pose.y_m) > p.aim_reached_m):
                return point
        point = self._fresh_aim(pose)
        self._held = (point, self._t_s)
        return point

    def _fresh_aim(self, pose: Pose) -> tuple[float, float]:
        """The aim down the field from where the vehicle is now."""
        c = self.params.cell_m
        goal = self._goal
        i, j = self.index(pose.x_m, pose.y_m)
        gi, gj = self.index(*goal)
        path = self._descent(i, j, (gi, gj), math.ceil(self.params.aim_m / c))
        if not path:
            return goal
        i, j = path[-1]
        if (i, j) == (gi, gj) and self._clear(pose, goal):
            return goal
        # the farthest of the descent's end, middle and first cell in sight
        for cell in dict.fromkeys((path[-1], path[len(path) // 2], path[0])):
            point = self._centre(*cell)
            if self._clear(pose, point):
                return point
        return self._centre(*path[0])

    def _descent(self, i: int, j: int, goal: tuple[int, int], steps: int
                 ) -> list[tuple[int, int]]:
        """Up to ``steps`` cells of steepest descent of the field from cell (i, j), stopping
        at the goal's cell, at the window's edge or where nothing lower is next (read from
        the field around (i, j) once, as lists: a few Python reads per step)."""
        lo_i, lo_j = max(0, i - steps), max(0, j - steps)
        block = self._value[lo_i:i + steps + 3, lo_j:j + steps + 3].tolist()
        path: list[tuple[int, int]] = []
        while len(path) < steps and self._inside(i, j) and (i, j) != goal:
            row, col = i + 1 - lo_i, j + 1 - lo_j
            here = block[row][col]
            lowest, di, dj = min((block[row + di][col + dj], di, dj) for di, dj in _NEIGHBOURS)
            if not lowest < here:
                break
            i, j = i + di, j + dj
            path.append((i, j))
        return path

    def _centre(self, i: int, j: int) -> tuple[float, float]:
        c = self.params.cell_m
        return self.x0_m + (i + 0.5) * c, self.y0_m + (j + 0.5) * c

    def _clear(self, pose: Pose, point: tuple[float, float]) -> bool:
        """True if the straight segment from the vehicle to ``point`` crosses no blocked cell
        (sampled every half cell from one cell out: the vehicle's own cell does not count; a
        few samples, so plain Python beats array calls)."""
        c, n, blocked = self.params.cell_m, self.cells, self._blocked
        dx, dy = point[0] - pose.x_m, point[1] - pose.y_m
        length = math.hypot(dx, dy)
        if length < c:
            return True
        ux, uy = dx / length, dy / length
        s = c
        while s < length + c / 4.0:
            i = math.floor((pose.x_m + s * ux - self.x0_m) / c)
            j = math.floor((pose.y_m + s * uy - self.y0_m) / c)
            if 0 <= i < n and 0 <= j < n and blocked[i, j]:
                return False
            s += c / 2.0
        return True
