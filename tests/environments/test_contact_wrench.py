"""Physics check of contact and of the flange F/T reading: a pad pressed 2 cm "into" the
table comes to rest on its surface, and at rest the sensor reads exactly the force the
controller commands (the table pushes back), within the friction cone."""

from __future__ import annotations

import numpy as np
import pytest

from telecoop_envs.core.scene import TABLE_TOP_HEIGHT, SceneConfig
from telecoop_envs.env import TeleCoopEnv

PAD_TABLE_FRICTION = 0.85  # MuJoCo takes the larger of pad (0.85) and table (0.5)


class _PadEnv(TeleCoopEnv):
    def scene_config(self) -> SceneConfig:
        return SceneConfig(tools={"left": "hand", "right": "pad"})


@pytest.mark.parametrize(("controller", "expected"), [("ic", 2.0), ("fic", 2.05)])
def test_pressed_pad_reads_the_commanded_force(controller: str, expected: float) -> None:
    env = _PadEnv(controller=controller, reset_noise_scale=0.0)
    env.reset(seed=0)
    position = env.trajectory.goal_position.copy()
    position[1] = [0.45, -0.4, TABLE_TOP_HEIGHT - 0.02]  # pad centre 2 cm below the table top
    env.trajectory.set_via_points(env.data.time, position, env.trajectory.goal_rotation.copy())
    env._simulate(8000)  # 8 s: the null-space motion has to settle too (it loads the contact)
    measured = env.flange_wrench(1)
    commanded = env.controller.wrench[1]
    assert env.tool_pose(1)[0][2] == pytest.approx(TABLE_TOP_HEIGHT, abs=1e-3)  # on, not through
    # IC: K_zeta * 2 cm = 2.0 N; FIC (divergence): (K_zeta + exp(beta e^2)) e = 2.05 N; the
    # joints' static friction leaves a few percent that depend on how the pad got there.
    assert measured[2] == pytest.approx(expected, rel=0.05)
    np.testing.assert_allclose(measured[:3], -commanded[:3], atol=0.05)
    assert np.hypot(measured[0], measured[1]) <= PAD_TABLE_FRICTION * measured[2]
    env.close()
