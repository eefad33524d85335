#include "firmware.h"

#include <string.h>

#include "config.h"

namespace {

// Per-channel inversion (config.h): mirror a pulse width about the 1500 us idle.
inline uint16_t output_us(uint16_t us, bool invert) {
    return invert ? static_cast<uint16_t>(2 * Firmware::PULSE_IDLE_US - us) : us;
}

constexpr uint16_t HEADING_MAX_DECIDEG = 3599;

}  // namespace

void Firmware::begin(uint16_t boot_count, bool watchdog_reset) {
    boot_count_ = boot_count;
    watchdog_reset_ = watchdog_reset;
    const uint32_t now_ms = hal_.millis();
    const uint32_t now_us = hal_.micros();
    failsafe_.begin(now_ms);
    motor_order_.restart();
    begin_ms_ = now_ms;
    apply_pulses(PULSE_IDLE_US, PULSE_IDLE_US);
    sweep_.begin(now_us, UGV_RANGER_MAX_MM, UGV_RANGER_MEDIAN != 0);
    next_frame_ms_ = now_ms;  // the first frame follows the hello at once
    last_pass_us_ = now_us;
    send_hello();
    if (watchdog_reset) send_event("WDT", 1);
}

void Firmware::poll() {
    const uint32_t now_us = hal_.micros();
    if (now_us - last_pass_us_ > LOOP_BOUND_US) overrun_ = true;
    last_pass_us_ = now_us;
    const uint32_t now_ms = hal_.millis();
    pass_ms_ = now_ms;

    // 1. Finish a compass read started in the previous pass, then send the frame. Done before
    //    any command so that a C,CAL cannot move the register pointer in between.
    if (compass_pending_) {
        compass_pending_ = false;
        uint16_t bearing = 0;
        compass_ok_ = hal_.compass_finish(bearing) && bearing <= HEADING_MAX_DECIDEG;
        if (compass_ok_) heading_decideg_ = bearing;
        send_frame();
    }

    // 2. Received bytes, until one message has been acted on (the rest waits a pass).
    proto::Message m;
    for (uint8_t i = 0; i < MAX_BYTES_PER_PASS; ++i) {
        const int16_t byte = hal_.read_byte();
        if (byte < 0) break;
        if (rx_.feed(static_cast<uint8_t>(byte), m) == proto::StreamReceiver::Result::Message) {
            handle(m, now_ms);
            break;
        }
    }

    // 3. Failsafe.
    if (failsafe_.expired(now_ms)) {
        apply_pulses(PULSE_IDLE_US, PULSE_IDLE_US);
        send_event("FAILSAFE", 1);
    }

    // 4. Rangers: edges of the one being measured, then the next ping when it is due.
    sweep_.poll(now_us, hal_.ranger_take_edges());
    if (sweep_.due(now_us)) {
        const uint8_t i = sweep_.next();
        if (sweep_.start(now_us, hal_.ranger_echo_high(i))) hal_.ranger_trigger(i);
    }

    // 5. Frame tick every 20 ms: start the compass read; the frame goes out in the next pass
    //    (or now, if the compass did not answer).
    if (static_cast<int32_t>(now_ms - next_frame_ms_) >= 0) {
        next_frame_ms_ += FRAME_PERIOD_MS;
        if (static_cast<int32_t>(now_ms - next_frame_ms_) >= 0)
            next_frame_ms_ = now_ms + FRAME_PERIOD_MS;  // fell behind: no burst of frames
        if (hal_.compass_start()) {
            compass_pending_ = true;
        } else {
            compass_ok_ = false;
            send_frame();
        }
    }

    // 6. The counts of bad lines and of lost encoder edges, each at most once a second and
    //    only when it changed.
    if (rxerr_report_.due(bad_lines(), now_ms))
        send_event("RXERR", static_cast<int32_t>(bad_lines()));
    if (encerr_report_.due(encoder_errors_, now_ms))
        send_event("ENCERR", static_cast<int32_t>(encoder_errors_));

    // 7. The boot counter, once per boot after a stable run (EEPROM wear, README.md).
    if (!boot_stored_ && now_ms - begin_ms_ >= BOOT_COUNT_COMMIT_MS) {
        boot_stored_ = true;
        hal_.store_boot_count(boot_count_);
    }
}

void Firmware::handle(const proto::Message& m, uint32_t now_ms) {
    switch (m.type) {
        case 'V':
            motor_order_.restart();  // the host restarts its seq at 0 on every open
            send_hello();
            break;
        case 'M':
            if (!motor_order_.accept(m.seq)) {
                ++stale_;  // a stale M is a bad line: ignored, counted, RX_ERROR
                break;
            }
            apply_pulses(static_cast<uint16_t>(m.u(1)), static_cast<uint16_t>(m.u(2)));
            if (failsafe_.feed(now_ms)) send_event("FAILSAFE", 0);
            break;
        case 'X':
            apply_pulses(PULSE_IDLE_US, PULSE_IDLE_US);
            if (failsafe_.feed(now_ms)) send_event("FAILSAFE", 0);
            break;
        case 'I': {
            proto::Message pong;
            pong.type = 'P';
            pong.set_u(0, m.u(0));
            pong.set_u(1, hal_.millis());
            send(pong);
            break;
        }
        case 'C':
            handle_command(m.word(0), m.i(1));
            break;
        default:
            break;  // the receiver only lets host messages through
    }
}

void Firmware::handle_command(const char* key, int32_t value) {
    if (strcmp(key, "CAL") == 0) {
        if (value < 1 || value > 4) {
            send_event("BADVAL", value);
        } else if (hal_.compass_calibrate()) {
            if (value == 1) calibrating_ = true;
            if (value == 4) calibrating_ = false;
            send_event("CAL", value);
        } else {
            send_event("CALFAIL", value);
        }
    } else if (strcmp(key, "MAXRANGE") == 0) {
        if (value >= rangers::MAX_RANGE_LO_MM && value <= rangers::MAX_MM &&
            sweep_.set_max_range_mm(static_cast<uint16_t>(value))) {
            send_event("SET", value);
        } else {
            send_event("BADVAL", value);
        }
    } else if (strcmp(key, "MEDIAN") == 0) {
        if (value == 0 || value == 1) {
            sweep_.set_median(value == 1);
            send_event("SET", value);
        } else {
            send_event("BADVAL", value);
        }
    } else {
        send_event("BADKEY", value);
    }
}

void Firmware::apply_pulses(uint16_t s1_us, uint16_t s2_us) {
    s1_us_ = s1_us;
    s2_us_ = s2_us;
    hal_.set_pulses(output_us(s1_us, UGV_INVERT_S1 != 0), output_us(s2_us, UGV_INVERT_S2 != 0));
}

void Firmware::send(proto::Message& m) {
    // Every line takes a sequence number, even one the transmit buffer had no room for: the
    // host then sees the gap and counts the line as lost.
    m.seq = tx_seq_++;
    char line[proto::MAX_LINE_BYTES];
    const size_t n = proto::encode(m, line, sizeof line);
    if (n == 0 || !hal_.write_line(line, static_cast<uint8_t>(n))) ++dropped_;
}

void Firmware::send_hello() {
    proto::Message m;
    m.type = 'H';
    m.set_word(0, UGV_FIRMWARE_NAME);
    m.set_word(1, UGV_FIRMWARE_VERSION);
    m.set_u(2, proto::PROTOCOL_VERSION);
    m.set_u(3, proto::MESSAGE_SET_HASH);
    m.set_u(4, boot_count_);
    send(m);
}

void Firmware::send_event(const char* code, int32_t value) {
    proto::Message m;
    m.type = 'E';
    m.set_word(0, code);
    m.set_i(1, value);
    send(m);
}

uint8_t Firmware::status_flags() const {
    uint8_t f = 0;
    if (failsafe_.active()) f |= flags::FAILSAFE;
    if (!compass_ok_) f |= flags::COMPASS_FAULT;
    if (sweep_.any_fault()) f |= flags::RANGER_FAULT;
    if (bad_flag_.changed(bad_lines()) || dropped_flag_.changed(rx_.dropped_bytes()))
        f |= flags::RX_ERROR;
    if (watchdog_reset_) f |= flags::WATCHDOG_RESET;
    if (calibrating_) f |= flags::CALIBRATING;
    if (overrun_) f |= flags::LOOP_OVERRUN;
    if (encerr_flag_.changed(encoder_errors_)) f |= flags::ENCODER_ERROR;
    return f;
}

void Firmware::put_ranges(proto::Message& m, uint8_t first, uint8_t count) const {
    for (uint8_t k = 0; k < count; ++k) {
        const uint16_t mm = sweep_.reading_mm(static_cast<uint8_t>(first + k));
        if (mm == rangers::NO_ECHO) m.set_none(static_cast<uint8_t>(1 + k));
        else m.set_u(static_cast<uint8_t>(1 + k), mm);
    }
}

void Firmware::send_frame() {
    const uint32_t t_ms = hal_.millis();
#if UGV_SIDE_RANGERS
    // The side pair's R goes immediately before its S, with the same t_ms (SPEC.md section 2).
    proto::Message r;
    r.type = 'R';
    r.set_u(0, t_ms);
    put_ranges(r, rangers::FORWARD_COUNT, rangers::SIDE_COUNT);
    send(r);
#endif
    proto::Message m;
    m.type = 'S';
    m.set_u(0, t_ms);
    put_ranges(m, 0, rangers::FORWARD_COUNT);
    if (compass_ok_) m.set_u(4, heading_decideg_);
    else m.set_none(4);
    int32_t left = 0, right = 0;
    hal_.encoder_totals(left, right, encoder_errors_);
    m.set_i(5, left);
    m.set_i(6, right);
    m.set_u(7, status_flags());
    bad_flag_.frame_sent(bad_lines());
    dropped_flag_.frame_sent(rx_.dropped_bytes());
    encerr_flag_.frame_sent(encoder_errors_);
    overrun_ = false;
    send(m);
}
