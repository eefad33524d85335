// Pin assignment per board (the wiring tables in README.md). Encoder A channels sit on
// external-interrupt pins; the Sabertooth outputs are Timer1's compare pins OC1A/OC1B; the echo
// lines share one pin-change interrupt group so one ISR times them (on the Uno with the side
// pair, one echo needs a second group: UGV_ECHO2_*).
#pragma once

#include <avr/io.h>

#include "config.h"

#if defined(__AVR_ATmega2560__)

// Arduino Mega 2560 (primary board).
#define UGV_BOARD_NAME "mega2560"
constexpr uint8_t PIN_S1 = 11;  // OC1A, PB5
constexpr uint8_t PIN_S2 = 12;  // OC1B, PB6
// Encoders: the Mega has external interrupts to spare, so all four channels use them, each with
// its own vector (INT4/INT5 left, INT3/INT2 right).
constexpr uint8_t PIN_ENC_LEFT_A = 2;    // INT4, PE4
constexpr uint8_t PIN_ENC_LEFT_B = 3;    // INT5, PE5
constexpr uint8_t PIN_ENC_RIGHT_A = 18;  // INT3, PD3
constexpr uint8_t PIN_ENC_RIGHT_B = 19;  // INT2, PD2
#define UGV_ENC_LEFT_PIN_REG PINE
constexpr uint8_t ENC_LEFT_A_BIT = 4, ENC_LEFT_B_BIT = 5;
#define UGV_ENC_RIGHT_PIN_REG PIND
constexpr uint8_t ENC_RIGHT_A_BIT = 3, ENC_RIGHT_B_BIT = 2;
#define UGV_ENC_B_ON_PCINT 0
// Rangers: triggers on plain outputs, echoes on A8..A10 = PK0..PK2 (PCINT16..18, PCINT2_vect);
// the side pair (UGV_SIDE_RANGERS) next to them: triggers D25, D26, echoes A11, A12 = PK3, PK4.
#if UGV_SIDE_RANGERS
constexpr uint8_t PIN_TRIG[] = {22, 23, 24, 25, 26};
constexpr uint8_t PIN_ECHO[] = {62, 63, 64, 65, 66};  // A8..A12
constexpr uint8_t ECHO_PCINT_BIT[] = {0, 1, 2, 3, 4};  // bit in PCMSK2 = bit in PINK
#else
constexpr uint8_t PIN_TRIG[] = {22, 23, 24};
constexpr uint8_t PIN_ECHO[] = {62, 63, 64};  // A8, A9, A10
constexpr uint8_t ECHO_PCINT_BIT[] = {0, 1, 2};  // bit in PCMSK2 = bit in PINK
#endif
#define UGV_ECHO_PCINT_VECT PCINT2_vect
#define UGV_ECHO_PCMSK PCMSK2
#define UGV_ECHO_PCIE PCIE2
#define UGV_ECHO_PIN_REG PINK
// Compass: SDA = D20 (PD1), SCL = D21 (PD0), the TWI pins.

#elif defined(__AVR_ATmega328P__)

// Arduino Uno.
#define UGV_BOARD_NAME "uno"
constexpr uint8_t PIN_S1 = 9;   // OC1A, PB1
constexpr uint8_t PIN_S2 = 10;  // OC1B, PB2
// Encoders: A channels on the only two external interrupts, B channels on pin change
// (D4, D5 = PD4, PD5, PCINT20/21, PCINT2_vect).
constexpr uint8_t PIN_ENC_LEFT_A = 2;   // INT0
constexpr uint8_t PIN_ENC_RIGHT_A = 3;  // INT1
constexpr uint8_t PIN_ENC_LEFT_B = 4;   // PCINT20
constexpr uint8_t PIN_ENC_RIGHT_B = 5;  // PCINT21
#define UGV_ENC_LEFT_PIN_REG PIND
constexpr uint8_t ENC_LEFT_A_BIT = 2, ENC_LEFT_B_BIT = 4;
#define UGV_ENC_RIGHT_PIN_REG PIND
constexpr uint8_t ENC_RIGHT_A_BIT = 3, ENC_RIGHT_B_BIT = 5;
#define UGV_ENC_B_ON_PCINT 1
#define UGV_ENC_PCINT_VECT PCINT2_vect
#define UGV_ENC_PCMSK PCMSK2
#define UGV_ENC_PCIE PCIE2
#define UGV_ENC_PCMSK_BITS (_BV(PCINT20) | _BV(PCINT21))
// Rangers: triggers D6, D7, D8; echoes A0..A2 = PC0..PC2 (PCINT8..10, PCINT1_vect).
// The side pair (UGV_SIDE_RANGERS) takes the Uno's last four free pins: side_left triggers on
// D12 with its echo on A3 = PC3 (PCINT11, the group of the three); side_right triggers on D13
// with its echo on D11 = PB3 (PCINT3), port B's group (PCINT0_vect), since port C has no pin
// left (A4, A5 are the I2C bus). D11..D13 are also the ICSP header's lines (README.md).
#if UGV_SIDE_RANGERS
constexpr uint8_t PIN_TRIG[] = {6, 7, 8, 12, 13};
constexpr uint8_t PIN_ECHO[] = {14, 15, 16, 17, 11};  // A0..A3, D11
constexpr uint8_t ECHO_PCINT_BIT[] = {0, 1, 2, 3, 3};  // bit in its PCMSKn = bit in its PINx
// Rangers from this index on have their echo in the second group.
constexpr uint8_t ECHO2_FIRST = 4;
#define UGV_ECHO2_PCINT_VECT PCINT0_vect
#define UGV_ECHO2_PCMSK PCMSK0
#define UGV_ECHO2_PCIE PCIE0
#define UGV_ECHO2_PIN_REG PINB
#else
constexpr uint8_t PIN_TRIG[] = {6, 7, 8};
constexpr uint8_t PIN_ECHO[] = {14, 15, 16};  // A0, A1, A2
constexpr uint8_t ECHO_PCINT_BIT[] = {0, 1, 2};  // bit in PCMSK1 = bit in PINC
#endif
#define UGV_ECHO_PCINT_VECT PCINT1_vect
#define UGV_ECHO_PCMSK PCMSK1
#define UGV_ECHO_PCIE PCIE1
#define UGV_ECHO_PIN_REG PINC
// Compass: SDA = A4 (PC4), SCL = A5 (PC5), the TWI pins.

#else
#error "board_pins.h: only the ATmega2560 (Mega) and ATmega328P (Uno) are wired"
#endif
