"""The emulated vehicle without any I/O: plant + firmware model + both wires + fault plan.

Sans-IO, in simulated time (seconds since the rig was made):

- ``deliver(data, t_s)``: bytes the host sent at ``t_s`` go onto the host → firmware wire;
- ``advance_to(t_s)``: everything due up to ``t_s`` happens in time order (physics and ranger
  pings up to the last of these events, line ends reaching the firmware, its boot, frames and
  failsafe, faults; before each of the firmware's own events it reads what has arrived, whole
  lines or not); returns the
  bytes that have reached the host by then, each chunk with its arrival time. ``release_all()``
  also takes what is still on the wire (lock-step charges the wire in simulated time);
- ``next_event_s()``: when the next of those things is due; ``next_release_s()``: when the next
  byte on the firmware → host wire arrives, ``next_line_release_s()`` the next whole line.

The host's side of the cable: ``host_open`` resets the board (DTR, as the Arduino does when its
port is opened), ``host_close``; while the port is closed the board's bytes are discarded. A
``vanish`` fault powers the board off and makes ``present`` False until it ends (a pty shell
follows it through ``on_presence``). Frames (with the plant's ground truth) and events go to
the trace given, if any.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Protocol

from hil_emulator.faults import FaultPlan, TimedFault
from hil_emulator.firmware import FirmwareModel
from hil_emulator.plant import Plant
from hil_emulator.scenario import Scenario
from hil_emulator.trace import Normalised, TraceRecorder, TraceWriter, rounded
from hil_emulator.wire import Release, Wire

LINE_ENDS = b"\r\n"
"""The bytes that end a command line at the firmware (hil_emulator/line_reader.py)."""


class FaultEffect(Protocol):
    """What a timed fault does to the rig when it starts and when it ends."""

    def begin(self, rig: Rig, t_s: float) -> None: ...

    def end(self, rig: Rig, t_s: float) -> None: ...


@dataclass(frozen=True, slots=True)
class SensorSwitch:
    """A sensor fault: one of the plant's SensorFaults switches (dotted name) on, then off."""

    switch: str

    def begin(self, rig: Rig, t_s: float) -> None:
        rig.plant.faults.set(self.switch, True)

    def end(self, rig: Rig, t_s: float) -> None:
        rig.plant.faults.set(self.switch, False)


@dataclass(frozen=True, slots=True)
class WatchdogReset:
    """The firmware resets (watchdog) and boots again; an instant, nothing ends."""

    def begin(self, rig: Rig, t_s: float) -> None:
        rig.firmware.reset(t_s, watchdog=True)

    def end(self, rig: Rig, t_s: float) -> None:
        """Nothing to undo."""


@dataclass(frozen=True, slots=True)
class Vanish:
    """The cable is pulled: board off, wires empty, the device gone until the fault ends."""

    def begin(self, rig: Rig, t_s: float) -> None:
        rig.firmware.power_off()
        rig.tx.clear()
        rig.rx.clear()
        rig.connected = False
        rig.set_present(False)

    def end(self, rig: Rig, t_s: float) -> None:
        rig.set_present(True)


_EFFECTS = {
    "ranger-stuck": lambda arg: SensorSwitch(f"ranger_stuck.{arg}"),
    "ranger-noecho": lambda arg: SensorSwitch(f"ranger_no_echo.{arg}"),
    "echo-stuck-high": lambda arg: SensorSwitch(f"echo_stuck_high.{arg}"),
    "encoder-stuck": lambda arg: SensorSwitch(f"encoder_stuck.{arg}"),
    "compass": lambda arg: SensorSwitch("compass_fault"),
    "vanish": lambda arg: Vanish(),
    "reset": lambda arg: WatchdogReset(),
}


def effect_of(fault: TimedFault) -> FaultEffect:
    """The effect of a parsed fault (the one place its name is read)."""
    return _EFFECTS[fault.name](fault.arg)


@dataclass(frozen=True, slots=True)
class ScheduledFault:
    t_s: float
    starts: bool
    fault: TimedFault
    effect: FaultEffect


def fault_schedule(plan: FaultPlan) -> list[ScheduledFault]:
    """Starts and ends in time order (at equal times starts first, then in plan order)."""
    entries = []
    for index, fault in enumerate(plan.timed):
        effect = effect_of(fault)
        entries.append((fault.t0_s, 0, index, ScheduledFault(fault.t0_s, True, fault, effect)))
        if fault.t1_s < math.inf and not isinstance(effect, WatchdogReset):
            entries.append((fault.t1_s, 1, index, ScheduledFault(fault.t1_s, False, fault, effect)))
    return [entry for *_, entry in sorted(entries, key=lambda e: e[:3])]


class Rig:
    """One emulated vehicle: see the module docstring."""

    def __init__(self, scenario: Scenario, *, faults: FaultPlan | None = None,
                 baud: int = 115200, boot_delay_s: float = 1.0,
                 trace: TraceWriter | TraceRecorder | None = None) -> None:
        self.scenario = scenario
        self.faults = faults or FaultPlan()
        self.baud = baud
        self.plant = Plant(scenario)
        self.faults.check_fitted(self.plant.rangers.names)
        self.firmware = FirmwareModel(self.plant, boot_delay_s=boot_delay_s,
                                      side_rangers=scenario.sensors.ranger.side)
        self.tx = Wire(baud, self.faults.tx, seed=scenario.seed * 2 + 1)
        """Firmware → host."""
        self.rx = Wire(baud, self.faults.rx, seed=scenario.seed * 2 + 2)
        """Host → firmware."""
        self.trace = trace
        self.t_s = 0.0
        """Simulated time everything has been run up to, seconds."""
        self.connected = False
        """The host has the port open."""
        self.present = True
        """The device exists (False while a vanish fault holds)."""
        self.on_presence: Callable[[bool], None] | None = None
        """Called with the new ``present`` when the device vanishes or comes back."""
        self.events: list[dict] = []
        self.answerable_frames = 0
        """Frames that crossed intact to an open port (each one a lock-step host answers)."""
        self._faults = fault_schedule(self.faults)

    # -- the host's side -------------------------------------------------------------------------

    def host_open(self, t_s: float, **fields: object) -> None:
        """The host opened the port at ``t_s``: the board resets, the wires start empty."""
        self._process_until(t_s)
        self.record_event("host_open", t_s, **fields)
        self.firmware.reset(t_s)
        self.tx.clear()
        self.rx.clear()
        self.connected = True

    def host_close(self, t_s: float) -> None:
        """The host closed the port at ``t_s``."""
        self._process_until(t_s)
        self.record_event("host_close", t_s)
        self.connected = False

    def set_present(self, present: bool) -> None:
        """The device vanishes (False) or is back (True)."""
        self.present = present
        if self.on_presence is not None:
            self.on_presence(present)

    def deliver(self, data: bytes, t_s: float) -> None:
        """Bytes the host sent at ``t_s`` (not before what was already run)."""
        if data:
            self.rx.send(data, max(t_s, self.t_s))

    # -- time ------------------------------------------------------------------------------------

    def advance_to(self, t_s: float) -> list[Release]:
        """Run everything due up to ``t_s``; the bytes that reached the host by then."""
        self._process_until(t_s)
        return self._to_host(self.tx.take_releases(t_s))

    def release_all(self) -> list[Release]:
        """Every byte on the firmware → host wire, arrived or not, with its arrival time."""
        return self._to_host(self.tx.take_releases(math.inf))

    def next_event_s(self) -> float:
        """Simulated time of the next thing the rig does by itself (inf: nothing pending)."""
        lf = self.rx.time_of_next(LINE_ENDS)
        fault = self._faults[0].t_s if self._faults else math.inf
        return min(self.firmware.next_event_s(), math.inf if lf is None else lf, fault)

    def next_release_s(self) -> float:
        """Simulated time the next byte reaches the host (inf: the wire is idle)."""
        arrival = self.tx.next_arrival()
        return math.inf if arrival is None else arrival

    def next_line_release_s(self) -> float:
        """Simulated time the next whole line has reached the host, or with no line end on
        the wire the last byte sent (inf: the wire is idle)."""
        if self.tx.next_arrival() is None:
            return math.inf
        lf = self.tx.time_of_next(b"\n")
        return self.tx.idle_at_s if lf is None else lf

    # -- trace -----------------------------------------------------------------------------------

    def record_event(self, name: str, t_s: float, **fields: object) -> None:
        """An event of the run, in the events list and the trace."""
        record = {"type": "event", "t": t_s, "event": name, **fields}
        self.events.append(record)
        if self.trace:
            self.trace.write(record)

    def summary(self) -> dict:
        """Outcome and counters of the run so far, from the ground truth."""
        plant = self.plant
        return {
            "type": "summary", "scenario": self.scenario.name, "t": self.t_s,
            "collided": plant.collided, "min_clearance_m": plant.min_clearance_m,
            "goal_reached": plant.goal_reached,
            "firmware": asdict(self.firmware.counters),
            "firmware_rx": self.firmware.rx_counters,
            "wire_tx": asdict(self.tx.counters), "wire_rx": asdict(self.rx.counters),
        }

    # -- internals -------------------------------------------------------------------------------

    def _to_host(self, releases: list[Release]) -> list[Release]:
        return releases if self.connected else []  # a closed port's host discards them

    def _process_until(self, t_s: float) -> None:
        """Everything due up to simulated time ``t_s``, in time order."""
        firmware, rx = self.firmware, self.rx
        while True:
            t_fw = firmware.next_event_s()
            t_rx = rx.time_of_next(LINE_ENDS)
            t_fault = self._faults[0].t_s if self._faults else math.inf
            t_next = min(t_fw, math.inf if t_rx is None else t_rx, t_fault)
            if t_next > t_s:
                break
            self._advance_plant(t_next)
            if t_fault == t_next:
                self._apply_fault(self._faults.pop(0))
            elif t_rx == t_next:
                self._transmit(firmware.receive(rx.take(t_rx), t_rx), t_rx)
            else:
                arrived = rx.take(t_fw)  # the sketch reads its UART on every pass
                if arrived:
                    self._transmit(firmware.receive(arrived, t_fw), t_fw)
                frames_before = firmware.counters.frames
                self._transmit(firmware.run_until(t_fw), t_fw)
                if firmware.counters.frames != frames_before:
                    self._record_frame(t_fw)
        # The plant is only brought to the times something happens: stepping it to every
        # instant the rig is asked about (the wall clock's, in realtime) would split its
        # integration steps at random and make the physics depend on the pacing.
        self.t_s = max(self.t_s, t_s)

    def _advance_plant(self, t_s: float) -> None:
        if t_s > self.plant.t_s:
            self.plant.advance(t_s - self.plant.t_s)

    def _apply_fault(self, entry: ScheduledFault) -> None:
        fault = entry.fault
        if entry.starts:
            self.record_event("fault_start", entry.t_s, fault=fault.name, arg=fault.arg)
            entry.effect.begin(self, entry.t_s)
        else:  # recorded once it is over (a device is back before its event says so)
            entry.effect.end(self, entry.t_s)
            self.record_event("fault_end", entry.t_s, fault=fault.name, arg=fault.arg)

    def _transmit(self, lines: list[bytes], t_s: float) -> None:
        for line in lines:
            intact = self.tx.send(line, t_s)
            if intact and self.connected and line[1:2] == b"S":
                self.answerable_frames += 1

    def _record_frame(self, t_s: float) -> None:
        if self.trace:
            fw = self.firmware
            self.trace.write({"type": "frame", "t": t_s, "seq": fw.last_frame_seq,
                              "boot": fw.boot_count, "failsafe": fw.failsafe,
                              "last_command_t": fw.last_command_s,
                              "truth": Normalised(self.plant.truth(rounded))})
