// The firmware's behaviour, independent of the board: protocol handling, the 50 Hz sensor
// frame, the failsafe, ranger scheduling, compass calibration, status flags and events.
// main.cpp runs begin() once and poll() in every pass of the main loop.
#pragma once

#include <stdint.h>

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
}  // namespace flags

class Firmware {
   public:
    static constexpr uint16_t PULSE_IDLE_US = 1500;
    static constexpr uint32_t FRAME_PERIOD_MS = 20;     // 50 Hz
    static constexpr uint32_t RXERR_PERIOD_MS = 1000;   // E,RXERR at most once a second
    static constexpr uint32_t LOOP_BOUND_US = 5000;     // LOOP_OVERRUN above this
    static constexpr uint8_t MAX_BYTES_PER_PASS = 96;   // more than a line, fewer than a stall

    explicit Firmware(Hal& hal) : hal_(hal), rx_(proto::Sender::Host) {}

    // Boot: pulses idle, failsafe active, hello, then E,WDT,1 after a watchdog reset.
    void begin(uint16_t boot_count, bool watchdog_reset);
    // One pass of the main loop; returns within the bound documented in README.md.
    void poll();

    // Inspection for the tests.
    uint8_t status_flags() const;
    uint16_t s1_us() const { return s1_us_; }
    uint16_t s2_us() const { return s2_us_; }
    uint16_t tx_seq() const { return tx_seq_; }
    uint32_t bad_lines() const { return rx_.bad; }
    uint32_t dropped_lines() const { return dropped_; }
    const rangers::Sweep& sweep() const { return sweep_; }

   private:
    void handle(const proto::Message& m, uint32_t now_ms);
    void handle_command(const char* key, int32_t value);
    void apply_pulses(uint16_t s1_us, uint16_t s2_us);
    void send(proto::Message& m);
    void send_hello();
    void send_event(const char* code, int32_t value);
    void send_frame();

    Hal& hal_;
    proto::StreamReceiver rx_;
    Failsafe failsafe_;
    rangers::Sweep sweep_;

    uint16_t tx_seq_ = 0;
    uint16_t boot_count_ = 0;
    uint16_t s1_us_ = PULSE_IDLE_US;
    uint16_t s2_us_ = PULSE_IDLE_US;
    uint16_t heading_decideg_ = 0;
    uint32_t next_frame_ms_ = 0;
    uint32_t last_rxerr_ms_ = 0;
    uint32_t rxerr_reported_ = 0;
    uint32_t last_pass_us_ = 0;
    uint32_t dropped_ = 0;
    uint32_t bad_at_last_frame_ = 0;
    bool watchdog_reset_ = false;
    bool compass_ok_ = false;
    bool compass_pending_ = false;
    bool calibrating_ = false;
    bool overrun_ = false;
    bool rxerr_sent_once_ = false;
};
