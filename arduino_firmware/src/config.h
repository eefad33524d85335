// Build-time settings of the vehicle firmware. Override any of them with -D (Makefile
// CPPFLAGS_EXTRA or platformio.ini build_flags); the defaults match protocol/SPEC.md.
#pragma once

#define UGV_FIRMWARE_NAME "ugv-fw"
#define UGV_FIRMWARE_VERSION "1.0.0"

// Per-channel inversion of the Sabertooth pulses, mirrored about 1500 us (a command of
// 1250 us goes out as 1750 us). The protocol sends raw S1/S2 widths and the host owns the
// mode and direction calibration, so leave these at 0 unless a wiring change must be undone
// on the board itself (e.g. a motor pair whose leads were swapped and cannot be rewired).
#ifndef UGV_INVERT_S1
#define UGV_INVERT_S1 0
#endif
#ifndef UGV_INVERT_S2
#define UGV_INVERT_S2 0
#endif

// The optional side ranger pair (protocol/SPEC.md, the side ranger set): 1 adds two HC-SR04s
// looking straight out of the flanks, side_left and side_right, pinged after left, front and
// right (one ping every 30 ms, so each ranger is read every 150 ms instead of 90 ms); the
// firmware then speaks the side ranger message set (hello msgset 85D8, an R line before every
// S). 0, the default, is the three-ranger vehicle (msgset EA40). Pins: board_pins.h.
#ifndef UGV_SIDE_RANGERS
#define UGV_SIDE_RANGERS 0
#endif
#if UGV_SIDE_RANGERS != 0 && UGV_SIDE_RANGERS != 1
#error "UGV_SIDE_RANGERS is 0 (three rangers) or 1 (with the side pair)"
#endif

// Ranger defaults, changeable at run time with C,MAXRANGE,mm and C,MEDIAN,0|1.
#ifndef UGV_RANGER_MAX_MM
#define UGV_RANGER_MAX_MM 4000
#endif
#ifndef UGV_RANGER_MEDIAN
#define UGV_RANGER_MEDIAN 0
#endif
