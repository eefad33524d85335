"""Sensor models: three HC-SR04 rangers (five with the optional side pair), the CMPS03
compass and two wheel encoders.

Each model turns a true value (from the world and the vehicle) into what the real part would
report, with noise, quantisation and failure modes drawn from its own seeded
``numpy.random.Generator`` (so a scenario seed gives the same readings every run, and switching
one sensor's fault does not change another's random stream). All parameters are named,
documented and range-checked (compare ArduPilot SITL's ``SIM_SONAR_*``).

HC-SR04 rangers (:class:`RangerParams`, :class:`Rangers`)
    A cone of ``cone_deg`` full angle (default 15°) from the mounting pose; the reading is the
    distance to the nearest wall or obstacle surface inside the cone, in whole millimetres
    (Gaussian noise ``noise_sd_mm``, then rounded). Nothing within ``max_range_mm`` (4000), or a
    random dropout (``dropout_prob``, like SIM_SONAR_GLITCH): ``None`` ("no echo"). Surfaces
    nearer than ``min_range_mm`` (20) read 20 mm: the echo cannot be timed any shorter. The
    rangers fire one at a time in mounting order (left, front, right, left, …), one every
    ``ping_interval_ms`` (default 30, at least 29 as in the firmware, so an echo from 4 m —
    23.5 ms — has died down); each holds its latest reading until its next ping, and reads
    ``None`` before its first. With ``side = true`` two more rangers, ``side_left`` and
    ``side_right``, look straight out of the flanks (default mounts: on the drive axle at the
    footprint's edges, from the vehicle profile; hil_emulator/scenario.py) and fire after the
    three: left, front, right, side_left, side_right, so each ranger pings every 150 ms
    instead of 90 ms. Each ping also leaves an :class:`~hil_emulator.plant_port.Echo`
    for the firmware: the echo pulse width (reading / 0.17 mm/µs; 38 ms for no echo) or the
    line held high. The part only turns truth into echo times: the maximum range the firmware
    waits for, its median filter and its RANGER_FAULT live in the firmware model
    (hil_emulator/ranger_logic.py), as in the sketch. Under the ``field`` realism profile the
    acoustics of hil_emulator/sonar.py decide which surface answers and when (beam pattern,
    specular faces, multipath, blind zone, cross-talk, speed of sound); noise and dropout
    stay as above.
CMPS03 compass (:class:`CompassParams`, :class:`Compass`)
    Heading in tenths of a degree, 0–3599, clockwise from magnetic north, with north = world
    +y. From the world heading θ (rad, counter-clockwise from +x) the ideal reading is
    ψ = 90° − θ (mod 360°). Hard iron: a field fixed to the body, ``hard_iron_x``/``_y`` in
    units of the horizontal earth field, added to the body-frame field before the heading is
    computed (a heading-dependent error of up to asin(|h|)); ``offset_deg`` a constant mounting
    or declination error; ``noise_sd_deg`` Gaussian noise; then rounded to 0.1°.
Encoders (:class:`EncoderParams`, :class:`Encoders`)
    Counts per wheel revolution ``counts_per_rev``: default 3200 = a 16-line disc on the motor
    shaft read in 4× quadrature (64 edges per motor turn) behind a 50:1 gearbox, close to the
    49:1 implied by the motor model. Totals are floor(wheel angle / 2π × counts_per_rev),
    positive forward on both sides, wrapped like a signed 32-bit integer.

Faults (:class:`SensorFaults`) switch at run time: a ranger stuck (repeats its last echo),
a ranger always no-echo, its echo line held high, the compass failed (reading ``None``), an
encoder stuck (count frozen).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from hil_emulator.params import ParameterError, check, param
from hil_emulator.plant_port import MM_PER_ECHO_US, NO_ECHO_PULSE_US, Echo
from hil_emulator.sonar import Acoustics, SonarParams
from hil_emulator.vehicle import VehicleParams
from hil_emulator.world import World

RANGERS = ("left", "front", "right")
"""The three forward rangers, in firing order."""
SIDE_RANGERS = ("side_left", "side_right")
"""The optional side pair, fired after the three in this order."""
ENCODERS = ("left", "right")
ECHO_BACKLOG = 64
"""Pings kept for the firmware to take; older ones are forgotten (it reads the last three)."""


def wrap_int32(n: int) -> int:
    """Wrap an integer into the signed 32-bit range, as the firmware's long counter does."""
    return (n + 2**31) % 2**32 - 2**31


@dataclass(frozen=True)
class Mount:
    """Sensor pose on the body: position (m, body frame) and yaw (degrees, CCW from +x)."""

    x_m: float = param(0.125, -1.0, 1.0, "m", "ahead of the drive-axle midpoint")
    y_m: float = param(0.0, -1.0, 1.0, "m", "left of the centre line")
    yaw_deg: float = param(0.0, -180.0, 180.0, "°", "pointing direction, CCW from forward")

    def __post_init__(self) -> None:
        check(self)


def side_mounts(footprint_width_m: float) -> tuple[Mount, Mount]:
    """The side pair's default mounts on a body ``footprint_width_m`` wide (m): on the drive
    axle (x = 0), at the footprint's left and right edges, looking straight out (±90°)."""
    half = footprint_width_m / 2.0
    return Mount(0.0, half, 90.0), Mount(0.0, -half, -90.0)


_CH3_SIDE_LEFT, _CH3_SIDE_RIGHT = side_mounts(VehicleParams().footprint_width_m)  # ch3's body


@dataclass(frozen=True)
class RangerMounts:
    """Where the rangers sit: the three at the front edge of the body, the outer two looking
    45° out; the optional side pair (used only with ``side = true``) on the flanks, looking
    90° out (defaults for the ch3 footprint; a scenario's come from its vehicle profile)."""

    left: Mount = field(default_factory=lambda: Mount(0.125, 0.10, 45.0))
    front: Mount = field(default_factory=lambda: Mount(0.125, 0.0, 0.0))
    right: Mount = field(default_factory=lambda: Mount(0.125, -0.10, -45.0))
    side_left: Mount = field(default_factory=lambda: _CH3_SIDE_LEFT)
    side_right: Mount = field(default_factory=lambda: _CH3_SIDE_RIGHT)


@dataclass(frozen=True)
class RangerParams:
    """HC-SR04 model parameters (shared by the three rangers)."""

    cone_deg: float = param(15.0, 1.0, 60.0, "°", "full angle of the sensing cone")
    min_range_mm: int = param(20, 0, 500, "mm", "nearest measurable distance")
    max_range_mm: int = param(4000, 100, 10000, "mm", "farthest echo; beyond it no echo")
    noise_sd_mm: float = param(3.0, 0.0, 200.0, "mm", "standard deviation of range noise")
    dropout_prob: float = param(0.0, 0.0, 1.0, "", "probability a ping returns no echo")
    ping_interval_ms: float = param(30.0, 29.0, 1000.0, "ms", "time between successive pings")
    side: bool = param(False, doc="the side ranger pair (side_left, side_right) is fitted")
    mounts: RangerMounts = field(default_factory=RangerMounts)

    @property
    def names(self) -> tuple[str, ...]:
        """The fitted rangers in firing order."""
        return RANGERS + SIDE_RANGERS if self.side else RANGERS

    def __post_init__(self) -> None:
        check(self)
        if self.min_range_mm >= self.max_range_mm:
            raise ParameterError("min_range_mm", "must be below max_range_mm")


@dataclass(frozen=True)
class CompassParams:
    """CMPS03 model parameters."""

    noise_sd_deg: float = param(0.5, 0.0, 45.0, "°", "standard deviation of heading noise")
    offset_deg: float = param(0.0, -180.0, 180.0, "°", "constant mounting/declination error")
    hard_iron_x: float = param(0.0, -0.9, 0.9, "", "body-x hard-iron field / earth field")
    hard_iron_y: float = param(0.0, -0.9, 0.9, "", "body-y hard-iron field / earth field")

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class EncoderParams:
    """Quadrature encoder parameters."""

    counts_per_rev: int = param(3200, 1, 10_000_000, "counts", "per wheel revolution")

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class SensorParams:
    """All sensor parameters of a vehicle."""

    ranger: RangerParams = field(default_factory=RangerParams)
    compass: CompassParams = field(default_factory=CompassParams)
    encoder: EncoderParams = field(default_factory=EncoderParams)


class Switches:
    """Named on/off fault switches, settable as ``s.front = True`` or ``s["front"] = True``."""

    def __init__(self, names: tuple[str, ...]) -> None:
        self._state = dict.fromkeys(names, False)

    def _known(self, name: str) -> str:
        if name not in self._state:
            raise KeyError(f"unknown sensor {name!r}; expected one of {', '.join(self._state)}")
        return name

    def __getitem__(self, name: str) -> bool:
        return self._state[self._known(name)]

    def __setitem__(self, name: str, on: bool) -> None:
        self._state[self._known(name)] = bool(on)

    def __getattr__(self, name: str) -> bool:
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self[name]
        except KeyError as exc:
            raise AttributeError(str(exc)) from None

    def __setattr__(self, name: str, on: bool) -> None:
        if name.startswith("_"):
            object.__setattr__(self, name, on)
        else:
            self[name] = on

    def as_dict(self) -> dict[str, bool]:
        """Switch states by name."""
        return dict(self._state)


class SensorFaults:
    """Run-time sensor fault switches (all off at start).

    ``ranger_stuck[name]`` / ``ranger_no_echo[name]`` / ``echo_stuck_high[name]`` (the echo
    line held high: the firmware reads no echo and reports RANGER_FAULT) for each fitted
    ranger (``rangers``: left, front, right, and the side pair when fitted);
    ``compass_fault``; ``encoder_stuck[name]`` for left, right. :meth:`set` takes a dotted
    name, e.g. ``faults.set("ranger_stuck.front", True)``, for command lines.
    """

    def __init__(self, rangers: tuple[str, ...] = RANGERS) -> None:
        self.ranger_stuck = Switches(rangers)
        self.ranger_no_echo = Switches(rangers)
        self.echo_stuck_high = Switches(rangers)
        self.encoder_stuck = Switches(ENCODERS)
        self.compass_fault = False

    def set(self, name: str, on: bool) -> None:
        """Switch the fault ``name`` ("compass_fault" or "<group>.<sensor>") on or off."""
        if name == "compass_fault":
            self.compass_fault = bool(on)
            return
        group, _, sensor = name.partition(".")
        groups = {
            "ranger_stuck": self.ranger_stuck,
            "ranger_no_echo": self.ranger_no_echo,
            "echo_stuck_high": self.echo_stuck_high,
            "encoder_stuck": self.encoder_stuck,
        }
        switches = groups.get(group)
        if switches is None:
            raise KeyError(
                f"unknown fault {name!r}; expected compass_fault, ranger_stuck.<ranger>, "
                "ranger_no_echo.<ranger>, echo_stuck_high.<ranger> or encoder_stuck.<encoder>"
            )
        switches[sensor] = on

    def as_dict(self) -> dict:
        """JSON-able state of every switch."""
        return {
            "ranger_stuck": self.ranger_stuck.as_dict(),
            "ranger_no_echo": self.ranger_no_echo.as_dict(),
            "echo_stuck_high": self.echo_stuck_high.as_dict(),
            "compass_fault": self.compass_fault,
            "encoder_stuck": self.encoder_stuck.as_dict(),
        }


class Rangers:
    """The HC-SR04 rangers (``params.names``) and their firing schedule."""

    def __init__(self, params: RangerParams, rng: np.random.Generator,
                 sonar: SonarParams | None = None,
                 sonar_rng: np.random.Generator | None = None) -> None:
        """``sonar`` (with its own ``sonar_rng``): the field acoustics, when switched on."""
        self.params = params
        self._rng = rng
        self.acoustics: Acoustics | None = None
        """The field acoustics (hil_emulator/sonar.py); None: the ideal cone."""
        if sonar is not None and sonar.on:
            if sonar_rng is None:
                raise ValueError("the field sonar needs its own random generator (sonar_rng)")
            self.acoustics = Acoustics(sonar, sonar_rng)
        self.names = params.names
        """The fitted rangers in firing order (Echo.ranger indexes it)."""
        self._mounts = [
            (m.x_m, m.y_m, math.radians(m.yaw_deg))
            for m in (getattr(params.mounts, name) for name in self.names)
        ]
        self._half_angle = math.radians(0.5 * params.cone_deg)
        self.readings: dict[str, int | None] = dict.fromkeys(self.names)
        """Latest reading per ranger, mm or None (no echo / not yet fired)."""
        self.truth_m: dict[str, float | None] = dict.fromkeys(self.names)
        """True distance (m) at each ranger's latest ping, to the nearest surface in its
        ``cone_deg`` cone (under either profile); None if nothing within range."""
        self.next_ping_s = 0.0
        """Time (s) of the next ping."""
        self.echoes: deque[Echo] = deque(maxlen=ECHO_BACKLOG)
        """Pings not yet taken by the firmware, oldest first (see :meth:`take_echoes`)."""
        self._turn = 0

    def measure(self, true_m: float) -> int | None:
        """One ping's reading (mm, or None) for a true distance in metres (inf: nothing)."""
        p = self.params
        noise = self._rng.normal(0.0, p.noise_sd_mm) if p.noise_sd_mm > 0.0 else 0.0
        dropped = self._rng.random() < p.dropout_prob
        if dropped or true_m * 1000.0 > p.max_range_mm:
            return None
        mm = round(true_m * 1000.0 + noise)
        if mm > p.max_range_mm:
            return None
        return max(p.min_range_mm, mm)

    def hear(self, t: float, world: World, px: float, py: float, heading: float) -> int | None:
        """One ping's reading (mm as the firmware converts the echo time, or None) under the
        field acoustics, from the apex (px, py) looking along ``heading`` (rad, world)."""
        p, ac = self.params, self.acoustics
        hits = world.cone_hits(t, px, py, heading, ac.beam_edge_rad, ac.params.axis_range_m)
        range_m = ac.heard_m(hits)
        noise = self._rng.normal(0.0, p.noise_sd_mm) if p.noise_sd_mm > 0.0 else 0.0
        dropped = self._rng.random() < p.dropout_prob
        if range_m is not None:
            range_m = max(0.0, range_m + noise * 1e-3)
        echo_s = ac.echo_time_s(t, range_m)
        if dropped or echo_s is None:
            return None
        mm = round(echo_s * 1e6 * MM_PER_ECHO_US)
        if mm > p.max_range_mm:
            return None
        return max(p.min_range_mm, mm)

    def take_echoes(self) -> list[Echo]:
        """The pings since the last call, oldest first (the firmware's echo interrupt)."""
        taken = list(self.echoes)
        self.echoes.clear()
        return taken

    def ping(
        self, t: float, world: World, x: float, y: float, theta: float, faults: SensorFaults
    ) -> str:
        """Fire the ranger whose turn it is, at vehicle pose (m, m, rad); returns its name."""
        name = self.names[self._turn]
        reading = self.sample(self._turn, t, world, x, y, theta, faults)
        width_us = NO_ECHO_PULSE_US if reading is None else reading / MM_PER_ECHO_US
        self.echoes.append(Echo(self._turn, width_us, faults.echo_stuck_high[name]))
        self._turn = (self._turn + 1) % len(self.names)
        self.next_ping_s += self.params.ping_interval_ms * 1e-3
        return name

    def sample(
        self, index: int, t: float, world: World, x: float, y: float, theta: float,
        faults: SensorFaults,
    ) -> int | None:
        """What ranger ``index`` (0 left, 1 front, 2 right, 3 side_left, 4 side_right) measures
        at time ``t`` (s) from vehicle pose (m, m, rad, world frame): mm, or None for no echo;
        kept as its latest reading and truth. Faults apply (an echo line held high reads None
        here)."""
        name = self.names[index]
        mx, my, myaw = self._mounts[index]
        c, s = math.cos(theta), math.sin(theta)
        px, py, heading = x + mx * c - my * s, y + mx * s + my * c, theta + myaw
        true_m = world.cone_range(t, px, py, heading, self._half_angle)
        if self.acoustics is None:
            reading = self.measure(true_m)
        else:
            reading = self.hear(t, world, px, py, heading)
        self.truth_m[name] = true_m if true_m * 1000.0 <= self.params.max_range_mm else None
        stuck_high = faults.echo_stuck_high[name]
        if faults.ranger_no_echo[name] or stuck_high:
            reading = None
        if faults.ranger_stuck[name] and not stuck_high:
            reading = self.readings[name]  # the part repeats its last echo
        self.readings[name] = reading
        return reading


class Compass:
    """CMPS03 heading from the world heading."""

    def __init__(self, params: CompassParams, rng: np.random.Generator) -> None:
        self.params = params
        self._rng = rng
        self._samples: list[tuple[float, float]] = []
        self._correction = (0.0, 0.0)

    def _field(self, theta: float) -> tuple[float, float]:
        """The horizontal field the sensor sees in the body frame (earth field unit + hard iron)."""
        p = self.params
        return math.sin(theta) + p.hard_iron_x, math.cos(theta) + p.hard_iron_y

    def calibrate(self, point: int, theta: float) -> None:
        """The CMPS03's calibration write (255 to register 15) at ``point`` 1..4, facing θ (rad).

        The part samples its field at each of the four points; after the fourth it removes the
        mean of the four samples, which is the hard-iron field when the points are the four
        cardinal directions. Point 1 starts a new calibration. Points out of order raise
        ValueError (the firmware answers BADVAL before writing).
        """
        if point == 1:
            self._samples = []
        if point != len(self._samples) + 1:
            raise ValueError(f"calibration point {point} out of order")
        self._samples.append(self._field(theta))
        if point == 4:
            self._correction = (sum(x for x, _ in self._samples) / 4.0,
                                sum(y for _, y in self._samples) / 4.0)

    def true_heading_deg(self, theta: float) -> float:
        """Ideal compass heading (°, clockwise from north = +y, [0, 360)) for world θ (rad)."""
        return (90.0 - math.degrees(theta)) % 360.0

    def read(self, theta: float, faults: SensorFaults) -> int | None:
        """Reading in tenths of a degree 0–3599 for world heading θ (rad), or None if failed."""
        p = self.params
        noise = self._rng.normal(0.0, p.noise_sd_deg) if p.noise_sd_deg > 0.0 else 0.0
        if faults.compass_fault:
            return None
        # earth field (horizontal, unit, pointing north) in the body frame, plus hard iron,
        # less what the last four-point calibration found
        bx, by = self._field(theta)
        bx -= self._correction[0]
        by -= self._correction[1]
        psi = math.degrees(math.atan2(by, bx)) + p.offset_deg + noise
        return round(psi * 10.0) % 3600


class Encoders:
    """Two wheel encoders with int32 totals."""

    def __init__(self, params: EncoderParams) -> None:
        self.params = params
        self._held = {"left": 0, "right": 0}

    def read(self, wheel_angles: tuple[float, float], faults: SensorFaults) -> tuple[int, int]:
        """(left, right) totals for wheel angles (rad since the start)."""
        scale = self.params.counts_per_rev / (2.0 * math.pi)
        out = []
        for name, angle in zip(ENCODERS, wheel_angles, strict=True):
            if not faults.encoder_stuck[name]:
                self._held[name] = wrap_int32(math.floor(angle * scale))
            out.append(self._held[name])
        return out[0], out[1]
