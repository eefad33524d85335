"""The frame-driven control loop over a serial port: every sensor frame is answered by one
motor command.

A thin shell around :class:`~pi_controller.link.session.LinkSession` (through the serial
:class:`~pi_controller.link.serial_link.Link`: handshake, stale link, firmware resets) and the
pure :class:`~pi_controller.control.core.ControlCore`: it reads the port, hands the core each
frame and what the session judged of resets and coasting, writes the field log (a record per
cycle with compute time and frame→command latency, raw lines, events) and reopens a vanished
device with exponential backoff.

The :class:`~pi_controller.control.supervisor.Supervisor` (from the config unless given) gets
READY=1 after the first handshake and a watchdog keep-alive every cycle; while its e-stop is
latched every frame is answered by Stop (``X``) instead of a motor command.
"""

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

from pi_controller.config import Config
from pi_controller.control.core import ControlCore, Cycle, with_heading
from pi_controller.control.policy import Mode
from pi_controller.control.supervisor import Supervisor
from pi_controller.errors import PortError
from pi_controller.link.serial_link import Link
from pi_controller.link.session import (
    FirmwareReset,
    HandshakeError,
    Item,
    LinkFresh,
    LinkStale,
    Received,
)
from pi_controller.logs.fieldlog import FieldLog
from protocol import Event, SensorFrame, SideRanges, Stop

EXIT_REACHED, EXIT_ERROR, EXIT_GAVE_UP, EXIT_STOPPED = 0, 1, 2, 3


@dataclass
class RunOutcome:
    """How the run ended."""

    status: str               # a final Mode's value ("goal", "gave_up"), or "stopped"
    cycles: int
    reconnects: int
    last: Cycle | None

    @property
    def exit_code(self) -> int:
        """0 reached, 2 gave up, 3 stopped from outside."""
        return {Mode.GOAL: EXIT_REACHED, Mode.GAVE_UP: EXIT_GAVE_UP}.get(self.status,
                                                                        EXIT_STOPPED)


def backoff_delays(first_s: float, max_s: float) -> Iterator[float]:
    """The waits before successive reopening attempts, s: ``first_s``, doubled after each
    failure, never more than ``max_s``."""
    delay_s = first_s
    while True:
        yield delay_s
        delay_s = min(max_s, delay_s * 2)


class Controller:
    """Runs a ControlCore over a Link until the goal, the time limit, or stop()."""

    def __init__(self, config: Config, core: ControlCore, link: Link, log: FieldLog,
                 progress: Callable[[Cycle], None] | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 supervisor: Supervisor | None = None,
                 heading_source: Callable[[], int | None] | None = None) -> None:
        """``heading_source``: reads the Pi's own compass (tenths of a degree, None on a
        fault) for each frame, when ``estimator.compass = "pi-i2c"``; the cycle record then
        carries that heading, which is how `ugv log replay` gets it back."""
        self.config = config
        self.core = core
        self.link = link
        self.log = log
        self.progress = progress
        self.clock = clock
        self.stopping = False
        self.cycles = 0
        self.reconnects = 0
        self.last: Cycle | None = None
        self.supervisor = supervisor or Supervisor.from_config(config, log, clock=clock)
        self.heading_source = heading_source
        self._delay_s = config.link.reconnect_backoff_s

    def stop(self) -> None:
        """Ask the loop to end after the current cycle (signal handlers call this)."""
        self.stopping = True

    def run(self) -> RunOutcome:
        """Connect, then drive until done. Raises HandshakeError when the first connect fails."""
        try:
            return self._drive()
        except BaseException:
            self.supervisor.finished("fault")
            raise
        finally:
            self.supervisor.close()

    def _drive(self) -> RunOutcome:
        pending = self._connect()
        while not self.stopping:
            self.supervisor.tick()
            try:
                items = pending or self.link.receive(self.config.link.stale_limit_s / 5)
                pending = []
                for item in items:
                    cycle = self._take(item)
                    if cycle is not None and cycle.decision.finished:
                        return self._finish(cycle)
                for item in self.link.tick():
                    self._take(item)
            except PortError as error:
                self.log.event("link_lost", error=str(error))
                self.supervisor.link_down(str(error))
                pending = self._reconnect()
        return self._outcome("stopped")

    def _take(self, item: Item) -> Cycle | None:
        """Act on one event of the link session; the cycle when it was a sensor frame."""
        if isinstance(item, Received):
            if isinstance(item.message, SensorFrame):
                return self._cycle(item.message, item.side)
            if isinstance(item.message, Event):
                self.log.event("firmware_event", code=item.message.code,
                               value=item.message.value)
        elif isinstance(item, FirmwareReset):  # its totals restarted: carry the estimate on
            self.core.relink(True, item.coast_s)
            self.log.event("firmware_reset", boot=item.hello.boot, coast_s=item.coast_s)
        elif isinstance(item, LinkStale):
            self.log.event("link_stale", after_s=item.after_s)
            self.supervisor.link_down("no sensor frames")
        elif isinstance(item, LinkFresh):
            self.log.event("link_fresh")
            self.supervisor.link_up()
        return None

    def _cycle(self, frame: SensorFrame, side: SideRanges | None) -> Cycle:
        started = time.perf_counter()
        received = self.clock()
        if self.heading_source is not None:
            frame = with_heading(frame, self.heading_source())
        cycle = self.core.on_frame(frame, side)
        self.link.send(Stop(0) if self.supervisor.hold_stop() else cycle.command(0))
        compute_us = (time.perf_counter() - started) * 1e6
        record = cycle.record()
        record["compute_us"] = compute_us
        record["latency_us"] = (self.clock() - received) * 1e6
        self.log.cycle(record)
        self.cycles += 1
        self.last = cycle
        if self.progress is not None:
            self.progress(cycle)
        return cycle

    def _finish(self, cycle: Cycle) -> RunOutcome:
        self.link.send(Stop(0))
        mode = cycle.decision.mode.value
        self.log.event(mode, t=cycle.t_s, pose=[cycle.pose.x_m, cycle.pose.y_m])
        return self._outcome(mode)

    def _connect(self) -> list[Item]:
        """Open and handshake; the items that arrived after the hello."""
        self.link.open()
        connected, rest = self.link.handshake()
        self.core.relink(connected.reset, connected.coast_s)
        self.supervisor.connected(connected.hello)
        hello = connected.hello
        self.log.event("handshake", firmware=hello.firmware, version=hello.version,
                       protocol=hello.protocol, boot=hello.boot, first=connected.first)
        if not connected.first:
            self.reconnects += 1
            self.log.event("reconnect", attempt_delay_s=self._delay_s, coast_s=connected.coast_s)
        return rest

    def _reconnect(self) -> list[Item]:
        """Reopen the link with exponential backoff until it answers, or stop() is called."""
        cfg = self.config.link
        delays = backoff_delays(cfg.reconnect_backoff_s, cfg.reconnect_backoff_max_s)
        self._delay_s = next(delays)
        while not self.stopping:
            self.supervisor.tick()
            time.sleep(self._delay_s)
            try:
                return self._connect()
            except (PortError, HandshakeError) as error:
                self.link.close()
                self._delay_s = next(delays)
                self.log.event("reconnect_failed", error=str(error), next_s=self._delay_s)
        return []

    def _outcome(self, status: str) -> RunOutcome:
        session = self.link.session
        reader = session.reader
        side = {} if session.pairing is None else {"side": session.pairing.counters()}
        self.log.event("link_counters", bad_lines=reader.bad_lines,
                       counters=dict(reader.counters), **side)
        self.supervisor.finished(status)
        return RunOutcome(status, self.cycles, self.reconnects, self.last)
