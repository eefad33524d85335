/* simavr smoke test of the vehicle firmware: runs the Uno ELF (ATmega328P, 16 MHz) with
 * simulated parts on its pins and checks what comes out.
 *
 *   smoke FIRMWARE.elf [--no-compass] [--uart-log PATH] [--ms N]
 *
 * Parts: a CMPS03 at I2C 0x60 answering registers 2-3 (bearing 123.4 deg) and register 15
 * writes; three HC-SR04 rangers (echo 450 us after the trigger falls: left 5000 us = 850 mm,
 * front 7059 us = 1200 mm, right 11765 us = 2000 mm until 800 ms, then no echo); two
 * quadrature encoders driven from 600 ms, one edge per ms (left 40 counts forward, right 20
 * back); the host side of UART0 (115200 8N1).
 * Timeline: boot, hello; 100-200 ms idle pulses measured; at 200 ms one M line (1250/1750);
 * 210-400 ms pulses measured; no further command, so the failsafe must trip 250 ms later;
 * 500-600 ms pulses measured again; at 600 ms a ping; the run ends at 1000 ms.
 * Rangers: every frame, from each ranger's first echo on, must carry the distance of the echo
 * generated (within 10 mm; the right one "-" after its first ping past 800 ms); full L/F/R
 * sweeps at >= 10 Hz, pings >= 29 ms apart. Encoders: totals exactly the edges fed.
 * Prints one "check NAME: PASS|FAIL detail" line per check, "value NAME=..." lines, and the
 * closing line "N passed, N failed". Exit status 0 only if every check passed. */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avr_ioport.h"
#include "avr_timer.h"
#include "avr_twi.h"
#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_cycle_timers.h"
#include "sim_elf.h"

#define F_CPU_HZ 16000000UL
#define US(c) ((double)(c) / (F_CPU_HZ / 1000000.0))
#define CYCLES_PER_MS (F_CPU_HZ / 1000)

static avr_t* avr;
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

static double now_ms(void) { return (double)avr->cycle / CYCLES_PER_MS; }

/* ---------------------------------------------------------------- CRC and lines */
static unsigned crc16(const char* s, size_t n) {
    unsigned crc = 0xFFFF;
    for (size_t i = 0; i < n; ++i) {
        crc ^= (unsigned)(unsigned char)s[i] << 8;
        for (int b = 0; b < 8; ++b) crc = (crc & 0x8000) ? ((crc << 1) ^ 0x1021) & 0xFFFF : (crc << 1) & 0xFFFF;
    }
    return crc;
}

/* A received line, valid if "$body*XXXX" with the right CRC; fields split on ','. */
typedef struct {
    char text[128];
    double t_ms;  /* simulated time its LF arrived */
    int valid;
    int nfields;
    char field[12][24];
} line_t;

#define MAX_LINES 400
static line_t lines[MAX_LINES];
static int line_count;
static char rx_buf[128];
static size_t rx_len;
static FILE* uart_log;

static void parse_line(line_t* l) {
    size_t n = strlen(l->text);
    l->valid = 0;
    if (n < 7 || l->text[0] != '$' || l->text[n - 5] != '*') return;
    unsigned crc = 0;
    if (sscanf(l->text + n - 4, "%4X", &crc) != 1) return;
    if (crc16(l->text + 1, n - 6) != crc) return;
    l->valid = 1;
    char body[128];
    memcpy(body, l->text + 1, n - 6);
    body[n - 6] = 0;
    l->nfields = 0;
    char* save = NULL;
    for (char* p = strtok_r(body, ",", &save); p && l->nfields < 12; p = strtok_r(NULL, ",", &save))
        snprintf(l->field[l->nfields++], sizeof l->field[0], "%s", p);
}

static void uart_out_hook(struct avr_irq_t* irq, uint32_t value, void* param) {
    (void)irq;
    (void)param;
    const char c = (char)value;
    if (uart_log) fputc(c, uart_log);
    if (c == '\n') {
        if (line_count < MAX_LINES) {
            line_t* l = &lines[line_count++];
            rx_buf[rx_len] = 0;
            snprintf(l->text, sizeof l->text, "%s", rx_buf);
            l->t_ms = now_ms();
            parse_line(l);
        }
        rx_len = 0;
    } else if (rx_len < sizeof rx_buf - 1) {
        rx_buf[rx_len++] = c;
    }
}

/* Host -> firmware bytes, one every 100 us (below the 86.8 us a byte takes at 115200). */
static char tx_queue[512];
static size_t tx_head, tx_tail;
static avr_irq_t* uart_in;

static void host_send(const char* body) {
    char line[96];
    int n = snprintf(line, sizeof line, "$%s*%04X\n", body, crc16(body, strlen(body)));
    for (int i = 0; i < n && tx_tail < sizeof tx_queue; ++i) tx_queue[tx_tail++] = line[i];
}

static avr_cycle_count_t uart_feed(avr_t* a, avr_cycle_count_t when, void* param) {
    (void)a;
    (void)param;
    if (tx_head < tx_tail) avr_raise_irq(uart_in, (uint8_t)tx_queue[tx_head++]);
    return when + 100 * (F_CPU_HZ / 1000000);
}

/* ---------------------------------------------------------------- pulse widths on OC1A/OC1B */
typedef struct {
    avr_cycle_count_t rise;
    int high;
    double from_ms, to_ms;  /* measurement window */
    double min_us, max_us;
    int count;
} pulse_t;
static pulse_t pulse[2];

static void pulse_window(double from_ms, double to_ms) {
    for (int i = 0; i < 2; ++i) {
        pulse[i].from_ms = from_ms;
        pulse[i].to_ms = to_ms;
        pulse[i].min_us = 1e9;
        pulse[i].max_us = 0;
        pulse[i].count = 0;
    }
}

static void pulse_hook(struct avr_irq_t* irq, uint32_t value, void* param) {
    (void)irq;
    pulse_t* p = (pulse_t*)param;
    if (value && !p->high) {
        p->rise = avr->cycle;
        p->high = 1;
    } else if (!value && p->high) {
        p->high = 0;
        const double w = US(avr->cycle - p->rise), t = now_ms();
        if (getenv("SMOKE_DEBUG") && t > 199 && t < 260) printf("pulse %d %.3f %.2f\n", (int)(p - pulse), t, w);
        if (t >= p->from_ms && t < p->to_ms) {
            if (w < p->min_us) p->min_us = w;
            if (w > p->max_us) p->max_us = w;
            p->count++;
        }
    }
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

/* simavr 1.6 computes a fast-PWM timer's compare points only when its control registers are
 * written, so after a change of OCR1A/OCR1B its pins keep the old width (the chip loads the
 * new value at BOTTOM). The commanded widths are therefore read from the compare registers as
 * simavr reports them on every write (TIMER_IRQ_OUT_PWMx = OCR1x): width = (OCR1x + 1) / 2 us
 * in mode 14 with prescaler 8. Idle and failsafe widths are measured on the pins. */
static double ocr_us[2] = {-1, -1};
static void ocr_hook(struct avr_irq_t* irq, uint32_t value, void* param) {
    (void)irq;
    ocr_us[(int)(intptr_t)param] = (value + 1) / 2.0;
}

/* ---------------------------------------------------------------- CMPS03 at 0x60 */
static struct {
    int present;
    int selected;
    int first;
    uint8_t reg;
    uint8_t regs[16];
    int calibrations;
    avr_irq_t* in;
} compass;

static void twi_hook(struct avr_irq_t* irq, uint32_t value, void* param) {
    (void)irq;
    (void)param;
    avr_twi_msg_irq_t v;
    v.u.v = value;
    if (getenv("SMOKE_DEBUG")) printf("twi %.3f msg=%02X addr=%02X data=%02X\n", now_ms(), v.u.twi.msg, v.u.twi.addr, v.u.twi.data);
    /* simavr's master announces START together with the address byte (SLA+R/W); the slave
     * must acknowledge at once, then it sees WRITE and READ messages until STOP. */
    if (v.u.twi.msg & TWI_COND_STOP) {
        compass.selected = 0;
        return;
    }
    if (v.u.twi.msg & TWI_COND_START) {
        compass.selected = 0;
        if (compass.present && (v.u.twi.addr >> 1) == 0x60) {
            compass.selected = v.u.twi.addr;
            compass.first = 1;
            avr_raise_irq(compass.in, avr_twi_irq_msg(TWI_COND_ACK, compass.selected, 1));
        }
        return;
    }
    if (!compass.selected) return;
    if (v.u.twi.msg & TWI_COND_WRITE) {
        avr_raise_irq(compass.in, avr_twi_irq_msg(TWI_COND_ACK, compass.selected, 1));
        if (compass.first) {
            compass.reg = v.u.twi.data;
            compass.first = 0;
        } else {
            if (compass.reg == 15 && v.u.twi.data == 255) compass.calibrations++;
            compass.reg++;
        }
    }
    if (v.u.twi.msg & TWI_COND_READ) {
        const uint8_t d = compass.reg < 16 ? compass.regs[compass.reg] : 0;
        compass.reg++;
        avr_raise_irq(compass.in, avr_twi_irq_msg(TWI_COND_READ, compass.selected, d));
    }
}

/* ---------------------------------------------------------------- HC-SR04 x3 */
typedef struct {
    char port;
    int trig_pin, echo_pin;
    int trig_high;
    avr_cycle_count_t trig_rise;
    uint32_t echo_us;  /* 0: no echo ever */
    avr_irq_t* echo;
    int triggers;
} ranger_t;
static ranger_t ranger[3] = {
    {'D', 6, 0, 0, 0, 5000, NULL, 0},   /* left: trig D6 = PD6, echo A0 = PC0 */
    {'D', 7, 1, 0, 0, 7059, NULL, 0},   /* front: trig D7 = PD7, echo A1 = PC1 */
    {'B', 0, 2, 0, 0, 11765, NULL, 0},  /* right: trig D8 = PB0, echo A2 = PC2 */
};
#define ECHO_DELAY_US 450        /* trigger falls -> echo rises */
#define RIGHT_SILENT_MS 800.0    /* from here on the right ranger hears nothing */
/* Distance of an echo as the firmware computes it: 340 m/s, there and back. */
static double echo_mm(uint32_t us) { return us * 0.17; }
static double trigger_times[3][64];
static int echo_busy;

static avr_cycle_count_t echo_low(avr_t* a, avr_cycle_count_t when, void* param) {
    (void)a;
    avr_raise_irq(((ranger_t*)param)->echo, 0);
    echo_busy = 0;
    return 0 * when;
}
static avr_cycle_count_t echo_high(avr_t* a, avr_cycle_count_t when, void* param) {
    ranger_t* r = (ranger_t*)param;
    if (getenv("SMOKE_DEBUG")) printf("echo %d high %.3f\n", (int)(r - ranger), now_ms());
    avr_raise_irq(r->echo, 1);
    avr_cycle_timer_register_usec(a, r->echo_us, echo_low, r);
    return 0 * when;
}

static void trig_hook(struct avr_irq_t* irq, uint32_t value, void* param) {
    (void)irq;
    ranger_t* r = (ranger_t*)param;
    if (value && !r->trig_high) {
        r->trig_high = 1;
        r->trig_rise = avr->cycle;
    } else if (!value && r->trig_high) {
        r->trig_high = 0;
        if (US(avr->cycle - r->trig_rise) < 9.5) return;  /* HC-SR04 needs >= 10 us */
        const int i = (int)(r - ranger);
        if (r->triggers < 64) trigger_times[i][r->triggers] = now_ms();
        r->triggers++;
        const int silent = i == 2 && now_ms() >= RIGHT_SILENT_MS;
        if (r->echo_us && !silent && !echo_busy) {
            echo_busy = 1;
            avr_cycle_timer_register_usec(avr, ECHO_DELAY_US, echo_high, r);
        }
    }
}

/* ---------------------------------------------------------------- encoders */
static avr_irq_t *enc_la, *enc_lb, *enc_ra, *enc_rb;
static int enc_left_steps, enc_right_steps;   /* steps still to make, signed */
static int enc_left_phase, enc_right_phase;   /* 0..3 in the order 00 10 11 01 */
static double enc_left_done_ms = -1, enc_right_done_ms = -1;
#define ENC_STEP_US 1000  /* the left run (40 ms) spans a trigger write to PORTD */

/* The encoders drive their lines; the firmware also turns on the internal pull-ups there
 * (INPUT_PULLUP). simavr 1.6 models a pull-up as a source that wins: every write to PORTD or
 * DDRD (pinMode, or digitalWrite of the trigger pins D6/D7) re-raises each input pin whose
 * PORT bit is 1 to high, whatever the harness drives. On the board the encoder's output wins
 * over the ~35 kOhm pull-up. Declaring the driven levels as port D's "external" state
 * (AVR_IOCTL_IOPORT_SET_EXTERNAL) makes simavr re-raise those instead, as the board would. */
#define ENC_PORTD_MASK ((1u << 2) | (1u << 3) | (1u << 4) | (1u << 5))
static uint8_t enc_levels;  /* the levels the harness drives on PD2..PD5 */

static void enc_pin(avr_irq_t* irq, uint8_t level) {
    const uint8_t bit = (uint8_t)(1u << irq->irq);
    enc_levels = level ? (uint8_t)(enc_levels | bit) : (uint8_t)(enc_levels & ~bit);
    avr_ioport_external_t ext = {.name = 'D', .mask = ENC_PORTD_MASK, .value = enc_levels};
    avr_ioctl(avr, AVR_IOCTL_IOPORT_SET_EXTERNAL('D'), &ext);
    avr_raise_irq(irq, level);
}

static void enc_drive(avr_irq_t* a, avr_irq_t* b, int phase) {
    static const uint8_t A[4] = {0, 1, 1, 0}, B[4] = {0, 0, 1, 1};
    enc_pin(a, A[phase]);
    enc_pin(b, B[phase]);
}

static avr_cycle_count_t enc_step(avr_t* a, avr_cycle_count_t when, void* param) {
    (void)a;
    (void)param;
    if (enc_left_steps) {
        const int dir = enc_left_steps > 0 ? 1 : -1;
        enc_left_phase = (enc_left_phase + 4 + dir) % 4;
        enc_drive(enc_la, enc_lb, enc_left_phase);
        enc_left_steps -= dir;
        if (!enc_left_steps) enc_left_done_ms = now_ms();
    }
    if (enc_right_steps) {
        const int dir = enc_right_steps > 0 ? 1 : -1;
        enc_right_phase = (enc_right_phase + 4 + dir) % 4;
        enc_drive(enc_ra, enc_rb, enc_right_phase);
        enc_right_steps -= dir;
        if (!enc_right_steps) enc_right_done_ms = now_ms();
    }
    return (enc_left_steps || enc_right_steps) ? when + ENC_STEP_US * (F_CPU_HZ / 1000000) : 0;
}

/* ---------------------------------------------------------------- run */
static void run_until(double ms) {
    const avr_cycle_count_t end = (avr_cycle_count_t)(ms * CYCLES_PER_MS);
    while (avr->cycle < end) {
        const int state = avr_run(avr);
        if (state == cpu_Done || state == cpu_Crashed) {
            printf("simavr: cpu stopped (state %d) at %.3f ms\n", state, now_ms());
            return;
        }
    }
}

static const line_t* find(char type, const char* f1, double after_ms) {
    for (int i = 0; i < line_count; ++i) {
        const line_t* l = &lines[i];
        if (l->valid && l->t_ms >= after_ms && l->field[0][0] == type && l->field[0][1] == 0 &&
            (!f1 || (l->nfields > 2 && strcmp(l->field[2], f1) == 0)))
            return l;
    }
    return NULL;
}

int main(int argc, char** argv) {
    const char* elf = NULL;
    const char* log_path = NULL;
    double end_ms = 1000;
    compass.present = 1;
    for (int i = 1; i < argc; ++i) {
        if (!strcmp(argv[i], "--no-compass")) compass.present = 0;
        else if (!strcmp(argv[i], "--uart-log") && i + 1 < argc) log_path = argv[++i];
        else if (!strcmp(argv[i], "--ms") && i + 1 < argc) end_ms = atof(argv[++i]);
        else elf = argv[i];
    }
    if (!elf) {
        fprintf(stderr, "usage: %s FIRMWARE.elf [--no-compass] [--uart-log PATH] [--ms N]\n", argv[0]);
        return 2;
    }
    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(elf, &fw) != 0) {
        fprintf(stderr, "cannot read %s\n", elf);
        return 2;
    }
    avr = avr_make_mcu_by_name("atmega328p");
    if (!avr) return 2;
    avr_init(avr);
    fw.frequency = F_CPU_HZ;
    avr_load_firmware(avr, &fw);
    avr->frequency = F_CPU_HZ;
    avr->log = LOG_ERROR;
    if (log_path) uart_log = fopen(log_path, "wb");

    uint32_t flags = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~AVR_UART_FLAG_STDIO;
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), uart_out_hook, NULL);
    uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    avr_cycle_timer_register_usec(avr, 100, uart_feed, NULL);

    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 1), pulse_hook, &pulse[0]);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 2), pulse_hook, &pulse[1]);
    pulse_window(1e9, 1e9);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TIMER_GETIRQ('1'), TIMER_IRQ_OUT_PWM0), ocr_hook, (void*)0);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TIMER_GETIRQ('1'), TIMER_IRQ_OUT_PWM1), ocr_hook, (void*)1);

    compass.regs[2] = 1234 >> 8;  /* bearing 123.4 degrees */
    compass.regs[3] = 1234 & 0xFF;
    compass.in = avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT), twi_hook, NULL);

    for (int i = 0; i < 3; ++i) {
        ranger[i].echo = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('C'), ranger[i].echo_pin);
        avr_raise_irq(ranger[i].echo, 0);
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(ranger[i].port), ranger[i].trig_pin),
                                trig_hook, &ranger[i]);
    }
    /* Encoders: D2/D4 left A/B, D3/D5 right A/B, all four driven low from the start (see
     * enc_pin for why simavr must be told about them). */
    enc_la = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('D'), 2);
    enc_lb = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('D'), 4);
    enc_ra = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('D'), 3);
    enc_rb = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('D'), 5);
    enc_drive(enc_la, enc_lb, 0);
    enc_drive(enc_ra, enc_rb, 0);

    /* -------- boot and idle */
    run_until(100);
    pulse_window(100, 200);
    run_until(200);
    const line_t* hello = line_count ? &lines[0] : NULL;
    check(hello && hello->valid, "hello_first_line_valid", "%s", hello ? hello->text : "(no output)");
    if (hello && hello->valid) {
        check(hello->nfields == 7 && !strcmp(hello->field[0], "H"), "hello_type", "%d fields", hello->nfields);
        check(!strcmp(hello->field[1], "0"), "hello_seq_0", "seq=%s", hello->field[1]);
        check(!strcmp(hello->field[2], "ugv-fw"), "hello_firmware", "firmware=%s", hello->field[2]);
        check(!strcmp(hello->field[4], "1"), "hello_protocol", "protocol=%s", hello->field[4]);
        check(!strcmp(hello->field[5], "EA40"), "hello_msgset", "msgset=%s", hello->field[5]);
        printf("value hello=%s\n", hello->text);
        printf("value hello_ms=%.3f\n", hello->t_ms);
    }
    check_pulses("idle", 1500, 1500, 100);

    /* -------- a motor command, then silence */
    host_send("M,0,0,1250,1750");
    run_until(210);
    const line_t* cleared = find('E', "FAILSAFE", 0);
    check(cleared && !strcmp(cleared->field[3], "0"), "failsafe_cleared_event", "%s", cleared ? cleared->text : "none");
    const double command_ms = cleared ? cleared->t_ms : 200;
    run_until(400);
    check(ocr_us[0] > 1249.9 && ocr_us[0] < 1250.1, "commanded_s1_ocr1a", "OCR1A gives %.1f us (want 1250)", ocr_us[0]);
    check(ocr_us[1] > 1749.9 && ocr_us[1] < 1750.1, "commanded_s2_ocr1b", "OCR1B gives %.1f us (want 1750)", ocr_us[1]);
    run_until(500);
    const line_t* tripped = find('E', "FAILSAFE", command_ms + 1);
    check(tripped && !strcmp(tripped->field[3], "1"), "failsafe_tripped_event", "%s", tripped ? tripped->text : "none");
    if (tripped) {
        const double after = tripped->t_ms - command_ms;
        check(after >= 245 && after <= 262, "failsafe_after_250ms", "%.1f ms after the command", after);
    }
    pulse_window(500, 600);
    run_until(600);
    check_pulses("failsafe", 1500, 1500, 100);

    /* -------- encoders, a ping, frames */
    const line_t* before = NULL;
    for (int i = 0; i < line_count; ++i)
        if (lines[i].valid && !strcmp(lines[i].field[0], "S") && lines[i].nfields == 10) before = &lines[i];
    const long enc_l0 = before ? atol(before->field[7]) : -999, enc_r0 = before ? atol(before->field[8]) : -999;
    enc_left_steps = 40;
    enc_right_steps = -20;
    const double enc_start_ms = now_ms();
    avr_cycle_timer_register_usec(avr, ENC_STEP_US, enc_step, NULL);
    host_send("I,1,4242");
    run_until(end_ms);
    const line_t* pong = find('P', "4242", 600);
    check(pong != NULL, "pong", "%s", pong ? pong->text : "none");

    int frames = 0, bad = 0, seq_ok = 1, last_seq = -1;
    const line_t* last_frame = NULL;
    double first_frame_ms = -1, prev_t = -1;
    int period_ok = 1;
    for (int i = 0; i < line_count; ++i) {
        const line_t* l = &lines[i];
        if (!l->valid) {
            ++bad;
            continue;
        }
        const int seq = atoi(l->field[1]);
        if (last_seq >= 0 && seq != last_seq + 1) seq_ok = 0;
        last_seq = seq;
        if (!strcmp(l->field[0], "S")) {
            if (first_frame_ms < 0) first_frame_ms = l->t_ms;
            const double t = atof(l->field[2]);
            if (prev_t >= 0 && (t - prev_t < 19 || t - prev_t > 21)) period_ok = 0;
            prev_t = t;
            ++frames;
            last_frame = l;
        }
    }
    check(bad == 0, "all_lines_valid", "%d of %d lines bad", bad, line_count);
    check(seq_ok, "seq_consecutive", "last seq %d", last_seq);
    const int expect = (int)((end_ms - first_frame_ms) / 20.0);
    check(frames >= expect - 1 && frames <= expect + 1, "frames_50hz", "%d frames in %.0f ms", frames, end_ms - first_frame_ms);
    check(period_ok, "frame_period_20ms", "t_ms steps of 20 ms");
    check(hello && first_frame_ms >= hello->t_ms, "hello_before_frames", "first frame at %.2f ms", first_frame_ms);
    if (last_frame && last_frame->nfields == 10) {
        const char* const* f = NULL;
        (void)f;
        printf("value last_frame=%s\n", last_frame->text);
        printf("value ranger_left=%s ranger_front=%s ranger_right=%s\n", last_frame->field[3], last_frame->field[4],
               last_frame->field[5]);
        check(!strcmp(last_frame->field[5], "-"), "ranger_right_no_echo", "right=%s", last_frame->field[5]);
        /* Totals: exactly the edges fed, in both directions. Nothing moved before 600 ms, while
         * the trigger pins D6/D7 on PORTD were written every sweep. */
        check(enc_l0 == 0 && enc_r0 == 0, "encoder_still_before_run", "left %ld right %ld before any edge", enc_l0, enc_r0);
        const long dl = atol(last_frame->field[7]) - enc_l0, dr = atol(last_frame->field[8]) - enc_r0;
        printf("value encoder_left_delta=%ld (want 40) encoder_right_delta=%ld (want -20)\n", dl, dr);
        check(dl == 40, "encoder_left_forward", "enc_left %ld -> %s (fed +40)", enc_l0, last_frame->field[7]);
        check(dr == -20, "encoder_right_back", "enc_right %ld -> %s (fed -20)", enc_r0, last_frame->field[8]);
        int portd_writes = 0;  /* left/front triggers (PORTD) while the left encoder ran */
        for (int i = 0; i < 2; ++i)
            for (int k = 0; k < ranger[i].triggers && k < 64; ++k)
                if (trigger_times[i][k] > enc_start_ms && trigger_times[i][k] < enc_left_done_ms) ++portd_writes;
        check(enc_left_done_ms > 0 && enc_right_done_ms > 0 && portd_writes > 0, "encoder_run_spans_trigger",
              "left run %.1f-%.1f ms with %d trigger(s) on PORTD, right run done %.1f ms", enc_start_ms,
              enc_left_done_ms, portd_writes, enc_right_done_ms);
        const unsigned fl = (unsigned)strtoul(last_frame->field[9], NULL, 16);
        check(fl & 0x01, "frame_failsafe_flag", "flags=%s", last_frame->field[9]);
        check(!(fl & 0x40), "no_loop_overrun", "flags=%s", last_frame->field[9]);
        if (compass.present) {
            check(!strcmp(last_frame->field[6], "1234"), "compass_heading", "heading=%s", last_frame->field[6]);
            check(!(fl & 0x02), "compass_no_fault", "flags=%s", last_frame->field[9]);
        } else {
            check(!strcmp(last_frame->field[6], "-"), "compass_missing_heading", "heading=%s", last_frame->field[6]);
            check(fl & 0x02, "compass_fault_flag", "flags=%s", last_frame->field[9]);
        }
    } else {
        check(0, "last_frame", "no sensor frame");
    }
    /* rangers one at a time, 30 ms apart, left front right */
    int order_ok = 1, spacing_ok = 1, n = 0;
    double prev = -1;
    double all[192];
    for (int k = 0; k < 64; ++k)
        for (int i = 0; i < 3; ++i)
            if (k < ranger[i].triggers && n < 192) all[n++] = trigger_times[i][k] + i * 1e-9;
    for (int a = 1; a < n; ++a)
        for (int b = a; b > 0 && all[b] < all[b - 1]; --b) {
            double t = all[b];
            all[b] = all[b - 1];
            all[b - 1] = t;
        }
    for (int a = 0; a < n; ++a) {
        if (prev >= 0 && all[a] - prev < 29.0) spacing_ok = 0;
        prev = all[a];
    }
    for (int k = 0; k + 1 < ranger[0].triggers && k < 63; ++k) {
        if (!(trigger_times[0][k] < trigger_times[1][k] && trigger_times[1][k] < trigger_times[2][k])) order_ok = 0;
    }
    check(n >= 25 && spacing_ok, "ranger_pings_29ms_apart", "%d pings", n);
    check(order_ok, "ranger_order_lfr", "left, front, right");

    /* Full sweeps: from one left ping to the next, at most 100 ms (>= 10 Hz). */
    double sweep_max = 0, sweep_sum = 0;
    const int sweeps = ranger[0].triggers < 64 ? ranger[0].triggers - 1 : 63;
    for (int k = 0; k < sweeps; ++k) {
        const double d = trigger_times[0][k + 1] - trigger_times[0][k];
        if (d > sweep_max) sweep_max = d;
        sweep_sum += d;
    }
    check(sweeps >= 8 && sweep_max <= 100.0, "ranger_sweep_10hz", "%d sweeps, longest %.2f ms (%.2f Hz), mean %.2f Hz",
          sweeps, sweep_max, sweep_max > 0 ? 1000.0 / sweep_max : 0, sweep_sum > 0 ? 1000.0 * sweeps / sweep_sum : 0);

    /* Readings: every frame, once a ranger's first echo has ended (plus a pass), carries the
     * distance of the echo generated, within 10 mm. The right ranger hears nothing from
     * RIGHT_SILENT_MS on: from the end of the rise window of its first ping after that, it
     * must read "-"; before, its last echo. The frame's own t_ms is when its readings were taken. */
    double silent_from = 1e9;
    for (int k = 0; k < ranger[2].triggers && k < 64; ++k)
        if (trigger_times[2][k] >= RIGHT_SILENT_MS) {
            silent_from = trigger_times[2][k];
            break;
        }
    int checked[3] = {0, 0, 0}, wrong[3] = {0, 0, 0}, none_checked = 0, none_wrong = 0;
    char first_wrong[3][96] = {"", "", ""};
    for (int a = 0; a < line_count; ++a) {
        const line_t* l = &lines[a];
        if (!l->valid || strcmp(l->field[0], "S") || l->nfields != 10) continue;
        const double t = atof(l->field[2]);
        for (int i = 0; i < 3; ++i) {
            if (!ranger[i].triggers) continue;
            const double ready = trigger_times[i][0] + (ECHO_DELAY_US + ranger[i].echo_us) / 1000.0 + 1.0;
            if (t < ready) continue;
            const char* got = l->field[3 + i];
            if (i == 2 && t >= silent_from) {
                if (t < silent_from + 6.0) continue;  /* the 5 ms rise window, plus a pass */
                ++none_checked;
                if (strcmp(got, "-")) ++none_wrong;
                continue;
            }
            ++checked[i];
            const double want = echo_mm(ranger[i].echo_us);
            if (!strcmp(got, "-") || fabs(atof(got) - want) > 10.0) {
                if (!wrong[i]++) snprintf(first_wrong[i], sizeof first_wrong[i], "t=%.0f got %s", t, got);
            }
        }
    }
    static const char* const ranger_name[3] = {"left", "front", "right"};
    for (int i = 0; i < 3; ++i) {
        char name[40];
        snprintf(name, sizeof name, "ranger_%s_distance", ranger_name[i]);
        check(checked[i] >= 10 && wrong[i] == 0, name, "%d of %d frames off %.0f mm +- 10 %s", wrong[i], checked[i],
              echo_mm(ranger[i].echo_us), first_wrong[i]);
    }
    check(none_checked >= 3 && none_wrong == 0, "ranger_right_silent_no_echo", "%d of %d frames not \"-\" after %.1f ms",
          none_wrong, none_checked, silent_from);
    printf("value compass_calibrations=%d\n", compass.calibrations);
    printf("value lines=%d frames=%d\n", line_count, frames);
    if (uart_log) fclose(uart_log);
    printf("%d passed, %d failed\n", passed, failed);
    return failed ? 1 : 0;
}
