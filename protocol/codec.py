"""Encode a message to its line, decode a line to its message.

A line is ``$`` + body + ``*`` + four upper-case hex digits of the CRC-16 of the body + LF, where
the body is the type letter, the sequence number and the fields, separated by commas.
:func:`decode` raises only :class:`ProtocolError`, whatever bytes it is given.

A :class:`Codec` speaks one message set (:class:`~protocol.messages.MessageSet`); the
module-level :func:`encode` and :func:`decode` are the base set's (:data:`BASE_CODEC`), so a
type only another set has (R) is ``unknown_type`` to them.
"""

import re

from protocol.crc import crc16
from protocol.errors import ProtocolError, Reason
from protocol.fields import HEX_DIGITS, OUT_OF_RANGE
from protocol.messages import BASE, SEQ, Message, MessageSet, MessageSpec

MAX_LINE_BYTES = 80
"""Longest line on the wire, counting one byte for its line end (LF, CR, or CR LF)."""

_MAX_CONTENT = MAX_LINE_BYTES - 1
_MIN_CONTENT = len("$X*0000")
_PRINTABLE = bytes(range(0x20, 0x7F))


def _canonical_body(spec: MessageSpec) -> re.Pattern[str]:
    """The bodies of ``spec`` with every field (sequence number first) spelled canonically."""
    return re.compile(",".join([re.escape(spec.type), SEQ.pattern,
                                *(field.pattern for field in spec.fields)]))


def check_characters(line: bytes) -> None:
    """Raise ProtocolError if ``line`` (no terminator) is too long or holds a non-printable byte."""
    if len(line) > _MAX_CONTENT:
        raise ProtocolError(Reason.OVERLONG, f"{len(line)} bytes before the newline")
    if b"\0" in line:
        raise ProtocolError(Reason.NUL, f"NUL at byte {line.index(0)}")
    if not line.isascii():
        raise ProtocolError(Reason.NON_ASCII, "byte >= 0x80")
    bad = line.translate(None, _PRINTABLE)
    if bad:
        raise ProtocolError(Reason.CONTROL, f"control byte 0x{bad[0]:02X}")


class Codec:
    """Encoding and decoding of the lines of one message set."""

    def __init__(self, message_set: MessageSet) -> None:
        self.message_set = message_set
        self._canonical = {spec.type: (_canonical_body(spec), (SEQ, *spec.fields), spec.cls)
                           for spec in message_set.specs}
        """Per type letter: its canonical body pattern, the fields it captures and the class."""

    def encode(self, msg: Message) -> bytes:
        """The line of ``msg``, LF included. Raises ProtocolError(FIELD) if a value does not
        fit, ProtocolError(UNKNOWN_TYPE) if the set has no such message."""
        spec = self.message_set.by_class.get(type(msg))
        if spec is None:
            raise ProtocolError(Reason.UNKNOWN_TYPE, f"{type(msg).__name__} is not a message "
                                f"of the {self.message_set.name} set")
        parts = [spec.type, SEQ.format(msg.seq)]
        parts += [field.format(getattr(msg, field.name)) for field in spec.fields]
        body = ",".join(parts).encode("ascii")
        return b"$%s*%04X\n" % (body, crc16(body))

    def decode(self, line: bytes | str) -> Message:
        """The message of one line (without its LF terminator). Raises ProtocolError only."""
        if isinstance(line, str):
            try:
                line = line.encode("ascii")
            except UnicodeEncodeError:
                raise ProtocolError(Reason.NON_ASCII, "character outside ASCII") from None
        check_characters(line)
        n = len(line)
        if n < _MIN_CONTENT or line[0] != 0x24 or line[n - 5] != 0x2A:  # '$' ... '*'
            raise ProtocolError(Reason.FRAMING, "expected $<body>*<CRC as 4 hex digits>")
        crc_text = line[n - 4:].decode("ascii")
        if not HEX_DIGITS.issuperset(crc_text):
            raise ProtocolError(Reason.FRAMING, f"CRC {crc_text!r} is not 4 upper-case hex digits")
        body = line[1:n - 5]
        expected = crc16(body)
        if int(crc_text, 16) != expected:
            raise ProtocolError(Reason.CRC, f"line says {crc_text}, body gives {expected:04X}")
        text = body.decode("ascii")
        canonical = self._canonical.get(text[:1])
        if canonical is not None:  # the common case at once: every field canonical and in range
            pattern, fields, cls = canonical
            match = pattern.fullmatch(text)
            if match is not None:
                values = [field.value(spelt) for field, spelt in zip(fields, match.groups(),
                                                                      strict=True)]
                if OUT_OF_RANGE not in values:
                    return cls(*values)
        return self._decode_fields(text)

    def _decode_fields(self, text: str) -> Message:
        """The message of a body (CRC checked) field by field, naming the first bad one."""
        parts = text.split(",")
        spec = self.message_set.by_type.get(parts[0])
        if spec is None:
            raise ProtocolError(Reason.UNKNOWN_TYPE, f"type {parts[0]!r}")
        fields = spec.fields
        if len(parts) != len(fields) + 2:
            raise ProtocolError(
                Reason.FIELD_COUNT,
                f"{spec.type} has {len(fields) + 1} fields, got {len(parts) - 1}")
        values = [field.parse(text) for field, text in zip(fields, parts[2:], strict=True)]
        return spec.cls(SEQ.parse(parts[1]), *values)


BASE_CODEC = Codec(BASE)
"""The three-ranger vehicle's codec."""


def encode(msg: Message) -> bytes:
    """The line of ``msg`` in the base set, LF included (see :meth:`Codec.encode`)."""
    return BASE_CODEC.encode(msg)


def decode(line: bytes | str) -> Message:
    """The message of one line in the base set (see :meth:`Codec.decode`)."""
    return BASE_CODEC.decode(line)


_CODECS: dict[MessageSet, Codec] = {BASE: BASE_CODEC}


def codec_for(message_set: MessageSet) -> Codec:
    """The codec of ``message_set``, made once per set."""
    codec = _CODECS.get(message_set)
    if codec is None:
        codec = _CODECS[message_set] = Codec(message_set)
    return codec


def _decode_fields(text: str) -> Message:
    """The base set's field-by-field decoding of a body (CRC checked): what the fast path of
    :func:`decode` must agree with."""
    return BASE_CODEC._decode_fields(text)
