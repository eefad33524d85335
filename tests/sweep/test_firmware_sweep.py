"""`ugv sweep --firmware`: a tiny sweep with the Uno ELF in the loop under the simavr harness
(what `ugv sim --firmware` runs), against the same cases in-process with the firmware model.

The rows must have the in-process rows' schema and, case by case, the same outcome. Paths are
not compared here: on these generated rooms the two runs may part early (see the run's
``path_length_m``); the path tolerance of the firmware loop (5 %) is measured on the thesis'
scenarios in tests/hil/test_firmware_loop.py.
"""

import importlib.util
import json
import sys
from pathlib import Path

from lab.sweep.rows import ROW_FIELDS
from ugv.cli import main as ugv

FIRMWARE_TESTS = Path(__file__).resolve().parents[1] / "firmware"
sys.path.insert(0, str(FIRMWARE_TESTS))
_spec = importlib.util.spec_from_file_location("firmware_fixtures", FIRMWARE_TESTS / "conftest.py")
firmware_fixtures = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(firmware_fixtures)
avr_build = firmware_fixtures.avr_build
elves = firmware_fixtures.elves
smoke_harness = firmware_fixtures.smoke_harness  # builds `make simavr`, fil included

SWEEP = ["sweep", "room", "--count", "2", "--seed", "3", "--workers", "1", "--json"]


def rows(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_firmware_in_the_loop_rows_match_the_in_process_outcomes(
        tmp_path: Path, smoke_harness: Path, elves: dict[str, Path], capsys) -> None:
    firmware_out, model_out = tmp_path / "firmware.jsonl", tmp_path / "model.jsonl"
    assert ugv([*SWEEP, "--out", str(firmware_out), "--firmware", str(elves["uno"])]) == 0
    assert json.loads(capsys.readouterr().out.splitlines()[-1])["runs"] == 2
    assert ugv([*SWEEP, "--out", str(model_out)]) == 0
    with_firmware, with_model = rows(firmware_out), rows(model_out)
    assert [r["case"] for r in with_firmware] == [r["case"] for r in with_model]
    for fw, model in zip(with_firmware, with_model, strict=True):
        assert set(fw) == set(model) == set(ROW_FIELDS)
        assert fw["error"] is None
        assert fw["outcome"] == model["outcome"], (fw["case"], fw["outcome"], model["outcome"])
        assert fw["path"] and fw["path_length_m"] > 0


def test_a_missing_elf_is_refused_before_running(tmp_path: Path, capsys) -> None:
    out = tmp_path / "rows.jsonl"
    assert ugv(["sweep", "room", "--count", "1", "--out", str(out),
                "--firmware", str(tmp_path / "none.elf")]) == 1
    assert "none.elf is missing; build it with: make -C arduino_firmware simavr" in \
        capsys.readouterr().err
    assert not out.exists()
