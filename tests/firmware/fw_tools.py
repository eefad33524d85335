"""Helpers of the firmware tests: tool checks, make, and the simavr harness runner.

A missing tool is a failure with the command that installs it, never a skip: CI must not pass
a firmware it did not build.
"""

import shutil
import subprocess
from pathlib import Path

import pytest

FIRMWARE = Path(__file__).resolve().parents[2] / "arduino_firmware"
APT = ("apt-get install -y --no-install-recommends gcc-avr avr-libc arduino-core-avr "
       "simavr libsimavr-dev libelf-dev doctest-dev")
ARDUINO_CORE = Path("/usr/share/arduino/hardware/arduino/avr/cores/arduino")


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



def run_smoke(harness: Path, elf: Path, log: Path, *extra: str) -> str:
    """Run the harness once; return its report (stdout)."""
    done = subprocess.run([str(harness), str(elf), "--uart-log", str(log), *extra],
                          capture_output=True, text=True, timeout=300, check=False)
    print(done.stdout)
    return done.stdout
