"""The host-native doctest suite, built once per firmware variant (three rangers; with the side
pair): golden vectors, line reader, failsafe, encoders, rangers, the R line."""

import re
import shutil
import subprocess
from pathlib import Path

import pytest
from fw_tools import FIRMWARE, make, require

VARIANT = re.compile(r"^native tests: (\d) rangers, message set ([0-9A-F]{4})$", re.MULTILINE)
SUMMARY = re.compile(r"\[doctest\] test cases:\s*(\d+) \|\s*(\d+) passed \|\s*(\d+) failed")
ASSERTS = re.compile(r"\[doctest\] assertions:\s*(\d+) \|\s*(\d+) passed \|\s*(\d+) failed")
REPLAYED = re.compile(r"golden vectors replayed: (\d+) \((\d+) ok, (\d+) err\)")
VARIANTS = [("3", "EA40"), ("5", "85D8")]  # in the order `make native-test` runs them


@pytest.fixture(scope="module")
def native_run() -> subprocess.CompletedProcess[str]:
    require(shutil.which("g++") is not None, "g++")
    require(Path("/usr/include/doctest/doctest.h").is_file(), "doctest.h (doctest-dev)")
    done = make("native-test", f"VECTORS={FIRMWARE.parent / 'protocol' / 'vectors.txt'}")
    print(done.stdout + done.stderr)
    return done


def test_native_suite_passes_for_both_variants(
        native_run: subprocess.CompletedProcess[str]) -> None:
    output = native_run.stdout + native_run.stderr
    assert VARIANT.findall(output) == VARIANTS, output
    cases = SUMMARY.findall(output)
    asserts = ASSERTS.findall(output)
    assert len(cases) == len(asserts) == len(VARIANTS), output
    for (total, passed, failed), (_, _, asserts_failed) in zip(cases, asserts, strict=True):
        assert failed == "0" and asserts_failed == "0", output
        assert passed == total and int(total) >= 30, output
    assert native_run.returncode == 0


def test_every_golden_vector_replayed(native_run: subprocess.CompletedProcess[str]) -> None:
    """Each variant replays every vector: the base set's lines decode the same with R added."""
    replayed = REPLAYED.findall(native_run.stdout)
    assert len(replayed) == len(VARIANTS), native_run.stdout
    text = (FIRMWARE.parent / "protocol" / "vectors.txt").read_text(encoding="ascii")
    cases = [row for row in text.splitlines() if row.startswith(("ok\t", "err\t"))]
    for total, ok, _ in replayed:
        assert int(total) == len(cases)
        assert int(ok) == sum(row.startswith("ok\t") for row in cases)
