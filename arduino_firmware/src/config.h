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

// Ranger defaults, changeable at run time with C,MAXRANGE,mm and C,MEDIAN,0|1.
#ifndef UGV_RANGER_MAX_MM
#define UGV_RANGER_MAX_MM 4000
#endif
#ifndef UGV_RANGER_MEDIAN
#define UGV_RANGER_MEDIAN 0
#endif
