"""The one exception of the protocol package and its reason codes."""

from enum import StrEnum


class Reason(StrEnum):
    """Why a line was rejected. The values are the codes used in the golden vectors."""

    OVERLONG = "overlong"          # more than MAX_LINE_BYTES before the newline
    NUL = "nul"                    # a NUL byte in the line
    NON_ASCII = "non_ascii"        # a byte >= 0x80
    CONTROL = "control_char"       # another byte outside 0x20..0x7E (a lone CR, a tab, DEL...)
    FRAMING = "framing"            # no leading '$', no '*XXXX' trailer, trailer not 4 upper hex
    CRC = "crc"                    # the CRC does not match the body
    UNKNOWN_TYPE = "unknown_type"  # the type letter names no message
    FIELD_COUNT = "field_count"    # too many or too few fields for the type
    FIELD = "field"                # a field is not canonical or out of range
    DIRECTION = "direction"        # a valid message that this receiver never expects (an echo)


class ProtocolError(ValueError):
    """A line that is not a valid message, or a message that cannot be encoded.

    ``reason`` is a :class:`Reason`; ``detail`` says which part was wrong, for people.
    """

    def __init__(self, reason: Reason, detail: str = "") -> None:
        super().__init__(f"{reason.value}: {detail}" if detail else reason.value)
        self.reason = reason
        self.detail = detail
