"""Both boards build warning-free with the Debian toolchain, as the three-ranger vehicle and with
the side ranger pair, and fit the Uno's size budget."""

import re
import subprocess

SIZE_LINE = re.compile(
    r"^size ([\w-]+): flash (\d+) / (\d+) bytes \(\d+ %\), RAM (\d+) / (\d+) bytes", re.MULTILINE)
BUILDS = {"uno", "mega", "uno-side", "mega-side"}


def sizes(avr_build: subprocess.CompletedProcess[str]) -> dict[str, tuple[int, ...]]:
    """flash, flash available, RAM, RAM available (bytes) of each build, from make's report."""
    return {m[1]: tuple(int(x) for x in m.groups()[1:])
            for m in SIZE_LINE.finditer(avr_build.stdout)}


def test_every_build(avr_build: subprocess.CompletedProcess[str]) -> None:
    output = avr_build.stdout + avr_build.stderr
    assert avr_build.returncode == 0, output
    assert set(sizes(avr_build)) == BUILDS, output


def test_no_warnings(avr_build: subprocess.CompletedProcess[str]) -> None:
    output = avr_build.stdout + avr_build.stderr
    warnings = [line for line in output.splitlines() if "warning" in line.lower()]
    assert warnings == []


def test_size_budget(avr_build: subprocess.CompletedProcess[str]) -> None:
    found = sizes(avr_build)
    assert set(found) == BUILDS, avr_build.stdout
    for board, (flash, flash_max, ram, ram_max) in sorted(found.items()):
        print(f"{board}: flash {flash} of {flash_max} B ({100 * flash / flash_max:.1f} %), "
              f"RAM {ram} of {ram_max} B ({100 * ram / ram_max:.1f} %)")
    for board in ("uno", "uno-side"):
        flash, flash_max, ram, ram_max = found[board]
        assert flash * 100 <= 75 * flash_max, f"{board} flash above 75 %"
        assert ram * 100 <= 60 * ram_max, f"{board} RAM above 60 %"
        assert f"size {board}: within budget" in avr_build.stdout

