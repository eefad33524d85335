// Entry points of the vehicle firmware on the board: reset cause, boot counter, watchdog, and
// the main loop around Firmware (firmware.cpp), which holds the behaviour.
#include <Arduino.h>
#include <avr/eeprom.h>
#include <avr/wdt.h>

#include "firmware.h"
#include "hal_avr.h"

// The reset cause, saved before the C runtime starts. After a watchdog reset the watchdog stays
// enabled (15 ms) until WDRF is cleared, so this runs in .init3, ahead of any slow start-up
// code, clears it and stops the watchdog. A bootloader that already cleared MCUSR (optiboot)
// hands the flags over in r2; that copy is used when MCUSR reads 0.
uint8_t reset_flags __attribute__((section(".noinit")));

extern "C" void save_reset_flags() __attribute__((naked, used, section(".init3")));
extern "C" void save_reset_flags() {
    uint8_t from_bootloader;
    asm volatile("mov %0, r2" : "=r"(from_bootloader));
    const uint8_t flags = MCUSR;
    MCUSR = 0;
    wdt_disable();
    reset_flags = flags ? flags : from_bootloader;
}

namespace {

// EEPROM word 0: the boot counter, +1 at every reset (an erased EEPROM reads 0xFFFF, so the
// first boot reports 0). eeprom_update_word writes only changed bytes.
uint16_t* const BOOT_COUNT_ADDR = reinterpret_cast<uint16_t*>(0);

AvrHal hal;
Firmware firmware(hal);

}  // namespace

void setup() {
    hal.begin();  // pulses at 1500 us first
    const uint16_t boot = static_cast<uint16_t>(eeprom_read_word(BOOT_COUNT_ADDR) + 1);
    eeprom_update_word(BOOT_COUNT_ADDR, boot);
    firmware.begin(boot, (reset_flags & _BV(WDRF)) != 0);
    // A pass normally takes well under 1 ms and never more than 5 ms (README.md): 120 ms
    // without one means the loop hung, and the reset puts both channels back to idle.
    wdt_enable(WDTO_120MS);
}

void loop() {
    wdt_reset();
    firmware.poll();
}
