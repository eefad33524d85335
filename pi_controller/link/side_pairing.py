"""The side ranger pair's readings joined to the sensor frame they belong to.

A firmware built with the side rangers (protocol/SPEC.md, message set 85D8) sends an ``R``
(:class:`~protocol.SideRanges`) immediately before every ``S`` with the same ``t_ms``.
:class:`SidePairing` holds the latest ``R`` until the next frame: with the same ``t_ms`` the
two are one reading of all five rangers; a frame without its ``R`` (lost on the line) comes
without and is counted (``unpaired_frames``; the controller then holds the pair's last
readings, :meth:`~pi_controller.control.core.ControlCore.on_frame`); an ``R`` that no frame
claims (its ``S`` was lost, or another ``R`` came first) is dropped and counted (``stray``).
"""

from __future__ import annotations

from protocol import SensorFrame, SideRanges


class SidePairing:
    """Pairs each R with the next S of the same ``t_ms``, counting what does not pair."""

    def __init__(self) -> None:
        self.unpaired_frames = 0
        """Sensor frames that came without their R."""
        self.stray = 0
        """R lines dropped without a frame of their ``t_ms``."""
        self._pending: SideRanges | None = None

    def side(self, msg: SideRanges) -> None:
        """An R arrived: held for the next frame (one still held is stray)."""
        if self._pending is not None:
            self.stray += 1
        self._pending = msg

    def frame(self, frame: SensorFrame) -> SideRanges | None:
        """A frame arrived: its R, or None (counted) when the held one is of another time or
        none is held."""
        pending, self._pending = self._pending, None
        if pending is not None and pending.t_ms == frame.t_ms:
            return pending
        if pending is not None:
            self.stray += 1
        self.unpaired_frames += 1
        return None

    def restart(self) -> None:
        """The link (re)opened or the firmware said hello: an R still held is stray."""
        if self._pending is not None:
            self.stray += 1
            self._pending = None

    def counters(self) -> dict[str, int]:
        """``unpaired_frames`` and ``stray``, for the field log."""
        return {"unpaired_frames": self.unpaired_frames, "stray": self.stray}
