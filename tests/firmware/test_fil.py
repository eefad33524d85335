"""Firmware in the loop: the Uno and Mega ELFs under arduino_firmware/tools/simavr/fil.c, driven
by a small world peer speaking the channel of CHANNEL.md over a socketpair, and a controller on
the pty speaking the wire protocol: distances, heading and encoder positions from the world
reach the frames; the pulse widths commanded over the pty reach the world; the failsafe trips
after the firmware's own 250 ms; a compass fault is a NACK and shows in the frames. The side
ranger build of both boards: the world's side pair reaches the R line before every S.
"""

import itertools
import os
import socket
import struct
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
import serial
from fw_tools import BOARDS, FIRMWARE, make

from protocol import (
    BASE,
    WITH_SIDE_RANGERS,
    Hello,
    MessageSet,
    Motor,
    SensorFrame,
    SideRanges,
    StreamDecoder,
    encode,
)
from protocol.messages import Sender, Status

WORLD = struct.Struct("<I3HHIiiI2H")  # world -> harness, 32 bytes (CHANNEL.md)
OUT = struct.Struct("<IIQ2I2IHHI")    # harness -> world, 40 bytes
STEP_US = 1000
RANGES_MM = (850, 1200, 0)            # 0: nothing heard
SIDE_RANGES_MM = (480, 0)             # side_left, side_right
HEADING_DECIDEG = 900
ENC_FROM, ENC_TO = 300, 1300          # steps during which the wheels turn
ENC_PER_STEP = (2, -1)                # counts per step, left and right
LAST_COMMAND_STEP = 1500              # the controller stops answering here
COMPASS_FAULT_STEP = 1800
STEPS = 2100


@dataclass
class Outcome:
    frames: list[SensorFrame]
    hellos: list[Hello]
    lines: list[object]          # every message the firmware sent, in order
    out: list[tuple[int, ...]]   # every output record
    last_command_t_us: int
    wall_s: float


def world_at(step: int) -> bytes:
    turning = min(max(step - ENC_FROM, 0), ENC_TO - ENC_FROM)
    left, right = (n * turning for n in ENC_PER_STEP)
    compass = 0 if step >= COMPASS_FAULT_STEP else 1
    stop = 1 if step == STEPS - 1 else 0
    return WORLD.pack(step, *RANGES_MM, HEADING_DECIDEG, compass, left, right, stop,
                      *SIDE_RANGES_MM)


def run_fil(fil: Path, elf: Path, board: str, link: Path, pacing: str, steps: int,
            messages: MessageSet = BASE) -> Outcome:
    """Run the ELF in the loop for `steps` steps, answering every frame as a controller would;
    `messages`: the set the firmware speaks (the side ranger build's: WITH_SIDE_RANGERS)."""
    ours, theirs = socket.socketpair()
    proc = subprocess.Popen([str(fil), str(elf), "--board", board, "--link", str(link),
                             "--world-fd", str(theirs.fileno()), "--step-us", str(STEP_US),
                             "--pacing", pacing], pass_fds=[theirs.fileno()],
                            stderr=subprocess.PIPE)
    theirs.close()
    decoder = StreamDecoder(accept=messages.types_sent_by(Sender.FIRMWARE), messages=messages)
    frames: list[SensorFrame] = []
    hellos: list[Hello] = []
    lines: list[object] = []
    out: list[tuple[int, ...]] = []
    seq, last_command_t_us = 0, 0
    start = time.monotonic()
    try:
        ours.sendall(world_at(0))
        first = OUT.unpack(recv_exactly(ours, OUT.size))
        out.append(first)
        port = serial.Serial(str(link), 115200, timeout=0)
        for step in range(1, steps):
            # What the firmware sent during the previous step, answered as a controller would.
            for received in decoder.feed(port.read(4096)):
                m = received.message
                lines.append(m)
                if isinstance(m, Hello):
                    hellos.append(m)
                elif isinstance(m, SensorFrame):
                    frames.append(m)
                    if hellos and step < LAST_COMMAND_STEP:
                        port.write(encode(Motor(seq, m.seq, 1250, 1750)))
                        seq = (seq + 1) % 65536
                        last_command_t_us = out[-1][2]
            ours.sendall(world_at(step))
            out.append(OUT.unpack(recv_exactly(ours, OUT.size)))
        port.close()
    finally:
        ours.close()
        proc.wait(timeout=30)
    assert decoder.bad_lines == 0
    return Outcome(frames, hellos, lines, out, last_command_t_us, time.monotonic() - start)


def recv_exactly(sock: socket.socket, n: int) -> bytes:
    data = b""
    while len(data) < n:
        chunk = sock.recv(n - len(data))
        assert chunk, "the harness hung up"
        data += chunk
    return data


@pytest.fixture(scope="module")
def fil_harness(elves: dict[str, Path]) -> Path:
    done = make("simavr")
    assert done.returncode == 0, done.stdout + done.stderr
    return FIRMWARE / "build" / "simavr" / "fil"


@pytest.fixture(scope="module", params=BOARDS)
def lockstep(request: pytest.FixtureRequest, fil_harness: Path, elves: dict[str, Path],
             tmp_path_factory: pytest.TempPathFactory) -> Outcome:
    board = request.param
    link = tmp_path_factory.mktemp(f"fil-{board}") / "ugv-arduino"
    return run_fil(fil_harness, elves[board], board, link, "lockstep", STEPS)


def test_handshake_and_frame_rate(lockstep: Outcome) -> None:
    assert len(lockstep.hellos) == 1 and lockstep.hellos[0].seq == 0
    t = [f.t_ms for f in lockstep.frames][1:]  # the first comes at once after the hello
    assert all(b - a == 20 for a, b in itertools.pairwise(t))
    # 2.1 s of simulated time at 50 Hz, less the boot and the bytes still in flight.
    assert 100 <= len(lockstep.frames) <= 105


def test_world_distances_and_heading_reach_the_frames(lockstep: Outcome) -> None:
    swept = [f for f in lockstep.frames if 100 <= f.t_ms < COMPASS_FAULT_STEP - 20]
    assert len(swept) >= 70
    for f in swept:
        assert f.left_mm is not None and abs(f.left_mm - RANGES_MM[0]) <= 10
        assert f.front_mm is not None and abs(f.front_mm - RANGES_MM[1]) <= 10
        assert f.right_mm is None
        assert f.heading_decideg == HEADING_DECIDEG
        assert not f.flags & Status.COMPASS_FAULT


def test_encoder_positions_reach_the_frames(lockstep: Outcome) -> None:
    turned = ENC_TO - ENC_FROM
    done = [f for f in lockstep.frames if f.t_ms >= ENC_TO + 5]
    assert done and all((f.enc_left, f.enc_right) ==
                        (ENC_PER_STEP[0] * turned, ENC_PER_STEP[1] * turned) for f in done)
    for f in lockstep.frames:  # at most one step of edges behind the world
        turning = min(max(f.t_ms - ENC_FROM, 0), turned)
        assert abs(f.enc_left - ENC_PER_STEP[0] * turning) <= 2 * abs(ENC_PER_STEP[0])
    assert not any(f.flags & Status.ENCODER_ERROR for f in lockstep.frames)


def test_commanded_pulses_reach_the_world_and_the_failsafe_trips(lockstep: Outcome) -> None:
    commanded = [r for r in lockstep.out if 200_000 <= r[2] < lockstep.last_command_t_us]
    assert commanded and all((r[3], r[4]) == (1_250_000, 1_750_000) for r in commanded)
    idle = [r[2] for r in lockstep.out if r[2] > lockstep.last_command_t_us and r[3] == 1_500_000]
    assert idle, "the failsafe never tripped"
    tripped_after_ms = (idle[0] - lockstep.last_command_t_us) / 1000
    assert 249 <= tripped_after_ms <= 262
    assert all(r[7] == 0 for r in lockstep.out)  # no reset


def test_compass_fault_is_a_nack(lockstep: Outcome) -> None:
    faulted = [f for f in lockstep.frames if f.t_ms >= COMPASS_FAULT_STEP + 25]
    assert faulted and all(f.heading_decideg is None and f.flags & Status.COMPASS_FAULT
                           for f in faulted)


def test_realtime_pacing_holds_the_wall_clock(fil_harness: Path, elves: dict[str, Path],
                                              tmp_path: Path) -> None:
    steps = 400
    outcome = run_fil(fil_harness, elves["uno"], "uno", tmp_path / "ugv-arduino", "realtime",
                      steps)
    simulated_s = outcome.out[-1][2] / 1e6
    print(f"realtime pacing: {simulated_s:.3f} s simulated in {outcome.wall_s:.3f} s wall")
    assert outcome.wall_s >= simulated_s * 0.98
    assert len(outcome.frames) >= 15


def test_world_fd_must_be_given(fil_harness: Path, elves: dict[str, Path], tmp_path: Path) -> None:
    done = subprocess.run([str(fil_harness), str(elves["uno"]), "--link", str(tmp_path / "x")],
                          capture_output=True, text=True, timeout=30, check=False)
    assert done.returncode == 2 and "usage" in done.stderr
    assert not os.path.exists(tmp_path / "x")


@pytest.fixture(scope="module", params=BOARDS)
def side_lockstep(request: pytest.FixtureRequest, fil_harness: Path, side_elves: dict[str, Path],
                  tmp_path_factory: pytest.TempPathFactory) -> Outcome:
    board = request.param
    link = tmp_path_factory.mktemp(f"fil-{board}-side") / "ugv-arduino"
    return run_fil(fil_harness, side_elves[board], board, link, "lockstep", STEPS,
                   WITH_SIDE_RANGERS)


def test_side_world_reaches_the_r_lines(side_lockstep: Outcome) -> None:
    """The world's side pair (480 mm, nothing heard: the zeros of a world that predates the
    pair) in the R before every S; the S and the controller's loop as without the pair."""
    assert [h.msgset for h in side_lockstep.hellos] == [WITH_SIDE_RANGERS.hash]
    pairs = [(r, s) for r, s in itertools.pairwise(side_lockstep.lines)
             if isinstance(s, SensorFrame)]
    assert len(pairs) == len(side_lockstep.frames) >= 100
    assert all(isinstance(r, SideRanges) and (r.seq + 1) % 65536 == s.seq and r.t_ms == s.t_ms
               for r, s in pairs)
    swept = [(r, s) for r, s in pairs if 160 <= s.t_ms < COMPASS_FAULT_STEP - 20]
    assert len(swept) >= 70
    for r, s in swept:
        assert r.side_left_mm is not None and abs(r.side_left_mm - SIDE_RANGES_MM[0]) <= 10
        assert r.side_right_mm is None
        assert s.left_mm is not None and abs(s.left_mm - RANGES_MM[0]) <= 10
        assert s.heading_decideg == HEADING_DECIDEG
    commanded = [r for r in side_lockstep.out if 200_000 <= r[2] < side_lockstep.last_command_t_us]
    assert commanded and all((r[3], r[4]) == (1_250_000, 1_750_000) for r in commanded)
