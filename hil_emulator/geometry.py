"""Planar geometry for the world model: distances, overlaps and sonar cones.

All functions are scalar pure Python (called in the emulator's inner loops, where numpy's
per-call overhead would dominate). Points are ``(x, y)`` tuples in metres, in whatever frame the
caller uses consistently; angles in radians. Polygons are vertex lists in order (either sense),
simple (non-self-intersecting), convex or not.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

Point = tuple[float, float]

INF = math.inf


def point_segment_distance(px: float, py: float, a: Point, b: Point) -> float:
    """Distance from (px, py) to the segment a–b."""
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    qx, qy = px - ax, py - ay
    den = dx * dx + dy * dy
    t = 0.0 if den == 0.0 else max(0.0, min(1.0, (qx * dx + qy * dy) / den))
    return math.hypot(qx - t * dx, qy - t * dy)


def _cross(ox: float, oy: float, ax: float, ay: float, bx: float, by: float) -> float:
    return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)


def segments_intersect(a: Point, b: Point, c: Point, d: Point) -> bool:
    """True if the closed segments a–b and c–d share a point."""
    d1 = _cross(c[0], c[1], d[0], d[1], a[0], a[1])
    d2 = _cross(c[0], c[1], d[0], d[1], b[0], b[1])
    d3 = _cross(a[0], a[1], b[0], b[1], c[0], c[1])
    d4 = _cross(a[0], a[1], b[0], b[1], d[0], d[1])
    if ((d1 > 0 > d2) or (d1 < 0 < d2)) and ((d3 > 0 > d4) or (d3 < 0 < d4)):
        return True
    # collinear or touching cases
    return (
        (d1 == 0 and point_segment_distance(a[0], a[1], c, d) == 0.0)
        or (d2 == 0 and point_segment_distance(b[0], b[1], c, d) == 0.0)
        or (d3 == 0 and point_segment_distance(c[0], c[1], a, b) == 0.0)
        or (d4 == 0 and point_segment_distance(d[0], d[1], a, b) == 0.0)
    )


def segment_distance(a: Point, b: Point, c: Point, d: Point) -> float:
    """Distance between the segments a–b and c–d (0 if they intersect)."""
    if segments_intersect(a, b, c, d):
        return 0.0
    return min(
        point_segment_distance(a[0], a[1], c, d),
        point_segment_distance(b[0], b[1], c, d),
        point_segment_distance(c[0], c[1], a, b),
        point_segment_distance(d[0], d[1], a, b),
    )


def point_in_polygon(px: float, py: float, poly: Sequence[Point]) -> bool:
    """Even-odd rule: True if (px, py) is strictly inside ``poly``."""
    inside = False
    n = len(poly)
    for i in range(n):
        x1, y1 = poly[i]
        x2, y2 = poly[(i + 1) % n]
        if (y1 > py) != (y2 > py):
            x_at = x1 + (py - y1) * (x2 - x1) / (y2 - y1)
            if px < x_at:
                inside = not inside
    return inside


def edges(poly: Sequence[Point]) -> list[tuple[Point, Point]]:
    """The polygon's edges as (start, end) pairs, closing the loop."""
    return [(poly[i], poly[(i + 1) % len(poly)]) for i in range(len(poly))]


Edge = tuple[float, float, float, float, float]
"""One edge a–b as (ax, ay, dx, dy, den): start, direction b − a and its squared length."""


@dataclass(frozen=True, slots=True)
class Outline:
    """A polygon with what the distance queries need of it, worked out once: its vertices,
    edges (start, end), :data:`Edge` rows and bounding box (xmin, ymin, xmax, ymax). A static
    obstacle keeps one for the run; the footprint makes one per pose, shared by every
    obstacle it is measured against."""

    vertices: tuple[Point, ...]
    edges: list[tuple[Point, Point]]
    table: list[Edge]
    box: tuple[float, float, float, float]

    @classmethod
    def of(cls, poly: Sequence[Point]) -> Outline:
        """The outline of ``poly`` (vertices in order, either sense)."""
        pairs = edges(poly)
        table = []
        for a, b in pairs:
            ax, ay = a
            dx, dy = b[0] - ax, b[1] - ay
            table.append((ax, ay, dx, dy, dx * dx + dy * dy))
        xs, ys = [x for x, _ in poly], [y for _, y in poly]
        return cls(tuple(poly), pairs, table, (min(xs), min(ys), max(xs), max(ys)))


def least_point_edge_distance(points: Sequence[Point], table: Sequence[Edge]) -> float:
    """The least :func:`point_segment_distance` from any of ``points`` to any edge of
    ``table`` (the same arithmetic, so the same value to the last bit; inf if either is
    empty)."""
    best = INF
    hypot = math.hypot
    for ax, ay, dx, dy, den in table:
        for px, py in points:
            qx, qy = px - ax, py - ay
            t = 0.0 if den == 0.0 else max(0.0, min(1.0, (qx * dx + qy * dy) / den))
            d = hypot(qx - t * dx, qy - t * dy)
            if d < best:
                best = d
    return best


def _edges_cross(p_edges: list[tuple[Point, Point]], q_edges: list[tuple[Point, Point]]) -> bool:
    """True if an edge of one list shares a point with an edge of the other: the pairs whose
    bounding boxes are apart (compared exactly: no arithmetic) cannot, and are not tested."""
    for a, b in p_edges:
        ax, ay, bx, by = a[0], a[1], b[0], b[1]
        x0, x1 = (ax, bx) if ax <= bx else (bx, ax)
        y0, y1 = (ay, by) if ay <= by else (by, ay)
        for c, d in q_edges:
            cx, dx = c[0], d[0]
            if (cx < x0 and dx < x0) or (cx > x1 and dx > x1):
                continue
            cy, dy = c[1], d[1]
            if (cy < y0 and dy < y0) or (cy > y1 and dy > y1):
                continue
            if segments_intersect(a, b, c, d):
                return True
    return False


def polygon_distance(p: Sequence[Point] | Outline, q: Sequence[Point] | Outline) -> float:
    """Distance between two polygons (areas): 0 if they overlap, touch or one contains the other.

    Apart from those cases it is the least distance from a vertex of one to an edge of the
    other (the distances :func:`segment_distance` takes the least of, over every pair of
    edges); when the bounding boxes are apart no edge can cross or hold the other polygon,
    so those tests are skipped. Either polygon may come as its :class:`Outline`.
    """
    p = p if isinstance(p, Outline) else Outline.of(p)
    q = q if isinstance(q, Outline) else Outline.of(q)
    (px0, py0, px1, py1), (qx0, qy0, qx1, qy1) = p.box, q.box
    if not (px1 < qx0 or qx1 < px0 or py1 < qy0 or qy1 < py0):  # the boxes share a point
        pv, qv = p.vertices, q.vertices
        if point_in_polygon(pv[0][0], pv[0][1], qv) or point_in_polygon(qv[0][0], qv[0][1], pv):
            return 0.0
        if _edges_cross(p.edges, q.edges):
            return 0.0
    return min(least_point_edge_distance(p.vertices, q.table),
               least_point_edge_distance(q.vertices, p.table))


def polygon_circle_distance(poly: Sequence[Point] | Outline, cx: float, cy: float,
                            radius: float) -> float:
    """Signed distance from a polygon (area, or its :class:`Outline`) to a disc: negative
    when they overlap."""
    outline = poly if isinstance(poly, Outline) else Outline.of(poly)
    edge = least_point_edge_distance(((cx, cy),), outline.table)
    if point_in_polygon(cx, cy, outline.vertices):
        return -edge - radius
    return edge - radius


def rectangle(
    x: float, y: float, cos_t: float, sin_t: float, front: float, back: float, half_w: float
) -> list[Point]:
    """Corners (world) of a body rectangle spanning body x ∈ [−back, front], y ∈ ±half_w."""
    out = []
    for bx, by in ((front, half_w), (-back, half_w), (-back, -half_w), (front, -half_w)):
        out.append((x + bx * cos_t - by * sin_t, y + bx * sin_t + by * cos_t))
    return out


def cone_segment(
    px: float, py: float, e1x: float, e1y: float, e2x: float, e2y: float, a: Point, b: Point
) -> float:
    """Nearest distance from the apex (px, py) to the part of segment a–b inside a cone.

    The cone is the wedge from edge direction e1 counter-clockwise to e2 (unit vectors, opening
    below π). Returns ``inf`` if no part of the segment lies inside.
    """
    hit = cone_segment_hit(px, py, e1x, e1y, e2x, e2y, a, b)
    return INF if hit is None else hit[0]


def cone_segment_hit(
    px: float, py: float, e1x: float, e1y: float, e2x: float, e2y: float, a: Point, b: Point
) -> tuple[float, float, float] | None:
    """As :func:`cone_segment`: (distance, hx, hy) with (hx, hy) the nearest point inside the
    cone relative to the apex, or None if no part of the segment lies inside."""
    ax, ay = a[0] - px, a[1] - py
    dx, dy = b[0] - a[0], b[1] - a[1]
    lo, hi = 0.0, 1.0
    # inside ⇔ cross(e1, q) ≥ 0 and cross(q, e2) ≥ 0, q = a + t d: each linear in t
    for c0, c1 in (
        (e1x * ay - e1y * ax, e1x * dy - e1y * dx),
        (ax * e2y - ay * e2x, dx * e2y - dy * e2x),
    ):
        if c1 == 0.0:
            if c0 < 0.0:
                return None
        elif c1 > 0.0:
            lo = max(lo, -c0 / c1)
        else:
            hi = min(hi, -c0 / c1)
    if lo > hi:
        return None
    den = dx * dx + dy * dy
    t = 0.0 if den == 0.0 else -(ax * dx + ay * dy) / den
    t = max(lo, min(hi, t))
    hx, hy = ax + t * dx, ay + t * dy
    return math.hypot(hx, hy), hx, hy


def cone_circle(
    px: float,
    py: float,
    ux: float,
    uy: float,
    cos_half: float,
    edge_dirs: tuple[Point, Point],
    cx: float,
    cy: float,
    radius: float,
) -> float:
    """Nearest distance from the apex to the part of a disc inside the cone (axis u), or inf."""
    hit = cone_circle_hit(px, py, ux, uy, cos_half, edge_dirs, cx, cy, radius)
    return INF if hit is None else hit[0]


def cone_circle_hit(
    px: float,
    py: float,
    ux: float,
    uy: float,
    cos_half: float,
    edge_dirs: tuple[Point, Point],
    cx: float,
    cy: float,
    radius: float,
) -> tuple[float, float, float] | None:
    """As :func:`cone_circle`: (distance, ex, ey) with (ex, ey) the unit direction from the
    apex to the nearest point inside the cone, or None if no part of the disc lies inside."""
    qx, qy = cx - px, cy - py
    dist = math.hypot(qx, qy)
    if dist <= radius:
        return 0.0, ux, uy
    if qx * ux + qy * uy >= dist * cos_half:
        return dist - radius, qx / dist, qy / dist
    # the disc's nearest point is outside the cone: the answer lies on one of the edge rays
    best: tuple[float, float, float] | None = None
    for ex, ey in edge_dirs:
        along = qx * ex + qy * ey
        disc = radius * radius - (dist * dist - along * along)
        if along > 0.0 and disc >= 0.0:
            d = along - math.sqrt(disc)
            if best is None or d < best[0]:
                best = (d, ex, ey)
    return best
