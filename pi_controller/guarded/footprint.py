"""Where the body will be: footprint rollouts of wheel commands and their clearance to a map.

A rollout starts from the current pose (world frame) and wheel speeds and holds one wheel
command (rad/s, forward positive) for the horizon. The first ``delay_s`` keeps the current
speeds (the command goes out with the next frame); after that each wheel approaches its
command as the gear motors do, a first-order lag with the geometry's
``wheel_time_constant_s``, no faster than ``max_wheel_accel_radps2`` (see
:func:`wheel_profile`); commands are clipped to
``max_wheel_speed_radps``. Poses advance along the unicycle v = r (ωr + ωl)/2,
ω = r (ωr − ωl)/(2L) with the step-mean speeds (midpoint heading).

Clearance is how far (m) the footprint rectangle is from the nearest map point, positive
outside, negative inside, in the box metric of :func:`clearance`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from pi_controller.estimation.estimator import Pose
from pi_controller.guarded.geometry import VehicleGeometry


@dataclass(frozen=True, slots=True)
class RolloutParams:
    """How far and how finely rollouts look ahead, seconds."""

    horizon_s: float = 1.2
    step_s: float = 0.06
    delay_s: float = 0.02

    def __post_init__(self) -> None:
        if not 0.0 < self.step_s <= self.horizon_s or self.delay_s < 0.0:
            raise ValueError("rollout: need 0 < step_s <= horizon_s and delay_s >= 0")

    @property
    def steps(self) -> int:
        """Rollout steps after the start pose."""
        return math.ceil(self.horizon_s / self.step_s - 1e-9)


def wheel_profile(geometry: VehicleGeometry, start_radps: np.ndarray, command_radps: np.ndarray,
                  t_s: np.ndarray, delay_s: float) -> np.ndarray:
    """Wheel speeds (rad/s) at times ``t_s`` (S,) after a command: shape (…, S) for starting
    speeds and commands of any one shape (…) (they broadcast). Speeds hold for ``delay_s``;
    then, while the gap to the command exceeds a τ (full acceleration for one time constant),
    the wheel ramps at a; from there it closes the gap exponentially with time constant τ (the
    lag whose slope at that gap is a, so the speed and its rate are continuous)."""
    return _lagged(geometry, start_radps, command_radps, np.maximum(t_s - delay_s, 0.0))


def _lagged(geometry: VehicleGeometry, start_radps: np.ndarray, command_radps: np.ndarray,
            t_s: np.ndarray) -> np.ndarray:
    """:func:`wheel_profile` at times ``t_s`` (S,) counted from the end of the delay, s."""
    g = geometry
    tau, accel = g.wheel_time_constant_s, g.max_wheel_accel_radps2
    gap = np.subtract(command_radps, start_radps)[..., None]
    size = np.abs(gap)
    ramp_s = np.maximum(size - accel * tau, 0.0) / accel
    left = size - accel * np.minimum(t_s, ramp_s)
    left = np.where(t_s > ramp_s, left * np.exp((ramp_s - t_s) / tau), left)
    return np.asarray(command_radps)[..., None] - np.sign(gap) * left


@functools.lru_cache(maxsize=8)
def _times(steps: int, step_s: float, delay_s: float) -> np.ndarray:
    """The rollout's times since the command's delay ended (s, read only; 0 before):
    max(k h − delay, 0) for k = 0 … steps."""
    t = np.maximum(np.arange(steps + 1) * step_s - delay_s, 0.0)
    t.flags.writeable = False
    return t


def rollout(geometry: VehicleGeometry, pose: Pose, wheels_radps: tuple[float, float],
            commands: np.ndarray, params: RolloutParams) -> np.ndarray:
    """World poses (C × (steps + 1) × 3: x m, y m, θ rad; index 0 is ``pose``) of the C wheel
    commands ``commands`` (C × 2: right, left rad/s) from the current wheel speeds
    ``wheels_radps`` (right, left, rad/s)."""
    g = geometry
    top = g.max_wheel_speed_radps
    cmd = np.minimum(np.maximum(np.asarray(commands, dtype=np.float64), -top), top)
    h = params.step_s
    steps = params.steps
    # both wheels of every command at once: C × 2 × (steps + 1)
    w = _lagged(g, np.array(wheels_radps, dtype=np.float64), cmd,
                _times(steps, h, params.delay_s))
    # step-mean speeds (trapezoid), then the pose along the midpoint heading
    mean = w[..., 1:] + w[..., :-1]
    mean *= 0.5
    mean_r, mean_l = mean[:, 0], mean[:, 1]
    ds = (g.wheel_radius_m * h / 2.0) * (mean_r + mean_l)
    dth = (g.wheel_radius_m * h / (2.0 * g.half_track_m)) * (mean_r - mean_l)
    th = dth.cumsum(axis=1)
    th += pose.theta_rad
    mid = th - 0.5 * dth
    # the x and y steps together (C × 2 × steps), summed along the rollout
    moves = np.empty(mean.shape)
    np.cos(mid, out=moves[:, 0])
    np.sin(mid, out=moves[:, 1])
    moves *= ds[:, None]
    xy = moves.cumsum(axis=2)
    xy += np.array([[pose.x_m], [pose.y_m]])
    out = np.empty((len(cmd), steps + 1, 3))
    out[:, 0] = (pose.x_m, pose.y_m, pose.theta_rad)
    out[:, 1:, :2] = xy.transpose(0, 2, 1)
    out[:, 1:, 2] = th
    return out


def clearance(geometry: VehicleGeometry, poses: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Clearance (m) of the footprint at each pose of ``poses`` (… × 3, world) to the world
    points ``points`` (K × 2): shape ``poses.shape[:-1]``; ``inf`` without points.

    Measured in the box metric: a point has clearance d when it lies on the border of the
    footprint grown by d on every side (max(|bx| − l/2, |by| − w/2) in body coordinates,
    negative inside). Outside, d never exceeds the Euclidean distance (equal beside the
    edges, smaller off the corners), so a margin in this metric is a margin at least as wide
    in metres.
    """
    shape = poses.shape[:-1]
    if len(points) == 0:
        return np.full(shape, np.inf)
    g = geometry
    flat = poses.reshape(-1, 3)
    n = len(flat)
    cos_t, sin_t = np.cos(flat[:, 2]), np.sin(flat[:, 2])
    x, y = flat[:, 0], flat[:, 1]
    # body coordinates of every point at every pose as two matrix products, into one buffer
    # (rows [0, n): along the body, rows [n, 2n): across it)
    along = np.empty((n, 3))
    along[:, 0] = cos_t
    along[:, 1] = sin_t
    along[:, 2] = -(cos_t * x + sin_t * y) - g.footprint_offset_m
    across = np.empty((n, 3))
    across[:, 0] = -sin_t
    across[:, 1] = cos_t
    across[:, 2] = sin_t * x - cos_t * y
    # the points' homogeneous coordinates as a 3 × K matrix stored column by column (the
    # layout the matrix products have always read, so their sums round the same way)
    homogeneous = np.empty((len(points), 3))
    homogeneous[:, :2] = points
    homogeneous[:, 2] = 1.0
    homogeneous = homogeneous.T
    body = np.empty((2 * n, len(points)))
    bx, by = body[:n], body[n:]
    np.matmul(along, homogeneous, out=bx)
    np.matmul(across, homogeneous, out=by)
    np.abs(body, out=body)
    bx -= g.footprint_length_m / 2.0
    by -= g.footprint_width_m / 2.0
    np.maximum(bx, by, out=bx)
    return bx.min(axis=1).reshape(shape)


def reach_m(geometry: VehicleGeometry, wheels_radps: tuple[float, float],
            command_peak_radps: float, params: RolloutParams) -> float:
    """A radius (m) around the axle midpoint that every footprint of a rollout stays inside,
    for current wheel speeds and commands no larger than ``command_peak_radps`` (rad/s)."""
    peak = min(max(abs(wheels_radps[0]), abs(wheels_radps[1]), command_peak_radps),
               geometry.max_wheel_speed_radps)
    return geometry.circumradius_m + peak * geometry.wheel_radius_m * params.horizon_s
