"""HIL over the pty: `ugv sim --side-rangers --profile field` down a straight corridor whose
walls run parallel to the heading. With the side pair the guarded map holds both walls beside
the body all the way; without it the three forward rangers hear them only now and then, and
the wire keeps the three-ranger frames (no R, message set EA40)."""

from pathlib import Path

import pytest
from test_navigation import sim

from hil_emulator.scenario import load_scenario, with_side_rangers
from pi_controller.logs.fieldlog import read_log
from pi_controller.logs.replay import replay_log
from protocol import BASE, WITH_SIDE_RANGERS, Hello, SensorFrame, SideRanges, codec_for
from ugv.inprocess import run_inprocess

CORRIDOR = str(Path(__file__).with_name("scenarios") / "straight_corridor.toml")
LEFT_WALL_Y, RIGHT_WALL_Y = 0.75, 0.0
WALL_BAND_M = 0.08   # a map cell this close to a wall's line is that wall (cells are 5 cm)
BESIDE_M = 0.3       # ... and beside the body when within this of the pose along the corridor


def log_path(summary: dict) -> Path:
    return next((summary["out"] / "log").glob("ugv-*.jsonl"))


def run(tmp_path: Path, *flags: str) -> tuple[dict, list[dict], list]:
    summary = sim(tmp_path, CORRIDOR, "--profile", "field", *flags)
    log = read_log(log_path(summary))
    decode = codec_for(WITH_SIDE_RANGERS).decode
    rx = [decode(r.line) for r in log.raws if r.direction == "rx"]
    return summary, log.cycles, rx


def share_with_wall_beside(cycles: list[dict], wall_y: float) -> float:
    """The share of the cycles in the corridor's middle (2 m ≤ x ≤ 4 m) whose logged map holds
    a cell of the wall at ``wall_y`` beside the body."""
    middle = [c for c in cycles if 2.0 <= c["pose"]["x"] <= 4.0]
    assert len(middle) > 50
    beside = [c for c in middle if any(abs(y - wall_y) <= WALL_BAND_M
                                       and abs(x - c["pose"]["x"]) <= BESIDE_M
                                       for x, y in c["guard"]["map"])]
    return len(beside) / len(middle)


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict:
    return {name: run(tmp_path_factory.mktemp(name), *flags)
            for name, flags in (("side", ("--side-rangers",)), ("three", ()))}


def test_with_the_side_pair_the_map_holds_both_walls_beside_the_body(runs) -> None:
    summary, cycles, _ = runs["side"]
    assert summary["reached"] and not summary["collided"], summary
    assert summary["bad_lines"] == 0
    assert share_with_wall_beside(cycles, LEFT_WALL_Y) >= 0.9
    assert share_with_wall_beside(cycles, RIGHT_WALL_Y) >= 0.9
    middle = [c["frame"] for c in cycles if 2.0 <= c["pose"]["x"] <= 4.0]
    # 0.15 m from each wall on the centre line, read ~1 % short (sound at 20 °C vs 340 m/s)
    assert all(110 <= f["side_left_mm"] <= 190 and 110 <= f["side_right_mm"] <= 190
               for f in middle)


def test_with_the_side_pair_every_frame_comes_after_its_r(runs) -> None:
    _, _, rx = runs["side"]
    hellos = [m for m in rx if isinstance(m, Hello)]
    assert hellos and all(h.msgset == WITH_SIDE_RANGERS.hash for h in hellos)
    body = [m for m in rx if isinstance(m, SideRanges | SensorFrame)]
    assert len(body) > 400
    for side, frame in zip(body[0::2], body[1::2], strict=True):
        assert isinstance(side, SideRanges) and isinstance(frame, SensorFrame)
        assert side.t_ms == frame.t_ms


def test_without_the_flag_the_wire_and_the_map_are_the_three_rangers(runs) -> None:
    summary, cycles, rx = runs["three"]
    assert not summary["collided"], summary
    assert not any(isinstance(m, SideRanges) for m in rx)
    assert {m.msgset for m in rx if isinstance(m, Hello)} == {BASE.hash}
    assert all("side_left_mm" not in c["frame"] for c in cycles)
    # the forward three hear a wall along the heading only now and then: the map keeps what
    # they heard near the body for a while, but not the 90 % of the cycles the pair gives
    assert share_with_wall_beside(cycles, LEFT_WALL_Y) < 0.9
    assert share_with_wall_beside(cycles, RIGHT_WALL_Y) < 0.9
    assert min(share_with_wall_beside(cycles, y) for y in (LEFT_WALL_Y, RIGHT_WALL_Y)) < 0.6


def test_the_side_run_replays_byte_for_byte(runs) -> None:
    summary, cycles, _ = runs["side"]
    result = replay_log(log_path(summary))
    assert result.ok, result.divergence and result.divergence.describe()
    assert result.compared == len(cycles)


def test_in_process_the_side_pair_maps_the_walls_too() -> None:
    scenario = with_side_rangers(load_scenario(CORRIDOR, profile="field"))
    run = run_inprocess(scenario)
    assert run.summary["reached"] and not run.summary["collided"], run.summary
    assert run.summary["bad_lines"] == 0
    assert share_with_wall_beside(run.log.cycles, LEFT_WALL_Y) >= 0.9
    assert share_with_wall_beside(run.log.cycles, RIGHT_WALL_Y) >= 0.9
    counters = [e for e in run.log.events if e["name"] == "link_counters"][-1]
    assert counters["side"] == {"unpaired_frames": 0, "stray": 0}
