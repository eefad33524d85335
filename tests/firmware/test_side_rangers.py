"""The side ranger build (UGV_SIDE_RANGERS=1) of both boards under simavr: the hello says 85D8,
an R goes out immediately before every S with its t_ms and the seq just before the frame's, the
five rangers are pinged left, front, right, side_left, side_right one every 30 ms (150 ms a
sweep), and the side pair's readings are the echoes the harness generates; "no echo", an echo
held high and an unplugged (floating) side ranger read "-".

The harness (arduino_firmware/tools/simavr/smoke.c --side-rangers) makes the echoes below and
checks the lines itself; these tests assert its checks and decode the firmware's bytes again
with the Python codec of the side ranger set.
"""

import itertools
from pathlib import Path

import pytest
from fw_tools import BOARDS, SmokeRun, run_smoke, smoke_runner

from protocol import (
    WITH_SIDE_RANGERS,
    Event,
    Hello,
    SensorFrame,
    SideRanges,
    Status,
    StreamDecoder,
    codec_for,
)
from protocol.messages import Sender

# Echo widths of the harness's five modules at 340 m/s (parts.c), mm; in the basic scenario
# right and side_right fall silent at 800 ms (their next pings come by 890 and 950 ms).
ECHO_MM = {"left": 850, "front": 1200, "right": 2000, "side_left": 480, "side_right": 3000}
SILENT_MS = 800
SIDE_SWEEP_MS = 150
BASIC_MS = 1300
SIDE_CHECKS = {
    "hello_msgset", "r_before_every_s", "ranger_order_lfr_side", "ranger_sweep_150ms",
    "ranger_pings_29ms_apart", "ranger_side_left_distance", "ranger_side_right_distance",
    "ranger_side_right_silent_no_echo", "ranger_side_right_no_echo", "ranger_left_distance",
    "ranger_front_distance", "ranger_right_distance", "ranger_right_silent_no_echo",
    "all_lines_valid", "seq_consecutive", "frames_50hz", "frame_period_20ms", "no_loop_overrun",
    "failsafe_after_250ms", "encoder_left_forward", "encoder_right_back", "compass_heading",
}
CODEC = codec_for(WITH_SIDE_RANGERS)


@pytest.fixture(scope="module")
def side_scenario(smoke_harness: Path, side_elves: dict[str, Path],
                  tmp_path_factory: pytest.TempPathFactory):
    """Run (and remember) one scenario of the harness on one board's side ranger build."""
    return smoke_runner(smoke_harness, side_elves, tmp_path_factory, "--side-rangers")


def side_messages(run: SmokeRun) -> list[object]:
    """The firmware's lines decoded in the side ranger set; none may be bad, and each is the
    one canonical spelling of its message (it encodes back to the very bytes)."""
    decoder = StreamDecoder(accept=WITH_SIDE_RANGERS.types_sent_by(Sender.FIRMWARE),
                            messages=WITH_SIDE_RANGERS)
    received = decoder.feed(run.uart)
    assert decoder.bad_lines == 0
    for r in received:
        assert CODEC.encode(r.message) == r.line + b"\n"
    return [r.message for r in received]


def frame_pairs(messages: list[object]) -> list[tuple[SideRanges, SensorFrame]]:
    """Every S with the line just before it, which must be its R."""
    pairs = []
    for before, m in itertools.pairwise(messages):
        if isinstance(m, SensorFrame):
            assert isinstance(before, SideRanges), (before, m)
            pairs.append((before, m))
    return pairs


@pytest.mark.parametrize("board", BOARDS)
def test_side_build_basic_checks_pass(side_scenario, board: str) -> None:
    run = side_scenario(board, "basic")
    assert set(run.checks) >= SIDE_CHECKS, sorted(SIDE_CHECKS - set(run.checks))
    run.assert_all_pass(len(SIDE_CHECKS))


@pytest.mark.parametrize("board", BOARDS)
def test_hello_says_the_side_ranger_set(side_scenario, board: str) -> None:
    got = side_messages(side_scenario(board, "basic"))
    hello = got[0]
    assert isinstance(hello, Hello)
    assert hello.msgset == WITH_SIDE_RANGERS.hash == 0x85D8
    assert side_scenario(board, "basic").uart.startswith(
        CODEC.encode(Hello(0, "ugv-fw", "1.0.0", 1, 0x85D8, 0)))


@pytest.mark.parametrize("board", BOARDS)
def test_an_r_immediately_before_every_s(side_scenario, board: str) -> None:
    got = side_messages(side_scenario(board, "basic"))
    pairs = frame_pairs(got)
    assert 64 <= len(pairs) <= 66  # 1.3 s at 50 Hz
    assert sum(isinstance(m, SideRanges) for m in got) == len(pairs)
    for r, s in pairs:
        assert r.t_ms == s.t_ms
        assert r.seq == (s.seq - 1) % 65536
    assert [m.seq for m in got] == list(range(len(got)))


@pytest.mark.parametrize("board", BOARDS)
def test_side_ranges_are_the_echoes_generated(side_scenario, board: str) -> None:
    """Once a sweep is done every R carries side_left's 480 mm and, until it falls silent,
    side_right's 3000 mm (1 cm, as the forward three), then "-"; the S keeps the forward three."""
    pairs = frame_pairs(side_messages(side_scenario(board, "basic")))
    swept = [(r, s) for r, s in pairs if SIDE_SWEEP_MS < s.t_ms < SILENT_MS]
    assert len(swept) >= 30
    for r, s in swept:
        got = {"left": s.left_mm, "front": s.front_mm, "right": s.right_mm,
               "side_left": r.side_left_mm, "side_right": r.side_right_mm}
        for name, want in ECHO_MM.items():
            assert got[name] is not None and abs(got[name] - want) <= 10, (r, s, name)
    silent = [(r, s) for r, s in pairs if s.t_ms >= SILENT_MS + SIDE_SWEEP_MS + 6]
    assert len(silent) >= 10
    for r, s in silent:
        assert r.side_right_mm is None and s.right_mm is None, (r, s)
        assert r.side_left_mm is not None and abs(r.side_left_mm - ECHO_MM["side_left"]) <= 10
    assert not any(s.flags & Status.RANGER_FAULT for _, s in pairs)


@pytest.mark.parametrize("board", BOARDS)
def test_five_pings_in_turn(side_scenario, board: str) -> None:
    """Each of the five pinged once a sweep (left first): counts within one of each other,
    one ping every 30 ms in all; the harness checked the order and the >= 29 ms spacing."""
    run = side_scenario(board, "basic")
    checks = run.checks
    assert {checks[n] for n in ("ranger_order_lfr_side", "ranger_pings_29ms_apart",
                                "ranger_sweep_150ms")} == {"PASS"}
    triggers = [int(n) for n in run.values["triggers"].split(",")]
    assert len(triggers) == 5
    assert max(triggers) - min(triggers) <= 1 and triggers == sorted(triggers, reverse=True)
    assert BASIC_MS // 30 - 3 <= sum(triggers) <= BASIC_MS // 30 + 1


@pytest.mark.parametrize("board", BOARDS)
def test_side_pair_held_high_and_pulled_down_read_no_echo(side_scenario, board: str) -> None:
    run = side_scenario(board, "noecho")
    run.assert_all_pass(14)
    pairs = frame_pairs(side_messages(run))[3:]
    assert pairs and all(r.side_left_mm is None and r.side_right_mm is None for r, _ in pairs)
    assert all(abs(s.left_mm - ECHO_MM["left"]) <= 10 for _, s in pairs if s.left_mm is not None)
    assert not any(s.flags & Status.RANGER_FAULT for _, s in pairs)


@pytest.mark.parametrize("board", BOARDS)
def test_unplugged_side_ranger_reads_no_echo_and_a_fault(side_scenario, board: str) -> None:
    """side_right floating (on the Uno its echo is the one on port B's pin-change group)."""
    run = side_scenario(board, "unplugged")
    run.assert_all_pass(12)
    pairs = frame_pairs(side_messages(run))
    assert all(r.side_right_mm is None for r, _ in pairs)
    assert all(s.flags & Status.RANGER_FAULT for _, s in pairs if s.t_ms >= 4 * 30 + 10)
    assert not any(s.flags & Status.LOOP_OVERRUN for _, s in pairs)  # no interrupt storm
    swept = [(r, s) for r, s in pairs if s.t_ms >= SIDE_SWEEP_MS]
    assert swept and all(abs(r.side_left_mm - ECHO_MM["side_left"]) <= 10 for r, _ in swept)
    assert all(abs(s.right_mm - ECHO_MM["right"]) <= 10 for _, s in swept)


@pytest.mark.parametrize("board", BOARDS)
@pytest.mark.parametrize("ranger", [3, 4])
def test_side_ranger_error_from_2cm_to_4m(side_scenario, board: str, ranger: int) -> None:
    """side_left (3) and side_right (4) at 15 distances, 2 cm to 3.99 m: every reading within
    2 mm, as the left ranger of the three-ranger build."""
    run = side_scenario(board, "ranges", "--ranger", str(ranger))
    run.assert_all_pass(1)
    assert run.values["ranger"] == ("side_left", "side_right")[ranger - 3]
    assert int(run.values["ranger_worst_error_mm"]) <= 2


@pytest.mark.parametrize("board", BOARDS)
def test_encoders_exact_beside_the_side_pair(side_scenario, board: str) -> None:
    """The Uno's side build has a second pin-change vector: the encoders stay exact at 26 us."""
    run = side_scenario(board, "encoders", "--enc-period-us", "26")
    run.assert_all_pass(4)
    assert run.values["encoder_exact"] == "1"


@pytest.mark.parametrize("board", BOARDS)
def test_side_build_keeps_the_loop_bounds(side_scenario, board: str) -> None:
    """The R line costs a little more work at each frame: the longest pass and period stay
    under the 5 ms bound, interrupts off at most 16 us."""
    values = side_scenario(board, "basic").values
    print(f"{board}-side: longest pass {values['pass_max_us']} us, interrupts off at most "
          f"{values['irq_off_max_cycles']} cycles")
    assert float(values["pass_max_us"]) <= float(values["period_max_us"]) < 5000
    assert int(values["irq_off_max_cycles"]) <= 256


@pytest.mark.parametrize("board", BOARDS)
def test_side_build_survives_a_watchdog_reset(side_scenario, board: str) -> None:
    run = side_scenario(board, "watchdog")
    run.assert_all_pass(7)
    got = side_messages(run)
    assert [m.msgset for m in got if isinstance(m, Hello)] == [0x85D8, 0x85D8]
    assert [m.code for m in got if isinstance(m, Event) and m.code == "WDT"] == ["WDT"]


def test_harness_tells_the_builds_apart(smoke_harness: Path, elves: dict[str, Path],
                                        side_elves: dict[str, Path], tmp_path: Path) -> None:
    """The checks above can fail: the three-ranger ELF run as a side build, and the side ELF
    run as a three-ranger one, each fail the hello and the R checks."""
    three = run_smoke(smoke_harness, elves["mega"], tmp_path / "a.log", "--board", "mega",
                      "--side-rangers")
    assert three.checks["hello_msgset"] == three.checks["r_before_every_s"] == "FAIL"
    side = run_smoke(smoke_harness, side_elves["mega"], tmp_path / "b.log", "--board", "mega")
    assert side.checks["hello_msgset"] == side.checks["no_r_line"] == "FAIL"
    assert three.returncode == side.returncode == 1
