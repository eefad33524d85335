"""`ugv run`: the controller the systemd service runs — drive to the goal over the serial link,
or follow a reference trajectory (``--trajectory``, or ``navigator.kind = "track"``)."""

import argparse
import dataclasses
import math
import signal
import sys
import time
from pathlib import Path

from pi_controller.config import Config, ConfigError, load_config
from pi_controller.control.controller import Controller
from pi_controller.control.core import ControlCore, Cycle
from pi_controller.control.policies import POLICIES
from pi_controller.control.preflight import require_log_dir, rulebase_problem
from pi_controller.errors import UGVError
from pi_controller.estimation.estimator import Pose
from pi_controller.link.serial_link import Link
from pi_controller.link.session import message_set
from pi_controller.logs.fieldlog import FieldLog
from pi_controller.platform.pi_compass import open_compass
from pi_controller.tracking.controllers import CONTROLLERS
from pi_controller.version import package_version


class UsageError(UGVError):
    """A command-line value that cannot be used."""


def parse_point(text: str) -> tuple[float, float]:
    """``"X,Y"`` in metres → (x, y); both finite (no nan, no inf)."""
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise UsageError(f"{text!r} is not X,Y in metres (e.g. 15,15)") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise UsageError(f"{text!r}: the coordinates must be finite numbers of metres")
    return x, y


def read_waypoints(path: str) -> list[tuple[float, float]]:
    """A waypoint file: one ``X,Y`` (metres, world frame) per line, ``#`` comments."""
    try:
        lines = Path(path).read_text().splitlines()
    except OSError as error:
        raise UsageError(f"cannot read waypoints {path}: {error.strerror}") from None
    points = []
    for number, line in enumerate(lines, start=1):
        line = line.split("#", 1)[0].strip()
        if line:
            try:
                points.append(parse_point(line))
            except UsageError as error:
                raise UsageError(f"{path}:{number}: {error}") from None
    if not points:
        raise UsageError(f"{path}: no waypoints in the file")
    return points


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ugv run", description=__doc__)
    parser.add_argument("--port", help="device path or pyserial URL (default: the config's)")
    parser.add_argument("--config", help="TOML config file (default: built-in defaults)")
    target = parser.add_mutually_exclusive_group()
    target.add_argument("--goal", help="X,Y of the goal, metres, world frame")
    target.add_argument("--waypoints", help="file of X,Y waypoints, one per line")
    target.add_argument("--trajectory", metavar="NAME",
                        help="track this reference instead (linear, circle, lemniscate, square "
                             "or a waypoint file; sets navigator.kind = track)")
    parser.add_argument("--controller", choices=CONTROLLERS,
                        help="override the config's tracker.controller")
    parser.add_argument("--start", default="0,0,0",
                        help="start pose X,Y,HEADING (m, m, degrees CCW from +x), default 0,0,0")
    parser.add_argument("--navigator", choices=sorted(POLICIES),
                        help="override the config's navigator")
    parser.add_argument("--log-dir", help="override the config's log directory")
    parser.add_argument("--quiet", action="store_true", help="no progress line")
    return parser


def effective_config(args: argparse.Namespace) -> Config:
    """The config file with the command line's overrides applied."""
    config = load_config(args.config)
    if args.port:
        config = dataclasses.replace(config, link=dataclasses.replace(config.link, port=args.port))
    if args.navigator:
        config = dataclasses.replace(
            config, navigator=dataclasses.replace(config.navigator, kind=args.navigator))
    if args.log_dir:
        config = dataclasses.replace(config, log=dataclasses.replace(config.log, dir=args.log_dir))
    if args.trajectory:
        config = dataclasses.replace(
            config, navigator=dataclasses.replace(config.navigator, kind="track"),
            tracker=dataclasses.replace(config.tracker, trajectory=args.trajectory))
    if args.controller:
        config = dataclasses.replace(
            config, tracker=dataclasses.replace(config.tracker, controller=args.controller))
    if args.trajectory or args.controller:
        problem = config.tracker.problem()
        if problem is not None:
            key, text = problem
            if key in ("trajectory", "controller") and getattr(args, key):
                raise UsageError(f"--{key}: {text}")
            raise ConfigError(args.config or "config", f"tracker.{key}", text)
    return config


def targets(args: argparse.Namespace, config: Config) -> list[tuple[float, float]]:
    """The waypoints to drive to (metres, world frame); none when a tracker drives."""
    if config.navigator.kind == "track":
        if args.goal or args.waypoints:
            raise UsageError("--goal and --waypoints are for a navigator, but navigator.kind is "
                             "track: the tracker follows tracker.trajectory")
        return []
    if args.goal:
        return [parse_point(args.goal)]
    if args.waypoints:
        return read_waypoints(args.waypoints)
    raise UsageError("give --goal X,Y, --waypoints FILE or --trajectory NAME")


def start_pose(text: str) -> Pose:
    """``"X,Y,HEADING_DEG"`` → Pose."""
    try:
        x, y, heading = (float(v) for v in text.split(","))
    except ValueError:
        raise UsageError(f"--start {text!r} is not X,Y,HEADING_DEG") from None
    if not all(map(math.isfinite, (x, y, heading))):
        raise UsageError(f"--start {text!r}: the pose must be finite numbers")
    return Pose(x, y, math.radians(heading))


class Progress:
    """A progress line on stderr, at most twice a second."""

    def __init__(self) -> None:
        self._next = 0.0

    def __call__(self, cycle: Cycle) -> None:
        now = time.monotonic()
        if now < self._next:
            return
        self._next = now + 0.5
        d = cycle.decision
        print(f"\rt {cycle.t_s:7.2f} s  pose ({cycle.pose.x_m:6.2f}, {cycle.pose.y_m:6.2f})  "
              f"wheels ({d.wr_radps:6.2f}, {d.wl_radps:6.2f}) rad/s  mode {d.mode.value:7s}",
              end="", file=sys.stderr, flush=True)


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    config = effective_config(args)
    waypoints = targets(args, config)
    start = start_pose(args.start)
    source = args.config or "built-in defaults"
    problem = rulebase_problem(config)
    if problem is not None:
        raise ConfigError(source, "navigator.rulebase", problem)
    core = ControlCore.from_config(config, waypoints, start)
    require_log_dir(config, "--log-dir" if args.log_dir else source)
    header = {"config": core.config.to_dict(), "versions": {"ugv": package_version()},
              "waypoints": waypoints, "start": [start.x_m, start.y_m, start.theta_rad]}
    with FieldLog.create(config.log.dir, header, max_bytes=config.log.max_bytes) as log:
        link = Link(config.link, log, version=package_version(),
                    messages=message_set(config.rangers))
        compass = open_compass() if config.estimator.compass == "pi-i2c" else None
        controller = Controller(config, core, link, log,
                                progress=None if args.quiet else Progress(),
                                heading_source=compass.read_decideg if compass else None)
        signal.signal(signal.SIGTERM, lambda *_: controller.stop())
        signal.signal(signal.SIGINT, lambda *_: controller.stop())
        try:
            outcome = controller.run()
        finally:
            link.close()
            if compass is not None:
                compass.close()
        if not args.quiet:
            print(file=sys.stderr)
        last = outcome.last
        pose = f"({last.pose.x_m:.2f}, {last.pose.y_m:.2f})" if last else "(no frame)"
        print(f"{outcome.status}: {outcome.cycles} cycles, {outcome.reconnects} reconnects, "
              f"estimated pose {pose}; log {log.path}", file=sys.stderr)
    return outcome.exit_code
