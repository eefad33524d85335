"""One direction of the serial cable in simulated time: byte timing at the baud rate, faults.

Sans-IO: bytes go in with the simulated time they were sent, and come out at the time their
last bit has crossed the wire. 8N1 framing: a byte takes 10 bit times (86.8 µs at 115200 baud).
Faults (all drawn from the wire's own seeded generator, so a seed replays exactly):
byte drops, single-bit flips, garbage bursts inserted before a chunk, and an added latency
with uniform jitter. The line never reorders bytes: a later chunk never overtakes an earlier one.
"""

import math
import random
from collections import deque
from dataclasses import dataclass, field

BITS_PER_BYTE = 10  # start bit, 8 data bits, stop bit


@dataclass(frozen=True, slots=True)
class WireFaults:
    """Fault rates of one direction.

    drop: probability that a byte is lost (0..1). flip: probability that a byte has one bit
    inverted (0..1). garbage: probability that a burst of 1..16 random bytes is inserted before
    a sent chunk (0..1). latency_s: added delay, seconds (0..5). jitter_s: extra uniform delay
    0..jitter_s, seconds (0..5).
    """

    drop: float = 0.0
    flip: float = 0.0
    garbage: float = 0.0
    latency_s: float = 0.0
    jitter_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("drop", "flip", "garbage"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"wire fault {name}={value} must be a probability in 0..1")
        for name in ("latency_s", "jitter_s"):
            value = getattr(self, name)
            if not 0.0 <= value <= 5.0:
                raise ValueError(f"wire fault {name}={value} must be 0..5 seconds")


@dataclass(frozen=True, slots=True)
class Release:
    """Bytes that reached the far end; ``t_s``: when their last byte's stop bit arrived, s."""

    t_s: float
    data: bytes


@dataclass
class WireCounters:
    """What the faults did, for the trace."""

    bytes_sent: int = 0
    bytes_dropped: int = 0
    bits_flipped: int = 0
    garbage_bursts: int = 0
    garbage_bytes: int = 0


@dataclass
class Wire:
    """One direction of the link at ``baud`` bit/s."""

    baud: int
    faults: WireFaults = field(default_factory=WireFaults)
    seed: int = 0
    counters: WireCounters = field(default_factory=WireCounters)

    def __post_init__(self) -> None:
        self.byte_time_s = BITS_PER_BYTE / self.baud
        self._rng = random.Random(self.seed)
        self._pending: deque[tuple[float, bytearray]] = deque()  # (first byte's end time, bytes)
        self._busy_until = 0.0
        self._ends_at_line_end = True  # what crossed so far ends with LF (or nothing crossed)

    def send(self, data: bytes, t_s: float) -> bool:
        """Put ``data`` on the wire at simulated time ``t_s`` (seconds).

        True when these bytes crossed unaltered after a line end, so that a receiver reads
        this chunk as the lines it was (a lock-step peer can answer it).
        """
        sent = self._corrupt(data)
        intact = sent == data and self._ends_at_line_end
        if not sent:
            return False
        self._ends_at_line_end = sent.endswith(b"\n")
        data = sent
        f = self.faults
        start = t_s + f.latency_s + (self._rng.uniform(0.0, f.jitter_s) if f.jitter_s else 0.0)
        start = max(start, self._busy_until)
        self._busy_until = start + len(data) * self.byte_time_s
        self._pending.append((start + self.byte_time_s, bytearray(data)))
        return intact

    @property
    def idle_at_s(self) -> float:
        """Simulated time at which the last byte sent so far has arrived, seconds."""
        return self._busy_until

    def time_of_next(self, stops: bytes) -> float | None:
        """Simulated time at which the next of the bytes ``stops`` (e.g. b"\\r\\n") pending on
        the wire arrives, None if none is pending."""
        for first_end, chunk in self._pending:
            first = -1
            for stop in stops:
                i = chunk.find(stop)
                if i >= 0 and (first < 0 or i < first):
                    first = i
            if first >= 0:
                return first_end + first * self.byte_time_s
        return None

    def next_arrival(self) -> float | None:
        """Simulated time at which the next pending byte arrives, None if the wire is idle."""
        return self._pending[0][0] if self._pending else None

    def take(self, t_s: float) -> bytes:
        """All bytes that have arrived by simulated time ``t_s``, in order."""
        return b"".join(release.data for release in self.take_releases(t_s))

    def take_releases(self, t_s: float) -> list[Release]:
        """The bytes that have arrived by simulated time ``t_s`` (inf: all in flight), in order,
        a Release per sent chunk (or the part of it that has arrived)."""
        out: list[Release] = []
        eps = self.byte_time_s * 1e-6
        while self._pending:
            first_end, chunk = self._pending[0]
            if t_s == math.inf:
                n = len(chunk)
            elif t_s + eps >= first_end:
                n = int((t_s - first_end + eps) / self.byte_time_s) + 1
            else:
                break
            if n >= len(chunk):
                self._pending.popleft()
                out.append(Release(first_end + (len(chunk) - 1) * self.byte_time_s, bytes(chunk)))
            else:
                out.append(Release(first_end + (n - 1) * self.byte_time_s, bytes(chunk[:n])))
                del chunk[:n]
                self._pending[0] = (first_end + n * self.byte_time_s, chunk)
                break
        return out

    def clear(self) -> None:
        """Drop everything in flight (the cable was pulled)."""
        self._pending.clear()

    def _corrupt(self, data: bytes) -> bytes:
        f = self.faults
        self.counters.bytes_sent += len(data)
        if not (f.drop or f.flip or f.garbage):
            return data
        rng = self._rng
        out = bytearray()
        if f.garbage and rng.random() < f.garbage:
            burst = bytes(rng.randrange(256) for _ in range(rng.randint(1, 16)))
            out += burst
            self.counters.garbage_bursts += 1
            self.counters.garbage_bytes += len(burst)
        for byte in data:
            if f.drop and rng.random() < f.drop:
                self.counters.bytes_dropped += 1
                continue
            if f.flip and rng.random() < f.flip:
                byte ^= 1 << rng.randrange(8)
                self.counters.bits_flipped += 1
            out.append(byte)
        return bytes(out)
