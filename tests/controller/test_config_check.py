"""`ugv config check FILE`: OK with a summary, or the error naming file, key and value."""

from pathlib import Path

import pytest

from ugv.cli import main as ugv

EXAMPLE = Path(__file__).resolve().parents[2] / "deploy" / "ugv.example.toml"


def check(tmp_path: Path, text: str | None, capsys) -> tuple[int, str, str]:
    path = tmp_path / "ugv.toml"
    if text is not None:
        path.write_text(text)
    code = ugv(["config", "check", str(path)])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_valid_file_prints_ok_and_the_changed_keys(tmp_path, capsys):
    code, out, err = check(tmp_path, '[link]\nport = "/dev/ttyACM0"\n[gpio]\nenabled = true\n',
                           capsys)
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0].startswith(f"OK {tmp_path / 'ugv.toml'}: link /dev/ttyACM0 at 115200 baud, "
                               "gpio on")
    assert "2 key(s) differ from the defaults" in lines[0]
    assert lines[1:] == ["  link.port = '/dev/ttyACM0'", "  gpio.enabled = True"]


def test_the_shipped_example_checks_ok(capsys):
    assert ugv(["config", "check", str(EXAMPLE)]) == 0
    assert capsys.readouterr().out.startswith(f"OK {EXAMPLE}")


@pytest.mark.parametrize(("text", "message"), [
    ("[vehicle]\nwheel_radius_m = \"0.06\"\n",
     "vehicle.wheel_radius_m: expected a number, got a string '0.06'"),
    ("[link]\nbaudrate = 9600\n",
     "link.baudrate: unknown key in [link] 'baudrate'; did you mean link.baud?"),
    ("[gpio]\nestop_pin = 40\n",
     "gpio.estop_pin: 40 is out of range: allowed 0 to 27 inclusive"),
    ("[link\n", "line 1, column 6: not valid TOML"),
])
def test_bad_files_name_the_file_key_and_value(tmp_path, capsys, text, message):
    code, out, err = check(tmp_path, text, capsys)
    assert code == 1 and out == ""
    assert err.startswith(f"ugv: error: {tmp_path / 'ugv.toml'}: ")
    assert message in err


def test_missing_file(tmp_path, capsys):
    code, _, err = check(tmp_path, None, capsys)
    assert code == 1
    assert f"ugv: error: {tmp_path / 'ugv.toml'}: no such file" in err
