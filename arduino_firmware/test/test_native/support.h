// Helpers shared by the native tests: the golden vectors file and a fake board.
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "hal.h"

extern std::string g_vectors_path;

struct GoldenVector {
    int number;            // line in vectors.txt
    bool valid;            // ok or err
    std::string line;      // raw bytes, escapes undone
    std::string expected;  // describe() text or the reason code
};

// vectors.txt in file order (protocol/vectors.py load_vectors); throws if unreadable.
std::vector<GoldenVector> load_golden_vectors(const std::string& path);

// A board with a simulated clock: time moves only when a test advances it.
class FakeHal final : public Hal {
   public:
    uint64_t now_us = 1000000;  // boot 1 s after power-on, as after a bootloader
    std::deque<uint8_t> rx;
    std::vector<std::string> tx;  // lines written, LF included
    size_t tx_room = 1000;        // lines refused once this many are queued (0 = full)
    uint16_t pulse_s1 = 0, pulse_s2 = 0;
    bool compass_present = true;
    uint16_t bearing = 1234;
    int compass_transactions = 0;
    int calibrations = 0;
    int32_t enc_left = 0, enc_right = 0;
    uint32_t enc_errors = 0;
    std::vector<uint16_t> stored_boot_counts;  // every EEPROM write of the boot counter
    bool echo_level[rangers::COUNT] = {};  // per ranger, in ping order
    std::vector<int> triggers;
    rangers::Echo edges = {};

    void advance_ms(uint32_t ms) { now_us += uint64_t(ms) * 1000; }
    void send(const std::string& s) { rx.insert(rx.end(), s.begin(), s.end()); }

    uint32_t millis() override { return uint32_t(now_us / 1000); }
    uint32_t micros() override { return uint32_t(now_us); }
    int16_t read_byte() override {
        if (rx.empty()) return -1;
        const uint8_t b = rx.front();
        rx.pop_front();
        return b;
    }
    bool write_line(const char* line, uint8_t n) override {
        if (tx_room == 0) return false;
        tx.emplace_back(line, n);
        return true;
    }
    void set_pulses(uint16_t s1, uint16_t s2) override {
        pulse_s1 = s1;
        pulse_s2 = s2;
    }
    bool compass_start() override {
        ++compass_transactions;
        return compass_present;
    }
    bool compass_finish(uint16_t& b) override {
        ++compass_transactions;
        b = bearing;
        return compass_present;
    }
    bool compass_calibrate() override {
        ++calibrations;
        return compass_present;
    }
    void encoder_totals(int32_t& l, int32_t& r, uint32_t& errors) override {
        l = enc_left;
        r = enc_right;
        errors = enc_errors;
    }
    void store_boot_count(uint16_t boot) override { stored_boot_counts.push_back(boot); }
    bool ranger_echo_high(uint8_t i) override { return echo_level[i]; }
    void ranger_trigger(uint8_t i) override { triggers.push_back(i); }
    rangers::Echo ranger_take_edges() override {
        const rangers::Echo e = edges;
        edges = {};
        return e;
    }
};
