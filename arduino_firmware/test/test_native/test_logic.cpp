// Failsafe timer, quadrature table and ranger state machine, each on a simulated clock.
#include <cstdint>

#include "doctest_include.h"
#include "failsafe.h"
#include "quadrature.h"
#include "ranger_logic.h"

TEST_CASE("failsafe: active at boot, cleared by a command, trips 250 ms after the last one") {
    Failsafe fs;
    fs.begin(1000);
    CHECK(fs.active());
    CHECK_FALSE(fs.expired(5000));  // already active: no second edge
    CHECK(fs.feed(5000));           // the clearing edge
    CHECK_FALSE(fs.active());
    CHECK_FALSE(fs.feed(5100));     // not an edge
    CHECK_FALSE(fs.expired(5349));  // 249 ms after the last command
    CHECK(fs.expired(5350));        // 250 ms: trips once
    CHECK(fs.active());
    CHECK_FALSE(fs.expired(5351));
    CHECK(fs.feed(6000));
}

TEST_CASE("failsafe across the millis() wrap") {
    Failsafe fs;
    fs.begin(0);
    fs.feed(0xFFFFFF00u);
    CHECK_FALSE(fs.expired(0xFFFFFF00u + 249u));
    CHECK(fs.expired(0xFFFFFF00u + 250u));  // wraps through 0
}

namespace {
int32_t run(const uint8_t (*ab)[2], int n, uint16_t* errors = nullptr) {
    quadrature::State s;
    quadrature::begin(s, ab[0][0], ab[0][1]);
    for (int i = 1; i < n; ++i) quadrature::update(s, ab[i][0], ab[i][1]);
    if (errors) *errors = s.errors;
    return s.count;
}
}  // namespace

TEST_CASE("quadrature table: A leading B counts up, B leading A counts down, x4") {
    const uint8_t cw[][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0, 0}, {1, 0}, {1, 1}, {0, 1}, {0, 0}};
    const uint8_t ccw[][2] = {{0, 0}, {0, 1}, {1, 1}, {1, 0}, {0, 0}};
    CHECK(run(cw, 9) == 8);  // two full cycles, four counts each
    CHECK(run(ccw, 5) == -4);
    const uint8_t jitter[][2] = {{0, 0}, {1, 0}, {0, 0}, {1, 0}, {0, 0}};  // chatter on A
    CHECK(run(jitter, 5) == 0);
    const uint8_t skip[][2] = {{0, 0}, {1, 1}, {0, 0}};  // both changed: lost edges
    uint16_t errors = 0;
    CHECK(run(skip, 3, &errors) == 0);
    CHECK(errors == 2);
    const uint8_t same[][2] = {{1, 1}, {1, 1}, {1, 1}};  // an ISR of the other encoder
    CHECK(run(same, 3) == 0);
}

TEST_CASE("quadrature table matches the rule it was written from") {
    // Gray order of a clockwise turn: 00 -> 10 -> 11 -> 01 -> 00.
    const uint8_t order[4] = {0b00, 0b10, 0b11, 0b01};
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) {
            const uint8_t from = order[i], to = order[j];
            const int step = (j - i + 4) % 4;  // 1 forward, 3 backward, 2 invalid, 0 none
            const int expect = step == 1 ? 1 : step == 3 ? -1 : 0;
            CHECK(quadrature::STEP[(from << 2) | to] == expect);
            CHECK(quadrature::INVALID[(from << 2) | to] == (step == 2));
        }
    }
}

TEST_CASE("quadrature count wraps as int32") {
    quadrature::State s;
    quadrature::begin(s, 0, 0);
    s.count = INT32_MAX;
    quadrature::update(s, 1, 0);
    CHECK(s.count == INT32_MIN);
}

namespace {
const rangers::Echo NONE = {false, false, 0, 0, false};
rangers::Echo rise(uint32_t t) { return {true, false, t, 0, false}; }
rangers::Echo fall(uint32_t t) { return {false, true, 0, t, false}; }
rangers::Echo pulse(uint32_t a, uint32_t b) { return {true, true, a, b, false}; }

// The next slot, 30 ms on: its ranger pinged, nothing heard (a clean "no echo").
void ping_silent(rangers::Sweep& sw, uint32_t& t) {
    t += rangers::PING_INTERVAL_US;
    REQUIRE(sw.start(t, false));
    sw.poll(t + 6000, NONE);
    REQUIRE_FALSE(sw.measuring());
}
}  // namespace

TEST_CASE("ranger sweep: L, F, R (then the side pair) one every 30 ms, distances from echo widths") {
    rangers::Sweep sw;
    uint32_t t = 1000000;
    sw.begin(t, 4000, false);
    for (int i = 0; i < 3; ++i) CHECK(sw.reading_mm(uint8_t(i)) == rangers::NO_ECHO);
    CHECK(sw.due(t));
    CHECK(sw.next() == 0);
    CHECK(sw.start(t, false));
    CHECK_FALSE(sw.due(t + 29999));
    // 5000 us echo = 850 mm; the rise comes 450 us after the trigger
    sw.poll(t + 300, NONE);
    CHECK(sw.measuring());
    sw.poll(t + 500, rise(t + 450));
    sw.poll(t + 5600, fall(t + 5450));
    CHECK_FALSE(sw.measuring());
    CHECK(sw.reading_mm(0) == 850);

    t += 30000;
    CHECK(sw.due(t));
    CHECK(sw.next() == 1);
    CHECK(sw.start(t, false));
    sw.poll(t + 500, pulse(t + 450, t + 460));  // 10 us: closer than 20 mm reads 20
    CHECK(sw.reading_mm(1) == 20);

    t += 30000;
    CHECK(sw.next() == 2);
    CHECK(sw.start(t, false));
    sw.poll(t + 400, rise(t + 400));
    sw.poll(t + 400 + 23529, NONE);  // 4 m worth of echo time: still waiting
    CHECK(sw.measuring());
    sw.poll(t + 400 + 23530, NONE);  // beyond the maximum range: no echo, wait over
    CHECK_FALSE(sw.measuring());
    CHECK(sw.reading_mm(2) == rangers::NO_ECHO);
    CHECK_FALSE(sw.any_fault());

    // Built with the side pair: side_left, side_right next, 2824 us = 480 mm each.
    for (uint8_t i = rangers::FORWARD_COUNT; i < rangers::COUNT; ++i) {
        t += 30000;
        CHECK(sw.next() == i);
        CHECK(sw.start(t, false));
        sw.poll(t + 4000, pulse(t + 450, t + 450 + 2824));
        CHECK(sw.reading_mm(i) == 480);
    }

    t += 30000;
    CHECK(sw.next() == 0);  // the sweep starts over: 90 ms (11 Hz), 150 ms with the side pair
    CHECK(sw.reading_mm(0) == 850);  // held between pings
}

TEST_CASE("ranger: a line stuck high faults that ranger only, whichever it is") {
    for (uint8_t stuck = 0; stuck < rangers::COUNT; ++stuck) {
        rangers::Sweep sw;
        uint32_t t = 0;
        sw.begin(t, 4000, false);
        for (uint8_t i = 0; i < rangers::COUNT; ++i) {
            REQUIRE(sw.next() == i);
            CHECK(sw.start(t, i == stuck) == (i != stuck));
            sw.poll(t + 6000, NONE);
            t += rangers::PING_INTERVAL_US;
        }
        for (uint8_t i = 0; i < rangers::COUNT; ++i) CHECK(sw.fault(i) == (i == stuck));
        CHECK(sw.any_fault());
        CHECK(sw.reading_mm(stuck) == rangers::NO_ECHO);
    }
}

TEST_CASE("ranger: no rise at all is no echo; a line stuck high is a fault") {
    rangers::Sweep sw;
    uint32_t t = 0;
    sw.begin(t, 4000, false);
    CHECK(sw.start(t, false));
    sw.poll(t + 5000, NONE);
    CHECK(sw.measuring());
    sw.poll(t + 5001, NONE);
    CHECK_FALSE(sw.measuring());
    CHECK(sw.reading_mm(0) == rangers::NO_ECHO);

    t += 30000;
    CHECK_FALSE(sw.start(t, true));  // front echo already high: no trigger
    CHECK(sw.fault(1));
    CHECK(sw.any_fault());
    CHECK(sw.reading_mm(1) == rangers::NO_ECHO);
    while (sw.next() != 1) ping_silent(sw, t);  // right (and the side pair), then left
    t += 30000;
    CHECK(sw.start(t, false));  // line low again: the fault holds until the measurement ends
    CHECK(sw.fault(1));
    sw.poll(t + 6000, NONE);  // ended cleanly (no echo): fault cleared
    CHECK_FALSE(sw.fault(1));
}

TEST_CASE("ranger: the maximum range bounds the wait and the readings") {
    rangers::Sweep sw;
    CHECK_FALSE(sw.set_max_range_mm(199));
    CHECK_FALSE(sw.set_max_range_mm(4001));
    sw.begin(0, 1000, false);
    CHECK(sw.max_range_mm() == 1000);
    CHECK(sw.start(0, false));
    sw.poll(500, rise(500));
    sw.poll(500 + 5882, NONE);  // 1000 mm = 5882 us
    CHECK(sw.measuring());
    sw.poll(500 + 5883, NONE);
    CHECK_FALSE(sw.measuring());
    CHECK(sw.reading_mm(0) == rangers::NO_ECHO);
}

TEST_CASE("ranger: median of three, no echo above every distance") {
    rangers::Sweep sw;
    sw.begin(0, 4000, true);
    uint32_t t = 0;
    auto measure_left = [&](uint32_t width_us) {
        // left is pinged in one slot of every rangers::COUNT
        REQUIRE(sw.next() == 0);
        sw.start(t, false);
        if (width_us) sw.poll(t + 1000, pulse(t + 500, t + 500 + width_us));
        else sw.poll(t + 6000, NONE);
        while (sw.next() != 0) ping_silent(sw, t);
        t += 30000;
    };
    measure_left(5000);   // 850
    CHECK(sw.reading_mm(0) == 850);  // fewer than three: the latest
    measure_left(10000);  // 1700
    measure_left(0);      // no echo
    CHECK(sw.reading_mm(0) == 1700);  // median of {850, 1700, none}
    measure_left(0);
    CHECK(sw.reading_mm(0) == rangers::NO_ECHO);  // {1700, none, none}
    sw.set_median(false);
    CHECK(sw.reading_mm(0) == rangers::NO_ECHO);
}

TEST_CASE("ranger: an edge timestamped after the pass began is not a timeout") {
    // The pass reads its clock first, then does the compass read and the frame; an echo that
    // rises meanwhile carries a timestamp later than the pass's now_us. That must not look like
    // an echo older than the maximum range (unsigned now - rise wraps to ~4e9 us).
    rangers::Sweep sw;
    uint32_t t = 1000000;
    sw.begin(t, 4000, false);
    CHECK(sw.start(t, false));
    sw.poll(t + 400, rise(t + 460));  // rose 60 us after this pass took its clock
    CHECK(sw.measuring());
    sw.poll(t + 2000, NONE);
    CHECK(sw.measuring());
    sw.poll(t + 5600, fall(t + 5460));
    CHECK_FALSE(sw.measuring());
    CHECK(sw.reading_mm(0) == 850);

    // Both edges newer than now (a very short echo during a long pass): still a distance.
    t += 30000;
    CHECK(sw.start(t, false));
    sw.poll(t + 300, pulse(t + 460, t + 1048));  // 588 us = 99 mm
    CHECK_FALSE(sw.measuring());
    CHECK(sw.reading_mm(1) == 99);

    // The same near the wrap of the 32-bit microsecond clock.
    t = 0xFFFFFFFFu - 200;
    t -= 30000;
    sw.poll(t, NONE);
    t += 30000;
    CHECK(sw.start(t, false));
    sw.poll(t + 100, rise(t + 450));  // the rise is past the wrap, now is not
    CHECK(sw.measuring());
    sw.poll(t + 5600, fall(t + 5450));
    CHECK(sw.reading_mm(2) == 850);

    // A timestamp newer than now does not stretch the rise window either (the fourth ping:
    // left again, or side_left with the side pair).
    t += 30000;
    CHECK(sw.start(t, false));
    sw.poll(t + 5001, NONE);
    CHECK_FALSE(sw.measuring());
    CHECK(sw.reading_mm(3 % rangers::COUNT) == rangers::NO_ECHO);
}

TEST_CASE("ranger conversion at 340 m/s") {
    CHECK(rangers::echo_us_for_mm(4000) == 23529);  // SPEC: 4 m => 23.5 ms
    CHECK(rangers::mm_for_echo_us(5882) == 999);
    CHECK(rangers::mm_for_echo_us(580) == 98);
}

TEST_CASE("ranger: a floating echo line (a third edge, a rise too soon, a fall first) is no echo and a fault") {
    rangers::Sweep sweep;
    uint32_t t = 1000000;
    sweep.begin(t, 4000, false);
    // Left: a third edge during its measurement.
    REQUIRE(sweep.start(t, false));
    sweep.poll(t + 600, rangers::Echo{true, true, t + 500, t + 580, true});
    CHECK_FALSE(sweep.measuring());
    CHECK(sweep.reading_mm(0) == rangers::NO_ECHO);
    CHECK(sweep.fault(0));
    // Front: a clean-looking pulse that rose before the module can have sent its burst.
    t += rangers::PING_INTERVAL_US;
    REQUIRE(sweep.start(t, false));
    sweep.poll(t + 300, rangers::Echo{true, true, t + 20, t + 200, false});
    CHECK(sweep.reading_mm(1) == rangers::NO_ECHO);
    CHECK(sweep.fault(1));
    // Right: a fall timestamped before the rise (the line rose as it was armed).
    t += rangers::PING_INTERVAL_US;
    REQUIRE(sweep.start(t, false));
    sweep.poll(t + 600, rangers::Echo{true, true, t + 400, t + 300, false});
    CHECK(sweep.reading_mm(2) == rangers::NO_ECHO);
    CHECK(sweep.fault(2));
    // The side pair, if built with it: clean no echoes.
    while (sweep.next() != 0) ping_silent(sweep, t);
    // Left again, a clean echo 450 us after the trigger: its fault clears, the others stay.
    t += rangers::PING_INTERVAL_US;
    REQUIRE(sweep.next() == 0);
    REQUIRE(sweep.start(t, false));
    sweep.poll(t + 6000, rangers::Echo{true, true, t + 450, t + 450 + 5000, false});
    CHECK_FALSE(sweep.fault(0));
    CHECK(sweep.reading_mm(0) == 850);
    CHECK(sweep.fault(1));
    CHECK(sweep.fault(2));
    // Front again, nothing at all: a clean "no echo", the fault clears.
    t += rangers::PING_INTERVAL_US;
    REQUIRE(sweep.start(t, false));
    sweep.poll(t + 6000, rangers::Echo{});
    CHECK(sweep.reading_mm(1) == rangers::NO_ECHO);
    CHECK_FALSE(sweep.fault(1));
}
