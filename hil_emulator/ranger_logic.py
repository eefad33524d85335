"""The firmware's ranger bookkeeping, as arduino_firmware/src/ranger_logic.cpp keeps it.

Echo widths in, readings out: a width beyond the echo time of the maximum range (C,MAXRANGE,
default 4000 mm) is no echo; shorter than 20 mm reads 20 mm; each ranger keeps its last three
measurements and, with the median filter on (C,MEDIAN,1), reads their median,
no echo sorting above every distance (while fewer than three were taken: the latest). A ranger
whose echo line is already high when it is due is stuck: it reads no echo and is flagged
(RANGER_FAULT) until its line is low at its next ping. Everything restarts at a reset.

Departure from the sketch: widths convert to millimetres by rounding (the sketch floors an
integer microsecond count), so a reading is the sensor's whole-millimetre value exactly.
"""

from __future__ import annotations

import math
from collections import deque

from hil_emulator.plant_port import MM_PER_ECHO_US, Echo

COUNT = 3
"""The forward rangers; a firmware built with the side pair keeps five."""
MIN_MM = 20
MAX_MM = 4000
MAX_RANGE_LO_MM = 200
"""C,MAXRANGE limits, mm (SPEC.md section 2, C)."""


def median_of_3(history: deque[int | None]) -> int | None:
    """The median of the last three readings (mm; None = no echo, above every distance), or
    the latest while fewer than three were taken."""
    if len(history) < 3:
        return history[-1]
    ordered = sorted(history, key=lambda mm: math.inf if mm is None else mm)
    return ordered[1]


class RangerLogic:
    """Max range, median-of-3 and the stuck-echo fault of ``count`` rangers (three, or five
    with the side pair), indexed in firing order."""

    def __init__(self, count: int = COUNT) -> None:
        self.max_range_mm = MAX_MM
        self.median = False
        self._history: list[deque[int | None]] = [deque(maxlen=3) for _ in range(count)]
        self._fault = [False] * count

    def set_max_range_mm(self, mm: int) -> bool:
        """False (and no change) outside MAX_RANGE_LO_MM..MAX_MM."""
        if not MAX_RANGE_LO_MM <= mm <= MAX_MM:
            return False
        self.max_range_mm = mm
        return True

    def finish(self, echo: Echo) -> None:
        """Book one ping's echo."""
        self._fault[echo.ranger] = echo.line_high
        mm: int | None = None
        if not echo.line_high:
            mm = max(MIN_MM, round(echo.width_us * MM_PER_ECHO_US))
            if mm > self.max_range_mm:
                mm = None
        self._history[echo.ranger].append(mm)

    def reading_mm(self, ranger: int) -> int | None:
        """Latest reading of ``ranger`` (mm, None = no echo), filtered when the median is on."""
        history = self._history[ranger]
        if self._fault[ranger] or not history:
            return None
        return median_of_3(history) if self.median else history[-1]

    @property
    def any_fault(self) -> bool:
        """True while some ranger's echo line is stuck high."""
        return any(self._fault)
