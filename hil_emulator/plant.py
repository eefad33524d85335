"""The plant: vehicle, motors, Sabertooth, world and sensors, advanced together in time.

The wire side (firmware behaviour on the pseudo-terminal) drives a :class:`Plant` exactly as
the real firmware drives the hardware, through the port of hil_emulator/plant_port.py: it sets
the two Sabertooth pulse widths (:meth:`Plant.set_pulses`), lets time pass
(:meth:`Plant.advance`) and reads the echoes, the compass register and the encoder totals.
:meth:`Plant.sensors` gives the parts' own readings (the rangers unfiltered);
:meth:`Plant.truth` gives the ground truth for the trace.

Time (``t_s``, seconds) starts at 0. The physics runs on the fixed step ``vehicle.step_s``
(default 2 ms); an ``advance`` that does not end on the grid finishes with one shorter exact
step. Rangers fire at the first step end at or after their scheduled time (on the grid for the
default 30 ms interval); the Sabertooth's signal-loss stop takes effect at the first step end
after its deadline; clearance checks follow :class:`ClearanceMonitor`. Randomness comes from
``numpy.random.SeedSequence([seed, k])``, one stream per component (world k = 0, rangers 1,
compass 2, the field sonar's multipath and cross-talk 3, the drive mismatch 4).

The scenario's realism profile (hil_emulator/realism.py) adds, under ``field``: skid-steer
slip in the vehicle, the HC-SR04 acoustics in the rangers, a per-side gain on the voltage each
motor receives, and a battery whose terminal voltage (the Sabertooth's supply) sags with the
charge drawn, updated at every event of the plant.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hil_emulator.battery import Battery
from hil_emulator.plant_port import Echo
from hil_emulator.sabertooth import Sabertooth
from hil_emulator.scenario import Scenario
from hil_emulator.sensors import Compass, Encoders, Rangers, SensorFaults
from hil_emulator.vehicle import Vehicle
from hil_emulator.world import ClearanceMonitor, Footprint, World

SPEED_BOUND_FACTOR = 1.5
"""Margin on the no-load top speed used as the clearance monitor's speed bound."""

_PARTIAL_STEP_S = 1e-6  # resolution of partial integration steps, s
_EPS = 1e-9


@dataclass(frozen=True)
class SensorReadings:
    """What the firmware would read now: ranges in mm (None = no echo), compass heading in
    tenths of a degree (None = compass failed), encoder totals (counts, int32-wrapped)."""

    left_mm: int | None
    front_mm: int | None
    right_mm: int | None
    heading_decideg: int | None
    enc_left: int
    enc_right: int


def _rng(seed: int, k: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([seed, k]))


class Plant:
    """Simulated vehicle in its world; see the module docstring for timing."""

    def __init__(self, scenario: Scenario, sensors_enabled: bool = True) -> None:
        """``sensors_enabled=False`` skips ranger pings (physics-only benchmarks)."""
        sc = scenario
        self.scenario = sc
        self.t_s = 0.0
        real = sc.realism
        slip = real.slip
        self.vehicle = Vehicle(sc.vehicle, sc.motor, sc.start.x, sc.start.y, sc.start.theta,
                               *((slip.expansion_factor, slip.lateral_slip_s) if slip.on else ()))
        self.sabertooth = Sabertooth(sc.sabertooth)
        self.battery = Battery(real.battery) if real.battery.on else None
        self.drive_gains = (1.0, 1.0)
        """(left, right) share of the driver's output voltage reaching each motor."""
        if real.drive.on:
            m = real.drive.max_fraction
            dl, dr = _rng(sc.seed, 4).uniform(-m, m, size=2)
            self.drive_gains = (1.0 + float(dl), 1.0 + float(dr))
        supply = max(sc.sabertooth.battery_v, real.battery.full_v if real.battery.on else 0.0)
        seed_world = int(np.random.SeedSequence([sc.seed, 0]).generate_state(1)[0])
        self.world = World(sc.bounds, list(sc.obstacles), seed_world)
        self.footprint = Footprint(sc.vehicle)
        top = (sc.motor.steady_state(supply * max(self.drive_gains))[0]
               * sc.vehicle.wheel_radius_m)
        self.monitor = ClearanceMonitor(
            self.world,
            self.footprint,
            SPEED_BOUND_FACTOR * top,
            SPEED_BOUND_FACTOR * top / sc.vehicle.half_track_m,
        )
        self.rangers = Rangers(sc.sensors.ranger, _rng(sc.seed, 1), real.sonar, _rng(sc.seed, 3))
        self.compass = Compass(sc.sensors.compass, _rng(sc.seed, 2))
        self.encoders = Encoders(sc.sensors.encoder)
        self.faults = SensorFaults(self.rangers.names)
        self.sensors_enabled = sensors_enabled
        self.pulses_us = (0, 0)
        """Last pulse widths given to :meth:`set_pulses` (0 = none yet)."""
        self.waypoint_index = 0
        """Index of the waypoint being approached (== len(waypoints) when all are reached)."""
        self.goal_reached_at_s: float | None = None
        self._events()

    # -- inputs ------------------------------------------------------------------------------
    def set_pulses(self, s1_us: int, s2_us: int) -> None:
        """Pulse widths (µs) the firmware now outputs on Sabertooth inputs S1 and S2 (0 = none)."""
        self.pulses_us = (s1_us, s2_us)
        self.sabertooth.set_pulses(s1_us, s2_us, self.t_s)
        self._drive()

    def advance(self, dt_s: float) -> None:
        """Integrate physics, obstacle motion and the sensor schedule for ``dt_s`` seconds."""
        if dt_s < 0.0 or not math.isfinite(dt_s):
            raise ValueError(f"advance: dt_s must be finite and >= 0, got {dt_s!r}")
        veh, h = self.vehicle, self.vehicle.params.step_s
        end = self.t_s + dt_s
        while end - self.t_s > _EPS:
            due = self._next_event()
            whole = math.floor((end - self.t_s) / h + _EPS)
            n = max(1, math.ceil((due - self.t_s) / h - _EPS))
            if n <= whole:
                veh.run(n)
                self.t_s += n * h
            elif whole > 0:
                veh.run(whole)
                self.t_s += whole * h
            else:
                # a partial step, rounded to whole microseconds so its discretisation is
                # cached like the full step's (the 0.5 µs this moves is far below the model)
                veh.run(1, max(_PARTIAL_STEP_S, round(end - self.t_s, 6)))
                self.t_s = end
            self._events()
        self._update_goal()

    # -- outputs -----------------------------------------------------------------------------
    def sensors(self) -> SensorReadings:
        """Readings as the firmware would take them now."""
        r = self.rangers.readings
        enc_left, enc_right = self.encoders.read(self.vehicle.wheel_angles, self.faults)
        return SensorReadings(
            left_mm=r["left"],
            front_mm=r["front"],
            right_mm=r["right"],
            heading_decideg=self.compass.read(self.vehicle.theta, self.faults),
            enc_left=enc_left,
            enc_right=enc_right,
        )

    # -- the firmware's port (hil_emulator.plant_port.PlantPort) -----------------------------
    def take_echoes(self) -> list[Echo]:
        """The ranger pings since the last call, oldest first."""
        return self.rangers.take_echoes()

    def heading_register(self) -> int | None:
        """The CMPS03 bearing now, tenths of a degree 0..3599; None while the compass fails."""
        return self.compass.read(self.vehicle.theta, self.faults)

    def encoder_totals(self) -> tuple[int, int]:
        """Encoder totals (left, right) now, counts since power-on, int32-wrapped."""
        return self.encoders.read(self.vehicle.wheel_angles, self.faults)

    @property
    def collided(self) -> bool:
        """True once the footprint has touched an obstacle or a wall."""
        return self.monitor.collided

    @property
    def min_clearance_m(self) -> float:
        """Smallest footprint clearance (m) seen so far in the run."""
        return self.monitor.min_clearance_m

    @property
    def goal_distance_m(self) -> float:
        """Distance (m) from the pose reference point to the final goal."""
        gx, gy = self.scenario.goal
        return math.hypot(self.vehicle.x - gx, self.vehicle.y - gy)

    @property
    def goal_reached(self) -> bool:
        """True while the vehicle is within the scenario's tolerance of the final goal."""
        return self.goal_distance_m <= self.scenario.goal_tolerance_m

    def calibrate_compass(self, point: int) -> None:
        """The firmware's CMPS03 calibration write at ``point`` 1..4, at the current heading."""
        self.compass.calibrate(point, self.vehicle.theta)

    def truth(self, num: Callable[[float], float | None] = float) -> dict:
        """JSON-able ground truth now (SI units: m, rad, s, m/s, rad/s, V, A), each float
        passed through ``num`` (:func:`hil_emulator.trace.rounded`: in trace form, as the
        rig writes every frame's)."""
        veh, t, monitor, rangers = self.vehicle, self.t_s, self.monitor, self.rangers
        wl, wr = veh.wheel_speeds
        il, ir = veh.currents
        collision, reached_at = monitor.first_collision, self.goal_reached_at_s
        goal_m = self.goal_distance_m
        return {
            "type": "truth",
            "t": num(t),
            "pose": {"x": num(veh.x), "y": num(veh.y), "theta": num(veh.heading)},
            "v": num(veh.v),
            "omega": num(veh.yaw_rate),
            "wheel_speed": {"left": num(wl), "right": num(wr)},
            "motor": {
                "voltage": {"left": num(veh.e_left), "right": num(veh.e_right)},
                "current": {"left": num(il), "right": num(ir)},
            },
            "pulses_us": list(self.pulses_us),
            "obstacles": self.world.obstacle_states(t, num),
            "sensors": {
                "range_true_m": {k: None if v is None else num(v)
                                 for k, v in rangers.truth_m.items()},
                "range_mm": dict(rangers.readings),
                "heading_true_decideg": num(self.compass.true_heading_deg(veh.theta) * 10.0),
            },
            "faults": self.faults.as_dict(),
            "collided": monitor.collided,
            "first_collision": None if collision is None else {
                "t": num(collision["t"]), "with": collision["with"]},
            "clearance_m": num(monitor.clearance(t, veh.x, veh.y, veh.theta)),
            "min_clearance_m": num(monitor.min_clearance_m),
            "goal": {
                "distance_m": num(goal_m),
                "reached": goal_m <= self.scenario.goal_tolerance_m,
                "waypoint_index": self.waypoint_index,
                "reached_at_s": None if reached_at is None else num(reached_at),
            },
        }

    # -- internals ---------------------------------------------------------------------------
    def _next_event(self) -> float:
        due = self.monitor.next_check_s
        if self.sensors_enabled:
            due = min(due, self.rangers.next_ping_s)
        deadline = self.sabertooth.timeout_at_s()
        if deadline is not None and deadline > self.t_s:
            due = min(due, deadline)
        return due

    def _events(self) -> None:
        veh, t = self.vehicle, self.t_s
        self._drive()
        self.monitor.update(t, veh.x, veh.y, veh.theta)
        while self.sensors_enabled and self.rangers.next_ping_s <= t + _EPS:
            self.rangers.ping(t, self.world, veh.x, veh.y, veh.theta, self.faults)

    def _drive(self) -> None:
        """Motor voltages now from the driver, the battery and the per-side gains."""
        veh = self.vehicle
        if self.battery is not None:
            il, ir = veh.currents
            power = veh.e_left * il + veh.e_right * ir
            self.sabertooth.supply_v = self.battery.update(self.t_s, power)
        left, right = self.sabertooth.side_voltages(self.t_s)
        gl, gr = self.drive_gains
        veh.set_voltages(left * gl, right * gr)

    def _update_goal(self) -> None:
        waypoints, tol = self.scenario.waypoints, self.scenario.goal_tolerance_m
        veh = self.vehicle
        while self.waypoint_index < len(waypoints):
            wx, wy = waypoints[self.waypoint_index]
            if math.hypot(veh.x - wx, veh.y - wy) > tol:
                break
            self.waypoint_index += 1
        if self.goal_reached and self.goal_reached_at_s is None:
            self.goal_reached_at_s = self.t_s
