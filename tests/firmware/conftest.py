"""Fixtures of the firmware tests beyond those of tests/conftest.py: the side ranger builds."""

import subprocess
from pathlib import Path

import pytest
from fw_tools import built_elves


@pytest.fixture(scope="session")
def side_elves(avr_build: subprocess.CompletedProcess[str]) -> dict[str, Path]:
    """The ELF of each board built with the side ranger pair (UGV_SIDE_RANGERS=1), by board."""
    return built_elves(avr_build, side_rangers=True)
