"""The route over the remembered map: straight when nothing is in the way, out of a U round its
arm, remembering what the grid forgot, made good only by motion."""

import math

import numpy as np
import pytest
from vehicles import CH3_VEHICLE

from pi_controller.estimation.estimator import Pose
from pi_controller.guarded.evidence_grid import EvidenceGrid
from pi_controller.guarded.route import Route, RouteParams

G = CH3_VEHICLE
START = Pose(0.0, 0.0, 0.0)
GOAL = (3.0, 0.0)


def settled(route: Route, pose: Pose, goal: tuple[float, float], t_s: float = 0.0,
            cycles: int = 60) -> Route:
    """``route`` after ``cycles`` cycles (20 ms apart from ``t_s``) at ``pose``."""
    for k in range(cycles):
        route.update(t_s + 0.02 * k, pose, goal)
    return route


def u_open_towards_the_start(rect, grid: EvidenceGrid) -> None:
    """A U 1.6 m wide and 1.2 m deep around the vehicle's way, closed 1.6 m ahead of it."""
    rect(grid, 1.6, -0.8, 1.7, 0.8)       # the closed side, across the line to the goal
    rect(grid, 0.4, 0.8, 1.7, 0.9)        # left arm
    rect(grid, 0.4, -0.9, 1.7, -0.8)      # right arm


def crosses(a: tuple[float, float], b: tuple[float, float], x_m: float, y0: float,
            y1: float) -> bool:
    """True if segment a–b crosses the vertical segment x = ``x_m``, y in [y0, y1]."""
    if (a[0] - x_m) * (b[0] - x_m) > 0.0 or a[0] == b[0]:
        return False
    y = a[1] + (x_m - a[0]) / (b[0] - a[0]) * (b[1] - a[1])
    return y0 <= y <= y1


def test_with_nothing_remembered_the_aim_is_the_goal():
    route = settled(Route(G, EvidenceGrid(G)), START, GOAL)
    assert route.aim(START) == GOAL
    assert route.value_at(0.0, 0.0) == pytest.approx(3.0, abs=0.1)


def test_a_goal_beyond_the_window_is_priced_by_its_straight_distance():
    route = settled(Route(G, EvidenceGrid(G)), START, (20.0, 0.0))
    assert route.value_at(0.0, 0.0) == pytest.approx(20.0, abs=0.1)
    assert route.aim(START) == (20.0, 0.0)


def test_unarmed_the_route_leaves_the_aim_at_the_goal_even_in_a_u(rect):
    grid = EvidenceGrid(G)
    u_open_towards_the_start(rect, grid)
    route = settled(Route(G, grid), START, GOAL, cycles=100)
    assert route.value_at(0.0, 0.0) > 3.0 + 1.0          # the way out and round is longer
    assert not route.detour
    assert route.aim(START) == GOAL


def test_out_of_a_u_the_aim_leads_round_an_arm(rect):
    grid = EvidenceGrid(G)
    u_open_towards_the_start(rect, grid)
    route = Route(G, grid)
    route.arm(0.0)                                       # the stuck watch fired
    settled(route, START, GOAL, cycles=100)
    assert route.value_at(0.0, 0.0) > 3.0 + 1.0          # the way out and round is longer
    assert route.detour
    aim = route.aim(START)
    assert aim != GOAL
    assert not crosses((0.0, 0.0), aim, 1.6, -0.9, 0.9)   # not at the closed side
    # heading out of the mouth towards one of the arms' ends
    assert abs(aim[1]) > 0.3 or aim[0] < 0.0
    # follow the aims from the start: the walk leaves the U and reaches the goal
    pose, walked = START, 0.0
    for _ in range(80):
        aim = route.aim(pose)
        step = min(0.2, math.hypot(aim[0] - pose.x_m, aim[1] - pose.y_m))
        heading = math.atan2(aim[1] - pose.y_m, aim[0] - pose.x_m)
        nxt = (pose.x_m + step * math.cos(heading), pose.y_m + step * math.sin(heading))
        assert not crosses((pose.x_m, pose.y_m), nxt, 1.6, -0.9, 0.9)
        walked += step
        pose = Pose(nxt[0], nxt[1], heading)
        if math.hypot(GOAL[0] - pose.x_m, GOAL[1] - pose.y_m) < 0.1:
            break
    assert math.hypot(GOAL[0] - pose.x_m, GOAL[1] - pose.y_m) < 0.1
    assert walked < 3.0 + 2 * 1.2 + 1.0


def test_the_route_remembers_walls_the_grid_has_forgotten(rect):
    grid = EvidenceGrid(G)
    u_open_towards_the_start(rect, grid)
    route = settled(Route(G, grid), START, GOAL, cycles=100)
    around = route.value_at(0.0, 0.0)
    grid.decay_to(0.0)
    grid.decay_to(20.0)                                   # the grid's 6 s decay: all gone
    assert len(grid.occupied_points(0.0, 0.0, 4.0)) == 0
    settled(route, START, GOAL, t_s=20.0, cycles=100)
    assert route.value_at(0.0, 0.0) == pytest.approx(around, abs=0.05)
    assert route.remembered(22.0).sum() > 0
    settled(route, START, GOAL, t_s=route.params.memory_s + 1.0, cycles=150)
    assert not route.remembered(route.params.memory_s + 4.0).any()
    assert route.value_at(0.0, 0.0) == pytest.approx(3.0, abs=0.1)
    assert route.aim(START) == GOAL


def test_a_wall_newly_seen_raises_the_field_and_is_not_a_step_back(rect):
    grid = EvidenceGrid(G)
    route = Route(G, grid)
    route.arm(0.0)
    settled(route, START, GOAL)
    before = route.value_at(0.0, 0.0)
    u_open_towards_the_start(rect, grid)
    settled(route, START, GOAL, t_s=2.0, cycles=100)
    assert route.value_at(0.0, 0.0) > before + 1.0
    # no motion, no gain, whatever the field did
    assert route.gain((0.0, 0.0), (0.0, 0.0)) == 0.0
    # on the detour, a step towards the aim, down the field's slope, is a gain at most its
    # dearest weighted length, although it leads away from the goal
    assert route.detour
    aim = route.aim(START)
    length = math.hypot(*aim)
    step = (0.3 * aim[0] / length, 0.3 * aim[1] / length)
    assert math.hypot(GOAL[0] - step[0], GOAL[1] - step[1]) > 3.0 - 0.05
    assert 0.0 < route.gain((0.0, 0.0), step) <= 0.3 * math.sqrt(2.0) * (
        1.0 + route.params.near_cost)
    # with no detour, the gain is the straight distance made good towards the goal
    open_route = settled(Route(G, EvidenceGrid(G)), START, GOAL)
    assert not open_route.detour
    assert open_route.gain((0.0, 0.0), (0.5, 0.0)) == pytest.approx(0.5)


def test_the_body_forgets_what_it_stands_on(rect):
    grid = EvidenceGrid(G)
    rect(grid, 0.9, -0.1, 1.1, 0.1)       # a small box on the way
    route = settled(Route(G, grid), START, GOAL)
    i, j = route.index(1.0, 0.0)
    assert route.remembered(1.2)[i, j]
    grid.reset()                           # it was a mover: gone from the grid too
    settled(route, Pose(1.0, 0.0, 0.0), GOAL, t_s=1.5, cycles=10)
    assert not route.remembered(1.8)[i, j]


def test_the_window_follows_the_vehicle_and_keeps_what_it_remembers(rect):
    grid = EvidenceGrid(G)
    rect(grid, 1.6, -0.5, 1.7, 0.5)
    route = settled(Route(G, grid), START, GOAL)
    x0 = route.x0_m
    grid.reset()
    pose = Pose(2.0, 2.0, 0.0)             # far enough to shift both windows
    settled(route, pose, GOAL, t_s=1.5, cycles=10)
    assert route.x0_m != x0
    i, j = route.index(1.65, 0.0)
    assert route.remembered(1.8)[i, j]
    assert not route.remembered(1.8)[route.index(1.65, 1.5)]


def test_reset_forgets_everything(rect):
    grid = EvidenceGrid(G)
    u_open_towards_the_start(rect, grid)
    route = settled(Route(G, grid), START, GOAL, cycles=100)
    route.reset()
    assert not route.remembered(2.0).any()
    assert route.value_at(0.0, 0.0) == pytest.approx(3.0, abs=0.1)


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="cell_m"):
        RouteParams(cell_m=2.0)
    with pytest.raises(ValueError, match="sweeps_per_cycle"):
        RouteParams(sweeps_per_cycle=0)
    with pytest.raises(ValueError, match="whole number of the evidence grid's cells"):
        Route(G, EvidenceGrid(G), RouteParams(cell_m=0.07))


def test_every_cost_is_finite_so_a_smeared_gap_stays_a_way(rect):
    grid = EvidenceGrid(G)
    rect(grid, 1.0, -4.0, 1.1, 4.0)        # a wall across the whole window
    route = settled(Route(G, grid), START, GOAL, cycles=200)
    value = route.value_at(0.0, 0.0)
    assert np.isfinite(value)
    assert value > 3.0                      # through the wall, dearly, or round beyond it


def test_a_return_heard_past_a_remembered_cell_forgets_it_and_silence_does_not(rect):
    grid = EvidenceGrid(G)
    rect(grid, 1.0, -0.05, 1.1, 0.05)      # a mover, straight ahead on the front axis
    route = settled(Route(G, grid), START, GOAL, cycles=10)
    box = route.index(1.05, 0.0)
    assert route.remembered(0.2)[box]
    silence = tuple(None for _ in G.rangers)
    for k in range(40):                     # no echo: the grid empties the cone ...
        grid.update(0.2 + 0.02 * k, START, silence)
    assert not grid.occupied(1.05, 0.0)
    settled(route, START, GOAL, t_s=1.0, cycles=10)
    assert route.remembered(1.2)[box]       # ... the route keeps it: a slanted wall is silent too
    front = tuple(3.5 if m.name == "front" else None for m in G.rangers)
    grid.update(1.2, START, front)          # a return from beyond it: the sound passed there
    settled(route, START, GOAL, t_s=1.2, cycles=10)
    assert not route.remembered(1.4)[box]


def dead_end_channel(rect, grid: EvidenceGrid) -> None:
    """A channel 0.4 m wide along y = 0 from x = −2 to its closed end at x = 1.0, between
    walls 0.5 m thick: as narrow and as thick as smeared arcs leave them, every cell of it
    within the body's half-width of a wall."""
    rect(grid, -2.0, 0.2, 1.5, 0.7)
    rect(grid, -2.0, -0.7, 1.5, -0.2)
    rect(grid, 1.0, -0.2, 1.5, 0.2)


def test_the_way_the_body_came_in_stays_a_way_out_of_a_dead_end(rect):
    goal, inside = (2.5, 0.0), Pose(0.6, 0.0, 0.0)
    grid = EvidenceGrid(G)
    dead_end_channel(rect, grid)
    placed = Route(G, grid)
    placed.arm(0.0)
    settled(placed, inside, goal, cycles=200)
    # set down inside, the channel is as dear as the walls: the way out is not back
    assert placed.aim(inside)[0] > inside.x_m - 0.1
    drove = Route(G, grid)
    drove.arm(0.0)
    for k in range(311):                    # in along y = 0 from x = −2.5 at 0.5 m/s
        drove.update(0.02 * k, Pose(-2.5 + 0.01 * k, 0.0, 0.0), goal)
    settled(drove, inside, goal, t_s=6.3, cycles=200)
    # the cells the axle passed over cost their length: back out the way it came, and round
    assert drove.value_at(-1.5, 0.0) < drove.value_at(0.9, 0.0)
    assert drove.detour
    aim = drove.aim(inside)
    assert aim[0] < inside.x_m - 0.5 and abs(aim[1]) < 0.1
