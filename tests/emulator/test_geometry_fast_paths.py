"""The emulator's cached and pruned geometry gives exactly what the plain definitions give:
polygon distances from Outlines, the exact clearance measured nearest first, obstacle offsets
asked twice, static obstacle states made once."""

from __future__ import annotations

import math

import numpy as np

from hil_emulator import geometry
from hil_emulator.vehicle import VehicleParams
from hil_emulator.world import (
    Bounds,
    Circle,
    ClearanceMonitor,
    ConstantVelocity,
    Footprint,
    ObstacleSpec,
    Polygon,
    RandomWalk,
    Static,
    World,
)

BOUNDS = Bounds(0.0, 0.0, 6.0, 6.0)
FOOTPRINT = Footprint(VehicleParams())


def brute_polygon_distance(p: list, q: list) -> float:
    """The definition: 0 on any crossing or containment, else the least edge-pair distance."""
    p_edges, q_edges = geometry.edges(p), geometry.edges(q)
    if (any(geometry.segments_intersect(a, b, c, d) for a, b in p_edges for c, d in q_edges)
            or geometry.point_in_polygon(*p[0], q) or geometry.point_in_polygon(*q[0], p)):
        return 0.0
    return min(geometry.segment_distance(a, b, c, d) for a, b in p_edges for c, d in q_edges)


def random_rectangle(rng: np.random.Generator) -> list:
    theta = rng.uniform(-math.pi, math.pi)
    return geometry.rectangle(rng.uniform(0.0, 2.0), rng.uniform(0.0, 2.0), math.cos(theta),
                              math.sin(theta), rng.uniform(0.05, 0.6), rng.uniform(0.05, 0.6),
                              rng.uniform(0.05, 0.4))


def test_polygon_distance_from_outlines_is_the_definition_to_the_last_bit() -> None:
    rng = np.random.default_rng(9)
    overlapping = 0
    for _ in range(3000):
        p, q = random_rectangle(rng), random_rectangle(rng)
        expected = brute_polygon_distance(p, q)
        overlapping += expected == 0.0
        assert geometry.polygon_distance(p, q) == expected
        assert geometry.polygon_distance(geometry.Outline.of(p), geometry.Outline.of(q)) == expected
    assert 300 < overlapping < 2700  # both cases were exercised


def world_with_movers(seed: int) -> World:
    rng = np.random.default_rng(seed)
    specs = []
    for k in range(10):
        x, y = rng.uniform(0.8, 5.2, size=2)
        if k % 2:
            shape = Circle(float(x), float(y), float(rng.uniform(0.1, 0.4)))
        else:
            h = float(rng.uniform(0.1, 0.4))
            shape = Polygon(((x - h, y - h), (x + h, y - h), (x + h, y + h), (x - h, y + h)))
        motion = (Static(), ConstantVelocity(0.3, -0.2), RandomWalk(0.4, 0.5, 2.0))[k % 3]
        specs.append(ObstacleSpec(shape, motion))
    return World(BOUNDS, specs, seed)


def test_exact_clearance_is_the_least_distance_to_everything() -> None:
    w = world_with_movers(3)
    monitor = ClearanceMonitor(w, FOOTPRINT, 1.0, 5.0)
    rng = np.random.default_rng(4)
    for step in range(400):
        t = 0.05 * step
        x, y, theta = rng.uniform(0.3, 5.7), rng.uniform(0.3, 5.7), rng.uniform(-3.0, 3.0)
        poly = FOOTPRINT.polygon(x, y, theta)
        everything = [max(0.0, FOOTPRINT.wall_distance(BOUNDS, x, y, theta))]
        everything += [ob.distance_to_polygon(t, poly) for ob in w.obstacles]
        assert monitor.clearance(t, x, y, theta) == min(everything)


def test_an_offset_asked_twice_leaves_the_random_walk_as_it_was() -> None:
    once, twice = world_with_movers(5), world_with_movers(5)
    for step in range(600):
        t = 0.037 * step
        for a, b in zip(once.obstacles, twice.obstacles, strict=True):
            b.offset(t)
            assert a.offset(t) == b.offset(t)
            assert a.state(t) == b.state(t)


def test_a_static_obstacle_state_is_a_fresh_copy_each_time() -> None:
    w = World(BOUNDS, [ObstacleSpec(Circle(2.0, 3.0, 0.2))], 1)
    first = w.obstacle_states(0.0)[0]
    first["x"] = 99.0
    assert w.obstacle_states(1.0)[0] == {"x": 2.0, "y": 3.0, "vx": 0.0, "vy": 0.0}
