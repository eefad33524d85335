/* The simulated parts around the firmware (parts.h). */
#include "parts.h"

#include <fcntl.h>
#include <gelf.h>
#include <libelf.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "avr_eeprom.h"
#include "avr_extint.h"
#include "avr_ioport.h"
#include "avr_timer.h"
#include "avr_twi.h"
#include "avr_uart.h"
#include "sim_cycle_timers.h"
#include "sim_elf.h"

avr_t* avr;
const board_t* board;

/* ---------------------------------------------------------------- boards (README.md wiring) */
static const board_t BOARDS[] = {
    {
        .name = "uno", .mcu = "atmega328p",
        .s1 = {'B', 1}, .s2 = {'B', 2},                 /* D9, D10 */
        .enc_a = {{'D', 2}, {'D', 3}},                  /* D2 INT0, D3 INT1 */
        .enc_b = {{'D', 4}, {'D', 5}},                  /* D4, D5 PCINT20/21 */
        .trig = {{'D', 6}, {'D', 7}, {'B', 0},          /* D6, D7, D8 */
                 {'B', 4}, {'B', 5}},                   /* side pair: D12, D13 */
        .echo = {{'C', 0}, {'C', 1}, {'C', 2},          /* A0..A2 */
                 {'C', 3}, {'B', 3}},                   /* side pair: A3, D11 */
        .sda = {'C', 4}, .scl = {'C', 5},               /* A4, A5 */
    },
    {
        .name = "mega", .mcu = "atmega2560",
        .s1 = {'B', 5}, .s2 = {'B', 6},                 /* D11, D12 */
        .enc_a = {{'E', 4}, {'D', 3}},                  /* D2 INT4, D18 INT3 */
        .enc_b = {{'E', 5}, {'D', 2}},                  /* D3 INT5, D19 INT2 */
        .trig = {{'A', 0}, {'A', 1}, {'A', 2},          /* D22..D24 */
                 {'A', 3}, {'A', 4}},                   /* side pair: D25, D26 */
        .echo = {{'K', 0}, {'K', 1}, {'K', 2},          /* A8..A10 */
                 {'K', 3}, {'K', 4}},                   /* side pair: A11, A12 */
        .sda = {'D', 1}, .scl = {'D', 0},               /* D20, D21 */
        .echo_pcint_by_harness = 1,
    },
};

const board_t* board_by_name(const char* name) {
    for (size_t i = 0; i < sizeof BOARDS / sizeof BOARDS[0]; ++i)
        if (!strcmp(BOARDS[i].name, name)) return &BOARDS[i];
    return NULL;
}

double sim_now_ms(void) { return (double)avr->cycle / CYCLES_PER_MS; }

/* ---------------------------------------------------------------- pins driven from outside */
/* simavr 1.6 models an internal pull-up as a source that wins: every write to PORTx or DDRx
 * re-raises each input pin whose PORT bit is 1 to high, whatever the harness drives. On the
 * board the driver wins over the ~35 kOhm pull-up. Declaring the driven levels as the port's
 * "external" state makes simavr re-raise those instead, as the board would. */
static uint8_t ext_mask[16], ext_value[16];

void pin_drive(pin_t p, int level) {
    const int k = p.port - 'A';
    const uint8_t bit = (uint8_t)(1u << p.bit);
    ext_mask[k] |= bit;
    ext_value[k] = level ? (uint8_t)(ext_value[k] | bit) : (uint8_t)(ext_value[k] & ~bit);
    avr_ioport_external_t ext = {.name = p.port, .mask = ext_mask[k], .value = ext_value[k]};
    avr_ioctl(avr, AVR_IOCTL_IOPORT_SET_EXTERNAL(p.port), &ext);
    avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(p.port), p.bit), level ? 1 : 0);
}

/* ---------------------------------------------------------------- ELF symbols */
static uint32_t noinit_addr, noinit_size, stop_program_pc;

static int read_elf_layout(const char* path) {
    elf_version(EV_CURRENT);
    const int fd = open(path, O_RDONLY);
    if (fd < 0) return -1;
    Elf* e = elf_begin(fd, ELF_C_READ, NULL);
    size_t shstrndx = 0;
    if (!e || elf_getshdrstrndx(e, &shstrndx) != 0) {
        close(fd);
        return -1;
    }
    for (Elf_Scn* scn = elf_nextscn(e, NULL); scn; scn = elf_nextscn(e, scn)) {
        GElf_Shdr sh;
        gelf_getshdr(scn, &sh);
        const char* name = elf_strptr(e, shstrndx, sh.sh_name);
        if (name && !strcmp(name, ".noinit")) {
            noinit_addr = (uint32_t)(sh.sh_addr & 0xFFFF);  /* data space: 0x800000 + address */
            noinit_size = (uint32_t)sh.sh_size;
        }
        if (sh.sh_type == SHT_SYMTAB) {
            Elf_Data* d = elf_getdata(scn, NULL);
            const size_t n = sh.sh_size / sh.sh_entsize;
            for (size_t i = 0; i < n; ++i) {
                GElf_Sym sym;
                gelf_getsym(d, (int)i, &sym);
                const char* s = elf_strptr(e, sh.sh_link, sym.st_name);
                if (s && !strcmp(s, "__stop_program")) stop_program_pc = (uint32_t)sym.st_value;
            }
        }
    }
    elf_end(e);
    close(fd);
    return stop_program_pc ? 0 : -1;
}

/* ---------------------------------------------------------------- reset and watchdog */
int resets;
double reset_ms[16];
avr_cycle_count_t pass_max_cycles;
static avr_cycle_count_t last_wdr;
static int bootloader_on;
static uint8_t bootloader_r2;
static int hang_pending;
static uint8_t noinit_copy[64];
#define MCUSR_ADDR 0x54  /* the same data address on both chips */

void reset_emulate_bootloader(int on, uint8_t r2) {
    bootloader_on = on;
    bootloader_r2 = r2;
}

void reset_power_on_behind_bootloader(uint8_t r2) {
    avr->data[MCUSR_ADDR] = 0;
    avr->data[2] = r2;
}

static void on_reset(void);
static uint32_t hung_pc;  /* where the main loop was when it was sent into the endless loop */

void sim_hang_main_loop(void) { hang_pending = 1; }

static int resume_pending;
void sim_resume_main_loop(void) { resume_pending = 1; }

void sim_external_reset(void) {
    avr_reset(avr);
    on_reset();
}

uint16_t eeprom_word(uint16_t addr) {
    uint8_t bytes[2] = {0xFF, 0xFF};
    avr_eeprom_desc_t d = {.ee = bytes, .offset = addr, .size = 2};
    avr_ioctl(avr, AVR_IOCTL_EEPROM_GET, &d);  /* simavr 1.6 copies the bytes but returns -1 */
    return (uint16_t)(d.ee[0] | (d.ee[1] << 8));
}

static void rearm_after_reset(void);

/* The chip keeps its SRAM over a watchdog reset; this is checked after every instruction, so
 * whatever simavr's reset does to data memory, .noinit comes back as it was. */
static void on_reset(void) {
    if (resets < 16) reset_ms[resets] = sim_now_ms();
    ++resets;
    if (noinit_size && noinit_size <= sizeof noinit_copy)
        memcpy(avr->data + noinit_addr, noinit_copy, noinit_size);
    last_wdr = 0;  /* the pass cut by the reset is no pass */
    if (bootloader_on) {
        avr->data[MCUSR_ADDR] = 0;
        avr->data[2] = bootloader_r2;
    }
    rearm_after_reset();
}

avr_cycle_count_t irq_off_max_cycles;
uint32_t irq_off_max_pc;
static avr_cycle_count_t irq_off_since;
static uint32_t irq_off_pc;

avr_cycle_count_t period_max_cycles;
static avr_cycle_count_t slept_cycles, slept_at_wdr;

/* Marks the end of a run: a sleeping core wakes here at the latest, so the run ends on time. */
static avr_cycle_count_t run_end(avr_t* a, avr_cycle_count_t when, void* param) {
    (void)a;
    (void)when;
    (void)param;
    return 0;
}

int sim_run_until(double ms) {
    const avr_cycle_count_t end = (avr_cycle_count_t)(ms * CYCLES_PER_MS);
    if (end > avr->cycle) avr_cycle_timer_register(avr, end - avr->cycle, run_end, NULL);
    while (avr->cycle < end) {
        const uint32_t pc = avr->pc;
        /* A main-loop pass starts at its watchdog reset (WDR, 0x95A8): the longest time between
         * two is the worst loop period; the same less the time the CPU idled is the worst
         * pass (its work, ISRs included). */
        if (pc + 1 <= avr->flashend && avr->flash[pc] == 0xA8 && avr->flash[pc + 1] == 0x95) {
            if (last_wdr) {
                const avr_cycle_count_t period = avr->cycle - last_wdr;
                const avr_cycle_count_t awake = period - (slept_cycles - slept_at_wdr);
                if (period > period_max_cycles) period_max_cycles = period;
                if (awake > pass_max_cycles) pass_max_cycles = awake;
            }
            last_wdr = avr->cycle;
            slept_at_wdr = slept_cycles;
        }
        const avr_cycle_count_t before = avr->cycle;
        const int was_asleep = avr->state == cpu_Sleeping;
        const int state = avr_run(avr);
        if (was_asleep) slept_cycles += avr->cycle - before;
        /* The longest stretch with interrupts off (ISRs included): the worst-case latency an
         * edge can see before its ISR starts. */
        static int running;  /* interrupts were on once: the start-up code is over */
        running |= avr->sreg[S_I];
        if (!avr->sreg[S_I] && running) {
            if (!irq_off_since) {
                irq_off_since = avr->cycle;
                irq_off_pc = pc;
            }
        } else if (irq_off_since) {
            if (avr->cycle - irq_off_since > irq_off_max_cycles) {
                irq_off_max_cycles = avr->cycle - irq_off_since;
                irq_off_max_pc = irq_off_pc;
            }
            irq_off_since = 0;
        }
        if (state == cpu_Done || state == cpu_Crashed) {
            printf("simavr: cpu stopped (state %d) at %.3f ms\n", state, sim_now_ms());
            return -1;
        }
        if (avr->pc == 0) on_reset();
        /* The endless loop touches neither registers nor stack, and ISRs return into it: going
         * back to where the main loop was resumes it as if it had only been slow. */
        if (resume_pending && avr->pc == stop_program_pc && avr->sreg[S_I]) {
            resume_pending = 0;
            avr->pc = hung_pc;
        }
        if (hang_pending && avr->sreg[S_I]) {
            hang_pending = 0;
            hung_pc = avr->pc;
            avr->pc = stop_program_pc;
        }
        if (noinit_size && noinit_size <= sizeof noinit_copy)
            memcpy(noinit_copy, avr->data + noinit_addr, noinit_size);
    }
    return 0;
}

/* ---------------------------------------------------------------- CRC and lines */
unsigned crc16(const char* s, size_t n) {
    unsigned crc = 0xFFFF;
    for (size_t i = 0; i < n; ++i) {
        crc ^= (unsigned)(unsigned char)s[i] << 8;
        for (int b = 0; b < 8; ++b) crc = (crc & 0x8000) ? ((crc << 1) ^ 0x1021) & 0xFFFF : (crc << 1) & 0xFFFF;
    }
    return crc;
}

line_t lines[MAX_LINES];
int line_count;
static char rx_buf[128];
static size_t rx_len;
static FILE* uart_log;
void (*uart_byte_hook)(uint8_t byte);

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
    if (uart_byte_hook) uart_byte_hook((uint8_t)value);
    if (c == '\n') {
        if (line_count < MAX_LINES) {
            line_t* l = &lines[line_count++];
            rx_buf[rx_len] = 0;
            snprintf(l->text, sizeof l->text, "%s", rx_buf);
            l->t_ms = sim_now_ms();
            l->boot = resets;
            parse_line(l);
        }
        rx_len = 0;
    } else if (rx_len < sizeof rx_buf - 1) {
        rx_buf[rx_len++] = c;
    }
}

void uart_log_to(const char* path) { uart_log = fopen(path, "wb"); }
void uart_close_log(void) {
    if (uart_log) fclose(uart_log);
    uart_log = NULL;
}

const line_t* find_line(char type, const char* f1, double after_ms) {
    for (int i = 0; i < line_count; ++i) {
        const line_t* l = &lines[i];
        if (l->valid && l->t_ms >= after_ms && l->field[0][0] == type && l->field[0][1] == 0 &&
            (!f1 || (l->nfields > 2 && strcmp(l->field[2], f1) == 0)))
            return l;
    }
    return NULL;
}

/* Host -> firmware bytes, one every gap (100 us by default: a byte takes 86.8 us at 115200). */
static char tx_queue[1 << 16];
static size_t tx_head, tx_tail;
static avr_irq_t* uart_in;
static const unsigned byte_gap_us = 100;

size_t host_queued(void) { return tx_tail - tx_head; }

void host_send_raw(const char* bytes, size_t n) {
    if (tx_head == tx_tail) tx_head = tx_tail = 0;
    for (size_t i = 0; i < n && tx_tail < sizeof tx_queue; ++i) tx_queue[tx_tail++] = bytes[i];
}

void host_send(const char* body, const char* end) {
    char line[128];
    const int n = snprintf(line, sizeof line, "$%s*%04X%s", body, crc16(body, strlen(body)), end);
    host_send_raw(line, (size_t)n);
}

static avr_cycle_count_t uart_feed(avr_t* a, avr_cycle_count_t when, void* param) {
    (void)a;
    (void)param;
    if (tx_head < tx_tail) avr_raise_irq(uart_in, (uint8_t)tx_queue[tx_head++]);
    return when + byte_gap_us * CYCLES_PER_US;
}

/* ---------------------------------------------------------------- pulse widths on OC1A/OC1B */
pulse_t pulse[2];

void pulse_window(double from_ms, double to_ms) {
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
        const double w = (double)(avr->cycle - p->rise) / CYCLES_PER_US, t = sim_now_ms();
        p->last_width_us = w;
        p->last_fall_ms = t;
        if (t >= p->from_ms && t < p->to_ms) {
            if (w < p->min_us) p->min_us = w;
            if (w > p->max_us) p->max_us = w;
            p->count++;
        }
    }
}

/* simavr 1.6 computes a fast-PWM timer's compare points only when its control registers are
 * written, so after a change of OCR1A/OCR1B its pins keep the old width (the chip loads the
 * new value at BOTTOM). The commanded widths are therefore also read from the compare
 * registers as simavr reports them on every write (TIMER_IRQ_OUT_PWMx = OCR1x):
 * width = (OCR1x + 1) / 2 us in mode 14 with prescaler 8. */
double ocr_us[2] = {-1, -1};
double ocr_changed_ms[2] = {-1, -1};
static void ocr_hook(struct avr_irq_t* irq, uint32_t value, void* param) {
    (void)irq;
    const int i = (int)(intptr_t)param;
    const double us = (value + 1) / 2.0;
    if (us != ocr_us[i]) ocr_changed_ms[i] = sim_now_ms();
    ocr_us[i] = us;
}

/* ---------------------------------------------------------------- CMPS03 at 0x60 */
compass_t compass = {.present = 1, .bearing_decideg = 1234};
static struct {
    int selected;
    int first;
    uint8_t reg;
    uint8_t regs[16];
    avr_irq_t* in;
    int scl_level;
} twi;

void compass_set_bearing(uint16_t decideg) {
    compass.bearing_decideg = decideg;
    twi.regs[1] = (uint8_t)(decideg * 256u / 3600u);
    twi.regs[2] = (uint8_t)(decideg >> 8);
    twi.regs[3] = (uint8_t)(decideg & 0xFF);
}

void compass_stick(int clocks) {
    compass.stuck = 1;
    compass.release_after = clocks;
    compass.clocks_seen = 0;
    twi.selected = 0;
    pin_drive(board->sda, 0);
}

static void twi_hook(struct avr_irq_t* irq, uint32_t value, void* param) {
    (void)irq;
    (void)param;
    avr_twi_msg_irq_t v;
    v.u.v = value;
    /* simavr's master announces START together with the address byte (SLA+R/W); the slave
     * must acknowledge at once, then it sees WRITE and READ messages until STOP. */
    if (v.u.twi.msg & TWI_COND_STOP) {
        twi.selected = 0;
        return;
    }
    if (v.u.twi.msg & TWI_COND_START) {
        twi.selected = 0;
        if (compass.present && !compass.stuck && (v.u.twi.addr >> 1) == 0x60) {
            twi.selected = v.u.twi.addr;
            twi.first = 1;
            compass.transactions++;
            avr_raise_irq(twi.in, avr_twi_irq_msg(TWI_COND_ACK, twi.selected, 1));
        }
        return;
    }
    if (!twi.selected) return;
    if (v.u.twi.msg & TWI_COND_WRITE) {
        avr_raise_irq(twi.in, avr_twi_irq_msg(TWI_COND_ACK, twi.selected, 1));
        if (twi.first) {
            twi.reg = v.u.twi.data;
            twi.first = 0;
        } else {
            if (twi.reg == 15 && v.u.twi.data == 255) compass.calibrations++;
            twi.reg++;
        }
    }
    if (v.u.twi.msg & TWI_COND_READ) {
        const uint8_t d = twi.reg < 16 ? twi.regs[twi.reg] : 0;
        twi.reg++;
        avr_raise_irq(twi.in, avr_twi_irq_msg(TWI_COND_READ, twi.selected, d));
    }
}

/* SCL as the pin shows it: the firmware clocks it by hand to free a stuck slave. */
static void scl_hook(struct avr_irq_t* irq, uint32_t value, void* param) {
    (void)irq;
    (void)param;
    const int level = value ? 1 : 0;
    if (twi.scl_level && !level && compass.stuck) {
        if (++compass.clocks_seen >= compass.release_after) {
            compass.stuck = 0;
            compass.recoveries++;
            pin_drive(board->sda, 1);
        }
    }
    twi.scl_level = level;
}

/* ---------------------------------------------------------------- HC-SR04 x5 */
ranger_t ranger[RANGERS] = {
    {.mode = RANGER_ECHO, .echo_us = 5000},   /* 850 mm */
    {.mode = RANGER_ECHO, .echo_us = 7059},   /* 1200 mm */
    {.mode = RANGER_ECHO, .echo_us = 11765},  /* 2000 mm */
    {.mode = RANGER_ECHO, .echo_us = 2824},   /* side_left 480 mm */
    {.mode = RANGER_ECHO, .echo_us = 17647},  /* side_right 3000 mm */
};
static int echo_busy[RANGERS];  /* each module answers one trigger at a time */
static uint32_t noise_seed = 12345u;

double echo_mm(uint32_t us) { return us * 0.17; }

/* simavr 1.6 declares the ATmega2560's port K without its pin-change interrupt (PCINT16..23,
 * PCINT2_vect), where the Mega's echo lines are. The harness raises it as the chip would:
 * PCIF2 on a change of a pin enabled in PCMSK2, the vector if PCIE2 is set. */
#define M2560_PCICR 0x68
#define M2560_PCIFR 0x3B
#define M2560_PCMSK2 0x6D
#define M2560_PCINT2_VECT 11
static avr_int_vector_t pcint2_k = {
    .vector = M2560_PCINT2_VECT,
    .enable = AVR_IO_REGBIT(M2560_PCICR, 2),
    .raised = AVR_IO_REGBIT(M2560_PCIFR, 2),
};
static uint8_t echo_level[RANGERS];

static void echo_pin(int i, int level) {
    pin_drive(board->echo[i], level);
    const int changed = echo_level[i] != (level ? 1 : 0);
    echo_level[i] = level ? 1 : 0;
    if (board->echo_pcint_by_harness && changed && (avr->data[M2560_PCMSK2] & (1u << board->echo[i].bit)))
        avr_raise_interrupt(avr, &pcint2_k);
}

static avr_cycle_count_t float_toggle(avr_t* a, avr_cycle_count_t when, void* param);

void ranger_set(int i, enum ranger_mode mode, uint32_t echo_us) {
    const enum ranger_mode was = ranger[i].mode;
    ranger[i].mode = mode;
    ranger[i].echo_us = echo_us;
    /* An echo under way ends as it was scheduled; only a floating line changes the pin now. */
    if (mode == RANGER_FLOATING && was != RANGER_FLOATING)
        avr_cycle_timer_register_usec(avr, 5, float_toggle, (void*)(intptr_t)i);
    if (was == RANGER_FLOATING && mode != RANGER_FLOATING) {
        avr_cycle_timer_cancel(avr, float_toggle, (void*)(intptr_t)i);
        echo_pin(i, 0);
    }
}

static avr_cycle_count_t echo_low(avr_t* a, avr_cycle_count_t when, void* param) {
    (void)a;
    (void)when;
    echo_pin((int)(intptr_t)param, 0);
    echo_busy[(int)(intptr_t)param] = 0;
    return 0;
}
static avr_cycle_count_t echo_high(avr_t* a, avr_cycle_count_t when, void* param) {
    (void)when;
    const int i = (int)(intptr_t)param;
    echo_pin(i, 1);
    const uint32_t width = ranger[i].mode == RANGER_HOLD_HIGH ? HOLD_HIGH_US : ranger[i].echo_us;
    avr_cycle_timer_register_usec(a, width, echo_low, param);
    return 0;
}

/* A floating echo line (sensor unplugged, no pull-down): it flips at random, 2..40 us apart. */
static avr_cycle_count_t float_toggle(avr_t* a, avr_cycle_count_t when, void* param) {
    (void)a;
    const int i = (int)(intptr_t)param;
    if (ranger[i].mode != RANGER_FLOATING) return 0;
    noise_seed = noise_seed * 1103515245u + 12345u;
    echo_pin(i, (int)((noise_seed >> 16) & 1));
    return when + (2 + (noise_seed >> 20) % 39) * CYCLES_PER_US;
}

static void trig_hook(struct avr_irq_t* irq, uint32_t value, void* param) {
    (void)irq;
    const int i = (int)(intptr_t)param;
    ranger_t* r = &ranger[i];
    if (value && !r->trig_high) {
        r->trig_high = 1;
        r->trig_rise = avr->cycle;
    } else if (!value && r->trig_high) {
        r->trig_high = 0;
        if ((double)(avr->cycle - r->trig_rise) / CYCLES_PER_US < 9.5) return;  /* needs >= 10 us */
        if (r->triggers < 256) r->trigger_ms[r->triggers] = sim_now_ms();
        r->triggers++;
        if ((r->mode == RANGER_ECHO || r->mode == RANGER_HOLD_HIGH) && !echo_busy[i]) {
            echo_busy[i] = 1;
            avr_cycle_timer_register_usec(avr, ECHO_DELAY_US, echo_high, param);
        }
    }
}

/* ---------------------------------------------------------------- encoders */
encoder_t encoder[2];
static avr_cycle_count_t enc_period[2];

static void enc_drive(int i) {
    static const uint8_t A[4] = {0, 1, 1, 0}, B[4] = {0, 0, 1, 1};
    pin_drive(board->enc_a[i], A[encoder[i].phase]);
    pin_drive(board->enc_b[i], B[encoder[i].phase]);
}

static void enc_one_step(int i, int dir) {
    encoder[i].phase = (encoder[i].phase + 4 + dir) % 4;
    encoder[i].fed += dir;
    enc_drive(i);
}

void encoder_step_to(int i, int steps) {
    while (encoder[i].fed != steps) enc_one_step(i, steps > encoder[i].fed ? 1 : -1);
}

static avr_cycle_count_t enc_step(avr_t* a, avr_cycle_count_t when, void* param) {
    (void)a;
    const int i = (int)(intptr_t)param;
    encoder_t* e = &encoder[i];
    if (!e->steps) return 0;
    const int dir = e->steps > 0 ? 1 : -1;
    enc_one_step(i, dir);
    e->steps -= dir;
    if (!e->steps) {
        e->done_ms = sim_now_ms();
        return 0;
    }
    return when + enc_period[i];
}

void encoder_run(int i, int steps, avr_cycle_count_t period_cycles, avr_cycle_count_t offset_cycles) {
    /* A run still going is finished at once: its steps are made now. */
    avr_cycle_timer_cancel(avr, enc_step, (void*)(intptr_t)i);
    if (encoder[i].steps) encoder_step_to(i, encoder[i].fed + encoder[i].steps);
    encoder[i].steps = steps;
    encoder[i].done_ms = -1;
    enc_period[i] = period_cycles ? period_cycles : 1;
    avr_cycle_timer_register(avr, offset_cycles ? offset_cycles : 1, enc_step, (void*)(intptr_t)i);
}

/* ---------------------------------------------------------------- set-up */
/* simavr 1.6 emulates a low-level external interrupt (ISCn = 00, the reset value) with a
 * cycle timer that runs every cycle while the pin is low and re-raises INTn whenever its flag
 * is clear; that timer ends only when the pin goes high, not when the firmware switches the
 * interrupt to edge mode. An encoder line the harness holds low from power-on (before the
 * firmware's set-up) would so keep one such timer per line alive for the whole run: an INTn
 * request after every instruction, the ISR running back to back, and the simulation several
 * times slower (four lines on the Mega). The firmware uses edge modes only, so the harness
 * turns the level emulation off, after every reset as well (simavr's reset turns it on):
 * a low-level INTn then acts on the falling edge. */
static void no_level_interrupt_polling(void) {
    for (uint8_t i = 0; i < EXTINT_COUNT; ++i) avr_extint_set_strict_lvl_trig(avr, i, 0);
}

static void rearm_after_reset(void) {
    no_level_interrupt_polling();
    /* A reset may cancel the harness's cycle timers along with the chip's: start them again. */
    avr_cycle_timer_cancel(avr, uart_feed, NULL);
    avr_cycle_timer_register_usec(avr, byte_gap_us, uart_feed, NULL);
    for (int i = 0; i < RANGERS; ++i) {
        echo_busy[i] = 0;
        avr_cycle_timer_cancel(avr, echo_high, (void*)(intptr_t)i);
        avr_cycle_timer_cancel(avr, echo_low, (void*)(intptr_t)i);
        if (ranger[i].mode == RANGER_FLOATING) {
            avr_cycle_timer_cancel(avr, float_toggle, (void*)(intptr_t)i);
            avr_cycle_timer_register_usec(avr, 5, float_toggle, (void*)(intptr_t)i);
        } else {
            echo_pin(i, 0);
        }
    }
    for (int i = 0; i < 2; ++i) {
        enc_drive(i);
        if (encoder[i].steps) {
            avr_cycle_timer_cancel(avr, enc_step, (void*)(intptr_t)i);
            avr_cycle_timer_register(avr, enc_period[i], enc_step, (void*)(intptr_t)i);
        }
    }
}

static void sleep_skips_ahead(avr_t* a, avr_cycle_count_t how_long) {
    (void)a;
    (void)how_long;
}

int sim_open(const char* elf_path, const char* board_name) {
    board = board_by_name(board_name);
    if (!board) {
        fprintf(stderr, "unknown board %s (uno or mega)\n", board_name);
        return -1;
    }
    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(elf_path, &fw) != 0 || read_elf_layout(elf_path) != 0) {
        fprintf(stderr, "cannot read %s\n", elf_path);
        return -1;
    }
    avr = avr_make_mcu_by_name(board->mcu);
    if (!avr) return -1;
    avr_init(avr);
    no_level_interrupt_polling();
    fw.frequency = F_CPU_HZ;
    avr_load_firmware(avr, &fw);
    avr->frequency = F_CPU_HZ;
    avr->log = LOG_ERROR;
    /* simavr's own sleep callback waits on the wall clock for as long as the core sleeps; the
     * harness keeps time itself (lock-step, or fil's realtime pacing), so a sleeping core only
     * skips ahead to its next event. */
    avr->sleep = sleep_skips_ahead;

    uint32_t flags = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~AVR_UART_FLAG_STDIO;
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), uart_out_hook, NULL);
    uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    avr_cycle_timer_register_usec(avr, byte_gap_us, uart_feed, NULL);

    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(board->s1.port), board->s1.bit), pulse_hook, &pulse[0]);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(board->s2.port), board->s2.bit), pulse_hook, &pulse[1]);
    pulse_window(1e9, 1e9);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TIMER_GETIRQ('1'), TIMER_IRQ_OUT_PWM0), ocr_hook, (void*)0);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TIMER_GETIRQ('1'), TIMER_IRQ_OUT_PWM1), ocr_hook, (void*)1);

    compass_set_bearing(compass.bearing_decideg);
    twi.in = avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT), twi_hook, NULL);
    /* The bus pull-ups hold both lines high unless someone pulls them low. */
    pin_drive(board->sda, 1);
    pin_drive(board->scl, 1);
    twi.scl_level = 1;
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(board->scl.port), board->scl.bit), scl_hook, NULL);

    if (board->echo_pcint_by_harness) avr_register_vector(avr, &pcint2_k);
    for (int i = 0; i < RANGERS; ++i) {
        echo_pin(i, 0);
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(board->trig[i].port), board->trig[i].bit),
                                trig_hook, (void*)(intptr_t)i);
    }
    /* Encoders: all four lines driven low from the start (the pull-up quirk above). */
    enc_drive(0);
    enc_drive(1);
    return 0;
}
