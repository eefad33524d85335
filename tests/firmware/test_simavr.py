"""The Uno firmware under simavr: hello, pulses, failsafe, frames; decoded again in Python."""

import re
from pathlib import Path

import pytest
from fw_tools import run_smoke

from protocol import MESSAGE_SET_HASH, PROTOCOL_VERSION, Hello, SensorFrame, StreamDecoder
from protocol.messages import Sender, types_sent_by

CHECK = re.compile(r"^check (\w+): (PASS|FAIL)", re.MULTILINE)
CLOSING = re.compile(r"^(\d+) passed, (\d+) failed$", re.MULTILINE)
EXPECTED = {
    "hello_first_line_valid", "hello_firmware", "hello_msgset", "hello_protocol", "hello_seq_0",
    "idle_s1", "idle_s2", "commanded_s1_ocr1a", "commanded_s2_ocr1b", "failsafe_cleared_event",
    "failsafe_tripped_event", "failsafe_after_250ms", "failsafe_s1", "failsafe_s2", "pong",
    "all_lines_valid", "seq_consecutive", "frames_50hz", "frame_period_20ms",
    "hello_before_frames", "ranger_pings_29ms_apart", "ranger_order_lfr", "no_loop_overrun",
}


@pytest.fixture(scope="module")
def smoke(smoke_harness: Path, uno_elf: Path, tmp_path_factory: pytest.TempPathFactory):
    log = tmp_path_factory.mktemp("simavr") / "uart.log"
    return run_smoke(smoke_harness, uno_elf, log), log.read_bytes()


def results(report: str) -> dict[str, str]:
    return dict(CHECK.findall(report))


def test_smoke_checks_pass(smoke) -> None:
    report, _ = smoke
    checks = results(report)
    assert set(checks) >= EXPECTED, sorted(EXPECTED - set(checks))
    assert [name for name, outcome in checks.items() if outcome != "PASS"] == []
    closing = CLOSING.search(report)
    assert closing and closing[2] == "0" and int(closing[1]) == len(checks)


def test_compass_heading_and_no_fault(smoke) -> None:
    report, _ = smoke
    checks = results(report)
    assert checks["compass_heading"] == "PASS"
    assert checks["compass_no_fault"] == "PASS"


def test_missing_compass_is_a_fault_not_a_hang(smoke_harness: Path, uno_elf: Path,
                                               tmp_path: Path) -> None:
    report = run_smoke(smoke_harness, uno_elf, tmp_path / "uart.log", "--no-compass")
    checks = results(report)
    assert checks["compass_missing_heading"] == "PASS"
    assert checks["compass_fault_flag"] == "PASS"
    assert checks["frames_50hz"] == "PASS"
    assert checks["no_loop_overrun"] == "PASS"


def test_python_codec_decodes_the_firmware_output(smoke) -> None:
    _, uart = smoke
    decoder = StreamDecoder(accept=types_sent_by(Sender.FIRMWARE))
    received = decoder.feed(uart)
    assert decoder.bad_lines == 0
    messages = [r.message for r in received]
    hello = messages[0]
    assert isinstance(hello, Hello)
    assert hello.seq == 0
    assert hello.firmware == "ugv-fw"
    assert hello.version == "1.0.0"
    assert hello.protocol == PROTOCOL_VERSION
    assert hello.msgset == MESSAGE_SET_HASH == 0xEA40
    frames = [m for m in messages if isinstance(m, SensorFrame)]
    assert 48 <= len(frames) <= 51
    assert all(m.heading_decideg == 1234 for m in frames[1:])
    assert [m.seq for m in messages] == list(range(len(messages)))
