"""pinocchio (the controller's model) and MuJoCo (the simulator) describe the same robot."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from controllers.robot_model import PandaModel
from telecoop_envs.core.robot_state import MujocoRobotState
from telecoop_envs.core.scene import SceneConfig, build_scene

TOLERANCE = 1e-8


@pytest.mark.parametrize("tools", [("hand", "hand"), ("dremel", "pad"), ("pad", "dremel")])
def test_pinocchio_and_mujoco_agree_at_random_configurations(tools: tuple[str, str]) -> None:
    scene = build_scene(SceneConfig(tools={"left": tools[0], "right": tools[1]}))
    model = scene.model
    data = mujoco.MjData(model)
    robot = MujocoRobotState(model, data, scene.arms)
    pin_models = [PandaModel(arm.tool, arm.base_position) for arm in scene.arms]
    rng = np.random.default_rng(7)
    low, high = model.jnt_range[:, 0], model.jnt_range[:, 1]
    mass = np.zeros((model.nv, model.nv))
    for _ in range(20):
        data.qpos[:] = rng.uniform(low, high)
        data.qvel[:] = rng.uniform(-2.0, 2.0, model.nv)
        mujoco.mj_forward(model, data)
        state = robot.refresh()
        mujoco.mj_fullM(model, data, mass)
        for a, (arm, pm) in enumerate(zip(scene.arms, pin_models, strict=True)):
            qs = slice(arm.qpos_index[0], arm.qpos_index[0] + pm.nq)
            vs = slice(arm.dof_index[0], arm.dof_index[0] + pm.nv)
            q, dq = data.qpos[qs], data.qvel[vs]
            np.testing.assert_allclose(pm.mass_matrix(q), mass[vs, vs], atol=TOLERANCE)
            np.testing.assert_allclose(pm.nonlinear_effects(q, dq), data.qfrc_bias[vs], atol=TOLERANCE)
            position, rotation = pm.tool_pose(q)
            np.testing.assert_allclose(position, data.site_xpos[arm.tcp_site], atol=TOLERANCE)
            np.testing.assert_allclose(rotation.ravel(), data.site_xmat[arm.tcp_site], atol=TOLERANCE)
            np.testing.assert_allclose(pm.jacobian(q), state.jacobian[a][:, vs], atol=TOLERANCE)
            np.testing.assert_array_equal(state.mass[a], mass[np.ix_(arm.dof_index, arm.dof_index)])  # read out of data.M
            # The two arms are decoupled: no mass-matrix entries between them.
            other = scene.arms[1 - a]
            assert np.all(mass[np.ix_(arm.dof_index, other.dof_index)] == 0.0)


def test_task_space_inertia_is_symmetric_positive_definite() -> None:
    pm = PandaModel("dremel")
    q = np.array([0.1, -0.5, 0.2, -2.0, 0.1, 1.6, 0.7])
    lam = pm.task_space_inertia(q)
    np.testing.assert_allclose(lam, lam.T, atol=1e-9)
    assert np.all(np.linalg.eigvalsh(lam) > 0.0)


def test_robot_model_rejects_bad_input() -> None:
    pm = PandaModel("pad")
    with pytest.raises(ValueError, match=r"q must have shape \(7,\)"):
        pm.tool_pose(np.zeros(9))
    with pytest.raises(ValueError, match="unknown tool"):
        PandaModel("laser")


@pytest.mark.parametrize("tools", [("hand", "hand"), ("dremel", "pad")])
def test_the_jacobian_kernel_equals_mj_jac_site(tools: tuple[str, str]) -> None:
    """The compiled tool Jacobians are MuJoCo's own (``mj_jacSite``), every dof's column."""
    scene = build_scene(SceneConfig(tools={"left": tools[0], "right": tools[1]}))
    model, data = scene.model, mujoco.MjData(scene.model)
    robot = MujocoRobotState(model, data, scene.arms)
    rng = np.random.default_rng(3)
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    for _ in range(20):
        data.qpos[:] = rng.uniform(model.jnt_range[:, 0], model.jnt_range[:, 1])
        mujoco.mj_forward(model, data)
        state = robot.refresh()
        for a, arm in enumerate(scene.arms):
            mujoco.mj_jacSite(model, data, jacp, jacr, arm.tcp_site)
            np.testing.assert_allclose(state.jacobian[a], np.vstack([jacp, jacr]), rtol=0.0, atol=1e-14)
