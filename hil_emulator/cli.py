"""`ugv emulate SCENARIO`: impersonate the vehicle's Arduino on a pseudo-terminal."""

import argparse
import json
import math
import signal
import sys

from hil_emulator import firmware_cli
from hil_emulator.emulator import SPEEDS, Emulator
from hil_emulator.faults import FaultError, FaultPlan
from hil_emulator.firmware import FRAME_PERIOD_S
from hil_emulator.pacing import LIVE_ANSWER_WAIT_S
from hil_emulator.pty_port import DEFAULT_LINK
from hil_emulator.realism import PROFILES
from hil_emulator.scenario import ScenarioError, load_scenario, with_seed, with_side_rangers


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ugv emulate", description=__doc__,
        epilog="Faults (repeat --fault): drop=P flip=P garbage=P latency=S jitter=S "
               "(add -tx or -rx for one direction), ranger-stuck=SIDE@T0[-T1], "
               "ranger-noecho=SIDE@T0[-T1], echo-stuck-high=SIDE@T0[-T1], compass@T0[-T1], "
               "encoder-stuck=SIDE@T0[-T1], vanish=SECONDS@T, reset@T. "
               "See hil_emulator/faults.py.")
    parser.add_argument("scenario", help="scenario name (e.g. lab) or path to a .toml file")
    parser.add_argument("--link", default=DEFAULT_LINK,
                        help=f"path of the device symlink to create (default {DEFAULT_LINK})")
    parser.add_argument("--speed", choices=SPEEDS, default="realtime")
    parser.add_argument("--seed", type=int, help="override the scenario's seed")
    parser.add_argument("--profile", choices=PROFILES,
                        help="emulator realism profile (default: the scenario's, else ideal)")
    parser.add_argument("--side-rangers", action="store_true",
                        help="fit the side ranger pair (two more HC-SR04s looking out of the "
                             "flanks; the firmware then speaks message set 85D8, an R before "
                             "every S; default: the scenario's [sensors.ranger] side)")
    parser.add_argument("--baud", type=int, default=115200)
    parser.add_argument("--boot-delay", type=float, default=1.0, metavar="S",
                        help="seconds from port open to hello (the bootloader), default 1.0")
    parser.add_argument("--fault", action="append", default=[], metavar="FAULT")
    parser.add_argument("--trace", metavar="FILE", help="write the ground-truth trace here")
    parser.add_argument("--answer-wait", type=float, default=FRAME_PERIOD_S, metavar="S",
                        help="max speed: longest wall time to wait for the answer to a frame "
                             "from a host that did not answer the one before (default "
                             f"{FRAME_PERIOD_S} s, the frame period); one that did is waited "
                             f"for up to {LIVE_ANSWER_WAIT_S:g} s")
    parser.add_argument("--until", type=float, default=math.inf, metavar="S",
                        help="stop after this many simulated seconds (default: until stopped)")
    firmware_cli.add_arguments(parser)
    return parser


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    try:
        scenario = load_scenario(args.scenario, profile=args.profile)
        if args.seed is not None:
            scenario = with_seed(scenario, args.seed)
        if args.side_rangers:
            scenario = with_side_rangers(scenario)
        faults = FaultPlan.parse(args.fault)
        faults.check_fitted(scenario.sensors.ranger.names)
    except (ScenarioError, FaultError) as error:
        print(f"ugv: error: {error}", file=sys.stderr)
        return 1
    if args.firmware:
        return firmware_cli.run(args, scenario, faults)
    emulator = Emulator(scenario, speed=args.speed, link=args.link, faults=faults,
                        trace_path=args.trace, baud=args.baud, boot_delay_s=args.boot_delay,
                        until_s=args.until, answer_wait_s=args.answer_wait)
    signal.signal(signal.SIGTERM, lambda *_: emulator.stop())
    signal.signal(signal.SIGINT, lambda *_: emulator.stop())
    print(emulator.path, flush=True)
    print(f"emulating {scenario.name} on {emulator.path} -> {emulator.port.slave_name}, "
          f"{args.speed} speed", file=sys.stderr, flush=True)
    summary = emulator.run()
    print(json.dumps(summary, sort_keys=True), file=sys.stderr)
    return 0
