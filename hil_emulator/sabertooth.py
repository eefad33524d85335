"""Sabertooth 2x10 motor driver in R/C mode: servo pulse widths (µs) → motor voltages (V).

Input channels S1 and S2 carry servo pulses (50 Hz): 1000 µs full one way, 1500 µs idle,
2000 µs full the other way (THESIS §5). Model, per channel:

- **Valid pulses** are 900–2100 µs (``valid_min_us``/``valid_max_us``). Widths between the valid
  limit and 1000/2000 saturate at full output; nothing is extrapolated beyond ±battery.
- **Deadband**: |pulse − 1500| ≤ ``deadband_us`` (default 25 µs, i.e. 1475–1525 µs) is idle.
  Outside it the command rises linearly from 0 at the deadband edge to ±1 at 1000/2000 µs, so
  the output is continuous (e.g. 1250 µs → 225/475 = 0.474 of full).
- **Invalid or absent pulses** (0 = line low, or outside the valid window) are ignored, as the
  real part ignores a malformed frame: the channel keeps its last valid pulse until
  ``signal_timeout_ms`` (default 100 ms, five servo frames) has passed without a valid pulse,
  then BOTH motors go idle (the R/C signal-loss stop). The next valid pulse resumes driving.
- **Independent mode**: S1 → motor 1, S2 → motor 2. **Mixed mode**: S1 is throttle t, S2 is
  steering s (both normalised to [−1, 1] through the deadband); motor 1 = clip(t + s),
  motor 2 = clip(t − s).
- Motor output voltage = command × the supply voltage (``battery_v``, or the sagging battery's
  terminal voltage under the ``field`` profile, set in :attr:`Sabertooth.supply_v`); a
  positive command is the driver's "forward" (pulse above 1500 µs in independent mode).
- Wiring (vehicle config): ``motor1_side`` says which side motor 1 drives; ``invert_motor1`` and
  ``invert_motor2`` flip a motor's polarity (its wires swapped). A positive voltage at a side's
  motor turns that side's wheels forward. The defaults (both inverted) reproduce the thesis
  robot, whose fuzzy singletons were forward fast 1000 µs, idle 1500, back fast 2000 µs.
"""

from __future__ import annotations

from dataclasses import dataclass

from hil_emulator.params import check, param

CENTRE_US = 1500
FULL_SPAN_US = 500


@dataclass(frozen=True)
class SabertoothParams:
    """R/C-mode configuration of the driver and its wiring to the vehicle."""

    battery_v: float = param(12.0, 6.0, 25.0, "V", "battery voltage (2x10 accepts 6–25 V)")
    mode: str = param("independent", unit="", doc="R/C mixing", choices=("independent", "mixed"))
    deadband_us: int = param(25, 0, 200, "µs", "half-width of the idle band around 1500 µs")
    valid_min_us: int = param(900, 500, 1000, "µs", "shortest pulse accepted as valid")
    valid_max_us: int = param(2100, 2000, 2500, "µs", "longest pulse accepted as valid")
    signal_timeout_ms: float = param(100.0, 20.0, 2000.0, "ms", "no valid pulse → motors stop")
    motor1_side: str = param("left", doc="side driven by motor 1", choices=("left", "right"))
    invert_motor1: bool = param(True, doc="motor 1 wired reversed")
    invert_motor2: bool = param(True, doc="motor 2 wired reversed")

    def __post_init__(self) -> None:
        check(self)


class Sabertooth:
    """The driver's state: last valid pulse per channel and its arrival time."""

    def __init__(self, params: SabertoothParams) -> None:
        self.params = params
        self._pulses = (CENTRE_US, CENTRE_US)
        self._commands = (0.0, 0.0)  # the pulses through the deadband and the mixing
        self._last_valid_s = 0.0
        self._seen_valid = False
        self.invalid_pulses = 0
        """Count of set_pulses calls in which a channel carried an invalid or absent pulse."""
        self.supply_v = params.battery_v
        """Voltage at the driver's battery terminals, V (the plant sets it when the battery
        sags)."""

    def normalise(self, pulse_us: int) -> float:
        """One valid pulse width (µs) → command in [−1, 1] through the deadband."""
        p = self.params
        offset = pulse_us - CENTRE_US
        span = FULL_SPAN_US - p.deadband_us
        if offset > p.deadband_us:
            return min(1.0, (offset - p.deadband_us) / span)
        if offset < -p.deadband_us:
            return max(-1.0, (offset + p.deadband_us) / span)
        return 0.0

    def set_pulses(self, s1_us: int, s2_us: int, t_s: float) -> None:
        """Pulses present on S1/S2 at time ``t_s`` (s); 0 means no pulse on that line."""
        p = self.params
        ok1 = p.valid_min_us <= s1_us <= p.valid_max_us
        ok2 = p.valid_min_us <= s2_us <= p.valid_max_us
        if not (ok1 and ok2):
            self.invalid_pulses += 1
        if ok1 or ok2:
            self._pulses = (s1_us if ok1 else self._pulses[0], s2_us if ok2 else self._pulses[1])
            self._last_valid_s = t_s
            self._seen_valid = True
            c1, c2 = self.normalise(self._pulses[0]), self.normalise(self._pulses[1])
            if p.mode == "mixed":
                c1, c2 = max(-1.0, min(1.0, c1 + c2)), max(-1.0, min(1.0, c1 - c2))
            self._commands = (c1, c2)

    def timeout_at_s(self) -> float | None:
        """Time (s) at which the signal-loss stop engages, or None if already stopped."""
        if not self._seen_valid:
            return None
        return self._last_valid_s + self.params.signal_timeout_ms * 1e-3

    def motor_voltages(self, t_s: float) -> tuple[float, float]:
        """(motor 1, motor 2) output voltages in V at time ``t_s``, before wiring."""
        deadline = self.timeout_at_s()
        if deadline is None or t_s >= deadline:
            return 0.0, 0.0
        c1, c2 = self._commands  # worked out when the pulses came (they change only then)
        return c1 * self.supply_v, c2 * self.supply_v

    def side_voltages(self, t_s: float) -> tuple[float, float]:
        """(left, right) motor terminal voltages in V (positive = that side forward)."""
        p = self.params
        m1, m2 = self.motor_voltages(t_s)
        if p.invert_motor1:
            m1 = -m1
        if p.invert_motor2:
            m2 = -m2
        return (m1, m2) if p.motor1_side == "left" else (m2, m1)
