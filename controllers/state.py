"""The arrays a task-space controller reads each tick, and the reference it tracks.

A backend fills :class:`RobotState` in place: the simulator hands views of its MuJoCo
buffers (no copies per tick), :class:`controllers.robot_model.PandaModel` fills it from
pinocchio for a standalone or real-robot use. Index arrays pick each arm's entries out of
the full vectors, so one compiled kernel serves any number of arms in any model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ARM_DOF = 7  # Panda arm joints
# Columns of RobotState.packed_index (n_arms, 2 ARM_DOF + 1): qpos indices, dof indices, site row.
INDEX_QPOS, INDEX_DOF, INDEX_SITE = 0, ARM_DOF, 2 * ARM_DOF


@dataclass
class RobotState:
    """Joint and tool-frame state of ``n_arms`` arms, all in the world frame, SI units.

    Attributes:
        qpos: generalised positions of the whole model (nq,), rad for arm joints.
        qvel: generalised velocities of the whole model (nv,), rad/s.
        bias: nonlinear effects (gravity + Coriolis/centrifugal) per dof (nv,), N m.
        site_pos: tool-centre-point positions, (nsite, 3), m.
        site_mat: tool-frame rotation matrices, row-major flattened, (nsite, 9).
        jacobian: world-aligned tool Jacobians, (n_arms, 6, nv): rows 0-2 linear
            velocity of the tool point (m/s per rad/s), rows 3-5 angular velocity.
        mass: each arm's joint-space mass matrix over its 7 joints, (n_arms, 7, 7),
            kg m^2 (the tool's and the fingers' mass included; what operational-space
            control needs).
        qpos_index: (n_arms, 7) index of each arm joint in ``qpos``.
        dof_index: (n_arms, 7) index of each arm joint in ``qvel``/``bias``/``jacobian``.
        site_index: (n_arms,) row of each arm's tool frame in ``site_pos``/``site_mat``.

    The index arrays are fixed at construction (they are packed once for the kernel); the
    value arrays may be views that a backend refreshes in place.
    """

    qpos: np.ndarray
    qvel: np.ndarray
    bias: np.ndarray
    site_pos: np.ndarray
    site_mat: np.ndarray
    jacobian: np.ndarray
    mass: np.ndarray
    qpos_index: np.ndarray
    dof_index: np.ndarray
    site_index: np.ndarray

    def __post_init__(self) -> None:
        n = self.site_index.shape[0]
        if self.qpos_index.shape != (n, ARM_DOF) or self.dof_index.shape != (n, ARM_DOF):
            raise ValueError(f"qpos_index and dof_index must have shape ({n}, {ARM_DOF})")
        if self.jacobian.shape[:2] != (n, 6):
            raise ValueError(f"jacobian must have shape ({n}, 6, nv), got {self.jacobian.shape}")
        if self.mass.shape != (n, ARM_DOF, ARM_DOF):
            raise ValueError(f"mass must have shape ({n}, {ARM_DOF}, {ARM_DOF}), got {self.mass.shape}")
        nv = self.qvel.shape[0]
        checks = (
            (self.qpos_index, self.qpos.shape[0], "qpos_index"),
            (self.dof_index, min(nv, self.bias.shape[0], self.jacobian.shape[2]), "dof_index"),
            (self.site_index, min(self.site_pos.shape[0], self.site_mat.shape[0]), "site_index"),
        )
        for index, size, name in checks:
            if index.min() < 0 or index.max() >= size:
                raise ValueError(f"{name} out of range (size {size}): {index}")
        # The three index arrays side by side, (n_arms, 15), for the compiled kernel
        # (columns INDEX_QPOS, INDEX_DOF, INDEX_SITE).
        self.packed_index = np.ascontiguousarray(np.hstack([self.qpos_index, self.dof_index, self.site_index[:, None]]), dtype=np.int64)

    @property
    def n_arms(self) -> int:
        return int(self.site_index.shape[0])


# Columns of TaskReference.packed (n_arms, REFERENCE_SIZE): position (3), rotation matrix
# row-major (9), twist (6), feed-forward wrench (6).
REF_POSITION, REF_ROTATION, REF_TWIST, REF_WRENCH, REFERENCE_SIZE = 0, 3, 12, 18, 24


class TaskReference:
    """Desired tool poses and twists of ``n_arms`` arms, and a feed-forward wrench; world frame.

    All four are views of one (n_arms, 24) buffer, ``packed``, that the compiled kernel
    reads: position (3), rotation matrix row-major (9), twist (6), wrench (6).

    Attributes:
        position: (n_arms, 3) desired tool position x_d, m.
        rotation: (n_arms, 3, 3) desired tool orientation R_d.
        twist: (n_arms, 6) desired linear (m/s) and angular (rad/s) velocity.
        wrench: (n_arms, 6) feed-forward force (N) and torque (N m) added to the impedance
            wrench before ``J^T`` (e.g. the paper's eq. 7 virtual force ``K_c x_M``); zero
            unless a task sets it.
    """

    def __init__(self, n_arms: int) -> None:
        self.packed = np.zeros((n_arms, REFERENCE_SIZE))
        self.position = self.packed[:, REF_POSITION:REF_ROTATION]
        self.rotation = self.packed[:, REF_ROTATION:REF_TWIST].reshape(n_arms, 3, 3)
        self.twist = self.packed[:, REF_TWIST:REF_WRENCH]
        self.wrench = self.packed[:, REF_WRENCH:REFERENCE_SIZE]
        self.rotation[:] = np.eye(3)

    @classmethod
    def zeros(cls, n_arms: int) -> TaskReference:
        """Zero positions and twists, identity orientations."""
        return cls(n_arms)
