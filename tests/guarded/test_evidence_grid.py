"""The evidence grid: returns and no-echoes in, decay, window recentring, reset and rebase."""

import math

import numpy as np
import pytest
from vehicles import CH3_VEHICLE

from pi_controller.estimation.estimator import Pose
from pi_controller.guarded.evidence_grid import EvidenceGrid, GridParams

HALF_CONE = math.radians(7.5)


def occupied_ys(grid: EvidenceGrid, x_m: float) -> np.ndarray:
    """y (m) of the occupied cell centres in the column holding x = ``x_m``."""
    pts = grid.occupied_points(0.0, 0.0, 4.0)
    column = np.abs(pts[:, 0] - x_m) < grid.params.cell_m / 2.0
    return pts[column, 1]


def test_a_return_marks_the_arc_at_its_range_and_nothing_nearer():
    grid = EvidenceGrid(CH3_VEHICLE)
    grid.update(0.0, Pose(0.0, 0.0, 0.0), (None, 1.0, None))
    front_x = 0.125
    assert grid.distance_along(front_x, 0.0, 0.0, 4.0) == pytest.approx(1.0, abs=0.05)
    ys = occupied_ys(grid, front_x + 1.0)
    arc_half_width = 1.0 * math.tan(HALF_CONE)
    assert ys.max() == pytest.approx(arc_half_width, abs=0.06)
    assert ys.min() == pytest.approx(-arc_half_width, abs=0.06)
    # the cone nearer than the return is free, and nothing was marked outside the cone
    assert not grid.occupied(front_x + 0.5, 0.0)
    pts = grid.occupied_points(0.0, 0.0, 4.0)
    assert np.all(np.hypot(pts[:, 0] - front_x, pts[:, 1]) < 1.0 + 0.06)


def test_side_rangers_mark_along_their_45_degree_axes():
    grid = EvidenceGrid(CH3_VEHICLE)
    grid.update(0.0, Pose(0.0, 0.0, math.pi / 2.0), (0.8, None, 1.5))
    left, right = CH3_VEHICLE.rangers[0], CH3_VEHICLE.rangers[2]
    # heading north: the left ranger looks north-west, the right one north-east
    lx, ly = -left.y_m, left.x_m
    rx, ry = -right.y_m, right.x_m
    assert grid.distance_along(lx, ly, math.radians(135.0), 4.0) == pytest.approx(0.8, abs=0.08)
    assert grid.distance_along(rx, ry, math.radians(45.0), 4.0) == pytest.approx(1.5, abs=0.08)


def test_evidence_decays_with_the_time_constant():
    params = GridParams(decay_time_s=6.0)
    grid = EvidenceGrid(CH3_VEHICLE, params)
    grid.decay_to(0.0)
    grid.add_evidence(1.0, 1.0, params.hit_evidence)
    # one hit (evidence 1) falls below the threshold 0.5 after τ ln 2 ≈ 4.16 s
    grid.decay_to(0.9 * 6.0 * math.log(2.0))
    assert grid.occupied(1.0, 1.0)
    grid.decay_to(1.1 * 6.0 * math.log(2.0))
    assert not grid.occupied(1.0, 1.0)


def test_decay_scales_every_cell_after_returns_shifts_and_a_rebase():
    """Decay scales only the box that holds evidence; after returns from a moving vehicle, a
    window shift and a rebase it still reaches every cell holding some."""
    rng = np.random.default_rng(3)
    grid = EvidenceGrid(CH3_VEHICLE)
    t = 0.0
    for k in range(60):
        t += 0.02
        pose = Pose(0.05 * k, 0.02 * k, 0.03 * k)
        grid.update(t, pose, tuple(float(r) for r in rng.uniform(0.3, 3.0, 3)))
    grid.follow(3.0, -2.0)                       # shifts the window by whole cells
    grid.rebase(Pose(3.0, -2.0, 0.0), Pose(3.1, -1.9, math.pi))  # turns the map about the body
    grid.add_evidence(-0.5, -5.0, 2.0)           # a cell far from the rest
    before = grid.evidence.copy()
    assert np.count_nonzero(before) > 100
    grid.decay_to(t + 1.5)
    factor = math.exp(-1.5 / grid.params.decay_time_s)
    assert np.array_equal(grid.evidence, before * factor)


def test_no_echo_near_the_ranger_clears_slowly_and_a_farther_return_at_once(rect):
    """A face 0.9 m from the front ranger (within no_echo_near_m): silence may be a face turned
    from the beam, so it takes 0.1 a frame; a return from beyond shows the way free."""
    grid = EvidenceGrid(CH3_VEHICLE)
    pose = Pose(0.0, 0.0, 0.0)
    rect(grid, 1.0, -0.05, 1.1, 0.05)
    assert grid.occupied(1.05, 0.0)
    grid.update(0.0, pose, (None, 1.0 - 0.125 + 0.05, None))  # still there: kept
    assert grid.occupied(1.05, 0.0)
    silence = (None, None, None)
    for k in range(20):     # gone, or a face turned from the beam: no echo, slowly (4 - 20 × 0.1)
        grid.update(0.02 * (k + 1), pose, silence)
    assert grid.occupied(1.05, 0.0)
    for k in range(20, 40):                                   # and at last forgotten
        grid.update(0.02 * (k + 1), pose, silence)
    assert not grid.occupied(1.05, 0.0)
    rect(grid, 1.0, -0.05, 1.1, 0.05)
    for k in range(4):                                        # gone: the wall behind it echoes
        grid.update(1.0 + 0.02 * k, pose, (None, 2.5, None))
    assert not grid.occupied(1.05, 0.0)
    assert grid.occupied(0.125 + 2.5, 0.0)


def test_no_echo_beyond_the_near_range_clears_at_once(rect):
    """What a mover left 2 m ahead is gone after four silent frames (4 - 4 × 1.0), where 0.9 m
    ahead it takes forty."""
    grid = EvidenceGrid(CH3_VEHICLE)
    pose = Pose(0.0, 0.0, 0.0)
    rect(grid, 2.0, -0.05, 2.1, 0.05)
    rect(grid, 0.9, 0.4, 1.0, 0.5)          # outside every cone: untouched
    for k in range(4):
        grid.update(0.02 * k, pose, (None, None, None))
    assert not grid.occupied(2.05, 0.0)
    assert grid.occupied(0.95, 0.45)


def test_recentring_keeps_the_cells_inside_the_window():
    grid = EvidenceGrid(CH3_VEHICLE, GridParams(size_m=8.0, recentre_m=1.0))
    grid.add_evidence(2.0, 0.5, 3.0)
    before = grid.index(2.0, 0.5)
    grid.follow(1.5, 0.2)                      # more than 1 m from the centre: shifts
    assert grid.index(2.0, 0.5) != before
    assert grid.centre == pytest.approx((1.5, 0.2), abs=grid.params.cell_m)
    assert grid.occupied(2.0, 0.5)
    assert grid.evidence.sum() == pytest.approx(3.0)
    grid.follow(7.0, 0.0)                      # the point is now 5 m behind: out of the window
    assert not grid.occupied(2.0, 0.5)
    assert grid.evidence.sum() == 0.0


def test_a_small_move_does_not_shift_the_window():
    grid = EvidenceGrid(CH3_VEHICLE)
    centre = grid.centre
    grid.follow(0.9, -0.9)
    assert grid.centre == centre


def test_reset_forgets_everything(rect):
    grid = EvidenceGrid(CH3_VEHICLE)
    rect(grid, 0.5, 0.5, 1.5, 1.5)
    grid.reset()
    assert grid.occupied_points(0.0, 0.0, 4.0).shape == (0, 2)


def test_rebase_moves_the_map_with_the_estimate():
    grid = EvidenceGrid(CH3_VEHICLE)
    old = Pose(0.0, 0.0, 0.0)
    grid.add_evidence(1.0, 0.3, 3.0)           # 1 m ahead, 0.3 m left of the body
    new = Pose(2.0, 1.0, math.pi / 2.0)
    grid.rebase(old, new)
    # 1 m ahead of the new pose is north, 0.3 m left of it is west
    assert grid.occupied(2.0 - 0.3, 1.0 + 1.0)
    assert not grid.occupied(1.0, 0.3)
    assert len(grid.occupied_points(2.0, 1.0, 4.0)) == 1


def test_the_cells_under_the_body_are_emptied(rect):
    grid = EvidenceGrid(CH3_VEHICLE)
    rect(grid, -0.5, -0.5, 0.5, 0.5)
    grid.update(0.0, Pose(0.0, 0.0, 0.0), (None, None, None))
    assert not grid.occupied(0.08, 0.18)       # under the 0.25 × 0.45 m body
    assert not grid.occupied(-0.08, -0.18)
    assert grid.occupied(-0.3, 0.0)            # behind it: no cone looked there


def test_a_reading_count_that_does_not_match_the_rangers_is_an_error():
    grid = EvidenceGrid(CH3_VEHICLE)
    with pytest.raises(ValueError, match="2 readings for 3 rangers"):
        grid.update(0.0, Pose(0.0, 0.0, 0.0), (1.0, 2.0))


def test_grid_settings_are_checked():
    with pytest.raises(ValueError, match="cell_m"):
        GridParams(size_m=1.0, cell_m=0.5)
    with pytest.raises(ValueError, match="no_echo_evidence"):
        GridParams(no_echo_evidence=1.5)
    with pytest.raises(ValueError, match="no_echo_near_m"):
        GridParams(no_echo_near_m=-0.1)


def test_the_cells_a_return_passed_are_handed_out_once_and_no_echo_hands_out_none():
    grid = EvidenceGrid(CH3_VEHICLE)
    grid.update(0.0, Pose(0.0, 0.0, 0.0), (None, None, None))
    assert len(grid.take_passed()) == 0
    grid.update(0.1, Pose(0.0, 0.0, 0.0), (None, 1.0, None))
    passed = grid.take_passed()
    c = grid.params.cell_m
    x = grid.x0_m + (passed[:, 0] + 0.5) * c
    y = grid.y0_m + (passed[:, 1] + 0.5) * c
    front_x = 0.125
    assert len(passed) > 10
    assert x.min() >= front_x - c and x.max() < front_x + 1.0       # before the arc only
    assert np.all(np.abs(y) <= (x - front_x + c) * math.tan(HALF_CONE) + c)
    assert len(grid.take_passed()) == 0                             # handed out once
    grid.update(0.2, Pose(0.0, 0.0, 0.0), (None, 1.0, None))
    grid.follow(3.0, 0.0)                                           # the window shifts
    assert len(grid.take_passed()) == 0
