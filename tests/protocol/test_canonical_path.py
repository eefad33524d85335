"""The decoder's one-pattern path for canonical bodies gives what the field-by-field path
gives: the same message, or the same error, on canonical and non-canonical spellings alike."""

from hypothesis import given, settings
from hypothesis import strategies as st

from protocol import MESSAGE_SET, ProtocolError, decode
from protocol.codec import _decode_fields
from protocol.crc import crc16

SPELLINGS = st.sampled_from(["0", "00", "7", "07", "-0", "-7", "+7", "65535", "65536", "4000",
                             "4001", "19", "-", "--", "FF", "0F", "ff", "1FF", "2147483647",
                             "-2147483648", "2147483648", "ugv-fw", "1.0.0", "", "a b", "1_0"])


def outcome(call, text: str) -> object:
    try:
        return call(text)
    except ProtocolError as error:
        return (error.reason, str(error))


def line_of(body: str) -> bytes:
    raw = body.encode("ascii")
    return b"$%s*%04X" % (raw, crc16(raw))


@settings(max_examples=3000)
@given(st.sampled_from(MESSAGE_SET), st.data())
def test_fast_and_field_by_field_paths_agree(spec, data) -> None:
    count = len(spec.fields) + 1 + data.draw(st.sampled_from([0, 0, 0, -1, 1]))
    body = ",".join([spec.type, *data.draw(st.lists(SPELLINGS, min_size=count,
                                                    max_size=count))])
    if any(not 0x20 <= ord(c) < 0x7F for c in body) or len(body) > 70:
        return
    assert outcome(lambda _: decode(line_of(body)), body) == outcome(_decode_fields, body)


def test_a_frame_decodes_on_the_fast_path_to_its_fields() -> None:
    body = "S,12,34567,20,-,4000,3599,-2147483648,2147483647,0F"
    assert decode(line_of(body)) == _decode_fields(body)
    assert decode(line_of(body)).front_mm is None
