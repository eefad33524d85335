"""The wire protocol between the vehicle's Arduino firmware and the Raspberry Pi controller.

SPEC.md is the description for people; this package is the one implementation in Python:
``encode``/``decode`` for single lines, ``StreamDecoder`` for byte streams, the message
dataclasses, and the golden vectors (``vectors.txt``) that the firmware's tests replay too.
"""

from protocol.codec import MAX_LINE_BYTES, decode, encode
from protocol.crc import crc16
from protocol.errors import ProtocolError, Reason
from protocol.messages import (
    MESSAGE_SET,
    MESSAGE_SET_HASH,
    PROTOCOL_VERSION,
    Command,
    Event,
    Hello,
    HostHello,
    Message,
    Motor,
    Ping,
    Pong,
    Sender,
    SensorFrame,
    Status,
    Stop,
    seq_distance,
    types_sent_by,
)
from protocol.stream import Received, StreamDecoder

__all__ = [
    "MAX_LINE_BYTES",
    "MESSAGE_SET",
    "MESSAGE_SET_HASH",
    "PROTOCOL_VERSION",
    "Command",
    "Event",
    "Hello",
    "HostHello",
    "Message",
    "Motor",
    "Ping",
    "Pong",
    "ProtocolError",
    "Reason",
    "Received",
    "Sender",
    "SensorFrame",
    "Status",
    "Stop",
    "StreamDecoder",
    "crc16",
    "decode",
    "encode",
    "seq_distance",
    "types_sent_by",
]
