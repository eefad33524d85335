"""The host-native doctest suite: golden vectors, line reader, failsafe, encoders, rangers."""

import re
import shutil
from pathlib import Path

from fw_tools import FIRMWARE, make, require

SUMMARY = re.compile(r"\[doctest\] test cases:\s*(\d+) \|\s*(\d+) passed \|\s*(\d+) failed")
ASSERTS = re.compile(r"\[doctest\] assertions:\s*(\d+) \|\s*(\d+) passed \|\s*(\d+) failed")


def test_native_suite_passes() -> None:
    require(shutil.which("g++") is not None, "g++")
    require(Path("/usr/include/doctest/doctest.h").is_file(), "doctest.h (doctest-dev)")
    done = make("native-test", f"VECTORS={FIRMWARE.parent / 'protocol' / 'vectors.txt'}")
    output = done.stdout + done.stderr
    print(output)
    cases = SUMMARY.search(output)
    asserts = ASSERTS.search(output)
    assert cases and asserts, output
    total, passed, failed = (int(x) for x in cases.groups())
    assert failed == 0 and passed == total >= 30, output
    assert int(asserts[3]) == 0
    assert done.returncode == 0


def test_every_golden_vector_replayed() -> None:
    done = make("native-test", f"VECTORS={FIRMWARE.parent / 'protocol' / 'vectors.txt'}")
    replayed = re.search(r"golden vectors replayed: (\d+) \((\d+) ok, (\d+) err\)", done.stdout)
    assert replayed, done.stdout
    text = (FIRMWARE.parent / "protocol" / "vectors.txt").read_text(encoding="ascii")
    cases = [row for row in text.splitlines() if row.startswith(("ok\t", "err\t"))]
    assert int(replayed[1]) == len(cases)
    assert int(replayed[2]) == sum(row.startswith("ok\t") for row in cases)
