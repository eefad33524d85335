"""The emulator with the side ranger pair: where the pair sits (from the vehicle profile),
what it hears of a wall beside the body under ``field``, the firing order and period, and the
firmware model's R before every S with the same t_ms and its 85D8 hello."""

from __future__ import annotations

import pytest

from hil_emulator.faults import FaultError, FaultPlan
from hil_emulator.plant import Plant
from hil_emulator.plant_port import MM_PER_ECHO_US, NO_ECHO_PULSE_US
from hil_emulator.rig import Rig
from hil_emulator.scenario import ScenarioError, load_scenario, parse_scenario, with_side_rangers
from hil_emulator.sonar import FIRMWARE_SOUND_SPEED_M_S, sound_speed_m_s
from protocol import (
    WITH_SIDE_RANGERS,
    Hello,
    Sender,
    SensorFrame,
    SideRanges,
    StreamDecoder,
)

PING_S = 0.030


def beside_a_wall(realism: str = "field", side: bool = True, vehicle: str = "ch3") -> dict:
    """A long room whose left wall (y = 3) runs parallel to the heading 0.5 m left of the axle
    midpoint; the right wall is 2.5 m away, the end wall 7 m ahead (out of range)."""
    return {"name": "beside_a_wall", "seed": 3, "profile": realism,
            "bounds": {"min": [0.0, 0.0], "max": [8.0, 3.0]},
            "start": {"x": 1.0, "y": 2.5, "heading_deg": 0.0},
            "goal": {"waypoints": [[7.0, 2.5]]},
            "vehicle": {"profile": vehicle}, "sensors": {"ranger": {"side": side}}}


def pings(plant: Plant, count: int) -> list[tuple[int, float | None]]:
    """The next ``count`` pings of a still vehicle: (ranger index, reading m or None)."""
    out = []
    for _ in range(count):
        plant.advance(PING_S)
        for echo in plant.take_echoes():
            metres = None if echo.width_us == NO_ECHO_PULSE_US else (
                echo.width_us * MM_PER_ECHO_US / 1000.0)
            out.append((echo.ranger, metres))
    return out


def test_side_mounts_default_to_the_vehicle_profiles_flanks() -> None:
    ch3 = parse_scenario(beside_a_wall(), "t.toml").sensors.ranger.mounts
    assert (ch3.side_left.x_m, ch3.side_left.y_m, ch3.side_left.yaw_deg) == (0.0, 0.225, 90.0)
    assert (ch3.side_right.x_m, ch3.side_right.y_m, ch3.side_right.yaw_deg) == (
        0.0, -0.225, -90.0)
    lab = parse_scenario(beside_a_wall(vehicle="lab"), "t.toml")
    assert (lab.sensors.ranger.mounts.side_left.y_m,
            lab.sensors.ranger.mounts.side_right.y_m) == (0.125, -0.125)


def test_side_mounts_are_configurable_and_checked() -> None:
    doc = beside_a_wall()
    doc["sensors"]["ranger"]["mounts"] = {"side_left": {"y_m": 0.2, "x_m": 0.05}}
    mounts = parse_scenario(doc, "t.toml").sensors.ranger.mounts
    assert (mounts.side_left.x_m, mounts.side_left.y_m, mounts.side_left.yaw_deg) == (
        0.05, 0.2, 90.0)
    doc["sensors"]["ranger"]["mounts"] = {"side_right": {"yaw_deg": 200.0}}
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(doc, "t.toml")
    assert caught.value.key == "sensors.ranger.mounts.side_right.yaw_deg"
    doc["sensors"]["ranger"] = {"side": "yes"}
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(doc, "t.toml")
    assert caught.value.key == "sensors.ranger.side"


def test_a_wall_beside_the_body_is_heard_by_side_left_not_by_the_45_degree_ranger() -> None:
    plant = Plant(parse_scenario(beside_a_wall(), "t.toml"))
    heard = pings(plant, 5 * 20)[:100]  # the t = 0 ping of the left one, and 99 more
    by_ranger = {k: [m for i, m in heard if i == k] for k in range(5)}
    assert all(len(v) == 20 for v in by_ranger.values())
    # the firmware converts echo time at 340 m/s, the air carries it at 343.2 m/s (20 °C)
    scale = FIRMWARE_SOUND_SPEED_M_S / sound_speed_m_s(20.0)
    assert by_ranger[3] == [pytest.approx((0.5 - 0.225) * scale, abs=0.012)] * 20
    assert by_ranger[4] == [pytest.approx((2.5 - 0.225) * scale, abs=0.012)] * 20
    # the left ranger looks 45° at the same wall: a flat face off its specular limit (20°)
    # sends the sound away; only a rare late multipath echo comes back
    assert sum(m is not None for m in by_ranger[0]) <= 4
    assert all(m is None or m > 0.5 for m in by_ranger[0])
    assert by_ranger[1] == [None] * 20  # the end wall, 7 m ahead, is out of range


def test_without_the_side_pair_the_wall_beside_the_body_is_not_heard() -> None:
    plant = Plant(parse_scenario(beside_a_wall(side=False), "t.toml"))
    heard = pings(plant, 3 * 20)[:60]
    assert {i for i, _ in heard} == {0, 1, 2}
    assert sum(m is not None for i, m in heard if i in (0, 1)) <= 4


def test_rangers_fire_left_front_right_side_left_side_right_each_every_150_ms() -> None:
    plant = Plant(parse_scenario(beside_a_wall(realism="ideal"), "t.toml"))
    assert plant.rangers.names == ("left", "front", "right", "side_left", "side_right")
    order = []
    for _ in range(10):
        plant.advance(PING_S)
        order.append([echo.ranger for echo in plant.take_echoes()])
    assert order == [[0, 1], [2], [3], [4], [0], [1], [2], [3], [4], [0]]  # 0 fired at t = 0
    assert set(plant.truth()["sensors"]["range_mm"]) == set(plant.rangers.names)


def frames_from_rig(rig: Rig, until_s: float) -> list:
    decoder = StreamDecoder(accept=WITH_SIDE_RANGERS.types_sent_by(Sender.FIRMWARE),
                            messages=WITH_SIDE_RANGERS)
    rig.host_open(0.0)
    got = []
    while rig.t_s < until_s:
        for release in rig.advance_to(min(rig.next_event_s(), until_s)) + rig.release_all():
            got += [r.message for r in decoder.feed(release.data)]
    assert decoder.bad_lines == 0
    return got


def test_the_firmware_model_sends_r_then_s_with_the_same_t_ms_and_says_85d8() -> None:
    scenario = with_side_rangers(parse_scenario(beside_a_wall("ideal", side=False), "t.toml"))
    got = frames_from_rig(Rig(scenario, boot_delay_s=0.0), 0.5)
    hello = got[0]
    assert isinstance(hello, Hello) and hello.msgset == 0x85D8
    body = got[1:]
    frames = [m for m in body if isinstance(m, SensorFrame)]
    assert len(frames) >= 20
    for side, frame in zip(body[0::2], body[1::2], strict=True):
        assert isinstance(side, SideRanges) and isinstance(frame, SensorFrame)
        assert side.t_ms == frame.t_ms and frame.seq == side.seq + 1
    readings = [(m.side_left_mm, m.side_right_mm) for m in body if isinstance(m, SideRanges)]
    assert readings[0] == (None, None)  # not fired yet at the first frame
    left, right = readings[-1]  # ideal cone, 3 mm noise: the wall 0.275 m and 2.275 m out
    assert abs(left - 275) <= 12 and abs(right - 2275) <= 12


def test_the_base_firmware_model_is_unchanged() -> None:
    got = frames_from_rig(Rig(load_scenario("lab"), boot_delay_s=0.0), 0.2)
    assert got[0].msgset == 0xEA40
    assert not any(isinstance(m, SideRanges) for m in got)


def test_a_ranger_fault_can_name_a_side_ranger_where_the_pair_is_fitted() -> None:
    scenario = parse_scenario(beside_a_wall("ideal"), "t.toml")
    rig = Rig(scenario, boot_delay_s=0.0, faults=FaultPlan.parse(["ranger-noecho=side_left@0"]))
    readings = [(m.side_left_mm, m.side_right_mm) for m in frames_from_rig(rig, 0.5)
                if isinstance(m, SideRanges)]
    assert {left for left, _ in readings} == {None}
    assert abs(readings[-1][1] - 2275) <= 12


def test_a_fault_on_a_side_ranger_that_is_not_fitted_is_refused() -> None:
    scenario = parse_scenario(beside_a_wall("ideal", side=False), "t.toml")
    with pytest.raises(FaultError, match="this vehicle has no side_left ranger"):
        Rig(scenario, faults=FaultPlan.parse(["ranger-stuck=side_left@1"]))
