// The firmware core on a fake board: hello, frames, commands, failsafe, events, flags.
#include <cstring>
#include <string>

#include "crc16.h"
#include "doctest_include.h"
#include "firmware.h"
#include "protocol.h"
#include "support.h"

namespace {

std::string line(const char* body) {  // "$body*CRC\n"
    char out[proto::MAX_LINE_BYTES + 8];
    const uint16_t crc = crc16::compute(body, std::strlen(body));
    std::snprintf(out, sizeof out, "$%s*%04X\n", body, crc);
    return out;
}

proto::Message decode(const std::string& l) {
    proto::Message m;
    REQUIRE(l.size() > 1);
    REQUIRE(l.back() == '\n');
    REQUIRE(proto::decode(l.data(), l.size() - 1, m) == proto::Reason::Ok);
    return m;
}

// Run passes every 100 us for `ms` simulated milliseconds.
void run(Firmware& fw, FakeHal& hal, uint32_t ms) {
    for (uint32_t i = 0; i < ms * 10; ++i) {
        fw.poll();
        hal.now_us += 100;
    }
}

std::vector<std::string> of_type(const FakeHal& hal, char type) {
    std::vector<std::string> out;
    for (const auto& l : hal.tx)
        if (l.size() > 1 && l[1] == type) out.push_back(l);
    return out;
}

}  // namespace

TEST_CASE("boot: hello first, pulses idle, failsafe set, frames at 50 Hz") {
    FakeHal hal;
    Firmware fw(hal);
    fw.begin(12, false);
    REQUIRE(hal.tx.size() == 1);
    // protocol.encode(Hello(0, "ugv-fw", "1.0.0", 1, msgset, 12)) in Python, for either set
    CHECK(hal.tx[0] == (UGV_SIDE_RANGERS ? "$H,0,ugv-fw,1.0.0,1,85D8,12*26F9\n"
                                         : "$H,0,ugv-fw,1.0.0,1,EA40,12*93EA\n"));
    CHECK(hal.pulse_s1 == 1500);
    CHECK(hal.pulse_s2 == 1500);
    run(fw, hal, 1000);
    const auto frames = of_type(hal, 'S');
    CHECK(frames.size() == 50);
    // sequence numbers count every line; flags: FAILSAFE only (compass answers)
    uint16_t expect_seq = 1;
    for (const auto& l : hal.tx) {
        const proto::Message m = decode(l);
        CHECK(m.seq == expect_seq - (l[1] == 'H' ? 1 : 0) * expect_seq);
        if (l[1] != 'H') ++expect_seq;
    }
    const proto::Message s = decode(frames.back());
    CHECK(s.u(7) == flags::FAILSAFE);
    CHECK(s.u(4) == 1234);
    // t_ms of consecutive frames 20 ms apart
    CHECK(decode(frames[10]).u(0) - decode(frames[9]).u(0) == 20);
    CHECK(of_type(hal, 'E').empty());  // no FAILSAFE event at boot
}

TEST_CASE("M sets the pulses and clears the failsafe; 250 ms of silence trips it") {
    FakeHal hal;
    Firmware fw(hal);
    fw.begin(0, false);
    run(fw, hal, 100);
    hal.send(line("M,0,4,1250,1750"));
    run(fw, hal, 10);
    CHECK(hal.pulse_s1 == 1250);
    CHECK(hal.pulse_s2 == 1750);
    auto events = of_type(hal, 'E');
    REQUIRE(events.size() == 1);
    CHECK(std::string(decode(events[0]).word(0)) == "FAILSAFE");
    CHECK(decode(events[0]).i(1) == 0);
    CHECK((decode(of_type(hal, 'S').back()).u(7) & flags::FAILSAFE) == 0);
    run(fw, hal, 230);  // 240 ms since the command
    CHECK(hal.pulse_s1 == 1250);
    run(fw, hal, 15);   // 255 ms
    CHECK(hal.pulse_s1 == 1500);
    CHECK(hal.pulse_s2 == 1500);
    events = of_type(hal, 'E');
    REQUIRE(events.size() == 2);
    CHECK(decode(events[1]).i(1) == 1);
    run(fw, hal, 25);
    CHECK((decode(of_type(hal, 'S').back()).u(7) & flags::FAILSAFE) != 0);
    hal.send(line("X,1"));  // a stop feeds the timer too
    run(fw, hal, 5);
    CHECK(hal.pulse_s1 == 1500);
    CHECK(of_type(hal, 'E').size() == 3);
    CHECK_FALSE((fw.status_flags() & flags::FAILSAFE) != 0);
}

TEST_CASE("pings, hellos and commands do not feed the failsafe") {
    FakeHal hal;
    Firmware fw(hal);
    fw.begin(0, false);
    hal.send(line("M,0,0,1000,2000"));
    run(fw, hal, 100);
    for (int i = 0; i < 5; ++i) {
        hal.send(line("I,1,77"));
        hal.send(line("V,2,ugv-pi,0.1.0,1,EA40"));
        run(fw, hal, 40);
    }
    CHECK(hal.pulse_s1 == 1500);
    CHECK((fw.status_flags() & flags::FAILSAFE) != 0);
    const auto pongs = of_type(hal, 'P');
    REQUIRE(pongs.size() == 5);
    CHECK(decode(pongs[0]).u(0) == 77);
    CHECK(of_type(hal, 'H').size() == 6);  // boot + five answers to V
}

TEST_CASE("bad lines: RX_ERROR in the next frame, E,RXERR at most once a second") {
    FakeHal hal;
    Firmware fw(hal);
    fw.begin(0, false);
    run(fw, hal, 50);
    hal.send("$M,1,2,1500,1500*0000\n");  // bad CRC: never acted on
    hal.send(line("H,0,a,b,1,EA40,0"));    // wrong direction
    run(fw, hal, 50);  // frames at +10 ms (flagged) and +30 ms (clear)
    CHECK(fw.bad_lines() == 2);
    auto events = of_type(hal, 'E');
    REQUIRE(events.size() == 1);
    CHECK(std::string(decode(events[0]).word(0)) == "RXERR");
    CHECK(decode(events[0]).i(1) == 2);
    const auto frames = of_type(hal, 'S');
    bool flagged = false;
    for (const auto& f : frames) flagged |= (decode(f).u(7) & flags::RX_ERROR) != 0;
    CHECK(flagged);
    CHECK((decode(frames.back()).u(7) & flags::RX_ERROR) == 0);  // only the next frame
    hal.send("garbage\n");
    run(fw, hal, 500);
    CHECK(of_type(hal, 'E').size() == 1);  // within the second: held back
    run(fw, hal, 600);
    events = of_type(hal, 'E');
    REQUIRE(events.size() == 2);
    CHECK(decode(events[1]).i(1) == 3);
    CHECK((fw.status_flags() & flags::FAILSAFE) != 0);  // and nothing moved
}

TEST_CASE("C commands: calibration, max range, median, bad key and value") {
    FakeHal hal;
    Firmware fw(hal);
    fw.begin(0, false);
    const char* cmds[] = {"C,1,CAL,1", "C,2,CAL,2", "C,3,MAXRANGE,3000", "C,4,MEDIAN,1",
                          "C,5,MEDIAN,2", "C,6,FOO,7", "C,7,CAL,5", "C,8,CAL,3", "C,9,CAL,4",
                          "C,10,MAXRANGE,100"};
    std::vector<std::string> seen;
    bool calibrating_after_2 = false;
    for (const char* c : cmds) {
        hal.send(line(c));
        run(fw, hal, 3);
        if (std::strcmp(c, "C,2,CAL,2") == 0) calibrating_after_2 = (fw.status_flags() & flags::CALIBRATING) != 0;
    }
    for (const auto& l : of_type(hal, 'E')) {
        const proto::Message m = decode(l);
        seen.push_back(std::string(m.word(0)) + "," + std::to_string(m.i(1)));
    }
    CHECK(seen == std::vector<std::string>{"CAL,1", "CAL,2", "SET,3000", "SET,1", "BADVAL,2",
                                           "BADKEY,7", "BADVAL,5", "CAL,3", "CAL,4", "BADVAL,100"});
    CHECK(calibrating_after_2);
    CHECK_FALSE((fw.status_flags() & flags::CALIBRATING) != 0);
    CHECK(hal.calibrations == 4);
    CHECK(fw.sweep().max_range_mm() == 3000);
    hal.compass_present = false;
    hal.send(line("C,11,CAL,1"));
    run(fw, hal, 3);
    CHECK(std::string(decode(of_type(hal, 'E').back()).word(0)) == "CALFAIL");
}

TEST_CASE("compass missing: heading '-' and COMPASS_FAULT, frames keep coming") {
    FakeHal hal;
    hal.compass_present = false;
    Firmware fw(hal);
    fw.begin(0, false);
    run(fw, hal, 200);
    const auto frames = of_type(hal, 'S');
    CHECK(frames.size() == 10);
    const proto::Message s = decode(frames.back());
    CHECK(s.is_none(4));
    CHECK((s.u(7) & flags::COMPASS_FAULT) != 0);
    hal.compass_present = true;
    hal.bearing = 3600;  // out of range: also a fault
    run(fw, hal, 40);
    CHECK(decode(of_type(hal, 'S').back()).is_none(4));
    hal.bearing = 900;
    run(fw, hal, 40);
    CHECK(decode(of_type(hal, 'S').back()).u(4) == 900);
}

TEST_CASE("rangers through the core: triggers every 30 ms, distances in the frame") {
    FakeHal hal;
    Firmware fw(hal);
    fw.begin(0, false);
    fw.poll();
    REQUIRE(hal.triggers.size() == 1);
    CHECK(hal.triggers[0] == 0);
    const uint32_t t0 = uint32_t(hal.now_us);
    hal.edges = {true, true, t0 + 450, t0 + 450 + 5000, false};
    run(fw, hal, 100);
    // left, front, right, then left again, or side_left with the side pair
    CHECK(hal.triggers == std::vector<int>{0, 1, 2, 3 % rangers::COUNT});
    const proto::Message s = decode(of_type(hal, 'S').back());
    CHECK(s.u(1) == 850);
    CHECK(s.is_none(2));
    CHECK(s.is_none(3));
    hal.echo_level[1] = true;  // front stuck high
    run(fw, hal, 100);
    CHECK((decode(of_type(hal, 'S').back()).u(7) & flags::RANGER_FAULT) != 0);
}

TEST_CASE("the side pair: an R immediately before every S with its t_ms; none without the pair") {
    FakeHal hal;
    Firmware fw(hal);
    fw.begin(0, false);
    // 200 ms, one pass every 100 us: side_left (ranger 3) hears 2824 us = 480 mm at each of
    // its pings, every other ranger hears nothing.
    for (int pass = 0; pass < 2000; ++pass) {
        const size_t pinged = hal.triggers.size();
        fw.poll();
        if (hal.triggers.size() > pinged && hal.triggers.back() == 3) {
            const uint32_t t0 = uint32_t(hal.now_us);
            hal.edges = {true, true, t0 + 450, t0 + 450 + 2824, false};
        }
        hal.now_us += 100;
    }
    const auto frames = of_type(hal, 'S');
    REQUIRE(frames.size() == 10);
#if UGV_SIDE_RANGERS
    CHECK(hal.triggers == std::vector<int>{0, 1, 2, 3, 4, 0, 1});  // 30 ms apart from boot
    CHECK(of_type(hal, 'R').size() == frames.size());
    int with_reading = 0;
    for (size_t j = 1; j < hal.tx.size(); ++j) {
        if (hal.tx[j][1] != 'S') continue;
        const proto::Message s = decode(hal.tx[j]);
        REQUIRE(hal.tx[j - 1][1] == 'R');
        const proto::Message r = decode(hal.tx[j - 1]);
        CHECK(r.seq == uint16_t(s.seq - 1));
        CHECK(r.u(0) == s.u(0));
        CHECK(r.is_none(2));  // side_right heard nothing
        // side_left: no reading until its first echo (90 ms after boot) has ended
        if (!r.is_none(1)) {
            CHECK(r.u(1) == 480);
            ++with_reading;
        }
    }
    CHECK(with_reading >= 5);
    CHECK((decode(frames.back()).u(7) & flags::RANGER_FAULT) == 0);
    hal.echo_level[4] = true;  // side_right stuck high: its fault shows in the S
    run(fw, hal, 160);
    CHECK((decode(of_type(hal, 'S').back()).u(7) & flags::RANGER_FAULT) != 0);
    CHECK(decode(of_type(hal, 'R').back()).is_none(2));
    CHECK(decode(of_type(hal, 'R').back()).is_none(1));  // side_left heard nothing at 240 ms
#else
    CHECK(hal.triggers == std::vector<int>{0, 1, 2, 0, 1, 2, 0});
    CHECK(of_type(hal, 'R').empty());
    CHECK(hal.tx.size() == frames.size() + 1);  // the hello and the frames, nothing else
#endif
}

TEST_CASE("watchdog reset: E,WDT,1 after the hello and the flag in every frame") {
    FakeHal hal;
    Firmware fw(hal);
    fw.begin(3, true);
    REQUIRE(hal.tx.size() == 2);
    CHECK(hal.tx[1] == line("E,1,WDT,1"));
    run(fw, hal, 100);
    CHECK((decode(of_type(hal, 'S').back()).u(7) & flags::WATCHDOG_RESET) != 0);
}

TEST_CASE("a slow pass sets LOOP_OVERRUN in the next frame only") {
    FakeHal hal;
    Firmware fw(hal);
    fw.begin(0, false);
    run(fw, hal, 30);
    hal.now_us += 5001;  // one pass came 5.1 ms after the previous one
    run(fw, hal, 30);
    bool seen = false;
    for (const auto& f : of_type(hal, 'S')) seen |= (decode(f).u(7) & flags::LOOP_OVERRUN) != 0;
    CHECK(seen);
    CHECK_FALSE((decode(of_type(hal, 'S').back()).u(7) & flags::LOOP_OVERRUN) != 0);
}

TEST_CASE("a full transmit buffer drops lines but their sequence numbers are used") {
    FakeHal hal;
    Firmware fw(hal);
    fw.begin(0, false);
    hal.tx_room = 0;
    run(fw, hal, 40);
    hal.tx_room = 1000;
    run(fw, hal, 20);
    const auto frames = of_type(hal, 'S');
    REQUIRE(!frames.empty());
    CHECK(decode(frames[0]).seq > 1);  // a gap the host counts as lost lines
    CHECK(fw.dropped_lines() >= 2);
}

TEST_CASE("stale M: only a newer seq moves the pulses or clears the failsafe") {
    FakeHal hal;
    Firmware fw(hal);
    fw.begin(0, false);
    hal.send(line("M,40000,0,1250,1750"));  // the first M after boot: any seq
    run(fw, hal, 5);
    CHECK(hal.pulse_s1 == 1250);
    hal.send(line("M,40000,1,1000,1000"));  // same seq: stale
    hal.send(line("M,39999,1,1000,1000"));  // older: stale
    run(fw, hal, 5);
    CHECK(hal.pulse_s1 == 1250);
    CHECK(fw.stale_commands() == 2);
    CHECK(fw.bad_lines() == 2);
    run(fw, hal, 300);  // the failsafe trips; a replayed old M must not re-arm it
    bool flagged = false;
    for (const auto& f : of_type(hal, 'S')) flagged |= (decode(f).u(7) & flags::RX_ERROR) != 0;
    CHECK(flagged);
    REQUIRE((fw.status_flags() & flags::FAILSAFE) != 0);
    hal.send(line("M,40000,2,1250,1750"));
    run(fw, hal, 5);
    CHECK((fw.status_flags() & flags::FAILSAFE) != 0);
    CHECK(hal.pulse_s1 == 1500);
    // 40000 + 32767 wraps to 7231: the newest seq still counted as newer; one more is older.
    hal.send(line("M,7231,3,1400,1600"));
    run(fw, hal, 5);
    CHECK(hal.pulse_s1 == 1400);
    CHECK((fw.status_flags() & flags::FAILSAFE) == 0);
    hal.send(line("M,40000,4,1000,1000"));  // 32769 behind 7231 ... i.e. not in 1..32767 ahead
    run(fw, hal, 5);
    CHECK(hal.pulse_s1 == 1400);
    CHECK(fw.stale_commands() == 4);
    // X is always accepted, whatever its seq.
    hal.send(line("X,1"));
    run(fw, hal, 5);
    CHECK(hal.pulse_s1 == 1500);
}

TEST_CASE("stale M: a host hello lets the next M through whatever its seq") {
    FakeHal hal;
    Firmware fw(hal);
    fw.begin(0, false);
    hal.send(line("M,500,0,1250,1750"));
    run(fw, hal, 5);
    hal.send(line("V,0,ugv-pi,0.1.0,1,EA40"));  // the host reopened the port: seq from 0
    hal.send(line("M,1,0,1300,1700"));
    run(fw, hal, 5);
    CHECK(hal.pulse_s1 == 1300);
    CHECK(fw.stale_commands() == 0);
    hal.send(line("M,1,0,1000,1000"));  // and the rule applies again from there
    run(fw, hal, 5);
    CHECK(hal.pulse_s1 == 1300);
    CHECK(fw.stale_commands() == 1);
}

TEST_CASE("a flood without line ends raises RX_ERROR in every frame while it lasts") {
    FakeHal hal;
    Firmware fw(hal);
    fw.begin(0, false);
    run(fw, hal, 50);
    const size_t before = of_type(hal, 'S').size();
    for (int k = 0; k < 10; ++k) {  // 10 x 20 ms, 200 bytes of garbage in each
        hal.send(std::string(200, 'Z'));
        run(fw, hal, 20);
    }
    const auto frames = of_type(hal, 'S');
    REQUIRE(frames.size() >= before + 9);
    int flagged = 0;
    for (size_t i = before + 1; i < frames.size(); ++i)
        flagged += (decode(frames[i]).u(7) & flags::RX_ERROR) != 0;
    CHECK(flagged == int(frames.size() - before - 1));
    CHECK(fw.dropped_rx_bytes() == 2000);
    CHECK(fw.bad_lines() == 0);  // no line end: no line yet
    run(fw, hal, 40);
    CHECK((decode(of_type(hal, 'S').back()).u(7) & flags::RX_ERROR) == 0);  // quiet again
    hal.send("\n");
    run(fw, hal, 5);
    CHECK(fw.bad_lines() == 1);  // the whole flood was one overlong line
}

TEST_CASE("a CR-terminated ping from a terminal is answered") {
    FakeHal hal;
    Firmware fw(hal);
    fw.begin(0, false);
    hal.send("$I,7,42*FE5E\r");
    run(fw, hal, 5);
    const auto pongs = of_type(hal, 'P');
    REQUIRE(pongs.size() == 1);
    CHECK(decode(pongs[0]).u(0) == 42);
    CHECK(fw.bad_lines() == 0);
}

TEST_CASE("lost encoder edges: ENCODER_ERROR in the next frame, E,ENCERR with the total") {
    FakeHal hal;
    Firmware fw(hal);
    fw.begin(0, false);
    run(fw, hal, 50);
    CHECK(of_type(hal, 'E').empty());
    hal.enc_errors = 3;
    run(fw, hal, 50);
    auto events = of_type(hal, 'E');
    REQUIRE(events.size() == 1);
    CHECK(std::string(decode(events[0]).word(0)) == "ENCERR");
    CHECK(decode(events[0]).i(1) == 3);
    const auto frames = of_type(hal, 'S');
    int flagged = 0;
    for (const auto& f : frames) flagged += (decode(f).u(7) & flags::ENCODER_ERROR) != 0;
    CHECK(flagged == 1);  // only the frame after the change
    hal.enc_errors = 5;
    run(fw, hal, 500);
    CHECK(of_type(hal, 'E').size() == 1);  // within the second: held back
    run(fw, hal, 500);
    events = of_type(hal, 'E');
    REQUIRE(events.size() == 2);
    CHECK(decode(events[1]).i(1) == 5);
}

TEST_CASE("the boot counter is stored once, after a stable run, never at boot") {
    FakeHal hal;
    Firmware fw(hal);
    fw.begin(7, false);
    CHECK(hal.stored_boot_counts.empty());
    run(fw, hal, Firmware::BOOT_COUNT_COMMIT_MS - 10);
    CHECK(hal.stored_boot_counts.empty());  // a reset loop shorter than this never writes
    run(fw, hal, 20);
    CHECK(hal.stored_boot_counts == std::vector<uint16_t>{7});
    run(fw, hal, 2 * Firmware::BOOT_COUNT_COMMIT_MS);
    CHECK(hal.stored_boot_counts == std::vector<uint16_t>{7});
    CHECK(fw.boot_count_stored());
}

TEST_CASE("idle: not after a frame tick that started a compass read, nor once the clock moved") {
    FakeHal hal;
    Firmware fw(hal);
    fw.begin(0, false);
    fw.poll();  // the first frame tick is at boot: the compass read starts
    CHECK_FALSE(fw.idle(hal.millis()));
    CHECK(of_type(hal, 'S').empty());
    fw.poll();  // the very next pass finishes it and sends the frame
    CHECK(fw.idle(hal.millis()));
    CHECK(of_type(hal, 'S').size() == 1);
    hal.now_us += 1000;  // a millis tick after the pass read the clock: one more pass first
    CHECK_FALSE(fw.idle(hal.millis()));
    fw.poll();
    CHECK(fw.idle(hal.millis()));
    hal.compass_present = false;  // a compass that does not answer: the frame goes out at once
    hal.advance_ms(19);
    fw.poll();
    CHECK(fw.idle(hal.millis()));
    CHECK(of_type(hal, 'S').size() == 2);
}
