"""A bounded local evidence grid in the odometry (world) frame, histogram-grid style.

In the spirit of Borenstein and Koren's histogram grid: each cell holds a certainty value
(evidence that something solid is there, dimensionless, 0 … ``max_evidence``). Every ranger
reading updates the cells of its cone:

- a return at range R adds ``hit_evidence`` to every cell on the arc at R across the cone (the
  echo could have come from anywhere on it; repeated readings from other poses and the free-space
  clearing of the other cones narrow it down);
- the part of the cone nearer than the arc loses ``free_evidence`` (the sound went through);
- "no echo" says less near the body: a flat face turned more than the HC-SR04's visibility
  angle from the beam axis sends the sound away and is silent too (Leonard and Durrant-Whyte,
  *Directed Sonar Sensing for Mobile Robot Navigation*, 1992), and a few degrees of turn take
  a face heard at a slant past that angle. So a silent cone takes only ``no_echo_evidence``
  from the cells within ``no_echo_near_m`` of the ranger — a face heard there stays in the map
  while the body turns beside it — and ``free_evidence`` from the rest out to the ranger's
  maximum range, so what a mover left behind at a distance is forgotten at once;
- all evidence decays as ``exp(−Δt / decay_time_s)``, so what moved away unseen is forgotten;
- the cells under the body are emptied (nothing solid can be where the vehicle is).

A cell counts as occupied when its evidence is at least ``occupied_evidence``.

The grid is a rolling window ``size_m`` × ``size_m`` of square cells ``cell_m`` wide, aligned to
multiples of ``cell_m`` in the world frame, kept centred on the vehicle: once the vehicle is
more than ``recentre_m`` from the window's centre along x or y, the window shifts by whole cells
and keeps the cells that stay inside. Cell (i, j) covers x ∈ [x0 + i c, x0 + (i+1) c),
y ∈ [y0 + j c, y0 + (j+1) c), with (x0, y0) the window's corner, metres.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from pi_controller.estimation.estimator import Pose
from pi_controller.guarded.geometry import RangerMount, VehicleGeometry

PASSED_KEPT = 32
"""Returns whose passed-through cells are kept for :meth:`EvidenceGrid.take_passed` (the
newest; a ping every 30 ms fills it in about a second, so memory stays bounded when nobody
takes them)."""

OCCUPIED_LIST_M = 2.0
"""Half-side (m) of the square of occupied cells listed at once for the queries of a cycle."""


@dataclass(frozen=True, slots=True)
class GridParams:
    """Settings of the evidence grid (units in the names; evidence is dimensionless)."""

    size_m: float = 8.0
    cell_m: float = 0.05
    hit_evidence: float = 1.0
    free_evidence: float = 1.0
    max_evidence: float = 4.0
    occupied_evidence: float = 0.5
    decay_time_s: float = 6.0
    recentre_m: float = 1.0
    no_echo_evidence: float = 0.1
    no_echo_near_m: float = 1.0

    def __post_init__(self) -> None:
        if not 0.0 < self.cell_m <= self.size_m / 8.0:
            raise ValueError(f"evidence grid: cell_m must be in (0, size_m / 8], got {self.cell_m}")
        if not 0.0 < self.occupied_evidence <= self.hit_evidence <= self.max_evidence:
            raise ValueError("evidence grid: need 0 < occupied_evidence <= hit_evidence "
                             "<= max_evidence")
        if self.decay_time_s <= 0.0 or self.free_evidence < 0.0:
            raise ValueError("evidence grid: decay_time_s must be positive and free_evidence "
                             "not negative")
        if not 0.0 <= self.no_echo_evidence <= self.free_evidence or self.no_echo_near_m < 0.0:
            raise ValueError("evidence grid: need 0 <= no_echo_evidence <= free_evidence and "
                             "no_echo_near_m >= 0")


class _ConeTemplate:
    """Sample points covering one ranger's cone, in the body frame, sorted by range.

    Rings every 0.7 cell out to the maximum range; on each ring, points no more than 0.7 cell
    apart across the cone, so every cell the cone crosses gets at least one sample. Samples
    [0, ``near_end``) lie within ``near_m`` (m) of the ranger.
    """

    def __init__(self, mount: RangerMount, cell_m: float, near_m: float) -> None:
        step = 0.7 * cell_m
        rings = np.arange(step / 2.0, mount.max_range_m + step / 2.0, step)
        xs, ys, rs = [], [], []
        for r in rings:
            count = max(2, math.ceil(2.0 * mount.half_cone_rad * r / step) + 1)
            angles = mount.yaw_rad + np.linspace(-mount.half_cone_rad, mount.half_cone_rad, count)
            xs.append(mount.x_m + r * np.cos(angles))
            ys.append(mount.y_m + r * np.sin(angles))
            rs.append(np.full(count, r))
        self.x = np.concatenate(xs)
        self.y = np.concatenate(ys)
        self.r = np.concatenate(rs)
        self.near_end = int(np.searchsorted(self.r, near_m))
        self.step_m = step
        self.max_range_m = mount.max_range_m

    def split(self, range_m: float | None) -> tuple[int, int, int]:
        """Sample index bounds (free_end, arc_start, arc_end) for a reading: samples
        [0, free_end) are free, [arc_start, arc_end) lie on the arc of the return."""
        if range_m is None:
            return len(self.r), len(self.r), len(self.r)
        half = self.step_m / 2.0
        arc_start = int(np.searchsorted(self.r, range_m - half))
        arc_end = int(np.searchsorted(self.r, range_m + half))
        free_end = int(np.searchsorted(self.r, range_m - 2.0 * half))
        return free_end, arc_start, max(arc_end, arc_start + 1)


class _Listing:
    """The occupied cells listed at one version of the grid over a square of half-side
    ``half_m`` (m) around (``x_m``, ``y_m``) (world): centres (K × 2, m) and indices (K × 2),
    and each one's offset (m, the larger of |dx| and |dy|) from the last query's point."""

    __slots__ = ("cells", "half_m", "offset", "points", "query", "version", "x_m", "y_m")

    def __init__(self, version: int, x_m: float, y_m: float, half_m: float,
                 points: np.ndarray, cells: np.ndarray) -> None:
        self.version, self.x_m, self.y_m, self.half_m = version, x_m, y_m, half_m
        self.points, self.cells = points, cells
        self.query: tuple[float, float] | None = None
        self.offset = np.empty(0)


class EvidenceGrid:
    """The rolling evidence grid of one run (see the module docstring)."""

    def __init__(self, geometry: VehicleGeometry, params: GridParams | None = None) -> None:
        self.geometry = geometry
        self.params = params or GridParams()
        p = self.params
        self.cells = round(p.size_m / p.cell_m)
        self._evidence = np.zeros((self.cells, self.cells), dtype=np.float64)
        self._live = (0, 0, 0, 0)
        self._version = 0
        self._occupied: _Listing | None = None
        self.x0_m = 0.0
        self.y0_m = 0.0
        self._t_s: float | None = None
        self._cones = [_ConeTemplate(m, p.cell_m, p.no_echo_near_m) for m in geometry.rangers]
        self._passed: deque[np.ndarray] = deque(maxlen=PASSED_KEPT)
        self._decay_s = p.decay_time_s
        self._centre_on(0.0, 0.0)

    @property
    def evidence(self) -> np.ndarray:
        """Evidence per cell, indexed [i (x), j (y)] (read only: change it through the
        methods, which keep the occupied-cell list current)."""
        return self._evidence

    def _changed(self) -> None:
        self._version += 1

    def _extend_live(self, i0: int, i1: int, j0: int, j1: int) -> None:
        """Grow the live box (cells [i0, i1) × [j0, j1), outside which every cell is 0, so
        decay only has to scale it) to hold the given one."""
        a0, a1, b0, b1 = self._live
        if a0 >= a1 or b0 >= b1:
            self._live = (i0, i1, j0, j1)
        else:
            self._live = (min(a0, i0), max(a1, i1), min(b0, j0), max(b1, j1))

    def _bound_live(self) -> None:
        """Set the live box to the bounding box of the cells that are not 0."""
        rows = np.flatnonzero(self._evidence.any(axis=1))
        cols = np.flatnonzero(self._evidence.any(axis=0))
        if len(rows) == 0:
            self._live = (0, 0, 0, 0)
        else:
            self._live = (int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1)

    # -- window ---------------------------------------------------------------------------
    @property
    def centre(self) -> tuple[float, float]:
        """World position of the window's centre, m."""
        half = self.cells * self.params.cell_m / 2.0
        return self.x0_m + half, self.y0_m + half

    def _centre_on(self, x_m: float, y_m: float) -> None:
        c = self.params.cell_m
        half_cells = self.cells // 2
        self.x0_m = (math.floor(x_m / c) - half_cells) * c
        self.y0_m = (math.floor(y_m / c) - half_cells) * c

    def follow(self, x_m: float, y_m: float) -> None:
        """Shift the window (by whole cells, keeping the overlap) if the vehicle at
        (``x_m``, ``y_m``), world frame, is more than ``recentre_m`` from its centre."""
        cx, cy = self.centre
        if abs(x_m - cx) <= self.params.recentre_m and abs(y_m - cy) <= self.params.recentre_m:
            return
        c = self.params.cell_m
        old_x0, old_y0 = self.x0_m, self.y0_m
        self._centre_on(x_m, y_m)
        di = round((self.x0_m - old_x0) / c)
        dj = round((self.y0_m - old_y0) / c)
        self._evidence = shifted(self._evidence, di, dj)
        self._passed.clear()
        i0, i1, j0, j1 = self._live
        n = self.cells
        self._live = (max(0, i0 - di), min(n, i1 - di), max(0, j0 - dj), min(n, j1 - dj))
        self._changed()

    def reset(self) -> None:
        """Forget everything (the map no longer matches the estimate)."""
        self._evidence[:] = 0.0
        self._live = (0, 0, 0, 0)
        self._passed.clear()
        self._changed()

    def rebase(self, old: Pose, new: Pose) -> None:
        """The estimate jumped from ``old`` to ``new`` with the vehicle where it was: move the
        map rigidly with it, so what lay at some place relative to the body still does
        (nearest-cell resampling)."""
        c = self.params.cell_m
        dtheta = new.theta_rad - old.theta_rad
        cos_d, sin_d = math.cos(dtheta), math.sin(dtheta)
        old_grid, old_x0, old_y0 = self._evidence, self.x0_m, self.y0_m
        self._centre_on(new.x_m, new.y_m)
        ii, jj = np.indices(old_grid.shape)
        # centre of each new cell in the world, then back through the jump into the old map
        wx = self.x0_m + (ii + 0.5) * c - new.x_m
        wy = self.y0_m + (jj + 0.5) * c - new.y_m
        ox = old.x_m + cos_d * wx + sin_d * wy
        oy = old.y_m - sin_d * wx + cos_d * wy
        si = np.floor((ox - old_x0) / c).astype(np.intp)
        sj = np.floor((oy - old_y0) / c).astype(np.intp)
        inside = (si >= 0) & (si < self.cells) & (sj >= 0) & (sj < self.cells)
        resampled = np.zeros_like(old_grid)
        resampled[inside] = old_grid[si[inside], sj[inside]]
        self._evidence = resampled
        self._passed.clear()
        self._bound_live()
        self._changed()

    # -- updates --------------------------------------------------------------------------
    def update(self, t_s: float, pose: Pose, ranges: tuple[float | None, ...],
               fresh: tuple[bool, ...] | None = None) -> None:
        """Take one frame: decay to ``t_s`` (s), follow ``pose`` (world), insert each ranger's
        reading (m from the ranger along its axis, ``None`` = no echo, in mount order) — only
        those flagged in ``fresh`` when given (new pings, not held repeats) — and empty the
        cells under the body."""
        if len(ranges) != len(self._cones):
            raise ValueError(f"evidence grid: {len(ranges)} readings for "
                             f"{len(self._cones)} rangers")
        self.decay_to(t_s)
        self.follow(pose.x_m, pose.y_m)
        for k, (cone, reading) in enumerate(zip(self._cones, ranges, strict=True)):
            if fresh is None or fresh[k]:
                self._insert(cone, pose, reading)
        self.clear_footprint(pose)

    def decay_to(self, t_s: float) -> None:
        """Decay all evidence from the last update's time to ``t_s``, seconds."""
        if self._t_s is not None and t_s > self._t_s:
            i0, i1, j0, j1 = self._live  # every cell outside is 0 and stays so
            self._evidence[i0:i1, j0:j1] *= math.exp(-(t_s - self._t_s) / self._decay_s)
            self._changed()
        self._t_s = t_s if self._t_s is None else max(t_s, self._t_s)

    def _insert(self, cone: _ConeTemplate, pose: Pose, range_m: float | None) -> None:
        p = self.params
        free_end, arc_start, arc_end = cone.split(range_m)
        c, s = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
        end = max(free_end, arc_end if range_m is not None else 0)
        bx, by = cone.x[:end], cone.y[:end]
        # world position of each sample, both axes at once (row 0: x, row 1: y), then its cell
        xy = np.array([[pose.x_m], [pose.y_m]]) + np.array([[c], [s]]) * bx
        xy += np.array([[-s], [c]]) * by
        xy -= np.array([[self.x0_m], [self.y0_m]])
        xy /= p.cell_m
        ij = np.floor(xy).astype(np.intp)
        inside = (ij >= 0) & (ij < self.cells)
        inside = inside[0] & inside[1]
        flat = ij[0] * self.cells + ij[1]
        grid = self._evidence.reshape(-1)  # a view: the grid is always C-contiguous
        self._changed()
        if range_m is None:      # silence: the weaker loss near the ranger, then the full one
            near = cone.near_end
            cells = flat[:near][inside[:near]]
            grid[cells] = np.maximum(grid[cells] - p.no_echo_evidence, 0.0)
            cells = flat[near:free_end][inside[near:free_end]]
            grid[cells] = np.maximum(grid[cells] - p.free_evidence, 0.0)
        elif free_end:
            cells = flat[:free_end][inside[:free_end]]
            grid[cells] = np.maximum(grid[cells] - p.free_evidence, 0.0)
            self._passed.append(cells)
        if range_m is not None:
            keep = inside[arc_start:arc_end]
            cells = flat[arc_start:arc_end][keep]
            grid[cells] = np.minimum(grid[cells] + p.hit_evidence, p.max_evidence)
            if len(cells):
                arc = ij[:, arc_start:arc_end][:, keep]
                lo, hi = arc.min(axis=1), arc.max(axis=1)
                self._extend_live(int(lo[0]), int(hi[0]) + 1, int(lo[1]), int(hi[1]) + 1)

    def clear_footprint(self, pose: Pose) -> None:
        """Empty the cells whose centres lie under the body at ``pose`` (world frame)."""
        g, c = self.geometry, self.params.cell_m
        reach = g.circumradius_m
        i0, i1, j0, j1 = self._box(pose.x_m, pose.y_m, reach)
        if i0 >= i1 or j0 >= j1:
            return
        cx = self.x0_m + (np.arange(i0, i1) + 0.5) * c - pose.x_m
        cy = self.y0_m + (np.arange(j0, j1) + 0.5) * c - pose.y_m
        cos_t, sin_t = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
        bx = cos_t * cx[:, None] + sin_t * cy[None, :] - g.footprint_offset_m
        by = -sin_t * cx[:, None] + cos_t * cy[None, :]
        under = ((np.abs(bx) <= g.footprint_length_m / 2.0)
                 & (np.abs(by) <= g.footprint_width_m / 2.0))
        self._evidence[i0:i1, j0:j1][under] = 0.0
        self._changed()

    def add_evidence(self, x_m: float, y_m: float, evidence: float) -> None:
        """Add ``evidence`` to the cell holding world point (``x_m``, ``y_m``), capped; points
        outside the window are ignored (for maps built by hand, e.g. in tests and benchmarks)."""
        i, j = self.index(x_m, y_m)
        if 0 <= i < self.cells and 0 <= j < self.cells:
            self._evidence[i, j] = min(self._evidence[i, j] + evidence, self.params.max_evidence)
            self._extend_live(i, i + 1, j, j + 1)
            self._changed()

    def take_passed(self) -> np.ndarray:
        """The (i, j) cells (K × 2, a cell may repeat) that the sound of a return passed
        through (the cone before its arc) since the last call or the last shift of the window
        (at most the last ``PASSED_KEPT`` returns), then forgotten here: what a return shows
        free, unlike "no echo", which a wall at a slant also gives."""
        if not self._passed:
            return np.empty((0, 2), dtype=np.intp)
        flat = np.concatenate(self._passed)
        self._passed.clear()
        return np.stack(np.divmod(flat, self.cells), axis=1)

    # -- queries --------------------------------------------------------------------------
    def index(self, x_m: float, y_m: float) -> tuple[int, int]:
        """The (i, j) cell of world point (``x_m``, ``y_m``) (may lie outside the window)."""
        c = self.params.cell_m
        return math.floor((x_m - self.x0_m) / c), math.floor((y_m - self.y0_m) / c)

    def occupied(self, x_m: float, y_m: float) -> bool:
        """True if the cell holding world point (``x_m``, ``y_m``) is occupied."""
        i, j = self.index(x_m, y_m)
        inside = 0 <= i < self.cells and 0 <= j < self.cells
        return inside and bool(self._evidence[i, j] >= self.params.occupied_evidence)

    def _box(self, x_m: float, y_m: float, radius_m: float) -> tuple[int, int, int, int]:
        c = self.params.cell_m
        i0 = max(0, math.floor((x_m - radius_m - self.x0_m) / c))
        i1 = min(self.cells, math.floor((x_m + radius_m - self.x0_m) / c) + 1)
        j0 = max(0, math.floor((y_m - radius_m - self.y0_m) / c))
        j1 = min(self.cells, math.floor((y_m + radius_m - self.y0_m) / c) + 1)
        return i0, i1, j0, j1

    def occupied_points(self, x_m: float, y_m: float, radius_m: float) -> np.ndarray:
        """World centres (K × 2, metres) of the occupied cells whose centres lie within the
        square of half-side ``radius_m`` + half a cell around (``x_m``, ``y_m``).

        The cells are listed once per change of the grid, over a square of half-side
        ``max(radius_m, OCCUPIED_LIST_M)`` around the first query's point; later queries
        inside that square only filter the list (by the offsets from the last query's point,
        worked out once for all the queries from that point).
        """
        return self._listing(x_m, y_m, radius_m)[0]

    def occupied_cells(self, x_m: float, y_m: float, radius_m: float) -> np.ndarray:
        """The (i, j) indices (K × 2) of the cells :meth:`occupied_points` lists, row for
        row."""
        return self._listing(x_m, y_m, radius_m)[1]

    def _listing(self, x_m: float, y_m: float, radius_m: float
                 ) -> tuple[np.ndarray, np.ndarray]:
        """The occupied cells' centres and indices of :meth:`occupied_points`."""
        listing = self._occupied
        reach = radius_m + self.params.cell_m / 2.0
        if (listing is None or listing.version != self._version
                or abs(x_m - listing.x_m) + reach > listing.half_m
                or abs(y_m - listing.y_m) + reach > listing.half_m):
            c = self.params.cell_m
            half_m = max(radius_m, OCCUPIED_LIST_M)
            # only the part of the square inside the live box can hold occupied cells (the
            # threshold is positive); row-major there lists them in the square's order
            i0, i1, j0, j1 = self._box(x_m, y_m, half_m)
            a0, a1, b0, b1 = self._live
            i0, j0 = max(i0, a0), max(j0, b0)
            i1, j1 = max(min(i1, a1), i0), max(min(j1, b1), j0)
            ii, jj = np.divmod(np.flatnonzero(self._evidence[i0:i1, j0:j1]
                                              >= self.params.occupied_evidence), j1 - j0)
            cells = np.empty((len(ii), 2), dtype=np.intp)
            cells[:, 0] = ii
            cells[:, 1] = jj
            cells += (i0, j0)
            points = (cells + 0.5) * c
            points += (self.x0_m, self.y0_m)
            listing = self._occupied = _Listing(self._version, x_m, y_m, half_m, points, cells)
        if listing.query != (x_m, y_m):
            listing.query = (x_m, y_m)
            listing.offset = np.maximum(np.abs(listing.points[:, 0] - x_m),
                                        np.abs(listing.points[:, 1] - y_m))
        near = listing.offset <= reach
        return listing.points[near], listing.cells[near]

    def distance_along(self, x_m: float, y_m: float, angle_rad: float,
                       max_m: float) -> float:
        """Distance (m) from world point (``x_m``, ``y_m``) along world direction
        ``angle_rad`` to the first occupied cell, stepping half a cell; ``max_m`` if none."""
        return float(self.distances_along(x_m, y_m, np.array([angle_rad]), max_m)[0])

    def distances_along(self, x_m: float, y_m: float, angles_rad: np.ndarray,
                        max_m: float) -> np.ndarray:
        """:meth:`distance_along` for each world direction of ``angles_rad`` (rad), m."""
        c = self.params.cell_m
        step = c / 2.0
        d = np.arange(step, max_m + step / 2.0, step)
        angles = np.asarray(angles_rad, dtype=np.float64)[:, None]
        i = np.floor((x_m + d * np.cos(angles) - self.x0_m) / c).astype(np.intp)
        j = np.floor((y_m + d * np.sin(angles) - self.y0_m) / c).astype(np.intp)
        inside = (i >= 0) & (i < self.cells) & (j >= 0) & (j < self.cells)
        hit = np.zeros(i.shape, dtype=bool)
        hit[inside] = self._evidence[i[inside], j[inside]] >= self.params.occupied_evidence
        first = np.argmax(hit, axis=1)
        found = hit[np.arange(len(first)), first]
        return np.where(found, d[first], max_m)


def shifted(grid: np.ndarray, di: int, dj: int, fill: float = 0.0) -> np.ndarray:
    """``grid`` moved so that new cell (i, j) is old cell (i + di, j + dj); ``fill``
    elsewhere."""
    n, m = grid.shape
    out = np.full_like(grid, fill)
    src_i = slice(max(0, di), min(n, n + di))
    dst_i = slice(max(0, -di), min(n, n - di))
    src_j = slice(max(0, dj), min(m, m + dj))
    dst_j = slice(max(0, -dj), min(m, m - dj))
    if src_i.start < src_i.stop and src_j.start < src_j.stop:
        out[dst_i, dst_j] = grid[src_i, src_j]
    return out
