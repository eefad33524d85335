"""The controller's config for a simulated run: the scenario's vehicle, its limits, a port.

`ugv sim` writes it as the TOML file `ugv run` reads; the in-process run loads the same text
into a :class:`~pi_controller.config.Config`.
"""

import json
import math
from pathlib import Path

from hil_emulator.scenario import Scenario
from hil_emulator.sensors import RANGERS, SIDE_RANGERS
from pi_controller.control.policies import navigator_setting
from pi_controller.tracking.references import TRAJECTORIES

HELLO_RETRY_S = 1.5
"""The simulated controller's ``link.hello_retry_s`` (s): past the emulated bootloader's 1.0 s
(hil_emulator/firmware.py), so its first ask never races the boot hello and a lock-step run
over the pty starts the same way every time (the default, 1.0 s, would tie with it)."""

GOAL_MARGIN = 0.5
"""The controller stops within this share of the scenario's goal tolerance: the scenario's
tolerance is what the ground truth accepts, and the estimate is off by a few centimetres."""


def vehicle_sections(scenario: Scenario) -> dict[str, dict]:
    """The controller config's ``[vehicle]`` and ``[rangers]`` tables for ``scenario``'s
    vehicle: the same calibration and mounts on both sides of the wire, the side ranger
    pair's included (and ``rangers.side`` as the scenario fits it)."""
    st, veh, motor = scenario.sabertooth, scenario.vehicle, scenario.motor
    rangers = scenario.sensors.ranger
    top_speed = motor.no_load_rpm * 2 * math.pi / 60 * st.battery_v / motor.nominal_voltage_v
    mounts = {f"{name}_{key}": getattr(getattr(rangers.mounts, name), key)
              for name in RANGERS + SIDE_RANGERS for key in ("x_m", "y_m", "yaw_deg")}
    return {
        "vehicle": {"wheel_radius_m": veh.wheel_radius_m, "half_track_m": veh.half_track_m,
                    "counts_per_rev": scenario.sensors.encoder.counts_per_rev,
                    "max_wheel_speed_radps": round(top_speed, 4),
                    "footprint_length_m": veh.footprint_length_m,
                    "footprint_width_m": veh.footprint_width_m,
                    "footprint_offset_m": veh.footprint_offset_m},
        "rangers": {"side": rangers.side, **mounts, "cone_deg": rangers.cone_deg,
                    "max_range_m": rangers.max_range_mm / 1000.0,
                    "ping_interval_s": rangers.ping_interval_ms / 1000.0},
    }


def tracker_section(scenario: Scenario, trajectory: str, controller: str) -> dict:
    """The controller config's ``[tracker]`` for ``trajectory`` (a file by absolute path, as
    the controller runs in another directory) with the scenario's motor supply."""
    name = str(Path(trajectory).resolve()) if trajectory not in TRAJECTORIES else trajectory
    return {"trajectory": name, "controller": controller,
            "supply_v": scenario.sabertooth.battery_v}


def controller_config(scenario: Scenario, port: str, navigator: str, rulebase: str,
                      log_dir: Path, tracker: dict | None = None) -> str:
    """The controller's TOML config for ``scenario`` (the same calibration numbers as the
    emulated vehicle): its vehicle, its limits, on ``port``, logging into ``log_dir``, driven
    by ``navigator`` (a name :func:`~pi_controller.control.policies.navigator_setting`
    reads, e.g. ``switch+governor``); with a
    ``tracker`` section (:func:`tracker_section`) the tracker drives."""
    st = scenario.sabertooth
    kind, governed = navigator_setting(navigator)
    sections = {
        "link": {"port": port, "hello_retry_s": HELLO_RETRY_S},
        **vehicle_sections(scenario),
        "sabertooth": {"mode": st.mode, "motor1_side": st.motor1_side,
                       "invert_motor1": st.invert_motor1, "invert_motor2": st.invert_motor2,
                       "deadband_us": st.deadband_us},
        "navigator": {"kind": kind, **({"governor": True} if governed else {}),
                      "rulebase": rulebase,
                      "goal_tolerance_m": GOAL_MARGIN * scenario.goal_tolerance_m,
                      "time_limit_s": scenario.time_limit_s},
        "log": {"dir": str(log_dir)},
    }
    if tracker is not None:
        sections["navigator"]["kind"] = "track"
        sections["tracker"] = tracker
    return "".join(f"[{name}]\n" + "".join(f"{k} = {json.dumps(v)}\n" for k, v in keys.items())
                   + "\n" for name, keys in sections.items())
