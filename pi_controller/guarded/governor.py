"""The footprint-aware safety governor: no wheel command whose footprint rollout meets the map.

Every cycle the governor rolls the requested command out over the horizon
(:func:`~pi_controller.guarded.footprint.rollout`) and measures the footprint's clearance to
the occupied cells of the evidence grid. A rollout is *safe* when its clearance never falls
below ``min(margin_m, c0)``, where c0 is the clearance at the current pose: with the body
already inside the margin (squeezed in, or started against a wall), a command may move
alongside or away, never closer.

If the request is safe it passes unchanged. Otherwise the governor searches a dynamic window:
a 5 × 5 lattice of (right, left) wheel speeds spanning ± the larger of the request's biggest
wheel speed and ``min_window_radps`` (so it holds slower versions of the request, turns in
place both ways, back-offs straight and curved, and the stop), plus the request scaled by ¾,
½ and ¼. Candidates are tried nearest to the request first (Euclidean distance in wheel-speed
space, rad/s, plus ``reverse_penalty`` times the mean reverse wheel speed: backing goes into
the rear the rangers never see, so a stop or a turn of the same distance is preferred), in
batches, and the first safe one is taken. When nothing is safe — not even
stopping, which can happen only when the vehicle is already moving towards something it has
just seen — the candidate whose rollout keeps the most clearance is taken and the verdict says
so; standing still from rest is always safe, since a rollout from rest of the stop never moves.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from pi_controller.estimation.estimator import Pose
from pi_controller.guarded.evidence_grid import EvidenceGrid
from pi_controller.guarded.footprint import RolloutParams, clearance, reach_m, rollout
from pi_controller.guarded.geometry import VehicleGeometry

_LATTICE = 5
_BATCH = 10
_SCALES = (0.75, 0.5, 0.25)


class Action(enum.StrEnum):
    """What the governor did to a request; the value is what the field log records."""

    PASS = "pass"          # the request was safe
    SLOW = "slow"          # a slower command of the same sign on both wheels as the request
    TURN = "turn"          # turning in place
    BACK = "back"          # backing off
    OTHER = "other"        # some other command of the window (an arc of another curvature)
    STOP = "stop"          # the stop
    NO_SAFE = "no_safe"    # nothing was safe: the command keeping the most clearance


@dataclass(frozen=True, slots=True)
class GovernorParams:
    """Settings of the governor (units in the names)."""

    margin_m: float = 0.05
    min_window_radps: float = 5.0
    reverse_penalty: float = 1.0
    near_m: float = 0.3
    rollout: RolloutParams = field(default_factory=RolloutParams)

    def __post_init__(self) -> None:
        if self.margin_m < 0.0 or self.min_window_radps <= 0.0:
            raise ValueError("governor: margin_m must be >= 0 and min_window_radps > 0")
        if self.near_m < self.margin_m:
            raise ValueError("governor: near_m must be at least margin_m")


@dataclass(frozen=True, slots=True)
class Verdict:
    """The governor's answer for one cycle: wheel speeds (rad/s, forward positive), what it
    did, the rollout's smallest clearance (m) and the clearance it had to keep (m)."""

    wr_radps: float
    wl_radps: float
    action: Action
    clearance_m: float
    required_m: float

    @property
    def intervened(self) -> bool:
        """True when the command differs from the request."""
        return self.action is not Action.PASS


class Governor:
    """Checks and, if needed, replaces each cycle's wheel command (see the module docstring).

    ``interventions`` counts the cycles whose command was replaced.
    """

    def __init__(self, geometry: VehicleGeometry, grid: EvidenceGrid,
                 params: GovernorParams | None = None) -> None:
        self.geometry = geometry
        self.grid = grid
        self.params = params or GovernorParams()
        self.interventions = 0
        g = geometry
        self._pad_m = (abs(g.footprint_offset_m) + math.hypot(g.footprint_length_m / 2.0,
                                                              g.footprint_width_m / 2.0)
                       + math.sqrt(2.0) * self.params.near_m)

    def govern(self, pose: Pose, wr_radps: float, wl_radps: float) -> Verdict:
        """The command to send instead of the request (``wr_radps``, ``wl_radps``) at ``pose``
        (world frame; its v and ω give the current wheel speeds)."""
        verdict = self.check(pose, wr_radps, wl_radps)
        if verdict.intervened:
            self.interventions += 1
        return verdict

    def check(self, pose: Pose, wr_radps: float, wl_radps: float) -> Verdict:
        """As :meth:`govern`, without counting."""
        g, p = self.geometry, self.params
        wheels = g.wheels(pose.v_mps, pose.omega_radps)
        span = max(abs(wr_radps), abs(wl_radps), p.min_window_radps)
        points = self.grid.occupied_points(pose.x_m, pose.y_m,
                                           reach_m(g, wheels, span, p.rollout) + p.margin_m)
        if len(points) == 0:
            return Verdict(wr_radps, wl_radps, Action.PASS, np.inf, p.margin_m)
        poses = rollout(g, pose, wheels, np.array([[wr_radps, wl_radps]]), p.rollout)
        along = clearance(g, poses, self._near(points, poses))[0]
        required = min(p.margin_m, float(along[0])) - 1e-9
        worst = float(along[1:].min())
        if worst >= required:
            return Verdict(wr_radps, wl_radps, Action.PASS, worst, required)
        candidates = _window(wr_radps, wl_radps, span)
        reverse = np.maximum(-(candidates[:, 0] + candidates[:, 1]) / 2.0, 0.0)
        order = np.argsort(np.hypot(candidates[:, 0] - wr_radps, candidates[:, 1] - wl_radps)
                           + p.reverse_penalty * reverse, kind="stable")
        ranked = candidates[order]
        # the first batch's rollouts, then (if none of it is safe) all the others' at once:
        # each rollout is its own row, whatever it is computed with
        ranked_poses = rollout(g, pose, wheels, ranked[:_BATCH], p.rollout)[:, 1:]
        best, best_clear = None, -np.inf
        for start in range(0, len(ranked), _BATCH):
            if start == _BATCH:
                ranked_poses = np.concatenate(
                    (ranked_poses, rollout(g, pose, wheels, ranked[_BATCH:], p.rollout)[:, 1:]))
            batch = ranked[start:start + _BATCH]
            batch_poses = ranked_poses[start:start + _BATCH]
            clear = clearance(g, batch_poses, self._near(points, batch_poses)).min(axis=1)
            safe = np.nonzero(clear >= required)[0]
            if len(safe):
                wr, wl = batch[safe[0]]
                return Verdict(float(wr), float(wl), _action(wr, wl, wr_radps, wl_radps),
                               float(clear[safe[0]]), required)
            k = int(np.argmax(clear))
            if clear[k] > best_clear:
                best, best_clear = batch[k], float(clear[k])
        wr, wl = best
        return Verdict(float(wr), float(wl), Action.NO_SAFE, best_clear, required)

    def _near(self, points: np.ndarray, poses: np.ndarray) -> np.ndarray:
        """The points (K × 2, world) inside the bounding box of the rollout positions grown
        by the reach of a footprint grown by ``near_m`` (a point within ``near_m`` of the
        footprint, box metric, lies within |offset| + the half-diagonal + √2 ``near_m`` of the
        axle): only they can come within ``near_m``, so every clearance up to ``near_m``
        (the margin and all the governor compares) is exact; farther ones may read as more
        (``inf`` when no point is left)."""
        xy = poses[..., :2]
        axes = tuple(range(xy.ndim - 1))
        keep = ((points >= xy.min(axis=axes) - self._pad_m)
                & (points <= xy.max(axis=axes) + self._pad_m))
        return points[keep[:, 0] & keep[:, 1]]


def _window(wr_radps: float, wl_radps: float, span_radps: float) -> np.ndarray:
    """The candidate commands (N × 2, rad/s) of a request: the scaled request, then the
    lattice (right speed major, left speed minor)."""
    axis = np.linspace(-span_radps, span_radps, _LATTICE)
    out = np.empty((len(_SCALES) + _LATTICE * _LATTICE, 2))
    for k, s in enumerate(_SCALES):
        out[k] = (s * wr_radps, s * wl_radps)
    lattice = out[len(_SCALES):].reshape(_LATTICE, _LATTICE, 2)
    lattice[:, :, 0] = axis[:, None]
    lattice[:, :, 1] = axis[None, :]
    return out


def _action(wr: float, wl: float, req_wr: float, req_wl: float) -> Action:
    """Name the kind of replacement command (wheel speeds rad/s) chosen for a request."""
    if wr == 0.0 and wl == 0.0:
        return Action.STOP
    if wr * wl < 0.0 and abs(wr + wl) < 1e-9:
        return Action.TURN
    if wr + wl < 0.0 and wr <= 0.0 and wl <= 0.0:
        return Action.BACK
    if (abs(wr) <= abs(req_wr) + 1e-9 and abs(wl) <= abs(req_wl) + 1e-9
            and wr * req_wr >= 0.0 and wl * req_wl >= 0.0):
        return Action.SLOW
    return Action.OTHER
