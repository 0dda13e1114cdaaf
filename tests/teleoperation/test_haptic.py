"""Haptic mode: the master's limits, the feedback path's delay, grasp switching, the
delayed via-point loop, and a bounded FIC teleoperation under 1 s delay at 20 Hz."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from controllers.state import TaskReference
from scripted_operators.haptic_drilling_operator import HapticDrillingOperator
from telecoop_envs import DrillingEnv, TeleCoopEnv, unwrap
from telecoop_envs.core.passivity_observer import ArmPortInputs, PassivityObserver
from telecoop_envs.teleop.channel import ChannelConfig
from telecoop_envs.teleop.haptic_coupling import HapticConfig, HapticTeleoperation
from telecoop_envs.teleop.haptic_master import HapticDevice, HapticDeviceParams
from telecoop_envs.teleop.via_point_actions import WorkspaceBounds

BOX = WorkspaceBounds(low=(0.2, -0.3, 0.7), high=(0.8, 0.3, 1.3))


@pytest.mark.slow
def test_master_never_exceeds_its_force_limits_or_workspace() -> None:
    device = HapticDeviceParams()
    master = HapticDevice(device)
    rng = np.random.default_rng(0)
    for k in range(20_000):
        if k % 200 == 0:  # the hand yanks toward far targets, the replica pushes back hard
            hand = rng.uniform(-3.0, 3.0, 6) * np.r_[device.workspace_box, device.rotation_half_range]
            wrench = rng.uniform(-200.0, 200.0, 6)
        master.tick(hand, np.zeros(6), bool(k % 400 < 200), wrench)
        assert np.linalg.norm(master.motor_wrench[:3]) <= device.force_limit + 1e-9
        assert np.linalg.norm(master.motor_wrench[3:]) <= device.torque_limit + 1e-9
        assert np.hypot(*master.pose[:2]) <= device.workspace_radius + 1e-12
        assert abs(master.pose[2]) <= device.workspace_half_height + 1e-12
        assert np.all(np.abs(master.pose[3:]) <= np.asarray(device.rotation_half_range) + 1e-12)
        assert 0.0 <= master.grasp <= device.grasp_travel


@pytest.mark.parametrize("delay", [0.0, 0.1, 0.5, 1.0])
def test_a_replica_wrench_step_reaches_the_master_exactly_delay_later(delay: float) -> None:
    teleop = HapticTeleoperation(
        config=HapticConfig(),
        channel=ChannelConfig(delay=delay),
        arm_index=0,
        workspace=BOX,
        nominal_rotation=np.eye(3),
        max_tilt=0.6,
        dt=0.001,
    )
    teleop.reset(0, np.array([0.5, 0.0, 1.0]), np.eye(3))
    reference = TaskReference(1)
    rng = np.random.default_rng(0)
    step_at, d = 300, int(round(delay / 0.001))
    seen = []
    for k in range(2000):
        if k % 100 == 0:
            teleop.begin_step(np.zeros(8), k, 100, rng)
        wrench = np.array([0.0, 0.0, 10.0 if k >= step_at else 0.0, 0.0, 0.0, 0.0])
        teleop.tick(k, wrench[None], reference, np.zeros(3))
        seen.append(teleop.received_wrench[2])
    received = np.array(seen)
    assert np.all(received[: step_at + d] == 0.0) and np.all(received[step_at + d :] == 10.0)


def _haptic_env(**kwargs) -> gym.Env:
    return gym.make("TeleCoop/DrillWood-v0", action_mode="haptic", frame_skip=10, max_episode_steps=-1, **kwargs)


@pytest.mark.slow
def test_grasp_switching_is_continuous_in_set_point_and_torque() -> None:
    env = _haptic_env(delay=0.05, bandwidth=100.0)
    task = unwrap(env, TeleCoopEnv)
    env.reset(seed=0)
    hold = task.action_map.encode(task.trajectory.goal_position[[1]], task.trajectory.goal_rotation[[1]], np.zeros(1))
    torques, setpoints = [], []
    hand = np.zeros(8)
    for k in range(300):
        hand[6] = 1.0 if 50 <= k < 150 or k >= 220 else -1.0  # press, release, press again
        hand[1] = -0.3 * np.clip((k - 80) / 50.0, 0.0, 1.0) * (k < 200)  # move while pressed and released
        env.step(np.concatenate([hand, hold]))
        torques.append(task.controller.torque[0].copy())
        setpoints.append(task.link.setpoint(0)[0].copy())
    torque_trace, setpoint_trace = np.array(torques), np.array(setpoints)
    # per 10 ms step the torque changes at most by the Panda's rate limit (1000 N m/s)
    assert np.max(np.abs(np.diff(torque_trace, axis=0))) <= 1000.0 * task.dt + 1e-9
    # the set-point never jumps: pressing anchors the mapping (a clutch), releasing holds it;
    # it moves only with the hand (here at most ~0.35 m/s x 10 ms)
    steps = np.linalg.norm(np.diff(setpoint_trace, axis=0), axis=1)
    assert np.max(steps) < 0.005
    assert np.all(steps[160:218] < 1e-9)  # released (grasp opening + 50 ms channel): held still
    env.close()


@pytest.mark.parametrize("action_mode", ["haptic", "shared"])
def test_check_env_and_determinism_in_haptic_mode(env_id: str, action_mode: str) -> None:
    env = gym.make(env_id, action_mode=action_mode, delay=0.02, jitter=0.01, bandwidth=100.0, loss=0.1)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()
    runs = []
    for _ in range(2):
        env = gym.make(env_id, action_mode=action_mode, delay=0.02, jitter=0.01, bandwidth=100.0, loss=0.1)
        env.action_space.seed(3)
        obs, _ = env.reset(seed=3)
        trace = [obs]
        for _ in range(15):
            obs, *_ = env.step(env.action_space.sample())
            trace.append(obs)
        runs.append(np.array(trace))
        env.close()
    np.testing.assert_array_equal(runs[0], runs[1])


def test_via_point_commands_and_observations_cross_the_delayed_channel() -> None:
    """With 0.3 s delay an action sent at the start of step 0 (t = 0) arrives at t = 0.3 s,
    the start of step 3, and the operator's observation after each step is the replica's
    true observation of 3 steps before."""
    delay_steps = 3
    env = gym.make("TeleCoop/ViaPointReach-v0", delay=0.1 * delay_steps, max_episode_steps=None)
    task = unwrap(env, TeleCoopEnv)
    obs, _ = env.reset(seed=0)
    goal0 = task.trajectory.goal_position.copy()
    truths, observations = [task._replica_flat_observation()], [obs]
    action = np.zeros(14, dtype=np.float32)
    for k in range(8):
        obs, *_ = env.step(action)
        truths.append(task._replica_flat_observation())
        observations.append(obs)
        moved = not np.allclose(task.trajectory.goal_position, goal0)
        assert moved == (k >= delay_steps), k
    for k in range(delay_steps, 9):
        np.testing.assert_allclose(observations[k], truths[k - delay_steps], atol=1e-12)
    env.close()


@pytest.mark.slow
def test_fic_teleoperation_stays_bounded_under_1s_delay_at_20hz() -> None:
    env = _haptic_env(controller="fic", delay=1.0, bandwidth=20.0, targets=(2,), reset_noise_scale=0.0)
    task = unwrap(env, TeleCoopEnv)
    operator = HapticDrillingOperator(env)
    obs, info = env.reset(seed=0)
    peak_speed = 0.0
    for _ in range(2000):  # 20 s
        obs, _, terminated, _truncated, info = env.step(operator.act(obs))
        assert info["failure"] is None, info["failure"]
        peak_speed = max(peak_speed, float(np.max(np.abs(task.data.qvel[task.arms[0].dof_index]))))
        if terminated:
            break
    assert peak_speed < 2.0  # rad/s, under the Panda's 2.175-2.61 rad/s ratings
    observed = info["passivity"]
    # From the home posture (no reset noise: the null-space spring starts unloaded) the
    # passive elements took in energy and never gave back more than they had taken
    for port in ("controller_left", "master_she", "environment_left"):
        assert observed[port]["passive"], (port, observed[port])
    assert observed["hand"]["energy"] < 0.0  # the operator's hand is the energy source
    env.close()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"action_mode": "haptic", "haptic_arm": "middle"}, "unknown haptic_arm 'middle'"),
        ({"delay": -1.0}, "delay must be in"),
        ({"bandwidth": 5000.0}, "bandwidth must be in"),
        ({"loss": 1.5}, "loss must be a probability"),
    ],
)
def test_bad_teleoperation_kwargs_raise(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        gym.make("TeleCoop/ViaPointReach-v0", **kwargs)


def test_passivity_observer_reports_every_port() -> None:
    """Free-space reaching from the home pose: every port is observed; the controllers took
    in energy and stayed passive while the operator's set-points (the reference ports)
    supplied it."""
    env = gym.make("TeleCoop/ViaPointReach-v0", reset_noise_scale=0.0)
    env.action_space.seed(0)
    env.reset(seed=0)
    for _ in range(30):
        _, _, _, _, info = env.step(env.action_space.sample())
    observed = info["passivity"]
    assert set(observed) == {f"{kind}_{arm}" for kind in ("controller", "reference", "environment") for arm in ("left", "right")}
    for arm in ("left", "right"):
        assert observed[f"controller_{arm}"]["passive"] and observed[f"controller_{arm}"]["energy"] > 0.0
        assert observed[f"reference_{arm}"]["energy"] < 0.0  # the operator moved the set-points
        assert observed[f"reference_{arm}"]["minimum"] <= observed[f"reference_{arm}"]["energy"]
    env.close()


@pytest.mark.slow
def test_the_observer_sees_a_damper_as_passive_and_a_negative_damper_as_active() -> None:
    dt = 0.001
    observer = PassivityObserver([], _NO_ARMS, ("damper", "negative_damper"), dt)
    velocity = 0.3 * np.sin(np.linspace(0.0, 20.0, 4000))
    for v in velocity:
        observer.external_power[:] = (2.0 * v * v, -2.0 * v * v)  # into the element: -F v with F = -b v, b = +-2
        observer.tick(np.zeros((0, 6)))
    report = observer.report()
    expected = 2.0 * float(np.sum(velocity**2)) * dt
    assert report["damper"]["passive"] and report["damper"]["energy"] == pytest.approx(expected)
    assert not report["negative_damper"]["passive"] and report["negative_damper"]["minimum"] == pytest.approx(-expected)


_NO_ARMS = ArmPortInputs(
    jacobian=np.zeros((0, 6, 1)),
    qvel=np.zeros(1),
    bias=np.zeros(1),
    dof_index=np.zeros((0, 7), dtype=np.int64),
    site_xpos=np.zeros((1, 3)),
    sites=np.zeros((0, 2), dtype=np.int64),
    torque=np.zeros((0, 7)),
    reference_effort=np.zeros((0, 6)),
    reference=np.zeros((0, 24)),
)


@pytest.mark.slow
def test_clutching_cannot_ratchet_the_replica_orientation_past_the_tilt_range() -> None:
    """Random hand actions (grasp pressed and released at random, so the operator clutches
    and re-grasps): the replica's set-point stays within the via-point actions' 0.6 rad of
    the nominal orientation. Without the bound it reached 1.26 rad in 9 s and the arm
    diverged at 16 s (DrillWood, IC, seed 0)."""
    env = gym.make("TeleCoop/DrillWood-v0", controller="ic", action_mode="haptic", max_episode_steps=250)
    layout = unwrap(env, DrillingEnv).observation_layout
    env.action_space.seed(0)
    obs, _ = env.reset(seed=0)
    tilts = []
    for _ in range(250):
        obs, _, terminated, truncated, info = env.step(env.action_space.sample())
        assert not (truncated and info["failure"] is not None), info.get("failure")
        tilts.append(float(np.linalg.norm(layout.get(obs, "left/setpoint_rot"))))
        if terminated or truncated:
            break
    assert max(tilts) <= 0.6 + 1e-9
    env.close()
