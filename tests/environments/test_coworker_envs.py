"""The co-worker tasks (Exp. 5.1, 5.2, 6): their scripted operators complete them under FIC,
the FIC's grip, funnel and response to a loss of contact do what the paper claims, and
impossible set-ups are refused. (check_env and determinism run for every registered id in
test_envs.py and test_haptic.py.)"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import telecoop_envs  # noqa: F401  (registers the environments)
from scripted_operators import CarryOperator, GuidedDrillOperator, PlacingCarryOperator, SlowDescentGuidedDrillOperator
from telecoop_envs.physics.coworkers import HandDrillParams, LoaderParams, PushParams
from telecoop_envs.tasks.box_loading import BoxLoadingEnv
from telecoop_envs.tasks.guided_drill import FUNNEL_ANGLE


def _run(env_id: str, operator_type: type, seed: int = 0, **kwargs: Any) -> tuple[gym.Env, dict, list[float]]:
    """One episode; the env (not closed), the last info, and the arms' peak TCP speed per step."""
    env = gym.make(env_id, **kwargs)
    operator = operator_type(env)
    obs, info = env.reset(seed=seed)
    task: Any = env.unwrapped
    speeds: list[float] = []
    while True:
        obs, _, terminated, truncated, info = env.step(operator.act(obs))
        speeds.append(max(float(np.linalg.norm(task.data.cvel[a.tool_body, 3:6])) for a in task.arms))
        if terminated or truncated:
            return env, info, speeds


@pytest.mark.slow
def test_box_loading_carries_2_kg_without_a_drop_and_tracks_within_x_b() -> None:
    env, info, _ = _run("TeleCoop/BoxLoading-v0", CarryOperator)
    task: Any = env.unwrapped
    x_b = task.controller.params.gains.axes[2].x_b
    assert info["failure"] is None and not info["dropped"]
    assert info["loaded_mass"] == pytest.approx(2.0)
    assert info["is_success"], info
    loaded = info["tracking_error_loaded"]
    assert loaded["steps"] > 0 and all(loaded[arm]["mean"] < x_b for arm in ("left", "right", "worse"))
    env.close()


@pytest.mark.slow
def test_human_held_drill_is_drilled_and_returned_after_a_slip() -> None:
    """The co-worker drills the hole, slips once; the brick comes back within 1 cm."""
    env, info, _ = _run("TeleCoop/HumanHeldDrill-v0", CarryOperator)
    coworker = info["coworker"]
    assert info["is_success"] and info["hole_depth"] >= 0.010
    assert coworker["slip_time"] > 0.0 and 5.0 <= coworker["peak_thrust"] <= 15.0
    env.close()


@pytest.mark.slow
@pytest.mark.parametrize("delay", [0.0, 1.0])
def test_the_placing_operator_returns_the_brick_the_carrying_operator_leaves_off_its_start(delay: float) -> None:
    """Seed 3000: the paper's open-loop return leaves the brick more than the 1 cm
    tolerance from its start (the saturated squeeze lets it walk along the squeeze axis);
    the return closed on the observed brick puts it back within 7 mm, waiting out a 1 s
    delay's round trips."""
    _, carried, _ = _run("TeleCoop/HumanHeldDrill-v0", CarryOperator, seed=3000, delay=delay)
    _, placed, _ = _run("TeleCoop/HumanHeldDrill-v0", PlacingCarryOperator, seed=3000, delay=delay)
    assert not carried["is_success"] and carried["return_error"] > 0.010
    assert placed["is_success"] and placed["return_error"] < 0.007 and not placed["dropped"]


@pytest.mark.slow
def test_a_sudden_loss_of_contact_makes_no_runaway_peak_speed_below_0_5_m_s() -> None:
    """At the slip the thrust (5-15 N) vanishes at once: the brick and the arms' tools stay
    below 0.5 m/s (a runaway would be metres per second) and the brick rises < 1 cm."""
    env, info, speeds = _run("TeleCoop/HumanHeldDrill-v0", CarryOperator, seed=1, coworker=HandDrillParams(peak_thrust=(15.0, 15.0)))
    coworker = info["coworker"]
    assert coworker["slip_time"] > 0.0
    assert coworker["slip_peak_speed"] < 0.5 and coworker["slip_rise"] < 0.01
    assert max(speeds) < 0.5
    env.close()


@pytest.mark.slow
@pytest.mark.parametrize("delay", [0.0, 0.25])
def test_the_slow_descent_holds_the_mark_where_the_aimed_fast_descent_misses(delay: float) -> None:
    """Seed 3009 under FIC: the 2 cm/s descent with its 2/s aim leaves the hole more than
    the 2 mm tolerance off the mark (at 0 s the fast ramp's lateral lag, behind 0.25 s the
    aim's integral swinging round the round trip); the 5 mm/s descent without an aim puts
    it within 1.5 mm at both delays."""
    _, aimed, _ = _run("TeleCoop/GuidedDrill-v0", GuidedDrillOperator, seed=3009, delay=delay)
    _, slow, _ = _run("TeleCoop/GuidedDrill-v0", SlowDescentGuidedDrillOperator, seed=3009, delay=delay)

    def hole_error(info: dict) -> float:
        return float(np.hypot(info["hole_error_x_mm"], info["hole_error_y_mm"]))

    assert slow["is_success"] and hole_error(slow) < 1.5, hole_error(slow)
    assert hole_error(aimed) > 2.0 and not aimed["is_success"], hole_error(aimed)


@pytest.mark.slow
@pytest.mark.parametrize(("controller", "within"), [("fic", True), ("ic", False)])
def test_the_fic_funnel_keeps_the_tilt_within_5_deg_where_the_ic_tilts_further(controller: str, within: bool) -> None:
    """A wrist torque of 1.5 N m: the IC (5 N m/rad) tilts past 5 deg, the FIC's saturation
    on the tilt axes keeps it inside while the person drills. (Whether the FIC's hole is
    finished within the time limit and the 2 mm tolerance at this torque varies with the
    seed: ``benchmarks.guided_drill`` reports it.)"""
    env, info, _ = _run("TeleCoop/GuidedDrill-v0", GuidedDrillOperator, controller=controller, coworker=PushParams(bias_torque=(1.5, 1.5)))
    assert info["hole_depth"] > 0.004  # m: the person drilled most of the 5 mm
    assert (info["max_inclination"] < FUNNEL_ANGLE) == within, np.degrees(info["max_inclination"])
    env.close()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"load": LoaderParams(total_mass=3.0)}, "more than the pads' friction"),
        ({"load": "heavy"}, "LoaderParams"),
    ],
)
def test_impossible_loads_raise(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        BoxLoadingEnv(**kwargs)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: LoaderParams(total_mass=-1.0), "total_mass"),
        (lambda: LoaderParams(n_items=0), "n_items"),
        (lambda: HandDrillParams(peak_thrust=(15.0, 5.0)), "peak_thrust"),
        (lambda: HandDrillParams(slip_fraction=(0.5, 1.2)), "slip_fraction"),
        (lambda: PushParams(bias_torque=(-1.0, 1.0)), "bias_torque"),
        (lambda: gym.make("TeleCoop/HumanHeldDrill-v0", target_depth=0.2), "goes through"),
        (lambda: gym.make("TeleCoop/GuidedDrill-v0", slope=1.0), "slope"),
        (lambda: gym.make("TeleCoop/GuidedDrill-v0", coworker="strong"), "PushParams"),
    ],
)
def test_bad_coworker_options_raise(make, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make()
