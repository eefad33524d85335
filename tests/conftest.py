"""Fixtures for every test folder: one build of both boards and of the simavr harness per run,
for the firmware tests and for the HIL and sweep tests that run the real ELF in the loop.

A missing tool is a failure with the command that installs it, never a skip: CI must not pass
a firmware it did not build.
"""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "firmware"))
from fw_tools import ARDUINO_CORE, FIRMWARE, built_elves, make, require


@pytest.fixture(scope="session")
def avr_build() -> subprocess.CompletedProcess[str]:
    """A clean build of both boards."""
    require(shutil.which("avr-g++") is not None, "avr-g++ (gcc-avr)")
    require(ARDUINO_CORE.is_dir(), f"the Arduino AVR core ({ARDUINO_CORE}, arduino-core-avr)")
    subprocess.run(["make", "-C", str(FIRMWARE), "clean"], capture_output=True, check=False)
    return make("all")


@pytest.fixture(scope="session")
def elves(avr_build: subprocess.CompletedProcess[str]) -> dict[str, Path]:
    """The ELF of each board, as a user flashes it."""
    return built_elves(avr_build, side_rangers=False)


@pytest.fixture(scope="session")
def side_elves(avr_build: subprocess.CompletedProcess[str]) -> dict[str, Path]:
    """The ELF of each board built with the side ranger pair (UGV_SIDE_RANGERS=1), by board."""
    return built_elves(avr_build, side_rangers=True)


@pytest.fixture(scope="session")
def smoke_harness(elves: dict[str, Path]) -> Path:
    """The simavr harness binary."""
    require(Path("/usr/include/simavr/sim_avr.h").is_file(), "simavr headers (libsimavr-dev)")
    require(Path("/usr/include/libelf.h").is_file() or Path("/usr/include/gelf.h").is_file(),
            "libelf headers (libelf-dev)")
    done = make("simavr")
    assert done.returncode == 0, done.stdout + done.stderr
    return FIRMWARE / "build" / "simavr" / "smoke"
