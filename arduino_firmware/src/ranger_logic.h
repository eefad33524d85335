// The HC-SR04 sweep as a state machine on an injected microsecond clock (no hardware here):
// the AVR glue (rangers_avr.cpp) triggers the ranger it is told to and timestamps the echo
// edges in a pin-change ISR; this class decides when to ping, bounds the echo wait and turns
// widths into distances. The native tests run it against a simulated clock.
//
// Timing (SPEC.md section 5): one ping every 30 ms (>= 29 ms, so late echoes of one ranger are
// not heard by the next), left, front, right: a sweep takes 90 ms (11 Hz); built with the side
// pair (config.h UGV_SIDE_RANGERS), left, front, right, side_left, side_right: 150 ms
// (6.7 Hz). After a trigger the echo must rise within RISE_TIMEOUT_US and fall within the echo
// time of the maximum range (4 m => 23.5 ms at 340 m/s); otherwise the reading is "no echo".
// 5 + 23.5 < 30 ms, so one measurement always ends before the next ping. An echo line already
// high when its ranger is due is stuck: that ranger reads "no echo" and is flagged
// (RANGER_FAULT) until one of its measurements ends cleanly.
// A real echo is one rise then one fall (a fall first is not one), and it rises only after the
// module has sent its 40 kHz burst (8 cycles, 200 us after the trigger). A rise sooner than
// ECHO_MIN_DELAY_US, or a third edge during a measurement, means a floating (unplugged) or noisy
// line: that measurement reads "no echo" and sets RANGER_FAULT too, and the ISR stops listening
// to the line until the next trigger, so a floating pin cannot storm the CPU.
#pragma once

#include <stdint.h>

#include "config.h"

namespace rangers {

constexpr uint8_t FORWARD_COUNT = 3;  // 0 left, 1 front, 2 right: the S frame's three
constexpr uint8_t SIDE_COUNT = UGV_SIDE_RANGERS ? 2 : 0;  // 3 side_left, 4 side_right: the R line
constexpr uint8_t COUNT = FORWARD_COUNT + SIDE_COUNT;     // in ping order
constexpr uint16_t NO_ECHO = 0;
constexpr uint16_t MIN_MM = 20;
constexpr uint16_t MAX_MM = 4000;
constexpr uint16_t MAX_RANGE_LO_MM = 200;  // C,MAXRANGE limits (SPEC.md section 2, C)
constexpr uint32_t PING_INTERVAL_US = 30000;
constexpr uint32_t RISE_TIMEOUT_US = 5000;
constexpr uint32_t ECHO_MIN_DELAY_US = 150;  // trigger start -> echo rise, at the earliest

// Speed of sound 340 m/s (THESIS.md section 5): distance = width * 0.34 mm/us / 2.
inline uint32_t echo_us_for_mm(uint16_t mm) { return static_cast<uint32_t>(mm) * 100u / 17u; }
inline uint32_t mm_for_echo_us(uint32_t us) { return us * 17u / 100u; }

// The echo edges captured by the ISR for the ranger being measured, since the last poll.
struct Echo {
    bool rose;
    bool fell;
    uint32_t rise_us;
    uint32_t fall_us;
    bool noisy;  // more than two edges since the trigger: not an HC-SR04 echo
};
constexpr uint8_t ECHO_EDGES = 2;  // a rise, then a fall

class Sweep {
   public:
    void begin(uint32_t now_us, uint16_t max_range_mm, bool median);
    // False (and no change) outside MAX_RANGE_LO_MM..MAX_MM.
    bool set_max_range_mm(uint16_t mm);
    void set_median(bool on) { median_ = on; }

    // Is a ping due now? Then call start() for next().
    bool due(uint32_t now_us) const { return now_us - last_ping_us_ >= PING_INTERVAL_US; }
    uint8_t next() const { return next_; }
    // Begin the slot of next(): echo_high is its echo line now. Returns true if the caller must
    // trigger it now and capture its edges; false if its line is stuck high (fault, no echo).
    bool start(uint32_t now_us, bool echo_high);
    // Call every pass with the edges captured since the last call. now_us may be older than
    // those edges (the pass reads its clock first, the ISR keeps capturing meanwhile).
    void poll(uint32_t now_us, const Echo& echo);

    // Latest reading of ranger i: NO_ECHO or MIN_MM..MAX_MM; median of the last three
    // measurements when the filter is on (no echo sorts above every distance).
    uint16_t reading_mm(uint8_t i) const;
    bool fault(uint8_t i) const { return fault_[i]; }
    bool any_fault() const {
        for (bool f : fault_)
            if (f) return true;
        return false;
    }
    bool measuring() const { return state_ != State::Idle; }
    uint16_t max_range_mm() const { return max_range_mm_; }

   private:
    enum class State : uint8_t { Idle, WaitRise, WaitFall };
    void finish(uint16_t mm, bool fault);

    State state_ = State::Idle;
    uint8_t next_ = 0;
    uint8_t active_ = 0;
    bool median_ = false;
    uint16_t max_range_mm_ = MAX_MM;
    uint32_t last_ping_us_ = 0;
    uint32_t rise_us_ = 0;
    uint16_t history_[COUNT][3] = {};  // newest first
    uint8_t samples_[COUNT] = {};
    bool fault_[COUNT] = {};
};

}  // namespace rangers
