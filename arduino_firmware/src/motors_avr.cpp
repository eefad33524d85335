// Sabertooth 2x10 in R/C mode: two servo pulse trains from Timer1's hardware PWM, so the widths
// are exact (0.5 us steps) and no interrupt can jitter them. Hardware PWM keeps running if the
// loop hangs: the watchdog (main.cpp) then resets the board, whose boot path starts at 1500 us.
#include <Arduino.h>

#include "board_pins.h"
#include "devices_avr.h"

namespace motors {

namespace {
constexpr uint16_t TOP = 39999;  // (39999 + 1) * 0.5 us = 20 ms => 50 Hz
constexpr uint16_t MIN_US = 1000, MAX_US = 2000, IDLE_US = 1500;

// Fast PWM: the pin is high from BOTTOM through the compare match, i.e. OCR + 1 ticks.
inline uint16_t ticks(uint16_t us) {
    if (us < MIN_US) us = MIN_US;
    if (us > MAX_US) us = MAX_US;
    return static_cast<uint16_t>(2 * us - 1);
}
}  // namespace

void begin() {
    TCCR1B = 0;  // stop the timer while it is set up (the core configured it for analogWrite)
    TCCR1A = 0;
    TCNT1 = 0;
    ICR1 = TOP;
    OCR1A = ticks(IDLE_US);
    OCR1B = ticks(IDLE_US);
    // COM1A1/COM1B1: non-inverting; WGM13..11 = mode 14 (fast PWM, TOP = ICR1); CS11: clk/8.
    TCCR1A = _BV(COM1A1) | _BV(COM1B1) | _BV(WGM11);
    TCCR1B = _BV(WGM13) | _BV(WGM12) | _BV(CS11);
    pinMode(PIN_S1, OUTPUT);
    pinMode(PIN_S2, OUTPUT);
}

void set_pulses(uint16_t s1_us, uint16_t s2_us) {
    // OCR1x are double-buffered in this mode (updated at BOTTOM): no runt pulse.
    OCR1A = ticks(s1_us);
    OCR1B = ticks(s2_us);
}

}  // namespace motors
