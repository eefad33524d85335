// What the firmware core needs from the board. The AVR implementation is hal_avr.cpp (with
// the device modules motors_avr, compass_avr, encoders_avr, rangers_avr); the native tests
// use a fake with a simulated clock. Every call returns at once or within a stated bound.
#pragma once

#include <stdint.h>

#include "ranger_logic.h"

class Hal {
   public:
    virtual uint32_t millis() = 0;
    virtual uint32_t micros() = 0;
    // One received byte, or -1 if none is waiting.
    virtual int16_t read_byte() = 0;
    // Queue a whole line for sending, or nothing (false) if the transmit buffer lacks room:
    // never waits for the UART.
    virtual bool write_line(const char* line, uint8_t n) = 0;
    // The two Sabertooth pulse widths in us, 1000..2000, as they go out on the pins.
    virtual void set_pulses(uint16_t s1_us, uint16_t s2_us) = 0;
    // CMPS03, in two steps so that one main-loop pass holds at most one I2C transaction:
    // start() points the register pointer at 2, finish() reads registers 2-3. Each returns
    // false on a NACK or a bus timeout (bounded by the Wire timeout).
    virtual bool compass_start() = 0;
    virtual bool compass_finish(uint16_t& bearing_decideg) = 0;
    // Write 255 to register 15 (one calibration point). False if not acknowledged.
    virtual bool compass_calibrate() = 0;
    // Both encoder totals (counts) and the double transitions seen on either (lost edges,
    // since boot), read atomically.
    virtual void encoder_totals(int32_t& left, int32_t& right, uint32_t& errors) = 0;
    // Keep the boot counter for the next boot (EEPROM). Called once per boot, after a stable run.
    virtual void store_boot_count(uint16_t boot) = 0;
    // Echo line of ranger i (0 left, 1 front, 2 right; with the side pair 3 side_left,
    // 4 side_right) high now?
    virtual bool ranger_echo_high(uint8_t i) = 0;
    // Send the 10 us trigger pulse of ranger i and capture its echo edges from now on.
    virtual void ranger_trigger(uint8_t i) = 0;
    // The captured edges since the last call (then forgotten).
    virtual rangers::Echo ranger_take_edges() = 0;

   protected:
    ~Hal() = default;
};
