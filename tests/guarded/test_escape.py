"""The recovery's transitions, on maps built by hand and poses placed by hand."""

import math

import numpy as np
import pytest
from vehicles import LAB_VEHICLE

from pi_controller.estimation.estimator import Pose
from pi_controller.guarded.escape import Escape, EscapeParams, Phase
from pi_controller.guarded.evidence_grid import EvidenceGrid
from pi_controller.guarded.trail import Trail

G = LAB_VEHICLE
GOAL = (0.0, 3.0)  # north, while the tests' poses mostly face east: a turn is needed


def driven_east(to_x_m: float = 0.0, from_x_m: float = -1.0) -> Trail:
    """The trail of a drive east along y = 0 from ``from_x_m`` to ``to_x_m``, m."""
    trail = Trail()
    for x in np.arange(from_x_m, to_x_m + 1e-9, 0.05):
        trail.add(Pose(float(x), 0.0, 0.0))
    return trail


def escape_on(grid: EvidenceGrid, trail: Trail | None = None, **changes) -> Escape:
    return Escape(G, grid, driven_east() if trail is None else trail, EscapeParams(**changes))


def test_backing_off_keeps_to_the_trail():
    # it came 0.1 m straight east: the rear edge's middle may go half a width past the trail's
    # first point, so the axle may back to x = -0.1 - w/2 + l/2
    escape = escape_on(EvidenceGrid(G), driven_east(from_x_m=-0.1), back_m=0.5)
    escape.start(0.0, Pose(0.0, 0.0, 0.0), 3.0)
    limit = -0.1 - G.footprint_width_m / 2.0 + G.footprint_length_m / 2.0
    escape.step(0.5, Pose(limit + 0.01, 0.0, 0.0), GOAL)
    assert escape.phase is Phase.BACK_OFF
    escape.step(1.0, Pose(limit - 0.02, 0.0, 0.0), GOAL)
    assert escape.phase is Phase.TURN


def test_it_starts_by_backing_off_straight():
    escape = escape_on(EvidenceGrid(G))
    escape.start(0.0, Pose(0.0, 0.0, 0.0), 3.0)
    wr, wl = escape.step(0.0, Pose(0.0, 0.0, 0.0), GOAL)
    assert escape.phase is Phase.BACK_OFF
    assert wr == wl < 0.0
    assert G.speeds(wr, wl)[0] == pytest.approx(-escape.params.back_mps)


def test_backing_off_ends_after_its_distance():
    escape = escape_on(EvidenceGrid(G), back_m=0.3)
    escape.start(0.0, Pose(0.0, 0.0, 0.0), 3.0)
    escape.step(1.0, Pose(-0.2, 0.0, 0.0), GOAL)
    assert escape.phase is Phase.BACK_OFF
    escape.step(2.0, Pose(-0.31, 0.0, 0.0), GOAL)
    assert escape.phase is Phase.TURN


def test_backing_off_ends_at_once_when_the_map_shows_something_behind(rect):
    grid = EvidenceGrid(G)
    rect(grid, -0.3, -0.5, -0.2, 0.5)          # 7.5 cm behind the rear edge
    escape = escape_on(grid, rear_free_m=0.15)
    escape.start(0.0, Pose(0.0, 0.0, 0.0), 3.0)
    wr, wl = escape.step(0.0, Pose(0.0, 0.0, 0.0), GOAL)
    assert escape.phase is Phase.TURN
    assert wr == -wl                            # already turning in place


def test_backing_off_ends_after_its_time_limit():
    escape = escape_on(EvidenceGrid(G), back_max_s=3.0)
    escape.start(0.0, Pose(0.0, 0.0, 0.0), 3.0)
    escape.step(3.0, Pose(-0.05, 0.0, 0.0), GOAL)  # barely moved: wheels slipping
    assert escape.phase is Phase.TURN


def test_it_turns_to_the_freest_remembered_direction(rect):
    grid = EvidenceGrid(G)
    rect(grid, 0.4, -2.0, 0.6, 2.0)            # wall ahead (the goal lies beyond it)
    rect(grid, -2.0, 0.4, 0.6, 0.6)            # wall on the left, remembered, out of sight
    rect(grid, -0.6, -2.0, -0.4, 2.0)          # wall behind
    escape = escape_on(grid, back_m=0.0)
    here = Pose(0.0, 0.0, 0.0)
    escape.start(0.0, here, 3.0)
    wr, wl = escape.step(0.0, here, (3.0, 0.0))
    assert escape.phase is Phase.TURN
    assert escape.target_rad == pytest.approx(-math.pi / 2.0, abs=math.radians(20.0))
    assert wr < 0.0 < wl                       # clockwise, towards the open side
    assert escape.side == 1                    # the wall ahead is then kept on the left
    escape.step(1.0, Pose(0.0, 0.0, escape.target_rad + math.radians(5.0)), (3.0, 0.0))
    assert escape.phase is Phase.FOLLOW


def test_ties_go_to_the_direction_nearest_the_goal():
    escape = escape_on(EvidenceGrid(G), back_m=0.0)   # nothing anywhere: all equally free
    here = Pose(0.0, 0.0, math.pi)
    escape.start(0.0, here, 3.0)
    escape.step(0.0, here, (0.0, 3.0))
    assert escape.target_rad == pytest.approx(math.pi / 2.0, abs=1e-9)


def following(grid: EvidenceGrid, side: int, start_goal_m: float = 3.0) -> Escape:
    escape = escape_on(grid)
    escape.start(0.0, Pose(0.0, 0.0, 0.0), start_goal_m)
    escape.phase, escape.side = Phase.FOLLOW, side
    return escape


def test_following_keeps_the_boundary_at_the_gap(rect):
    grid = EvidenceGrid(G)
    rect(grid, -2.0, 0.5, 2.0, 0.7)            # a wall on the left, 0.4 m from the flank
    escape = following(grid, side=1, start_goal_m=1.0)
    far_goal = (0.0, -5.0)                     # farther than at the start: no leaving
    wr, wl = escape.step(0.0, Pose(0.0, 0.0, 0.0), far_goal)
    assert escape.phase is Phase.FOLLOW
    v, omega = G.speeds(wr, wl)
    assert v == pytest.approx(escape.params.follow_mps)
    assert omega > 0.0                         # too far: closes on the wall
    wr, wl = escape.step(0.1, Pose(0.0, 0.35, 0.0), far_goal)  # 5 cm from the wall
    assert G.speeds(wr, wl)[1] < 0.0           # too near: opens away from it


def test_following_turns_away_in_place_when_blocked_ahead(rect):
    grid = EvidenceGrid(G)
    rect(grid, 0.3, -1.0, 0.5, 1.0)
    escape = following(grid, side=1, start_goal_m=1.0)
    wr, wl = escape.step(0.0, Pose(0.0, 0.0, 0.0), (0.0, -5.0))
    v, omega = G.speeds(wr, wl)
    assert v == 0.0 and omega < 0.0            # obstacle kept on the left: turn right


def test_following_swings_round_a_lost_boundary():
    escape = following(EvidenceGrid(G), side=-1, start_goal_m=1.0)
    wr, wl = escape.step(0.0, Pose(0.0, 0.0, 0.0), (0.0, -5.0))
    v, omega = G.speeds(wr, wl)
    assert v > 0.0 and omega < 0.0             # boundary on the right: arc right


def test_following_hands_back_when_the_goal_is_free_and_nearer(rect):
    grid = EvidenceGrid(G)
    rect(grid, -2.0, 0.5, 2.0, 0.7)
    escape = following(grid, side=1, start_goal_m=3.5)
    escape.step(0.0, Pose(0.0, 0.0, 0.0), (0.0, 3.0))    # goal beyond the wall: stays
    assert escape.phase is Phase.FOLLOW
    escape.step(0.1, Pose(0.0, 0.0, 0.0), (3.0, 0.0))    # goal ahead, free, nearer: done
    assert escape.phase is Phase.DONE
    assert not escape.active
    assert escape.step(0.2, Pose(0.0, 0.0, 0.0), (3.0, 0.0)) == (0.0, 0.0)


def test_following_does_not_leave_while_farther_than_at_the_start():
    escape = following(EvidenceGrid(G), side=1, start_goal_m=2.0)
    escape.step(0.0, Pose(0.0, 0.0, 0.0), (3.0, 0.0))
    assert escape.phase is Phase.FOLLOW


def test_following_gives_up_after_its_time_limit():
    escape = following(EvidenceGrid(G), side=1, start_goal_m=1.0)
    escape.step(escape.params.follow_max_s, Pose(0.0, 0.0, 0.0), (0.0, -5.0))
    assert escape.phase is Phase.DONE


def test_following_hands_back_when_the_boundary_stays_lost():
    escape = following(EvidenceGrid(G), side=1, start_goal_m=1.0)
    far_goal = (0.0, -5.0)
    escape.step(1.0, Pose(0.0, 0.0, 0.0), far_goal)   # swinging round, boundary not seen
    assert escape.phase is Phase.FOLLOW
    escape.step(escape.params.lost_max_s + 0.01, Pose(0.3, 0.2, 1.0), far_goal)
    assert escape.phase is Phase.DONE


def test_a_boundary_in_sight_keeps_the_following_going(rect):
    grid = EvidenceGrid(G)
    rect(grid, -2.0, 0.5, 6.0, 0.7)
    escape = following(grid, side=1, start_goal_m=1.0)
    for k in range(200):                          # 4 s along the wall
        escape.step(0.02 * k, Pose(0.01 * k, 0.0, 0.0), (0.0, -5.0))
    assert escape.phase is Phase.FOLLOW


def test_a_stopped_recovery_hands_back_at_once():
    grid = EvidenceGrid(G)
    escape = Escape(G, grid, Trail())
    escape.start(0.0, Pose(0.0, 0.0, 0.0), 2.0)
    assert escape.active
    escape.stop(0.1, Pose(-0.02, 0.0, 0.0))
    assert not escape.active
    assert escape.step(0.12, Pose(-0.02, 0.0, 0.0), (2.0, 0.0)) == (0.0, 0.0)
