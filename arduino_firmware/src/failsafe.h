// The motor-command failsafe (SPEC.md section 5): active at boot; a valid M or X feeds it and
// clears it; once 250 ms have passed since the last valid command it trips again. Pure logic
// on an injected millisecond clock, so the native tests drive it with a simulated one.
#pragma once

#include <stdint.h>

class Failsafe {
   public:
    static constexpr uint32_t TIMEOUT_MS = 250;

    // Boot: active, no event (SPEC: "it starts active at boot: no event then").
    void begin(uint32_t now_ms) {
        last_command_ms_ = now_ms;
        active_ = true;
    }

    // A valid M or X arrived. Returns true if this cleared an active failsafe.
    bool feed(uint32_t now_ms) {
        last_command_ms_ = now_ms;
        const bool cleared = active_;
        active_ = false;
        return cleared;
    }

    // Call every pass. Returns true on the pass the failsafe trips (elapsed >= TIMEOUT_MS).
    // Unsigned differences: correct across the 49.7-day wrap of millis().
    bool expired(uint32_t now_ms) {
        if (active_ || now_ms - last_command_ms_ < TIMEOUT_MS) return false;
        active_ = true;
        return true;
    }

    bool active() const { return active_; }

   private:
    uint32_t last_command_ms_ = 0;
    bool active_ = true;
};
