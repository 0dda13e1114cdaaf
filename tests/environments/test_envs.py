"""Gymnasium compliance, determinism, bad input and divergence handling of every env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from controllers import CONTROLLERS, ControllerParams, FICAxisParams, TaskSpaceGains
from scripted_operators import ViaPointReachOperator
from telecoop_envs import ViaPointReachEnv, unwrap


@pytest.mark.parametrize("obs_mode", ["flat", "dict"])
@pytest.mark.parametrize("controller", sorted(CONTROLLERS))
def test_check_env(env_id: str, obs_mode: str, controller: str) -> None:
    env = gym.make(env_id, controller=controller, obs_mode=obs_mode)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def _rollout(env_id: str, seed: int, steps: int = 50, **kwargs) -> tuple[np.ndarray, np.ndarray]:
    env = gym.make(env_id, **kwargs)
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    observations, rewards = [obs], []
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        observations.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()
    return np.array(observations), np.array(rewards)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("controller", "target_mode"),
    [("fic", "delta"), *((c, "absolute") for c in sorted(CONTROLLERS))],
)
def test_same_seed_same_rollout(env_id: str, controller: str, target_mode: str) -> None:
    obs_a, rew_a = _rollout(env_id, seed=11, controller=controller, target_mode=target_mode)
    obs_b, rew_b = _rollout(env_id, seed=11, controller=controller, target_mode=target_mode)
    np.testing.assert_array_equal(obs_a, obs_b)
    np.testing.assert_array_equal(rew_a, rew_b)
    obs_c, _ = _rollout(env_id, seed=12, steps=2, controller=controller, target_mode=target_mode)
    assert not np.array_equal(obs_a[:3], obs_c)


def test_make_vec_runs(env_id: str) -> None:
    envs = gym.make_vec(env_id, num_envs=2, vectorization_mode="sync", controller="ic")
    obs, _ = envs.reset(seed=3)
    shape = envs.single_observation_space.shape
    assert shape is not None and obs.shape == (2, *shape)
    obs, reward, _terminated, _truncated, _info = envs.step(envs.action_space.sample())
    assert reward.shape == (2,) and np.all(np.isfinite(reward))
    envs.close()


@pytest.mark.parametrize(
    ("action", "message"),
    [
        (np.full(14, np.nan), "NaN or inf"),
        (np.r_[np.zeros(13), np.inf], "NaN or inf"),
        (np.zeros(13), r"shape \(14,\)"),
        (np.zeros((2, 7)), r"shape \(14,\)"),
        ("left", "numeric array"),
    ],
)
def test_bad_actions_raise(reach_env, action, message: str) -> None:
    reach_env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        reach_env.step(action)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"controller": "pid"}, "unknown controller 'pid'"),
        ({"action_mode": "joystick"}, "unknown action_mode 'joystick'"),
        ({"target_mode": "relative"}, "unknown target_mode 'relative'"),
        ({"obs_mode": "image"}, "unknown obs_mode 'image'"),
        ({"frame_skip": 0}, "frame_skip must be a positive integer"),
        ({"render_mode": "ascii"}, "unknown render_mode 'ascii'"),
        ({"target_period": -1.0}, "target_period"),
    ],
)
def test_bad_options_raise_at_construction(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        gym.make("TeleCoop/ViaPointReach-v0", **kwargs)


def test_impossible_fic_parameters_raise_at_construction() -> None:
    with pytest.raises(ValueError, match=r"F_max/x_b - K_zeta > 1"):
        params = ControllerParams(gains=TaskSpaceGains(axes=(FICAxisParams(100.0, 0.05, 5.0),) * 6))
        gym.make("TeleCoop/ViaPointReach-v0", controller_params=params)


def test_divergence_truncates_with_a_reason(reach_env) -> None:
    u = unwrap(reach_env, ViaPointReachEnv)
    reach_env.reset(seed=0)
    qvel = np.zeros(u.model.nv)
    qvel[u.arms[1].dof_index[3]] = 50.0  # rad/s: far past the 2.175 rad/s limit
    u.set_state(u.data.qpos.copy(), qvel)
    obs, _reward, terminated, truncated, info = reach_env.step(np.zeros(14))
    assert truncated and not terminated
    assert "failure" in info and "right joint" in info["failure"]
    assert np.all(np.isfinite(obs))
    with pytest.raises(RuntimeError, match="call reset"):
        reach_env.step(np.zeros(14))
    reach_env.reset(seed=1)
    reach_env.step(np.zeros(14))


def test_non_finite_state_is_reported_not_returned(reach_env) -> None:
    u = unwrap(reach_env, ViaPointReachEnv)
    reach_env.reset(seed=0)
    u.data.qacc_warmstart[:] = 0.0
    u.data.qvel[2] = np.nan  # corrupt the physics state directly, as a bad plugin would
    obs, _, _, truncated, info = reach_env.step(np.zeros(14))
    assert truncated and "mjWARN" in info["failure"]
    assert np.all(np.isfinite(obs))


def test_set_state_validates(reach_env) -> None:
    u = unwrap(reach_env, ViaPointReachEnv)
    reach_env.reset(seed=0)
    with pytest.raises(ValueError, match="set_state needs"):
        u.set_state(np.zeros(3), np.zeros(u.model.nv))
    with pytest.raises(ValueError, match="non-finite"):
        u.set_state(np.full(u.model.nq, np.nan), np.zeros(u.model.nv))


def test_info_reports_tracking_wrench_phase_torque(reach_env) -> None:
    reach_env.reset(seed=0)
    _, _, _, _, info = reach_env.step(reach_env.action_space.sample())
    for arm in ("left", "right"):
        entry = info[arm]
        assert set(entry) >= {"tracking_error_pos", "tracking_error_rot", "flange_wrench", "phase", "torque"}
        assert entry["flange_wrench"].shape == (6,) and entry["torque"].shape == (7,)
    assert info["target_error_pos"].shape == (2,)


def test_free_tool_wrench_is_near_zero_at_rest(reach_env) -> None:
    """The tared F/T reading of a tool touching nothing is ~0 once the arm settles."""
    u = unwrap(reach_env, ViaPointReachEnv)
    reach_env.reset(seed=0)
    hold = u.action_map.encode(u.trajectory.goal_position, u.trajectory.goal_rotation, u.tool_command)
    for _ in range(20):
        _, _, _, _, info = reach_env.step(hold)
    for arm in ("left", "right"):
        assert np.all(np.abs(info[arm]["flange_wrench"][:3]) < 0.2)


@pytest.mark.parametrize("target_mode", ["absolute", "delta"])
def test_scripted_operator_reaches_targets(target_mode: str) -> None:
    env = gym.make("TeleCoop/ViaPointReach-v0", controller="fic", target_mode=target_mode, target_period=6.0)
    operator = ViaPointReachOperator(env)
    obs, _ = env.reset(seed=5)
    for _ in range(55):
        obs, _, _, _, info = env.step(operator.act(obs))
    assert np.all(info["target_error_pos"] < 0.01)
    env.close()


GYMNASIUM_SECTIONS = (
    "Description",
    "Action Space",
    "Observation Space",
    "Rewards",
    "Starting State",
    "Episode End",
    "Arguments",
    "Version History",
)


def test_every_env_class_docstring_is_its_spec_in_the_gymnasium_style(env_id: str) -> None:
    import re

    env = gym.make(env_id)
    doc = type(env.unwrapped).__doc__ or ""
    env.close()
    for section in GYMNASIUM_SECTIONS:
        assert re.search(rf"^ *[\w ,]*{section}\b", doc, re.IGNORECASE | re.MULTILINE), (env_id, section)


def test_reach_privileged_observation_is_the_next_targets_and_the_task_state_round_trips() -> None:
    """The targets after the next switch are drawn in advance: the privileged observation
    before a switch is what the observation shows after it, and get/set_task_state keeps
    both sets."""
    env = gym.make("TeleCoop/ViaPointReach-v0", target_period=0.5)
    u = unwrap(env, ViaPointReachEnv)
    layout = u.observation_layout
    obs, _ = env.reset(seed=3)
    hold = np.zeros(14, dtype=np.float32)
    privileged = u.privileged_observation()
    upcoming = privileged[:12]
    assert privileged.shape == (20,)
    distance, angle = u.target_errors()
    np.testing.assert_allclose(privileged[12:16], np.concatenate([distance, angle]))
    assert not np.allclose(upcoming[:3], layout.get(obs, "left/target_pos"))
    state = u.get_task_state()
    for _ in range(5):  # 0.5 s: the switch
        obs, *_ = env.step(hold)
    for i, arm in enumerate(("left", "right")):
        np.testing.assert_allclose(layout.get(obs, f"{arm}/target_pos"), upcoming[6 * i : 6 * i + 3])
        np.testing.assert_allclose(layout.get(obs, f"{arm}/target_rot"), upcoming[6 * i + 3 : 6 * i + 6], atol=1e-12)
    u.set_task_state(state)
    np.testing.assert_array_equal(u.privileged_observation()[:12], upcoming)
    env.close()


def test_pose_errors_are_the_distance_and_angle_from_each_tcp_to_the_given_poses() -> None:
    from controllers.so3 import orientation_error, rotvec_to_matrix

    env = gym.make("TeleCoop/ViaPointReach-v0")
    u = unwrap(env, ViaPointReachEnv)
    env.reset(seed=2)
    rng = np.random.default_rng(2)
    positions = rng.uniform(-1.0, 1.0, size=(u.n_arms, 3))
    rotations = np.stack([rotvec_to_matrix(rng.normal(size=3)) for _ in range(u.n_arms)])
    distance, angle = u.pose_errors(positions, rotations)
    for i in range(u.n_arms):
        p, R = u.tool_pose(i)
        assert distance[i] == pytest.approx(np.linalg.norm(positions[i] - p), rel=1e-14)
        assert angle[i] == pytest.approx(np.linalg.norm(orientation_error(rotations[i], R)), rel=1e-12)
    with pytest.raises(ValueError, match="pose_errors needs"):
        u.pose_errors(positions[:1], rotations)
