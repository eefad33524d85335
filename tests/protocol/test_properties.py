"""Property tests: round trips over every field range, and the stream reader on arbitrary bytes."""

import contextlib

from hypothesis import given, settings
from hypothesis import strategies as st

from protocol import MESSAGE_SET, ProtocolError, StreamDecoder, decode, encode
from protocol.fields import WORD_CHARS, FieldSpec, Kind
from protocol.messages import SEQ, MessageSpec
from protocol.stream import CRLF, EMPTY, OK


def field_values(field: FieldSpec) -> st.SearchStrategy:
    if field.kind is Kind.WORD:
        return st.text(alphabet=sorted(WORD_CHARS), min_size=field.lo, max_size=field.hi)
    values = st.integers(field.lo, field.hi)
    return st.none() | values if field.kind is Kind.OPTIONAL else values


def messages_of(spec: MessageSpec) -> st.SearchStrategy:
    return st.builds(spec.cls, field_values(SEQ), *(field_values(f) for f in spec.fields))


ANY_MESSAGE = st.one_of(*(messages_of(spec) for spec in MESSAGE_SET))


@settings(max_examples=2000)
@given(ANY_MESSAGE)
def test_encode_decode_round_trip(msg) -> None:
    line = encode(msg)
    assert line.endswith(b"\n") and len(line) <= 80 and line.count(b"\n") == 1
    assert decode(line[:-1]) == msg


@given(st.lists(ANY_MESSAGE, max_size=20), st.data())
def test_stream_of_valid_lines_in_any_chunking(msgs, data) -> None:
    stream = b"".join(encode(m) for m in msgs)
    cuts = sorted(data.draw(st.lists(st.integers(0, len(stream)), max_size=10)))
    reader = StreamDecoder()
    out = []
    for start, end in zip([0, *cuts], [*cuts, len(stream)], strict=True):
        out += reader.feed(stream[start:end])
    assert [r.message for r in out] == msgs
    assert reader.counters[OK] == len(msgs) and reader.bad_lines == 0


def _lines_completed(data: bytes) -> int:
    return data.count(b"\n")


@settings(max_examples=1000)
@given(st.lists(st.binary(max_size=200), max_size=8))
def test_random_bytes_never_raise_and_counters_add_up(chunks) -> None:
    reader = StreamDecoder()
    out = []
    for chunk in chunks:
        out += reader.feed(chunk)
    fed = b"".join(chunks)
    assert len(out) == _lines_completed(fed) == reader.lines
    assert reader.counters[OK] + reader.counters[EMPTY] + reader.bad_lines == reader.lines
    for received in out:
        if received.message is not None:
            # only validly framed lines yield messages: the same bytes re-encode exactly
            assert encode(received.message) == received.line + b"\n"
            assert received.error is None
    assert reader.counters[CRLF] <= reader.lines


@given(ANY_MESSAGE, st.binary(min_size=1, max_size=5), st.data())
def test_corrupted_valid_line_is_never_a_different_message(msg, junk, data) -> None:
    line = bytearray(encode(msg)[:-1])
    where = data.draw(st.integers(0, len(line) - 1))
    line[where:where + 1] = junk
    if bytes(line) == encode(msg)[:-1]:
        return
    try:
        decoded = decode(bytes(line))
    except ProtocolError:
        return
    # a CRC-16 collision is possible in principle; then the line must still be canonical
    assert encode(decoded) == bytes(line) + b"\n"


@given(st.binary(max_size=120))
def test_decode_raises_only_protocol_error(line) -> None:
    with contextlib.suppress(ProtocolError):
        decode(line)
