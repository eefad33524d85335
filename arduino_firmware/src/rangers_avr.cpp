// HC-SR04 rangers: the trigger pulse and the echo timestamps. Only the ranger being measured
// has its pin enabled in the pin-change mask, and its ISR records micros() at each edge (4 us
// resolution, 0.7 mm); nothing busy-waits on an echo. ranger_logic.cpp decides the rest.
#include <Arduino.h>

#include "board_pins.h"
#include "devices_avr.h"

namespace ranger_pins {

namespace {

struct Capture {
    uint8_t mask;       // PCINT/PIN bit of the armed echo line, 0 if none
    uint8_t last;       // its level at the previous interrupt
    uint8_t edges;      // edges since the trigger
    rangers::Echo echo;
};

volatile Capture capture;

// The body of a group's pin-change ISR: `pins` is its port read at entry, `pcmsk` its mask
// register. Only the armed line is enabled, so an interrupt of this group is that line's.
__attribute__((always_inline)) inline void on_echo_change(uint8_t pins, volatile uint8_t& pcmsk) {
    const uint8_t level = pins & capture.mask;
    if (level == capture.last) return;
    capture.last = level;
    // An echo is a rise, then a fall: anything else (a fall first, a third edge) is a floating
    // or noisy line. Stop listening to it until the next trigger.
    if (++capture.edges > rangers::ECHO_EDGES || (capture.edges == 1) != (level != 0)) {
        capture.echo.noisy = true;
        pcmsk = 0;
        return;
    }
    const uint32_t now = micros();
    if (level) {
        capture.echo.rose = true;
        capture.echo.rise_us = now;
    } else {
        capture.echo.fell = true;
        capture.echo.fall_us = now;
    }
}

static_assert(sizeof PIN_TRIG == rangers::COUNT && sizeof PIN_ECHO == rangers::COUNT &&
                  sizeof ECHO_PCINT_BIT == rangers::COUNT,
              "board_pins.h: one trigger, echo and PCINT bit per ranger");

}  // namespace

void begin() {
    for (uint8_t i = 0; i < rangers::COUNT; ++i) {
        digitalWrite(PIN_TRIG[i], LOW);
        pinMode(PIN_TRIG[i], OUTPUT);
        // The HC-SR04 drives its echo line; an external 10 kOhm pull-down (README.md) holds an
        // unplugged one low, and the ISR gives up on a line that toggles (floating).
        pinMode(PIN_ECHO[i], INPUT);
    }
    UGV_ECHO_PCMSK = 0;
    PCIFR = _BV(UGV_ECHO_PCIE);
    PCICR |= _BV(UGV_ECHO_PCIE);
#ifdef UGV_ECHO2_PCINT_VECT
    UGV_ECHO2_PCMSK = 0;
    PCIFR = _BV(UGV_ECHO2_PCIE);
    PCICR |= _BV(UGV_ECHO2_PCIE);
#endif
}

bool echo_high(uint8_t i) { return digitalRead(PIN_ECHO[i]) == HIGH; }

void trigger(uint8_t i) {
    const uint8_t mask = static_cast<uint8_t>(1u << ECHO_PCINT_BIT[i]);
    noInterrupts();
#ifdef UGV_ECHO2_PCINT_VECT
    // Two groups: arm the line in its own, silence the other, and drop a change either flagged
    // before (it belongs to the line armed until now, and the same bit of the other port would
    // read as this line's edge).
    const bool second = i >= ECHO2_FIRST;
    UGV_ECHO_PCMSK = second ? 0 : mask;
    UGV_ECHO2_PCMSK = second ? mask : 0;
    PCIFR = _BV(UGV_ECHO_PCIE) | _BV(UGV_ECHO2_PCIE);
    capture.mask = mask;
    capture.last = (second ? UGV_ECHO2_PIN_REG : UGV_ECHO_PIN_REG) & mask;
#else
    UGV_ECHO_PCMSK = mask;
    capture.mask = mask;
    capture.last = UGV_ECHO_PIN_REG & mask;
#endif
    capture.edges = 0;
    capture.echo.rose = false;
    capture.echo.fell = false;
    // Low when the sweep looked a moment ago, high now: no HC-SR04 answers before its trigger.
    capture.echo.noisy = capture.last != 0;
    interrupts();
    // The 10 us trigger pulse (HC-SR04 datasheet minimum) is the only wait in this module.
    digitalWrite(PIN_TRIG[i], HIGH);
    delayMicroseconds(10);
    digitalWrite(PIN_TRIG[i], LOW);
}

rangers::Echo take_edges() {
    rangers::Echo e;
    noInterrupts();
    e.rose = capture.echo.rose;
    e.fell = capture.echo.fell;
    e.rise_us = capture.echo.rise_us;
    e.fall_us = capture.echo.fall_us;
    e.noisy = capture.echo.noisy;
    capture.echo.rose = false;
    capture.echo.fell = false;
    capture.echo.noisy = false;
    interrupts();
    return e;
}

}  // namespace ranger_pins

ISR(UGV_ECHO_PCINT_VECT) { ranger_pins::on_echo_change(UGV_ECHO_PIN_REG, UGV_ECHO_PCMSK); }
#ifdef UGV_ECHO2_PCINT_VECT
ISR(UGV_ECHO2_PCINT_VECT) { ranger_pins::on_echo_change(UGV_ECHO2_PIN_REG, UGV_ECHO2_PCMSK); }
#endif
