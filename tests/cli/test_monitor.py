"""`ugv monitor` against a real pseudo-terminal pair, fed valid and corrupted lines."""

import os
import subprocess
import sys
import tty

from protocol import WITH_SIDE_RANGERS, Event, Motor, SensorFrame, SideRanges, codec_for, encode

FRAME = SensorFrame(1, 1000, 850, None, 4000, 1234, -5, 7, 0x01)


def start_monitor(path: str, *args: str) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-m", "ugv", "monitor", path, *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ready = proc.stderr.readline()
    assert ready.startswith(f"monitoring {path}"), ready
    return proc


def test_monitor_prints_messages_and_counts_bad_lines() -> None:
    master, slave = os.openpty()
    tty.setraw(master)
    path = os.ttyname(slave)
    proc = start_monitor(path, "--count", "6", "--raw")
    corrupted = bytearray(encode(FRAME))
    corrupted[10] ^= 0x04
    os.write(master, encode(FRAME) + bytes(corrupted) + b"garbage\xff\n"
             + encode(Motor(3, 1, 1500, 1500)) + encode(Event(2, "FAILSAFE", 1)) + b"\n")
    out, err = proc.communicate(timeout=20)
    os.close(master)
    os.close(slave)
    assert proc.returncode == 0, err
    lines = out.splitlines()
    decoded = [line.split(maxsplit=1)[1] for line in lines if " << " not in line]
    assert decoded == [
        "S seq=1 t_ms=1000 left_mm=850 front_mm=- right_mm=4000 heading_decideg=1234 "
        "enc_left=-5 enc_right=7 flags=01  [bad 0]",
        decoded[1],
        "!! non_ascii: byte >= 0x80  [bad 2]",
        "!! direction: Motor  [bad 3]",
        "E seq=2 code=FAILSAFE value=1  [bad 3]",
    ]
    assert decoded[1].startswith("!! crc: ") and decoded[1].endswith("[bad 1]")
    raw = [line.split(" << ", 1)[1] for line in lines if " << " in line]
    assert raw[2] == "garbage\\xFF" and raw[5] == ""
    assert err.strip().splitlines()[-1] == (
        "lines 6, messages 2, bad 3 (crc 1, direction 1, non_ascii 1)")


def test_monitor_missing_port_says_so(tmp_path) -> None:
    missing = str(tmp_path / "ttyACM9")
    proc = subprocess.run([sys.executable, "-m", "ugv", "monitor", missing],
                          capture_output=True, text=True, timeout=20)
    assert proc.returncode == 1
    assert proc.stderr.startswith(f"ugv: error: serial port {missing} does not exist")
    assert "ugv emulate" in proc.stderr


def test_monitor_busy_port_says_so() -> None:
    master, slave = os.openpty()
    path = os.ttyname(slave)
    holder = start_monitor(path)
    try:
        proc = subprocess.run([sys.executable, "-m", "ugv", "monitor", path],
                              capture_output=True, text=True, timeout=20)
    finally:
        holder.kill()
        holder.wait()
        os.close(master)
        os.close(slave)
    assert proc.returncode == 1
    assert proc.stderr.startswith(f"ugv: error: serial port {path} is busy")


def test_monitor_with_side_rangers_shows_r_lines_and_without_counts_them() -> None:
    side = codec_for(WITH_SIDE_RANGERS)
    data = side.encode(SideRanges(0, 1000, 480, None)) + encode(FRAME)
    outputs = []
    for flags in (["--side-rangers"], []):
        master, slave = os.openpty()
        tty.setraw(master)
        proc = start_monitor(os.ttyname(slave), "--count", "2", *flags)
        os.write(master, data)
        out, err = proc.communicate(timeout=20)
        os.close(master)
        os.close(slave)
        assert proc.returncode == 0, err
        outputs.append((out.splitlines()[0].split(maxsplit=1)[1], err.strip().splitlines()[-1]))
    assert outputs[0] == ("R seq=0 t_ms=1000 side_left_mm=480 side_right_mm=-  [bad 0]",
                          "lines 2, messages 2, bad 0")
    assert outputs[1] == ("!! unknown_type: type 'R'  [bad 1]",
                          "lines 2, messages 1, bad 1 (unknown_type 1)")
