"""`ugv calibrate compass|wheels`: guided calibration that saves its results into the config.

Both procedures drive the vehicle themselves over the serial link (slow spins in place and a
short straight run: keep 1 m clear around it) and print each step. The prompts are read from
standard input (``--yes`` answers the "press Enter" ones; a measurement the user types in is
always asked). The results are written into the config file, each key's line rewritten in
place with the comments kept (the file is created from deploy/ugv.example.toml if missing).

Run ``wheels`` first, then ``compass``: the compass procedure does not need the wheel
calibration to be right, but the check of the result (``ugv run``'s odometry) does.
"""

import argparse
import contextlib
import dataclasses
from collections.abc import Callable
from pathlib import Path

from pi_controller.calibrate.compass import calibrate_compass
from pi_controller.calibrate.session import CalibrationDrive, CalibrationError
from pi_controller.calibrate.settings import save_settings, toml_value
from pi_controller.calibrate.wheels import calibrate_wheels
from pi_controller.cli.doctor import INSTALLED_CONFIG
from pi_controller.config import Config, load_config
from pi_controller.errors import UGVError
from pi_controller.link.serial_link import Link, messages
from pi_controller.link.session import message_set
from pi_controller.version import package_version
from protocol import Stop

__all__ = ["CalibrationError", "build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ugv calibrate", description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=("compass", "wheels"),
                        help="compass: four-point calibration and residual offset; wheels: "
                             "directions, counts per revolution, effective track")
    parser.add_argument("--config", default=INSTALLED_CONFIG,
                        help=f"config file to read and save into (default: {INSTALLED_CONFIG}; "
                             "created from deploy/ugv.example.toml if missing)")
    parser.add_argument("--port", help="device path or pyserial URL (default: the config's)")
    parser.add_argument("--yes", action="store_true",
                        help="do not wait for Enter before each step")
    return parser


def _config(path: Path, port: str | None) -> Config:
    config = load_config(path) if path.exists() else Config()
    if port:
        config = dataclasses.replace(config, link=dataclasses.replace(config.link, port=port))
    return config


def _say(text: str) -> None:
    print(text, flush=True)


def _asker(yes: bool) -> Callable[[str], str]:
    def ask(prompt: str) -> str:
        if yes:
            _say(prompt.split(", then press Enter")[0] + ".")
            return ""
        return input(f"{prompt}: ")
    return ask


def _measure(prompt: str) -> str:
    try:
        return input(prompt)
    except EOFError:
        raise CalibrationError("no answer on standard input to: " + prompt.strip()) from None


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    path = Path(args.config)
    config = _config(path, args.port)
    link = Link(config.link, version=package_version(), messages=message_set(config.rangers))
    link.open()
    try:
        connected, pending = link.handshake()
        hello = connected.hello
        _say(f"connected to {config.link.port}: {hello.firmware} {hello.version}")
        vehicle = CalibrationDrive(link, config, messages(pending))
        try:
            if args.what == "compass":
                offset = calibrate_compass(vehicle, _asker(args.yes), _say)
                results: dict = {"estimator.compass_offset_deg": round(offset, 2)}
            else:
                results = calibrate_wheels(vehicle, _asker(args.yes), _measure, _say)
            vehicle.settle()
        finally:
            with contextlib.suppress(UGVError):
                link.send(Stop(0))
    finally:
        link.close()
    save_settings(path, results)
    for key, value in results.items():
        _say(f"saved {key} = {toml_value(value)} in {path}")
    return 0
