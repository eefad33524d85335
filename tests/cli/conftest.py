"""A real simulated run shared by the `ugv log` and plot tests: `ugv sim` on a small room."""

import json
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

SCENARIO = """\
name = "logtools_room"
seed = 3
time_limit_s = 30.0
[bounds]
min = [0.0, 0.0]
max = [6.0, 6.0]
[start]
x = 1.0
y = 1.0
heading_deg = 45.0
[goal]
waypoints = [[5.0, 5.0]]
tolerance_m = 0.25
[[obstacles]]
shape = "circle"
centre = [3.0, 2.9]
radius = 0.2
"""


@dataclass(frozen=True)
class SimRun:
    """The files of one `ugv sim` run and its summary."""

    scenario: Path
    out: Path
    log: Path
    trace: Path
    png: Path
    summary: dict


@pytest.fixture(scope="session")
def sim_run(tmp_path_factory: pytest.TempPathFactory) -> SimRun:
    """`ugv sim` at --speed max (lock-step clock: the run does not depend on machine speed)."""
    root = tmp_path_factory.mktemp("sim")
    scenario = root / "room.toml"
    scenario.write_text(SCENARIO)
    out, png = root / "out", root / "run.png"
    done = subprocess.run([sys.executable, "-m", "ugv", "sim", str(scenario), "--speed", "max",
                           "--out", str(out), "--json", "--plot", str(png)],
                          capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    (log,) = sorted((out / "log").glob("ugv-*.jsonl"))
    return SimRun(scenario, out, log, out / "trace.jsonl", png, json.loads(done.stdout))
