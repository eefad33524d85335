// Entry points of the vehicle firmware on the board: reset cause, watchdog, and the main loop
// around Firmware (firmware.cpp), which holds the behaviour.
#include <Arduino.h>
#include <avr/sleep.h>
#include <avr/wdt.h>

#include "boot_store_avr.h"
#include "firmware.h"
#include "hal_avr.h"

// The reset cause. Neither MCUSR nor r2 can be trusted after a bootloader: both of the Arduino
// core's bootloaders clear MCUSR, and r2 then holds whatever the last program left. So the
// watchdog reports itself: it runs in interrupt-then-reset mode, and its interrupt writes
// WATCHDOG_MARK into .noinit (RAM the C runtime does not clear, and a reset keeps) just before
// the reset that follows one period later. A cold boot finds anything but the mark there (the
// chance that power-on RAM holds these 32 bits is 2^-32). MCUSR's WDRF, when a bootloader left
// it, also counts: it catches a hang with interrupts off, where the interrupt cannot run.
namespace {
constexpr uint32_t WATCHDOG_MARK = 0x57D06A11UL;
}  // namespace

volatile uint32_t watchdog_mark __attribute__((section(".noinit")));
// Set in .init3, before the C runtime clears .bss (.init4): so it lives in .noinit as well.
uint8_t reset_by_watchdog __attribute__((section(".noinit")));

// After a watchdog reset the watchdog stays enabled (15 ms) until WDRF is cleared, so this runs
// in .init3, ahead of any slow start-up code, clears it and stops the watchdog.
extern "C" void save_reset_cause() __attribute__((naked, used, section(".init3")));
extern "C" void save_reset_cause() {
    const uint8_t flags = MCUSR;
    MCUSR = 0;
    wdt_disable();
    reset_by_watchdog = watchdog_mark == WATCHDOG_MARK || (flags & _BV(WDRF)) != 0;
    watchdog_mark = 0;
}

ISR(WDT_vect) {
    // The main loop missed its deadline: the hardware clears WDIE on the way in, so the next
    // time-out resets the board unless the loop comes back first (arm_watchdog then re-arms).
    watchdog_mark = WATCHDOG_MARK;
}

namespace {

// A pass normally takes well under 1 ms and never more than 5 ms (README.md). 60 ms without
// one raises the interrupt (mark written), 60 ms more and the board resets, which puts both
// channels back to idle.
void arm_watchdog() {
    noInterrupts();
    wdt_reset();
    WDTCSR = _BV(WDCE) | _BV(WDE);
    WDTCSR = _BV(WDIE) | _BV(WDE) | _BV(WDP1);  // WDP = 2: 64 ms at 128 kHz (WDTO_60MS)
    interrupts();
}

AvrHal hal;
Firmware firmware(hal);

// Between passes with nothing to do, the CPU idles (SLEEP_MODE_IDLE: the clock stops for the
// CPU only; timers, UART, TWI, pin-change and external interrupts and the watchdog run on) until
// the next interrupt. Timer0's millis tick wakes it every 1.024 ms at the latest, so everything
// the loop polls on the clock is seen within ~1 ms as before: the frame tick and the failsafe
// are millis() edges, hence woken by the very tick that makes them due; a ranger ping is late
// by at most one tick (pings 30-31 ms apart); echo and encoder edges are timed in their ISRs.
// A received byte wakes the CPU through its RX interrupt. The check and the sleep are atomic:
// interrupts are off while the receive buffer and the clock are looked at, and SEI lets one
// more instruction (SLEEP) run before any interrupt, so neither a byte nor a millis tick that
// came after the pass read its inputs is slept on.
void idle_until_interrupt() {
    noInterrupts();
    if (firmware.idle(millis()) && Serial.available() == 0) {
        set_sleep_mode(SLEEP_MODE_IDLE);
        sleep_enable();
        sei();
        sleep_cpu();
        sleep_disable();
    }
    interrupts();
}

}  // namespace

void setup() {
    hal.begin();  // pulses at 1500 us first
    firmware.begin(boot_store::next_boot(), reset_by_watchdog != 0);
    arm_watchdog();
}

void loop() {
    wdt_reset();
    // The interrupt ran (a stall of 60-120 ms) but the loop came back before the reset: forget
    // the mark and return to interrupt-then-reset mode.
    if (!(WDTCSR & _BV(WDIE))) {
        watchdog_mark = 0;
        arm_watchdog();
    }
    firmware.poll();
    idle_until_interrupt();
}
