/* simavr tests of the vehicle firmware: runs the ELF of either board (ATmega328P or
 * ATmega2560, 16 MHz) with the simulated parts of parts.c on its pins and checks what comes
 * out, one scenario per run.
 *
 *   smoke FIRMWARE.elf [--board uno|mega] [--side-rangers] [--scenario NAME] [--no-compass]
 *         [--uart-log PATH] [--enc-period-us P] [--ranger N]
 *
 * --side-rangers: the ELF is the side ranger build (five rangers, hello msgset 85D8, an R line
 * before every S, checked wherever the link is); the scenarios below then cover the side pair
 * too (README.md). Without it, no R line may come.
 *
 * Scenarios (README.md lists what each asserts):
 *   basic      hello, idle pulses, an M, the failsafe, a ping, frames at 50 Hz, rangers
 *              (left 850, front 1200, right 2000 mm, right silent from 800 ms), encoders
 *              (40 counts forward left, 20 back right, one edge per ms from 600 ms), compass
 *   noecho     front: echo held high 38 ms (an HC-SR04 that hears nothing); right: unplugged
 *              with the pull-down of the wiring notes
 *   unplugged  right: unplugged, its echo line floating (flips at random)
 *   watchdog   a cold boot with garbage in r2 and MCUSR cleared, then a main-loop hang: the
 *              watchdog reset is reported after a bootloader cleared MCUSR
 *   stall      a 90 ms stall survived, the reset button, then a hang: only the hang is the watchdog
 *   eeprom     a reset loop leaves the boot counter alone; a stable run stores it once
 *   stuckbus   the compass holds SDA low mid-byte; the firmware frees the bus
 *   flood      bad lines between the commands, then garbage without any line end
 *   terminal   CR- and CR LF-terminated commands, as a terminal sends them
 *   stale      an old M after the failsafe must not re-arm the motors
 *   encoders   both encoders stepping fast (--enc-period-us, 2000 steps each)
 *   ranges     one ranger (--ranger N, default 0: left) from 2 cm to 4 m: the error of every
 *              reading
 * Every run also prints its simulated and wall time, the longest main-loop pass and the longest
 * stretch with interrupts off (the worst latency of an echo or encoder edge), in CPU cycles.
 * Prints one "check NAME: PASS|FAIL detail" line per check, "value NAME=..." lines, and the
 * closing line "N passed, N failed". Exit status 0 only if every check passed. */
#include <math.h>
#include <stdarg.h>
#include <time.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "parts.h"

static int passed, failed;

static void check(int ok, const char* name, const char* fmt, ...) {
    va_list ap;
    printf("check %s: %s ", name, ok ? "PASS" : "FAIL");
    va_start(ap, fmt);
    vprintf(fmt, ap);
    va_end(ap);
    printf("\n");
    if (ok) ++passed; else ++failed;
}

/* The firmware under test: 3 rangers, or 5 with --side-rangers (the side ranger build, whose
 * hello says 85D8 and which sends an R line before every S). */
static int nrangers = FORWARD_RANGERS;
static const char* const RANGER_NAME[RANGERS] = {"left", "front", "right", "side_left", "side_right"};

/* Full sweeps in `ms`, one ping every 30 ms: a sweep takes 90 ms (11 Hz), 150 ms with the side
 * pair (6.7 Hz). */
static double sweep_ms(void) { return 30.0 * nrangers; }
static int sweeps_in(double ms) { return (int)(ms / sweep_ms()); }

/* ---------------------------------------------------------------- frames */
static int is_frame(const line_t* l) { return l->valid && !strcmp(l->field[0], "S") && l->nfields == 10; }
static int is_side_line(const line_t* l) { return l->valid && !strcmp(l->field[0], "R") && l->nfields == 5; }
static unsigned frame_flags(const line_t* l) { return (unsigned)strtoul(l->field[9], NULL, 16); }
static double frame_t(const line_t* l) { return atof(l->field[2]); }

/* Frames arriving in [from_ms, to_ms) of simulated time. */
#define FOR_FRAMES(l, from_ms, to_ms) \
    for (const line_t* l = lines; l < lines + line_count; ++l) \
        if (is_frame(l) && l->t_ms >= (from_ms) && l->t_ms < (to_ms))

static int count_frames(double from_ms, double to_ms) {
    int n = 0;
    FOR_FRAMES(l, from_ms, to_ms) ++n;
    return n;
}

static int frames_flagged(double from_ms, double to_ms, unsigned flag) {
    int n = 0;
    FOR_FRAMES(l, from_ms, to_ms) n += (frame_flags(l) & flag) != 0;
    return n;
}

static const line_t* last_frame(void) {
    for (int i = line_count - 1; i >= 0; --i)
        if (is_frame(&lines[i])) return &lines[i];
    return NULL;
}

static void check_pulses(const char* name, double s1, double s2, double window_ms) {
    char n1[64], n2[64];
    snprintf(n1, sizeof n1, "%s_s1", name);
    snprintf(n2, sizeof n2, "%s_s2", name);
    const int expected = (int)(window_ms / 20.0);
    check(pulse[0].count >= expected - 1 && pulse[0].min_us >= s1 - 2 && pulse[0].max_us <= s1 + 2, n1,
          "%d pulses %.2f..%.2f us (want %.0f +- 2)", pulse[0].count, pulse[0].min_us, pulse[0].max_us, s1);
    check(pulse[1].count >= expected - 1 && pulse[1].min_us >= s2 - 2 && pulse[1].max_us <= s2 + 2, n2,
          "%d pulses %.2f..%.2f us (want %.0f +- 2)", pulse[1].count, pulse[1].min_us, pulse[1].max_us, s2);
}

/* Every line valid, sequence numbers consecutive within each boot, frames at 50 Hz with t_ms
 * 20 ms apart, no LOOP_OVERRUN. */
static void check_link_overrun(double from_ms, double to_ms, int load_allowed) {
    int bad = 0, seq_ok = 1, last_seq = -1, last_boot = -1, period_ok = 1;
    double prev_t = -1;
    for (int i = 0; i < line_count; ++i) {
        const line_t* l = &lines[i];
        if (!l->valid) {
            ++bad;
            continue;
        }
        const int seq = atoi(l->field[1]);
        if (l->boot != last_boot) last_seq = -1, prev_t = -1;
        if (last_seq >= 0 && seq != last_seq + 1) seq_ok = 0;
        last_seq = seq;
        last_boot = l->boot;
        if (is_frame(l)) {
            const double t = frame_t(l);
            if (prev_t >= 0 && (t - prev_t < 19 || t - prev_t > 21)) period_ok = 0;
            prev_t = t;
        }
    }
    check(bad == 0, "all_lines_valid", "%d of %d lines bad", bad, line_count);
    check(seq_ok, "seq_consecutive", "last seq %d", last_seq);
    const int frames = count_frames(from_ms, to_ms), expect = (int)((to_ms - from_ms) / 20.0);
    check(frames >= expect - 1 && frames <= expect + 1, "frames_50hz", "%d frames in %.0f ms", frames, to_ms - from_ms);
    if (!load_allowed) check(period_ok, "frame_period_20ms", "t_ms steps of 20 ms");
    const int overruns = frames_flagged(0, 1e12, 0x40);
    if (!load_allowed) check(overruns == 0, "no_loop_overrun", "%d frames with LOOP_OVERRUN", overruns);
}

/* The side ranger build: an R immediately before every S, with its t_ms and the seq just before
 * the frame's, and no R without its S. The three-ranger build: no R at all. */
static void check_side_lines(void) {
    int frames = 0, paired = 0, side = 0, unpaired = 0;
    for (int i = 0; i < line_count; ++i) {
        const line_t* l = &lines[i];
        if (is_side_line(l)) {
            ++side;
            const line_t* s = i + 1 < line_count ? &lines[i + 1] : NULL;
            if (!s || !is_frame(s) || strcmp(s->field[2], l->field[2]) || atoi(s->field[1]) != (atoi(l->field[1]) + 1) % 65536)
                ++unpaired;
        }
        if (!is_frame(l)) continue;
        ++frames;
        const line_t* r = i > 0 ? &lines[i - 1] : NULL;
        paired += r && is_side_line(r) && !strcmp(r->field[2], l->field[2]) &&
                  atoi(r->field[1]) == (atoi(l->field[1]) + 65535) % 65536;
    }
    if (nrangers > FORWARD_RANGERS)
        check(frames > 0 && paired == frames && side == frames && unpaired == 0, "r_before_every_s",
              "%d of %d frames right after their R (same t_ms, seq - 1), %d R lines, %d without their S", paired,
              frames, side, unpaired);
    else
        check(side == 0, "no_r_line", "%d R lines from the three-ranger build", side);
}

static void check_link(double from_ms, double to_ms) {
    check_link_overrun(from_ms, to_ms, 0);
    check_side_lines();
}

/* Ranger i's reading for frame l as the firmware sent it: the S field, or for the side pair the
 * field of the R line right before it (NULL if that R is not there). */
static const char* ranger_field(const line_t* l, int i) {
    if (i < FORWARD_RANGERS) return l->field[3 + i];
    const line_t* r = l > lines ? l - 1 : NULL;
    return r && is_side_line(r) && !strcmp(r->field[2], l->field[2]) ? r->field[3 + i - FORWARD_RANGERS] : NULL;
}

/* Every frame from `from_ms` carries ranger i's distance `mm` (within 10 mm), or "-" if mm < 0. */
static void check_ranger(int i, double from_ms, double to_ms, double mm, const char* name) {
    int checked = 0, wrong = 0;
    char first[96] = "";
    FOR_FRAMES(l, 0, 1e12) {
        if (frame_t(l) < from_ms || frame_t(l) >= to_ms) continue;  /* when its readings were taken */
        const char* got = ranger_field(l, i);
        ++checked;
        const int ok = got && (mm < 0 ? !strcmp(got, "-") : strcmp(got, "-") && fabs(atof(got) - mm) <= 10.0);
        if (!got) got = "(no R)";
        if (!ok && !wrong++) snprintf(first, sizeof first, "t=%.0f got %s", frame_t(l), got);
    }
    check(checked >= 5 && wrong == 0, name, "%d of %d frames off %s%.0f %s", wrong, checked, mm < 0 ? "\"-\" " : "",
          mm < 0 ? 0 : mm, first);
}

static void send_motor(int seq, int s1, int s2, const char* end) {
    char body[48];
    snprintf(body, sizeof body, "M,%d,0,%d,%d", seq, s1, s2);
    host_send(body, end);
}

/* ---------------------------------------------------------------- basic */
#define RIGHT_SILENT_MS 800.0

static void scenario_basic(double end_ms) {
    sim_run_until(100);
    pulse_window(100, 200);
    sim_run_until(200);
    const line_t* hello = line_count ? &lines[0] : NULL;
    check(hello && hello->valid, "hello_first_line_valid", "%s", hello ? hello->text : "(no output)");
    if (hello && hello->valid) {
        check(hello->nfields == 7 && !strcmp(hello->field[0], "H"), "hello_type", "%d fields", hello->nfields);
        check(!strcmp(hello->field[1], "0"), "hello_seq_0", "seq=%s", hello->field[1]);
        check(!strcmp(hello->field[2], "ugv-fw"), "hello_firmware", "firmware=%s", hello->field[2]);
        check(!strcmp(hello->field[4], "1"), "hello_protocol", "protocol=%s", hello->field[4]);
        const char* msgset = nrangers > FORWARD_RANGERS ? "85D8" : "EA40";
        check(!strcmp(hello->field[5], msgset), "hello_msgset", "msgset=%s (want %s)", hello->field[5], msgset);
        printf("value hello=%s\n", hello->text);
        printf("value hello_ms=%.3f\n", hello->t_ms);
    }
    check_pulses("idle", 1500, 1500, 100);

    send_motor(0, 1250, 1750, "\n");
    sim_run_until(210);
    const line_t* cleared = find_line('E', "FAILSAFE", 0);
    check(cleared && !strcmp(cleared->field[3], "0"), "failsafe_cleared_event", "%s", cleared ? cleared->text : "none");
    const double command_ms = cleared ? cleared->t_ms : 200;
    sim_run_until(400);
    check(ocr_us[0] > 1249.9 && ocr_us[0] < 1250.1, "commanded_s1_ocr1a", "OCR1A gives %.1f us (want 1250)", ocr_us[0]);
    check(ocr_us[1] > 1749.9 && ocr_us[1] < 1750.1, "commanded_s2_ocr1b", "OCR1B gives %.1f us (want 1750)", ocr_us[1]);
    const double applied_ms = ocr_changed_ms[0];
    sim_run_until(500);
    const line_t* tripped = find_line('E', "FAILSAFE", command_ms + 1);
    check(tripped && !strcmp(tripped->field[3], "1"), "failsafe_tripped_event", "%s", tripped ? tripped->text : "none");
    /* Timed on the compare register, not on the events' arrival, which waits for the lines
     * queued before them (an R and an S take up to 9.3 ms). The timer is fed with the clock the
     * pass read as it began, and a pass that sends a frame before it reads the command has
     * spent up to ~3.7 ms by then: the idle comes that much before 250 ms after the M took
     * effect, never after 250 ms and a tick. */
    const double after = ocr_changed_ms[0] - applied_ms;
    check(ocr_us[0] > 1499.9 && ocr_us[0] < 1500.1 && after >= 245 && after <= 252, "failsafe_after_250ms",
          "OCR1A back to %.1f us %.1f ms after the M set it", ocr_us[0], after);
    pulse_window(500, 600);
    sim_run_until(600);
    check_pulses("failsafe", 1500, 1500, 100);

    const line_t* before = last_frame();
    const long enc_l0 = before ? atol(before->field[7]) : -999, enc_r0 = before ? atol(before->field[8]) : -999;
    const double enc_start_ms = sim_now_ms();
    encoder_run(0, 40, 1000 * CYCLES_PER_US, 1000 * CYCLES_PER_US);
    encoder_run(1, -20, 1000 * CYCLES_PER_US, 1000 * CYCLES_PER_US);
    host_send("I,1,4242", "\n");
    /* the right ranger (and side_right) falls silent at 800 ms */
    uint32_t echo_us[RANGERS];
    for (int i = 0; i < nrangers; ++i) echo_us[i] = ranger[i].echo_us;
    sim_run_until(RIGHT_SILENT_MS);
    ranger_set(2, RANGER_SILENT, 0);
    if (nrangers > FORWARD_RANGERS) ranger_set(4, RANGER_SILENT, 0);
    sim_run_until(end_ms);
    const line_t* pong = find_line('P', "4242", 600);
    check(pong != NULL, "pong", "%s", pong ? pong->text : "none");
    check_link(hello ? hello->t_ms : 0, end_ms);
    const line_t* last = last_frame();
    if (!last) {
        check(0, "last_frame", "no sensor frame");
        return;
    }
    printf("value last_frame=%s\n", last->text);
    check(!strcmp(last->field[5], "-"), "ranger_right_no_echo", "right=%s", last->field[5]);
    if (nrangers > FORWARD_RANGERS) {
        const char* side_right = ranger_field(last, 4);
        check(side_right && !strcmp(side_right, "-"), "ranger_side_right_no_echo", "side_right=%s",
              side_right ? side_right : "(no R)");
    }
    check(enc_l0 == 0 && enc_r0 == 0, "encoder_still_before_run", "left %ld right %ld before any edge", enc_l0, enc_r0);
    const long dl = atol(last->field[7]) - enc_l0, dr = atol(last->field[8]) - enc_r0;
    printf("value encoder_left_delta=%ld (want 40) encoder_right_delta=%ld (want -20)\n", dl, dr);
    check(dl == 40, "encoder_left_forward", "enc_left %ld -> %s (fed +40)", enc_l0, last->field[7]);
    check(dr == -20, "encoder_right_back", "enc_right %ld -> %s (fed -20)", enc_r0, last->field[8]);
    int trig_during = 0;  /* left/front triggers while the left encoder ran */
    for (int i = 0; i < 2; ++i)
        for (int k = 0; k < ranger[i].triggers && k < 256; ++k)
            if (ranger[i].trigger_ms[k] > enc_start_ms && ranger[i].trigger_ms[k] < encoder[0].done_ms) ++trig_during;
    check(encoder[0].done_ms > 0 && encoder[1].done_ms > 0 && trig_during > 0, "encoder_run_spans_trigger",
          "left run %.1f-%.1f ms with %d trigger(s), right run done %.1f ms", enc_start_ms, encoder[0].done_ms,
          trig_during, encoder[1].done_ms);
    const unsigned fl = frame_flags(last);
    check(fl & 0x01, "frame_failsafe_flag", "flags=%s", last->field[9]);
    check(!(fl & 0x80), "no_encoder_error", "flags=%s", last->field[9]);
    if (compass.present) {
        check(!strcmp(last->field[6], "1234"), "compass_heading", "heading=%s", last->field[6]);
        check(!(fl & 0x02), "compass_no_fault", "flags=%s", last->field[9]);
    } else {
        check(!strcmp(last->field[6], "-"), "compass_missing_heading", "heading=%s", last->field[6]);
        check(fl & 0x02, "compass_fault_flag", "flags=%s", last->field[9]);
    }

    /* rangers one at a time, >= 29 ms apart, left front right (side_left side_right) */
    int order_ok = 1, spacing_ok = 1, n = 0;
    double all[RANGERS * 256];
    for (int k = 0; k < 256; ++k)
        for (int i = 0; i < RANGERS; ++i)
            if (k < ranger[i].triggers) all[n++] = ranger[i].trigger_ms[k] + i * 1e-9;
    for (int a = 1; a < n; ++a)
        for (int b = a; b > 0 && all[b] < all[b - 1]; --b) {
            const double t = all[b];
            all[b] = all[b - 1];
            all[b - 1] = t;
        }
    for (int a = 1; a < n; ++a)
        if (all[a] - all[a - 1] < 29.0) spacing_ok = 0;
    /* sweep k: ranger i pinged after ranger i - 1 and before ranger 0 of sweep k + 1; the
     * rangers the firmware does not have are never pinged */
    for (int k = 0; k + 1 < ranger[0].triggers && k < 255; ++k)
        for (int i = 1; i < nrangers; ++i)
            if (!(ranger[i - 1].trigger_ms[k] < ranger[i].trigger_ms[k] && ranger[i].trigger_ms[k] < ranger[0].trigger_ms[k + 1]))
                order_ok = 0;
    for (int i = nrangers; i < RANGERS; ++i) order_ok &= ranger[i].triggers == 0;
    check(n >= 25 && spacing_ok, "ranger_pings_29ms_apart", "%d pings", n);
    const int side = nrangers > FORWARD_RANGERS;
    check(order_ok, side ? "ranger_order_lfr_side" : "ranger_order_lfr",
          side ? "left, front, right, side_left, side_right" : "left, front, right, no side pair");
    double sweep_max = 0;
    const int sweeps = ranger[0].triggers < 256 ? ranger[0].triggers - 1 : 255;
    for (int k = 0; k < sweeps; ++k) {
        const double d = ranger[0].trigger_ms[k + 1] - ranger[0].trigger_ms[k];
        if (d > sweep_max) sweep_max = d;
    }
    check(sweeps >= sweeps_in(end_ms) - 3 && sweep_max <= sweep_ms() + 10, side ? "ranger_sweep_150ms" : "ranger_sweep_10hz",
          "%d sweeps, longest %.2f ms", sweeps, sweep_max);

    /* Readings: from the end of each ranger's first echo (plus a pass) every frame carries the
     * distance generated; the right one "-" from its first ping after it fell silent (plus the
     * 5 ms rise window). */
    for (int i = 0; i < nrangers; ++i) {
        const int falls_silent = i == 2 || i == 4;
        double silent_from = 1e9;
        for (int k = 0; falls_silent && k < ranger[i].triggers && k < 256; ++k)
            if (ranger[i].trigger_ms[k] >= RIGHT_SILENT_MS) {
                silent_from = ranger[i].trigger_ms[k];
                break;
            }
        const double ready = ranger[i].trigger_ms[0] + (ECHO_DELAY_US + echo_us[i]) / 1000.0 + 1.0;
        char name[64];
        snprintf(name, sizeof name, "ranger_%s_distance", RANGER_NAME[i]);
        check_ranger(i, ready, falls_silent ? silent_from : end_ms, echo_mm(echo_us[i]), name);
        if (!falls_silent) continue;
        snprintf(name, sizeof name, "ranger_%s_silent_no_echo", RANGER_NAME[i]);
        check_ranger(i, silent_from + 6.0, end_ms, -1, name);
    }
    printf("value lines=%d triggers=%d,%d,%d,%d,%d\n", line_count, ranger[0].triggers, ranger[1].triggers,
           ranger[2].triggers, ranger[3].triggers, ranger[4].triggers);
}

/* ---------------------------------------------------------------- noecho, unplugged */
static void scenario_noecho(double end_ms) {
    ranger_set(1, RANGER_HOLD_HIGH, 0);
    ranger_set(2, RANGER_UNPLUGGED_PULLDOWN, 0);
    if (nrangers > FORWARD_RANGERS) {  /* the side pair the same way */
        ranger_set(3, RANGER_HOLD_HIGH, 0);
        ranger_set(4, RANGER_UNPLUGGED_PULLDOWN, 0);
    }
    sim_run_until(end_ms);
    check_link(50, end_ms);
    check_ranger(0, 50, end_ms, 850, "ranger_left_distance");
    check_ranger(1, 50, end_ms, -1, "ranger_front_held_high_no_echo");
    check_ranger(2, 50, end_ms, -1, "ranger_right_pulldown_no_echo");
    if (nrangers > FORWARD_RANGERS) {
        check_ranger(3, 50, end_ms, -1, "ranger_side_left_held_high_no_echo");
        check_ranger(4, 50, end_ms, -1, "ranger_side_right_pulldown_no_echo");
        check(ranger[3].triggers >= sweeps_in(end_ms) - 3, "side_left_pinged", "%d pings of side_left", ranger[3].triggers);
    }
    const int faults = frames_flagged(0, end_ms, 0x04);
    check(faults == 0, "no_ranger_fault", "%d frames with RANGER_FAULT (the held echo ends before its next ping)", faults);
    check(ranger[1].triggers >= sweeps_in(end_ms) - 3, "front_pinged", "%d pings of the front ranger", ranger[1].triggers);
}

/* The right ranger unplugged, or with the side pair side_right (on the Uno the echo on the
 * second pin-change group): the others read their distances. */
static void scenario_unplugged(double end_ms) {
    const int floating = nrangers > FORWARD_RANGERS ? 4 : 2;
    uint32_t echo_us[RANGERS];
    for (int i = 0; i < nrangers; ++i) echo_us[i] = ranger[i].echo_us;
    ranger_set(floating, RANGER_FLOATING, 0);
    sim_run_until(end_ms);
    check_link(50, end_ms);
    char name[64];
    for (int i = 0; i < nrangers; ++i) {
        if (i == floating) continue;
        const double ready = ranger[i].trigger_ms[0] + (ECHO_DELAY_US + echo_us[i]) / 1000.0 + 1.0;
        snprintf(name, sizeof name, "ranger_%s_distance", RANGER_NAME[i]);
        check_ranger(i, ready, end_ms, echo_mm(echo_us[i]), name);
    }
    snprintf(name, sizeof name, "ranger_%s_floating_no_echo", RANGER_NAME[floating]);
    check_ranger(floating, 50, end_ms, -1, name);
    const int first = ranger[floating].triggers ? (int)ranger[floating].trigger_ms[0] : 100;
    const int frames = count_frames(first + 10, end_ms), faults = frames_flagged(first + 10, end_ms, 0x04);
    check(frames > 0 && faults == frames, "ranger_fault_flagged", "%d of %d frames with RANGER_FAULT", faults, frames);
}

/* ---------------------------------------------------------------- watchdog, eeprom */
#define COLD_R2 0x08   /* r2 garbage that read as WDRF */
#define BOOT_R2 0xF7   /* r2 garbage without WDRF, left by the bootloader after a reset */

static const line_t* hello_of_boot(int boot) {
    for (int i = 0; i < line_count; ++i)
        if (lines[i].valid && lines[i].boot == boot && !strcmp(lines[i].field[0], "H")) return &lines[i];
    return NULL;
}

static int events_of_boot(int boot, const char* code) {
    int n = 0;
    for (int i = 0; i < line_count; ++i)
        n += lines[i].valid && lines[i].boot == boot && !strcmp(lines[i].field[0], "E") && lines[i].nfields > 2 &&
             !strcmp(lines[i].field[2], code);
    return n;
}

static int boot_frames_flagged(int boot, unsigned flag, int* frames) {
    int n = 0;
    *frames = 0;
    for (int i = 0; i < line_count; ++i)
        if (is_frame(&lines[i]) && lines[i].boot == boot) {
            ++*frames;
            n += (frame_flags(&lines[i]) & flag) != 0;
        }
    return n;
}

static void scenario_watchdog(double end_ms) {
    reset_power_on_behind_bootloader(COLD_R2);
    reset_emulate_bootloader(1, BOOT_R2);
    sim_run_until(300);
    int frames = 0;
    const int cold_flagged = boot_frames_flagged(0, 0x10, &frames);
    check(hello_of_boot(0) && events_of_boot(0, "WDT") == 0 && frames >= 10 && cold_flagged == 0, "cold_boot_not_watchdog",
          "r2=0x%02X MCUSR=0: %d E,WDT, %d of %d frames with WATCHDOG_RESET", COLD_R2, events_of_boot(0, "WDT"),
          cold_flagged, frames);
    for (int k = 0; k < 5; ++k) send_motor(k, 1250, 1750, "\n");
    sim_run_until(400);
    const double hang_ms = sim_now_ms();
    sim_hang_main_loop();
    sim_run_until(end_ms);
    check(resets == 1, "one_watchdog_reset", "%d reset(s)", resets);
    if (resets < 1) return;
    const double after = reset_ms[0] - hang_ms;
    check(after >= 60 && after <= 135, "reset_within_2_periods", "reset %.1f ms after the hang (interrupt, then reset)", after);
    const line_t* hello = hello_of_boot(1);
    check(hello != NULL && !strcmp(hello->field[1], "0"), "hello_after_reset", "%s", hello ? hello->text : "none");
    const int wdt = events_of_boot(1, "WDT");
    check(wdt == 1, "wdt_event_after_reset", "%d E,WDT after the reset (MCUSR cleared, r2=0x%02X)", wdt, BOOT_R2);
    const int flagged = boot_frames_flagged(1, 0x10, &frames);
    check(frames >= 5 && flagged == frames, "watchdog_flag_every_frame", "%d of %d frames", flagged, frames);
    check(pulse[0].last_width_us > 1498 && pulse[0].last_width_us < 1502 && pulse[1].last_width_us > 1498 &&
              pulse[1].last_width_us < 1502,
          "idle_after_reset", "S1 %.1f us, S2 %.1f us", pulse[0].last_width_us, pulse[1].last_width_us);
}

/* A stall of 90 ms (between the watchdog's interrupt and its reset) that the loop survives,
 * then the reset button, then a real hang: only the last is a watchdog reset. */
static void scenario_stall(void) {
    reset_power_on_behind_bootloader(COLD_R2);
    reset_emulate_bootloader(1, BOOT_R2);
    sim_run_until(300);
    sim_hang_main_loop();
    sim_run_until(390);
    sim_resume_main_loop();
    sim_run_until(600);
    check(resets == 0, "stall_survived", "%d reset(s) after a 90 ms stall", resets);
    check(frames_flagged(390, 600, 0x40) >= 1, "stall_overrun_reported", "LOOP_OVERRUN after the stall");
    check(count_frames(420, 600) >= 8, "frames_after_stall", "%d frames", count_frames(420, 600));
    check(events_of_boot(0, "WDT") == 0, "stall_no_wdt_event", "the board did not reset");
    sim_external_reset();
    sim_run_until(800);
    int frames = 0;
    const int flagged = boot_frames_flagged(1, 0x10, &frames);
    check(resets == 1 && hello_of_boot(1) && events_of_boot(1, "WDT") == 0 && frames >= 5 && flagged == 0,
          "button_reset_not_watchdog", "%d E,WDT, %d of %d frames with WATCHDOG_RESET (the stall's mark was cleared)",
          events_of_boot(1, "WDT"), flagged, frames);
    sim_hang_main_loop();
    sim_run_until(1000);
    check(resets == 2 && events_of_boot(2, "WDT") == 1, "hang_after_stall_is_watchdog",
          "%d reset(s), %d E,WDT after the last (the interrupt was re-armed)", resets, events_of_boot(2, "WDT"));
}

static void hang_and_wait_reset(double max_ms) {
    const int before = resets;
    sim_hang_main_loop();
    while (resets == before && sim_now_ms() < max_ms) sim_run_until(sim_now_ms() + 5);
}

static void scenario_eeprom(void) {
    const uint16_t erased = eeprom_word(0);
    /* A reset loop: every boot hangs 200 ms after its hello. */
    for (int k = 0; k < 4; ++k) {
        sim_run_until(sim_now_ms() + 200);
        hang_and_wait_reset(sim_now_ms() + 500);
    }
    sim_run_until(sim_now_ms() + 100);
    int same = 1;
    for (int b = 0; b <= resets; ++b) {
        const line_t* h = hello_of_boot(b);
        if (!h || strcmp(h->field[6], "0")) same = 0;
    }
    check(resets == 4 && same, "reset_loop_keeps_boot_number", "%d resets, every hello boot=0", resets);
    check(erased == 0xFFFF && eeprom_word(0) == 0xFFFF, "reset_loop_writes_nothing", "EEPROM word 0: %04X -> %04X",
          erased, eeprom_word(0));
    const double stable_from = sim_now_ms();
    sim_run_until(stable_from + 4500);
    const uint16_t at_4s5 = eeprom_word(0);
    sim_run_until(stable_from + 5600);
    check(at_4s5 == 0xFFFF && eeprom_word(0) == 0, "stored_after_stable_run", "EEPROM word 0: %04X at 4.5 s, %04X at 5.6 s",
          at_4s5, eeprom_word(0));
    hang_and_wait_reset(sim_now_ms() + 500);
    sim_run_until(sim_now_ms() + 100);
    const line_t* h = hello_of_boot(resets);
    check(h && !strcmp(h->field[6], "1"), "next_boot_counts_on", "%s", h ? h->text : "no hello");
}

/* ---------------------------------------------------------------- stuck bus */
#define STUCK_MS 300.0
#define STUCK_CLOCKS 3

static void scenario_stuckbus(double end_ms) {
    sim_run_until(STUCK_MS);
    compass_stick(STUCK_CLOCKS);
    sim_run_until(end_ms);
    check_link(50, end_ms);
    check(compass.recoveries == 1 && compass.clocks_seen == STUCK_CLOCKS, "bus_recovered",
          "%d recover(ies), SDA let go after %d SCL clocks", compass.recoveries, compass.clocks_seen);
    int faulted = 0, wrong_after = 0, after = 0;
    FOR_FRAMES(l, STUCK_MS, end_ms) {
        const int ok = !strcmp(l->field[6], "1234") && !(frame_flags(l) & 0x02);
        if (l->t_ms < STUCK_MS + 60) faulted += !ok;
        else {
            ++after;
            wrong_after += !ok;
        }
    }
    check(faulted <= 2, "fault_brief", "%d frame(s) without a heading while the bus was stuck", faulted);
    check(after >= 10 && wrong_after == 0, "heading_back", "%d of %d frames after the recovery without heading 1234",
          wrong_after, after);
}

/* ---------------------------------------------------------------- flood, terminal, stale */
static void scenario_flood(void) {
    sim_run_until(200);
    /* 200-700 ms: a valid M every 20 ms with two bad lines before each (bad CRC, garbage). */
    int seq = 0;
    for (double t = 200; t < 700; t += 20) {
        host_send_raw("$M,1,2,1500,1500*0000\n", 22);
        host_send_raw("#~garbage~#\n", 12);
        send_motor(seq++, 1250, 1750, "\n");
        sim_run_until(t + 20);
    }
    check(ocr_us[0] > 1249.9 && ocr_us[0] < 1250.1, "commands_through_flood", "OCR1A %.1f us", ocr_us[0]);
    const int frames = count_frames(230, 700), flagged = frames_flagged(230, 700, 0x08);
    check(frames >= 20 && flagged >= frames - 1, "rx_error_during_flood", "%d of %d frames with RX_ERROR", flagged, frames);
    check(frames_flagged(230, 700, 0x01) == 0, "no_failsafe_during_flood", "the valid M's keep it clear");
    const int rxerr = events_of_boot(0, "RXERR");
    check(rxerr >= 1, "rxerr_event", "%d E,RXERR", rxerr);
    /* 700-1200 ms: garbage that never sends a line end, at the full byte rate. */
    char junk[64];
    for (size_t i = 0; i < sizeof junk; ++i) junk[i] = (char)('A' + i % 26);
    for (int k = 0; k < 90; ++k) host_send_raw(junk, sizeof junk);  /* 5760 bytes: 0.58 s */
    sim_run_until(1200);
    const int nolf = count_frames(720, 1200), nolf_flagged = frames_flagged(720, 1200, 0x08);
    check(nolf >= 20 && nolf_flagged == nolf, "rx_error_without_line_end", "%d of %d frames with RX_ERROR", nolf_flagged,
          nolf);
    check(frames_flagged(1000, 1200, 0x01) == count_frames(1000, 1200), "failsafe_trips_in_garbage",
          "no valid command can get through");
    sim_run_until(1300);
    host_send_raw("\n", 1);
    send_motor(seq++, 1300, 1700, "\n");
    sim_run_until(1400);
    check(ocr_us[0] > 1299.9 && ocr_us[0] < 1300.1, "commands_after_garbage", "OCR1A %.1f us", ocr_us[0]);
    check_link(50, 1400);
}

static void scenario_terminal(void) {
    sim_run_until(200);
    host_send_raw("$I,7,42*FE5E\r", 13);  /* what a terminal's Enter sends */
    sim_run_until(220);
    check(find_line('P', "42", 200) != NULL, "cr_ping_answered", "P for a CR-terminated I");
    send_motor(1, 1250, 1750, "\r");
    sim_run_until(240);
    check(ocr_us[0] > 1249.9 && ocr_us[0] < 1250.1, "cr_motor_applied", "OCR1A %.1f us", ocr_us[0]);
    host_send("I,2,43", "\r\n");
    send_motor(2, 1300, 1700, "\r\n");
    sim_run_until(270);
    check(find_line('P', "43", 240) != NULL, "crlf_ping_answered", "P for a CR LF-terminated I");
    check(ocr_us[0] > 1299.9 && ocr_us[0] < 1300.1, "crlf_motor_applied", "OCR1A %.1f us", ocr_us[0]);
    check(frames_flagged(0, 300, 0x08) == 0 && events_of_boot(0, "RXERR") == 0, "no_bad_lines",
          "CR LF is one line end, no empty line and no bad one");
    sim_run_until(300);
    check_link(50, 300);
}

static void scenario_stale(void) {
    sim_run_until(200);
    send_motor(5, 1250, 1750, "\n");
    sim_run_until(600);  /* the failsafe trips at ~450 ms */
    check(frames_flagged(500, 600, 0x01) == count_frames(500, 600), "failsafe_tripped", "FAILSAFE set");
    send_motor(5, 1250, 1750, "\n");  /* the same command again, e.g. replayed by a buffer */
    send_motor(4, 1250, 1750, "\n");
    sim_run_until(700);
    check(frames_flagged(610, 700, 0x01) == count_frames(610, 700), "stale_m_ignored", "FAILSAFE still set");
    check(ocr_us[0] > 1499.9 && ocr_us[0] < 1500.1, "stale_m_no_motion", "OCR1A %.1f us", ocr_us[0]);
    check(frames_flagged(600, 700, 0x08) >= 1, "stale_m_counted", "RX_ERROR after the stale M");
    send_motor(6, 1300, 1700, "\n");
    sim_run_until(760);
    check(ocr_us[0] > 1299.9 && ocr_us[0] < 1300.1, "newer_m_applied", "OCR1A %.1f us", ocr_us[0]);
    check_link(50, 760);
}

/* ---------------------------------------------------------------- encoders */
#define ENC_STEPS 2000

static void scenario_encoders(double period_us) {
    sim_run_until(100);
    const avr_cycle_count_t period = (avr_cycle_count_t)(period_us * CYCLES_PER_US);
    encoder_run(0, ENC_STEPS, period, period);
    encoder_run(1, -ENC_STEPS, period, period + period / 2);
    const double run_ms = ENC_STEPS * period_us / 1000.0;
    sim_run_until(100 + run_ms + 1200);
    const line_t* last = last_frame();
    const long l = last ? atol(last->field[7]) : 0, r = last ? atol(last->field[8]) : 0;
    const line_t* encerr = NULL;
    for (int i = 0; i < line_count; ++i)
        if (lines[i].valid && !strcmp(lines[i].field[0], "E") && !strcmp(lines[i].field[2], "ENCERR")) encerr = &lines[i];
    const long errors = encerr ? atol(encerr->field[3]) : 0;
    const int flagged = frames_flagged(0, 1e12, 0x80);
    printf("value enc_period_us=%.2f enc_left=%ld enc_right=%ld encoder_errors=%ld error_frames=%d\n", period_us, l, r,
           errors, flagged);
    /* Exact, or else the loss is on the wire: a count of lost edges and the flag. */
    const int exact = l == ENC_STEPS && r == -ENC_STEPS;
    check(exact ? errors == 0 && flagged == 0 : errors > 0 && flagged > 0, "encoder_exact_or_reported",
          "%s: totals %ld/%ld of %d/%d, E,ENCERR %ld, %d frame(s) flagged", exact ? "exact" : "lost edges", l, r,
          ENC_STEPS, -ENC_STEPS, errors, flagged);
    printf("value encoder_exact=%d\n", exact);
    /* The edges cost CPU time: a pass may then exceed 5 ms and a frame come late, which the
     * frames then say (LOOP_OVERRUN); the link itself must stay intact. */
    check_link_overrun(50, sim_now_ms(), 1);
}

/* ---------------------------------------------------------------- ranges */
/* One ranger (--ranger, the left one unless given) at distances from 2 cm to 4 m, each for a
 * sweep and 60 ms more (150 ms; 210 ms with the side pair): the error of every frame's reading
 * once the first echo at that distance has been measured. */
static void scenario_ranges(int i) {
    static const uint16_t MM[] = {20, 30, 50, 100, 200, 300, 500, 750, 1000, 1500, 2000, 2500, 3000, 3500, 3990};
    const double dwell_ms = sweep_ms() + 60;
    double worst = 0;
    int checked = 0, missing = 0;
    sim_run_until(50);
    for (size_t k = 0; k < sizeof MM / sizeof MM[0]; ++k) {
        const double from = sim_now_ms();
        ranger_set(i, RANGER_ECHO, (uint32_t)(MM[k] / 0.17 + 0.5));
        sim_run_until(from + dwell_ms);
        double first_done = 1e9;  /* the first echo after the change has ended */
        for (int t = 0; t < ranger[i].triggers && t < 256; ++t)
            if (ranger[i].trigger_ms[t] >= from) {
                first_done = ranger[i].trigger_ms[t] + (ECHO_DELAY_US + MM[k] / 0.17) / 1000.0 + 1.0;
                break;
            }
        double err_k = 0;
        FOR_FRAMES(l, 0, 1e12) {
            if (frame_t(l) < first_done || frame_t(l) >= from + dwell_ms) continue;
            ++checked;
            const char* got = ranger_field(l, i);
            if (!got || !strcmp(got, "-")) {
                ++missing;
                continue;
            }
            const double e = fabs(atof(got) - MM[k]);
            if (e > err_k) err_k = e;
        }
        printf("value range_mm=%u worst_error_mm=%.0f\n", MM[k], err_k);
        if (err_k > worst) worst = err_k;
    }
    printf("value ranger=%s ranger_worst_error_mm=%.0f frames=%d\n", RANGER_NAME[i], worst, checked);
    check(checked >= 60 && missing == 0 && worst <= 2, "ranger_error_2cm_to_4m",
          "worst %.0f mm over %d frames, %d without a reading", worst, checked, missing);
}

/* ---------------------------------------------------------------- main */
int main(int argc, char** argv) {
    const char* elf = NULL;
    const char* log_path = NULL;
    const char* board_name = "uno";
    const char* scenario = "basic";
    double enc_period_us = 10;
    int ranges_ranger = 0;
    for (int i = 1; i < argc; ++i) {
        if (!strcmp(argv[i], "--no-compass")) compass.present = 0;
        else if (!strcmp(argv[i], "--uart-log") && i + 1 < argc) log_path = argv[++i];
        else if (!strcmp(argv[i], "--board") && i + 1 < argc) board_name = argv[++i];
        else if (!strcmp(argv[i], "--scenario") && i + 1 < argc) scenario = argv[++i];
        else if (!strcmp(argv[i], "--enc-period-us") && i + 1 < argc) enc_period_us = atof(argv[++i]);
        else if (!strcmp(argv[i], "--side-rangers")) nrangers = RANGERS;
        else if (!strcmp(argv[i], "--ranger") && i + 1 < argc) ranges_ranger = atoi(argv[++i]);
        else elf = argv[i];
    }
    if (!elf) {
        fprintf(stderr, "usage: %s FIRMWARE.elf [--board uno|mega] [--side-rangers] [--scenario NAME] [--no-compass] "
                        "[--uart-log PATH] [--enc-period-us P] [--ranger 0..4]\n", argv[0]);
        return 2;
    }
    if (ranges_ranger < 0 || ranges_ranger >= nrangers) {
        fprintf(stderr, "--ranger %d: the firmware has rangers 0..%d\n", ranges_ranger, nrangers - 1);
        return 2;
    }
    if (sim_open(elf, board_name) != 0) return 2;
    struct timespec wall0, wall1;
    clock_gettime(CLOCK_MONOTONIC, &wall0);
    if (log_path) uart_log_to(log_path);
    printf("value board=%s scenario=%s rangers=%d\n", board->name, scenario, nrangers);
    if (!strcmp(scenario, "basic")) scenario_basic(nrangers > FORWARD_RANGERS ? 1300 : 1000);
    else if (!strcmp(scenario, "noecho")) scenario_noecho(1000);
    else if (!strcmp(scenario, "unplugged")) scenario_unplugged(1000);
    else if (!strcmp(scenario, "watchdog")) scenario_watchdog(800);
    else if (!strcmp(scenario, "eeprom")) scenario_eeprom();
    else if (!strcmp(scenario, "stall")) scenario_stall();
    else if (!strcmp(scenario, "stuckbus")) scenario_stuckbus(800);
    else if (!strcmp(scenario, "flood")) scenario_flood();
    else if (!strcmp(scenario, "terminal")) scenario_terminal();
    else if (!strcmp(scenario, "stale")) scenario_stale();
    else if (!strcmp(scenario, "encoders")) scenario_encoders(enc_period_us);
    else if (!strcmp(scenario, "ranges")) scenario_ranges(ranges_ranger);
    else {
        fprintf(stderr, "unknown scenario %s\n", scenario);
        return 2;
    }
    uart_close_log();
    clock_gettime(CLOCK_MONOTONIC, &wall1);
    const double wall_s = (wall1.tv_sec - wall0.tv_sec) + (wall1.tv_nsec - wall0.tv_nsec) * 1e-9;
    printf("value simulated_s=%.3f wall_s=%.3f sim_per_wall=%.2f\n", sim_now_ms() / 1000, wall_s,
           sim_now_ms() / 1000 / wall_s);
    printf("value pass_max_cycles=%lu pass_max_us=%.1f period_max_cycles=%lu period_max_us=%.1f\n",
           (unsigned long)pass_max_cycles, (double)pass_max_cycles / CYCLES_PER_US,
           (unsigned long)period_max_cycles, (double)period_max_cycles / CYCLES_PER_US);
    printf("value irq_off_max_cycles=%lu irq_off_max_us=%.1f at_pc=0x%X\n", (unsigned long)irq_off_max_cycles,
           (double)irq_off_max_cycles / CYCLES_PER_US, irq_off_max_pc);
    printf("%d passed, %d failed\n", passed, failed);
    return failed ? 1 : 0;
}
