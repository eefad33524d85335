"""Inputs that must end in a clear message and a documented exit code, never a traceback:
each one through the `ugv` command line as a user would type it."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import serial

from hil_emulator.emulator import Emulator
from hil_emulator.scenario import load_scenario
from pi_controller.control.policies import POLICIES
from ugv.cli import main as ugv
from ugv.sim import EXIT_BAD_INPUT

TINY = """\
name = "tiny"
[bounds]
min = [0.0, 0.0]
max = [3.0, 3.0]
[start]
x = {x}
y = 1.5
[goal]
waypoints = [[2.0, 1.5]]
"""


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = ugv(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


# --- ugv run ---------------------------------------------------------------------------------

@pytest.mark.parametrize("goal", ["nan,nan", "1,inf", "-inf,2"])
def test_run_rejects_a_non_finite_goal_before_anything_starts(tmp_path, capsys, goal) -> None:
    code, _, err = run(capsys, "run", f"--goal={goal}", "--port", str(tmp_path / "tty"),
                       "--log-dir", str(tmp_path / "log"))
    assert code == 1
    assert err == f"ugv: error: {goal!r}: the coordinates must be finite numbers of metres\n"
    assert not (tmp_path / "log").exists()


def test_run_rejects_a_non_finite_waypoint_with_its_line(tmp_path, capsys) -> None:
    waypoints = write(tmp_path / "w.txt", "# course\n1,1\n2,nan\n")
    code, _, err = run(capsys, "run", "--waypoints", str(waypoints), "--port",
                       str(tmp_path / "tty"), "--log-dir", str(tmp_path / "log"))
    assert code == 1
    assert err == (f"ugv: error: {waypoints}:3: '2,nan': the coordinates must be finite numbers "
                   "of metres\n")


def test_a_run_that_cannot_open_its_port_leaves_no_log(tmp_path, capsys) -> None:
    code, _, err = run(capsys, "run", "--goal", "1,1", "--port", str(tmp_path / "ttyACM9"),
                       "--log-dir", str(tmp_path / "log"))
    assert code == 1
    assert f"serial port {tmp_path / 'ttyACM9'} does not exist" in err
    assert list((tmp_path / "log").iterdir()) == []


def test_run_names_a_rule_base_that_does_not_load_before_any_file(tmp_path, capsys) -> None:
    config = write(tmp_path / "ugv.toml", '[navigator]\nrulebase = "no-such-rulebase"\n'
                                          f'[log]\ndir = "{tmp_path / "log"}"\n')
    code, _, err = run(capsys, "run", "--config", str(config), "--goal", "1,1")
    assert code == 1
    assert err.startswith(f"ugv: error: {config}: navigator.rulebase: 'no-such-rulebase' is not "
                          "a usable rule base (shipped: simulation, vehicle; or a TOML path)")
    assert not (tmp_path / "log").exists()


def test_run_names_a_log_dir_that_cannot_be_made(tmp_path, capsys) -> None:
    code, _, err = run(capsys, "run", "--goal", "1,1", "--log-dir", "/proc/nope/logs")
    assert code == 1
    assert err == ("ugv: error: --log-dir: log.dir: '/proc/nope/logs': cannot create "
                   "the directory /proc/nope: No such file or directory\n")
    config = write(tmp_path / "ugv.toml", '[log]\ndir = "/proc/nope/logs"\n')
    code, _, err = run(capsys, "run", "--goal", "1,1", "--config", str(config))
    assert code == 1
    assert err.startswith(f"ugv: error: {config}: log.dir: '/proc/nope/logs': cannot create")


# --- ugv config check --------------------------------------------------------------------------

@pytest.mark.parametrize(("text", "message"), [
    ('[navigator]\nrulebase = "no-such-rulebase"\n',
     "navigator.rulebase: 'no-such-rulebase' is not a usable rule base"),
    ('[log]\ndir = "/proc/nope/logs"\n',
     "log.dir: '/proc/nope/logs': cannot create the directory /proc/nope"),
    ("[link]\nreconnect_backoff_s = 60\nreconnect_backoff_max_s = 0.05\n",
     "link.reconnect_backoff_s: 60.0 is above link.reconnect_backoff_max_s = 0.05"),
    ("[gpio]\nestop_pin = 27\n",
     "gpio.led_pin: BCM pin 27 is already gpio.estop_pin"),
    ("[gpio]\nrearm_pin = 17\n",
     "gpio.rearm_pin: BCM pin 17 is already gpio.estop_pin"),
    ("[link]\nbaud = 9600\nbaud = 19200\n",
     "line 3, column 13: not valid TOML: key 'baud' is set twice"),
    ("[link]\nbaud = 9600\n[link]\n",
     "line 3, column 6: not valid TOML: table [link] is declared twice"),
])
def test_config_check_catches_what_run_would_trip_on(tmp_path, capsys, text, message) -> None:
    config = write(tmp_path / "ugv.toml", text)
    code, out, err = run(capsys, "config", "check", str(config))
    assert (code, out) == (1, "")
    assert err.startswith(f"ugv: error: {config}: {message}"), err


def test_config_check_builds_the_navigator_so_an_unusable_output_unit_is_caught(tmp_path,
                                                                              capsys) -> None:
    shipped = Path(__file__).resolve().parents[2] / "pi_controller" / "navigation" / "rulebases"
    rules = write(tmp_path / "knots.toml", (shipped / "simulation.toml").read_text()
                  .replace('unit = "rad/s"', 'unit = "kn"'))
    config = write(tmp_path / "ugv.toml", f'[navigator]\nrulebase = "{rules}"\n')
    code, _, err = run(capsys, "config", "check", str(config))
    assert code == 1
    assert err.startswith(f"ugv: error: {config}: navigator.rulebase: '{rules}' is not a usable "
                          "rule base")
    assert "output unit 'kn' is neither rad/s nor us" in err


def test_a_byte_order_mark_is_accepted(tmp_path, capsys) -> None:
    config = tmp_path / "ugv.toml"
    config.write_bytes(b"\xef\xbb\xbf[link]\nbaud = 9600\n")
    code, out, _ = run(capsys, "config", "check", str(config))
    assert code == 0
    assert out.splitlines()[1] == "  link.baud = 9600"


# --- ugv doctor --------------------------------------------------------------------------------

def doctor_lines(capsys, tmp_path: Path, config_text: str, port: str) -> tuple[int, list[str]]:
    config = write(tmp_path / "ugv.toml", config_text)
    code, out, _ = run(capsys, "doctor", "--config", str(config), "--port", port)
    return code, out.splitlines()


def test_doctor_fails_a_bad_rule_base_and_an_impossible_log_dir(tmp_path, capsys) -> None:
    code, lines = doctor_lines(capsys, tmp_path, '[navigator]\nrulebase = "no-such-rulebase"\n'
                               '[log]\ndir = "/proc/nope/logs"\n', str(tmp_path / "tty"))
    assert code == 1
    rule = next(line for line in lines if line.startswith("FAIL rule base: "))
    assert "'no-such-rulebase' is not a usable rule base" in rule
    assert "→ set navigator.rulebase" in rule
    log = next(line for line in lines if "log dir" in line)
    assert log.startswith("FAIL log dir: /proc/nope/logs: cannot create the directory /proc/nope")


def test_doctor_says_dev_null_is_not_a_terminal(tmp_path, capsys) -> None:
    code, lines = doctor_lines(capsys, tmp_path, "", "/dev/null")
    assert code == 1
    assert lines[1].startswith("FAIL serial device: /dev/null is not a terminal (a serial "
                               "device is a tty)")
    assert lines[2] == "FAIL firmware: not asked → fix the serial device first"


def test_doctor_on_a_busy_port_says_who_to_stop_not_to_flash(tmp_path, capsys) -> None:
    with Emulator(load_scenario("lab"), speed="max", link=str(tmp_path / "tty")) as emu:
        holder = serial.serial_for_url(emu.path, exclusive=True)
        try:
            code, lines = doctor_lines(capsys, tmp_path, "", emu.path)
        finally:
            holder.close()
    assert code == 1
    firmware = next(line for line in lines if line.startswith("FAIL firmware: "))
    assert "is busy" in firmware and "stop the program that holds the port" in firmware
    assert "flash" not in firmware


# --- ugv sim / ugv emulate ----------------------------------------------------------------------

def test_sim_and_emulate_reject_a_negative_seed(tmp_path, capsys) -> None:
    code, out, err = run(capsys, "sim", "lab", "--seed", "-1", "--out", str(tmp_path / "o"))
    assert (code, out) == (EXIT_BAD_INPUT, "")
    assert err == "ugv: error: --seed: -1: expected an integer in [0, 2**63), got -1\n"
    assert not (tmp_path / "o").exists()
    code, out, err = run(capsys, "emulate", "lab", "--seed", "-1", "--link", str(tmp_path / "t"))
    assert (code, out) == (1, "")
    assert err == "ugv: error: --seed: -1: expected an integer in [0, 2**63), got -1\n"


def test_a_bad_sim_command_line_is_exit_4_not_the_gave_up_2(capsys) -> None:
    with pytest.raises(SystemExit) as exit_info:
        ugv(["sim", "lab", "--speed", "ludicrous"])
    assert exit_info.value.code == EXIT_BAD_INPUT
    assert "argument --speed: invalid choice: 'ludicrous'" in capsys.readouterr().err


def test_sim_load_error_with_json_prints_a_json_error_object(tmp_path, capsys) -> None:
    code, out, err = run(capsys, "sim", "no_such_scenario", "--json")
    assert code == EXIT_BAD_INPUT == 4
    error = json.loads(out)
    assert error["exit"] == 4 and "no such shipped scenario" in error["error"]
    assert err.startswith("ugv: error: no_such_scenario: <file>: no such shipped scenario")


def test_sim_names_the_scenario_s_rule_base_key_when_it_does_not_load(tmp_path, capsys) -> None:
    scenario = write(tmp_path / "tiny.toml",
                     'rulebase = "rules/missing.toml"\n' + TINY.format(x=0.5))
    code, _, err = run(capsys, "sim", str(scenario))
    assert code == EXIT_BAD_INPUT
    assert err.startswith(f"ugv: error: {scenario}: rulebase: "
                          f"'{tmp_path / 'rules' / 'missing.toml'}' is not a usable rule base")
    code, _, err = run(capsys, "sim", "lab", "--rulebase", "nope")
    assert code == EXIT_BAD_INPUT
    assert err.startswith("ugv: error: --rulebase: 'nope' is not a usable rule base")


def test_a_start_touching_a_wall_says_which_by_how_much_and_the_footprint(tmp_path,
                                                                          capsys) -> None:
    scenario = write(tmp_path / "tiny.toml", TINY.format(x=0.1))
    code, _, err = run(capsys, "sim", str(scenario))
    assert code == EXIT_BAD_INPUT
    assert err == (f"ugv: error: {scenario}: start: the vehicle footprint (0.25 m long × 0.45 m "
                   "wide) reaches 0.025 m past the wall x = 0 m at t = 0; move the start at "
                   "least that far inside\n")


def test_sim_help_shows_defaults_the_fault_words_and_the_exit_codes() -> None:
    done = subprocess.run([sys.executable, "-m", "ugv", "sim", "--help"], capture_output=True,
                          text=True, check=True, env={**os.environ, "COLUMNS": "100"})
    text = " ".join(done.stdout.split())
    assert "(default: guarded)" in text and "(default: max)" in text
    assert "--navigator NAVIGATOR guarded: ours" in text
    assert all(f"{name}:" in text or f"{name}," in text for name in POLICIES)
    assert "switch+governor, blend+governor, anfis+governor" in text
    assert "switch: the thesis' hard OA/TR switch" in text
    assert "flip=P flip one bit of each byte with probability P (per byte)" in text
    assert "vanish=S@T the device disappears at T for S seconds" in text
    for line in ("0 the goal was reached without contact", "1 contact, or the run failed",
                 "2 the controller gave up",
                 "4 the scenario, rule base, fault, seed or command line did not load"):
        assert line in text


# --- ugv log -----------------------------------------------------------------------------------

def test_log_summary_of_a_directory_names_its_newest_run(tmp_path, capsys) -> None:
    (tmp_path / "ugv-20260101T000000Z.jsonl").write_text("")
    code, _, err = run(capsys, "log", "summary", str(tmp_path))
    assert code == 1
    assert err == (f"ugv: error: {tmp_path}: a directory, not a log file: give one of its "
                   f"ugv-*.jsonl files (the newest run there: "
                   f"{tmp_path / 'ugv-20260101T000000Z.jsonl'})\n")


def test_replay_of_a_log_with_a_corrupt_line_names_the_line(sim_run, tmp_path, capsys) -> None:
    lines = sim_run.log.read_text().splitlines(keepends=True)
    rx = [k for k, line in enumerate(lines) if '"dir":"rx"' in line and '"line":"$S,' in line]
    broken = rx[30]
    lines[broken] = lines[broken][:25] + "\n"
    path = tmp_path / sim_run.log.name
    path.write_text("".join(lines))
    code, out, err = run(capsys, "log", "replay", str(path))
    assert code == 1
    assert err.startswith(f"note: {path}:{broken + 1}: not a JSON record")
    assert "(the replay skipped it)" in err
    report = out.splitlines()
    assert report[0].startswith("DIVERGED after ")
    assert "  replayed (none)" in report
    assert any(line.startswith("  the logged rx lines before this cycle hold no sensor frame")
               for line in report)
    assert "-> None" not in out
    assert report[-1].startswith(f"  the log has 1 damaged line(s), first {path}:{broken + 1}:")


def test_sim_with_a_missing_firmware_elf_is_bad_input_and_names_it(tmp_path, capsys) -> None:
    elf = tmp_path / "nope.elf"
    code, out, err = run(capsys, "sim", "lab", "--firmware", str(elf), "--json",
                         "--out", str(tmp_path / "o"))
    assert code == EXIT_BAD_INPUT and json.loads(out)["exit"] == EXIT_BAD_INPUT
    assert "make -C arduino_firmware simavr" in err and not (tmp_path / "o").exists()
