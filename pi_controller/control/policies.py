"""The policies `ugv run` can drive with, by the name in the config's ``navigator.kind``.

Each entry builds a :class:`~pi_controller.control.policy.Policy` from the configuration and
the waypoints (metres, world frame). ``guarded`` is our navigator (pi_controller/guarded/),
the default. ``switch`` and ``blend`` are the thesis' fuzzy navigator with its hard switch and
with the smooth blend of OA-FIS and TR-FIS; ``anfis`` and ``anfis-blend`` are the same
navigator (the same switch or blend, thresholds and stopping rules) on the ANFIS networks
trained from the configured rule base (thesis ch. 7,
:func:`pi_controller.anfis.networks_for_rulebase`) in place of its fuzzy systems. With
``navigator.governor`` true the guarded navigator's map and footprint governor go beneath
these four. ``track`` is the ``[tracker]`` section's trajectory tracker (the waypoints are not
used).
"""

import dataclasses
from collections.abc import Callable

from pi_controller.anfis import networks_for_rulebase
from pi_controller.config import Config, ConfigError
from pi_controller.control.policy import Policy
from pi_controller.guarded.geometry import geometry_from_config
from pi_controller.guarded.navigator import Governed, Guard, GuardedNavigator, GuardedParams
from pi_controller.guarded.steering import SteeringParams
from pi_controller.navigation.fuzzy import RuleBaseSet, load_rulebase
from pi_controller.navigation.navigator import Navigator, NavigatorParams
from pi_controller.tracking.configured import TrackerSettingError, tracking_policy

Waypoints = list[tuple[float, float]]

ANFIS_KINDS = {"anfis": "switch", "anfis-blend": "blend"}
"""The ANFIS policies and the navigator kind (switch or blend) each combines them with."""


def navigator_params(config: Config, kind: str, rules: RuleBaseSet) -> NavigatorParams:
    """The navigator's settings from the config, combining OA and TR by ``kind``; the obstacle
    threshold is the configured one, or the rule base's own when the config leaves it (None)."""
    nav = config.navigator
    threshold = (rules.obstacle_threshold_m if nav.obstacle_threshold_m is None
                 else nav.obstacle_threshold_m)
    return NavigatorParams(
        kind=kind, obstacle_threshold_m=threshold,
        goal_tolerance_m=nav.goal_tolerance_m, time_limit_s=nav.time_limit_s,
        boxed_in_wait_s=nav.boxed_in_wait_s, obstacle_hold_s=nav.obstacle_hold_s,
        speed_fraction=nav.speed_fraction,
        max_wheel_speed_radps=config.vehicle.max_wheel_speed_radps)


def governed_if_asked(config: Config, navigator: Navigator) -> Policy:
    """``navigator`` with the guard beneath it when ``navigator.governor`` is true."""
    if config.navigator.governor:
        return Governed(navigator, Guard(geometry_from_config(config)))
    return navigator


def thesis_navigator(config: Config, waypoints: Waypoints) -> Policy:
    """The thesis' navigator (switch or blend, as ``navigator.kind`` says) with the
    configured rule base, thresholds and wheel speeds; governed if ``navigator.governor``."""
    rules = load_rulebase(config.navigator.rulebase)
    return governed_if_asked(config, Navigator(
        rules, waypoints, navigator_params(config, config.navigator.kind, rules)))


def anfis_navigator(config: Config, waypoints: Waypoints) -> Policy:
    """The thesis' navigator on the ANFIS networks of the configured rule base: ``anfis``
    switches like ``switch``, ``anfis-blend`` blends like ``blend``; the obstacle threshold is
    the rule base's, as for the fuzzy systems the networks were trained from."""
    rules = load_rulebase(config.navigator.rulebase)
    return governed_if_asked(config, Navigator(
        networks_for_rulebase(config.navigator.rulebase), waypoints,
        navigator_params(config, ANFIS_KINDS[config.navigator.kind], rules)))


def guarded_navigator(config: Config, waypoints: Waypoints) -> GuardedNavigator:
    """The guarded navigator for the configured vehicle and rangers, cruising at
    ``navigator.speed_fraction`` of the top wheel speed, with the configured goal tolerance and
    time limit."""
    nav, veh = config.navigator, config.vehicle
    cruise_mps = nav.speed_fraction * veh.max_wheel_speed_radps * veh.wheel_radius_m
    return GuardedNavigator(geometry_from_config(config), waypoints, GuardedParams(
        goal_tolerance_m=nav.goal_tolerance_m, time_limit_s=nav.time_limit_s,
        steering=SteeringParams(cruise_mps=cruise_mps)))


def configured_tracker(config: Config, waypoints: Waypoints) -> Policy:
    """The ``[tracker]`` section's tracker on its trajectory (``waypoints`` are not used)."""
    try:
        return tracking_policy(config.tracker, config.vehicle)
    except TrackerSettingError as error:
        raise ConfigError("config", f"tracker.{error.key}", error.problem) from None


POLICIES: dict[str, Callable[[Config, Waypoints], Policy]] = {
    "guarded": guarded_navigator,
    "switch": thesis_navigator,
    "blend": thesis_navigator,
    "anfis": anfis_navigator,
    "anfis-blend": anfis_navigator,
    "track": configured_tracker,
}

NAVIGATORS = tuple(name for name in POLICIES if name != "track")
"""The policies that drive to the waypoints (``track`` follows its trajectory instead)."""

GOVERNOR_SUFFIX = "+governor"
GOVERNED_NAVIGATORS = tuple(name + GOVERNOR_SUFFIX for name in ("switch", "blend", "anfis",
                                                                 "anfis-blend"))
"""The thesis' navigators with the guard beneath them, as `ugv sim` and `ugv sweep` name them
(``switch+governor`` is ``navigator.kind = "switch"`` with ``navigator.governor = true``)."""


def navigator_setting(name: str) -> tuple[str, bool]:
    """(``navigator.kind``, ``navigator.governor``) of a navigator name of `ugv sim` or
    `ugv sweep`: a policy name, or one of :data:`GOVERNED_NAVIGATORS`."""
    if name in GOVERNED_NAVIGATORS:
        return name.removesuffix(GOVERNOR_SUFFIX), True
    return name, False


def policy_from_config(config: Config, waypoints: Waypoints) -> Policy:
    """The policy ``config.navigator.kind`` names, driving to ``waypoints``."""
    try:
        factory = POLICIES[config.navigator.kind]
    except KeyError:
        raise ConfigError("config", "navigator.kind", f"{config.navigator.kind!r} is not one "
                          f"of {', '.join(POLICIES)}") from None
    return factory(config, waypoints)


def effective_config(config: Config, policy: Policy) -> Config:
    """``config`` as ``policy`` runs it: a setting the config leaves to the rule base (None)
    replaced by the value the thesis' navigator took from it — what the field log records,
    so its plot and replay see the threshold that was used."""
    inner = policy.policy if isinstance(policy, Governed) else policy
    if config.navigator.obstacle_threshold_m is not None or not isinstance(inner, Navigator):
        return config
    navigator = dataclasses.replace(config.navigator,
                                    obstacle_threshold_m=inner.params.obstacle_threshold_m)
    return dataclasses.replace(config, navigator=navigator)
