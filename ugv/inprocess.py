"""The emulated vehicle and the controller in one process, lock-step in simulated time.

On one side the emulator's sans-IO :class:`~hil_emulator.rig.Rig` (plant, sensors, the
firmware's wire behaviour, both wires at the baud rate, faults); on the other the controller
exactly as `ugv run` drives it (:class:`~pi_controller.control.controller.Controller` over a
:class:`~pi_controller.link.serial_link.Link`, so its :class:`LinkSession`, and a
:class:`~pi_controller.control.core.ControlCore`), with a :class:`RigPort` in place of the
serial port. Every frame and command is still encoded and decoded by the protocol codec; there
is no pty, no subprocess and no wall clock: the host's clock is the rig's simulated time, so a
seed gives the same run on any machine, in any worker.

Lock-step: a read on the port runs the rig until the next whole line has crossed the wire (or
the read's timeout, in simulated seconds, has passed); what the host writes goes onto the
host → firmware wire at the host's time. The wire is charged in simulated time both ways.

Faults are the emulator's (``--fault``), with one difference of the medium: ``vanish`` keeps
the host's port open and silent (no bytes either way) for the fault's duration, and when the
board is back it is reset, as a USB adapter re-plugged and reopened resets the Arduino; the
host then sees a firmware reset instead of a lost port. A baud-rate mismatch needs a real port
and cannot happen here.

The outcome is the `ugv sim` summary (:func:`ugv.outcome.summarise_run`), made from the
trace and log records kept in memory; with ``out`` the same files as `ugv sim` are written.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from hil_emulator.faults import FaultError, FaultPlan
from hil_emulator.firmware import FRAME_PERIOD_S
from hil_emulator.rig import Rig
from hil_emulator.scenario import Scenario
from hil_emulator.trace import Trace, TraceRecorder, TraceWriter
from pi_controller.config import Config
from pi_controller.control.controller import Controller
from pi_controller.control.core import ControlCore
from pi_controller.errors import UGVError
from pi_controller.estimation.estimator import Pose
from pi_controller.link.serial_link import Link
from pi_controller.link.session import message_set
from pi_controller.logs.fieldlog import FieldLog, LogContents, MemoryLog
from pi_controller.version import package_version
from ugv.outcome import summarise_run
from ugv.sim_config import controller_config

PORT_NAME = "inprocess"
"""The device name the controller's config and messages show."""

HORIZON_SLACK_S = 30.0
"""The run is stopped this long (simulated s) after the scenario's time limit, whatever the
controller does (it gives up at the limit while frames come; a silent board sends none)."""

SETTLE_FRAMES = 2
"""After the controller's last command, the rig runs on this many frame periods, so the trace
holds the frames that show the command applied."""


class InProcessError(UGVError, ValueError):
    """A fault or option the in-process run cannot honour."""


class RigPort:
    """The part of a pyserial port the :class:`Link` uses, over a rig, in simulated time.

    ``timeout`` (s) bounds a read that finds no byte; :meth:`clock` is the host's time, s.
    """

    def __init__(self, rig: Rig, horizon_s: float = math.inf,
                 on_horizon: Callable[[], None] | None = None) -> None:
        self.rig = rig
        self.timeout: float | None = 0.0
        self.horizon_s = horizon_s
        self.on_horizon = on_horizon
        self.now_s = rig.t_s
        self._arrived = bytearray()
        self._replug = False
        rig.on_presence = self._presence

    def clock(self) -> float:
        """The host's clock: the rig's simulated time, s."""
        return self.now_s

    def open(self) -> RigPort:
        """The host opens the port: the board resets (DTR), as a real Arduino does."""
        self._arrived.clear()
        self.rig.host_open(self.now_s, baud=self.rig.baud)
        return self

    @property
    def in_waiting(self) -> int:
        """Bytes that have reached the host and not been read."""
        return len(self._arrived)

    def reset_input_buffer(self) -> None:
        """Drop the bytes not read yet."""
        self._arrived.clear()

    def read(self, size: int = 1) -> bytes:
        """Up to ``size`` bytes; with none waiting, runs the rig until some arrive or the
        timeout passes."""
        if not self._arrived:
            self._wait(math.inf if self.timeout is None else self.timeout)
        data = bytes(self._arrived[:size])
        del self._arrived[:size]
        return data

    def write(self, data: bytes) -> int:
        """Put ``data`` on the host → firmware wire now (lost while the board is gone)."""
        if self.rig.present:
            self.rig.deliver(bytes(data), self.now_s)
        return len(data)

    def close(self) -> None:
        """The host closes the port."""
        self.rig.host_close(self.now_s)

    def settle(self, seconds: float) -> None:
        """Run the rig ``seconds`` past the time the last command has reached the board."""
        self._advance(max(self.now_s, self.rig.rx.idle_at_s) + seconds)

    def _wait(self, timeout_s: float) -> None:
        rig = self.rig
        deadline = min(self.now_s + timeout_s, self.horizon_s)
        while not self._arrived:
            self._advance(min(rig.next_event_s(), rig.next_line_release_s(), deadline))
            if self.now_s >= deadline:
                if self.now_s >= self.horizon_s and self.on_horizon is not None:
                    self.on_horizon()
                return

    def _advance(self, t_s: float) -> None:
        self.now_s = max(self.now_s, t_s)
        for release in self.rig.advance_to(self.now_s):
            self._arrived += release.data
        if self._replug:
            self._replug = False
            self.rig.host_open(self.now_s, baud=self.rig.baud)

    def _presence(self, present: bool) -> None:
        self._replug = present  # back: reopened (and so reset) at once


@dataclass(frozen=True)
class InProcessRun:
    """A finished in-process run: the `ugv sim` summary, the trace and the controller's log."""

    summary: dict
    trace: Trace
    log: LogContents


def controller_setup(scenario: Scenario, navigator: str, rulebase: str, log_dir: Path
                     ) -> tuple[Config, dict]:
    """The controller's config for ``scenario`` and the header its log starts with."""
    text = controller_config(scenario, PORT_NAME, navigator, rulebase, log_dir)
    config = Config.from_dict(tomllib.loads(text), "<scenario config>")
    start = scenario.start
    header = {"config": config.to_dict(), "versions": {"ugv": package_version()},
              "waypoints": [list(p) for p in scenario.waypoints],
              "start": [start.x, start.y, start.theta]}
    return config, header


def fault_plan(faults: list[str]) -> FaultPlan:
    """The emulator's fault plan of ``faults`` (``--fault`` words); InProcessError if bad."""
    try:
        return FaultPlan.parse(faults)
    except FaultError as error:
        raise InProcessError(f"--fault: {error}") from None


def run_inprocess(scenario: Scenario, *, navigator: str = "guarded", rulebase: str = "vehicle",
                  faults: list[str] | None = None, out: Path | None = None) -> InProcessRun:
    """Run ``scenario`` in this process (see the module docstring); with ``out``, write the
    trace, the controller's config and log and the summary there as `ugv sim` does."""
    plan = fault_plan(list(faults or []))
    log_dir = (out or Path(".")) / "log"
    config, header = controller_setup(scenario, navigator, rulebase, log_dir)
    writer = None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "controller.toml").write_text(
            controller_config(scenario, PORT_NAME, navigator, rulebase, log_dir))
        writer = TraceWriter(out / "trace.jsonl", header={
            "scenario": scenario.name, "seed": scenario.seed, "speed": "inprocess",
            "baud": 115200, "faults": list(faults or [])})
    trace = TraceRecorder(writer)
    rig = Rig(scenario, faults=plan, trace=trace)
    log = MemoryLog(header, FieldLog.create(log_dir, header) if out is not None else None)
    start = scenario.start
    core = ControlCore.from_config(config, list(scenario.waypoints),
                                   Pose(start.x, start.y, start.theta))
    port = RigPort(rig, horizon_s=scenario.time_limit_s + HORIZON_SLACK_S)
    link = Link(config.link, log, version=package_version(), clock=port.clock, opener=port.open,
                messages=message_set(config.rangers))
    controller = Controller(config, core, link, log, clock=port.clock)
    port.on_horizon = controller.stop
    try:
        outcome = controller.run()
        port.settle(SETTLE_FRAMES * FRAME_PERIOD_S)
        trace.write(rig.summary())
    finally:
        trace.close()
        log.close()
    summary = summarise_run(scenario, trace.trace(), log.contents())
    summary["controller_exit"] = outcome.exit_code
    return InProcessRun(summary, trace.trace(), log.contents())
