"""The wire protocol between the vehicle's Arduino firmware and the Raspberry Pi controller.

SPEC.md is the description for people; this package is the one implementation in Python:
``encode``/``decode`` for single lines, ``StreamDecoder`` for byte streams, the message
dataclasses, and the golden vectors (``vectors.txt``) that the firmware's tests replay too.
"""

from protocol.codec import MAX_LINE_BYTES, Codec, codec_for, decode, encode
from protocol.crc import crc16
from protocol.errors import ProtocolError, Reason
from protocol.messages import (
    BASE,
    MESSAGE_SET,
    MESSAGE_SET_HASH,
    PROTOCOL_VERSION,
    WITH_SIDE_RANGERS,
    Command,
    Event,
    Hello,
    HostHello,
    Message,
    MessageSet,
    Motor,
    Ping,
    Pong,
    Sender,
    SensorFrame,
    SideRanges,
    Status,
    Stop,
    seq_distance,
    types_sent_by,
)
from protocol.stream import Received, StreamDecoder

__all__ = [
    "BASE",
    "MAX_LINE_BYTES",
    "MESSAGE_SET",
    "MESSAGE_SET_HASH",
    "PROTOCOL_VERSION",
    "WITH_SIDE_RANGERS",
    "Codec",
    "Command",
    "Event",
    "Hello",
    "HostHello",
    "Message",
    "MessageSet",
    "Motor",
    "Ping",
    "Pong",
    "ProtocolError",
    "Reason",
    "Received",
    "Sender",
    "SensorFrame",
    "SideRanges",
    "Status",
    "Stop",
    "StreamDecoder",
    "codec_for",
    "crc16",
    "decode",
    "encode",
    "seq_distance",
    "types_sent_by",
]
