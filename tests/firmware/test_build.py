"""Both boards build warning-free with the Debian toolchain and fit the Uno's size budget."""

import re
import subprocess

SIZE_LINE = re.compile(r"^size (\w+): flash (\d+) / (\d+) bytes \(\d+ %\), RAM (\d+) / (\d+) bytes",
                       re.MULTILINE)


def test_both_boards_build(avr_build: subprocess.CompletedProcess[str]) -> None:
    output = avr_build.stdout + avr_build.stderr
    assert avr_build.returncode == 0, output
    for board in ("uno", "mega"):
        assert f"size {board}:" in output


def test_no_warnings(avr_build: subprocess.CompletedProcess[str]) -> None:
    output = avr_build.stdout + avr_build.stderr
    warnings = [line for line in output.splitlines() if "warning" in line.lower()]
    assert warnings == []


def test_size_budget(avr_build: subprocess.CompletedProcess[str]) -> None:
    sizes = {m[1]: tuple(int(x) for x in m.groups()[1:])
             for m in SIZE_LINE.finditer(avr_build.stdout)}
    assert set(sizes) == {"uno", "mega"}, avr_build.stdout
    for board, (flash, flash_max, ram, ram_max) in sizes.items():
        print(f"{board}: flash {flash} of {flash_max} B ({100 * flash / flash_max:.1f} %), "
              f"RAM {ram} of {ram_max} B ({100 * ram / ram_max:.1f} %)")
    flash, flash_max, ram, ram_max = sizes["uno"]
    assert flash * 100 <= 75 * flash_max, "Uno flash above 75 %"
    assert ram * 100 <= 60 * ram_max, "Uno RAM above 60 %"
    assert "size uno: within budget" in avr_build.stdout
