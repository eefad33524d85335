"""The two message sets: the base set is byte for byte what it was (hash EA40); the side
ranger set is the base table with R appended (hash 85D8, which the firmware hard-codes);
R round-trips in its set and is an unknown type to the base set."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_properties import field_values

from protocol import (
    BASE,
    MESSAGE_SET,
    MESSAGE_SET_HASH,
    WITH_SIDE_RANGERS,
    Hello,
    ProtocolError,
    Reason,
    Sender,
    SensorFrame,
    SideRanges,
    StreamDecoder,
    codec_for,
    decode,
    encode,
)
from protocol.crc import crc16
from protocol.messages import SEQ, MessageSpec, message_set_signature, spec_of
from protocol.vectors import describe

SIDE = codec_for(WITH_SIDE_RANGERS)
R_SIGNATURE = ";R=t_ms:u0..4294967295,side_left_mm:o20..4000,side_right_mm:o20..4000"


def test_base_set_is_unchanged() -> None:
    assert BASE.hash == MESSAGE_SET_HASH == 0xEA40
    assert BASE.specs == MESSAGE_SET
    assert BASE.signature == message_set_signature()
    assert [spec.type for spec in BASE.specs] == list("HSPEVMXIC")
    frame = SensorFrame(100, 60000, 850, 1200, None, 1234, 15000, -14800, 0)
    assert encode(frame) == b"$S,100,60000,850,1200,-,1234,15000,-14800,00*16A4\n"


def test_side_set_is_the_base_with_r_appended_and_hashes_to_85d8() -> None:
    assert WITH_SIDE_RANGERS.specs[:-1] == BASE.specs
    assert WITH_SIDE_RANGERS.specs[-1].type == "R"
    assert WITH_SIDE_RANGERS.signature == BASE.signature + R_SIGNATURE
    assert WITH_SIDE_RANGERS.hash == crc16(WITH_SIDE_RANGERS.signature.encode("ascii")) == 0x85D8
    assert WITH_SIDE_RANGERS.types_sent_by(Sender.FIRMWARE) == frozenset("HSPER")
    assert WITH_SIDE_RANGERS.types_sent_by(Sender.HOST) == BASE.types_sent_by(Sender.HOST)


def test_r_line_byte_exact_and_back() -> None:
    msg = SideRanges(7, 60000, 500, None)
    line = SIDE.encode(msg)
    body = b"R,7,60000,500,-"
    assert line == b"$%s*%04X\n" % (body, crc16(body))
    assert SIDE.decode(line[:-1]) == msg
    assert describe(msg) == "R seq=7 t_ms=60000 side_left_mm=500 side_right_mm=-"


def test_base_codec_rejects_r_both_ways() -> None:
    line = SIDE.encode(SideRanges(1, 20, 20, 4000))
    with pytest.raises(ProtocolError) as caught:
        decode(line[:-1])
    assert caught.value.reason is Reason.UNKNOWN_TYPE
    with pytest.raises(ProtocolError) as caught:
        encode(SideRanges(1, 20, 20, 4000))
    assert caught.value.reason is Reason.UNKNOWN_TYPE


def test_base_stream_counts_r_as_a_bad_line_and_the_side_stream_takes_it() -> None:
    frame = SensorFrame(2, 20, None, 300, None, None, 0, 0, 1)
    data = SIDE.encode(SideRanges(1, 20, 450, None)) + encode(frame)
    base = StreamDecoder(accept=BASE.types_sent_by(Sender.FIRMWARE))
    assert [r.message for r in base.feed(data)] == [None, frame]
    assert base.bad_lines == 1 and base.counters[Reason.UNKNOWN_TYPE.value] == 1
    side = StreamDecoder(accept=WITH_SIDE_RANGERS.types_sent_by(Sender.FIRMWARE),
                         messages=WITH_SIDE_RANGERS)
    assert [r.message for r in side.feed(data)] == [SideRanges(1, 20, 450, None), frame]
    assert side.bad_lines == 0


@pytest.mark.parametrize("text,reason", [
    ("R,1,20,19,-", Reason.FIELD), ("R,1,20,-,4001", Reason.FIELD),
    ("R,1,20,-", Reason.FIELD_COUNT), ("R,1,-,30,30", Reason.FIELD)])
def test_side_codec_rejects_bad_r_fields(text: str, reason: Reason) -> None:
    body = text.encode("ascii")
    with pytest.raises(ProtocolError) as caught:
        SIDE.decode(b"$%s*%04X" % (body, crc16(body)))
    assert caught.value.reason is reason


def test_spec_of_finds_each_class_in_its_set() -> None:
    assert spec_of(SideRanges).type == "R" and spec_of(Hello).type == "H"
    with pytest.raises(KeyError):
        spec_of(int)


def _messages(spec: MessageSpec) -> st.SearchStrategy:
    return st.builds(spec.cls, field_values(SEQ), *(field_values(f) for f in spec.fields))


ANY_SIDE_SET_MESSAGE = st.one_of(*(_messages(spec) for spec in WITH_SIDE_RANGERS.specs))


@settings(max_examples=1000)
@given(ANY_SIDE_SET_MESSAGE)
def test_side_set_round_trip_and_base_lines_unchanged(msg) -> None:
    line = SIDE.encode(msg)
    assert len(line) <= 80 and SIDE.decode(line[:-1]) == msg
    if not isinstance(msg, SideRanges):
        assert line == encode(msg)  # every base message is spelt the same in both sets


def test_the_spec_example_of_r_decodes() -> None:
    assert SIDE.decode(b"$R,99,60000,480,-*4B1A") == SideRanges(99, 60000, 480, None)
