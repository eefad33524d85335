"""Helpers of the firmware tests: tool checks, make, and the simavr harness runner.

A missing tool is a failure with the command that installs it, never a skip: CI must not pass
a firmware it did not build.
"""

import re
import shutil
import subprocess
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

from hil_emulator.firmware_loop import build_elf

FIRMWARE = Path(__file__).resolve().parents[2] / "arduino_firmware"
APT = ("apt-get install -y --no-install-recommends gcc-avr avr-libc arduino-core-avr "
       "simavr libsimavr-dev libelf-dev doctest-dev")
ARDUINO_CORE = Path("/usr/share/arduino/hardware/arduino/avr/cores/arduino")
BOARDS = ("uno", "mega")

CHECK = re.compile(r"^check (\w+): (PASS|FAIL)(.*)$", re.MULTILINE)
CLOSING = re.compile(r"^(\d+) passed, (\d+) failed$", re.MULTILINE)
VALUE = re.compile(r"(\w+)=(\S+)")


def require(ok: bool, what: str) -> None:
    """Fail loudly, naming the fix, when a tool is missing."""
    if not ok:
        pytest.fail(f"{what} is missing; install the firmware toolchain with: {APT}",
                    pytrace=False)


def make(*targets: str) -> subprocess.CompletedProcess[str]:
    """Run make in arduino_firmware/ and return the finished process (output merged)."""
    require(shutil.which("make") is not None, "make")
    return subprocess.run(["make", "-C", str(FIRMWARE), *targets], capture_output=True,
                          text=True, timeout=600, check=False)


@dataclass(frozen=True)
class SmokeRun:
    """One harness run: its report, the checks it printed and the firmware's UART bytes."""

    report: str
    uart: bytes
    returncode: int

    @property
    def checks(self) -> dict[str, str]:
        """Check name -> PASS or FAIL."""
        return {name: outcome for name, outcome, _ in CHECK.findall(self.report)}

    @property
    def failures(self) -> list[str]:
        """The failed checks with their details."""
        return [f"{name}:{detail}" for name, outcome, detail in CHECK.findall(self.report)
                if outcome != "PASS"]

    @property
    def values(self) -> dict[str, str]:
        """Every NAME=VALUE of the report's "value" lines."""
        return {name: value for line in self.report.splitlines() if line.startswith("value ")
                for name, value in VALUE.findall(line)}

    def assert_all_pass(self, at_least: int) -> None:
        """Every check passed, the closing line agrees, and there were enough checks."""
        assert self.failures == [], self.report
        closing = CLOSING.search(self.report)
        assert closing and closing[2] == "0" and int(closing[1]) == len(self.checks)
        assert len(self.checks) >= at_least, self.report
        assert self.returncode == 0


def run_smoke(harness: Path, elf: Path, log: Path, *extra: str) -> SmokeRun:
    """Run the harness once (scenario and board in `extra`); return what it reported."""
    done = subprocess.run([str(harness), str(elf), "--uart-log", str(log), *extra],
                          capture_output=True, text=True, timeout=300, check=False)
    print(done.stdout)
    return SmokeRun(done.stdout, log.read_bytes() if log.is_file() else b"", done.returncode)


def smoke_runner(harness: Path, elves: dict[str, Path], tmp: pytest.TempPathFactory,
                 *flags: str) -> Callable[..., SmokeRun]:
    """``run(board, scenario, *extra)``: the harness' scenario on ``elves[board]`` with
    ``flags`` and ``extra``, each combination run once and then remembered."""
    runs: dict[tuple[str, ...], SmokeRun] = {}

    def run(board: str, name: str, *extra: str) -> SmokeRun:
        key = (board, name, *extra)
        if key not in runs:
            label = "-".join((board, *(flag.lstrip("-") for flag in flags), name))
            log = tmp.mktemp(label) / "uart.log"
            runs[key] = run_smoke(harness, elves[board], log, "--board", board, *flags,
                                  "--scenario", name, *extra)
        return runs[key]

    return run


def built_elves(build: subprocess.CompletedProcess[str], side_rangers: bool) -> dict[str, Path]:
    """The ELF of each board from ``build`` (``make all``), three-ranger or with the side ranger
    pair, by board; the build must have passed and made them all."""
    assert build.returncode == 0, build.stdout + build.stderr
    found = {board: build_elf(board, side_rangers) for board in BOARDS}
    assert all(elf.is_file() for elf in found.values())
    return found
