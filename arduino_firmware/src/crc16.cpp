#include "crc16.h"

namespace crc16 {

uint16_t compute(const char* data, size_t n) {
    uint16_t crc = INIT;
    for (size_t i = 0; i < n; ++i) crc = update(crc, static_cast<uint8_t>(data[i]));
    return crc;
}

}  // namespace crc16
