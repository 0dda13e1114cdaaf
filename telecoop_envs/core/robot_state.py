"""The MuJoCo backend of :class:`controllers.state.RobotState`.

The state's arrays are views of the MjData buffers (positions, velocities, bias forces,
site poses), so nothing is copied per tick; only the tool Jacobians are computed, with
``mj_jacSite``, into a preallocated (n_arms, 6, nv) array. Call :meth:`refresh` after
MuJoCo's position stage (``mj_step1`` or ``mj_forward``).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from controllers.state import RobotState
from telecoop_envs.core.scene import ArmHandles


class MujocoRobotState:
    """Keeps a :class:`RobotState` that mirrors ``data`` for the given arms."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, arms: Sequence[ArmHandles]) -> None:
        self.model = model
        self.data = data
        self._sites = [a.tcp_site for a in arms]
        jacobian = np.zeros((len(arms), 6, model.nv))
        self._jacp = [jacobian[i, :3] for i in range(len(arms))]
        self._jacr = [jacobian[i, 3:] for i in range(len(arms))]
        self.state = RobotState(
            qpos=data.qpos,
            qvel=data.qvel,
            bias=data.qfrc_bias,
            site_pos=data.site_xpos,
            site_mat=data.site_xmat,
            jacobian=jacobian,
            qpos_index=np.stack([a.qpos_index for a in arms]),
            dof_index=np.stack([a.dof_index for a in arms]),
            site_index=np.array(self._sites, dtype=np.int64),
        )

    def refresh(self) -> RobotState:
        """Recompute the tool Jacobians for the current kinematics; returns the state."""
        m, d = self.model, self.data
        for site, jacp, jacr in zip(self._sites, self._jacp, self._jacr, strict=True):
            mujoco.mj_jacSite(m, d, jacp, jacr, site)
        return self.state
