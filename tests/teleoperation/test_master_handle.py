"""The mouse's master handle: a mocap body in the scene that moves no physics, placed on
the driven arm's tool at each reset, whose displacement the replica's set-point follows one
to one while the clutch is on; and a real mouse drag in MuJoCo's viewer (under Xvfb,
played with xdotool) that moves it."""

from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import telecoop_envs  # noqa: F401  (registers the environments)
from telecoop.devices import MouseDevice
from telecoop.devices.keyboard import KEY_ENTER, KEY_HOME
from telecoop.teleop import other_arm_operator
from telecoop_envs.core.scene import SceneConfig, build_scene
from telecoop_envs.teleop.haptic_coupling import HapticConfig
from telecoop_envs.teleop.master_handle import add_master_handle


def test_the_handle_changes_no_rollout() -> None:
    """The same torques on the scene with and without the handle give the same joint
    trajectory, to the bit: the handle has no collision and no dynamics."""
    trajectories = []
    for props in ((), (add_master_handle,)):
        model = build_scene(dataclasses.replace(SceneConfig(), props=props)).model
        data = mujoco.MjData(model)
        torques = np.random.default_rng(0).uniform(-5.0, 5.0, size=(300, model.nu))
        trajectory = []
        for u in torques:
            data.ctrl[:] = u
            mujoco.mj_step(model, data)
            trajectory.append(data.qpos.copy())
        trajectories.append(np.array(trajectory))
    np.testing.assert_array_equal(trajectories[0], trajectories[1])


@pytest.fixture
def mouse_env() -> Iterator[gym.Env]:
    device = MouseDevice()
    device.connect()
    env = gym.make("TeleCoop/DrillWood-v0", action_mode="haptic", haptic_config=HapticConfig(person=device), frame_skip=10)
    yield env
    env.close()


def test_the_set_point_follows_the_dragged_handle_one_to_one_while_the_clutch_is_on(mouse_env: gym.Env) -> None:
    """Reset puts the handle on the left tool; with the clutch on, a 3 cm (x) by -2 cm (y)
    drag over 1 s moves the set-point by the same within 1 mm; with the clutch off, a
    further drag leaves the set-point where it was; Home puts the handle back."""
    env, u = mouse_env, mouse_env.unwrapped
    observation, _ = env.reset(seed=0)
    device = u.link.haptic.master.source  # type: ignore[attr-defined]
    handle = u._master_handle  # type: ignore[attr-defined]
    layout = u.observation_layout  # type: ignore[attr-defined]
    np.testing.assert_allclose(handle.position, u.data.site_xpos[u.arms[0].tcp_site], atol=1e-12)  # type: ignore[attr-defined]
    other = other_arm_operator(env, "left")
    start = layout.get(observation, "left/setpoint_pos").copy()
    drag = np.array([0.03, -0.02, 0.0])

    def run(steps: int, move: np.ndarray | None = None) -> np.ndarray:
        nonlocal observation
        base = handle.position
        for k in range(steps):
            if move is not None:
                u.data.mocap_pos[0] = base + move * (k + 1) / steps  # type: ignore[attr-defined]
            observation, *_ = env.step(other.act(observation))
        return layout.get(observation, "left/setpoint_pos") - start

    device.on_key(KEY_ENTER)
    run(100, drag)
    np.testing.assert_allclose(run(50), drag, atol=1e-3)
    device.on_key(KEY_ENTER)  # clutch off
    held = run(20)
    np.testing.assert_allclose(run(50, np.array([0.02, 0.0, 0.0])), held, atol=1e-9)
    device.on_key(KEY_HOME)
    np.testing.assert_allclose(handle.position, handle.home_position, atol=1e-12)


def test_a_mouse_with_no_handle_says_how_to_get_one() -> None:
    device = MouseDevice()
    device.connect()
    with pytest.raises(RuntimeError, match="HapticConfig"):
        device.read()


@pytest.mark.skipif(shutil.which("xdotool") is None, reason="xdotool not installed")
def test_a_mouse_drag_in_the_real_viewer_moves_the_replica(display_env: dict[str, str]) -> None:
    """Double-click on the handle, Enter, then Ctrl + right drag 30 px to the left in the
    overview (whose image x is the world's +y): the handle moves along -y only and the
    set-point follows it within 1 mm (tests/teleoperation/drag_the_handle.py)."""
    script = Path(__file__).with_name("drag_the_handle.py")
    result = subprocess.run([sys.executable, str(script)], env=display_env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    moved = json.loads(result.stdout.strip().splitlines()[-1])
    assert moved["selected"] and moved["grasp"], moved
    handle, setpoint = np.array(moved["handle_moved_m"]), np.array(moved["setpoint_moved_m"])
    assert handle[1] < -0.02 and abs(handle[0]) < 1e-6 and abs(handle[2]) < 1e-6, moved
    np.testing.assert_allclose(setpoint, handle, atol=1e-3)


def test_the_handle_reads_its_turn_from_home_as_a_world_rotation_vector(mouse_env: gym.Env) -> None:
    """Turned 0.1 rad about world z from its home and moved 3 cm along x, the handle reads
    (0.01 m, 0, 0) (the x3 scale) and the rotation vector (0, 0, 0.1) rad."""
    from controllers.so3 import rotvec_to_matrix

    mouse_env.reset(seed=0)
    handle, data = mouse_env.unwrapped._master_handle, mouse_env.unwrapped.data  # type: ignore[attr-defined]
    turned = rotvec_to_matrix([0.0, 0.0, 0.1]) @ handle.home_rotation
    mujoco.mju_mat2Quat(data.mocap_quat[0], turned.ravel())
    data.mocap_pos[0] = handle.home_position + np.array([0.03, 0.0, 0.0])
    np.testing.assert_allclose(handle.device_pose(), [0.01, 0.0, 0.0, 0.0, 0.0, 0.1], atol=1e-12)
