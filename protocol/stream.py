"""A sans-IO streaming reader: bytes in, messages and error counts out.

Feed it whatever chunks a port returns; it splits lines on LF, strips one CR before the LF,
decodes each line and keeps a counter per outcome. No port is involved, so tests feed fragments
directly and the firmware emulator, the controller and `ugv monitor` all share it.
"""

from collections import Counter
from dataclasses import dataclass

from protocol.codec import MAX_LINE_BYTES, decode
from protocol.errors import ProtocolError, Reason
from protocol.messages import Message

OK = "ok"
EMPTY = "empty"
"""Counter keys besides the Reason values: decoded messages and empty lines (ignored)."""

CRLF = "crlf"
"""Counter of lines that ended in CR LF (accepted; counted so a misconfigured terminal shows)."""


@dataclass(frozen=True, slots=True)
class Received:
    """One terminated line and its outcome: a message, an error, or neither (empty line)."""

    line: bytes
    message: Message | None
    error: ProtocolError | None


class StreamDecoder:
    """Splits a byte stream into lines and decodes them.

    ``accept``: the type letters this receiver expects (e.g. those the firmware sends); a valid
    message of another type is counted as Reason.DIRECTION and not returned. Overlong lines are
    discarded up to the next LF without being held in memory.
    """

    def __init__(self, accept: frozenset[str] | None = None) -> None:
        self.accept = accept
        self.counters: Counter[str] = Counter()
        self._buffer = bytearray()
        self._discarding = False

    @property
    def bad_lines(self) -> int:
        """Lines rejected for any reason so far."""
        return sum(n for key, n in self.counters.items() if key not in (OK, EMPTY, CRLF))

    @property
    def lines(self) -> int:
        """Terminated lines seen so far (every LF fed)."""
        return self.counters[OK] + self.counters[EMPTY] + self.bad_lines

    def feed(self, data: bytes) -> list[Received]:
        """Take a chunk of bytes; return one Received per line it completed, in order."""
        out: list[Received] = []
        start = 0
        while True:
            end = data.find(b"\n", start)
            if end < 0:
                self._hold(data[start:])
                return out
            if self._discarding:
                self._discarding = False
                self._buffer.clear()
                out.append(self._count_error(b"", ProtocolError(Reason.OVERLONG, "discarded")))
            else:
                self._buffer += data[start:end]
                line = bytes(self._buffer)
                self._buffer.clear()
                out.append(self._decode_line(line))
            start = end + 1

    def _hold(self, tail: bytes) -> None:
        if self._discarding:
            return
        self._buffer += tail
        if len(self._buffer) > MAX_LINE_BYTES:
            self._buffer.clear()
            self._discarding = True

    def _decode_line(self, line: bytes) -> Received:
        if line.endswith(b"\r"):
            line = line[:-1]
            self.counters[CRLF] += 1
        if not line:
            self.counters[EMPTY] += 1
            return Received(line, None, None)
        try:
            msg = decode(line)
        except ProtocolError as error:
            return self._count_error(line, error)
        if self.accept is not None and line[1:2].decode() not in self.accept:
            return self._count_error(line, ProtocolError(Reason.DIRECTION, f"{type(msg).__name__}"))
        self.counters[OK] += 1
        return Received(line, msg, None)

    def _count_error(self, line: bytes, error: ProtocolError) -> Received:
        self.counters[error.reason.value] += 1
        return Received(line, None, error)
