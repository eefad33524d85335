// Two quadrature encoders, both channels decoded (x4) in ISRs with the table of quadrature.h.
// The ISR state lives in one struct; the 32-bit totals are copied with interrupts off.
#include <Arduino.h>
#include <util/atomic.h>

#include "board_pins.h"
#include "devices_avr.h"
#include "quadrature.h"

namespace encoders {

namespace {

struct Pin {
    volatile uint8_t* in;
    uint8_t mask;
};

struct IsrState {
    quadrature::State left;
    quadrature::State right;
    Pin left_a, left_b, right_a, right_b;
};

IsrState isr_state;  // touched by the ISRs below and, with interrupts off, by totals()

Pin pin(uint8_t arduino_pin) {
    return Pin{portInputRegister(digitalPinToPort(arduino_pin)), digitalPinToBitMask(arduino_pin)};
}

inline uint8_t level(const Pin& p) { return *p.in & p.mask; }

void update_left() { quadrature::update(isr_state.left, level(isr_state.left_a), level(isr_state.left_b)); }
void update_right() {
    quadrature::update(isr_state.right, level(isr_state.right_a), level(isr_state.right_b));
}

}  // namespace

void begin() {
    // Encoders with open-collector outputs need the pull-ups; push-pull ones do not mind them.
    pinMode(PIN_ENC_LEFT_A, INPUT_PULLUP);
    pinMode(PIN_ENC_LEFT_B, INPUT_PULLUP);
    pinMode(PIN_ENC_RIGHT_A, INPUT_PULLUP);
    pinMode(PIN_ENC_RIGHT_B, INPUT_PULLUP);
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        isr_state.left_a = pin(PIN_ENC_LEFT_A);
        isr_state.left_b = pin(PIN_ENC_LEFT_B);
        isr_state.right_a = pin(PIN_ENC_RIGHT_A);
        isr_state.right_b = pin(PIN_ENC_RIGHT_B);
        quadrature::begin(isr_state.left, level(isr_state.left_a), level(isr_state.left_b));
        quadrature::begin(isr_state.right, level(isr_state.right_a), level(isr_state.right_b));
    }
    attachInterrupt(digitalPinToInterrupt(PIN_ENC_LEFT_A), update_left, CHANGE);
    attachInterrupt(digitalPinToInterrupt(PIN_ENC_RIGHT_A), update_right, CHANGE);
#if UGV_ENC_B_ON_PCINT
    // Uno: the B channels share one pin-change vector; updating both encoders is safe because
    // an encoder whose pins did not change steps by 0.
    UGV_ENC_PCMSK |= UGV_ENC_PCMSK_BITS;
    PCIFR = _BV(UGV_ENC_PCIE);
    PCICR |= _BV(UGV_ENC_PCIE);
#else
    attachInterrupt(digitalPinToInterrupt(PIN_ENC_LEFT_B), update_left, CHANGE);
    attachInterrupt(digitalPinToInterrupt(PIN_ENC_RIGHT_B), update_right, CHANGE);
#endif
}

void totals(int32_t& left, int32_t& right) {
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        left = isr_state.left.count;
        right = isr_state.right.count;
    }
}

}  // namespace encoders

#if UGV_ENC_B_ON_PCINT
ISR(UGV_ENC_PCINT_VECT) {
    encoders::update_left();
    encoders::update_right();
}
#endif
