// The firmware's behaviour, independent of the board: protocol handling, the 50 Hz sensor
// frame, the failsafe, ranger scheduling, compass calibration, status flags and events.
// main.cpp runs begin() once and poll() in every pass of the main loop.
#pragma once

#include <stdint.h>

#include "command_order.h"
#include "count_report.h"
#include "failsafe.h"
#include "hal.h"
#include "line_reader.h"
#include "protocol.h"
#include "ranger_logic.h"

namespace flags {
constexpr uint8_t FAILSAFE = 0x01;
constexpr uint8_t COMPASS_FAULT = 0x02;
constexpr uint8_t RANGER_FAULT = 0x04;
constexpr uint8_t RX_ERROR = 0x08;
constexpr uint8_t WATCHDOG_RESET = 0x10;
constexpr uint8_t CALIBRATING = 0x20;
constexpr uint8_t LOOP_OVERRUN = 0x40;
constexpr uint8_t ENCODER_ERROR = 0x80;
}  // namespace flags

class Firmware {
   public:
    static constexpr uint16_t PULSE_IDLE_US = 1500;
    static constexpr uint32_t FRAME_PERIOD_MS = 20;     // 50 Hz
    // The boot counter is stored once the board has run this long: a reset loop writes nothing.
    static constexpr uint32_t BOOT_COUNT_COMMIT_MS = 5000;
    static constexpr uint32_t LOOP_BOUND_US = 5000;     // LOOP_OVERRUN above this
    static constexpr uint8_t MAX_BYTES_PER_PASS = 96;   // more than a line, fewer than a stall

    explicit Firmware(Hal& hal) : hal_(hal), rx_(proto::Sender::Host) {}

    // Boot: pulses idle, failsafe active, hello, then E,WDT,1 after a watchdog reset.
    // boot_count is this boot's number (the stored one + 1), stored after a stable run.
    void begin(uint16_t boot_count, bool watchdog_reset);
    // One pass of the main loop; returns within the bound documented in README.md.
    void poll();
    // True when the next pass has nothing to do until an interrupt brings something (a
    // received byte, a timer tick, an echo edge): main.cpp then idles the CPU. False while a
    // compass read started at the frame tick waits to be finished by the very next pass, and
    // when the millisecond clock (now_ms, read by the caller with interrupts off) has moved on
    // since the pass read it: the tick that came meanwhile may make a frame or the failsafe
    // due, and no further interrupt would wake the CPU for it before the next tick. Received
    // bytes still waiting are the caller's to check (they arrive in an ISR).
    bool idle(uint32_t now_ms) const { return !compass_pending_ && now_ms == pass_ms_; }

    // Inspection for the tests.
    uint8_t status_flags() const;
    uint16_t s1_us() const { return s1_us_; }
    uint16_t s2_us() const { return s2_us_; }
    uint16_t tx_seq() const { return tx_seq_; }
    // Bad lines since boot: rejected by the receiver, or stale motor commands.
    uint32_t bad_lines() const { return rx_.bad + stale_; }
    uint32_t stale_commands() const { return stale_; }
    uint32_t dropped_lines() const { return dropped_; }
    uint32_t dropped_rx_bytes() const { return rx_.dropped_bytes(); }
    bool boot_count_stored() const { return boot_stored_; }
    const rangers::Sweep& sweep() const { return sweep_; }

   private:
    void handle(const proto::Message& m, uint32_t now_ms);
    void handle_command(const char* key, int32_t value);
    void apply_pulses(uint16_t s1_us, uint16_t s2_us);
    void send(proto::Message& m);
    void send_hello();
    void send_event(const char* code, int32_t value);
    // The frame: its R first when built with the side rangers, then its S.
    void send_frame();
    // Readings of `count` rangers from index `first` (the S frame's three from 0, the R line's
    // side pair from FORWARD_COUNT) into m's fields 1.., "-" for no echo.
    void put_ranges(proto::Message& m, uint8_t first, uint8_t count) const;

    Hal& hal_;
    proto::StreamReceiver rx_;
    Failsafe failsafe_;
    CommandOrder motor_order_;
    rangers::Sweep sweep_;
    CountReport rxerr_report_;
    CountReport encerr_report_;
    ChangeFlag bad_flag_;       // RX_ERROR: bad lines ...
    ChangeFlag dropped_flag_;   // ... or dropped bytes since the previous frame
    ChangeFlag encerr_flag_;    // ENCODER_ERROR

    uint16_t tx_seq_ = 0;
    uint16_t boot_count_ = 0;
    uint16_t s1_us_ = PULSE_IDLE_US;
    uint16_t s2_us_ = PULSE_IDLE_US;
    uint16_t heading_decideg_ = 0;
    uint32_t next_frame_ms_ = 0;
    uint32_t begin_ms_ = 0;
    uint32_t last_pass_us_ = 0;
    uint32_t pass_ms_ = 0;  // the millisecond clock as the last pass read it
    uint32_t dropped_ = 0;
    uint32_t stale_ = 0;
    uint32_t encoder_errors_ = 0;
    bool boot_stored_ = false;
    bool watchdog_reset_ = false;
    bool compass_ok_ = false;
    bool compass_pending_ = false;
    bool calibrating_ = false;
    bool overrun_ = false;
};
