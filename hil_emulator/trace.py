"""Ground-truth trace files: JSON Lines, deterministic, flushed line by line.

Each line is one JSON object with a ``"type"`` key: the first is ``{"type": "header", ...}``
carrying the scenario; the plant writes ``"truth"`` records (see :meth:`Plant.truth`) and the
wire side adds its own types through the same :meth:`TraceWriter.write`. Formatting is fixed so
the same seed gives a byte-identical file: keys sorted, no spaces, floats rounded to
``FLOAT_DIGITS`` decimals (−0.0 written as 0.0), non-finite floats written as ``null``.
A run that dies mid-write leaves at most a truncated last line; :func:`read_trace` drops it and
says so.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

FLOAT_DIGITS = 6
FORMAT_VERSION = 1


class TraceError(ValueError):
    """A trace file is corrupt before its last line (``path``, 1-based ``line``)."""

    def __init__(self, path: str, line: int, problem: str) -> None:
        super().__init__(f"{path}:{line}: {problem}")
        self.path = path
        self.line = line


def rounded(value: float) -> float | None:
    """``value`` as a trace holds it: ``FLOAT_DIGITS`` decimals, −0.0 as 0.0, None if not
    finite."""
    return round(value, FLOAT_DIGITS) + 0.0 if math.isfinite(value) else None


class Normalised(dict):
    """A record part built already in trace form (floats through :func:`rounded`, lists, no
    tuples), which :func:`normalise` passes on as it is: the ground truth of every frame is
    built so (:meth:`hil_emulator.plant.Plant.truth`), without a second walk through it."""


def normalise(value: Any) -> Any:
    """A JSON-able copy of ``value`` with floats rounded and tuples as lists (a
    :class:`Normalised` part as it is)."""
    kind = type(value)  # the common exact types first: a trace holds thousands of values
    if kind is Normalised:
        return value
    if kind is dict:  # a float value rounded here, without a call
        return {k if type(k) is str else str(k):
                (round(v, FLOAT_DIGITS) + 0.0 if math.isfinite(v) else None)
                if type(v) is float else normalise(v) for k, v in value.items()}
    if kind is float:
        return round(value, FLOAT_DIGITS) + 0.0 if math.isfinite(value) else None
    if kind is str or kind is int or kind is bool or value is None:
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            return None
        return round(value, FLOAT_DIGITS) + 0.0
    if isinstance(value, dict):
        return {str(k): normalise(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [normalise(v) for v in value]
    return value


def encode(record: dict) -> str:
    """One trace line (with its newline) for ``record``."""
    return json.dumps(normalise(record), sort_keys=True, separators=(",", ":")) + "\n"


class TraceWriter:
    """Writes records to a path or an open text stream; each line flushed as written."""

    def __init__(self, target: str | Path | IO[str], header: dict | None = None) -> None:
        if isinstance(target, str | Path):
            self._stream: IO[str] = open(target, "w", encoding="utf-8", newline="\n")  # noqa: SIM115
            self._owned = True
        else:
            self._stream = target
            self._owned = False
        self.records = 0
        if header is not None:
            self.write({"type": "header", "format": FORMAT_VERSION, **header})

    def write(self, record: dict) -> None:
        """Append one record (a dict with a ``"type"`` key) and flush it."""
        self._stream.write(encode(record))
        self._stream.flush()
        self.records += 1

    def close(self) -> None:
        """Close the file if this writer opened it."""
        if self._owned:
            self._stream.close()

    def __enter__(self) -> TraceWriter:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()


class TraceRecorder:
    """Keeps the records in memory, as :func:`read_trace` would give them back from a file
    (floats rounded, tuples as lists), and passes them on to ``writer`` if one is given."""

    def __init__(self, writer: TraceWriter | None = None) -> None:
        self.writer = writer
        self.records: list[dict] = []

    def write(self, record: dict) -> None:
        """Keep one record (a dict with a ``"type"`` key)."""
        self.records.append(normalise(record))
        if self.writer is not None:
            self.writer.write(record)

    def close(self) -> None:
        """Close the writer, if any."""
        if self.writer is not None:
            self.writer.close()

    def trace(self) -> Trace:
        """The records so far, as a read trace."""
        return Trace(self.records, truncated=False)


@dataclass(frozen=True)
class Trace:
    """A read trace: its records in order, and whether a truncated last line was dropped."""

    records: list[dict]
    truncated: bool

    @property
    def header(self) -> dict | None:
        """The header record, if the file has one."""
        if self.records and self.records[0].get("type") == "header":
            return self.records[0]
        return None

    def of_type(self, kind: str) -> list[dict]:
        """Records whose ``"type"`` is ``kind``."""
        return [r for r in self.records if r.get("type") == kind]


def read_trace(path: str | Path) -> Trace:
    """Read a trace; a last line cut short is dropped and reported (``truncated``)."""
    text = Path(path).read_text(encoding="utf-8", errors="replace")
    lines = text.split("\n")
    complete, tail = lines[:-1], lines[-1]  # tail: text after the last newline
    records = []
    for number, line in enumerate(complete, start=1):
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError as exc:
            if number == len(complete) and not tail:
                return Trace(records, truncated=True)
            raise TraceError(str(path), number, f"not a JSON record: {exc.msg}") from None
    return Trace(records, truncated=bool(tail))
