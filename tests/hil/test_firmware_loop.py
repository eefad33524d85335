"""HIL with the real firmware: the Uno and Mega ELFs under the simavr harness, the emulator's
plant on its world channel (hil_emulator/firmware_loop.py).

A host written here speaks the wire protocol on the harness' pty between lock-step steps
(handshake, frame rate, failsafe, a bad line); then `ugv sim --firmware` runs the real
controller process on two thesis scenarios and its outcomes are compared with the Python
impersonation's. The side ranger builds run `ugv sim --firmware --side-rangers` down a corridor
whose walls stand at two different distances from the flanks; a build that does not fit the
scenario is refused before anything runs. The builds come from tests/firmware's own fixtures:
a missing toolchain is a failure naming the packages, never a skip.
"""

import itertools
import json
import statistics
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import serial

from hil_emulator.faults import FaultError, FaultPlan
from hil_emulator.firmware_loop import (
    BOARDS,
    HARNESS,
    OUT,
    WORLD,
    FirmwareLoop,
    FirmwareLoopError,
    FirmwareWorld,
    build_elf,
    elf_board,
)
from hil_emulator.scenario import Scenario, load_scenario, with_side_rangers
from pi_controller.logs.fieldlog import read_log
from protocol import (
    WITH_SIDE_RANGERS,
    Event,
    Hello,
    HostHello,
    Motor,
    ProtocolError,
    SensorFrame,
    SideRanges,
    StreamDecoder,
    codec_for,
    encode,
)
from protocol.messages import (
    MESSAGE_SET_HASH,
    PROTOCOL_VERSION,
    Sender,
    Status,
    types_sent_by,
)

STEPS = 3000                 # 3 s of simulated time at 1 ms a step
BAD_LINE_STEP = 1000
LAST_ANSWER_STEP = 2000      # the host stops answering here
FAILSAFE_TIMEOUT_MS = 250    # protocol/SPEC.md section 5
FRAME_HZ = 50.0
FORWARD_US = 1350            # both channels forward (the lab's Sabertooth: independent mode,
                             # both motors wired inverted)


@dataclass
class HostRun:
    """What a host on the pty saw, each message with the simulated time it was read at."""

    hellos: list[tuple[float, Hello]] = field(default_factory=list)
    frames: list[tuple[float, SensorFrame]] = field(default_factory=list)
    events: list[tuple[float, Event]] = field(default_factory=list)
    pulses: list[tuple[float, tuple[float, float]]] = field(default_factory=list)
    speed_mps: list[tuple[float, float]] = field(default_factory=list)
    last_answer_s: float = 0.0
    bad_lines_seen: int = 0


def host_run(elf: Path, board: str, link: Path) -> HostRun:
    loop = FirmwareLoop(load_scenario("lab"), elf, board=board, speed="max", link=str(link),
                        until_s=STEPS / 1000)
    world = loop.world
    run = HostRun()
    decoder = StreamDecoder(accept=types_sent_by(Sender.FIRMWARE))
    port = None
    seq = 0
    for step, _ in enumerate(loop.steps()):
        if step == STEPS - 2:
            break  # the last step's record is on its way: the harness may have closed its pty
        t = world.t_s
        run.pulses.append((t, world.pulses_us))
        run.speed_mps.append((t, world.plant.vehicle.v))
        if port is None:  # the boot hello may be gone before the port opens: ask for one
            port = serial.Serial(str(link), 115200, timeout=0)
            port.write(encode(HostHello(0, "test", "0", PROTOCOL_VERSION, MESSAGE_SET_HASH)))
            seq = 1
        for received in decoder.feed(port.read(4096)):
            m = received.message
            if isinstance(m, Hello):
                run.hellos.append((t, m))
            elif isinstance(m, Event):
                run.events.append((t, m))
            elif isinstance(m, SensorFrame):
                run.frames.append((t, m))
                if run.hellos and step < LAST_ANSWER_STEP:
                    port.write(encode(Motor(seq, m.seq, FORWARD_US, FORWARD_US)))
                    seq = (seq + 1) % 65536
                    run.last_answer_s = t
        if step == BAD_LINE_STEP:
            port.write(b"$M,9,9,1500,1500*0000\n")  # a wrong check value
    port.close()
    run.bad_lines_seen = decoder.bad_lines
    return run


@pytest.fixture(scope="module", params=["uno", "mega"])
def lockstep(request: pytest.FixtureRequest, smoke_harness: Path, elves: dict[str, Path],
             tmp_path_factory: pytest.TempPathFactory) -> HostRun:
    link = tmp_path_factory.mktemp(f"loop-{request.param}") / "ugv-arduino"
    return host_run(elves[request.param], request.param, link)


def test_handshake(lockstep: HostRun) -> None:
    assert 1 <= len(lockstep.hellos) <= 2  # the boot hello, if the port was open, and the answer
    t_hello, hello = lockstep.hellos[-1]
    assert t_hello < 0.05  # the answer to the host hello sent at once
    assert hello.firmware == "ugv-fw" and hello.protocol == PROTOCOL_VERSION
    assert hello.msgset == MESSAGE_SET_HASH
    # Frames follow the hello. A boot hello cut short by the port's opening is a bad line, and
    # the frame sent right after it may then be read before the answer to the host's hello.
    assert lockstep.bad_lines_seen <= 1
    early = [t for t, _ in lockstep.frames if t < lockstep.hellos[0][0]]
    assert len(early) <= lockstep.bad_lines_seen
    assert any(t > t_hello for t, _ in lockstep.frames)


def test_frame_rate_within_five_percent_at_the_host(lockstep: HostRun) -> None:
    # Arrival times in simulated seconds: in lock-step the wall clock says how fast the machine
    # is, not how fast the firmware sends (the benchmark reports the wall-clock ratio).
    arrivals = [t for t, _ in lockstep.frames if 0.5 <= t < 2.5]
    rate = (len(arrivals) - 1) / (arrivals[-1] - arrivals[0])
    assert abs(rate - FRAME_HZ) <= 0.05 * FRAME_HZ, rate
    # a single gap shows when the host got to read the pty, which the machine's load decides
    # (the harness runs beside the world, not in step with the host's reads): judge the median
    gaps_ms = [round((b - a) * 1000) for a, b in itertools.pairwise(arrivals)]
    assert 19 <= statistics.median(gaps_ms) <= 21, gaps_ms
    t_ms = [f.t_ms for t, f in lockstep.frames if t >= 0.1]  # after the port's opening
    assert all(b - a == 20 for a, b in itertools.pairwise(t_ms))


def test_commands_drive_the_plant_and_the_failsafe_trips_at_its_timeout(
        lockstep: HostRun) -> None:
    commanded = [p for t, p in lockstep.pulses if 0.3 <= t <= lockstep.last_answer_s]
    assert commanded and all(p == (FORWARD_US, FORWARD_US) for p in commanded[5:])
    moving = [v for t, v in lockstep.speed_mps if 1.5 <= t <= lockstep.last_answer_s]
    assert min(moving) > 0.2  # the vehicle drives forward under the firmware's pulses
    idle_t = next(t for t, p in lockstep.pulses
                  if t > lockstep.last_answer_s and p == (1500.0, 1500.0))
    delay_ms = (idle_t - lockstep.last_answer_s) * 1000
    assert FAILSAFE_TIMEOUT_MS <= delay_ms <= FAILSAFE_TIMEOUT_MS + 12, delay_ms
    late = [f for t, f in lockstep.frames if t >= idle_t + 0.025]
    assert late and all(f.flags & Status.FAILSAFE for f in late)
    assert any(e.code == "FAILSAFE" and e.value == 1 for _, e in lockstep.events)
    stopped = [v for t, v in lockstep.speed_mps if t >= STEPS / 1000 - 0.05]
    assert max(map(abs, stopped)) < 0.5 * min(moving)  # idle pulses slow the vehicle down


def test_a_bad_line_is_counted_by_the_firmware(lockstep: HostRun) -> None:
    sent_s = BAD_LINE_STEP / 1000
    flagged = [t for t, f in lockstep.frames if f.flags & Status.RX_ERROR]
    assert flagged and all(sent_s < t <= sent_s + 0.045 for t in flagged)
    assert [e.value for _, e in lockstep.events if e.code == "RXERR"] == [1]


def test_missing_harness_or_elf_is_a_clear_error(tmp_path: Path, elves: dict[str, Path]) -> None:
    scenario = load_scenario("lab")
    with pytest.raises(FirmwareLoopError, match="make -C arduino_firmware simavr"):
        FirmwareLoop(scenario, tmp_path / "none.elf", link=str(tmp_path / "tty"))
    with pytest.raises(FirmwareLoopError, match=r"harness .* is missing.*simavr"):
        FirmwareLoop(scenario, elves["uno"], link=str(tmp_path / "tty"),
                     harness=tmp_path / "fil")
    done = subprocess.run([sys.executable, "-m", "ugv", "emulate", "lab", "--firmware",
                           str(tmp_path / "none.elf"), "--link", str(tmp_path / "tty")],
                          capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 1 and "make -C arduino_firmware simavr" in done.stderr
    assert "Traceback" not in done.stderr
    assert HARNESS.name == "fil"


def test_an_elf_run_on_the_wrong_board_is_refused_naming_the_right_one(
        tmp_path: Path, smoke_harness: Path, elves: dict[str, Path],
        side_elves: dict[str, Path]) -> None:
    # the ELF header's AVR architecture: avr5 for the Uno's ATmega328P, avr6 for the Mega's
    assert {board: elf_board(elf) for board, elf in elves.items()} == {"uno": "uno",
                                                                        "mega": "mega"}
    assert {board: elf_board(elf) for board, elf in side_elves.items()} == {"uno": "uno",
                                                                             "mega": "mega"}
    scenario = load_scenario("lab")
    with pytest.raises(FirmwareLoopError, match=r"built for the uno \(avr5\), not the mega "
                                                r"\(avr6\): run it with --board uno"):
        FirmwareLoop(scenario, elves["uno"], board="mega", link=str(tmp_path / "tty"))
    text = tmp_path / "notes.elf"
    text.write_text("not a firmware\n" * 4)
    with pytest.raises(FirmwareLoopError, match="is not an AVR ELF file"):
        FirmwareLoop(scenario, text, board="uno", link=str(tmp_path / "tty"))
    done = subprocess.run([sys.executable, "-m", "ugv", "sim", "lab", "--firmware",
                           str(elves["mega"]), "--board", "uno"],
                          capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 4, done.stderr      # bad input: nothing ran
    assert "built for the mega (avr6), not the uno (avr5): run it with --board mega" in \
        done.stderr
    assert "Traceback" not in done.stderr


@pytest.mark.parametrize("word", ["flip=0.01", "drop-rx=0.1", "vanish=2@3", "reset@4",
                                  "echo-stuck-high=left@1"])
def test_faults_without_a_meaning_here_are_refused(word: str) -> None:
    with pytest.raises(FaultError, match="apply with --firmware"):
        FirmwareWorld(load_scenario("lab"), faults=FaultPlan.parse([word]))


def test_sensor_faults_reach_the_world_records() -> None:
    plan = FaultPlan.parse(["compass@0.002-0.004", "ranger-noecho=front@0", "encoder-stuck=left@0"])
    world = FirmwareWorld(load_scenario("lab"), faults=plan)
    records = []
    for step in range(6):
        records.append(WORLD.unpack(world.world_record()))
        world.advance()
        world.take_output(OUT.pack(step, 0, 0, (step + 1) * 1000, 1_600_000, 1_600_000, 0, 0,
                                   0, 0, 0))
    compass_bits = [r[5] for r in records]
    assert compass_bits == [1, 1, 0, 0, 1, 1]
    assert all(r[2] == 0 for r in records)  # front: nothing heard
    assert all(r[6] == 0 for r in records)  # left encoder held at its value
    assert all(1 <= r[1] <= 4000 or r[1] == 0 for r in records)


def sim(tmp_path: Path, scenario: str, *args: str) -> dict:
    """`ugv sim SCENARIO --json` at max speed: its summary, with ``out`` (the run's files) and
    ``stderr``."""
    out = tmp_path / f"{Path(scenario).stem}-{'fw' if args else 'py'}"
    proc = subprocess.run([sys.executable, "-m", "ugv", "sim", scenario, "--json", "--speed",
                           "max", "--out", str(out), *args],
                          capture_output=True, text=True, timeout=1200, check=False)
    assert proc.stdout, proc.stderr[-2000:]
    return {**json.loads(proc.stdout.splitlines()[-1]), "out": out, "stderr": proc.stderr}


PATH_TOLERANCE = 0.05
"""Path length of the firmware run against the impersonation's: within 5 %. Measured 0.6-1.3 %
(ch6_scenario_1 21.70 vs 21.57 m and 21.86 vs 21.67 m, ch7_case_1 24.77 vs 24.45 m): the firmware
triggers its rangers on its own schedule, not the model's 30 ms grid, its pulses reach the plant
one 1 ms step late and the handshake starts at another instant, so the runs part by a few
centimetres of swerve; 5 % is about four times the largest difference seen."""


@pytest.mark.parametrize("scenario", ["ch6_scenario_1", "ch7_case_1"])
def test_thesis_scenarios_with_the_real_firmware_match_the_impersonation(
        tmp_path: Path, scenario: str, elves: dict[str, Path], smoke_harness: Path) -> None:
    # the thesis' switch navigator, on which the path tolerance was measured: the comparison
    # is of the firmware, not of a navigator
    real = sim(tmp_path, scenario, "--navigator", "switch",
               "--firmware", str(elves["uno"]), "--board", "uno")
    impersonated = sim(tmp_path, scenario, "--navigator", "switch")
    print(f"{scenario}: firmware path {real['path_length_m']:.2f} m in {real['time_s']:.1f} s, "
          f"impersonation {impersonated['path_length_m']:.2f} m in "
          f"{impersonated['time_s']:.1f} s")
    assert real["reached"] and not real["collided"] and real["first_contact"] is None, real
    assert real["controller_exit"] == 0 and real["frames"] >= real["cycles"] > 0
    assert real["pose_error_m"] < 0.3
    assert (real["reached"], real["collided"]) == (impersonated["reached"],
                                                   impersonated["collided"])
    ratio = real["path_length_m"] / impersonated["path_length_m"]
    assert abs(ratio - 1) <= PATH_TOLERANCE, ratio


SIDE_WALLS = str(Path(__file__).with_name("scenarios") / "side_walls.toml")
SIDE_LEFT_MM, SIDE_RIGHT_MM = 300, 175    # from the flanks to the walls on the driven line
RANGER_TOLERANCE_MM = 10                  # the harness' world distances reach the frames
                                          # within 1 cm (tests/firmware/test_fil.py)


def test_world_records_carry_the_side_pair_at_offset_28() -> None:
    def records(scenario: Scenario) -> list[bytes]:
        world = FirmwareWorld(scenario)
        out = []
        for step in range(10):
            out.append(world.world_record())
            world.advance()
            world.take_output(OUT.pack(step, 0, 0, (step + 1) * 1000, 0, 0, 0, 0, 0, 0, 0))
        return out

    three = records(load_scenario(SIDE_WALLS))
    assert all(len(r) == WORLD.size == 32 and r[28:32] == bytes(4) for r in three)
    side = [WORLD.unpack(r) for r in records(with_side_rangers(load_scenario(SIDE_WALLS)))]
    # one ranger afresh per step in the firmware's order, left, front, right, side_left,
    # side_right (fields 1-3 and the last two, 0 until first measured); noise-free, at rest
    heard = [tuple(int(mm > 0) for mm in (*r[1:4], *r[9:])) for r in side[:5]]
    assert heard == [(1, 0, 0, 0, 0), (1, 1, 0, 0, 0), (1, 1, 1, 0, 0), (1, 1, 1, 1, 0),
                     (1, 1, 1, 1, 1)]
    assert all(r[9:] == (SIDE_LEFT_MM, SIDE_RIGHT_MM) for r in side[4:])


@pytest.fixture(scope="module", params=BOARDS)
def side_run(request: pytest.FixtureRequest, side_elves: dict[str, Path], smoke_harness: Path,
             tmp_path_factory: pytest.TempPathFactory) -> dict:
    """`ugv sim side_walls --firmware <the board's side ranger build> --side-rangers`."""
    board = request.param
    return sim(tmp_path_factory.mktemp(f"side-{board}"), SIDE_WALLS, "--firmware",
               str(side_elves[board]), "--board", board, "--side-rangers")


def side_log(run: dict) -> tuple[list[dict], list[object]]:
    """The run's field-log cycles and every line the controller read, decoded in the side
    ranger message set (None: a line that does not decode)."""
    log = read_log(next((run["out"] / "log").glob("ugv-*.jsonl")))
    decode = codec_for(WITH_SIDE_RANGERS).decode
    lines = []
    for raw in (r for r in log.raws if r.direction == "rx"):
        try:
            lines.append(decode(raw.line))
        except ProtocolError:
            lines.append(None)
    return log.cycles, lines


def test_side_build_reads_the_true_side_distances_in_the_loop(side_run: dict) -> None:
    assert side_run["reached"] and not side_run["collided"], side_run
    assert side_run["controller_exit"] == 0 and side_run["cycles"] > 100
    truth = {}
    for line in (side_run["out"] / "trace.jsonl").read_text().splitlines():
        record = json.loads(line)
        if record.get("type") == "frame":
            truth[record["seq"]] = record["truth"]["sensors"]["range_true_m"]
    cycles, _ = side_log(side_run)
    for cycle in cycles:
        frame, true_m = cycle["frame"], truth[cycle["frame"]["seq"]]
        # the walls beside the body all the way (the navigator keeps to the driven line)
        assert abs(true_m["side_left"] * 1000 - SIDE_LEFT_MM) <= 20, true_m
        assert abs(true_m["side_right"] * 1000 - SIDE_RIGHT_MM) <= 20, true_m
        for ranger in ("side_left", "side_right"):
            assert abs(frame[f"{ranger}_mm"] - true_m[ranger] * 1000) <= RANGER_TOLERANCE_MM, (
                ranger, frame, true_m)


def test_side_build_says_85d8_and_sends_an_r_before_every_s(side_run: dict) -> None:
    _, lines = side_log(side_run)
    # the controller opens the pty while the firmware runs: its first line may be cut short
    assert side_run["bad_lines_firmware"] == 0 and side_run["bad_lines_host"] <= 1
    assert None not in lines[1:]
    hellos = [m for m in lines if isinstance(m, Hello)]
    assert hellos and all(h.msgset == WITH_SIDE_RANGERS.hash for h in hellos)
    body = [m for m in lines if isinstance(m, SideRanges | SensorFrame)]
    body = body[1:] if isinstance(body[0], SensorFrame) else body  # its R before the first line
    assert len(body) > 200
    for side, frame in zip(body[0::2], body[1::2], strict=True):
        assert isinstance(side, SideRanges) and isinstance(frame, SensorFrame)
        assert side.t_ms == frame.t_ms and (side.seq + 1) % 65536 == frame.seq


@pytest.mark.parametrize(("side_elf", "flags", "advice"), [
    (False, ("--side-rangers",), "run the uno's side ranger build, {side}"),
    (True, (), "add --side-rangers (or the scenario's [sensors.ranger] side = true), or run "
               "the uno's three-ranger build, {three}"),
])
def test_a_build_that_does_not_fit_the_scenario_is_refused_before_the_run(
        tmp_path: Path, elves: dict[str, Path], smoke_harness: Path, side_elf: bool,
        flags: tuple[str, ...], advice: str) -> None:
    elf = build_elf("uno", side_elf)
    want = advice.format(side=build_elf("uno", True), three=build_elf("uno", False))
    refused = sim(tmp_path, SIDE_WALLS, "--firmware", str(elf), *flags)
    assert refused["exit"] == 4 and want in refused["error"], refused
    assert ("message set 85D8" if side_elf else "message set EA40") in refused["error"]
    assert not refused["out"].exists()  # nothing ran
    link = tmp_path / "tty"
    emulate = subprocess.run([sys.executable, "-m", "ugv", "emulate", SIDE_WALLS, "--firmware",
                              str(elf), "--link", str(link), *flags],
                             capture_output=True, text=True, timeout=60, check=False)
    assert emulate.returncode == 1 and want in emulate.stderr and not emulate.stdout
    assert "Traceback" not in emulate.stderr and not link.exists()
