"""`ugv sim SCENARIO`: the emulator and the controller as two processes on a pseudo-terminal.

Starts `ugv emulate` on the scenario, then `ugv run` on the pty it prints, with a controller
config made from the scenario's vehicle (the same calibration numbers on both sides), waits
for the controller to finish, stops the emulator and reports the outcome. Outcomes come from
the emulator's ground-truth trace, never from the controller's own belief.

The two processes on a pty stay the default: it is the rehearsal of the vehicle itself (the
real serial stack, the controller as the service runs it). ``--inprocess`` runs the same
emulator and controller in this process, lock-step in simulated time (ugv/inprocess.py): the
same summary and files, many times faster, the same run on any machine; sweeps use it.

The rule base is ``--rulebase``, else the scenario's own ``rulebase`` key, else the
controller's default (``vehicle``); it is loaded once here, so a bad one is an error naming
where it came from before anything starts.

With ``--trajectory NAME`` the controller tracks that reference (``navigator.kind = "track"``)
from the scenario's start instead of driving to its goal; the outcome adds the true pose's
RMS and maximum distance from the reference (:func:`ugv.outcome.tracking_errors`).
"""

import argparse
import contextlib
import json
import math
import signal
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import NoReturn

from hil_emulator import firmware_cli
from hil_emulator.emulator import SPEEDS
from hil_emulator.faults import FaultError, FaultPlan
from hil_emulator.firmware_loop import FirmwareLoopError, check_files
from hil_emulator.realism import PROFILES
from hil_emulator.scenario import (
    Scenario,
    ScenarioError,
    load_scenario,
    with_seed,
    with_side_rangers,
)
from pi_controller.control.policies import GOVERNED_NAVIGATORS, POLICIES
from pi_controller.errors import UGVError
from pi_controller.navigation.fuzzy import RuleBaseError, load_rulebase
from pi_controller.tracking.controllers import CONTROLLERS
from pi_controller.tracking.references import TRAJECTORIES, trajectory
from ugv.inprocess import run_inprocess
from ugv.outcome import contact_phrase, summarise, tracking_errors
from ugv.sim_config import controller_config, tracker_section

EXIT_REACHED, EXIT_FAILED, EXIT_GAVE_UP, EXIT_BAD_INPUT = 0, 1, 2, 4
"""`ugv sim`'s exit codes: the goal reached without contact; contact, or the run failed
(goal not reached, the controller stopped with an error); the controller gave up at the
time limit without contact; the scenario, rule base, fault or seed did not load (nothing ran)."""

DEFAULT_RULEBASE = "vehicle"

ANSWER_WAIT_S = 1.0
"""At max speed, how long the emulator waits for the controller's answer to a frame it could
read: long enough that a busy machine does not change the run, so a seed gives the same run."""


EPILOG = f"""\
faults (--fault, repeatable; P a probability, S seconds, T simulated seconds since the
emulator started; add -tx or -rx to a wire fault for one direction, tx = emulator to host):
  drop=P             drop each byte with probability P (per byte)
  flip=P             flip one bit of each byte with probability P (per byte)
  garbage=P          a 1..16-byte garbage burst before a line with probability P (per line)
  latency=S          add S seconds to every line
  jitter=S           add a uniform 0..S seconds to every line
  ranger-stuck=SIDE@T0[-T1]     left/front/right (side_left/side_right) ranger repeats its
                                last reading
  ranger-noecho=SIDE@T0[-T1]    the ranger reports no echo
  echo-stuck-high=SIDE@T0[-T1]  the echo line held high: no echo and RANGER_FAULT
  compass@T0[-T1]               the compass read fails
  encoder-stuck=SIDE@T0[-T1]    the left/right encoder stops counting
  vanish=S@T         the device disappears at T for S seconds
  reset@T            the firmware resets at T (hello again)
  e.g. --fault flip=0.001 --fault ranger-noecho=left@3-6

exit status:
  {EXIT_REACHED}  the goal was reached without contact (--trajectory: the reference run to its end)
  {EXIT_FAILED}  contact, or the run failed (goal not reached, controller error)
  {EXIT_GAVE_UP}  the controller gave up at the time limit (no contact)
  {EXIT_BAD_INPUT}  the scenario, rule base, fault, seed or command line did not load; nothing ran
     (with --json: one object {{"error": ..., "exit": {EXIT_BAD_INPUT}}} on stdout)
"""


class _Parser(argparse.ArgumentParser):
    """A bad command line exits with :data:`EXIT_BAD_INPUT`, not argparse's 2 (gave up)."""

    def error(self, message: str) -> NoReturn:
        self.print_usage(sys.stderr)
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="ugv sim", description=__doc__.splitlines()[0],
                                     epilog=EPILOG,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenario", help="scenario name (lab, ch6_scenario_1, …) or .toml path")
    parser.add_argument("--navigator", choices=(*POLICIES, *GOVERNED_NAVIGATORS),
                        default="guarded", metavar="NAVIGATOR",
                        help="guarded: ours (local map, footprint governor, movers, escape); "
                             "switch: the thesis' hard OA/TR switch; blend: the smooth blend "
                             "of the two by obstacle proximity; anfis, anfis-blend: the same on "
                             "the ANFIS networks of the rule base; switch+governor, "
                             "blend+governor, anfis+governor, anfis-blend+governor: the same "
                             "with the guarded navigator's map and footprint governor beneath; "
                             "track: a trajectory tracker (with --trajectory) "
                             "(default: %(default)s)")
    parser.add_argument("--rulebase",
                        help="rule base name (vehicle: the thesis' ch. 8 robot; simulation: "
                             "ch. 6) or TOML path (default: the scenario's rulebase key, else "
                             f"{DEFAULT_RULEBASE})")
    parser.add_argument("--speed", choices=SPEEDS, default="max",
                        help="realtime: the emulator keeps wall-clock time (20 ms frames); max: "
                             "lock-step, as fast as the controller answers (default: %(default)s)")
    parser.add_argument("--inprocess", action="store_true",
                        help="emulator and controller in this process, lock-step in simulated "
                             "time (no pty; --speed does not apply)")
    parser.add_argument("--seed", type=int,
                        help="override the scenario's seed, 0..2**63-1 (default: the scenario's)")
    parser.add_argument("--profile", choices=PROFILES,
                        help="emulator realism profile: ideal (no slip, ideal sonar) or field "
                             "(skid-steer slip, HC-SR04 acoustics, drive mismatch, battery sag) "
                             "(default: the scenario's, else ideal)")
    parser.add_argument("--side-rangers", action="store_true",
                        help="fit the optional side ranger pair on both sides of the wire: two "
                             "more HC-SR04s looking straight out of the flanks (the emulator's "
                             "firmware sends an R before every S, message set 85D8; the "
                             "controller's rangers.side) (default: the scenario's "
                             "[sensors.ranger] side, else off)")
    parser.add_argument("--fault", action="append", default=[], metavar="FAULT",
                        help="emulator fault, repeatable (the list below; default: none)")
    parser.add_argument("--out", help="directory for trace, log, config and summary "
                                      "(default: out/sim-SCENARIO)")
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    parser.add_argument("--plot", metavar="FILE.png", help="draw the run into this PNG")
    parser.add_argument("--trajectory", metavar="NAME",
                        help=f"track a reference from the start instead ({', '.join(TRAJECTORIES)}"
                             " or a waypoint file; open_track is the scenario made for it)")
    parser.add_argument("--controller", choices=CONTROLLERS,
                        help="the tracker for --trajectory (default: kanayama)")
    firmware_cli.add_arguments(parser)
    return parser


def run_sim(scenario: Scenario, out: Path, *, navigator: str = "guarded",
            rulebase: str = DEFAULT_RULEBASE, speed: str = "max", faults: list[str] | None = None,
            plot: str | None = None, firmware: str | None = None, board: str = "uno",
            trajectory: str | None = None, tracker: str = "kanayama") -> dict:
    """Run both processes on ``scenario``, results into ``out``; return the summary.
    ``firmware``: an ELF to run in the loop (on ``board``) instead of the impersonation;
    ``trajectory``: tracked by the controller ``tracker`` (the summary adds the errors)."""
    out.mkdir(parents=True, exist_ok=True)
    trace = out / "trace.jsonl"
    log_dir = out / "log"
    link = Path(tempfile.mkdtemp(prefix="ugv-sim-")) / "tty"
    emulate = [sys.executable, "-m", "ugv", "emulate", scenario.source, "--link", str(link),
               "--speed", speed, "--trace", str(trace), "--seed", str(scenario.seed),
               "--profile", scenario.profile,
               *(["--side-rangers"] if scenario.sensors.ranger.side else []),
               "--answer-wait", str(ANSWER_WAIT_S),
               *[f"--fault={f}" for f in faults or []],
               *(["--firmware", firmware, "--board", board] if firmware else [])]
    emulator = subprocess.Popen(emulate, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True)
    try:
        path = emulator.stdout.readline().strip()
        if not path:
            raise UGVError(f"the emulator did not start: {emulator.stderr.read().strip()}")
        config = out / "controller.toml"
        section = None if trajectory is None else tracker_section(scenario, trajectory,
                                                                   tracker)
        config.write_text(controller_config(scenario, path, navigator, rulebase, log_dir,
                                            section))
        waypoints = out / "waypoints.txt"
        waypoints.write_text("".join(f"{x},{y}\n" for x, y in scenario.waypoints))
        target = ["--waypoints", str(waypoints)] if trajectory is None else []
        start = scenario.start
        controller = subprocess.run(
            [sys.executable, "-m", "ugv", "run", "--config", str(config), *target,
             "--start", f"{start.x},{start.y},{math.degrees(start.theta)}"],
            stdin=subprocess.DEVNULL, check=False)
    finally:
        emulator.send_signal(signal.SIGTERM)
        _, emulator_err = emulator.communicate(timeout=30)
        with contextlib.suppress(OSError):
            link.parent.rmdir()
    logs = sorted(log_dir.glob("ugv-*.jsonl"))
    if not logs:
        raise UGVError(f"the controller wrote no log (exit {controller.returncode}); "
                       f"emulator said: {emulator_err.strip()[-500:]}")
    summary = summarise(scenario, trace, logs[-1])
    summary["controller_exit"] = controller.returncode
    if trajectory is not None:
        summary.update(tracking_errors(trace, logs[-1]))
    write_results(scenario, out, summary, plot)
    return summary


def write_results(scenario: Scenario, out: Path, summary: dict, plot: str | None) -> None:
    """``summary.json`` into ``out`` (which holds the run's trace and log), and the plot."""
    (out / "summary.json").write_text(json.dumps(summary, indent=2, sort_keys=True) + "\n")
    if plot:
        from ugv.plot import plot_run  # matplotlib only when a plot is asked for
        plot_run(scenario, out / "trace.jsonl", sorted((out / "log").glob("ugv-*.jsonl"))[-1],
                 plot)


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    try:
        scenario, rulebase = load_inputs(args)
    except UGVError as error:
        if args.json:
            print(json.dumps({"error": str(error), "exit": EXIT_BAD_INPUT}, sort_keys=True))
        print(f"ugv: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = Path(args.out or f"out/sim-{scenario.name}")
    if args.inprocess:
        if args.firmware or args.trajectory:
            raise UGVError("--inprocess drives the firmware model towards a goal; --firmware "
                           "and --trajectory run over the pty (leave out --inprocess)")
        summary = run_inprocess(scenario, navigator=args.navigator, rulebase=rulebase,
                                faults=args.fault, out=out).summary
        write_results(scenario, out, summary, args.plot)
    else:
        summary = run_sim(scenario, out, navigator=args.navigator, rulebase=rulebase,
                          speed=args.speed, faults=args.fault, plot=args.plot,
                          firmware=args.firmware, board=args.board,
                          trajectory=args.trajectory, tracker=args.controller or "kanayama")
    code = exit_code(summary)
    summary["exit"] = code
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    elif args.trajectory:
        print(f"{scenario.name}: {tracking_line(summary)}; results in {out}/")
    else:
        print(f"{scenario.name}: {summary_line(summary)}; results in {out}/")
    return code


def load_inputs(args: argparse.Namespace) -> tuple[Scenario, str]:
    """The scenario (with ``--seed``) and the rule base to drive it with; UGVError naming
    what did not load. Faults and ``--trajectory`` are read here too, so a bad word or
    reference stops the run before it starts."""
    try:
        scenario = load_scenario(args.scenario, profile=args.profile)
        if args.seed is not None:
            scenario = with_seed(scenario, args.seed)
        if args.side_rangers:
            scenario = with_side_rangers(scenario)
        FaultPlan.parse(args.fault).check_fitted(scenario.sensors.ranger.names)
        if args.firmware:
            check_files(Path(args.firmware), board=args.board)
            firmware_cli.check_rangers(scenario, Path(args.firmware), args.board)
    except (ScenarioError, FaultError, FirmwareLoopError) as error:
        raise UGVError(str(error)) from None
    if args.controller and not args.trajectory:
        raise UGVError("--controller picks the tracker for --trajectory: give both")
    if args.navigator == "track" and not args.trajectory:
        raise UGVError("--navigator track needs --trajectory NAME (the reference to track)")
    if args.trajectory:
        trajectory(args.trajectory)    # a bad name or waypoint file stops the run here
    rulebase, where = args.rulebase, "--rulebase"
    if rulebase is None and scenario.rulebase is not None:
        rulebase, where = scenario.rulebase, f"{scenario.source}: rulebase"
    rulebase = rulebase or DEFAULT_RULEBASE
    try:
        load_rulebase(rulebase)
    except RuleBaseError as error:
        raise UGVError(f"{where}: {rulebase!r} is not a usable rule base: {error}") from None
    return scenario, rulebase


def exit_code(summary: dict) -> int:
    """The exit status of a finished run (see :data:`EXIT_REACHED` …)."""
    if summary["collided"]:
        return EXIT_FAILED
    if summary.get("tracking_finished", summary["reached"]):   # a tracking run: to its end
        return EXIT_REACHED
    return EXIT_GAVE_UP if summary["controller_exit"] == EXIT_GAVE_UP else EXIT_FAILED


def summary_line(summary: dict) -> str:
    """One line, contact first: what was hit and when (controller time), then the goal."""
    goal = (f"reached the goal in {summary['time_s']:.1f} s" if summary["reached"]
            else f"did NOT reach the goal ({summary['time_s']:.1f} s)")
    return (f"{contact_phrase(summary)}, min clearance {summary['min_clearance_m']:.2f} m; "
            f"{goal}, path {summary['path_length_m']:.1f} m, "
            f"{summary['mode_switches']} mode switches, "
            f"pose error {summary['pose_error_m']:.2f} m, bad lines {summary['bad_lines']}")


def tracking_line(summary: dict) -> str:
    """One line for a tracking run, contact first, then how far the truth was from the reference."""
    end = ("ran to the reference's end" if summary["tracking_finished"]
           else f"did NOT finish ({summary['tracked_s']:.1f} s)")
    return (f"{contact_phrase(summary)}; {summary['controller']} on {summary['trajectory']} "
            f"{end}, position error RMS {summary['rms_position_error_m']:.3f} m, max "
            f"{summary['max_position_error_m']:.3f} m, bad lines {summary['bad_lines']}")
