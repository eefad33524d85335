"""`ugv sweep` command-line errors: named, without a traceback, before any run starts."""

import dataclasses

from hil_emulator.scenario import load_scenario
from lab.sweep.cases import CaseKey, make_case
from lab.sweep.cli import build_parser
from lab.sweep.rows import ROW_FIELDS, encode_row
from ugv.cli import main as ugv


def test_unknown_family_is_named(capsys) -> None:
    assert ugv(["sweep", "room,maze", "--count", "1"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("ugv: error: unknown layout family maze (known: open, room,")


def test_unknown_navigator_is_named(capsys) -> None:
    assert ugv(["sweep", "room", "--navigator", "switch,fancy"]) == 1
    assert ("unknown navigator fancy (known: guarded, switch, blend, anfis, anfis-blend, "
            "switch+governor, blend+governor, anfis+governor, anfis-blend+governor)"
            in capsys.readouterr().err)


def test_sweeps_run_under_the_field_profile_unless_told_otherwise() -> None:
    assert build_parser().parse_args(["room"]).profile == "field"
    assert build_parser().parse_args(["room", "--profile", "ideal"]).profile == "ideal"


def test_a_bad_fault_is_refused_before_running(capsys, tmp_path) -> None:
    out = tmp_path / "rows.jsonl"
    assert ugv(["sweep", "room", "--fault", "drop=2", "--out", str(out)]) == 1
    assert capsys.readouterr().err.startswith("ugv: error: --fault: ")
    assert not out.exists()


def test_an_empty_folder_is_named(capsys, tmp_path) -> None:
    assert ugv(["sweep", str(tmp_path)]) == 1
    assert f"{tmp_path}: no *.toml scenario files" in capsys.readouterr().err


def test_write_cases_writes_scenario_files_and_runs_nothing(capsys, tmp_path) -> None:
    out = tmp_path / "rows.jsonl"
    args = ["sweep", "trap,clutter", "--count", "2", "--seed", "4", "--workers", "1",
            "--write-cases", str(tmp_path / "cases"), "--out", str(out)]
    assert ugv(args) == 0
    assert capsys.readouterr().out == f"4 scenario files in {tmp_path / 'cases'}/\n"
    for family in ("trap", "clutter"):
        for index in (0, 1):
            loaded = load_scenario(tmp_path / "cases" / f"{family}-s4-i{index}.toml")
            made = make_case(CaseKey(family, 4, index)).scenario()
            assert dataclasses.replace(loaded, source="") == dataclasses.replace(made, source="")
    assert not out.exists()


def test_resume_refuses_rows_of_another_sweep(capsys, tmp_path) -> None:
    out = tmp_path / "rows.jsonl"
    out.write_text(encode_row({**dict.fromkeys(ROW_FIELDS), "case": "trap-s9-i0",
                               "navigator": "switch", "profile": "ideal", "faults": [],
                               "outcome": "success"}))
    assert ugv(["sweep", "room", "--count", "1", "--workers", "1", "--out", str(out),
                "--resume"]) == 1
    assert f"{out} holds 1 rows of another sweep (e.g. trap-s9-i0)" in capsys.readouterr().err


def test_a_tracker_is_no_navigator_for_layouts(capsys) -> None:
    assert ugv(["sweep", "room", "--navigator", "track"]) == 1
    assert "unknown navigator track" in capsys.readouterr().err
