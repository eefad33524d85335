"""`ugv emulate SCENARIO --firmware PATH.elf`: the real firmware in the loop (firmware_loop.py).

The options this mode adds to `ugv emulate`, the check of the ELF against the scenario (the
three-ranger build or the side ranger one, as the scenario fits the side pair: the host's hello
check on the ELF's boot hello, before the run), and the run they start: the harness owns the pty
at ``--link`` (its path printed on stdout, as the Python emulator prints its own), the world
feeds the ELF's pins from the scenario's plant; SIGTERM or SIGINT ends the run and the summary
goes to stderr as JSON.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path

from hil_emulator.faults import FaultError, FaultPlan
from hil_emulator.firmware_loop import (
    BOARDS,
    FirmwareLoop,
    FirmwareLoopError,
    boot_hello,
    build_elf,
)
from hil_emulator.scenario import Scenario
from pi_controller.link.session import HandshakeError, check_versions
from protocol import BASE, WITH_SIDE_RANGERS

REALTIME_SLACK = 1.05
"""Realtime: wall time over simulated time beyond which the run is reported as lagging."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The firmware-in-the-loop options of `ugv emulate` and `ugv sim`."""
    parser.add_argument("--firmware", metavar="PATH.elf",
                        help="run this firmware ELF under the simavr harness instead of the "
                             "Python impersonation (build both: make -C arduino_firmware simavr)")
    parser.add_argument("--board", choices=BOARDS, default="uno",
                        help="with --firmware: the board the ELF is built for (default uno)")


def check_rangers(scenario: Scenario, elf: Path, board: str) -> None:
    """Raise FirmwareLoopError unless ``elf`` is the build ``scenario`` needs: with the side
    ranger pair (``[sensors.ranger] side``, ``--side-rangers``) the side ranger build, else the
    three-ranger one. The ELF's boot hello (:func:`~hil_emulator.firmware_loop.boot_hello`) is
    put to the controller's own check; a mismatch names the build to run instead."""
    side = scenario.sensors.ranger.side
    hello = boot_hello(scenario, elf, board)
    try:
        check_versions(hello, WITH_SIDE_RANGERS if side else BASE)
    except HandshakeError as error:
        if hello.msgset == BASE.hash and side:
            raise FirmwareLoopError(
                f"{elf} is a three-ranger build (its hello: message set {BASE.hash:04X}), and "
                f"{scenario.name} fits the side ranger pair: run the {board}'s side ranger "
                f"build, {build_elf(board, True)} (make -C arduino_firmware {board}-side), or "
                "leave out --side-rangers") from None
        if hello.msgset == WITH_SIDE_RANGERS.hash and not side:
            raise FirmwareLoopError(
                f"{elf} is the side ranger build (its hello: message set "
                f"{WITH_SIDE_RANGERS.hash:04X}), and {scenario.name} has no side ranger pair: "
                "add --side-rangers (or the scenario's [sensors.ranger] side = true), or run "
                f"the {board}'s three-ranger build, {build_elf(board, False)} "
                f"(make -C arduino_firmware {board})") from None
        raise FirmwareLoopError(f"{elf}: {error}") from None


def run(args: argparse.Namespace, scenario: Scenario, faults: FaultPlan) -> int:
    """`ugv emulate` with ``--firmware``: run until stopped or ``--until``; 0 when it ran."""
    try:
        check_rangers(scenario, Path(args.firmware), args.board)
        loop = FirmwareLoop(scenario, Path(args.firmware), board=args.board, speed=args.speed,
                            link=args.link, faults=faults, trace_path=args.trace,
                            until_s=args.until)
    except (FirmwareLoopError, FaultError) as error:
        print(f"ugv: error: {error}", file=sys.stderr)
        return 1
    signal.signal(signal.SIGTERM, lambda *_: loop.stop())
    signal.signal(signal.SIGINT, lambda *_: loop.stop())

    def started() -> None:
        print(args.link, flush=True)
        print(f"firmware {args.firmware} ({args.board}) in the loop on {scenario.name}, "
              f"pty {args.link}, {args.speed} speed", file=sys.stderr, flush=True)

    try:
        result = loop.run(on_start=started)
    except FirmwareLoopError as error:
        print(f"ugv: error: {error}", file=sys.stderr)
        return 1
    summary = {**result.summary, "wall_s": result.wall_s}
    if args.speed == "realtime" and result.wall_s > REALTIME_SLACK * result.sim_s:
        print(f"ugv: warning: the harness fell behind the wall clock ({result.sim_s:.1f} s "
              f"simulated in {result.wall_s:.1f} s): the firmware's timeouts ran slow",
              file=sys.stderr)
    print(json.dumps(summary, sort_keys=True), file=sys.stderr)
    return 0
