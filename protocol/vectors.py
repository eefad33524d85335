"""The golden vectors: lines with their expected decoding, shared with the firmware's tests.

``vectors.txt`` holds one case per line, three TAB-separated columns:

    ok<TAB><line><TAB><TYPE> seq=<n> <field>=<text> ...
    err<TAB><line><TAB><reason code>

``<line>`` is the content of one wire line without its LF, with C escapes (``\\\\``, ``\\t``,
``\\r``, ``\\n``, ``\\xHH``) for bytes that cannot stand in the file. The expected decoding
names the type letter and every field in wire order, each written in its canonical wire form
(``-`` for none, hex flags as on the wire), so the C++ test can print its own decoding the same
way and compare strings. Lines starting with ``#`` and blank lines are comments.
"""

from dataclasses import dataclass
from importlib.resources import files

from protocol.messages import SEQ, Message, spec_of

_ESCAPES = {"\\": 0x5C, "t": 0x09, "r": 0x0D, "n": 0x0A}


@dataclass(frozen=True, slots=True)
class Vector:
    """One golden case: the raw line, and either its description or its reason code."""

    number: int      # line number in vectors.txt
    valid: bool
    line: bytes
    expected: str    # describe() of the message, or the Reason value


def describe(msg: Message) -> str:
    """The message as ``TYPE seq=n field=text ...`` with every field in its wire spelling."""
    spec = spec_of(type(msg))
    parts = [spec.type, f"seq={SEQ.format(msg.seq)}"]
    parts += [f"{f.name}={f.format(getattr(msg, f.name))}" for f in spec.fields]
    return " ".join(parts)


def unescape(text: str) -> bytes:
    """Turn the file's escaped text into the raw bytes of the line."""
    out = bytearray()
    i = 0
    while i < len(text):
        char = text[i]
        if char != "\\":
            out.append(ord(char))
            i += 1
        elif text[i + 1] == "x":
            out.append(int(text[i + 2:i + 4], 16))
            i += 4
        else:
            out.append(_ESCAPES[text[i + 1]])
            i += 2
    return bytes(out)


def load_vectors() -> list[Vector]:
    """All cases of the shipped vectors.txt, in file order."""
    text = files("protocol").joinpath("vectors.txt").read_text(encoding="ascii")
    vectors = []
    for number, row in enumerate(text.splitlines(), start=1):
        if not row.strip() or row.startswith("#"):
            continue
        kind, line, expected = row.split("\t")
        if kind not in ("ok", "err"):
            raise ValueError(f"vectors.txt:{number}: kind {kind!r} is neither ok nor err")
        vectors.append(Vector(number, kind == "ok", unescape(line), expected))
    return vectors
