"""The controller's decisions, apart from all I/O: frames in, motor commands out.

Pose estimate → policy (any :class:`~pi_controller.control.policy.Policy`; wheel speeds in
rad/s) → Sabertooth pulses (µs), one call per sensor frame. Deterministic given its inputs
and config: it reads no clock (time comes from the frames' ``t_ms``), so feeding a field log's
recorded lines through it reproduces the recorded commands byte for byte (`ugv log replay`).
Firmware resets and coasting are judged by the
:class:`~pi_controller.link.session.LinkSession` and applied here (:meth:`ControlCore.relink`);
:mod:`pi_controller.control.controller` runs both over a serial port.
"""

import dataclasses
from dataclasses import dataclass

from pi_controller.actuation.sabertooth_pulses import PulseMapper
from pi_controller.config import Config
from pi_controller.control.policies import effective_config, policy_from_config
from pi_controller.control.policy import Decision, Policy, Ranges
from pi_controller.estimation.estimator import Pose, PoseEstimator
from pi_controller.link.session import FRAME_PERIOD_S
from pi_controller.logs.fieldlog import FLOAT_DECIMALS
from protocol import Motor, SensorFrame, SideRanges, Status

_UINT32 = 2**32
_FRAME_FIELDS = tuple(field.name for field in dataclasses.fields(SensorFrame))


@dataclass(frozen=True, slots=True)
class Cycle:
    """One frame's outcome: the command to send and what led to it."""

    frame: SensorFrame
    pose: Pose
    decision: Decision
    s1_us: int
    s2_us: int
    t_s: float  # controller time, s since the first frame (continuous across resets)
    side_mm: tuple[int | None, int | None] | None = None
    """(side_left, side_right) readings of the frame, mm (None: no echo, or its R did not
    arrive); None on a vehicle without the side rangers."""

    def command(self, seq: int) -> Motor:
        """The motor command answering this cycle's frame, with the link's ``seq``."""
        return Motor(seq, self.frame.seq, self.s1_us, self.s2_us)

    def record(self) -> dict:
        """The field-log record of this cycle (without compute time and latency)."""
        frame = self.frame  # its fields are ints and None: no deep copy needed (asdict's)
        fields = {name: getattr(frame, name) for name in _FRAME_FIELDS}
        if self.side_mm is not None:
            fields["side_left_mm"], fields["side_right_mm"] = self.side_mm
        return {"t": self.t_s, "frame": fields,
                "pose": {"x": self.pose.x_m, "y": self.pose.y_m, "theta": self.pose.theta_rad,
                         "v": self.pose.v_mps, "compass_ok": self.pose.compass_ok},
                **self.decision.record(), "pulses": [self.s1_us, self.s2_us]}


def with_heading(frame: SensorFrame, heading_decideg: int | None) -> SensorFrame:
    """``frame`` with a heading read elsewhere (the Pi's own CMPS03, tenths of a degree, None
    on a fault) in place of the firmware's, and its COMPASS_FAULT flag to match."""
    flags = frame.flags & ~Status.COMPASS_FAULT
    if heading_decideg is None:
        flags |= Status.COMPASS_FAULT
    return dataclasses.replace(frame, heading_decideg=heading_decideg, flags=flags)


def _metres(mm: int | None) -> float | None:
    return None if mm is None else mm / 1000.0


def ranges_of(frame: SensorFrame,
              side_mm: tuple[int | None, int | None] = (None, None)) -> Ranges:
    """The frame's ranger readings in metres (None: no echo): its three, and the side pair's
    ``side_mm`` (mm, from the R paired with it)."""
    return Ranges(_metres(frame.left_mm), _metres(frame.front_mm), _metres(frame.right_mm),
                  _metres(side_mm[0]), _metres(side_mm[1]))


def side_readings(side: SideRanges) -> tuple[int | None, int | None]:
    """(side_left, side_right) of an R, mm."""
    return side.side_left_mm, side.side_right_mm


class ControlCore:
    """Pose estimate → policy → pulse mapping, one call per sensor frame."""

    def __init__(self, config: Config, policy: Policy, start: Pose) -> None:
        """``policy`` drives (any :class:`~pi_controller.control.policy.Policy`); ``start`` is
        the pose the estimate starts from (world frame)."""
        self.config = config
        self.policy = policy
        self.estimator = PoseEstimator.from_config(config, start)
        self.mapper = PulseMapper.from_config(config)
        self.t_s = 0.0
        self._last_t_ms: int | None = None
        self._side_mm: tuple[int | None, int | None] = (None, None)

    @classmethod
    def from_config(cls, config: Config, waypoints: list[tuple[float, float]],
                    start: Pose) -> "ControlCore":
        """The core `ugv run` builds: the policy ``navigator.kind`` names, to ``waypoints``
        (metres, world frame), from ``start``. Its ``config`` is the effective one
        (:func:`~pi_controller.control.policies.effective_config`): what the field log records."""
        policy = policy_from_config(config, waypoints)
        return cls(effective_config(config, policy), policy, start)

    def relink(self, reset: bool, coast_s: float | None) -> None:
        """The link came back (or the firmware said hello again), as the link session judged
        it: ``reset`` when the firmware rebooted (its totals restart, so the estimate is
        rebased), ``coast_s`` the seconds to carry the estimate through (the vehicle coasted,
        idle; counted as time), None for none. ``coast_s`` is taken as the field log keeps it
        (to :data:`~pi_controller.logs.fieldlog.FLOAT_DECIMALS` places), so that a replay
        from the log, which has only that, carries on from the same time."""
        if coast_s is not None:
            coast_s = round(coast_s, FLOAT_DECIMALS)
        if reset:
            self.estimator.rebase()
            self._last_t_ms = None
            self._side_mm = (None, None)
        if coast_s is not None:
            self.estimator.coast(coast_s, self.config.vehicle.coast_time_constant_s)
            self.t_s += coast_s

    def on_frame(self, frame: SensorFrame, side: SideRanges | None = None) -> Cycle:
        """Decide the command answering ``frame``; ``side``: the side ranger readings paired
        with it (with ``rangers.side`` on). None (its R was lost) holds the pair's last
        readings, as the firmware holds a ranger's reading between its pings: a lost line is
        not "no echo", which the guarded map would take as free space beside the body."""
        if self._last_t_ms is not None:
            self.t_s += ((frame.t_ms - self._last_t_ms) % _UINT32) / 1000.0
        elif self.estimator.pose.t_ms is not None:
            self.t_s += FRAME_PERIOD_S
        self._last_t_ms = frame.t_ms
        pose = self.estimator.update(frame)
        side_mm = None
        if self.config.rangers.side:
            if side is not None:
                self._side_mm = side_readings(side)
            side_mm = self._side_mm   # a frame without its R: the pair's last readings, held
        decision = self.policy.step(self.t_s, pose, ranges_of(frame, side_mm or (None, None)))
        s1, s2 = self.mapper.to_pulses(decision.wr_radps, decision.wl_radps)
        return Cycle(frame, pose, decision, s1, s2, self.t_s, side_mm)
