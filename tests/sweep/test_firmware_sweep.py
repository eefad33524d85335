"""`ugv sweep --firmware`: a tiny sweep with the Uno ELF in the loop under the simavr harness
(what `ugv sim --firmware` runs), against the same cases in-process with the firmware model.

The rows must have the in-process rows' schema and, case by case, the same outcome. In
lock-step the harness does not wait for the controller process, so a firmware run is not
repeatable to the frame: the cases are two hand-made scenes whose outcome does not hang on a
frame (a clear run to the goal, a box well off the line), so outcome and path are compared —
the path within 5 %, the firmware loop's tolerance on the thesis' scenarios
(tests/hil/test_firmware_loop.py). With `--side-rangers` the pair reaches the firmware runs too:
the three-ranger ELF is then refused, case by case, naming the side ranger build.
"""

import json
from pathlib import Path

import pytest

from hil_emulator.firmware_loop import build_elf
from lab.sweep.rows import ROW_FIELDS
from ugv.cli import main as ugv

SCENE = """\
name = "{name}"
seed = 2
time_limit_s = 12.0
[bounds]
min = [0.0, 0.0]
max = [5.0, 3.0]
[start]
x = 0.6
y = 1.5
heading_deg = 0.0
[goal]
waypoints = [[4.2, 1.5]]
{obstacles}"""

SCENES = {"clear": "", "box_off_line": '[[obstacles]]\nshape = "circle"\ncentre = [2.4, 2.6]\n'
                                        "radius = 0.15\n"}


def rows(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_firmware_in_the_loop_rows_match_the_in_process_ones(
        tmp_path: Path, smoke_harness: Path, elves: dict[str, Path], capsys) -> None:
    scenes = tmp_path / "scenes"
    scenes.mkdir()
    for name, obstacles in SCENES.items():
        (scenes / f"{name}.toml").write_text(SCENE.format(name=name, obstacles=obstacles))
    sweep = ["sweep", str(scenes), "--workers", "1", "--json"]
    firmware_out, model_out = tmp_path / "firmware.jsonl", tmp_path / "model.jsonl"
    assert ugv([*sweep, "--out", str(firmware_out), "--firmware", str(elves["uno"])]) == 0
    assert json.loads(capsys.readouterr().out.splitlines()[-1])["runs"] == 2
    assert ugv([*sweep, "--out", str(model_out)]) == 0
    with_firmware, with_model = rows(firmware_out), rows(model_out)
    assert [r["case"] for r in with_firmware] == [r["case"] for r in with_model] == [
        "box_off_line", "clear"]
    for fw, model in zip(with_firmware, with_model, strict=True):
        assert set(fw) == set(model) == set(ROW_FIELDS)
        assert fw["error"] is None
        assert fw["outcome"] == model["outcome"] == "success", (fw["case"], fw, model)
        assert fw["path_length_m"] == pytest.approx(model["path_length_m"], rel=0.05)
        assert fw["path"][0] == model["path"][0] == [0.6, 1.5]


def test_a_missing_elf_is_refused_before_running(tmp_path: Path, capsys) -> None:
    out = tmp_path / "rows.jsonl"
    assert ugv(["sweep", "room", "--count", "1", "--out", str(out),
                "--firmware", str(tmp_path / "none.elf")]) == 1
    assert "none.elf is missing; build it with: make -C arduino_firmware simavr" in \
        capsys.readouterr().err
    assert not out.exists()


def test_side_rangers_reach_the_firmware_runs(tmp_path: Path, smoke_harness: Path,
                                              elves: dict[str, Path], capsys) -> None:
    # the three-ranger ELF with the pair fitted: each case is refused at the ELF's hello,
    # naming the side ranger build (a case run without the pair would succeed instead)
    scenes = tmp_path / "scenes"
    scenes.mkdir()
    (scenes / "clear.toml").write_text(SCENE.format(name="clear", obstacles=""))
    out = tmp_path / "rows.jsonl"
    assert ugv(["sweep", str(scenes), "--workers", "1", "--json", "--out", str(out),
                "--firmware", str(elves["uno"]), "--side-rangers"]) == 1
    capsys.readouterr()
    [row] = rows(out)
    assert row["side_rangers"] is True and row["outcome"] == "error"
    assert f"run the uno's side ranger build, {build_elf('uno', True)}" in row["error"]
