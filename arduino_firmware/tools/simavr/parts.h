/* Simulated parts around the vehicle firmware under simavr, for either board: the host side
 * of UART0, pulse-width meters on the two Sabertooth outputs, a CMPS03 at I2C 0x60 (that can
 * hold SDA low like a slave stuck mid-byte), five HC-SR04 rangers (echo, silent, echo held
 * high for "no echo", floating line: left, front, right and the optional side pair on the pins
 * of the side build, which a three-ranger firmware never triggers), two quadrature encoders,
 * and the board's reset: SRAM
 * kept over a watchdog reset as on the chip, a bootloader's traces (MCUSR cleared, r2 left
 * with any value), a main-loop hang on demand. Used by smoke.c (scenarios with checks) and
 * fil.c (firmware in the loop). Times are simulated: ms since power-on, us, CPU cycles. */
#ifndef UGV_SIMAVR_PARTS_H
#define UGV_SIMAVR_PARTS_H

#include <stddef.h>
#include <stdint.h>

#include "sim_avr.h"

#define F_CPU_HZ 16000000UL
#define CYCLES_PER_US (F_CPU_HZ / 1000000UL)
#define CYCLES_PER_MS (F_CPU_HZ / 1000UL)

extern avr_t* avr;

#define RANGERS 5          /* HC-SR04 modules on the pins; the three-ranger build uses 0..2 */
#define FORWARD_RANGERS 3  /* left, front, right: the S frame's; 3 and 4 are the R line's */

/* ---------------------------------------------------------------- boards */
typedef struct {
    char port;
    uint8_t bit;
} pin_t;

typedef struct {
    const char* name;  /* "uno" or "mega" */
    const char* mcu;
    pin_t s1, s2;                /* OC1A, OC1B */
    pin_t enc_a[2], enc_b[2];    /* 0 left, 1 right */
    pin_t trig[RANGERS], echo[RANGERS];  /* 0 left, 1 front, 2 right, 3 side_left, 4 side_right */
    pin_t sda, scl;
    int echo_pcint_by_harness;  /* simavr 1.6 has no pin-change interrupt on the 2560's port K */
} board_t;

const board_t* board_by_name(const char* name); /* NULL if unknown */
extern const board_t* board;

/* Load the ELF for the board; 0 on success (an error is printed). */
int sim_open(const char* elf_path, const char* board_name);
double sim_now_ms(void);
/* Run until `ms` (simulated); returns 0, or -1 if the CPU stopped. */
int sim_run_until(double ms);

/* ---------------------------------------------------------------- pins */
/* Drive an input pin from outside (it wins over the internal pull-up, as on the board). */
void pin_drive(pin_t p, int level);

/* ---------------------------------------------------------------- reset, watchdog, EEPROM */
/* What a bootloader leaves behind at every reset after the first: MCUSR cleared and r2. */
void reset_emulate_bootloader(int on, uint8_t r2);
/* Power-on as it looks behind a bootloader: MCUSR cleared, r2 holding garbage. */
void reset_power_on_behind_bootloader(uint8_t r2);
/* Send the main loop into an endless loop with interrupts on (the next time it runs outside
 * an ISR): nothing resets the watchdog any more. */
void sim_hang_main_loop(void);
/* Let the main loop go on where it hung (a stall rather than a hang), at its next instruction
 * outside an ISR. */
void sim_resume_main_loop(void);
/* The reset button: a reset that is not the watchdog's (SRAM kept, as on the chip). */
void sim_external_reset(void);
extern int resets;            /* resets seen after power-on */
/* The longest main-loop period so far (between two watchdog resets), in CPU cycles, and the
 * longest pass: the same less the time the CPU idled in it (the work, ISRs included). */
extern avr_cycle_count_t period_max_cycles;
extern avr_cycle_count_t pass_max_cycles;
/* The longest stretch with interrupts off so far, in CPU cycles, and where it began. */
extern avr_cycle_count_t irq_off_max_cycles;
extern uint32_t irq_off_max_pc;
extern double reset_ms[16];   /* when */
/* EEPROM word at `addr` (0xFFFF if erased). */
uint16_t eeprom_word(uint16_t addr);

/* ---------------------------------------------------------------- UART0, host side */
typedef struct {
    char text[128];
    double t_ms;   /* simulated time its LF arrived */
    int boot;      /* resets seen before it */
    int valid;
    int nfields;
    char field[12][24];
} line_t;
#define MAX_LINES 2000
extern line_t lines[MAX_LINES];
extern int line_count;
unsigned crc16(const char* s, size_t n);
/* Queue bytes for the firmware, one every 100 us (a byte takes 86.8 us at 115200 baud). */
void host_send_raw(const char* bytes, size_t n);
/* "$body*CRC" and the given line end ("\n", "\r", "\r\n"). */
void host_send(const char* body, const char* end);
size_t host_queued(void);
void uart_log_to(const char* path);
void uart_close_log(void);
/* Every received byte is also handed to this hook, if set. */
extern void (*uart_byte_hook)(uint8_t byte);
/* First valid line of type `type` (and field 2 == f1 if given) arriving at or after `after_ms`. */
const line_t* find_line(char type, const char* f1, double after_ms);

/* ---------------------------------------------------------------- pulses */
typedef struct {
    avr_cycle_count_t rise;
    int high;
    double last_width_us;   /* the latest complete pulse */
    double last_fall_ms;
    double from_ms, to_ms;  /* measurement window */
    double min_us, max_us;
    int count;
} pulse_t;
extern pulse_t pulse[2];
extern double ocr_us[2];  /* commanded widths from OCR1A/OCR1B (see parts.c) */
extern double ocr_changed_ms[2];  /* when each last changed (-1: never) */
void pulse_window(double from_ms, double to_ms);

/* ---------------------------------------------------------------- CMPS03 */
typedef struct {
    int present;
    uint16_t bearing_decideg;
    int calibrations;
    int stuck;              /* holding SDA low */
    int release_after;      /* SCL clocks it needs to let go */
    int clocks_seen;        /* SCL falling edges while stuck */
    int recoveries;         /* times it let go */
    int transactions;       /* addressed transactions acknowledged */
} compass_t;
extern compass_t compass;
void compass_set_bearing(uint16_t decideg);
/* Hold SDA low from now on, as a slave reset in the middle of a byte does, until it has seen
 * `clocks` SCL clocks; it acknowledges nothing meanwhile. */
void compass_stick(int clocks);

/* ---------------------------------------------------------------- HC-SR04 */
enum ranger_mode { RANGER_ECHO, RANGER_SILENT, RANGER_HOLD_HIGH, RANGER_FLOATING, RANGER_UNPLUGGED_PULLDOWN };
#define ECHO_DELAY_US 450      /* trigger falls -> echo rises */
#define HOLD_HIGH_US 38000     /* an HC-SR04 that hears nothing holds echo high this long */
typedef struct {
    enum ranger_mode mode;
    uint32_t echo_us;
    int triggers;
    double trigger_ms[256];
    int trig_high;
    avr_cycle_count_t trig_rise;
} ranger_t;
extern ranger_t ranger[RANGERS];
void ranger_set(int i, enum ranger_mode mode, uint32_t echo_us);
/* Distance of an echo as the firmware computes it: 340 m/s, there and back. */
double echo_mm(uint32_t us);

/* ---------------------------------------------------------------- encoders */
typedef struct {
    int steps;        /* still to make, signed */
    int phase;        /* 0..3 in the order AB = 00 10 11 01 */
    int fed;          /* made so far, signed */
    double done_ms;
} encoder_t;
extern encoder_t encoder[2];
/* Make `steps` quadrature steps on encoder i (signed: + is A leading B), one every
 * `period_cycles`, the first `offset_cycles` from now. A run still going is finished first. */
void encoder_run(int i, int steps, avr_cycle_count_t period_cycles, avr_cycle_count_t offset_cycles);
/* Set the encoder's channels to the levels of a phase at once (the world's wheel angle). */
void encoder_step_to(int i, int steps);

#endif
