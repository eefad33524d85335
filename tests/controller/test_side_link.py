"""The side ranger pair on the host: the link speaks the side message set and pairs each R
with its S, the config checks the new keys, a message-set mismatch says which end has the
side rangers, the policy sees the side readings and the field log records them."""

import dataclasses
import math

import pytest

from pi_controller.config import Config, ConfigError, LinkConfig, RangersConfig, load_config
from pi_controller.control.core import ControlCore
from pi_controller.control.policy import Decision, Mode, Ranges
from pi_controller.estimation.estimator import Pose
from pi_controller.guarded.geometry import geometry_from_config
from pi_controller.link.session import (
    HandshakeError,
    LinkSession,
    Received,
    Transmit,
    message_set,
)
from protocol import (
    BASE,
    PROTOCOL_VERSION,
    WITH_SIDE_RANGERS,
    Hello,
    HostHello,
    SensorFrame,
    SideRanges,
    codec_for,
    decode,
)

SIDE = codec_for(WITH_SIDE_RANGERS)
LINK = dataclasses.replace(LinkConfig(), port="/dev/test")
SIDE_CONFIG = Config(rangers=RangersConfig(side=True))


def hello(msgset: int) -> bytes:
    return SIDE.encode(Hello(0, "ugv-fw", "1.0.0", PROTOCOL_VERSION, msgset, 4))


def frame(seq: int, t_ms: int) -> SensorFrame:
    return SensorFrame(seq, t_ms, 900, None, 1200, 0, 0, 0, 0)


def side(seq: int, t_ms: int, left: int | None = 480, right: int | None = None) -> SideRanges:
    return SideRanges(seq, t_ms, left, right)


def side_session() -> LinkSession:
    session = LinkSession(LINK, messages=message_set(SIDE_CONFIG.rangers))
    session.open(0.0)
    session.receive(hello(WITH_SIDE_RANGERS.hash), 0.0)
    assert session.connected
    return session


def received(items: list) -> list[Received]:
    return [item for item in items if isinstance(item, Received)]


def test_the_message_set_follows_rangers_side() -> None:
    assert message_set(RangersConfig()) is BASE
    assert message_set(RangersConfig(side=True)) is WITH_SIDE_RANGERS


def test_an_r_and_its_s_arrive_as_one_frame_with_side_readings() -> None:
    session = side_session()
    items = session.receive(SIDE.encode(side(1, 20)) + SIDE.encode(frame(2, 20)), 0.1)
    assert [(r.message, r.side) for r in received(items)] == [(frame(2, 20), side(1, 20))]
    assert session.pairing.counters() == {"unpaired_frames": 0, "stray": 0}
    assert session.reader.bad_lines == 0


def test_an_s_without_its_r_has_no_side_readings_and_is_counted() -> None:
    session = side_session()
    items = session.receive(SIDE.encode(frame(2, 20)), 0.1)
    assert [(r.message, r.side) for r in received(items)] == [(frame(2, 20), None)]
    assert session.pairing.counters() == {"unpaired_frames": 1, "stray": 0}


def test_a_stray_r_is_counted_and_dropped() -> None:
    session = side_session()
    data = (SIDE.encode(side(1, 20)) + SIDE.encode(side(2, 40)) + SIDE.encode(frame(3, 40))
            + SIDE.encode(side(4, 60)) + SIDE.encode(frame(5, 80)))
    items = session.receive(data, 0.1)
    assert [(r.message.t_ms, r.side) for r in received(items)] == [(40, side(2, 40)), (80, None)]
    assert session.pairing.counters() == {"unpaired_frames": 1, "stray": 2}


def test_an_r_held_over_a_reopen_is_stray() -> None:
    session = side_session()
    session.receive(SIDE.encode(side(1, 20)), 0.1)
    session.open(1.0)
    assert session.pairing.counters() == {"unpaired_frames": 0, "stray": 1}


def test_the_side_host_hello_carries_85d8() -> None:
    session = LinkSession(LINK, messages=WITH_SIDE_RANGERS)
    session.open(0.0)
    lines = [item.line for item in session.tick(LINK.hello_retry_s) if isinstance(item, Transmit)]
    assert [decode(line[:-1]) for line in lines] == [
        HostHello(0, "ugv-pi", "0", PROTOCOL_VERSION, 0x85D8)]


def test_a_base_session_counts_r_as_a_bad_line() -> None:
    session = LinkSession(LINK)
    session.open(0.0)
    session.receive(hello(BASE.hash), 0.0)
    items = session.receive(SIDE.encode(side(1, 20)) + SIDE.encode(frame(2, 20)), 0.1)
    assert [(r.message, r.side) for r in received(items)] == [(frame(2, 20), None)]
    assert session.reader.bad_lines == 1 and session.pairing is None


def test_a_side_firmware_meeting_a_base_controller_is_named() -> None:
    session = LinkSession(LINK)
    session.open(0.0)
    with pytest.raises(HandshakeError) as caught:
        session.receive(hello(0x85D8), 0.1)
    text = str(caught.value)
    assert "has the side rangers (message set 85D8)" in text and "has none (EA40)" in text
    assert "rangers.side = true" in text


def test_a_base_firmware_meeting_a_side_controller_is_named() -> None:
    session = LinkSession(LINK, messages=WITH_SIDE_RANGERS)
    session.open(0.0)
    with pytest.raises(HandshakeError) as caught:
        session.receive(hello(0xEA40), 0.1)
    text = str(caught.value)
    assert "has no side rangers (message set EA40)" in text
    assert "has them (rangers.side = true, 85D8)" in text


@pytest.mark.parametrize("text,key,problem", [
    ("side = 1", "rangers.side", "expected true or false"),
    ("side_left_y_m = 1.5", "rangers.side_left_y_m", "out of range"),
    ("side_right_yaw_deg = 'out'", "rangers.side_right_yaw_deg", "expected a number"),
    ("side_rihgt_x_m = 0.0", "rangers.side_rihgt_x_m", "did you mean rangers.side_right_x_m"),
])
def test_bad_side_keys_name_the_key_and_the_file(tmp_path, text, key, problem) -> None:
    path = tmp_path / "ugv.toml"
    path.write_text(f"[rangers]\n{text}\n")
    with pytest.raises(ConfigError) as caught:
        load_config(path)
    assert caught.value.key == key and str(path) in str(caught.value)
    assert problem in str(caught.value)


def test_default_side_mounts_are_the_ch3_flanks() -> None:
    rg = RangersConfig()
    assert not rg.side
    assert (rg.side_left_x_m, rg.side_left_y_m, rg.side_left_yaw_deg) == (0.0, 0.225, 90.0)
    assert (rg.side_right_x_m, rg.side_right_y_m, rg.side_right_yaw_deg) == (0.0, -0.225, -90.0)
    assert rg.side_left_y_m == Config().vehicle.footprint_width_m / 2


def test_the_guarded_geometry_gains_the_side_mounts_only_with_side_on() -> None:
    assert [m.name for m in geometry_from_config(Config()).rangers] == ["left", "front", "right"]
    geometry = geometry_from_config(SIDE_CONFIG)
    assert [m.name for m in geometry.rangers] == [
        "left", "front", "right", "side_left", "side_right"]
    left, right = geometry.rangers[3:]
    assert (left.x_m, left.y_m, left.yaw_rad) == (0.0, 0.225, math.pi / 2)
    assert (right.x_m, right.y_m, right.yaw_rad) == (0.0, -0.225, -math.pi / 2)
    assert geometry.sweep_period_s == pytest.approx(0.150)


class Recorder:
    """Stands still and keeps the ranges it was given."""

    def __init__(self) -> None:
        self.seen: list[Ranges] = []

    def step(self, t_s: float, pose: Pose, ranges: Ranges) -> Decision:
        self.seen.append(ranges)
        return Decision(0.0, 0.0, Mode.TARGET)


def test_the_policy_sees_the_side_readings_and_the_log_records_them() -> None:
    policy = Recorder()
    core = ControlCore(SIDE_CONFIG, policy, Pose(0.0, 0.0, 0.0))
    before = core.on_frame(frame(1, 0))           # no R yet: nothing measured
    paired = core.on_frame(frame(2, 20), side(1, 20, 480, None))
    unpaired = core.on_frame(frame(3, 40))        # its R was lost: the last readings held
    core.relink(reset=True, coast_s=None)         # the firmware rebooted: nothing held
    rebooted = core.on_frame(frame(4, 60))
    assert policy.seen == [Ranges(0.9, None, 1.2), Ranges(0.9, None, 1.2, 0.48, None),
                           Ranges(0.9, None, 1.2, 0.48, None), Ranges(0.9, None, 1.2)]
    assert policy.seen[1].or_max() == (0.9, 4.0, 1.2)

    def side_of(cycle) -> tuple:
        return cycle.record()["frame"]["side_left_mm"], cycle.record()["frame"]["side_right_mm"]

    assert side_of(before) == (None, None)
    assert side_of(paired) == side_of(unpaired) == (480, None)
    assert side_of(rebooted) == (None, None)


def test_without_the_side_set_the_record_is_unchanged() -> None:
    core = ControlCore(Config(), Recorder(), Pose(0.0, 0.0, 0.0))
    record = core.on_frame(frame(2, 20)).record()
    assert set(record["frame"]) == {f.name for f in dataclasses.fields(SensorFrame)}
