"""The message set: one frozen dataclass per message and the table that defines the wire.

Firmware → host: Hello (H), SensorFrame (S), Pong (P), Event (E).
Host → firmware: HostHello (V), Motor (M), Stop (X), Ping (I), Command (C).
Every message starts with its sequence number ``seq`` (0..65535, per sender, wraps to 0).
SPEC.md describes each field for people; this table is what the code uses.

Two message sets (:class:`MessageSet`): :data:`BASE`, the three-ranger vehicle's, and
:data:`WITH_SIDE_RANGERS`, the base table with SideRanges (R) appended at its end, spoken by a
firmware built with the optional side ranger pair. Each has its own signature and hash; the
module-level names (``MESSAGE_SET``, ``MESSAGE_SET_HASH``, ``types_sent_by``, …) are the base
set's.
"""

from dataclasses import dataclass
from enum import IntFlag, StrEnum

from protocol.crc import crc16
from protocol.fields import FieldSpec, hexadecimal, optional, signed, unsigned, word

PROTOCOL_VERSION = 1
"""Bumped whenever the message set changes in a way old peers would misread."""

SEQ_MODULO = 65536
INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1
UINT32_MAX = 2**32 - 1
RANGE_MIN_MM, RANGE_MAX_MM = 20, 4000
HEADING_MAX_DECIDEG = 3599
PULSE_MIN_US, PULSE_IDLE_US, PULSE_MAX_US = 1000, 1500, 2000


class Sender(StrEnum):
    """Which end of the cable sends a message."""

    FIRMWARE = "firmware"
    HOST = "host"


class Status(IntFlag):
    """Status and fault flags of a sensor frame (two hex digits on the wire)."""

    FAILSAFE = 0x01         # no valid motor command within the timeout: both channels idle
    COMPASS_FAULT = 0x02    # the last compass read failed (heading is "-")
    RANGER_FAULT = 0x04     # a ranger's echo line is stuck high (its distance is "-")
    RX_ERROR = 0x08         # at least one bad line was received since the previous frame
    WATCHDOG_RESET = 0x10   # the board last reset through its watchdog (until the next power-on)
    CALIBRATING = 0x20      # compass calibration in progress
    LOOP_OVERRUN = 0x40     # the main loop exceeded its bound since the previous frame
    ENCODER_ERROR = 0x80    # an encoder lost edges (a double transition) since the previous frame


@dataclass(frozen=True, slots=True)
class Hello:
    """Firmware identity, sent after boot and in answer to HostHello."""

    seq: int
    firmware: str   # firmware name, e.g. "ugv-fw"
    version: str    # firmware version, e.g. "1.0.0"
    protocol: int   # PROTOCOL_VERSION the firmware speaks
    msgset: int     # MESSAGE_SET_HASH the firmware was built with
    boot: int       # boot counter (EEPROM), 0..65535, wraps


@dataclass(frozen=True, slots=True)
class SensorFrame:
    """One reading of every sensor, sent at the frame rate."""

    seq: int
    t_ms: int                    # firmware clock, milliseconds since boot, wraps at 2**32
    left_mm: int | None          # left ranger distance, mm 20..4000, None = no echo
    front_mm: int | None         # front ranger distance
    right_mm: int | None         # right ranger distance
    heading_decideg: int | None  # compass heading, tenths of a degree 0..3599, None = fault
    enc_left: int                # left encoder total, counts, int32 (wraps)
    enc_right: int               # right encoder total
    flags: int                   # Status bits


@dataclass(frozen=True, slots=True)
class Pong:
    """Answer to Ping."""

    seq: int
    token: int  # the Ping's token
    t_ms: int   # firmware clock when answered, ms


@dataclass(frozen=True, slots=True)
class Event:
    """A notice or error from the firmware: a code word and one integer."""

    seq: int
    code: str   # e.g. "FAILSAFE", "RXERR", "CAL"; see SPEC.md
    value: int


@dataclass(frozen=True, slots=True)
class HostHello:
    """The host's identity; asks the firmware for its Hello."""

    seq: int
    host: str
    version: str
    protocol: int
    msgset: int


@dataclass(frozen=True, slots=True)
class Motor:
    """Pulse widths for the two Sabertooth R/C inputs, answering one sensor frame."""

    seq: int
    ack: int    # seq of the sensor frame this command answers
    s1_us: int  # Sabertooth S1 pulse width, µs 1000..2000 (1500 idle)
    s2_us: int  # Sabertooth S2 pulse width


@dataclass(frozen=True, slots=True)
class Stop:
    """Both channels to idle at once (a valid command: it also feeds the failsafe timer)."""

    seq: int


@dataclass(frozen=True, slots=True)
class Ping:
    """Round-trip probe."""

    seq: int
    token: int


@dataclass(frozen=True, slots=True)
class Command:
    """A setting or action on the firmware, e.g. ("CAL", 1) for compass calibration point 1."""

    seq: int
    key: str
    value: int


@dataclass(frozen=True, slots=True)
class SideRanges:
    """The side ranger pair's readings, sent immediately before the sensor frame they belong
    to (same ``t_ms``) by a firmware built with the side rangers (:data:`WITH_SIDE_RANGERS`)."""

    seq: int
    t_ms: int                    # firmware clock of the S frame this belongs to, ms
    side_left_mm: int | None     # left side ranger (+90°) distance, mm 20..4000, None = no echo
    side_right_mm: int | None    # right side ranger (−90°) distance


Message = (Hello | SensorFrame | Pong | Event | HostHello | Motor | Stop | Ping | Command
           | SideRanges)


@dataclass(frozen=True, slots=True)
class MessageSpec:
    """How one message type appears on the wire."""

    type: str
    cls: type
    sender: Sender
    fields: tuple[FieldSpec, ...]

    @property
    def signature(self) -> str:
        """Canonical text of this message in the message-set signature."""
        return f"{self.type}={','.join(f.signature for f in self.fields)}"


SEQ = unsigned("seq", 0, SEQ_MODULO - 1)
_RANGE = (RANGE_MIN_MM, RANGE_MAX_MM)
_PULSE = (PULSE_MIN_US, PULSE_MAX_US)

MESSAGE_SET: tuple[MessageSpec, ...] = (
    MessageSpec("H", Hello, Sender.FIRMWARE, (
        word("firmware", 16), word("version", 16), unsigned("protocol", 1, 255),
        hexadecimal("msgset", 0xFFFF), unsigned("boot", 0, 65535))),
    MessageSpec("S", SensorFrame, Sender.FIRMWARE, (
        unsigned("t_ms", 0, UINT32_MAX), optional("left_mm", *_RANGE),
        optional("front_mm", *_RANGE), optional("right_mm", *_RANGE),
        optional("heading_decideg", 0, HEADING_MAX_DECIDEG),
        signed("enc_left", INT32_MIN, INT32_MAX), signed("enc_right", INT32_MIN, INT32_MAX),
        hexadecimal("flags", 0xFF))),
    MessageSpec("P", Pong, Sender.FIRMWARE, (
        unsigned("token", 0, 65535), unsigned("t_ms", 0, UINT32_MAX))),
    MessageSpec("E", Event, Sender.FIRMWARE, (
        word("code", 12), signed("value", INT32_MIN, INT32_MAX))),
    MessageSpec("V", HostHello, Sender.HOST, (
        word("host", 16), word("version", 16), unsigned("protocol", 1, 255),
        hexadecimal("msgset", 0xFFFF))),
    MessageSpec("M", Motor, Sender.HOST, (
        unsigned("ack", 0, SEQ_MODULO - 1), unsigned("s1_us", *_PULSE),
        unsigned("s2_us", *_PULSE))),
    MessageSpec("X", Stop, Sender.HOST, ()),
    MessageSpec("I", Ping, Sender.HOST, (unsigned("token", 0, 65535),)),
    MessageSpec("C", Command, Sender.HOST, (
        word("key", 12), signed("value", INT32_MIN, INT32_MAX))),
)

SIDE_RANGES_SPEC = MessageSpec("R", SideRanges, Sender.FIRMWARE, (
    unsigned("t_ms", 0, UINT32_MAX), optional("side_left_mm", *_RANGE),
    optional("side_right_mm", *_RANGE)))


class MessageSet:
    """A table of message types as one firmware build and the host agree on it: the specs
    in table order, looked up by type letter and by class, with the set's signature and
    hash (what both hellos carry)."""

    def __init__(self, name: str, specs: tuple[MessageSpec, ...]) -> None:
        self.name = name
        self.specs = specs
        self.by_type: dict[str, MessageSpec] = {spec.type: spec for spec in specs}
        self.by_class: dict[type, MessageSpec] = {spec.cls: spec for spec in specs}
        self.signature = f"v{PROTOCOL_VERSION};" + ";".join(spec.signature for spec in specs)
        """The canonical text of the set, types in table order, joined by ';'."""
        self.hash = crc16(self.signature.encode("ascii"))
        """CRC-16 of the signature."""

    def types_sent_by(self, sender: Sender) -> frozenset[str]:
        """The type letters one end sends in this set (what the other end accepts)."""
        return frozenset(spec.type for spec in self.specs if spec.sender is sender)

    def __repr__(self) -> str:
        return f"MessageSet({self.name!r}, {self.hash:04X})"


BASE = MessageSet("base", MESSAGE_SET)
"""The three-ranger vehicle's message set (hash EA40)."""
WITH_SIDE_RANGERS = MessageSet("with side rangers", (*MESSAGE_SET, SIDE_RANGES_SPEC))
"""The base set with SideRanges (R) appended at the end (hash 85D8): the firmware built
with the side ranger pair."""
MESSAGE_SETS = (BASE, WITH_SIDE_RANGERS)

SPEC_BY_TYPE: dict[str, MessageSpec] = BASE.by_type
SPEC_BY_CLASS: dict[type, MessageSpec] = BASE.by_class


def spec_of(cls: type) -> MessageSpec:
    """The spec of a message class in whichever set defines it (KeyError if none does)."""
    for message_set in MESSAGE_SETS:
        if cls in message_set.by_class:
            return message_set.by_class[cls]
    raise KeyError(cls.__name__)


def message_set_signature() -> str:
    """The canonical text of the base message set, types in table order, joined by ';'."""
    return BASE.signature


MESSAGE_SET_HASH = BASE.hash
"""CRC-16 of the base signature: carried by both hellos so a firmware/host mismatch is caught."""


def types_sent_by(sender: Sender) -> frozenset[str]:
    """The type letters one end sends in the base set (what the other end accepts)."""
    return BASE.types_sent_by(sender)


def seq_distance(newer: int, older: int) -> int:
    """How many sequence numbers ``newer`` is past ``older``, modulo the wrap (0..65535)."""
    return (newer - older) % SEQ_MODULO
