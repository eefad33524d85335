"""The streaming reader on the cases a serial line really produces."""

from protocol import Motor, Ping, Reason, StreamDecoder, encode, types_sent_by
from protocol.messages import Sender
from protocol.stream import CRLF, EMPTY, OK

PING = encode(Ping(7, 42))


def test_byte_at_a_time() -> None:
    reader = StreamDecoder()
    out = [r for byte in PING * 3 for r in reader.feed(bytes([byte]))]
    assert [r.message for r in out] == [Ping(7, 42)] * 3


def test_crlf_is_accepted_and_counted_lone_cr_is_not() -> None:
    reader = StreamDecoder()
    out = reader.feed(PING[:-1] + b"\r\n" + PING[:-1] + b"\r" + PING)
    assert out[0].message == Ping(7, 42)
    assert out[1].error.reason is Reason.CONTROL
    assert reader.counters[CRLF] == 1 and reader.counters[OK] == 1


def test_empty_lines_are_ignored() -> None:
    reader = StreamDecoder()
    out = reader.feed(b"\n\r\n" + PING + b"\n")
    assert [r.message for r in out] == [None, None, Ping(7, 42), None]
    assert reader.counters[EMPTY] == 3 and reader.bad_lines == 0


def test_overlong_line_is_discarded_up_to_next_newline_without_growing() -> None:
    reader = StreamDecoder()
    out = reader.feed(b"$" + b"A" * 500)
    out += reader.feed(b"B" * 5000)
    assert out == [] and len(reader._buffer) <= 81
    out += reader.feed(b"tail\n" + PING)
    assert out[0].error.reason is Reason.OVERLONG
    assert out[1].message == Ping(7, 42)
    assert reader.counters[Reason.OVERLONG.value] == 1 and reader.lines == 2


def test_line_of_exactly_the_limit_boundary() -> None:
    reader = StreamDecoder()
    out = reader.feed(b"x" * 79 + b"\n" + b"x" * 80 + b"\n" + b"x" * 79 + b"\r\n")
    assert [r.error.reason for r in out] == [Reason.FRAMING, Reason.OVERLONG, Reason.FRAMING]


def test_nul_and_garbage_then_valid() -> None:
    reader = StreamDecoder()
    out = reader.feed(b"\x00\x00\xff\xfe garbage\n" + PING)
    assert out[0].error.reason is Reason.NUL and out[1].message == Ping(7, 42)


def test_direction_filter_drops_echoed_commands() -> None:
    reader = StreamDecoder(accept=types_sent_by(Sender.FIRMWARE))
    out = reader.feed(encode(Motor(1, 0, 1500, 1500)))
    assert out[0].message is None and out[0].error.reason is Reason.DIRECTION
    assert reader.counters[Reason.DIRECTION.value] == 1
