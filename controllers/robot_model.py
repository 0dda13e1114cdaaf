"""The Panda model the controllers are written against, backed by pinocchio.

It loads the same prepared URDF as the simulator (:mod:`controllers.robot_description`),
with the same tool, so kinematics and dynamics agree with MuJoCo to round-off. All
quantities are in the world frame, which differs from the arm's base frame only by the
translation ``base_position`` (both arms are mounted without rotation).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from controllers.robot_description import (
    ARM_JOINTS,
    FLANGE_LINK,
    HAND_TCP_LINK,
    panda_urdf,
    rigid_tool_inertia,
    tool_spec,
)
from controllers.state import ARM_DOF, RobotState

TOOL_TCP_FRAME = "tool_tcp"


class PandaModel:
    """Kinematics and dynamics of one Panda with a tool (pinocchio).

    Args:
        tool: "hand" (URDF hand with two finger joints, nq = 9), or a rigid MJCF tool
            ("dremel", "pad"; nq = 7).
        base_position: arm base in the world frame, m.
    """

    def __init__(self, tool: str = "hand", base_position: np.ndarray | None = None) -> None:
        spec = tool_spec(tool)
        self.tool = spec
        self.model = pin.buildModelFromXML(panda_urdf(with_hand=spec.mjcf is None))
        if spec.mjcf is None:
            self.tcp_frame = self.model.getFrameId(HAND_TCP_LINK)
        else:
            self.tcp_frame = self._append_rigid_tool(tool)
        self.data = self.model.createData()
        self.base_position = np.zeros(3) if base_position is None else np.asarray(base_position, dtype=np.float64)
        self.arm_qpos_index = np.array([self.model.idx_qs[self.model.getJointId(j)] for j in ARM_JOINTS])
        self.arm_dof_index = np.array([self.model.idx_vs[self.model.getJointId(j)] for j in ARM_JOINTS])

    def _append_rigid_tool(self, tool: str) -> int:
        props = rigid_tool_inertia(tool)
        flange = self.model.frames[self.model.getFrameId(FLANGE_LINK)]
        joint = flange.parentJoint
        inertia = pin.Inertia(props.mass, props.com, props.inertia)
        self.model.appendBodyToJoint(joint, inertia, flange.placement)
        tcp = flange.placement * pin.SE3(props.tcp_rotation, props.tcp_position)
        frame = pin.Frame(TOOL_TCP_FRAME, joint, self.model.getFrameId(FLANGE_LINK), tcp, pin.FrameType.OP_FRAME)
        return self.model.addFrame(frame)

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    def _check(self, q: np.ndarray, dq: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        q = np.asarray(q, dtype=np.float64)
        if q.shape != (self.nq,):
            raise ValueError(f"q must have shape ({self.nq},), got {q.shape}")
        dq = np.zeros(self.nv) if dq is None else np.asarray(dq, dtype=np.float64)
        if dq.shape != (self.nv,):
            raise ValueError(f"dq must have shape ({self.nv},), got {dq.shape}")
        return q, dq

    def tool_pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """TCP position (m) and rotation matrix in the world frame."""
        q, _ = self._check(q)
        pin.framesForwardKinematics(self.model, self.data, q)
        placement = self.data.oMf[self.tcp_frame]
        return placement.translation + self.base_position, placement.rotation.copy()

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """World-aligned TCP Jacobian (6, nv): linear rows first, then angular."""
        q, _ = self._check(q)
        return pin.computeFrameJacobian(self.model, self.data, q, self.tcp_frame, pin.LOCAL_WORLD_ALIGNED).copy()

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space mass matrix M(q) (nv, nv), kg m^2."""
        q, _ = self._check(q)
        M = pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T

    def nonlinear_effects(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Gravity + Coriolis/centrifugal torques (nv,), N m (the controller's F_ND)."""
        q, dq = self._check(q, dq)
        return pin.nonLinearEffects(self.model, self.data, q, dq).copy()

    def task_space_inertia(self, q: np.ndarray) -> np.ndarray:
        """Task-space inertia Lambda = (J M^-1 J^T)^-1 of the TCP (6, 6)."""
        J = self.jacobian(q)
        return np.linalg.inv(J @ np.linalg.solve(self.mass_matrix(q), J.T))

    def robot_state(self, q: np.ndarray, dq: np.ndarray) -> RobotState:
        """A one-arm :class:`RobotState` a controller can read, computed by pinocchio."""
        q, dq = self._check(q, dq)
        position, rotation = self.tool_pose(q)
        return RobotState(
            qpos=q.copy(),
            qvel=dq.copy(),
            bias=self.nonlinear_effects(q, dq),
            site_pos=position[None, :],
            site_mat=rotation.reshape(1, 9),
            jacobian=self.jacobian(q)[None, :, :],
            mass=self.mass_matrix(q)[None, :ARM_DOF, :ARM_DOF].copy(),
            qpos_index=self.arm_qpos_index[None, :ARM_DOF].copy(),
            dof_index=self.arm_dof_index[None, :ARM_DOF].copy(),
            site_index=np.zeros(1, dtype=np.int64),
        )
