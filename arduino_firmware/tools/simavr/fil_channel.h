/* The world channel of the firmware-in-the-loop harness (fil.c): fixed-size little-endian
 * records over a stream socket or pipe pair, one exchange per step. CHANNEL.md describes it
 * for the Python side; tests/firmware/test_fil.py speaks it. */
#ifndef UGV_FIL_CHANNEL_H
#define UGV_FIL_CHANNEL_H

#include <stdint.h>

/* World -> harness, before each step: the world at that step (32 bytes). */
typedef struct __attribute__((packed)) {
    uint32_t step;              /* the step it is for: 0, 1, 2, ... in order */
    uint16_t range_mm[3];       /* left, front, right; 0 = nothing heard (echo held high 38 ms) */
    uint16_t heading_decideg;   /* CMPS03 registers 2-3, 0..3599 */
    uint32_t compass;           /* bit 0: the compass answers (0: NACK, a fault) */
    int32_t enc[2];             /* left, right encoder positions, counts (x4), absolute */
    uint32_t stop;              /* 1: end the run after this step */
    uint16_t side_range_mm[2];  /* side_left, side_right (the side ranger build's pair), as
                                   range_mm; 0 = nothing heard. Was a reserved u32 (0), so a
                                   world written before the pair gives a silent pair. */
} fil_world_t;

/* Harness -> world, after each step: what the firmware put out (40 bytes). */
typedef struct __attribute__((packed)) {
    uint32_t step;              /* the step just run */
    uint16_t frame_seq;         /* seq of the last sensor frame (S line) sent whole */
    uint16_t frames;            /* sensor frames whose line end left the UART during the step */
    uint64_t t_us;              /* simulated time at its end, us since power-on */
    uint32_t pulse_ns[2];       /* S1, S2 as commanded (OCR1A/OCR1B), ns */
    uint32_t pin_pulse_ns[2];   /* the last complete pulse measured on each pin, ns (0: none) */
    uint16_t resets;            /* resets since power-on */
    uint16_t triggers;          /* ranger triggers during the step */
    uint32_t uart_bytes;        /* bytes the firmware sent during the step */
} fil_out_t;

_Static_assert(sizeof(fil_world_t) == 32, "world record: 32 bytes");
_Static_assert(sizeof(fil_out_t) == 40, "output record: 40 bytes");

#endif
