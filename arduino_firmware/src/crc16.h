// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final XOR), the integrity
// check of every protocol line. Check value: crc16("123456789") == 0x29B1.
#pragma once

#include <stddef.h>
#include <stdint.h>

namespace crc16 {

constexpr uint16_t INIT = 0xFFFF;

// One byte into the register. Byte-wise form of the bit loop in SPEC.md section 1 (the same
// polynomial folded four and twelve bits at a time); the native tests check both agree.
inline uint16_t update(uint16_t crc, uint8_t byte) {
    uint8_t x = static_cast<uint8_t>((crc >> 8) ^ byte);
    x ^= static_cast<uint8_t>(x >> 4);
    return static_cast<uint16_t>((crc << 8) ^ (static_cast<uint16_t>(x) << 12) ^
                                 (static_cast<uint16_t>(x) << 5) ^ x);
}

uint16_t compute(const char* data, size_t n);

}  // namespace crc16
