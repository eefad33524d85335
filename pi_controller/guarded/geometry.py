"""What the guarded navigator knows of the vehicle's body: footprint, rangers, wheels, limits.

Body frame: origin at the drive-axle midpoint (the pose reference point), +x forward, +y left,
metres; yaw counter-clockwise from +x, radians. World frame as in
:mod:`pi_controller.estimator` (x east, y north, θ CCW from +x).

The geometry comes from the controller's configuration (:func:`geometry_from_config`:
``vehicle.*`` and ``rangers.*``), which `ugv sim` fills from the scenario's vehicle profile, so
the emulator's profiles (hil_emulator/vehicle.py: ``ch3``, L = 0.20 m, 0.25 × 0.45 m; ``lab``,
L = 0.10 m, 0.25 × 0.25 m) are the one source of the numbers. :data:`CH3_VEHICLE` is the
configuration's defaults, the ch. 3–7 vehicle.

The wheel response: the emulator's gear motors answer a command step like a
first-order lag with the vehicle's mechanical time constant ≈ 0.55 s (hil_emulator/motor.py),
and no faster than full speed over that time constant (≈ 38 rad/s²).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pi_controller.config import Config

RANGER_ORDER = ("left", "front", "right")
"""The rangers in the order the firmware fires them."""
SIDE_RANGER_ORDER = ("side_left", "side_right")
"""The optional side pair (``rangers.side``), fired after the three in this order."""
WHEEL_TIME_CONSTANT_S = 0.55
"""The gear motors' answer to a command step, as a first-order lag, s (hil_emulator/motor.py:
the vehicle's mechanical time constant); the acceleration cap is the top speed over it."""


@dataclass(frozen=True, slots=True)
class RangerMount:
    """One ranger on the body: position (m, body frame), axis yaw (rad, CCW from forward), the
    half-angle of its sensing cone (rad) and its maximum range (m)."""

    name: str
    x_m: float
    y_m: float
    yaw_rad: float
    half_cone_rad: float = math.radians(7.5)
    max_range_m: float = 4.0


@dataclass(frozen=True, slots=True)
class VehicleGeometry:
    """Footprint, rangers, wheels and wheel-speed limits of one vehicle.

    The footprint is a rectangle ``footprint_length_m`` × ``footprint_width_m`` whose centre
    lies ``footprint_offset_m`` ahead of the axle midpoint. ``rangers`` are in the order the
    firmware fires them (left, front, right, then side_left, side_right when the side pair is
    fitted), one every ``ping_period_s``.
    """

    footprint_length_m: float
    footprint_width_m: float
    footprint_offset_m: float
    rangers: tuple[RangerMount, ...]
    wheel_radius_m: float = 0.06
    half_track_m: float = 0.20
    max_wheel_speed_radps: float = 20.94
    max_wheel_accel_radps2: float = 38.0
    wheel_time_constant_s: float = 0.55
    ping_period_s: float = 0.030

    def __post_init__(self) -> None:
        for name in ("footprint_length_m", "footprint_width_m", "wheel_radius_m",
                     "half_track_m", "max_wheel_speed_radps", "max_wheel_accel_radps2",
                     "wheel_time_constant_s", "ping_period_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"vehicle geometry: {name} must be a positive number, "
                                 f"got {value!r}")
        if not self.rangers:
            raise ValueError("vehicle geometry: rangers must name at least one ranger")

    @property
    def circumradius_m(self) -> float:
        """Distance from the axle midpoint to the farthest footprint corner, m."""
        return math.hypot(abs(self.footprint_offset_m) + self.footprint_length_m / 2.0,
                          self.footprint_width_m / 2.0)

    @property
    def sweep_period_s(self) -> float:
        """Time for every ranger to ping once, s."""
        return self.ping_period_s * len(self.rangers)

    def speeds(self, wr_radps: float, wl_radps: float) -> tuple[float, float]:
        """(v m/s, ω rad/s CCW) of wheel speeds (rad/s, forward positive)."""
        r = self.wheel_radius_m
        return (r * (wr_radps + wl_radps) / 2.0,
                r * (wr_radps - wl_radps) / (2.0 * self.half_track_m))

    def wheels(self, v_mps: float, omega_radps: float) -> tuple[float, float]:
        """(right, left) wheel speeds, rad/s, of forward speed ``v_mps`` and yaw rate
        ``omega_radps`` (CCW)."""
        r, half = self.wheel_radius_m, self.half_track_m
        return (v_mps + half * omega_radps) / r, (v_mps - half * omega_radps) / r


def geometry_from_config(config: Config) -> VehicleGeometry:
    """The geometry of the configured vehicle: ``vehicle.*`` (wheels, half-track, top speed,
    footprint) and ``rangers.*`` (mounts, cone, range, ping period; the side pair's mounts
    too with ``rangers.side``). `ugv sim` fills both from the scenario's vehicle, so the
    emulator's profile is the one source of the numbers."""
    veh, rg = config.vehicle, config.rangers
    half_cone = math.radians(rg.cone_deg / 2.0)
    names = RANGER_ORDER + (SIDE_RANGER_ORDER if rg.side else ())
    rangers = tuple(
        RangerMount(name, getattr(rg, f"{name}_x_m"), getattr(rg, f"{name}_y_m"),
                    math.radians(getattr(rg, f"{name}_yaw_deg")), half_cone, rg.max_range_m)
        for name in names)
    return VehicleGeometry(
        footprint_length_m=veh.footprint_length_m, footprint_width_m=veh.footprint_width_m,
        footprint_offset_m=veh.footprint_offset_m, rangers=rangers,
        wheel_radius_m=veh.wheel_radius_m, half_track_m=veh.half_track_m,
        max_wheel_speed_radps=veh.max_wheel_speed_radps,
        max_wheel_accel_radps2=veh.max_wheel_speed_radps / WHEEL_TIME_CONSTANT_S,
        wheel_time_constant_s=WHEEL_TIME_CONSTANT_S, ping_period_s=rg.ping_interval_s)


CH3_VEHICLE = geometry_from_config(Config())
"""The vehicle of THESIS ch. 3–7 (the configuration's defaults, the emulator's default)."""
