"""Fault injection plans: what goes wrong on the wire, in the sensors and with the device.

A plan is built in code (``FaultPlan(...)``) or from command-line words, one fault each::

    drop=0.01            byte drop probability, both directions (drop-tx=, drop-rx= for one)
    flip=0.001           probability of one flipped bit per byte (flip-tx=, flip-rx=)
    garbage=0.05         probability of a 1..16-byte garbage burst before a line (garbage-tx=, -rx=)
    latency=0.01         added delay in seconds (latency-tx=, latency-rx=)
    jitter=0.005         extra uniform delay 0..jitter seconds (jitter-tx=, jitter-rx=)
    ranger-stuck=front@5-9     ranger repeats its last reading from t=5 s to t=9 s
    ranger-noecho=left@3       ranger reports no echo from t=3 s on
    echo-stuck-high=right@4-6  the ranger's echo line held high: no echo and RANGER_FAULT
    compass@2-4                compass read fails from 2 s to 4 s
    encoder-stuck=right@6      the right encoder stops counting from 6 s on
    vanish=2@10                the device disappears at t=10 s for 2 s (the cable pulled)
    reset@12                   the firmware resets at t=12 s (watchdog), hello again

"tx" is emulator → host (what the controller receives), "rx" host → emulator. Times are
simulated seconds since the emulator started. A ranger fault names left, front or right, or
side_left or side_right on a vehicle with the side ranger pair (:meth:`FaultPlan.check_fitted`).
"""

import math
import re
from dataclasses import dataclass, field, replace

from hil_emulator.wire import WireFaults

RANGERS = ("left", "front", "right", "side_left", "side_right")
"""The rangers a fault may name (the side pair only where it is fitted)."""
SIDES = ("left", "right")
_WIRE_KEYS = {
    "drop": "drop",
    "flip": "flip",
    "garbage": "garbage",
    "latency": "latency_s",
    "jitter": "jitter_s",
}
_TIMED = {
    "ranger-stuck": RANGERS,
    "ranger-noecho": RANGERS,
    "echo-stuck-high": RANGERS,
    "compass": None,
    "encoder-stuck": SIDES,
    "vanish": "seconds",
    "reset": None,
}
_WORD = re.compile(r"^(?P<name>[a-z-]+)(=(?P<arg>[^@]+))?(@(?P<t0>[0-9.]+)(-(?P<t1>[0-9.]+))?)?$")


class FaultError(ValueError):
    """A fault word that cannot be understood."""


@dataclass(frozen=True, slots=True)
class TimedFault:
    """A fault active from ``t0_s`` to ``t1_s`` (simulated seconds; inf: to the end)."""

    name: str
    arg: str | float | None
    t0_s: float
    t1_s: float = math.inf

    def active(self, t_s: float) -> bool:
        """True while the fault is on at simulated time ``t_s``."""
        return self.t0_s <= t_s < self.t1_s


@dataclass(frozen=True, slots=True)
class FaultPlan:
    """Everything that will go wrong in one run."""

    tx: WireFaults = field(default_factory=WireFaults)
    rx: WireFaults = field(default_factory=WireFaults)
    timed: tuple[TimedFault, ...] = ()

    @classmethod
    def parse(cls, words: list[str]) -> "FaultPlan":
        """Build a plan from command-line words (see the module docstring)."""
        plan = cls()
        for word in words:
            plan = plan._with(word)
        return plan

    def _with(self, word: str) -> "FaultPlan":
        match = _WORD.match(word)
        if not match:
            raise FaultError(f"fault {word!r}: expected NAME[=VALUE][@T0[-T1]]")
        name, arg = match["name"], match["arg"]
        base, _, direction = (
            name.rpartition("-") if name.endswith(("-tx", "-rx")) else (name, "", "")
        )
        if base in _WIRE_KEYS:
            if arg is None or match["t0"]:
                raise FaultError(f"fault {word!r}: a wire fault takes a value and no time")
            try:
                value = float(arg)
                changes = {_WIRE_KEYS[base]: value}
                tx = replace(self.tx, **changes) if direction in ("", "tx") else self.tx
                rx = replace(self.rx, **changes) if direction in ("", "rx") else self.rx
            except ValueError as error:
                raise FaultError(f"fault {word!r}: {error}") from None
            return replace(self, tx=tx, rx=rx)
        if name not in _TIMED:
            known = ", ".join(sorted([*_WIRE_KEYS, *_TIMED]))
            raise FaultError(f"fault {word!r}: unknown fault {name!r} (known: {known})")
        if match["t0"] is None:
            raise FaultError(f"fault {word!r}: say when, e.g. {name}@5")
        allowed = _TIMED[name]
        value: str | float | None = arg
        if allowed == "seconds":
            try:
                value = float(arg or "")
            except ValueError:
                raise FaultError(f"fault {word!r}: {name} needs a duration in seconds") from None
            t0, t1 = float(match["t0"]), float(match["t0"]) + value
        else:
            if isinstance(allowed, tuple) and arg not in allowed:
                raise FaultError(f"fault {word!r}: {name} needs one of {', '.join(allowed)}")
            if allowed is None and arg is not None:
                raise FaultError(f"fault {word!r}: {name} takes no value")
            t0 = float(match["t0"])
            t1 = float(match["t1"]) if match["t1"] else math.inf
        if t1 <= t0:
            raise FaultError(f"fault {word!r}: the end must come after the start")
        return replace(self, timed=(*self.timed, TimedFault(name, value, t0, t1)))

    def check_fitted(self, rangers: tuple[str, ...]) -> None:
        """Raise FaultError for a ranger fault that names a ranger not in ``rangers`` (the
        vehicle's, in firing order)."""
        for fault in self.timed:
            if _TIMED[fault.name] is RANGERS and fault.arg not in rangers:
                raise FaultError(f"fault {fault.name}={fault.arg}: this vehicle has no "
                                 f"{fault.arg} ranger (it has {', '.join(rangers)}; the side "
                                 "pair needs --side-rangers or [sensors.ranger] side = true)")
