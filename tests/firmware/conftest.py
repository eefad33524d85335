"""Fixtures of the firmware tests beyond those of tests/conftest.py: the side ranger builds."""

import subprocess
from pathlib import Path

import pytest
from fw_tools import BOARDS

from hil_emulator.firmware_loop import build_elf


@pytest.fixture(scope="session")
def side_elves(avr_build: subprocess.CompletedProcess[str]) -> dict[str, Path]:
    """The ELF of each board built with the side ranger pair (UGV_SIDE_RANGERS=1), by board."""
    assert avr_build.returncode == 0, avr_build.stdout + avr_build.stderr
    found = {board: build_elf(board, side_rangers=True) for board in BOARDS}
    assert all(elf.is_file() for elf in found.values())
    return found
