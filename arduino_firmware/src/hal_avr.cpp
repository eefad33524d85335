#include "hal_avr.h"

#include <Arduino.h>

#include "boot_store_avr.h"
#include "devices_avr.h"

// A whole frame (72 bytes; with the side pair its R and S, 35 + 72 = 107 bytes) must fit the
// transmit buffer so write_line never waits; the Makefile and platformio.ini set
// SERIAL_TX_BUFFER_SIZE=128 for the core (its default is 64).
static_assert(SERIAL_TX_BUFFER_SIZE >= 128, "build the core with -DSERIAL_TX_BUFFER_SIZE=128");

namespace {

// The core's init() starts every timer for analogWrite(); the firmware uses Timer0 (millis,
// micros) and Timer1 (the pulses) only. The others get no clock: they draw nothing, and their
// pins stay plain I/O.
void stop_unused_timers() {
    TCCR2B = 0;
    TCCR2A = 0;
#if defined(TCCR5B)  // the Mega's Timers 3-5
    TCCR3B = 0;
    TCCR3A = 0;
    TCCR4B = 0;
    TCCR4A = 0;
    TCCR5B = 0;
    TCCR5A = 0;
#endif
}

}  // namespace

void AvrHal::begin() {
    motors::begin();  // first: the pulses are at 1500 us from the first period on
    stop_unused_timers();
    Serial.begin(115200);
    encoders::begin();
    ranger_pins::begin();
    compass::begin();
}

uint32_t AvrHal::millis() { return ::millis(); }
uint32_t AvrHal::micros() { return ::micros(); }

int16_t AvrHal::read_byte() { return static_cast<int16_t>(Serial.read()); }

bool AvrHal::write_line(const char* line, uint8_t n) {
    if (Serial.availableForWrite() < n) return false;
    Serial.write(reinterpret_cast<const uint8_t*>(line), n);
    return true;
}

void AvrHal::set_pulses(uint16_t s1_us, uint16_t s2_us) { motors::set_pulses(s1_us, s2_us); }
bool AvrHal::compass_start() { return compass::start(); }
bool AvrHal::compass_finish(uint16_t& bearing) { return compass::finish(bearing); }
bool AvrHal::compass_calibrate() { return compass::calibrate(); }
void AvrHal::encoder_totals(int32_t& left, int32_t& right, uint32_t& errors) {
    encoders::totals(left, right, errors);
}
void AvrHal::store_boot_count(uint16_t boot) { boot_store::store(boot); }
bool AvrHal::ranger_echo_high(uint8_t i) { return ranger_pins::echo_high(i); }
void AvrHal::ranger_trigger(uint8_t i) { ranger_pins::trigger(i); }
rangers::Echo AvrHal::ranger_take_edges() { return ranger_pins::take_edges(); }
