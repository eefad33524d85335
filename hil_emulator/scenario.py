"""Scenario files (TOML): workspace, start, goal/waypoints, obstacles, realism profile,
parameter overrides.

The format is documented in ``hil_emulator/SCENARIOS.md``; shipped files live in
``hil_emulator/scenarios/``. :func:`load_scenario` accepts a path or a bare shipped name
("lab", "ch6_scenario_1") and returns a frozen :class:`Scenario`. Any problem raises
:class:`ScenarioError` naming the file, the dotted key (``obstacles[2].radius``) and the
problem (unknown key, wrong type, out of range, missing, bad TOML, geometry conflict).
The realism profile (``profile = "ideal"|"field"``, default ideal; hil_emulator/realism.py) is
the base the ``[realism]`` and ``[sabertooth]`` overrides apply to; ``load_scenario(...,
profile=...)`` replaces the file's choice (the command lines' ``--profile``). The side
ranger pair's mounts default to the flanks of the scenario's vehicle (``[sensors.ranger]
side = true`` fits it; :func:`with_side_rangers` is the command lines' ``--side-rangers``).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hil_emulator.geometry import Point
from hil_emulator.motor import MotorParams
from hil_emulator.params import ParameterError, build
from hil_emulator.realism import (
    IDEAL,
    PROFILES,
    RealismParams,
    profile_realism,
    profile_sabertooth,
)
from hil_emulator.sabertooth import SabertoothParams
from hil_emulator.sensors import RangerMounts, RangerParams, SensorParams, side_mounts
from hil_emulator.vehicle import DEFAULT_VEHICLE_PROFILE, VEHICLE_PROFILES, VehicleParams
from hil_emulator.world import (
    Bounds,
    Circle,
    ConstantVelocity,
    Footprint,
    ObstacleSpec,
    Polygon,
    RandomWalk,
    Static,
    World,
)

SCENARIO_DIR = Path(__file__).with_name("scenarios")
MAX_OBSTACLE_SPEED_M_S = 5.0


class ScenarioError(ValueError):
    """A scenario file cannot be used: ``file``, dotted ``key`` and ``problem`` say why."""

    def __init__(self, file: str, key: str, problem: str) -> None:
        super().__init__(f"{file}: {key}: {problem}")
        self.file = file
        self.key = key
        self.problem = problem


@dataclass(frozen=True)
class Pose:
    """Start pose: x, y in metres (world), theta in radians CCW from +x."""

    x: float
    y: float
    theta: float


@dataclass(frozen=True)
class Scenario:
    """A loaded scenario; every parameter set is complete (defaults + file overrides)."""

    name: str
    description: str
    source: str
    seed: int
    time_limit_s: float
    bounds: Bounds
    start: Pose
    waypoints: tuple[Point, ...]
    goal_tolerance_m: float
    obstacles: tuple[ObstacleSpec, ...] = ()
    rulebase: str | None = None
    """The rule base the controller should drive this scenario with (a shipped name, or a
    path made relative to the working directory); None: the controller's default."""
    vehicle: VehicleParams = field(default_factory=VehicleParams)
    motor: MotorParams = field(default_factory=MotorParams)
    sabertooth: SabertoothParams = field(default_factory=SabertoothParams)
    sensors: SensorParams = field(default_factory=SensorParams)
    vehicle_profile: str = DEFAULT_VEHICLE_PROFILE
    """The named parameter set ``vehicle`` started from (see ``VEHICLE_PROFILES``)."""
    profile: str = "ideal"
    realism: RealismParams = IDEAL

    @property
    def goal(self) -> Point:
        """The final waypoint (m, world)."""
        return self.waypoints[-1]

    def to_dict(self) -> dict[str, Any]:
        """JSON-able description (for trace headers); obstacles carry their shape/motion kind."""
        out = dataclasses.asdict(self)
        out["obstacles"] = [
            {
                "shape": type(ob.shape).__name__.lower(),
                **dataclasses.asdict(ob.shape),
                "motion": type(ob.motion).__name__,
                **dataclasses.asdict(ob.motion),
            }
            for ob in self.obstacles
        ]
        return out


_TOP_KEYS = {
    "name",
    "description",
    "seed",
    "rulebase",
    "time_limit_s",
    "bounds",
    "start",
    "goal",
    "obstacles",
    "vehicle",
    "motor",
    "sabertooth",
    "sensors",
    "profile",
    "realism",
}
_OBSTACLE_KEYS = {
    "shape",
    "centre",
    "radius",
    "vertices",
    "motion",
    "velocity",
    "speed",
    "turn_interval_s",
}


class _Reader:
    """Typed access to a TOML document with file/key-naming errors."""

    def __init__(self, file: str) -> None:
        self.file = file

    def fail(self, key: str, problem: str) -> ScenarioError:
        return ScenarioError(self.file, key, problem)

    def table(self, doc: Mapping[str, Any], key: str, path: str, allowed: set[str]) -> Mapping:
        value = doc.get(key)
        if value is None:
            raise self.fail(path, "missing table")
        if not isinstance(value, Mapping):
            raise self.fail(path, f"expected a table, got {type(value).__name__}")
        self.known(value, path, allowed)
        return value

    def known(self, table: Mapping[str, Any], path: str, allowed: set[str]) -> None:
        for key in table:
            if key not in allowed:
                where = f"{path}.{key}" if path else key
                raise self.fail(where, f"unknown key (known: {', '.join(sorted(allowed))})")

    def number(
        self,
        table: Mapping[str, Any],
        key: str,
        path: str,
        lo: float = -math.inf,
        hi: float = math.inf,
        default: float | None = None,
    ) -> float:
        where = f"{path}.{key}" if path else key
        if key not in table:
            if default is None:
                raise self.fail(where, "missing")
            return default
        value = table[key]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(where, f"expected a number, got {type(value).__name__} {value!r}")
        if not (lo <= value <= hi) or not math.isfinite(value):
            raise self.fail(where, f"out of range: {value!r} not in [{lo}, {hi}]")
        return float(value)

    def point(self, value: Any, where: str) -> Point:
        if (
            not isinstance(value, list)
            or len(value) != 2
            or any(isinstance(v, bool) or not isinstance(v, int | float) for v in value)
        ):
            raise self.fail(where, f"expected [x, y] in metres, got {value!r}")
        return float(value[0]), float(value[1])

    def points(
        self, table: Mapping[str, Any], key: str, path: str, least: int
    ) -> tuple[Point, ...]:
        where = f"{path}.{key}"
        if key not in table:
            raise self.fail(where, "missing")
        value = table[key]
        if not isinstance(value, list) or len(value) < least:
            raise self.fail(where, f"expected a list of at least {least} [x, y] points")
        return tuple(self.point(v, f"{where}[{i}]") for i, v in enumerate(value))

    def string(self, table: Mapping[str, Any], key: str, default: str) -> str:
        value = table.get(key, default)
        if not isinstance(value, str):
            raise self.fail(key, f"expected a string, got {type(value).__name__}")
        return value


def _obstacle(rd: _Reader, raw: Any, path: str) -> ObstacleSpec:
    if not isinstance(raw, Mapping):
        raise rd.fail(path, "expected a table")
    rd.known(raw, path, _OBSTACLE_KEYS)
    shape_kind = raw.get("shape")
    if shape_kind == "circle":
        centre = rd.point(raw.get("centre"), f"{path}.centre")
        shape: Circle | Polygon = Circle(*centre, rd.number(raw, "radius", path, 0.01, 100.0))
    elif shape_kind == "polygon":
        vertices = rd.points(raw, "vertices", path, 3)
        closed = zip(vertices, vertices[1:] + vertices[:1], strict=True)
        area2 = sum(a[0] * b[1] - b[0] * a[1] for a, b in closed)
        if abs(area2) < 1e-9:
            raise rd.fail(f"{path}.vertices", "polygon has no area")
        shape = Polygon(vertices)
    elif shape_kind is None:
        raise rd.fail(f"{path}.shape", 'missing ("circle" or "polygon")')
    else:
        raise rd.fail(f"{path}.shape", f'must be "circle" or "polygon", got {shape_kind!r}')
    for key in ("radius", "centre") if shape_kind == "polygon" else ("vertices",):
        if key in raw:
            raise rd.fail(f"{path}.{key}", f"not used by a {shape_kind}")
    motion_kind = raw.get("motion", "static")
    used = {"static": set(), "constant": {"velocity"}, "random_walk": {"speed", "turn_interval_s"}}
    if motion_kind not in used:
        raise rd.fail(f"{path}.motion", f"must be one of {', '.join(used)}, got {motion_kind!r}")
    for key in ("velocity", "speed", "turn_interval_s"):
        if key in raw and key not in used[motion_kind]:
            raise rd.fail(f"{path}.{key}", f'not used by motion "{motion_kind}"')
    if motion_kind == "constant":
        vx, vy = rd.point(raw.get("velocity"), f"{path}.velocity")
        if math.hypot(vx, vy) > MAX_OBSTACLE_SPEED_M_S:
            limit = MAX_OBSTACLE_SPEED_M_S
            raise rd.fail(f"{path}.velocity", f"out of range: faster than {limit} m/s")
        motion: Static | ConstantVelocity | RandomWalk = ConstantVelocity(vx, vy)
    elif motion_kind == "random_walk":
        speed = rd.number(raw, "speed", path, 0.0, MAX_OBSTACLE_SPEED_M_S)
        lo, hi = rd.point(raw.get("turn_interval_s"), f"{path}.turn_interval_s")
        if not 0.05 <= lo <= hi:
            raise rd.fail(f"{path}.turn_interval_s", f"need 0.05 <= min <= max, got [{lo}, {hi}]")
        motion = RandomWalk(speed, lo, hi)
    else:
        motion = Static()
    return ObstacleSpec(shape, motion)


def _params(rd: _Reader, doc: Mapping[str, Any], key: str, cls: type, base: Any = None) -> Any:
    """The parameters of table ``key``: ``base`` (default: the class defaults) overridden by
    the document's table."""
    try:
        if key not in doc:
            return cls() if base is None else base
        return build(cls, doc[key], base=base, prefix=f"{key}.")
    except ParameterError as exc:
        raise rd.fail(exc.key, exc.problem) from None


def _vehicle(rd: _Reader, doc: Mapping[str, Any]) -> tuple[str, VehicleParams]:
    """The ``[vehicle]`` table: its ``profile`` (a name in ``VEHICLE_PROFILES``), then the
    table's other keys as overrides of that profile."""
    table = doc.get("vehicle", {})
    if not isinstance(table, Mapping):
        raise rd.fail("vehicle", f"expected a table, got {type(table).__name__}")
    overrides = dict(table)
    name = overrides.pop("profile", DEFAULT_VEHICLE_PROFILE)
    if name not in VEHICLE_PROFILES:
        known = ", ".join(sorted(VEHICLE_PROFILES))
        raise rd.fail("vehicle.profile", f"must be one of {known}; got {name!r}")
    try:
        return name, build(VehicleParams, overrides, VEHICLE_PROFILES[name], "vehicle.")
    except ParameterError as exc:
        raise rd.fail(exc.key, exc.problem) from None


def parse_scenario(doc: Mapping[str, Any], file: str, profile: str | None = None) -> Scenario:
    """Validate a parsed TOML document into a :class:`Scenario` (``file`` names it in errors);
    ``profile`` replaces the document's realism profile."""
    rd = _Reader(file)
    rd.known(doc, "", _TOP_KEYS)
    if profile is None:
        profile = doc.get("profile", "ideal")
        where = "profile"
    else:
        where = "--profile"
    if profile not in PROFILES:
        raise rd.fail(where, f"must be one of {', '.join(PROFILES)}; got {profile!r}")
    seed = doc.get("seed", 0)
    problem = seed_problem(seed)
    if problem:
        raise rd.fail("seed", problem)
    b = rd.table(doc, "bounds", "bounds", {"min", "max"})
    lo = rd.point(b.get("min"), "bounds.min")
    hi = rd.point(b.get("max"), "bounds.max")
    if not (hi[0] - lo[0] >= 1.0 and hi[1] - lo[1] >= 1.0):
        raise rd.fail("bounds.max", "workspace must be at least 1 m × 1 m above bounds.min")
    bounds = Bounds(lo[0], lo[1], hi[0], hi[1])
    s = rd.table(doc, "start", "start", {"x", "y", "heading_deg"})
    start = Pose(
        rd.number(s, "x", "start", lo[0], hi[0]),
        rd.number(s, "y", "start", lo[1], hi[1]),
        math.radians(rd.number(s, "heading_deg", "start", -360.0, 360.0, 0.0)),
    )
    g = rd.table(doc, "goal", "goal", {"waypoints", "tolerance_m"})
    waypoints = rd.points(g, "waypoints", "goal", 1)
    for i, (wx, wy) in enumerate(waypoints):
        if not (lo[0] <= wx <= hi[0] and lo[1] <= wy <= hi[1]):
            raise rd.fail(f"goal.waypoints[{i}]", "outside the bounds")
    raw_obstacles = doc.get("obstacles", [])
    if not isinstance(raw_obstacles, list):
        raise rd.fail("obstacles", "expected an array of tables ([[obstacles]])")
    obstacles = tuple(_obstacle(rd, raw, f"obstacles[{i}]") for i, raw in enumerate(raw_obstacles))
    for i, ob in enumerate(obstacles):
        x0, y0, x1, y1 = ob.shape.extent()
        if x0 < lo[0] or y0 < lo[1] or x1 > hi[0] or y1 > hi[1]:
            raise rd.fail(f"obstacles[{i}]", "extends outside the bounds")
    vehicle_profile, vehicle = _vehicle(rd, doc)
    sensors = _params(rd, doc, "sensors", SensorParams, vehicle_sensors(vehicle))
    scenario = Scenario(
        name=rd.string(doc, "name", Path(file).stem),
        description=rd.string(doc, "description", ""),
        source=file,
        seed=seed,
        time_limit_s=rd.number(doc, "time_limit_s", "", 1.0, 86400.0, 120.0),
        bounds=bounds,
        start=start,
        waypoints=waypoints,
        goal_tolerance_m=rd.number(g, "tolerance_m", "goal", 0.01, 10.0, 0.3),
        obstacles=obstacles,
        rulebase=_rulebase(rd, doc, file),
        vehicle=vehicle,
        motor=_params(rd, doc, "motor", MotorParams),
        sabertooth=_params(rd, doc, "sabertooth", SabertoothParams,
                           SabertoothParams(**profile_sabertooth(profile))),
        sensors=sensors,
        vehicle_profile=vehicle_profile,
        profile=profile,
        realism=_params(rd, doc, "realism", RealismParams, profile_realism(profile)),
    )
    _check_start_free(rd, scenario)
    return scenario


def vehicle_sensors(vehicle: VehicleParams) -> SensorParams:
    """The sensor defaults on ``vehicle``: the side pair's mounts on its footprint's flanks
    (:func:`~hil_emulator.sensors.side_mounts`), everything else the models' defaults."""
    left, right = side_mounts(vehicle.footprint_width_m)
    return SensorParams(ranger=RangerParams(mounts=RangerMounts(side_left=left,
                                                                side_right=right)))


def with_side_rangers(scenario: Scenario) -> Scenario:
    """``scenario`` with the side ranger pair fitted (``--side-rangers``), at the mounts the
    scenario gives them (by default its vehicle's flanks)."""
    sensors = scenario.sensors
    ranger = dataclasses.replace(sensors.ranger, side=True)
    return dataclasses.replace(scenario, sensors=dataclasses.replace(sensors, ranger=ranger))


def seed_problem(seed: Any) -> str | None:
    """Why ``seed`` cannot seed a scenario's random streams, or None (an int in [0, 2**63))."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        return f"expected an integer in [0, 2**63), got {seed!r}"
    return None


def with_seed(scenario: Scenario, seed: int) -> Scenario:
    """``scenario`` with its seed replaced (a command line's ``--seed``); ScenarioError for a
    seed the random streams cannot take."""
    problem = seed_problem(seed)
    if problem:
        raise ScenarioError("--seed", str(seed), problem)
    return dataclasses.replace(scenario, seed=seed)


def _rulebase(rd: _Reader, doc: Mapping[str, Any], file: str) -> str | None:
    """The top-level ``rulebase``: a bare name as it is, a path made relative to the scenario
    file's folder. Whether it loads is the controller's business (`ugv sim` checks it)."""
    if "rulebase" not in doc:
        return None
    value = rd.string(doc, "rulebase", "")
    if not value:
        raise rd.fail("rulebase", "expected a rule base name or a path, got an empty string")
    if "/" in value or value.endswith(".toml"):
        return str(Path(file).parent / value)
    return value


def _check_start_free(rd: _Reader, sc: Scenario) -> None:
    footprint = Footprint(sc.vehicle)
    x, y, theta = sc.start.x, sc.start.y, sc.start.theta
    poly = footprint.polygon(x, y, theta)
    b = sc.bounds
    xs, ys = [px for px, _ in poly], [py for _, py in poly]
    clearances = {f"the wall x = {b.xmin:g} m": min(xs) - b.xmin,
                  f"the wall x = {b.xmax:g} m": b.xmax - max(xs),
                  f"the wall y = {b.ymin:g} m": min(ys) - b.ymin,
                  f"the wall y = {b.ymax:g} m": b.ymax - max(ys)}
    wall, clearance = min(clearances.items(), key=lambda item: item[1])
    if clearance <= 0.0:
        raise rd.fail("start", f"the vehicle footprint ({sc.vehicle.footprint_length_m:g} m long "
                      f"× {sc.vehicle.footprint_width_m:g} m wide) reaches {-clearance:.3f} m "
                      f"past {wall} at t = 0; move the start at least that far inside")
    world = World(sc.bounds, list(sc.obstacles), sc.seed)
    for i, ob in enumerate(world.obstacles):
        if ob.distance_to_polygon(0.0, poly) <= 0.0:
            raise rd.fail("start", f"vehicle footprint touches obstacles[{i}] at t = 0")


def list_scenarios() -> list[str]:
    """Names of the shipped scenarios."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def load_scenario(path_or_name: str | Path, profile: str | None = None) -> Scenario:
    """Load a scenario from a path, or a shipped one by bare name (see :func:`list_scenarios`);
    ``profile`` (ideal, field) replaces the file's realism profile."""
    path = Path(path_or_name)
    if not path.suffix and path.parent == Path("."):
        shipped = SCENARIO_DIR / f"{path}.toml"
        if not shipped.exists():
            known = ", ".join(list_scenarios())
            raise ScenarioError(str(path), "<file>", f"no such shipped scenario (known: {known})")
        path = shipped
    file = str(path)
    try:
        text = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(file, "<file>", f"cannot read: {exc.strerror}") from None
    try:
        doc = tomllib.loads(text.decode("utf-8"))
    except UnicodeDecodeError:
        raise ScenarioError(file, "<file>", "not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(file, "<toml>", f"invalid TOML: {exc}") from None
    return parse_scenario(doc, file, profile)
