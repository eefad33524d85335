"""How each case of a sweep is run."""

from __future__ import annotations

from dataclasses import dataclass

# The emulator's realism profiles (hil_emulator/realism.py): ``ideal`` has no wheel slip and
# every surface echoes; ``field`` adds skid-steer slip, the HC-SR04's acoustics, drive
# mismatch, battery sag and the Sabertooth's datasheet deadband. Sweeps run under ``field``.
from hil_emulator.realism import PROFILES

__all__ = ["PROFILES", "RunOptions"]


@dataclass(frozen=True)
class RunOptions:
    """How a case is run: navigator (a policy name: ``switch``, ``blend``, ``anfis``, …),
    emulator realism profile (one of :data:`PROFILES`), emulator faults (``--fault``
    strings of `ugv emulate`), the optional side ranger pair fitted and, optionally, the real
    firmware in the loop."""

    navigator: str = "switch"
    profile: str = "field"
    faults: tuple[str, ...] = ()
    firmware: str | None = None
    """An ELF to run in the loop under the simavr harness instead of the firmware model."""
    board: str = "uno"
    """The board the ``firmware`` ELF is built for (``uno`` or ``mega``)."""
    side_rangers: bool = False
    """Fit the side ranger pair on the case's vehicle (`ugv sim --side-rangers`)."""
