"""The controller's configuration: one TOML file, loaded into frozen dataclasses.

Every key has a default, so an empty file (or no file: ``load_config(None)``) is a valid
configuration. ``deploy/ugv.example.toml`` documents every key with its unit and default; a
test keeps that file and this module in step.

Validation happens once, at start: :func:`load_config` raises :class:`ConfigError` naming the
file, the dotted key (``vehicle.wheel_radius_m``), the value and what is wrong with it, for a
file that is missing or not TOML (with its line), an unknown key (with a "did you mean" when a
known key is close), a value of the wrong type, out of its range, or not one of its choices;
a section with a ``problem()`` method (``[tracker]``) also checks what its values name (files).

Settings round-trip as plain dicts, in the manner of pySerial's ``get_settings`` /
``apply_settings``: ``Config.from_dict(cfg.to_dict()) == cfg``; the field log stores
``to_dict()`` in its header so a run can be replayed with the exact settings it had.

Units are in the key names (``_m``, ``_s``, ``_us``, ``_radps``); all values are SI except
pulse widths (µs, as on the wire) and the compass offset (degrees, as the CMPS03 reports).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import tomllib
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Self

from pi_controller.errors import FileKeyError


class ConfigError(FileKeyError):
    """The configuration file is missing, not TOML, or holds a bad key or value.

    ``source`` is the file (or ``"<dict>"``), ``key`` the dotted key ("" for the file as a
    whole), ``problem`` the reason; ``str()`` of the error combines them into one line.
    """


def _key(
    default: Any,
    lo: float | None = None,
    hi: float | None = None,
    choices: tuple[str, ...] | None = None,
) -> Any:
    """Declare a config key: its default and its allowed values (inclusive range or choices)."""
    return dataclasses.field(default=default, metadata={"lo": lo, "hi": hi, "choices": choices})


@dataclasses.dataclass(frozen=True, slots=True)
class LinkConfig:
    """The serial link to the firmware (protocol/SPEC.md §4 for the handshake)."""

    port: str = _key("/dev/ugv-arduino")
    """Device path or pySerial URL (``loop://``, ``spy://...``, ``/dev/ttyACM0``, a pty)."""
    baud: int = _key(115200, 1200, 2_000_000)
    """Line rate, baud; the protocol is specified at 115200 8N1."""
    handshake_timeout_s: float = _key(5.0, 0.5, 60.0)
    """Longest wait for the firmware's hello after opening the port, s."""
    hello_retry_s: float = _key(1.0, 0.1, 10.0)
    """Period of the host hello sent while no firmware hello has arrived, s."""
    stale_limit_s: float = _key(0.5, 0.05, 5.0)
    """No valid frame for this long: the link is stale and the vehicle held stopped, s."""
    reconnect_backoff_s: float = _key(0.5, 0.05, 60.0)
    """First wait before reopening a vanished device, s; doubled on each failure."""
    reconnect_backoff_max_s: float = _key(8.0, 0.05, 600.0)
    """Longest wait between two reopening attempts, s."""


FOOTPRINT_WIDTH_M = 0.45
"""The ch. 3 vehicle's footprint width, m: the default of ``vehicle.footprint_width_m``, and
twice the default side ranger offset (the side rangers sit on the body's flanks)."""


@dataclasses.dataclass(frozen=True, slots=True)
class VehicleConfig:
    """Geometry and limits of the skid-steer vehicle (THESIS.md §1)."""

    wheel_radius_m: float = _key(0.06, 0.005, 1.0)
    """Drive wheel radius r, m (thesis text and appendix: 6 cm; its Table 3.1 says 0.12 m)."""
    half_track_m: float = _key(0.20, 0.01, 2.0)
    """L, half the distance between the left and right wheel contact lines, m."""
    counts_per_rev: int = _key(3200, 1, 10_000_000)
    """Encoder counts per WHEEL revolution: 16-line motor-shaft disc, ×4 quadrature, 50:1 gearbox
    (the emulator's default vehicle has the same)."""
    max_wheel_speed_radps: float = _key(20.94, 0.1, 500.0)
    """Wheel speed at full command, rad/s (200 RPM no-load: 200 × 2π / 60 = 20.94)."""
    coast_time_constant_s: float = _key(0.47, 0.01, 10.0)
    """Time constant of the speed decay with the motors idle, s: carries the pose estimate
    through a link gap in which the firmware reset (its encoder totals restart)."""
    footprint_length_m: float = _key(0.25, 0.05, 3.0)
    """Length of the vehicle's outline along body x (forward), m: the 25 cm body."""
    footprint_width_m: float = _key(FOOTPRINT_WIDTH_M, 0.05, 3.0)
    """Width of the outline along body y (left), m: the track 2L plus a 0.05 m wheel."""
    footprint_offset_m: float = _key(0.0, -1.0, 1.0)
    """How far the outline's centre lies ahead of the drive-axle midpoint (the pose), m."""


@dataclasses.dataclass(frozen=True, slots=True)
class RangersConfig:
    """Where the three HC-SR04s sit on the body and what they see (body frame: x forward, y
    left of the drive-axle midpoint; yaw CCW from forward). The guarded navigator's map and
    governor read them; the emulator's ``[sensors.ranger]`` table has the same numbers.

    ``side = true``: the vehicle also carries the optional side ranger pair (``side_left``,
    ``side_right``, looking straight out of the flanks), its firmware speaks the side ranger
    message set (protocol/SPEC.md: R before every S) and the guarded navigator maps their
    readings too."""

    left_x_m: float = _key(0.125, -1.0, 1.0)
    """Left ranger, ahead of the drive-axle midpoint, m."""
    left_y_m: float = _key(0.10, -1.0, 1.0)
    """Left ranger, left of the centre line, m."""
    left_yaw_deg: float = _key(45.0, -180.0, 180.0)
    """Left ranger's axis, degrees CCW from forward."""
    front_x_m: float = _key(0.125, -1.0, 1.0)
    """Front ranger, ahead of the drive-axle midpoint, m."""
    front_y_m: float = _key(0.0, -1.0, 1.0)
    """Front ranger, left of the centre line, m."""
    front_yaw_deg: float = _key(0.0, -180.0, 180.0)
    """Front ranger's axis, degrees CCW from forward."""
    right_x_m: float = _key(0.125, -1.0, 1.0)
    """Right ranger, ahead of the drive-axle midpoint, m."""
    right_y_m: float = _key(-0.10, -1.0, 1.0)
    """Right ranger, left of the centre line (negative: right of it), m."""
    right_yaw_deg: float = _key(-45.0, -180.0, 180.0)
    """Right ranger's axis, degrees CCW from forward."""
    cone_deg: float = _key(15.0, 1.0, 60.0)
    """Full angle of each ranger's sensing cone, degrees."""
    max_range_m: float = _key(4.0, 0.1, 10.0)
    """Farthest echo; beyond it a ranger reads "no echo", m."""
    ping_interval_s: float = _key(0.030, 0.029, 1.0)
    """Time between two successive pings (the firmware fires left, front, right in turn, then
    side_left, side_right with the side rangers), s."""
    side: bool = _key(False)
    """The optional side ranger pair is fitted (and the firmware built with it)."""
    side_left_x_m: float = _key(0.0, -1.0, 1.0)
    """Left side ranger, ahead of the drive-axle midpoint, m (default: on the axle)."""
    side_left_y_m: float = _key(FOOTPRINT_WIDTH_M / 2.0, -1.0, 1.0)
    """Left side ranger, left of the centre line, m (default: the ch. 3 footprint's flank)."""
    side_left_yaw_deg: float = _key(90.0, -180.0, 180.0)
    """Left side ranger's axis, degrees CCW from forward (default: straight out to the left)."""
    side_right_x_m: float = _key(0.0, -1.0, 1.0)
    """Right side ranger, ahead of the drive-axle midpoint, m."""
    side_right_y_m: float = _key(-FOOTPRINT_WIDTH_M / 2.0, -1.0, 1.0)
    """Right side ranger, left of the centre line (negative: right of it), m."""
    side_right_yaw_deg: float = _key(-90.0, -180.0, 180.0)
    """Right side ranger's axis, degrees CCW from forward (default: straight out to the right)."""


@dataclasses.dataclass(frozen=True, slots=True)
class SabertoothConfig:
    """How wheel commands become the two R/C pulse widths of the Sabertooth 2x10.

    The keys and defaults are those of the emulator's vehicle file (hil_emulator sabertooth.py),
    so one set of numbers describes the same wiring on both sides of the wire.
    """

    mode: str = _key("independent", choices=("independent", "mixed"))
    """DIP-switch mode: ``independent`` (S1 motor 1, S2 motor 2) or ``mixed`` (S1 throttle,
    S2 steering; motor 1 = throttle + steering, motor 2 = throttle − steering)."""
    motor1_side: str = _key("left", choices=("left", "right"))
    """The side of the vehicle motor 1 drives; motor 2 drives the other."""
    invert_motor1: bool = _key(True)
    """Motor 1 wired reversed: a pulse below idle drives it forward (the thesis robot: true)."""
    invert_motor2: bool = _key(True)
    """Motor 2 wired reversed (the thesis robot: true)."""
    idle_us: int = _key(1500, 1400, 1600)
    """Pulse width that holds the motors still, µs (nominal 1500)."""
    full_speed_us: int = _key(500, 50, 500)
    """Pulse offset from idle at full speed, µs: full speed is idle ± this (1000/2000 µs)."""
    deadband_us: int = _key(25, 0, 200)
    """Half-width of the driver's idle band around idle, µs (commands start at its edge)."""


@dataclasses.dataclass(frozen=True, slots=True)
class EstimatorConfig:
    """Pose estimate: odometry fused with the compass heading."""

    compass: str = _key("arduino", choices=("arduino", "pi-i2c"))
    """Where the CMPS03 is read: through the firmware's frames, or on the Pi's own I2C bus."""
    compass_weight: float = _key(0.1, 0.0, 1.0)
    """Complementary-filter weight of the compass heading per frame (0 = odometry only)."""
    compass_offset_deg: float = _key(0.0, -180.0, 180.0)
    """Compass reading when the vehicle faces magnetic north (world +y), degrees clockwise."""


@dataclasses.dataclass(frozen=True, slots=True)
class NavigatorConfig:
    """The fuzzy navigator and its stopping rules (THESIS.md §3)."""

    kind: str = _key("guarded", choices=("guarded", "switch", "blend", "anfis", "anfis-blend",
                                         "track"))
    """``guarded``: our navigator (local map, footprint governor, movers, escape;
    pi_controller/guarded/); ``switch``: the thesis' hard OA/TR switch; ``blend``: the thesis'
    smooth blend by obstacle proximity; ``anfis``, ``anfis-blend``: the same on the rule base's
    ANFIS networks (thesis ch. 7); ``track``: no navigator, the ``[tracker]`` section's
    trajectory tracker drives."""
    governor: bool = _key(False)
    """Put the guarded navigator's map and footprint governor beneath ``switch``, ``blend``,
    ``anfis`` and ``anfis-blend`` (``guarded`` always has it); false keeps them the thesis'
    reproduction."""
    rulebase: str = _key("vehicle")
    """A rule base shipped in pi_controller/navigation/rulebases/ (by name), or a TOML path."""
    obstacle_threshold_m: float | None = _key(None, 0.03, 4.0)
    """A range below this sets the obstacle flag (OA-FIS drives), m; None (the key left out):
    the rule base's own ``[switch] obstacle_threshold_m`` (simulation 0.40, vehicle 1.00), which
    matches where its Near sets end."""
    obstacle_hold_s: float = _key(1.0, 0.0, 10.0)
    """After the obstacle flag falls, obstacle avoidance stays in charge this long, s."""
    speed_fraction: float = _key(0.5, 0.1, 1.0)
    """Fraction of the top wheel speed the fuzzy outputs are scaled to."""
    goal_tolerance_m: float = _key(0.2, 0.01, 10.0)
    """The goal (or a waypoint) counts as reached within this distance, m."""
    time_limit_s: float = _key(300.0, 1.0, 86_400.0)
    """Give up with a clear status after this long without reaching the goal, s."""
    boxed_in_wait_s: float = _key(1.0, 0.0, 600.0)
    """Once boxed in, hold the stop at least this long before moving off when the way clears, s."""


@dataclasses.dataclass(frozen=True, slots=True)
class TrackerConfig:
    """The trajectory tracker that drives when ``navigator.kind = "track"`` (THESIS.md §2)."""

    trajectory: str = _key("circle")
    """A built-in reference (``linear``, ``linear90``, ``circle``, ``lemniscate``, ``square``)
    or a waypoint file (``x y`` per line, metres), laid from the pose at the first frame."""
    controller: str = _key("kanayama")
    """``pid``, ``fopid``, ``nnfopid`` (the thesis' two loops) or ``kanayama`` (ours)."""
    gains: str = _key("")
    """A gains file (``ugv track tune``) or NN-FOPID network file; "" for the built-in ones."""
    frame: str = _key("world")
    """``world``: the reference's axes are the world's; ``start``: turned by the start heading."""
    supply_v: float = _key(12.0, 1.0, 48.0)
    """Motor supply, V: full command; the trackers' volts are limited to ± this."""

    def problem(self) -> tuple[str, str] | None:
        """(key, problem) for the first value that cannot be used (an unknown name, a waypoint
        or gains file that cannot be read or does not fit the controller), None if all can."""
        # Imported here, not at the top: the tracking policy imports the pose estimator, which
        # imports this module; and numpy and the networks load only when a section is checked.
        from pi_controller.tracking.configured import TrackerSettingError, build_tracker
        try:
            build_tracker(self, VehicleConfig())
        except TrackerSettingError as error:
            return error.key, error.problem
        return None


@dataclasses.dataclass(frozen=True, slots=True)
class LogConfig:
    """The field log (one JSON Lines file per run)."""

    dir: str = _key("logs")
    """Directory of the run files; relative to the working directory unless absolute."""
    max_bytes: int = _key(64 * 1024 * 1024, 4096, 2**40)
    """Size at which a run continues in a new file (``<run>.1.jsonl``, ...), bytes."""


@dataclasses.dataclass(frozen=True, slots=True)
class GpioConfig:
    """Emergency-stop input and status LED on the Pi's header (BCM numbering)."""

    enabled: bool = _key(False)
    """Use the GPIO pins at all (off on a PC, or on a Pi without the switch and LED)."""
    estop_pin: int = _key(17, 0, 27)
    """E-stop input, BCM number; active low (pressed pulls it to ground), internal pull-up."""
    estop_debounce_s: float = _key(0.05, 0.0, 1.0)
    """The e-stop level must hold this long to count, s."""
    rearm_pin: int = _key(22, 0, 27)
    """Re-arm push button input, BCM number; active low, internal pull-up. After the e-stop is
    released, a press of this button lets the vehicle move again."""
    led_pin: int = _key(27, 0, 27)
    """Status LED output, BCM number, active high."""


@dataclasses.dataclass(frozen=True, slots=True)
class WatchdogConfig:
    """systemd watchdog notifications (``WATCHDOG=1`` on ``$NOTIFY_SOCKET``)."""

    enabled: bool = _key(True)
    """Notify from the control loop when systemd asks for it (``WatchdogSec=`` sets the period)."""


_SECTIONS: dict[str, type] = {
    "link": LinkConfig,
    "vehicle": VehicleConfig,
    "rangers": RangersConfig,
    "sabertooth": SabertoothConfig,
    "estimator": EstimatorConfig,
    "navigator": NavigatorConfig,
    "tracker": TrackerConfig,
    "log": LogConfig,
    "gpio": GpioConfig,
    "watchdog": WatchdogConfig,
}


@dataclasses.dataclass(frozen=True, slots=True)
class Config:
    """The whole configuration: one field per TOML section."""

    link: LinkConfig = dataclasses.field(default_factory=LinkConfig)
    vehicle: VehicleConfig = dataclasses.field(default_factory=VehicleConfig)
    rangers: RangersConfig = dataclasses.field(default_factory=RangersConfig)
    sabertooth: SabertoothConfig = dataclasses.field(default_factory=SabertoothConfig)
    estimator: EstimatorConfig = dataclasses.field(default_factory=EstimatorConfig)
    navigator: NavigatorConfig = dataclasses.field(default_factory=NavigatorConfig)
    tracker: TrackerConfig = dataclasses.field(default_factory=TrackerConfig)
    log: LogConfig = dataclasses.field(default_factory=LogConfig)
    gpio: GpioConfig = dataclasses.field(default_factory=GpioConfig)
    watchdog: WatchdogConfig = dataclasses.field(default_factory=WatchdogConfig)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """The settings as a nested plain dict ``{section: {key: value}}``, JSON-able; TOML-able
        but for a key left to another source (None: leave it out of a TOML file)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, table: Mapping[str, Any], source: str = "<dict>") -> Self:
        """Validate ``table`` (as parsed from TOML) and build a Config; absent keys keep defaults.

        Raises :class:`ConfigError` naming ``source``, the dotted key and the value.
        """
        if not isinstance(table, Mapping):
            raise ConfigError(source, "", f"expected a table, got {_describe(table)}")
        sections = {}
        for name, value in table.items():
            section_cls = _SECTIONS.get(name)
            if section_cls is None:
                raise ConfigError(source, name, _unknown(name, _SECTIONS, "section"))
            sections[name] = _build_section(section_cls, name, value, source)
        config = cls(**sections)
        _check_together(config, source)
        return config


def _check_together(config: Config, source: str) -> None:
    """The rules between keys: the back-off starts below its cap, and no GPIO pin serves two
    purposes. Raises ConfigError naming the second key of the pair."""
    link = config.link
    if link.reconnect_backoff_s > link.reconnect_backoff_max_s:
        raise ConfigError(source, "link.reconnect_backoff_s",
                          f"{link.reconnect_backoff_s!r} is above link.reconnect_backoff_max_s = "
                          f"{link.reconnect_backoff_max_s!r}: the first wait cannot exceed the "
                          f"longest")
    pins: dict[int, str] = {}
    for key in ("estop_pin", "rearm_pin", "led_pin"):
        pin = getattr(config.gpio, key)
        if pin in pins:
            raise ConfigError(source, f"gpio.{key}", f"BCM pin {pin} is already gpio.{pins[pin]}; "
                              f"the e-stop, the re-arm button and the LED need a pin each")
        pins[pin] = key


def keys() -> list[str]:
    """Every dotted key of the configuration (``"link.port"``, ...), in declaration order."""
    return [
        f"{name}.{f.name}"
        for name, section_cls in _SECTIONS.items()
        for f in dataclasses.fields(section_cls)
    ]


def load_config(path: str | Path | None) -> Config:
    """Read and validate the TOML file at ``path``; ``None`` gives the defaults.

    Raises :class:`ConfigError` for a missing or unreadable file, bad TOML (with its line) and
    any bad key or value.
    """
    if path is None:
        return Config()
    source = str(path)
    try:
        text = Path(path).read_bytes().decode("utf-8-sig")  # a BOM (Windows editors) is dropped
    except FileNotFoundError:
        raise ConfigError(
            source, "", "no such file (check the path; deploy/ugv.example.toml is a template)"
        ) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(source, "", f"cannot read the file: {exc}") from None
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(source, "", _toml_problem(exc, text)) from None
    return Config.from_dict(table, source)


_TOML_POSITION = re.compile(r"\s*\(at line (\d+), column (\d+)\)$")


_TABLE_TWICE = re.compile(r"Cannot declare \((.*)\) twice")


def _toml_problem(exc: tomllib.TOMLDecodeError, text: str) -> str:
    """``"line N, column C: not valid TOML: <reason>"`` from tomllib's message; a key or
    table given twice is named (tomllib says only "Cannot overwrite a value")."""
    message = str(exc)
    match = _TOML_POSITION.search(message)
    if match is None:
        return f"not valid TOML: {message}"
    reason = message[: match.start()]
    line = int(match.group(1))
    twice = _TABLE_TWICE.match(reason)
    if twice:
        table = ".".join(part.strip().strip("'\"") for part in twice.group(1).split(",") if part)
        reason = f"table [{table}] is declared twice"
    elif reason == "Cannot overwrite a value":
        key = text.splitlines()[line - 1].split("=", 1)[0].strip()
        reason = f"key {key!r} is set twice (a key may appear once in its table)"
    return f"line {line}, column {match.group(2)}: not valid TOML: {reason}"


def _build_section(section_cls: type, name: str, table: Any, source: str) -> Any:
    """One section dataclass from its TOML table, every value checked."""
    if not isinstance(table, Mapping):
        raise ConfigError(source, name, f"expected a table [{name}], got {_describe(table)}")
    hints = {key: _optional_of(tp) for key, tp in typing.get_type_hints(section_cls).items()}
    fields = {f.name: f for f in dataclasses.fields(section_cls)}
    values = {}
    for key, value in table.items():
        dotted = f"{name}.{key}"
        field = fields.get(key)
        if field is None:
            raise ConfigError(source, dotted, _unknown(key, fields, f"key in [{name}]", name))
        values[key] = _check_value(source, dotted, value, hints[key], field.metadata)
    section = section_cls(**values)
    problem = section.problem() if hasattr(section, "problem") else None
    if problem is not None:
        raise ConfigError(source, f"{name}.{problem[0]}", problem[1])
    return section


def _optional_of(tp: Any) -> tuple[type, bool]:
    """``(T, True)`` for ``T | None``, ``(tp, False)`` otherwise."""
    args = typing.get_args(tp)
    if type(None) in args:
        return next(a for a in args if a is not type(None)), True
    return tp, False


def _check_value(source: str, dotted: str, value: Any, hint: tuple[type, bool],
                 meta: Mapping[str, Any]) -> Any:
    """``value`` converted to the hint's type (an int is accepted as a float), or ConfigError.
    None is accepted for an optional key (TOML cannot write it; a dict from ``to_dict`` can)."""
    tp, optional = hint
    if optional and value is None:
        return None
    wanted = {float: "a number", int: "an integer", bool: "true or false", str: "a string"}[tp]
    ok = isinstance(value, tp) and not (tp is int and isinstance(value, bool))
    if tp is float and isinstance(value, int) and not isinstance(value, bool):
        ok, value = True, float(value)
    if not ok:
        raise ConfigError(source, dotted, f"expected {wanted}, got {_describe(value)}")
    if tp is float and not math.isfinite(value):
        raise ConfigError(source, dotted, f"expected a finite number, got {value!r}")
    lo, hi, choices = meta["lo"], meta["hi"], meta["choices"]
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise ConfigError(
            source, dotted, f"{value!r} is out of range: allowed {lo!r} to {hi!r} inclusive"
        )
    if choices is not None and value not in choices:
        raise ConfigError(
            source, dotted, f"{value!r} is not one of {', '.join(map(repr, choices))}"
        )
    return value


def _unknown(name: str, known: Mapping[str, Any], what: str, section: str = "") -> str:
    """The problem text for an unknown key, with the closest known one if any is close."""
    close = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
    hint = f"; did you mean {section + '.' if section else ''}{close[0]}?" if close else ""
    return f"unknown {what} {name!r}{hint} (known: {', '.join(known)})"


def _describe(value: Any) -> str:
    """``'a string "0.06"'``-style description of a parsed TOML value for error messages."""
    kinds = {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
             list: "an array", dict: "a table"}
    kind = next((k for t, k in kinds.items() if isinstance(value, t)), type(value).__name__)
    return f"{kind} {value!r}"
