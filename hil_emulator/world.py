"""The world: rectangular bounds (walls), static and moving obstacles, the vehicle footprint,
collisions and clearance.

World frame as in :mod:`hil_emulator.vehicle` (metres, x east, y north). Obstacles translate
without rotating. Their motion is evaluated lazily at the times the plant asks about (sensor
pings, clearance checks, trace records), which must not decrease.

Motion models
-------------
- :class:`Static`.
- :class:`ConstantVelocity` (vx, vy in m/s): straight lines, reflecting off the walls — the
  obstacle's bounding box stays inside the bounds; each axis is a triangle wave, evaluated in
  closed form.
- :class:`RandomWalk`: constant ``speed_m_s``; the heading is redrawn uniformly in [0, 2π) after
  intervals drawn uniformly from ``[turn_min_s, turn_max_s]`` (the thesis' "random movement"),
  reflecting off the walls in between. Draws come from the obstacle's own seeded generator, so
  a scenario seed fixes every path regardless of how often the world is queried.

Footprint
---------
The vehicle is a rectangle in the body frame (see :class:`VehicleParams`): 0.25 m long (the
thesis body, 25 cm, under which the two 12 cm wheels of a side fit) by 0.45 m wide (track
2L = 0.40 m between wheel planes plus one 5 cm wheel width; the thesis gives no wheel width),
centred ``footprint_offset_m`` ahead of the drive-axle midpoint (default 0).

Clearance
---------
The clearance is the distance in metres from the footprint to the nearest obstacle or wall (0
when touching or overlapping: a collision). :class:`ClearanceMonitor` keeps the minimum over the
whole run without computing every distance every step: a distance changes no faster than the
relative speed bound (vehicle speed + yaw rate × footprint radius + obstacle speed), so after a
check at distance d with the run's minimum m, the next check of that item is due no sooner than
(d − m + tol) / bound later (capped at ``MAX_SKIP_S``), with the tolerance
tol = ``CLEARANCE_TOLERANCE`` × d: no collision can be missed, and the minimum is exact to
that share of itself (1 mm at 5 cm, 2 cm at 1 m), as long as the vehicle respects the speed
bounds, which the plant derives from the motors. Without the tolerance, a vehicle closing on
its own running minimum would be checked at every step.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from hil_emulator import geometry
from hil_emulator.geometry import INF, Point
from hil_emulator.vehicle import VehicleParams

MAX_SKIP_S = 0.5
"""Longest interval (s) between two clearance checks of one item."""

BOUND_MARGIN_M = 1e-9
"""A bounding-circle test rules an obstacle out only by more than this (m), far above the
rounding of the distances compared."""
CLEARANCE_TOLERANCE = 0.02
"""Relative accuracy of the recorded minimum clearance (of the clearance itself)."""


@dataclass(frozen=True)
class Bounds:
    """Axis-aligned workspace rectangle (world, metres); its edges are walls."""

    xmin: float
    ymin: float
    xmax: float
    ymax: float

    def walls(self) -> list[tuple[Point, Point]]:
        """The four wall segments."""
        corners = [
            (self.xmin, self.ymin),
            (self.xmax, self.ymin),
            (self.xmax, self.ymax),
            (self.xmin, self.ymax),
        ]
        return geometry.edges(corners)


@dataclass(frozen=True)
class Circle:
    """Disc obstacle: centre (m, world, at t = 0) and radius (m)."""

    cx: float
    cy: float
    radius: float

    def extent(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) at t = 0."""
        r = self.radius
        return self.cx - r, self.cy - r, self.cx + r, self.cy + r

    def centre(self) -> Point:
        """Reference point (m): the centre."""
        return self.cx, self.cy


@dataclass(frozen=True)
class Polygon:
    """Polygon obstacle: vertices (m, world, at t = 0), in order."""

    vertices: tuple[Point, ...]

    def extent(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) at t = 0."""
        xs = [p[0] for p in self.vertices]
        ys = [p[1] for p in self.vertices]
        return min(xs), min(ys), max(xs), max(ys)

    def centre(self) -> Point:
        """Reference point (m): the vertex mean."""
        n = len(self.vertices)
        return sum(p[0] for p in self.vertices) / n, sum(p[1] for p in self.vertices) / n


@dataclass(frozen=True)
class Static:
    """Obstacle does not move."""


@dataclass(frozen=True)
class ConstantVelocity:
    """Constant velocity (m/s, world), reflecting off the walls."""

    vx: float
    vy: float


@dataclass(frozen=True)
class RandomWalk:
    """Constant speed (m/s); new uniform random heading every U[turn_min_s, turn_max_s] s."""

    speed_m_s: float
    turn_min_s: float
    turn_max_s: float


Shape = Circle | Polygon
Motion = Static | ConstantVelocity | RandomWalk


@dataclass(frozen=True)
class ObstacleSpec:
    """One obstacle of a scenario: its shape at t = 0 and how it moves."""

    shape: Shape
    motion: Motion = field(default_factory=Static)


@dataclass(frozen=True, slots=True)
class ConeHit:
    """The nearest point of one surface inside a sonar cone.

    ``distance_m`` from the apex; ``off_axis_rad`` the angle between the beam axis and the
    ray to that point; ``incidence_rad`` the angle between the beam axis and the normal of a
    flat surface (a wall or a polygon face), None for the others. ``kind``: ``face`` (flat),
    ``curve`` (a disc), ``edge`` (a polygon's vertex, a convex edge that diffracts) or
    ``corner`` (where two walls meet: a concave corner, which reflects back from any angle).
    """

    distance_m: float
    off_axis_rad: float
    incidence_rad: float | None
    kind: str = "face"


def _angle(ux: float, uy: float, vx: float, vy: float) -> float:
    """Angle (rad, 0..π) between the unit vector u and the vector v (0 for a null v)."""
    norm = math.hypot(vx, vy)
    if norm == 0.0:
        return 0.0
    return math.acos(max(-1.0, min(1.0, (ux * vx + uy * vy) / norm)))


def _segment_hit(px: float, py: float, ux: float, uy: float, edge_dirs: tuple[Point, Point],
                 a: Point, b: Point) -> ConeHit | None:
    """The :class:`ConeHit` of the flat face a–b, or None if it is not inside the cone."""
    (e1x, e1y), (e2x, e2y) = edge_dirs
    hit = geometry.cone_segment_hit(px, py, e1x, e1y, e2x, e2y, a, b)
    if hit is None:
        return None
    d, hx, hy = hit
    nx, ny = a[1] - b[1], b[0] - a[0]  # a normal of the face
    incidence = _angle(ux, uy, nx, ny)
    return ConeHit(d, _angle(ux, uy, hx, hy), min(incidence, math.pi - incidence))


def _point_hit(px: float, py: float, ux: float, uy: float, half_angle: float, q: Point,
               kind: str) -> ConeHit | None:
    """The :class:`ConeHit` of the point q (an edge or a corner) if it lies inside the cone."""
    off_axis = _angle(ux, uy, q[0] - px, q[1] - py)
    if off_axis > half_angle + 1e-9:
        return None
    return ConeHit(math.hypot(q[0] - px, q[1] - py), off_axis, None, kind)


def _fold(u: float, lo: float, span: float) -> tuple[float, float]:
    """Triangle wave: unfolded coordinate u ≥ … → (position in [lo, lo+span], direction ±1)."""
    if span <= 0.0:
        return lo, 0.0
    w = u % (2.0 * span)
    return (lo + w, 1.0) if w <= span else (lo + 2.0 * span - w, -1.0)


class Obstacle:
    """Run-time state of one obstacle: offset (m) of its shape from its t = 0 placement."""

    def __init__(self, spec: ObstacleSpec, bounds: Bounds, rng: np.random.Generator) -> None:
        self.spec = spec
        self.shape = spec.shape
        self.moving = not isinstance(spec.motion, Static)
        x0, y0, x1, y1 = spec.shape.extent()
        # admissible offsets keep the bounding box inside the bounds
        self._lo = (bounds.xmin - x0, bounds.ymin - y0)
        self._span = (
            max(0.0, (bounds.xmax - x1) - (bounds.xmin - x0)),
            max(0.0, (bounds.ymax - y1) - (bounds.ymin - y0)),
        )
        # unfolded coordinates at the start of the current segment
        self._u0 = (-self._lo[0], -self._lo[1])
        self._t0 = 0.0
        self._last_t, self._last_offset = math.nan, (0.0, 0.0)  # the last offset asked for
        self._rng = rng
        motion = spec.motion
        if isinstance(motion, ConstantVelocity):
            self._vel = (motion.vx, motion.vy)
            self._t_end = INF
        elif isinstance(motion, RandomWalk):
            self._new_segment(0.0)
        else:
            self._vel = (0.0, 0.0)
            self._t_end = INF
        cx, cy = spec.shape.centre()
        if isinstance(spec.shape, Circle):
            self.bound_radius = spec.shape.radius
        else:
            self.bound_radius = max(math.hypot(px - cx, py - cy) for px, py in spec.shape.vertices)
        self._centre0 = (cx, cy)
        self._rest: tuple[Callable, dict] | None = None  # a static obstacle's state, by num
        self._turn_sign = 0.0  # +1 counter-clockwise vertices, −1 clockwise (polygons)
        self._outline: geometry.Outline | None = None  # the polygon's, in its own frame
        if isinstance(spec.shape, Polygon):
            self._outline = geometry.Outline.of(spec.shape.vertices)
            closed = geometry.edges(spec.shape.vertices)
            self._turn_sign = math.copysign(
                1.0, sum(a[0] * b[1] - b[0] * a[1] for a, b in closed))
        self.speed = (
            math.hypot(*self._vel) if not isinstance(motion, RandomWalk) else (motion.speed_m_s)
        )

    def _new_segment(self, t: float) -> None:
        motion = self.spec.motion
        heading = self._rng.uniform(0.0, 2.0 * math.pi)
        self._vel = (motion.speed_m_s * math.cos(heading), motion.speed_m_s * math.sin(heading))
        self._t0 = t
        self._t_end = t + self._rng.uniform(motion.turn_min_s, motion.turn_max_s)

    def offset(self, t: float) -> Point:
        """Offset (m, world) of the shape at time ``t`` (s) from its t = 0 placement."""
        if not self.moving:
            return 0.0, 0.0
        if t == self._last_t:  # asked again at the same time (ping, clearance, trace)
            return self._last_offset
        while t >= self._t_end:
            dt = self._t_end - self._t0
            self._u0 = (self._u0[0] + self._vel[0] * dt, self._u0[1] + self._vel[1] * dt)
            self._new_segment(self._t_end)
        dt = t - self._t0
        ox, _ = _fold(self._u0[0] + self._vel[0] * dt, self._lo[0], self._span[0])
        oy, _ = _fold(self._u0[1] + self._vel[1] * dt, self._lo[1], self._span[1])
        self._last_t, self._last_offset = t, (ox, oy)
        return ox, oy

    def state(self, t: float, num: Callable[[float], float | None] = float) -> dict:
        """JSON-able pose record at time ``t``: reference point and velocity (m, m/s), each
        float passed through ``num`` (see :meth:`World.obstacle_states`). A static
        obstacle's is the same at every time: made once per ``num``, copied after."""
        rest = self._rest
        if rest is not None and rest[0] is num:
            return dict(rest[1])
        ox, oy = self.offset(t)
        dt = t - self._t0
        _, sx = _fold(self._u0[0] + self._vel[0] * dt, self._lo[0], self._span[0])
        _, sy = _fold(self._u0[1] + self._vel[1] * dt, self._lo[1], self._span[1])
        state = {
            "x": num(self._centre0[0] + ox),
            "y": num(self._centre0[1] + oy),
            "vx": num(sx * self._vel[0]),
            "vy": num(sy * self._vel[1]),
        }
        if not self.moving:
            self._rest = (num, dict(state))
        return state

    def distance_to_polygon(self, t: float, poly: list[Point] | geometry.Outline) -> float:
        """Distance (m, 0 on overlap) from a world polygon (e.g. the footprint, or its
        :class:`~hil_emulator.geometry.Outline`) at time t."""
        ox, oy = self.offset(t)
        shape = self.shape
        if isinstance(shape, Circle):
            return max(
                0.0,
                geometry.polygon_circle_distance(poly, shape.cx + ox, shape.cy + oy, shape.radius),
            )
        if ox != 0.0 or oy != 0.0:  # the footprint into the shape's own frame
            vertices = poly.vertices if isinstance(poly, geometry.Outline) else poly
            poly = [(px - ox, py - oy) for px, py in vertices]
        return geometry.polygon_distance(poly, self._outline)

    def cone_distance(
        self,
        t: float,
        px: float,
        py: float,
        ux: float,
        uy: float,
        cos_half: float,
        edge_dirs: tuple[Point, Point],
    ) -> float:
        """Nearest distance (m) from a sensor apex to this obstacle inside its cone, or inf."""
        ox, oy = self.offset(t)
        shape = self.shape
        if isinstance(shape, Circle):
            return geometry.cone_circle(
                px, py, ux, uy, cos_half, edge_dirs, shape.cx + ox, shape.cy + oy, shape.radius
            )
        (e1x, e1y), (e2x, e2y) = edge_dirs
        qx, qy = px - ox, py - oy
        if geometry.point_in_polygon(qx, qy, shape.vertices):
            return 0.0
        return min(
            geometry.cone_segment(qx, qy, e1x, e1y, e2x, e2y, a, b)
            for a, b in self._outline.edges
        )

    def cone_hits(self, t: float, px: float, py: float, ux: float, uy: float, cos_half: float,
                  edge_dirs: tuple[Point, Point]) -> list[ConeHit]:
        """The surfaces of this obstacle inside a sonar cone (apex p, axis u): the disc, or the
        polygon's faces turned towards the apex (a face seen from behind sends nothing back)
        and their vertices (edges)."""
        ox, oy = self.offset(t)
        shape = self.shape
        if isinstance(shape, Circle):
            hit = geometry.cone_circle_hit(px, py, ux, uy, cos_half, edge_dirs,
                                           shape.cx + ox, shape.cy + oy, shape.radius)
            if hit is None:
                return []
            d, ex, ey = hit
            return [ConeHit(d, _angle(ux, uy, ex, ey), None, "curve")]
        qx, qy = px - ox, py - oy
        if geometry.point_in_polygon(qx, qy, shape.vertices):
            return [ConeHit(0.0, 0.0, 0.0)]
        hits, vertices = [], set()
        for a, b in self._outline.edges:
            outside = (b[0] - a[0]) * (qy - a[1]) - (b[1] - a[1]) * (qx - a[0])
            if outside * self._turn_sign < 0.0:  # the apex on the face's outer side
                hit = _segment_hit(qx, qy, ux, uy, edge_dirs, a, b)
                if hit is not None:
                    hits.append(hit)
                vertices.update((a, b))
        half_angle = math.acos(cos_half)
        for v in sorted(vertices):
            hit = _point_hit(qx, qy, ux, uy, half_angle, v, "edge")
            if hit is not None:
                hits.append(hit)
        return hits

    def centre_at(self, t: float) -> Point:
        """Reference point (m, world) at time t."""
        ox, oy = self.offset(t)
        return self._centre0[0] + ox, self._centre0[1] + oy


class Footprint:
    """The vehicle rectangle relative to its pose reference point (drive-axle midpoint)."""

    def __init__(self, params: VehicleParams) -> None:
        half_l = 0.5 * params.footprint_length_m
        self.front = params.footprint_offset_m + half_l
        self.back = half_l - params.footprint_offset_m
        self.half_width = 0.5 * params.footprint_width_m
        self.radius = math.hypot(max(abs(self.front), abs(self.back)), self.half_width)
        """Radius (m) of the circle about the reference point containing the footprint."""

    def polygon(self, x: float, y: float, theta: float) -> list[Point]:
        """Corners in the world frame at pose (x, y, θ)."""
        return geometry.rectangle(
            x, y, math.cos(theta), math.sin(theta), self.front, self.back, self.half_width
        )

    def wall_distance(self, bounds: Bounds, x: float, y: float, theta: float) -> float:
        """Distance (m) from the footprint to the nearest wall, negative when through it."""
        # the rectangle's extent along each world axis, in closed form (no corner list)
        c, s = math.cos(theta), math.sin(theta)
        fc, bc, fs, bs = self.front * c, -self.back * c, self.front * s, -self.back * s
        wx, wy = self.half_width * abs(s), self.half_width * abs(c)
        return min(
            x + min(fc, bc) - wx - bounds.xmin,
            bounds.xmax - x - max(fc, bc) - wx,
            y + min(fs, bs) - wy - bounds.ymin,
            bounds.ymax - y - max(fs, bs) - wy,
        )


class World:
    """Bounds, obstacles and the queries the plant and sensors need."""

    def __init__(self, bounds: Bounds, obstacles: list[ObstacleSpec], seed: int) -> None:
        self.bounds = bounds
        self.walls = bounds.walls()
        rngs = [
            np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(len(obstacles))
        ]
        self.obstacles = [
            Obstacle(spec, bounds, rng) for spec, rng in zip(obstacles, rngs, strict=True)
        ]

    def cone_range(
        self, t: float, px: float, py: float, heading: float, half_angle: float
    ) -> float:
        """True distance (m) from a sensor at (px, py) looking along ``heading`` (rad, world)
        to the nearest wall or obstacle surface inside a cone of ``half_angle`` (rad); inf if none.
        """
        ux, uy = math.cos(heading), math.sin(heading)
        e1 = (math.cos(heading - half_angle), math.sin(heading - half_angle))
        e2 = (math.cos(heading + half_angle), math.sin(heading + half_angle))
        best = INF
        for a, b in self.walls:
            hit = geometry.cone_segment_hit(px, py, e1[0], e1[1], e2[0], e2[1], a, b)
            if hit is not None and hit[0] < best:
                best = hit[0]
        cos_half = math.cos(half_angle)
        for ob in self.obstacles:
            cx, cy = ob.centre_at(t)
            if math.hypot(cx - px, cy - py) - ob.bound_radius >= best:
                continue
            best = min(best, ob.cone_distance(t, px, py, ux, uy, cos_half, (e1, e2)))
        return best

    def cone_hits(self, t: float, px: float, py: float, heading: float, half_angle: float,
                  reach_m: float) -> list[ConeHit]:
        """Every surface (walls, obstacles) with a point inside the cone of ``half_angle``
        (rad) from (px, py) along ``heading`` (rad, world) no farther than ``reach_m``: its
        nearest such point, for the field sonar (hil_emulator/sonar.py)."""
        ux, uy = math.cos(heading), math.sin(heading)
        edge_dirs = ((math.cos(heading - half_angle), math.sin(heading - half_angle)),
                     (math.cos(heading + half_angle), math.sin(heading + half_angle)))
        hits = [h for a, b in self.walls
                if (h := _segment_hit(px, py, ux, uy, edge_dirs, a, b)) is not None]
        hits += [h for a, _ in self.walls
                 if (h := _point_hit(px, py, ux, uy, half_angle, a, "corner")) is not None]
        cos_half = math.cos(half_angle)
        for ob in self.obstacles:
            cx, cy = ob.centre_at(t)
            if math.hypot(cx - px, cy - py) - ob.bound_radius <= reach_m:
                hits += ob.cone_hits(t, px, py, ux, uy, cos_half, edge_dirs)
        return [h for h in hits if h.distance_m <= reach_m]

    def obstacle_states(self, t: float, num: Callable[[float], float | None] = float
                        ) -> list[dict]:
        """JSON-able list of obstacle poses at time t, each float passed through ``num``
        (:func:`hil_emulator.trace.rounded`: as a trace holds them)."""
        return [ob.state(t, num) for ob in self.obstacles]


def _first(pair: tuple[float, Obstacle]) -> float:
    return pair[0]


class ClearanceMonitor:
    """Tracks collision and the run's minimum clearance of a footprint in a world.

    ``speed_bound_m_s`` and ``yaw_rate_bound_rad_s`` bound the vehicle's motion (see the module
    docstring); the plant sets them from the motors' no-load speed at the battery voltage.
    """

    def __init__(
        self,
        world: World,
        footprint: Footprint,
        speed_bound_m_s: float,
        yaw_rate_bound_rad_s: float,
    ) -> None:
        self.world = world
        self.footprint = footprint
        self.min_clearance_m = INF
        """Smallest clearance (m) seen so far."""
        self.collided = False
        self.first_collision: dict | None = None
        """{"t": s, "with": "wall" | "obstacles[i]"} of the first contact, if any."""
        self._next = [0.0] * (len(world.obstacles) + 1)  # per obstacle, last entry: the walls
        self._next_any = 0.0
        self._rate = speed_bound_m_s + yaw_rate_bound_rad_s * footprint.radius

    def _record(self, t: float, distance: float, index: int | None) -> None:
        """Book a distance (m) to obstacle ``index`` (None: the walls) at t (s)."""
        if distance < self.min_clearance_m:
            self.min_clearance_m = max(0.0, distance)
        if distance <= 0.0 and not self.collided:
            self.collided = True
            what = "wall" if index is None else f"obstacles[{index}]"
            self.first_collision = {"t": t, "with": what}

    @property
    def next_check_s(self) -> float:
        """Earliest time (s) at which :meth:`update` has work to do."""
        return self._next_any

    def update(self, t: float, x: float, y: float, theta: float) -> None:
        """Account for the pose (m, m, rad) at time t (s); cheap unless a check is due."""
        if t < self._next_any:
            return
        world, fp = self.world, self.footprint
        poly = None
        nxt = self._next
        walls = len(nxt) - 1
        for i in range(walls + 1):
            if nxt[i] > t:
                continue
            if i == walls:
                d = fp.wall_distance(world.bounds, x, y, theta)
                self._record(t, d, None)
                rate = self._rate
            else:
                ob = world.obstacles[i]
                cx, cy = ob.centre_at(t)
                d = math.hypot(cx - x, cy - y) - fp.radius - ob.bound_radius
                if d <= self.min_clearance_m:  # the bounding circles cannot rule it out
                    if poly is None:
                        poly = geometry.Outline.of(fp.polygon(x, y, theta))
                    d = ob.distance_to_polygon(t, poly)
                    self._record(t, d, i)
                rate = self._rate + ob.speed
            slack = max(0.0, d - self.min_clearance_m) + CLEARANCE_TOLERANCE * max(0.0, d)
            # after the first contact the minimum is 0 for good: nothing more to find out
            nxt[i] = t + (MAX_SKIP_S if self.collided else min(MAX_SKIP_S, slack / rate))
        self._next_any = min(nxt)

    def clearance(self, t: float, x: float, y: float, theta: float) -> float:
        """Exact current clearance (m, ≥ 0) at pose (x, y, θ) and time t.

        An obstacle whose bounding circle is farther than the least distance found so far
        (by more than :data:`BOUND_MARGIN_M`) cannot be nearer, and is not measured; they are
        measured nearest bounding circle first, so that the least distance falls early and
        rules the rest out (the least of the same distances: the same value).
        """
        fp = self.footprint
        best = max(0.0, fp.wall_distance(self.world.bounds, x, y, theta))
        near = []
        for ob in self.world.obstacles:
            cx, cy = ob.centre_at(t)
            bound = math.hypot(cx - x, cy - y) - fp.radius - ob.bound_radius
            if bound <= best + BOUND_MARGIN_M:
                near.append((bound, ob))
        if not near:
            return best
        poly = geometry.Outline.of(fp.polygon(x, y, theta))
        near.sort(key=_first)
        for bound, ob in near:
            if bound > best + BOUND_MARGIN_M:
                break
            best = min(best, ob.distance_to_polygon(t, poly))
        return best
