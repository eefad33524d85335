"""Sweep results: one JSON object per run, one line per object (JSON Lines).

Row fields (SI units; ``null`` where a value does not exist for the run):

=====================  ======================================================================
``case``               case name, ``FAMILY-sSEED-iINDEX`` (or the scenario's name)
``family``             layout family (or the folder of a scenario file)
``seed``, ``index``    the sweep seed and the case's index: with ``family`` they make the case
``scenario_seed``      the scenario's own seed (random walks, sensor noise)
``navigator``          the policy name (``switch``, ``blend``, ``anfis``, …)
``profile``            emulator realism profile
``faults``             emulator faults of the run (list of ``--fault`` strings)
``side_rangers``       the side ranger pair was fitted (``--side-rangers``)
``outcome``            ``success`` (goal reached, no contact), ``collision`` (a contact,
                       whatever followed), ``timeout`` (time limit passed), ``gave_up`` (the
                       controller stopped early off the goal), ``error`` (no result)
``contact``            first contact: ``t_s``, ``with`` (``wall``/``obstacles[i]``), ``kind``
                       (wall, static, mover), ``point`` [x, y] m, ``approach_speed_m_s``,
                       ``closing_speed_m_s``,
                       ``at_fault`` (see :mod:`lab.sweep.contact`); null without contact
``at_fault``           the contact's ``at_fault``, null without contact
``min_clearance_m``    smallest footprint clearance of the run (m, ground truth)
``path_length_m``      distance driven (m, ground truth)
``shortest_path_m``    the planner's shortest way (m)
``path_ratio``         path_length_m / shortest_path_m
``time_s``             run time (s) until the goal, the give-up or the end
``time_limit_s``       the scenario's time limit (s)
``mode_switches``      navigator mode changes
``pose_error_m``       controller's estimate against the truth at the end (m)
``governor_interventions``, ``recoveries``  counts when the navigator reports them, else null
``path``               the driven path, [x, y] (m, world) every ``PATH_STEP_S`` s
``error``              what went wrong, for ``error`` rows, else null
=====================  ======================================================================

:class:`RowWriter` appends and flushes (and syncs) each row as one line, so a sweep that is
killed leaves every finished row intact and at most one cut-short last line; it cuts such a
line off before appending again, and :func:`read_rows` ignores it.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import IO

OUTCOMES = ("success", "collision", "timeout", "gave_up", "error")
PATH_STEP_S = 0.5
"""Sampling interval (s) of the path kept in a row."""

ROW_FIELDS = ("case", "family", "seed", "index", "scenario_seed", "navigator", "profile",
              "faults", "side_rangers", "outcome", "contact", "at_fault", "min_clearance_m",
              "path_length_m", "shortest_path_m", "path_ratio", "time_s", "time_limit_s",
              "mode_switches", "pose_error_m", "governor_interventions", "recoveries", "path",
              "error")


def encode_row(row: dict) -> str:
    """One JSONL line (with its newline); keys sorted, non-finite floats as null."""
    missing = [k for k in ROW_FIELDS if k not in row]
    if missing:
        raise ValueError(f"row lacks {', '.join(missing)}")
    if row["outcome"] not in OUTCOMES:
        raise ValueError(f"row outcome {row['outcome']!r} is not one of {', '.join(OUTCOMES)}")

    def finite(value: object) -> object:
        if isinstance(value, float) and not math.isfinite(value):
            return None
        if isinstance(value, dict):
            return {k: finite(v) for k, v in value.items()}
        if isinstance(value, list | tuple):
            return [finite(v) for v in value]
        return value

    return json.dumps(finite(row), sort_keys=True, separators=(",", ":")) + "\n"


class RowWriter:
    """Appends rows to a JSONL file, each flushed and synced to disk as it is written."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        _cut_partial_line(self.path)
        self._stream: IO[str] = open(self.path, "a", encoding="utf-8", newline="\n")  # noqa: SIM115

    def write(self, row: dict) -> None:
        """Append one row and make it durable."""
        self._stream.write(encode_row(row))
        self._stream.flush()
        os.fsync(self._stream.fileno())

    def close(self) -> None:
        """Close the file."""
        self._stream.close()

    def __enter__(self) -> RowWriter:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()


def _cut_partial_line(path: Path) -> None:
    """Truncate ``path`` after its last newline (a line a crash cut short)."""
    if not path.exists():
        return
    data = path.read_bytes()
    end = data.rfind(b"\n") + 1
    if end != len(data):
        with open(path, "r+b") as stream:
            stream.truncate(end)


def read_rows(path: str | Path) -> list[dict]:
    """The complete rows of a JSONL file (a cut-short last line is left out)."""
    text = Path(path).read_text(encoding="utf-8")
    lines = text.split("\n")
    return [json.loads(line) for line in lines[:-1] if line]
