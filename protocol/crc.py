"""CRC-16/CCITT-FALSE, the integrity check of every line on the wire.

Width 16, polynomial 0x1021, initial value 0xFFFF, no input or output reflection, no final
XOR. Check value: ``crc16(b"123456789") == 0x29B1``. ``binascii.crc_hqx`` computes exactly
this CRC in C when started from 0xFFFF, so the hot path costs well under a microsecond.
"""

from binascii import crc_hqx

CRC_INIT = 0xFFFF
CRC_POLY = 0x1021


def crc16(data: bytes) -> int:
    """Return the CRC-16/CCITT-FALSE of ``data`` (0..65535)."""
    return crc_hqx(data, CRC_INIT)


def crc16_steps(data: bytes) -> list[tuple[int, int]]:
    """The CRC register after each byte, bit by bit in the spec's terms: ``[(byte, crc), ...]``.

    A slow, readable reference of the same CRC, used by the spec's worked example and the tests.
    """
    crc = CRC_INIT
    steps = []
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ CRC_POLY) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
        steps.append((byte, crc))
    return steps
