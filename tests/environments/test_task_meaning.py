"""What each task and co-worker means, as behaviour on purpose-built states: success,
termination, reward terms and the co-workers' events. Each test sets the readouts a rule
reads (poses, velocities, contact forces) and checks the rule's verdict, so that a
one-line change of what a task means (either arm instead of both, one pad instead of
none) fails here."""

from __future__ import annotations

import functools
import itertools
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from controllers.fic import CONVERGENCE, DIVERGENCE, divergence_force, fic_axis_update
from controllers.params import TaskSpaceGains
from controllers.so3 import rotvec_to_matrix
from scripted_operators import CarryOperator
from telecoop_envs import TeleCoopEnv, unwrap
from telecoop_envs.physics.coworkers.box_loader import BoxLoader
from telecoop_envs.physics.coworkers.hand_drill import HandHeldDrill
from telecoop_envs.tasks.bimanual_carry import DROP_CLEARANCE, DROP_SPEED
from telecoop_envs.tasks.box_loading import BoxLoadingEnv
from telecoop_envs.tasks.human_held_drill import HumanHeldDrillEnv

CARRY_ENVS = ("TeleCoop/BoxLoading-v0", "TeleCoop/HumanHeldDrill-v0")


def _constant(value: Any, *_: Any) -> Any:
    return value


def _task(env_id: str, **kwargs: Any) -> Any:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    return unwrap(env, TeleCoopEnv)


# ----------------------------------------------------------------------- ViaPointReach
def test_reach_succeeds_only_with_both_arms_on_their_targets() -> None:
    task = _task("TeleCoop/ViaPointReach-v0")
    poses = [task.tool_pose(i) for i in range(2)]
    for i, (position, rotation) in enumerate(poses):
        task.target_position[i], task.target_rotation[i] = position, rotation
    assert task.task_info()["is_success"]
    for arm in (0, 1):
        for offset, tilt in ((np.array([0.02, 0.0, 0.0]), np.zeros(3)), (np.zeros(3), np.array([0.0, 0.08, 0.0]))):
            task.target_position[arm] = poses[arm][0] + offset
            task.target_rotation[arm] = rotvec_to_matrix(tilt) @ poses[arm][1]
            assert not task.task_info()["is_success"], (arm, offset, tilt)  # the other arm alone is not enough
            task.target_position[arm], task.target_rotation[arm] = poses[arm]


# ----------------------------------------------------------------------- carrying tasks
def _set_readouts(monkeypatch: pytest.MonkeyPatch, task: Any, *, squeeze: tuple[float, float], velocity: float, clearance: float) -> None:
    monkeypatch.setattr(task, "squeeze_forces", lambda: np.array(squeeze))
    monkeypatch.setattr(task, "object_velocity", lambda: np.array([0.0, 0.0, velocity]))
    monkeypatch.setattr(task, "object_clearance", lambda: clearance)


@pytest.mark.parametrize("env_id", CARRY_ENVS)
@pytest.mark.parametrize(
    ("squeeze", "velocity", "clearance", "lifted", "dropped"),
    [
        ((0.0, 0.0), -2.0 * DROP_SPEED, 2.0 * DROP_CLEARANCE, True, True),  # falling, lifted, no pad on it
        ((3.0, 0.0), -2.0 * DROP_SPEED, 2.0 * DROP_CLEARANCE, True, False),  # one pad still touches it
        ((0.0, 3.0), -2.0 * DROP_SPEED, 2.0 * DROP_CLEARANCE, True, False),
        ((0.0, 0.0), -0.5 * DROP_SPEED, 2.0 * DROP_CLEARANCE, True, False),  # too slow to be falling
        ((0.0, 0.0), -2.0 * DROP_SPEED, 0.5 * DROP_CLEARANCE, True, False),  # at the table already
        ((0.0, 0.0), -2.0 * DROP_SPEED, 2.0 * DROP_CLEARANCE, False, False),  # never lifted (set down, let go)
    ],
)
def test_a_drop_is_a_lifted_object_falling_with_no_pad_touching_it(
    monkeypatch: pytest.MonkeyPatch, env_id: str, squeeze: tuple[float, float], velocity: float, clearance: float, lifted: bool,
    dropped: bool,
) -> None:  # fmt: skip
    task = _task(env_id)
    _set_readouts(monkeypatch, task, squeeze=squeeze, velocity=velocity, clearance=clearance)
    task.lifted = lifted
    task.after_step()
    assert task.dropped is dropped
    if dropped:
        assert task.should_terminate() and "failure" in task.grip_info() and task.get_reward()[1]["reward_drop"] == -task.drop_cost
    else:
        assert task.get_reward()[1]["reward_drop"] == 0.0


def _place_object(monkeypatch: pytest.MonkeyPatch, task: Any, position: np.ndarray, tilt: float) -> None:
    rotation = rotvec_to_matrix(np.array([tilt, 0.0, 0.0]))
    monkeypatch.setattr(task, "object_pose", lambda: (position.copy(), rotation.copy()))


def test_box_loading_reward_terms_follow_their_definitions(monkeypatch: pytest.MonkeyPatch) -> None:
    """Position: minus the weighted distance to the co-worker's point until the loading is
    done, then to the start; tilt: minus the weighted tilt while lifted, 0 before."""
    task = _task("TeleCoop/BoxLoading-v0", position_cost_weight=2.0, tilt_cost_weight=3.0, drop_cost=50.0)
    position = np.asarray(task.present_position) + np.array([0.03, -0.04, 0.0])  # 5 cm off the co-worker's point
    _place_object(monkeypatch, task, position, tilt=0.1)
    task.lifted = False
    _, terms = task.get_reward()
    assert terms["reward_position"] == pytest.approx(-2.0 * 0.05)
    assert terms["reward_tilt"] == 0.0 and terms["reward_drop"] == 0.0
    task.lifted = True
    assert task.get_reward()[1]["reward_tilt"] == pytest.approx(-3.0 * 0.1)
    monkeypatch.setattr(BoxLoader, "done", property(lambda self: True))
    reward, terms = task.get_reward()
    assert terms["reward_position"] == pytest.approx(-2.0 * float(np.linalg.norm(position - task.start_position)))
    assert reward == pytest.approx(sum(terms.values()))


def test_human_held_drill_reward_terms_follow_their_definitions(monkeypatch: pytest.MonkeyPatch) -> None:
    """Steady: minus the weighted brick speed while the person pushes or withdraws, 0
    otherwise; position: to the co-worker's point until the hole is done."""
    task = _task("TeleCoop/HumanHeldDrill-v0", position_cost_weight=1.5, steady_cost_weight=4.0)
    position = np.asarray(task.present_position) + np.array([0.0, 0.0, 0.02])
    _place_object(monkeypatch, task, position, tilt=0.0)
    monkeypatch.setattr(task, "object_velocity", lambda: np.array([0.0, 0.03, -0.04]))
    assert task.coworker.phase == "rest"
    _, terms = task.get_reward()
    assert terms["reward_position"] == pytest.approx(-1.5 * 0.02) and terms["reward_steady"] == 0.0
    for phase, steady in (("approach", 0.0), ("push", -4.0 * 0.05), ("withdraw", -4.0 * 0.05), ("return", 0.0)):
        monkeypatch.setattr(HandHeldDrill, "phase", property(functools.partial(_constant, phase)))
        assert task.get_reward()[1]["reward_steady"] == pytest.approx(steady), phase


@pytest.mark.parametrize("env_id", CARRY_ENVS)
def test_carrying_succeeds_only_when_done_returned_released_and_not_dropped(monkeypatch: pytest.MonkeyPatch, env_id: str) -> None:
    task = _task(env_id)
    state: dict[str, Any] = {"done": True, "return_error": 0.0, "released": True}
    if env_id.endswith("BoxLoading-v0"):
        monkeypatch.setattr(BoxLoader, "done", property(lambda self: state["done"]))
    else:
        monkeypatch.setattr(task, "drilling_done", lambda: state["done"])
    monkeypatch.setattr(task, "return_error", lambda: state["return_error"])
    monkeypatch.setattr(task, "released", lambda: state["released"])
    task.dropped = False
    assert task._is_success() and task.should_terminate()
    for key, failing in (("done", False), ("return_error", 0.05), ("released", False)):
        good = state[key]
        state[key] = failing
        assert not task._is_success(), key
        state[key] = good
    task.dropped = True
    assert not task._is_success()


@pytest.mark.slow
def test_the_loaded_mass_is_what_the_model_carries() -> None:
    """Once the co-worker has loaded, ``info["loaded_mass"]`` is the load body's mass in the
    model, the box's subtree (what the arms hold) is that much heavier, and the physics
    feels it: the pads still hold the heavier box."""
    env = gym.make("TeleCoop/BoxLoading-v0")
    task = unwrap(env, BoxLoadingEnv)
    operator = CarryOperator(env)
    obs, info = env.reset(seed=0)
    box = task.object_body
    empty_subtree = float(task.model.body_subtreemass[box])
    while not info["loading_started"] or task.loader.placed < task.load.n_items:
        obs, _, terminated, truncated, info = env.step(operator.act(obs))
        assert not (terminated or truncated)
    for _ in range(5):  # the last item settles into the box
        obs, _, _, _, info = env.step(operator.act(obs))
    load = task.loader.load_body
    assert info["loaded_mass"] == pytest.approx(task.load.total_mass) == float(task.model.body_mass[load])
    assert float(task.model.body_subtreemass[box]) == pytest.approx(empty_subtree + task.load.total_mass)
    assert not info["dropped"] and float(np.min(info["squeeze_force"])) > 0.0  # the pads hold the heavier box
    env.close()


@pytest.mark.slow
def test_the_person_slips_once_per_episode() -> None:
    """The slip is one event: slipped turns on once, its time is recorded once and never
    moves, and the person's push after it (they re-approach and finish the hole) does not
    slip again."""
    env = gym.make("TeleCoop/HumanHeldDrill-v0")
    task = unwrap(env, HumanHeldDrillEnv)
    operator = CarryOperator(env)
    obs, _ = env.reset(seed=0)  # a seed whose hole is not finished before the slip
    slipped, slip_times, phases = [], [], []
    while True:
        obs, _, terminated, truncated, info = env.step(operator.act(obs))
        slipped.append(task.coworker.slipped)
        slip_times.append(info["coworker"]["slip_time"])
        phases.append(task.coworker.phase)
        if terminated or truncated:
            break
    env.close()
    assert sum(not a and b for a, b in itertools.pairwise(slipped)) == 1
    recorded = [t for t in slip_times if t > 0.0]
    assert recorded and len(set(recorded)) == 1
    first_withdraw = phases.index("withdraw")
    assert "push" in phases[first_withdraw:]  # the person drills on after the slip


# ----------------------------------------------------------------------- FIC phase rule
@pytest.mark.parametrize("rate", [0.0, 1e-4, -1e-4])
def test_a_zero_crossing_starts_a_divergence_even_with_the_rate_inside_the_deadband(rate: float) -> None:
    """In convergence from e_max = 2 cm, the error crosses to -1 mm while its rate is inside
    the dead-band (the phase would otherwise be held): a new excursion starts from zero, in
    divergence, with e_max = e and the divergence force."""
    gains = TaskSpaceGains()
    p = gains.axes[0]
    e = -0.001
    force, e_max, phase = fic_axis_update(
        e, rate, 0.02, CONVERGENCE, p.k_zeta, p.x_b, p.f_max, p.beta, gains.error_deadband[0], gains.rate_deadband[0], False, True
    )
    assert phase == DIVERGENCE and e_max == e
    assert force == pytest.approx(float(divergence_force(e, p)))
