/* Firmware in the loop: the ELF a user flashes runs under simavr, its UART0 bridged to a pty
 * the controller opens, its pins fed from a world model on the other end of a local channel
 * (CHANNEL.md, fil_channel.h).
 *
 *   fil FIRMWARE.elf --board uno|mega --link PATH --world-fd N [--step-us US]
 *       [--pacing lockstep|realtime]
 *
 * Every step (1000 us of simulated time by default): read one world record from fd N, put it
 * on the pins (distances answer the next triggers, of the side pair too when the firmware is
 * the side ranger build, heading in the CMPS03's registers or a NACK,
 * encoder edges spread evenly over the step), run the step, write one output record (pulse
 * widths, time, resets) to fd N. lockstep runs as fast as the world answers; realtime also
 * holds each step until the wall clock has caught up with the simulated one, so the
 * firmware's timeouts mean what they say. Bytes from the pty go to the firmware one every
 * 100 us; the firmware's bytes go to the pty as they leave its UART. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "fil_channel.h"
#include "parts.h"

static int pty_master = -1;
static uint32_t uart_bytes_in_step;

/* The sensor frames the firmware has sent: the world writes its ground truth against each
 * frame's own sequence number, which it cannot see on the pty. An R line (side ranger build)
 * is not a frame: it belongs to the S after it. */
static char line[128];
static size_t line_len;
static uint16_t frame_seq;
static uint16_t frames_in_step;

static void watch_line(uint8_t byte) {
    if (byte == '\n') {
        line[line_len < sizeof line ? line_len : sizeof line - 1] = 0;
        if (!strncmp(line, "$S,", 3)) {
            frame_seq = (uint16_t)strtoul(line + 3, NULL, 10);
            ++frames_in_step;
        }
        line_len = 0;
    } else if (line_len < sizeof line - 1) {
        line[line_len++] = (char)byte;
    }
}

static void to_pty(uint8_t byte) {
    ++uart_bytes_in_step;
    watch_line(byte);
    /* A controller that does not read loses bytes, as a USB serial port's buffer would. */
    if (write(pty_master, &byte, 1) < 0 && errno != EAGAIN) perror("fil: pty write");
}

static int open_pty(const char* link) {
    pty_master = posix_openpt(O_RDWR | O_NOCTTY);
    if (pty_master < 0 || grantpt(pty_master) || unlockpt(pty_master)) return -1;
    const char* name = ptsname(pty_master);
    /* Raw, as the controller's serial port will be: no echo, no CR/LF translation. Held open
     * here too, so the master does not see a hang-up between two opens of the controller. */
    const int slave = open(name, O_RDWR | O_NOCTTY);
    struct termios t;
    if (slave < 0 || tcgetattr(slave, &t)) return -1;
    cfmakeraw(&t);
    cfsetspeed(&t, B115200);
    tcsetattr(slave, TCSANOW, &t);
    fcntl(pty_master, F_SETFL, fcntl(pty_master, F_GETFL) | O_NONBLOCK);
    unlink(link);
    if (symlink(name, link)) return -1;
    return 0;
}

static int read_full(int fd, void* buf, size_t n) {
    size_t got = 0;
    while (got < n) {
        const ssize_t r = read(fd, (char*)buf + got, n - got);
        if (r == 0) return -1;  /* the world hung up */
        if (r < 0) {
            if (errno == EINTR) continue;
            return -1;
        }
        got += (size_t)r;
    }
    return 0;
}

static int write_full(int fd, const void* buf, size_t n) {
    size_t put = 0;
    while (put < n) {
        const ssize_t w = write(fd, (const char*)buf + put, n - put);
        if (w < 0) {
            if (errno == EINTR) continue;
            return -1;
        }
        put += (size_t)w;
    }
    return 0;
}

/* The world at this step onto the pins. */
static void apply_world(const fil_world_t* w, avr_cycle_count_t step_cycles) {
    for (int i = 0; i < RANGERS; ++i) {
        const uint16_t mm = i < FORWARD_RANGERS ? w->range_mm[i] : w->side_range_mm[i - FORWARD_RANGERS];
        if (mm == 0 || mm > 4000) ranger_set(i, RANGER_HOLD_HIGH, 0);
        else ranger_set(i, RANGER_ECHO, (uint32_t)(mm / 0.17 + 0.5));  /* 340 m/s, there and back */
    }
    compass.present = (w->compass & 1u) != 0;
    compass_set_bearing(w->heading_decideg);
    for (int i = 0; i < 2; ++i) {
        const int delta = w->enc[i] - (encoder[i].fed + encoder[i].steps);
        if (!delta) continue;
        const avr_cycle_count_t period = step_cycles / (avr_cycle_count_t)(delta > 0 ? delta : -delta);
        encoder_run(i, delta, period, period);
    }
}

/* Triggers of all five rangers since power-on. */
static int ranger_triggers(void) {
    int n = 0;
    for (int i = 0; i < RANGERS; ++i) n += ranger[i].triggers;
    return n;
}

/* A commanded width in ns; 0 before the firmware has set its timer up. */
static uint32_t width_ns(double us) { return us > 0 ? (uint32_t)(us * 1000 + 0.5) : 0; }

static double wall_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

int main(int argc, char** argv) {
    const char* elf = NULL;
    const char* board_name = "uno";
    const char* link = NULL;
    int world_fd = -1, realtime = 0;
    unsigned step_us = 1000;
    for (int i = 1; i < argc; ++i) {
        if (!strcmp(argv[i], "--board") && i + 1 < argc) board_name = argv[++i];
        else if (!strcmp(argv[i], "--link") && i + 1 < argc) link = argv[++i];
        else if (!strcmp(argv[i], "--world-fd") && i + 1 < argc) world_fd = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--step-us") && i + 1 < argc) step_us = (unsigned)atoi(argv[++i]);
        else if (!strcmp(argv[i], "--pacing") && i + 1 < argc) {
            ++i;
            if (!strcmp(argv[i], "realtime")) realtime = 1;
            else if (strcmp(argv[i], "lockstep")) {
                fprintf(stderr, "fil: --pacing is lockstep or realtime, not %s\n", argv[i]);
                return 2;
            }
        } else elf = argv[i];
    }
    if (!elf || !link || world_fd < 0 || step_us < 100) {
        fprintf(stderr, "usage: %s FIRMWARE.elf --board uno|mega --link PATH --world-fd N "
                        "[--step-us US>=100] [--pacing lockstep|realtime]\n", argv[0]);
        return 2;
    }
    if (sim_open(elf, board_name) != 0) return 2;
    if (open_pty(link) != 0) {
        perror("fil: pty");
        return 2;
    }
    uart_byte_hook = to_pty;
    fprintf(stderr, "fil: %s on %s, pty %s, step %u us, %s\n", elf, board->name, link, step_us,
            realtime ? "realtime" : "lockstep");
    const avr_cycle_count_t step_cycles = (avr_cycle_count_t)step_us * CYCLES_PER_US;
    const double wall0 = wall_s();
    for (uint32_t step = 0;; ++step) {
        fil_world_t w;
        if (read_full(world_fd, &w, sizeof w)) break;
        if (w.step != step) {
            fprintf(stderr, "fil: world record for step %u, expected %u\n", w.step, step);
            return 1;
        }
        apply_world(&w, step_cycles);
        char in[256];
        const ssize_t n = read(pty_master, in, sizeof in);
        if (n > 0) host_send_raw(in, (size_t)n);
        const int triggers_before = ranger_triggers();
        uart_bytes_in_step = 0;
        frames_in_step = 0;
        if (sim_run_until((double)(step + 1) * step_us / 1000.0)) return 1;
        fil_out_t out = {
            .step = step,
            .frame_seq = frame_seq,
            .frames = frames_in_step,
            .t_us = (uint64_t)(avr->cycle / CYCLES_PER_US),
            .pulse_ns = {width_ns(ocr_us[0]), width_ns(ocr_us[1])},
            .pin_pulse_ns = {width_ns(pulse[0].last_width_us), width_ns(pulse[1].last_width_us)},
            .resets = (uint16_t)resets,
            .triggers = (uint16_t)(ranger_triggers() - triggers_before),
            .uart_bytes = uart_bytes_in_step,
        };
        if (write_full(world_fd, &out, sizeof out)) break;
        if (w.stop) break;
        if (realtime) {
            const double ahead = (double)(step + 1) * step_us * 1e-6 - (wall_s() - wall0);
            if (ahead > 0) usleep((useconds_t)(ahead * 1e6));
        }
    }
    unlink(link);
    return 0;
}
