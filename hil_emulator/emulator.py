"""The emulator: a Plant behind the firmware's wire behaviour, on a pseudo-terminal, in one loop.

Two clocks:

- ``realtime``: simulated time is the wall clock since start; frames every 20 ms of wall time,
  bytes paced at the baud rate on the wall clock.
- ``max`` (lock-step): the next frame is produced as soon as the command answering the previous
  one has arrived, or after the real-time frame period if none does, so a silent controller
  still meets the failsafe. Transmission times are charged in simulated time without waiting.
  Simulated time starts when the port is first opened (so a seed gives the same run however
  long the controller takes to start); after that, while nobody has the port open, the device
  has vanished or the firmware is booting, time runs at wall speed, so the controller's
  timeouts, reconnect waits and gap estimates mean what they say.

Everything the emulator does is written to the trace (JSON Lines): a header, one record per
sensor frame with the plant's ground truth, wire and device events, and a closing summary.
"""

import contextlib
import math
import threading
import time
from dataclasses import asdict

from hil_emulator.faults import FaultPlan, TimedFault
from hil_emulator.firmware import FRAME_PERIOD_S, FirmwareModel
from hil_emulator.plant import Plant
from hil_emulator.pty_port import DEFAULT_LINK, PtyPort
from hil_emulator.scenario import Scenario
from hil_emulator.trace import TraceWriter
from hil_emulator.wire import Wire
from protocol import StreamDecoder, types_sent_by
from protocol.messages import Sender

SPEEDS = ("realtime", "max")
LF = 0x0A
_TX_CHUNK_S = 0.001          # realtime: write paced bytes at least this many seconds apart
_IDLE_WAIT_S = 0.005         # longest sleep of the loop, seconds
_ANSWER_TYPES = frozenset({"M", "X"})


class Emulator:
    """Run ``scenario`` behind a pty at ``link``. Use as a context manager or call run()."""

    def __init__(self, scenario: Scenario, *, speed: str = "realtime", link: str = DEFAULT_LINK,
                 faults: FaultPlan | None = None, trace_path: str | None = None,
                 baud: int = 115200, boot_delay_s: float = 1.0,
                 until_s: float = math.inf, answer_wait_s: float = FRAME_PERIOD_S) -> None:
        """``answer_wait_s``: at max speed, the longest wall time to wait for the command
        answering a frame before moving on (default the frame period, so a silent controller
        still meets the failsafe at real-time pace; longer makes a slow controller's run
        deterministic too)."""
        if speed not in SPEEDS:
            raise ValueError(f"speed {speed!r} is not one of {', '.join(SPEEDS)}")
        self.scenario = scenario
        self.speed = speed
        self.baud = baud
        self.until_s = until_s
        self.answer_wait_s = answer_wait_s
        self.faults = faults or FaultPlan()
        seed = scenario.seed
        self.plant = Plant(scenario)
        self.firmware = FirmwareModel(self.plant, boot_delay_s=boot_delay_s)
        self.tx = Wire(baud, self.faults.tx, seed=seed * 2 + 1)
        self.rx = Wire(baud, self.faults.rx, seed=seed * 2 + 2)
        self.port = PtyPort(link)
        self.trace = TraceWriter(trace_path, header=self._header()) if trace_path else None
        self.sim_s = 0.0
        self.connected = False
        self.baud_mismatch = False
        self.events: list[dict] = []
        self._answers = StreamDecoder(accept=types_sent_by(Sender.HOST))
        self._pending_faults = sorted(self.faults.timed, key=lambda f: f.t0_s)
        self._ending_faults: list[TimedFault] = []
        self._active: set[TimedFault] = set()
        self._host_now_s = 0.0
        self._awaiting_answer = False
        self._silent_deadline: float | None = None  # wall deadline of the last unanswered frame
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    @property
    def path(self) -> str:
        """The device path to open (the symlink)."""
        return str(self.port.link)

    # -- lifecycle ---------------------------------------------------------------------------------

    def __enter__(self) -> "Emulator":
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def start(self) -> None:
        """Run the loop in a background thread."""
        self._thread = threading.Thread(target=self.run, name="emulator", daemon=True)
        self._thread.start()

    def stop(self) -> dict:
        """End the run (from another thread or a signal handler); return the summary."""
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join()
        return self.summary()

    def run(self) -> dict:
        """The emulator loop, until stop() or ``until_s`` of simulated time; returns the summary."""
        wall0 = time.monotonic()
        last_wall = wall0
        try:
            while not self._stop.is_set() and self.sim_s < self.until_s:
                self._check_connection()
                self._read_host()
                self._process_until(self.sim_s)
                self._write_host()
                now = time.monotonic()
                if self.speed == "realtime":
                    self.port.wait_readable(self._wall_wait(now - wall0))
                    self.sim_s = max(self.sim_s, time.monotonic() - wall0)
                elif not (self.connected and self.port.present and self.firmware.running):
                    self.port.wait_readable(min(_IDLE_WAIT_S, self._next_event_s() - self.sim_s))
                    now2 = time.monotonic()
                    if self.firmware.counters.boots:  # before the first open, time stands still
                        self.sim_s = min(self._next_event_s(), self.sim_s + (now2 - last_wall))
                    last_wall = now2
                    continue
                else:
                    self._lock_step()
                last_wall = time.monotonic()
        finally:
            self._finish()
        return self.summary()

    # -- the loop's parts ------------------------------------------------------------------------

    def _lock_step(self) -> None:
        """max speed: wait (wall clock) for the answer to the last frame, then jump ahead."""
        # Unanswered frames keep the real-time period on a fixed wall schedule (each deadline
        # one period after the previous one), so the loop's own time does not stretch it.
        if self._awaiting_answer:
            now = time.monotonic()
            deadline = (self._silent_deadline if self._silent_deadline is not None
                        else now) + self.answer_wait_s
            while self._awaiting_answer and not self._stop.is_set():
                remaining = deadline - time.monotonic()
                if remaining <= 0 or not self.port.wait_readable(remaining):
                    break
                self._read_host()
            self._silent_deadline = deadline if self._awaiting_answer else None
        self._awaiting_answer = False
        self.sim_s = max(self.sim_s, min(self._next_event_s(), self.until_s))

    def _wall_wait(self, sim_now: float) -> float:
        """realtime: seconds to sleep before the next thing is due."""
        wake = self._next_event_s()
        tx_next = self.tx.next_arrival()
        if tx_next is not None:
            wake = min(wake, max(tx_next, sim_now + _TX_CHUNK_S))
        return min(_IDLE_WAIT_S, max(0.0, wake - sim_now))

    def _next_event_s(self) -> float:
        candidates = [self.firmware.next_event_s()]
        lf = self.rx.time_of_next(LF)
        if lf is not None:
            candidates.append(lf)
        if self._pending_faults:
            candidates.append(self._pending_faults[0].t0_s)
        if self._ending_faults:
            candidates.append(min(f.t1_s for f in self._ending_faults))
        return min(candidates)

    def _check_connection(self) -> None:
        connected = self.port.host_connected()
        if connected and not self.connected:
            self._event("host_open", baud=self.port.host_baud())
            self.firmware.reset(self.sim_s)      # the Arduino resets when its port is opened
            self._silent_deadline = None
            self.tx.clear()
            self.rx.clear()
        elif self.connected and not connected:
            self._event("host_close")
        self.connected = connected

    def _read_host(self) -> None:
        data = self.port.read()
        if not data:
            return
        if self._check_baud():
            return  # at the wrong baud rate nothing the host sends is understood
        send_s = max(self.sim_s, self._host_now_s)
        self.rx.send(data, send_s)
        if any(r.message is not None and r.line[1:2].decode() in _ANSWER_TYPES
               for r in self._answers.feed(data)):
            self._awaiting_answer = False

    def _check_baud(self) -> bool:
        """True while the host's end is set to another baud rate than ours (event on change).

        Asked whenever bytes cross, in both directions: a host that only listens must get
        garbage too, and the host sets its rate just after it opens the port.
        """
        host_baud = self.port.host_baud()
        mismatch = host_baud != self.baud
        if mismatch and not self.baud_mismatch:
            self._event("baud_mismatch", host_baud=host_baud, baud=self.baud)
        self.baud_mismatch = mismatch
        return mismatch

    def _write_host(self) -> None:
        until = math.inf if self.speed == "max" else self.sim_s
        data = self.tx.take(until)
        if not data or not self.connected:
            return  # with the port closed the USB host discards what the board sends
        if self._check_baud():
            data = bytes(b ^ 0xA5 for b in data)  # what a wrong baud rate makes of the bytes
        self.port.write(data)

    def _process_until(self, t_s: float) -> None:
        """Everything due up to simulated time ``t_s``, in time order."""
        while True:
            t_fw = self.firmware.next_event_s()
            t_rx = self.rx.time_of_next(LF)
            t_fault = self._next_fault_s()
            t_next = min(t_fw, t_rx if t_rx is not None else math.inf, t_fault)
            if t_next > t_s:
                break
            self._advance_plant(t_next)
            if t_fault == t_next:
                self._apply_faults(t_next)
            elif t_rx == t_next:
                self._transmit(self.firmware.receive(self.rx.take(t_rx), t_rx), t_rx)
            else:
                frames_before = self.firmware.counters.frames
                self._transmit(self.firmware.run_until(t_fw), t_fw)
                if self.firmware.counters.frames != frames_before:
                    self._record_frame(t_fw)
        self._advance_plant(t_s)

    def _advance_plant(self, t_s: float) -> None:
        if t_s > self.plant.t_s:
            self.plant.advance(t_s - self.plant.t_s)

    def _transmit(self, lines: list[bytes], t_s: float) -> None:
        answerable = False  # a frame went out that the host can read, so it will answer
        for line in lines:
            intact = self.tx.send(line, t_s)
            answerable = answerable or (intact and line[1:2] == b"S")
        if lines and self.speed == "max":
            self._host_now_s = max(self._host_now_s, self.tx.idle_at_s)
            if answerable and self.connected:
                self._awaiting_answer = True

    # -- faults ------------------------------------------------------------------------------------

    def _next_fault_s(self) -> float:
        starts = self._pending_faults[0].t0_s if self._pending_faults else math.inf
        ends = min((f.t1_s for f in self._ending_faults), default=math.inf)
        return min(starts, ends)

    def _apply_faults(self, t_s: float) -> None:
        while self._pending_faults and self._pending_faults[0].t0_s <= t_s:
            fault = self._pending_faults.pop(0)
            self._start_fault(fault, t_s)
        for fault in [f for f in self._ending_faults if f.t1_s <= t_s]:
            self._ending_faults.remove(fault)
            self._end_fault(fault)

    def _start_fault(self, fault: TimedFault, t_s: float) -> None:
        self._event("fault_start", fault=fault.name, arg=fault.arg)
        if fault.name == "reset":
            self.firmware.reset(t_s, watchdog=True)
            return
        if fault.name == "vanish":
            self.port.vanish()
            self.firmware.power_off()
            self.tx.clear()
            self.rx.clear()
            self.connected = False
        else:
            self._set_sensor_fault(fault, True)
        if fault.t1_s < math.inf:
            self._ending_faults.append(fault)

    def _end_fault(self, fault: TimedFault) -> None:
        self._event("fault_end", fault=fault.name, arg=fault.arg)
        if fault.name == "vanish":
            self.port.appear()
        else:
            self._set_sensor_fault(fault, False)

    def _set_sensor_fault(self, fault: TimedFault, on: bool) -> None:
        faults = self.plant.faults
        if fault.name == "ranger-stuck":
            faults.ranger_stuck[fault.arg] = on
        elif fault.name == "ranger-noecho":
            faults.ranger_no_echo[fault.arg] = on
        elif fault.name == "echo-stuck-high":
            faults.echo_stuck_high[fault.arg] = on
        elif fault.name == "encoder-stuck":
            faults.encoder_stuck[fault.arg] = on
        elif fault.name == "compass":
            faults.compass_fault = on

    # -- trace -------------------------------------------------------------------------------------

    def _header(self) -> dict:
        return {"scenario": self.scenario.name, "seed": self.scenario.seed, "speed": self.speed,
                "baud": self.baud, "faults": _plan_dict(self.faults)}

    def _record_frame(self, t_s: float) -> None:
        if self.trace:
            self.trace.write({"type": "frame", "t": t_s, "seq": self.firmware.last_frame_seq,
                              "boot": self.firmware.boot_count,
                              "failsafe": self.firmware.failsafe,
                              "last_command_t": self.firmware.last_command_s,
                              "truth": self.plant.truth()})

    def _event(self, name: str, **fields: object) -> None:
        record = {"type": "event", "t": self.sim_s, "event": name, **fields}
        self.events.append(record)
        if self.trace:
            self.trace.write(record)

    def summary(self) -> dict:
        """Outcome and counters of the run so far, from the ground truth."""
        plant = self.plant
        return {
            "type": "summary", "scenario": self.scenario.name, "t": self.sim_s,
            "collided": plant.collided, "min_clearance_m": plant.min_clearance_m,
            "goal_reached": plant.goal_reached,
            "firmware": asdict(self.firmware.counters),
            "firmware_rx": self.firmware.rx_counters,
            "wire_tx": asdict(self.tx.counters), "wire_rx": asdict(self.rx.counters),
        }

    def _finish(self) -> None:
        if self.trace:
            self.trace.write(self.summary())
            self.trace.close()
            self.trace = None
        with contextlib.suppress(OSError):
            self.port.close()


def _plan_dict(plan: FaultPlan) -> dict:
    return {"tx": asdict(plan.tx), "rx": asdict(plan.rx),
            "timed": [[f.name, f.arg, f.t0_s, None if math.isinf(f.t1_s) else f.t1_s]
                      for f in plan.timed]}
