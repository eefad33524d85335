"""Run one sweep case and return its row: ``run_case(case, options) -> row``.

This is the one place that drives a run: the case's scenario runs in this process, lock-step
in simulated time (:func:`ugv.inprocess.run_inprocess`: the emulator's rig on one side, the
controller as `ugv run` drives it on the other, every frame and command through the protocol
codec; no pty, no subprocess, no wall clock), and the row is made from its summary and the
ground-truth frames kept in memory (:mod:`lab.sweep.outcome`). A case is therefore the same
run on any machine and with any executor, and ``ugv sim FILE --inprocess --navigator NAV
--profile PROFILE [--fault F]`` on the file :func:`lab.sweep.cases.write_case` writes
reproduces it exactly (``ugv sim FILE`` runs it over a pty, tested to agree,
tests/sweep/test_agreement.py).

With :attr:`RunOptions.firmware` the case runs instead with the real firmware in the loop, as
`ugv sim FILE --firmware ELF --board BOARD` runs it (that very function, over the pty, the
ELF under the simavr harness at lock-step): the same row, from the same summary and frames.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from hil_emulator.faults import FaultError
from hil_emulator.firmware_loop import FirmwareLoopError, check_faults, check_files
from hil_emulator.realism import PROFILES
from hil_emulator.scenario import Scenario, load_scenario, with_side_rangers
from lab.sweep.cases import Case, write_case
from lab.sweep.options import RunOptions
from lab.sweep.outcome import error_row, run_row
from pi_controller.errors import UGVError
from ugv.inprocess import InProcessError, fault_plan, run_inprocess
from ugv.sim import run_sim


class RunnerError(UGVError, ValueError):
    """Options this runner cannot honour."""


def check_options(options: RunOptions) -> None:
    """Raise :class:`RunnerError` for options the runner cannot honour (before a sweep)."""
    if options.profile not in PROFILES:
        raise RunnerError(f"profile {options.profile!r}: the emulator's realism profiles are "
                          f"{', '.join(PROFILES)}")
    try:
        plan = fault_plan(list(options.faults))
        if options.firmware is not None:
            check_files(Path(options.firmware), board=options.board)
            check_faults(plan)
    except (InProcessError, FirmwareLoopError, FaultError) as error:
        raise RunnerError(str(error)) from None


def run_case(case: Case, options: RunOptions) -> dict:
    """Run ``case`` with ``options`` and return its row (an ``error`` row if it fails)."""
    check_options(options)
    if options.firmware is not None:
        return run_case_with_firmware(case, options)
    try:
        scenario = fitted(case.scenario(options.profile), options)
        run = run_inprocess(scenario, navigator=options.navigator,
                            faults=list(options.faults))
    except (UGVError, ValueError) as error:  # a scenario the loader refuses is a ValueError
        return error_row(case, options, str(error))
    return run_row(case, options, scenario, run.summary, run.trace.of_type("frame"))


def fitted(scenario: Scenario, options: RunOptions) -> Scenario:
    """``scenario`` with the sensors ``options`` fit (the side ranger pair)."""
    return with_side_rangers(scenario) if options.side_rangers else scenario


def run_case_with_firmware(case: Case, options: RunOptions) -> dict:
    """``case`` with the real firmware in the loop: what `ugv sim FILE --firmware ELF` does
    (:func:`ugv.sim.run_sim`: the emulator with the ELF under the simavr harness, the
    controller process on its pty, lock-step pacing), on the case written as a scenario file;
    the row from the run's summary and the trace's ground-truth frames, as in-process."""
    with tempfile.TemporaryDirectory(prefix="ugv-sweep-fw-") as tmp:
        out = Path(tmp)
        try:
            scenario = fitted(load_scenario(write_case(case, out / f"{case.name}.toml"),
                                            options.profile), options)
            summary = run_sim(scenario, out / "run", navigator=options.navigator,
                              faults=list(options.faults), firmware=options.firmware,
                              board=options.board)
        except (UGVError, ValueError) as error:
            return error_row(case, options, str(error))
        lines = (out / "run" / "trace.jsonl").read_text(encoding="utf-8").splitlines()
        frames = [r for r in map(json.loads, lines) if r.get("type") == "frame"]
    return run_row(case, options, scenario, summary, frames)
