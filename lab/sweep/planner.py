"""Is a layout solvable for the vehicle, and how long is the shortest way? A grid search.

The workspace is sampled on a square grid of ``CELL_M`` cells (world frame, metres). A cell is
free when its centre lies farther than the inflation radius — the footprint's half-width plus
``MARGIN_M`` — from every wall and every static obstacle: the vehicle, turned along its way,
fits there. Moving obstacles are left out (they are not where they started for long), so a
layout is solvable when the static part of it is.

On the free cells, an 8-connected graph (edge lengths one cell and √2 cells; a diagonal step
only when both cells it cuts past are free too) is searched with Dijkstra's algorithm
(``scipy.sparse.csgraph``, exact shortest paths on the graph). The grid path, with the exact
start and goal points at its ends, is then shortened by line of sight (a vertex is dropped when
the segment that skips it stays on free cells, sampled every half cell), which removes the
8-connected grid's zig-zag: in an empty room the length is the straight line.

The *widest way*'s clearance (:func:`widest_clearance_m`) says how tight a layout is: the
largest distance from every wall and static obstacle that some way from the start to the goal
keeps all along, the start's and goal's own clearance included. It is the largest level of the
grid's clearance whose cells above it join the start to the goal (4-connected, as the graph's
diagonal steps need both cells they cut past), found by bisection over the grid's levels: a
way of that clearance exists on the grid, one of any level above does not. Less the
footprint's half-width it is the room the body has to spare on each side at the narrowest
point it must pass (:func:`spare_m`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import label
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from hil_emulator.geometry import Point
from hil_emulator.scenario import Scenario
from hil_emulator.world import Circle, Polygon, Static

CELL_M = 0.05
"""Grid cell side (m)."""

MARGIN_M = 0.02
"""Added to the footprint's half-width to inflate the map (m)."""


@dataclass(frozen=True)
class Plan:
    """A way from start to goal: its vertices (m, world) and length (m)."""

    waypoints: tuple[Point, ...]
    length_m: float


@dataclass(frozen=True)
class FreeGrid:
    """Free cells of a workspace: ``free[iy, ix]`` for the cell centred at
    (x0 + ix·cell_m, y0 + iy·cell_m) (m, world), and ``clearance_m[iy, ix]`` the distance (m)
    from that centre to the nearest wall or static obstacle."""

    x0: float
    y0: float
    cell_m: float
    free: np.ndarray
    clearance_m: np.ndarray

    def cell(self, x: float, y: float) -> tuple[int, int]:
        """(iy, ix) of the cell containing (x, y) (m), clipped to the grid."""
        ny, nx = self.free.shape
        ix = min(nx - 1, max(0, round((x - self.x0) / self.cell_m)))
        iy = min(ny - 1, max(0, round((y - self.y0) / self.cell_m)))
        return iy, ix

    def is_free(self, x: float, y: float) -> bool:
        """True if (x, y) (m) lies in a free cell."""
        return bool(self.free[self.cell(x, y)])

    def sees(self, a: Point, b: Point) -> bool:
        """True if the segment a–b (m) stays on free cells (sampled every half cell)."""
        n = max(1, math.ceil(math.dist(a, b) / (0.5 * self.cell_m)))
        ts = np.linspace(0.0, 1.0, n + 1)
        xs = a[0] + ts * (b[0] - a[0])
        ys = a[1] + ts * (b[1] - a[1])
        ny, nx = self.free.shape
        ix = np.clip(np.rint((xs - self.x0) / self.cell_m).astype(int), 0, nx - 1)
        iy = np.clip(np.rint((ys - self.y0) / self.cell_m).astype(int), 0, ny - 1)
        return bool(self.free[iy, ix].all())


def _segment_distance(px: np.ndarray, py: np.ndarray, a: Point, b: Point) -> np.ndarray:
    """Distance (m) from each point to the segment a–b."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    qx, qy = px - a[0], py - a[1]
    den = dx * dx + dy * dy
    t = np.zeros_like(px) if den == 0.0 else np.clip((qx * dx + qy * dy) / den, 0.0, 1.0)
    return np.hypot(qx - t * dx, qy - t * dy)


def _polygon_distance(px: np.ndarray, py: np.ndarray, vertices: tuple[Point, ...]) -> np.ndarray:
    """Distance (m) from each point to a polygon area (0 inside), even-odd rule."""
    best = np.full(px.shape, np.inf)
    inside = np.zeros(px.shape, dtype=bool)
    for i, a in enumerate(vertices):
        b = vertices[(i + 1) % len(vertices)]
        best = np.minimum(best, _segment_distance(px, py, a, b))
        if a[1] != b[1]:
            crosses = (a[1] > py) != (b[1] > py)
            x_at = a[0] + (py - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
            inside ^= crosses & (px < x_at)
    return np.where(inside, 0.0, best)


def static_distance(scenario: Scenario, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """Distance (m) from each point (world) to the nearest wall or static obstacle."""
    b = scenario.bounds
    best = np.minimum.reduce([px - b.xmin, b.xmax - px, py - b.ymin, b.ymax - py])
    for ob in scenario.obstacles:
        if not isinstance(ob.motion, Static):
            continue
        shape = ob.shape
        if isinstance(shape, Circle):
            d = np.hypot(px - shape.cx, py - shape.cy) - shape.radius
        elif isinstance(shape, Polygon):
            d = _polygon_distance(px, py, shape.vertices)
        best = np.minimum(best, d)
    return best


def inflation_radius_m(scenario: Scenario) -> float:
    """The footprint's half-width plus the margin (m)."""
    return 0.5 * scenario.vehicle.footprint_width_m + MARGIN_M


def free_grid(scenario: Scenario, cell_m: float = CELL_M) -> FreeGrid:
    """The free cells of ``scenario`` for its vehicle (see the module docstring)."""
    b = scenario.bounds
    xs = b.xmin + cell_m * np.arange(math.floor((b.xmax - b.xmin) / cell_m) + 1)
    ys = b.ymin + cell_m * np.arange(math.floor((b.ymax - b.ymin) / cell_m) + 1)
    px, py = np.meshgrid(xs, ys)
    clearance = static_distance(scenario, px, py)
    return FreeGrid(b.xmin, b.ymin, cell_m, clearance > inflation_radius_m(scenario), clearance)


def widest_clearance_m(scenario: Scenario, cell_m: float = CELL_M) -> float:
    """The clearance (m) of the widest way from the start through the waypoints (see the
    module docstring), to the grid's resolution; at most the start's and each waypoint's own
    clearance."""
    grid = free_grid(scenario, cell_m)
    stops = [grid.cell(scenario.start.x, scenario.start.y),
             *(grid.cell(*p) for p in scenario.waypoints)]
    levels = np.unique(grid.clearance_m)

    def joined(level: float) -> bool:
        components, _ = label(grid.clearance_m >= level)
        ids = {int(components[stop]) for stop in stops}
        return len(ids) == 1 and 0 not in ids

    low, high = 0, len(levels) - 1   # every cell is at least the lowest level: joined
    while low < high:
        mid = (low + high + 1) // 2
        if joined(float(levels[mid])):
            low = mid
        else:
            high = mid - 1
    return float(levels[low])


def spare_m(scenario: Scenario, cell_m: float = CELL_M) -> float:
    """The room (m) the layout leaves the body on each side where it is tightest: the widest
    way's clearance less the footprint's half-width."""
    return widest_clearance_m(scenario, cell_m) - 0.5 * scenario.vehicle.footprint_width_m


def _graph(free: np.ndarray, cell_m: float) -> coo_matrix:
    """The 8-connected graph of the free cells, node = iy·nx + ix, weights in metres."""
    ny, nx = free.shape
    ids = np.arange(ny * nx).reshape(ny, nx)
    rows, cols, weights = [], [], []

    def link(a: np.ndarray, b: np.ndarray, ok: np.ndarray, w: float) -> None:
        rows.append(a[ok])
        cols.append(b[ok])
        weights.append(np.full(int(ok.sum()), w))

    link(ids[:, :-1], ids[:, 1:], free[:, :-1] & free[:, 1:], cell_m)
    link(ids[:-1, :], ids[1:, :], free[:-1, :] & free[1:, :], cell_m)
    orth = free[:-1, :-1] & free[1:, 1:] & free[:-1, 1:] & free[1:, :-1]
    link(ids[:-1, :-1], ids[1:, 1:], orth, cell_m * math.sqrt(2.0))
    link(ids[:-1, 1:], ids[1:, :-1], orth, cell_m * math.sqrt(2.0))
    n = ny * nx
    return coo_matrix(
        (np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    )


def shorten(grid: FreeGrid, points: list[Point]) -> list[Point]:
    """Drop the vertices of a free polyline that line of sight can skip (greedy)."""
    out = [points[0]]
    i = 0
    while i < len(points) - 1:
        j = i + 1
        while j + 1 < len(points) and grid.sees(points[i], points[j + 1]):
            j += 1
        out.append(points[j])
        i = j
    return out


def plan(scenario: Scenario, cell_m: float = CELL_M) -> Plan | None:
    """The shortest way from the scenario's start through its waypoints, or None if blocked."""
    grid = free_grid(scenario, cell_m)
    ny, nx = grid.free.shape
    graph = _graph(grid.free, cell_m).tocsr()
    stops = [(scenario.start.x, scenario.start.y), *scenario.waypoints]
    if not all(grid.is_free(*p) for p in stops):
        return None
    points: list[Point] = [stops[0]]
    for a, b in itertools.pairwise(stops):
        ia = int(np.ravel_multi_index(grid.cell(*a), (ny, nx)))
        ib = int(np.ravel_multi_index(grid.cell(*b), (ny, nx)))
        dist, pred = dijkstra(graph, directed=False, indices=ia, return_predecessors=True)
        if not math.isfinite(dist[ib]):
            return None
        chain = [ib]
        while chain[-1] != ia:
            chain.append(int(pred[chain[-1]]))
        iy, ix = np.unravel_index(np.array(chain[::-1]), (ny, nx))
        cells = [(grid.x0 + cell_m * float(x), grid.y0 + cell_m * float(y))
                 for y, x in zip(iy, ix, strict=True)]
        points.extend([*cells[1:-1], b])
    way = shorten(grid, points)
    length = sum(math.dist(p, q) for p, q in itertools.pairwise(way))
    return Plan(tuple(way), length)
