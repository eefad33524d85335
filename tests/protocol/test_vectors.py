"""Every golden vector decodes to its expected message or reason; valid ones re-encode."""

import pytest

from protocol import MESSAGE_SET, ProtocolError, decode, encode
from protocol.crc import crc16, crc16_steps
from protocol.messages import MESSAGE_SET_HASH, message_set_signature
from protocol.vectors import describe, load_vectors, unescape

VECTORS = load_vectors()


def test_vector_file_is_big_enough_and_covers_every_type_and_reason() -> None:
    valid = [v for v in VECTORS if v.valid]
    invalid = [v for v in VECTORS if not v.valid]
    assert len(VECTORS) >= 40 and len(invalid) >= 20
    assert {v.expected.split()[0] for v in valid} == {spec.type for spec in MESSAGE_SET}
    reasons = {v.expected for v in invalid}
    assert reasons >= {"overlong", "nul", "non_ascii", "control_char", "framing", "crc",
                       "unknown_type", "field_count", "field"}


@pytest.mark.parametrize("vector", VECTORS, ids=lambda v: f"line{v.number}")
def test_vector(vector) -> None:
    if vector.valid:
        msg = decode(vector.line)
        assert describe(msg) == vector.expected
        assert encode(msg) == vector.line + b"\n"
    else:
        with pytest.raises(ProtocolError) as caught:
            decode(vector.line)
        assert caught.value.reason.value == vector.expected


def test_crc_check_value_and_worked_example() -> None:
    assert crc16(b"123456789") == 0x29B1
    assert crc16_steps(b"123456789")[-1][1] == 0x29B1
    assert [f"{crc:04X}" for _, crc in crc16_steps(b"I,7,42")] == [
        "381D", "4FB5", "4A9F", "9360", "A50D", "FE5E"]


def test_message_set_hash_is_the_documented_one() -> None:
    assert message_set_signature().startswith("v1;H=firmware:w1..16,")
    assert MESSAGE_SET_HASH == 0xEA40


def test_unescape() -> None:
    assert unescape(r"a\\b\t\r\n\x00\xFF") == b"a\\b\t\r\n\x00\xff"


def test_decode_accepts_str_and_rejects_non_ascii_str() -> None:
    assert describe(decode("$I,7,42*FE5E")) == "I seq=7 token=42"
    with pytest.raises(ProtocolError) as caught:
        decode("$I,7,42*FE5E\u00e9")
    assert caught.value.reason.value == "non_ascii"
