"""`ugv emulate SCENARIO --firmware PATH.elf`: the real firmware in the loop (firmware_loop.py).

The options this mode adds to `ugv emulate`, and the run they start: the harness owns the pty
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
from hil_emulator.firmware_loop import BOARDS, FirmwareLoop, FirmwareLoopError
from hil_emulator.scenario import Scenario

REALTIME_SLACK = 1.05
"""Realtime: wall time over simulated time beyond which the run is reported as lagging."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The firmware-in-the-loop options of `ugv emulate` and `ugv sim`."""
    parser.add_argument("--firmware", metavar="PATH.elf",
                        help="run this firmware ELF under the simavr harness instead of the "
                             "Python impersonation (build both: make -C arduino_firmware simavr)")
    parser.add_argument("--board", choices=BOARDS, default="uno",
                        help="with --firmware: the board the ELF is built for (default uno)")


def check_rangers(side_rangers: bool) -> None:
    """Raise FirmwareLoopError for the side ranger pair: the harness feeds the sketch's three
    rangers only."""
    if side_rangers:
        raise FirmwareLoopError("the side rangers do not run with --firmware: the harness "
                                "feeds the sketch's three rangers only (leave out "
                                "--side-rangers, or the scenario's [sensors.ranger] side)")


def run(args: argparse.Namespace, scenario: Scenario, faults: FaultPlan) -> int:
    """`ugv emulate` with ``--firmware``: run until stopped or ``--until``; 0 when it ran."""
    try:
        check_rangers(scenario.sensors.ranger.side)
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
