// Constant tables in flash on the AVR, in ordinary memory on the host, with one spelling.
#pragma once

#include <stdint.h>
#include <string.h>

#if defined(__AVR__)
#include <avr/pgmspace.h>
#define UGV_PGM_COPY(dst, src, n) memcpy_P((dst), (src), (n))
#else
#define PROGMEM
#define UGV_PGM_COPY(dst, src, n) memcpy((dst), (src), (n))
#endif
