"""A sans-IO streaming reader: bytes in, messages and error counts out.

Feed it whatever chunks a port returns; it splits lines at every line end — LF, CR, or CR LF
(one line end, not two) —, decodes each line and keeps a counter per outcome. The result
depends only on the bytes, never on how they were chunked: the same bytes give the same lines
and the same counters. No port is involved, so tests feed fragments directly and the firmware
emulator, the controller and `ugv monitor` all share it.

Memory is bounded whatever the input: at most MAX_LINE_BYTES of a line are held; a longer line
is not copied at all, only skipped up to its line end and counted as overlong.
"""

import re
from collections import Counter
from dataclasses import dataclass

from protocol.codec import MAX_LINE_BYTES, codec_for
from protocol.errors import ProtocolError, Reason
from protocol.messages import BASE, Message, MessageSet

OK = "ok"
EMPTY = "empty"
"""Counter keys besides the Reason values: decoded messages and empty lines (ignored)."""

CRLF = "crlf"
"""Counter of line ends that were CR LF (accepted; counted so a terminal's setting shows)."""

_LINE_END = re.compile(rb"[\r\n]")
_CR, _LF = 0x0D, 0x0A


@dataclass(frozen=True, slots=True)
class Received:
    """One terminated line (without its line end) and its outcome: a message, an error, or
    neither (empty line)."""

    line: bytes
    message: Message | None
    error: ProtocolError | None


class StreamDecoder:
    """Splits a byte stream into lines and decodes them.

    ``accept``: the type letters this receiver expects (e.g. those the firmware sends); a valid
    message of another type is counted as Reason.DIRECTION and not returned. ``messages``: the
    message set the lines are decoded in (the base set unless given; a type it lacks is
    ``unknown_type``). Overlong lines are discarded up to the next line end without being held
    in memory.
    """

    def __init__(self, accept: frozenset[str] | None = None,
                 messages: MessageSet = BASE) -> None:
        self.accept = accept
        self.messages = messages
        self._decode = codec_for(messages).decode
        self.counters: Counter[str] = Counter()
        self._buffer = bytearray()  # the current line so far, at most MAX_LINE_BYTES
        self._discarding = False    # the current line is overlong: skip to its line end
        self._after_cr = False      # the last byte fed was a CR that ended a line
        self.discarded_bytes = 0
        """Bytes dropped because their line overflowed MAX_LINE_BYTES (a flood with no line
        end at all shows here at once, before any line is counted)."""

    @property
    def bad_lines(self) -> int:
        """Lines rejected for any reason so far."""
        return sum(n for key, n in self.counters.items() if key not in (OK, EMPTY, CRLF))

    @property
    def lines(self) -> int:
        """Terminated lines seen so far (one per line end: LF, CR or CR LF)."""
        return self.counters[OK] + self.counters[EMPTY] + self.bad_lines

    def feed(self, data: bytes) -> list[Received]:
        """Take a chunk of bytes; return one Received per line it completed, in order."""
        out: list[Received] = []
        start = 0
        while True:
            if self._after_cr and start < len(data):
                self._after_cr = False
                if data[start] == _LF:  # the LF of a CR LF: the line already ended at the CR
                    self.counters[CRLF] += 1
                    start += 1
            found = _LINE_END.search(data, start)
            if found is None:
                self._keep(data, start, len(data))
                return out
            end = found.start()
            if not self._buffer and not self._discarding and end - start <= MAX_LINE_BYTES:
                out.append(self._finish(bytes(data[start:end])))  # a whole line: no copying in
            else:
                self._keep(data, start, end)
                out.append(self._end_line())
            self._after_cr = data[end] == _CR
            start = end + 1

    def _keep(self, data: bytes, start: int, end: int) -> None:
        """Add ``data[start:end]`` to the current line, or, if it would not fit, drop the line."""
        if self._discarding:
            self.discarded_bytes += end - start
            return
        if start == end:
            return
        if len(self._buffer) + end - start > MAX_LINE_BYTES:
            self.discarded_bytes += len(self._buffer) + end - start
            self._buffer.clear()
            self._discarding = True
        else:
            self._buffer += data[start:end]

    def _end_line(self) -> Received:
        if self._discarding:
            self._discarding = False
            return self._count_error(b"", ProtocolError(Reason.OVERLONG, "discarded"))
        line = bytes(self._buffer)
        self._buffer.clear()
        return self._finish(line)

    def _finish(self, line: bytes) -> Received:
        """The outcome of one whole line (not overlong), counted."""
        if not line:
            self.counters[EMPTY] += 1
            return Received(line, None, None)
        try:
            msg = self._decode(line)
        except ProtocolError as error:
            return self._count_error(line, error)
        if self.accept is not None and line[1:2].decode() not in self.accept:
            return self._count_error(line, ProtocolError(Reason.DIRECTION, f"{type(msg).__name__}"))
        self.counters[OK] += 1
        return Received(line, msg, None)

    def _count_error(self, line: bytes, error: ProtocolError) -> Received:
        self.counters[error.reason.value] += 1
        return Received(line, None, error)
