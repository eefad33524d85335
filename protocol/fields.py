"""Field kinds of the wire format: how one comma-separated field is written and read.

Every number is written in one canonical form only, so a line has exactly one valid spelling
and the golden vectors can be byte-exact: decimal without leading zeros or '+', '-' only before
a non-zero signed value; hex in upper case with a fixed number of digits.
"""

import re
from dataclasses import dataclass
from enum import StrEnum

from protocol.errors import ProtocolError, Reason

NONE_TEXT = "-"
"""How an optional field says "no reading" (a ranger without echo, a faulty compass)."""

WORD_CHARS = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789._-")
HEX_DIGITS = frozenset("0123456789ABCDEF")

_DECIMAL = "0|[1-9][0-9]*"
_PATTERNS = {  # the canonical spellings of each kind (ranges are checked apart)
    "u": _DECIMAL, "i": "0|-?[1-9][0-9]*", "o": f"-|{_DECIMAL}", "x": "[0-9A-F]{{{digits}}}",
    "w": "[" + re.escape("".join(sorted(WORD_CHARS))) + "]{{{lo},{hi}}}",
}


OUT_OF_RANGE = object()
"""What :meth:`FieldSpec.value` gives for a canonical spelling outside the field's range."""


class Kind(StrEnum):
    """The kinds of field, with the letter used in the message-set signature."""

    UNSIGNED = "u"   # decimal integer lo..hi
    SIGNED = "i"     # decimal integer lo..hi, may be negative
    OPTIONAL = "o"   # decimal integer lo..hi, or "-" for none
    HEX = "x"        # upper-case hex, exactly `digits` digits, 0..hi
    WORD = "w"       # 1..hi characters of WORD_CHARS


@dataclass(frozen=True, slots=True)
class FieldSpec:
    """One field of a message: its name (the dataclass attribute), kind and range."""

    name: str
    kind: Kind
    lo: int
    hi: int

    @property
    def digits(self) -> int:
        """Number of hex digits of a HEX field."""
        return len(f"{self.hi:X}")

    @property
    def pattern(self) -> str:
        """A regular expression of the field's canonical spellings, one capturing group
        (the range is not in it: :meth:`value` checks it)."""
        return "(" + _PATTERNS[self.kind.value].format(digits=self.digits, lo=self.lo,
                                                        hi=self.hi) + ")"

    def value(self, text: str) -> int | str | None:
        """The value of a canonical spelling (one :attr:`pattern` matched), or
        :data:`OUT_OF_RANGE`: :meth:`parse` without its spelling checks."""
        kind = self.kind
        if kind is Kind.WORD:
            return text
        if kind is Kind.OPTIONAL and text == NONE_TEXT:
            return None
        value = int(text, 16) if kind is Kind.HEX else int(text)
        return value if self.lo <= value <= self.hi else OUT_OF_RANGE

    @property
    def signature(self) -> str:
        """Canonical text of this field in the message-set signature."""
        return f"{self.name}:{self.kind.value}{self.lo}..{self.hi}"

    def parse(self, text: str) -> int | str | None:
        """Read the field's text; raise ProtocolError(FIELD) if it is not canonical or in range."""
        kind = self.kind
        if kind is Kind.WORD:
            if self.lo <= len(text) <= self.hi and WORD_CHARS.issuperset(text):
                return text
            raise self._error(text)
        if kind is Kind.HEX:
            if len(text) == self.digits and HEX_DIGITS.issuperset(text):
                value = int(text, 16)
                if value <= self.hi:
                    return value
            raise self._error(text)
        if kind is Kind.OPTIONAL and text == NONE_TEXT:
            return None
        try:
            value = int(text)
        except ValueError:
            raise self._error(text) from None
        if self.lo <= value <= self.hi and str(value) == text:
            return value
        raise self._error(text)

    def format(self, value: int | str | None) -> str:
        """Write ``value`` in canonical form; raise ProtocolError(FIELD) if it does not fit."""
        kind = self.kind
        if kind is Kind.WORD:
            if isinstance(value, str) and self.lo <= len(value) <= self.hi \
                    and WORD_CHARS.issuperset(value):
                return value
            raise self._error(value)
        if value is None and kind is Kind.OPTIONAL:
            return NONE_TEXT
        if type(value) is not int or not self.lo <= value <= self.hi:
            raise self._error(value)
        if kind is Kind.HEX:
            return f"{value:0{self.digits}X}"
        return str(value)

    def _error(self, value: object) -> ProtocolError:
        return ProtocolError(Reason.FIELD, f"{self.name}={value!r} is not {self.signature}")


def unsigned(name: str, lo: int, hi: int) -> FieldSpec:
    """A decimal unsigned field."""
    return FieldSpec(name, Kind.UNSIGNED, lo, hi)


def signed(name: str, lo: int, hi: int) -> FieldSpec:
    """A decimal signed field."""
    return FieldSpec(name, Kind.SIGNED, lo, hi)


def optional(name: str, lo: int, hi: int) -> FieldSpec:
    """A decimal unsigned field that may be "-" (no reading)."""
    return FieldSpec(name, Kind.OPTIONAL, lo, hi)


def hexadecimal(name: str, hi: int) -> FieldSpec:
    """A fixed-width upper-case hex field 0..hi."""
    return FieldSpec(name, Kind.HEX, 0, hi)


def word(name: str, max_len: int) -> FieldSpec:
    """A short identifier of 1..max_len characters."""
    return FieldSpec(name, Kind.WORD, 1, max_len)
