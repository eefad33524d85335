"""The solvability planner: straight lines in empty rooms, walls that block, gaps that do not."""

import math

from hil_emulator.geometry import point_segment_distance
from hil_emulator.scenario import parse_scenario
from lab.sweep.planner import (
    CELL_M,
    inflation_radius_m,
    plan,
    static_distance,
    widest_clearance_m,
)
from lab.sweep.shapes import rectangle


def room(obstacles: list[dict], start=(0.6, 0.6), goal=(4.3, 3.3)) -> dict:
    return {"bounds": {"min": [0.0, 0.0], "max": [5.0, 4.0]},
            "start": {"x": start[0], "y": start[1], "heading_deg": 0.0},
            "goal": {"waypoints": [list(goal)]}, "obstacles": obstacles}


def wall_with_gap(gap_m: float) -> list[dict]:
    """A 0.1 m wall across the room at x = 2.5 with a door of ``gap_m`` centred at y = 2."""
    return [rectangle(2.45, 0.0, 2.55, 2.0 - gap_m / 2),
            rectangle(2.45, 2.0 + gap_m / 2, 2.55, 4.0)]


def test_empty_room_way_is_the_straight_line() -> None:
    for goal in [(4.3, 3.3), (4.4, 0.6), (0.7, 3.4), (3.1, 2.2)]:
        way = plan(parse_scenario(room([], goal=goal), "empty.toml"))
        assert way is not None
        assert abs(way.length_m - math.dist((0.6, 0.6), goal)) < 0.2 * CELL_M
        assert way.waypoints[0] == (0.6, 0.6) and way.waypoints[-1] == goal


def test_wall_without_a_wide_enough_gap_blocks() -> None:
    # the footprint is 0.45 m wide: a 0.45 m door is too narrow once inflated by the margin
    assert plan(parse_scenario(room(wall_with_gap(0.45)), "narrow.toml")) is None
    assert plan(parse_scenario(room(wall_with_gap(0.0)), "closed.toml")) is None


def test_a_door_one_and_a_third_footprints_wide_lets_through() -> None:
    scenario = parse_scenario(room(wall_with_gap(0.6)), "door.toml")
    way = plan(scenario)
    assert way is not None
    # the way goes through the door, so it is longer than the straight line
    assert way.length_m > math.dist((0.6, 0.6), (4.3, 3.3)) + 0.05
    crossing = [(a, b) for a, b in zip(way.waypoints, way.waypoints[1:], strict=False)
                if a[0] <= 2.5 <= b[0]]
    (a, b), = crossing
    y = a[1] + (2.5 - a[0]) * (b[1] - a[1]) / (b[0] - a[0])
    assert abs(y - 2.0) < 0.3 - 0.225


def test_goal_inside_an_obstacle_is_unsolvable() -> None:
    box = rectangle(4.0, 3.0, 4.6, 3.6)
    assert plan(parse_scenario(room([box]), "goal_in_box.toml")) is None


def test_way_keeps_the_inflation_radius_from_obstacles_by_exact_geometry() -> None:
    boxes = [rectangle(1.5, 1.0, 2.0, 2.6), rectangle(3.0, 1.6, 3.4, 4.0)]
    scenario = parse_scenario(room(boxes), "two_boxes.toml")
    way = plan(scenario)
    radius = inflation_radius_m(scenario)
    polygons = [[tuple(v) for v in box["vertices"]] for box in boxes]
    for a, b in zip(way.waypoints, way.waypoints[1:], strict=False):
        for k in range(51):
            x, y = a[0] + k / 50 * (b[0] - a[0]), a[1] + k / 50 * (b[1] - a[1])
            nearest = min(point_segment_distance(x, y, p, q)
                          for vs in polygons for p, q in zip(vs, vs[1:] + vs[:1], strict=True))
            walls = min(x, 5.0 - x, y, 4.0 - y)
            # sampled every half cell, a segment may pass a corner by up to a quarter cell
            assert min(nearest, walls) > radius - 0.25 * CELL_M


def test_static_distance_matches_point_segment_distance() -> None:
    import numpy as np

    scenario = parse_scenario(room([rectangle(2.0, 1.0, 3.0, 2.0)]), "box.toml")
    xs, ys = np.array([2.5, 1.0, 3.5, 2.5]), np.array([1.5, 1.5, 2.5, 0.4])
    d = static_distance(scenario, xs, ys)
    assert d[0] == 0.0  # inside the box
    assert math.isclose(d[1], 1.0) and math.isclose(d[2], math.hypot(0.5, 0.5))
    assert math.isclose(d[3], 0.4)  # nearer the wall than the box


def test_the_widest_way_is_as_wide_as_the_door_it_must_pass() -> None:
    # start and goal 0.6 m from the walls: a door of 0.8 m leaves half of it, a wider door the
    # start's own clearance (to the grid's resolution)
    for gap_m, clearance_m in [(0.8, 0.4), (1.0, 0.5), (2.0, 0.6)]:
        scenario = parse_scenario(room(wall_with_gap(gap_m)), f"door{gap_m}.toml")
        assert abs(widest_clearance_m(scenario) - clearance_m) <= CELL_M / 2


def test_the_widest_way_takes_the_wider_of_two_doors() -> None:
    doors = [rectangle(2.45, 0.0, 2.55, 1.0), rectangle(2.45, 1.5, 2.55, 2.7),
             rectangle(2.45, 3.4, 2.55, 4.0)]   # 0.5 m at y = 1.25, 0.7 m at y = 3.05
    scenario = parse_scenario(room(doors), "two_doors.toml")
    assert abs(widest_clearance_m(scenario) - 0.35) <= CELL_M / 2
