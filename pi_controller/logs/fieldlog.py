"""The field log: one JSON Lines file per run, written so that a killed process loses at most
the line being written.

Every line is one JSON object with a ``"kind"``:

- ``header``: first line of every file: ``format``, ``format_version``, ``run`` (the run's
  name), ``part`` (0 for the first file), ``started_utc`` / ``start_time_unix`` (s), then the
  caller's fields (config, versions, goal, ...). A continuation file's header repeats them with
  its ``part`` number and ``continues`` (the file it follows).
- ``cycle``: one control cycle, the caller's dict (frame, estimate, navigator and mode, both
  controllers' outputs, command, compute time, latency).
- ``raw``: a line received (``"dir": "rx"``) or sent (``"tx"``) on the serial link, with the
  host time ``t_host`` (s) and the bytes as a Latin-1 string (lossless, even for garbage).
- ``event``: ``name`` and the caller's fields (handshake, reconnect, faults, goal reached,
  stale link, ...).
- ``end``: written by :meth:`FieldLog.close`: the run ended cleanly, with record counts.

Files are named from the start time, UTC, so they sort by time: ``ugv-20260501T120304Z.jsonl``
(``_2``, ``_3``, ... appended if a run of the same second exists). When a file would grow past
``max_bytes``, the run continues in ``<run>.1.jsonl``, ``<run>.2.jsonl``, ...

Formatting is deterministic: keys in the order given, no spaces, ASCII only, floats rounded to
:data:`FLOAT_DECIMALS` decimals, NaN and infinities written as ``null``. Each line is handed to
the kernel whole with ``os.write`` on an unbuffered descriptor, so it is on its way to the disk
when the call returns. :func:`read_log` reads a run back, tolerating a truncated last line.
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import enum
import json
import math
import os
import re
import threading
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from types import TracebackType
from typing import Any, Self

import numpy as np

from pi_controller.config import LogConfig

FORMAT = "ugv-fieldlog"
FORMAT_VERSION = 1
FLOAT_DECIMALS = 6
"""Floats are rounded to this many decimals: µm, µrad, µs (and µs of a Unix time)."""

DEFAULT_MAX_BYTES = LogConfig().max_bytes
_HEADER_KEYS = ("kind", "format", "format_version", "run", "part", "continues", "started_utc",
                "start_time_unix")
_FILE_NAME = re.compile(r"^(?P<run>[^.]+?)(?:\.(?P<part>\d+))?\.jsonl$")
_OPEN_FLAGS = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_APPEND | getattr(os, "O_CLOEXEC", 0)


class _UnloggableError(Exception):
    """A value :func:`plain` cannot log, met on its fast path."""


def plain(value: Any, where: str = "record") -> Any:
    """``value`` as plain JSON data: dataclasses and mappings to objects, tuples and arrays to
    lists, enums to their values, numpy scalars to Python ones, bytes to Latin-1 text, floats
    rounded (non-finite ones to None). Raises TypeError naming ``where`` for anything else.
    """
    try:
        return _plain_fast(value)
    except _UnloggableError:
        return _plain_named(value, where)  # again, slowly, to name where the value is


def _plain_fast(value: Any) -> Any:
    """:func:`plain` with the builtin types told by their exact type and no place names;
    raises _UnloggableError where :func:`_plain_named` raises TypeError."""
    kind = type(value)
    if kind is float:
        return round(value, FLOAT_DECIMALS) + 0.0 if math.isfinite(value) else None
    if kind is str or kind is int or kind is bool or value is None:
        return value
    if kind is dict:
        for key in value:
            if type(key) is not str:
                raise _UnloggableError
        # floats rounded and the other exact scalars kept here, without a call each
        return {key: item if (k := type(item)) is int or k is str or k is bool or item is None else
                (round(item, FLOAT_DECIMALS) + 0.0 if math.isfinite(item) else None)
                if k is float else _plain_fast(item) for key, item in value.items()}
    if kind is list or kind is tuple:
        return [item if (k := type(item)) is int or k is str or k is bool or item is None else
                (round(item, FLOAT_DECIMALS) + 0.0 if math.isfinite(item) else None)
                if k is float else _plain_fast(item) for item in value]
    try:
        return _plain_named(value, "", lambda item, _where: _plain_fast(item))
    except TypeError:
        raise _UnloggableError from None


def _plain_named(value: Any, where: str,
                 inner: Callable[[Any, str], Any] | None = None) -> Any:
    """:func:`plain` of ``value`` at ``where``; ``inner(item, where)`` converts what it holds
    (default: this function)."""
    inner = inner or _plain_named
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, enum.Enum):
        return inner(value.value, where)
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return round(float(value), FLOAT_DECIMALS) + 0.0 if math.isfinite(value) else None
    if isinstance(value, np.generic | np.ndarray):
        return inner(value.tolist(), where)
    if isinstance(value, Mapping):
        out = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise TypeError(f"{where}: key {key!r} is not a string")
            out[key] = inner(item, f"{where}.{key}")
        return out
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: inner(getattr(value, f.name), f"{where}.{f.name}")
                for f in dataclasses.fields(value)}
    if isinstance(value, list | tuple):
        return [inner(item, f"{where}[{i}]") for i, item in enumerate(value)]
    if isinstance(value, bytes | bytearray):
        return bytes(value).decode("latin-1")
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"{where}: cannot log a {type(value).__name__} ({value!r})")


def encode_record(record: Mapping[str, Any]) -> bytes:
    """One log line, LF included, in the deterministic format described above."""
    text = json.dumps(plain(record), ensure_ascii=True, separators=(",", ":"), allow_nan=False)
    return text.encode("ascii") + b"\n"


def run_name(start_time_unix: float) -> str:
    """The sortable run name of a start time: ``ugv-YYYYmmddTHHMMSSZ`` (UTC)."""
    stamp = dt.datetime.fromtimestamp(start_time_unix, dt.UTC)
    return stamp.strftime("ugv-%Y%m%dT%H%M%SZ")


def part_path(log_dir: Path, run: str, part: int) -> Path:
    """The file of one part of a run: ``<run>.jsonl``, then ``<run>.<part>.jsonl``."""
    return log_dir / (f"{run}.jsonl" if part == 0 else f"{run}.{part}.jsonl")


class FieldLog:
    """The writer of one run's log. Use :meth:`create`; thread-safe; a context manager."""

    def __init__(self, log_dir: Path, run: str, fd: int, header: Mapping[str, Any],
                 max_bytes: int, start_time: float) -> None:
        """Take over ``fd``, the freshly created first file of ``run``; prefer :meth:`create`."""
        self.log_dir = log_dir
        self.run = run
        self.paths = [part_path(log_dir, run, 0)]
        self._fd: int | None = fd
        started = dt.datetime.fromtimestamp(start_time, dt.UTC).isoformat(timespec="milliseconds")
        self._header = {"started_utc": started.replace("+00:00", "Z"),
                        "start_time_unix": start_time, **header}
        self._max_bytes = max_bytes
        self._lock = threading.Lock()
        self._size = 0
        self._header_size = 0
        self._counts = {"cycles": 0, "raws": 0, "events": 0}
        self._write_header(0)

    @classmethod
    def create(cls, log_dir: str | Path, header: Mapping[str, Any],
               max_bytes: int = DEFAULT_MAX_BYTES, start_time: float | None = None) -> Self:
        """Start a new run's log in ``log_dir`` (created if missing) and write its header.

        ``header`` holds the caller's fields (config, versions, goal, ...); ``start_time`` is a
        Unix time in s (default: now), which names the file. Raises ValueError for a header
        using a reserved key or a non-positive ``max_bytes``, TypeError for a header value that
        cannot be logged, OSError if the file cannot be made.
        """
        if max_bytes <= 0:
            raise ValueError(f"max_bytes must be positive, got {max_bytes}")
        clash = [key for key in _HEADER_KEYS if key in header]
        if clash:
            raise ValueError(f"header keys reserved by the log format: {', '.join(clash)}")
        header = plain(header, "header")  # a TypeError now, before any file exists
        start = time.time() if start_time is None else start_time
        base = run_name(start)
        log_dir = Path(log_dir)
        log_dir.mkdir(parents=True, exist_ok=True)
        for attempt in range(1, 1000):
            run = base if attempt == 1 else f"{base}_{attempt}"
            try:
                fd = os.open(part_path(log_dir, run, 0), _OPEN_FLAGS, 0o644)
            except FileExistsError:
                continue
            return cls(log_dir, run, fd, header, max_bytes, start)
        raise FileExistsError(f"{log_dir}: too many runs named {base}")

    @property
    def path(self) -> Path:
        """The file being written now."""
        return self.paths[-1]

    def cycle(self, record: Mapping[str, Any]) -> None:
        """Log one control cycle (any fields but ``kind``)."""
        self._record("cycles", "cycle", record)

    def raw(self, direction: str, line: bytes, t_host: float) -> None:
        """Log a line received (``"rx"``) or sent (``"tx"``) at host time ``t_host`` (s)."""
        if direction not in ("rx", "tx"):
            raise ValueError(f"direction must be 'rx' or 'tx', got {direction!r}")
        self._record("raws", "raw", {"dir": direction, "t_host": t_host, "line": line})

    def event(self, name: str, **fields: Any) -> None:
        """Log an event ``name`` (``"handshake"``, ``"reconnect"``, ...) with its fields."""
        self._record("events", "event", {"name": name, **fields})

    @property
    def empty(self) -> bool:
        """True while nothing but the header has been logged (no cycle, raw line or event)."""
        return not any(self._counts.values())

    def close(self, discard_empty: bool = False) -> None:
        """Write the ``end`` record and close the file; a second call does nothing. With
        ``discard_empty``, a log that holds nothing but its header is removed instead."""
        with self._lock:
            if self._fd is None:
                return
            if discard_empty and self.empty:
                os.close(self._fd)
                self._fd = None
                os.unlink(self.path)
                return
            self._write(encode_record({"kind": "end", **self._counts}))
            os.fsync(self._fd)
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        """Close; a run that failed before it logged anything leaves no file behind."""
        self.close(discard_empty=exc_type is not None)

    def _record(self, counter: str, kind: str, fields: Mapping[str, Any]) -> None:
        if "kind" in fields:
            raise ValueError(f"a {kind} record cannot set 'kind' itself")
        data = encode_record({"kind": kind, **fields})
        with self._lock:
            if self._fd is None:
                raise ValueError(f"field log {self.path} is closed")
            if self._size + len(data) > self._max_bytes and self._size > self._header_size:
                self._rotate()
            self._write(data)
            self._counts[counter] += 1

    def _rotate(self) -> None:
        """Close the current file and continue the run in the next part (lock held)."""
        os.fsync(self._fd)
        os.close(self._fd)
        self._fd = None
        part = len(self.paths)
        path = part_path(self.log_dir, self.run, part)
        self._fd = os.open(path, _OPEN_FLAGS, 0o644)
        self.paths.append(path)
        self._size = 0
        self._write_header(part)

    def _write_header(self, part: int) -> None:
        fields: dict[str, Any] = {"kind": "header", "format": FORMAT,
                                  "format_version": FORMAT_VERSION, "run": self.run, "part": part}
        if part:
            fields["continues"] = self.paths[-2].name
        self._write(encode_record({**fields, **self._header}))
        self._header_size = self._size

    def _write(self, data: bytes) -> None:
        """All of ``data`` to the file, however many ``os.write`` calls it takes."""
        view = memoryview(data)
        while view:
            view = view[os.write(self._fd, view):]
        self._size += len(data)


@dataclasses.dataclass(frozen=True, slots=True)
class RawLine:
    """A line of the serial link as the log recorded it."""

    direction: str         # "rx" (from the firmware) or "tx" (to it)
    line: bytes            # the bytes as received or sent
    t_host: float | None   # host time, s


@dataclasses.dataclass(frozen=True, slots=True)
class LogProblem:
    """Something wrong in a log file, at a line (1-based)."""

    file: Path
    line: int
    message: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line}: {self.message}"


@dataclasses.dataclass(frozen=True, slots=True)
class LogContents:
    """A whole run as read back from its files."""

    files: list[Path]              # the run's files in order
    headers: list[dict[str, Any]]  # the header of each file
    records: list[dict[str, Any]]  # every record of every file, in order, headers included
    cycles: list[dict[str, Any]]   # the cycle records, without their "kind"
    raws: list[RawLine]
    events: list[dict[str, Any]]   # the event records, without their "kind"
    truncated: bool                # the last line was cut short (the writer was killed)
    complete: bool                 # the run ends with its "end" record (closed cleanly)
    problems: list[LogProblem]     # corrupt lines, a truncated end, missing parts, ...

    @property
    def header(self) -> dict[str, Any]:
        """The run's header (that of its first file); empty if none could be read."""
        return self.headers[0] if self.headers else {}


class MemoryLog:
    """A run's log kept in memory, with the writer's interface (:meth:`cycle`, :meth:`raw`,
    :meth:`event`, :meth:`close`): its records are what :func:`read_log` would give back from
    the file (floats rounded, tuples as lists), and each is passed on to ``file``, a
    :class:`FieldLog`, if one is given. For runs in simulated time that need no disk."""

    def __init__(self, header: Mapping[str, Any], file: FieldLog | None = None) -> None:
        self.file = file
        self._header = {"kind": "header", "format": FORMAT, "format_version": FORMAT_VERSION,
                        **plain(header, "header")}
        self._records: list[dict[str, Any]] = [self._header]
        self._cycles: list[dict[str, Any]] = []
        self._events: list[dict[str, Any]] = []
        self._raws: list[RawLine] = []

    def cycle(self, record: Mapping[str, Any]) -> None:
        """Keep one control cycle (any fields but ``kind``)."""
        kept = plain(record, "cycle")
        self._cycles.append(kept)
        self._records.append({"kind": "cycle", **kept})
        if self.file is not None:
            self.file.cycle(record)

    def raw(self, direction: str, line: bytes, t_host: float) -> None:
        """Keep a line received (``"rx"``) or sent (``"tx"``) at host time ``t_host`` (s)."""
        self._raws.append(RawLine(direction, bytes(line), plain(t_host)))
        if self.file is not None:
            self.file.raw(direction, line, t_host)

    def event(self, name: str, **fields: Any) -> None:
        """Keep an event ``name`` with its fields."""
        kept = plain({"name": name, **fields}, "event")
        self._events.append(kept)
        self._records.append({"kind": "event", **kept})
        if self.file is not None:
            self.file.event(name, **fields)

    def close(self) -> None:
        """Close the file, if any."""
        if self.file is not None:
            self.file.close()

    def contents(self) -> LogContents:
        """The run so far, as :func:`read_log` gives a closed run back (raws not among the
        records)."""
        return LogContents(files=[] if self.file is None else list(self.file.paths),
                           headers=[self._header], records=list(self._records),
                           cycles=list(self._cycles), raws=list(self._raws),
                           events=list(self._events), truncated=False, complete=True,
                           problems=[])


def run_files(path: str | Path) -> list[Path]:
    """The files of the run that ``path`` (any of its files) belongs to, in order."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such log file")
    if path.is_dir():
        runs = sorted(path.glob("ugv-*.jsonl"))
        hint = f" (the newest run there: {runs[-1]})" if runs else " (it holds no ugv-*.jsonl)"
        raise IsADirectoryError(f"{path}: a directory, not a log file: give one of its "
                                f"ugv-*.jsonl files{hint}")
    match = _FILE_NAME.match(path.name)
    if match is None:
        return [path]
    run = match.group("run")
    parts = {}
    for candidate in path.parent.glob(f"{run}.*jsonl"):
        found = _FILE_NAME.match(candidate.name)
        if found and found.group("run") == run:
            parts[int(found.group("part") or 0)] = candidate
    return [parts[k] for k in sorted(parts)]


def read_log(path: str | Path) -> LogContents:
    """Read a run's log, all its parts, from any of its files.

    Never raises on the contents: a truncated last line sets ``truncated`` and is reported;
    a corrupt line elsewhere is skipped and reported in ``problems`` with its line number.
    Raises FileNotFoundError if ``path`` does not exist, IsADirectoryError for a directory.
    """
    files = run_files(path)
    reader = _Reader()
    for index, file in enumerate(files):
        reader.read_file(file, index, last=index == len(files) - 1)
    records = reader.records
    return LogContents(
        files=files,
        headers=[r for r in records if r["kind"] == "header"],
        records=records,
        cycles=_without_kind(records, "cycle"),
        raws=reader.raws,
        events=_without_kind(records, "event"),
        truncated=reader.truncated,
        complete=bool(records) and records[-1]["kind"] == "end",
        problems=reader.problems,
    )


class _Reader:
    """Accumulates the records and problems of a run's files, one file after the other."""

    def __init__(self) -> None:
        self.records: list[dict[str, Any]] = []
        self.raws: list[RawLine] = []
        self.problems: list[LogProblem] = []
        self.truncated = False

    def read_file(self, file: Path, index: int, last: bool) -> None:
        lines = file.read_bytes().split(b"\n")
        tail = lines.pop()  # b"" when the file ends with its newline
        for number, line in enumerate(lines, start=1):
            self._line(file, index, number, line)
        if not tail:
            return
        number = len(lines) + 1
        if _parse(tail)[0] is not None:
            self._line(file, index, number, tail)
            self._problem(file, number, "the last line lacks its newline (record kept)")
        elif last:
            self.truncated = True
            self._problem(file, number, f"truncated last line ({len(tail)} bytes) ignored:"
                                        " the writer stopped in the middle of it")
        else:
            self._problem(file, number, "line cut off at the end of a file the run continues")

    def _line(self, file: Path, index: int, number: int, line: bytes) -> None:
        record, problem = _parse(line)
        if record is None:
            self._problem(file, number, problem)
            return
        kind = record["kind"]
        if number == 1 and kind != "header":
            self._problem(file, number, "the file does not start with a header")
        if kind == "header":
            for header_problem in _header_problems(record, index):
                self._problem(file, number, header_problem)
        elif kind == "raw":
            raw = _raw_line(record)
            if raw is None:
                self._problem(file, number, "raw record without a valid dir and line")
                return
            self.raws.append(raw)
        self.records.append(record)

    def _problem(self, file: Path, number: int, message: str) -> None:
        self.problems.append(LogProblem(file, number, message))


def _parse(line: bytes) -> tuple[dict[str, Any] | None, str]:
    """A record from one line, or None and the reason it is not one."""
    try:
        record = json.loads(line)
    except (ValueError, UnicodeDecodeError) as exc:
        return None, f"not a JSON record: {exc}"
    if not isinstance(record, dict) or not isinstance(record.get("kind"), str):
        return None, "not a JSON object with a string 'kind'"
    return record, ""


def _header_problems(header: dict[str, Any], index: int) -> list[str]:
    """What is wrong with the header of the ``index``-th file of a run."""
    problems = []
    if header.get("format") != FORMAT:
        problems.append(f"header format is {header.get('format')!r}, not {FORMAT!r}")
    version = header.get("format_version")
    if not isinstance(version, int) or version > FORMAT_VERSION:
        problems.append(f"format_version {version!r}: this reader knows {FORMAT_VERSION}")
    if header.get("part") != index:
        problems.append(f"header says part {header.get('part')!r} but this is file {index}"
                        " of the run (a part missing?)")
    return problems


def _raw_line(record: dict[str, Any]) -> RawLine | None:
    """The RawLine of a raw record, or None if it is malformed."""
    line, direction, t_host = record.get("line"), record.get("dir"), record.get("t_host")
    if not isinstance(line, str) or direction not in ("rx", "tx"):
        return None
    try:
        data = line.encode("latin-1")
    except UnicodeEncodeError:
        return None
    return RawLine(direction, data, t_host if isinstance(t_host, int | float) else None)


def _without_kind(records: list[dict[str, Any]], kind: str) -> list[dict[str, Any]]:
    """The records of one kind, each without its "kind" key."""
    return [{k: v for k, v in r.items() if k != "kind"} for r in records if r["kind"] == kind]
