// CMPS03 compass on I2C. The Wire timeout is armed so that a stuck or silent bus costs at most
// WIRE_TIMEOUT_US per wait loop instead of hanging; each call is one I2C transaction.
#include <Arduino.h>
#include <Wire.h>

#include "devices_avr.h"

namespace compass {

void begin() {
    Wire.begin();
    Wire.setClock(100000);  // the CMPS03 supports up to 100 kHz
    Wire.setWireTimeout(WIRE_TIMEOUT_US, true);
}

bool start() {
    Wire.beginTransmission(ADDRESS);
    Wire.write(REG_BEARING_HI);
    return Wire.endTransmission() == 0;
}

bool finish(uint16_t& bearing) {
    const uint8_t n = Wire.requestFrom(ADDRESS, static_cast<uint8_t>(2));
    if (n != 2) {
        while (Wire.available()) Wire.read();
        return false;
    }
    const uint8_t hi = static_cast<uint8_t>(Wire.read());
    const uint8_t lo = static_cast<uint8_t>(Wire.read());
    bearing = static_cast<uint16_t>((hi << 8) | lo);
    return true;
}

bool calibrate() {
    Wire.beginTransmission(ADDRESS);
    Wire.write(REG_CALIBRATE);
    Wire.write(static_cast<uint8_t>(255));
    return Wire.endTransmission() == 0;
}

}  // namespace compass
