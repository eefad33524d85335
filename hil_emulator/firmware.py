"""The firmware's behaviour on the wire, exactly as protocol/SPEC.md specifies, in simulated time.

Sans-IO: the rig hands it received bytes with their arrival time and asks it for the lines it
sends; it drives the hardware through a typed port (hil_emulator/plant_port.py: echo widths,
the compass register and the encoder totals in, two pulse widths out). What it does:
hello after the boot delay and on every V; a sensor frame every 20 ms, sampled after the physics
step it belongs to; M and X applied; the 250 ms failsafe (both channels idle, FAILSAFE flag,
E,FAILSAFE events on both edges); pings; C commands (CAL, MAXRANGE, MEDIAN); bad lines counted,
RX_ERROR set in the next frame and E,RXERR at most once a second. The rangers' maximum range,
median filter and stuck-echo fault are the sketch's (hil_emulator/ranger_logic.py). Built with
the side ranger pair (``side_rangers``), it speaks the side message set (hello msgset 85D8)
and sends the pair's readings as an R immediately before every S, with the same ``t_ms``.

Three receive rules the C++ sketch keeps the same way (protocol/SPEC.md):

1. Line ends: LF, CR and CR LF each end a command line; CR then LF is one line end; an empty
   line is ignored, not counted as bad (hil_emulator/line_reader.py).
2. Garbage without a line feed: bytes dropped because a line overflowed the 80-byte buffer are
   counted as they are dropped, and RX_ERROR is raised in the next frame, so a flood with no
   line end shows (``counters.rx_discarded_bytes``).
3. Stale M: an M is acted on (and clears the failsafe, and feeds its timer) only if its seq is
   newer than the last accepted M's, (seq − last) mod 65536 in 1..32767. After a boot and after
   a host hello (V) the first M is accepted whatever its seq (the host restarts its sequence at
   0 on every open). A stale M is counted as a bad line (``stale``: RX_ERROR, E,RXERR) and
   ignored. X (stop) is always accepted.
"""

from dataclasses import dataclass

from hil_emulator.line_reader import STALE, FirmwareLineReader
from hil_emulator.plant_port import PlantPort
from hil_emulator.ranger_logic import COUNT as RANGER_COUNT
from hil_emulator.ranger_logic import RangerLogic
from hil_emulator.sensors import SIDE_RANGERS, wrap_int32
from protocol import (
    BASE,
    PROTOCOL_VERSION,
    WITH_SIDE_RANGERS,
    Command,
    Event,
    Hello,
    HostHello,
    Motor,
    Ping,
    Pong,
    SensorFrame,
    SideRanges,
    Status,
    Stop,
    codec_for,
)
from protocol.messages import PULSE_IDLE_US, SEQ_MODULO, Sender

FIRMWARE_NAME = "ugv-fw"
FIRMWARE_VERSION = "1.0.0"
FRAME_PERIOD_S = 0.020
FAILSAFE_TIMEOUT_S = 0.250
RXERR_REPORT_PERIOD_S = 1.0
NEWER_SEQ_SPAN = 32767
"""An M's seq is newer than the last accepted one when (seq − last) mod 65536 is 1..this."""
_FAILSAFE, _COMPASS_FAULT, _RANGER_FAULT, _RX_ERROR, _WATCHDOG_RESET, _CALIBRATING = (
    int(flag) for flag in (Status.FAILSAFE, Status.COMPASS_FAULT, Status.RANGER_FAULT,
                           Status.RX_ERROR, Status.WATCHDOG_RESET, Status.CALIBRATING))


@dataclass
class FirmwareCounters:
    """What the firmware counted since power-on, for the trace (``rx_discarded_bytes``: bytes
    dropped from lines that overflowed the receive buffer)."""

    frames: int = 0
    commands: int = 0
    failsafe_entries: int = 0
    boots: int = 0
    rx_discarded_bytes: int = 0


class FirmwareModel:
    """The Arduino sketch as seen from the cable, driving the hardware behind ``port``."""

    def __init__(self, port: PlantPort, boot_delay_s: float = 1.0, boot_count: int = 0,
                 side_rangers: bool = False) -> None:
        """``side_rangers``: built with the side ranger pair (the port's pings 3 and 4)."""
        self.port = port
        self.side_rangers = side_rangers
        self.messages = WITH_SIDE_RANGERS if side_rangers else BASE
        self._encode = codec_for(self.messages).encode
        self._ranger_count = RANGER_COUNT + (len(SIDE_RANGERS) if side_rangers else 0)
        self.boot_delay_s = boot_delay_s
        self.boot_count = boot_count
        self.counters = FirmwareCounters()
        self.running = False
        self.last_frame_seq: int | None = None
        self._next_frame_s = float("inf")
        self._boot_at_s = float("inf")

    # -- power and reset ---------------------------------------------------------------------

    def reset(self, t_s: float, watchdog: bool = False) -> None:
        """The board resets at ``t_s`` (port opened, power, watchdog): idle now, hello later."""
        self.port.set_pulses(PULSE_IDLE_US, PULSE_IDLE_US)
        self.running = False
        self.boot_count = (self.boot_count + 1) % 65536
        self.counters.boots += 1
        self._boot_at_s = t_s + self.boot_delay_s
        self._next_frame_s = float("inf")
        self._seq = 0
        self._epoch_s = t_s
        self._reader = FirmwareLineReader(accept=self.messages.types_sent_by(Sender.HOST))
        self._discarded_reported = 0
        self._last_motor_seq: int | None = None  # None: the next M is accepted whatever its seq
        self.last_command_s = t_s
        self._failsafe = True
        self._watchdog = watchdog
        self._calibrating = False
        self._rx_bad_reported = 0
        self._rx_bad_in_frame = 0
        self._next_rxerr_s = t_s
        self._enc_at_boot = self.port.encoder_totals()  # the totals start at 0
        self.port.take_echoes()  # pings before the reset belong to the previous run
        self.rangers = RangerLogic(self._ranger_count)  # maximum range 4 m, filter off

    def power_off(self) -> None:
        """USB unplugged: the board stops, the Sabertooth sees no pulses and idles."""
        self.port.set_pulses(PULSE_IDLE_US, PULSE_IDLE_US)
        self.running = False
        self._boot_at_s = float("inf")
        self._next_frame_s = float("inf")

    @property
    def failsafe(self) -> bool:
        """True while both channels are held idle for lack of commands."""
        return self.running and self._failsafe

    @property
    def rx_counters(self) -> dict[str, int]:
        """The firmware's receive counters by reason (empty before the first boot)."""
        return dict(self._reader.counters) if hasattr(self, "_reader") else {}

    # -- scheduling ----------------------------------------------------------------------------

    def next_event_s(self) -> float:
        """Simulated time of the next thing the firmware does by itself."""
        if not self.running:
            return self._boot_at_s
        deadline = self.last_command_s + FAILSAFE_TIMEOUT_S
        return min(self._next_frame_s, deadline) if not self._failsafe else self._next_frame_s

    def run_until(self, t_s: float) -> list[bytes]:
        """Do what is due at ``t_s`` (boot, failsafe, frame); return the lines sent, in order."""
        out: list[bytes] = []
        if not self.running and t_s >= self._boot_at_s:
            self.running = True
            self._next_frame_s = t_s
            out.append(self._hello())
            if self._watchdog:
                out.append(self._event("WDT", 1))
        if not self.running:
            return out
        if not self._failsafe and t_s >= self.last_command_s + FAILSAFE_TIMEOUT_S:
            self._failsafe = True
            self.counters.failsafe_entries += 1
            self.port.set_pulses(PULSE_IDLE_US, PULSE_IDLE_US)
            out.append(self._event("FAILSAFE", 1))
        if t_s >= self._next_frame_s:
            out += self._frame(t_s)
            self._next_frame_s += FRAME_PERIOD_S
            out += self._report_rx_errors(t_s)
        return out

    # -- receiving -------------------------------------------------------------------------------

    def receive(self, data: bytes, t_s: float) -> list[bytes]:
        """Bytes from the host that arrived by ``t_s``; return the lines sent in answer."""
        if not self.running:
            return []
        self._take_echoes()  # a command acts on the pings booked before it
        out: list[bytes] = []
        bad_before, discarded_before = self._reader.bad_lines, self._reader.discarded_bytes
        for received in self._reader.feed(data):
            if received.message is not None:
                out += self._handle(received.message, t_s)
        self._rx_bad_in_frame += self._reader.bad_lines - bad_before
        self.counters.rx_discarded_bytes += self._reader.discarded_bytes - discarded_before
        return out

    def _stale(self, msg: Motor) -> bool:
        """True (and the M counted bad) unless ``msg`` is newer than the last accepted M."""
        last = self._last_motor_seq
        if last is not None and not 1 <= (msg.seq - last) % SEQ_MODULO <= NEWER_SEQ_SPAN:
            self._reader.reject_decoded(STALE)
            return True
        self._last_motor_seq = msg.seq
        return False

    def _handle(self, msg, t_s: float) -> list[bytes]:
        if isinstance(msg, Motor) and self._stale(msg):
            return []
        if isinstance(msg, Motor | Stop):
            self.counters.commands += 1
            self.last_command_s = t_s
            if isinstance(msg, Motor):
                self.port.set_pulses(msg.s1_us, msg.s2_us)
            else:
                self.port.set_pulses(PULSE_IDLE_US, PULSE_IDLE_US)
            if self._failsafe:
                self._failsafe = False
                return [self._event("FAILSAFE", 0)]
            return []
        if isinstance(msg, Ping):
            return [self._send(Pong(self._seq, msg.token, self._millis(t_s)))]
        if isinstance(msg, HostHello):
            self._last_motor_seq = None  # the host restarted its sequence
            return [self._hello()]
        if isinstance(msg, Command):
            return [self._command(msg.key, msg.value)]
        return []

    def _command(self, key: str, value: int) -> bytes:
        if key == "CAL":
            if not 1 <= value <= 4:
                return self._event("BADVAL", value)
            try:
                self.port.calibrate_compass(value)
            except ValueError:
                return self._event("BADVAL", value)
            self._calibrating = value < 4
            return self._event("CAL", value)
        if key == "MAXRANGE":
            if not self.rangers.set_max_range_mm(value):
                return self._event("BADVAL", value)
            return self._event("SET", value)
        if key == "MEDIAN":
            if value not in (0, 1):
                return self._event("BADVAL", value)
            self.rangers.median = bool(value)
            return self._event("SET", value)
        return self._event("BADKEY", value)

    # -- sending ---------------------------------------------------------------------------------

    def _take_echoes(self) -> None:
        for echo in self.port.take_echoes():
            self.rangers.finish(echo)

    def _frame(self, t_s: float) -> list[bytes]:
        """The frame's lines: its R (with the side rangers), then its S."""
        self._take_echoes()
        heading = self.port.heading_register()
        enc_left, enc_right = self.port.encoder_totals()
        flags = 0  # plain int bits: an IntFlag's | builds a new member each time
        if self._failsafe:
            flags |= _FAILSAFE
        if heading is None:
            flags |= _COMPASS_FAULT
        if self.rangers.any_fault:
            flags |= _RANGER_FAULT
        if self._rx_bad_in_frame or self._reader.discarded_bytes != self._discarded_reported:
            flags |= _RX_ERROR
        self._discarded_reported = self._reader.discarded_bytes
        if self._watchdog:
            flags |= _WATCHDOG_RESET
        if self._calibrating:
            flags |= _CALIBRATING
        self._rx_bad_in_frame = 0
        self.counters.frames += 1
        t_ms = self._millis(t_s)
        out = []
        if self.side_rangers:
            side_left_mm, side_right_mm = (self.rangers.reading_mm(i)
                                           for i in range(RANGER_COUNT, self._ranger_count))
            out.append(self._send(SideRanges(self._seq, t_ms, side_left_mm, side_right_mm)))
        self.last_frame_seq = self._seq
        left_mm, front_mm, right_mm = (self.rangers.reading_mm(i) for i in range(RANGER_COUNT))
        out.append(self._send(
            SensorFrame(
                self._seq,
                t_ms,
                left_mm,
                front_mm,
                right_mm,
                heading,
                wrap_int32(enc_left - self._enc_at_boot[0]),
                wrap_int32(enc_right - self._enc_at_boot[1]),
                flags,
            )
        ))
        return out

    def _report_rx_errors(self, t_s: float) -> list[bytes]:
        total = self._reader.bad_lines
        if total == self._rx_bad_reported or t_s < self._next_rxerr_s:
            return []
        self._rx_bad_reported = total
        self._next_rxerr_s = t_s + RXERR_REPORT_PERIOD_S
        return [self._event("RXERR", total)]

    def _hello(self) -> bytes:
        return self._send(
            Hello(
                self._seq,
                FIRMWARE_NAME,
                FIRMWARE_VERSION,
                PROTOCOL_VERSION,
                self.messages.hash,
                self.boot_count,
            )
        )

    def _event(self, code: str, value: int) -> bytes:
        return self._send(Event(self._seq, code, value))

    def _send(self, msg) -> bytes:
        self._seq = (self._seq + 1) % SEQ_MODULO
        return self._encode(msg)

    def _millis(self, t_s: float) -> int:
        return round((t_s - self._epoch_s) * 1000.0) % 2**32
