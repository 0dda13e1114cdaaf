"""The MuJoCo backend of :class:`controllers.state.RobotState`.

The state's arrays are views of the MjData buffers (positions, velocities, bias forces,
site poses), so nothing is copied per tick; only the tool Jacobians and, for a
controller that reads them, the arms' mass matrices are computed, into preallocated
arrays, by compiled kernels. The Jacobians are what
``mj_jacSite`` gives (a test holds them equal): for each dof ``j`` on the chain from the
site's body to the world, with ``cdof[j] = (w, v)`` its motion axis at the subtree centre
of mass ``c`` of the chain's root body,

    J_rot[:, j] = w,    J_pos[:, j] = v + w x (p_site - c).

Columns of dofs off the chain stay zero. Each arm's 7 x 7 mass matrix is read out of
MuJoCo's sparse ``data.M`` (the lower triangle in compressed rows: ``M_rowadr``,
``M_rownnz``, ``M_colind``; equal to ``mj_fullM``'s, tested). Call :meth:`refresh` (or
run :meth:`state_call` in the loop) after MuJoCo's position stage (``mj_step1`` or
``mj_forward``).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from controllers.compiled import kernel
from controllers.kernel_call import KernelCall
from controllers.so3 import norm3, orientation_error_into
from controllers.state import RobotState
from telecoop_envs.core.scene import ArmHandles


@kernel
def site_jacobians(
    cdof: np.ndarray, subtree_com: np.ndarray, site_xpos: np.ndarray, sites: np.ndarray, roots: np.ndarray,
    chains: np.ndarray, chain_length: np.ndarray, jacobian: np.ndarray,
) -> None:  # fmt: skip
    """Per arm ``a``: the world-aligned Jacobian (6, nv) of site ``sites[a]`` over the dofs
    ``chains[a, :chain_length[a]]``, the chain's root body ``roots[a]``."""
    for a in range(sites.shape[0]):
        site, root = sites[a], roots[a]
        ox = site_xpos[site, 0] - subtree_com[root, 0]
        oy = site_xpos[site, 1] - subtree_com[root, 1]
        oz = site_xpos[site, 2] - subtree_com[root, 2]
        for k in range(chain_length[a]):
            j = chains[a, k]
            wx, wy, wz = cdof[j, 0], cdof[j, 1], cdof[j, 2]
            jacobian[a, 0, j] = cdof[j, 3] + wy * oz - wz * oy
            jacobian[a, 1, j] = cdof[j, 4] + wz * ox - wx * oz
            jacobian[a, 2, j] = cdof[j, 5] + wx * oy - wy * ox
            jacobian[a, 3, j] = wx
            jacobian[a, 4, j] = wy
            jacobian[a, 5, j] = wz


@kernel
def arm_mass_matrices(M: np.ndarray, entries: np.ndarray, mass: np.ndarray) -> None:
    """Per arm ``a``: ``mass[a]`` (7, 7) from the sparse joint-space mass matrix ``M`` (lower
    triangle, compressed rows): ``entries[a]`` (k, 3) lists each stored element of the arm's
    block as (index into ``M``, row, column) (:func:`arm_mass_entries`)."""
    for a in range(entries.shape[0]):
        for e in range(entries.shape[1]):
            k, i, j = entries[a, e, 0], entries[a, e, 1], entries[a, e, 2]
            mass[a, i, j] = M[k]
            mass[a, j, i] = M[k]


def arm_mass_entries(model: mujoco.MjModel, dofs: np.ndarray) -> np.ndarray:
    """(n_arms, 28, 3) for :func:`arm_mass_matrices`: per arm, where each element of the lower
    triangle of its 7 x 7 block lies in MuJoCo's sparse ``data.M`` (``M_rowadr``,
    ``M_rownnz``, ``M_colind``), with its row and column in the block. A chain's dofs are
    ancestors of one another, so the whole triangle is stored."""
    entries = []
    for arm_dofs in dofs:
        where = {int(d): i for i, d in enumerate(arm_dofs)}
        arm = []
        for i, row in enumerate(arm_dofs):
            for k in range(model.M_rowadr[row], model.M_rowadr[row] + model.M_rownnz[row]):
                j = where.get(int(model.M_colind[k]))
                if j is not None:
                    arm.append((k, i, j))
        if len(arm) != len(arm_dofs) * (len(arm_dofs) + 1) // 2:
            raise ValueError(f"the mass matrix does not store the whole block of the dofs {list(arm_dofs)}")
        entries.append(arm)
    return np.array(entries, dtype=np.int64)


@kernel
def tcp_pose_errors(
    site_xpos: np.ndarray, site_xmat: np.ndarray, sites: np.ndarray, positions: np.ndarray, rotations: np.ndarray,
    distance: np.ndarray, angle: np.ndarray, turn: np.ndarray,
) -> None:  # fmt: skip
    """Per arm ``a``: ``distance[a]`` (m) from site ``sites[a]`` to ``positions[a]`` (3,) and
    ``angle[a]`` (rad), the angle of ``rotations[a] R_site^T`` (``rotations`` (n, 3, 3),
    world frame). ``turn`` (3,) is scratch."""
    for a in range(sites.shape[0]):
        s = sites[a]
        dx = positions[a, 0] - site_xpos[s, 0]
        dy = positions[a, 1] - site_xpos[s, 1]
        dz = positions[a, 2] - site_xpos[s, 2]
        distance[a] = np.sqrt(dx * dx + dy * dy + dz * dz)
        orientation_error_into(rotations[a], site_xmat[s].reshape((3, 3)), turn)
        angle[a] = norm3(turn)


def dof_chain(model: mujoco.MjModel, body: int) -> list[int]:
    """The dofs that move ``body``: its own and its ancestors', from the body outward."""
    while body > 0 and model.body_dofnum[body] == 0:  # welded bodies move with their parent
        body = int(model.body_parentid[body])
    if body == 0:
        return []
    chain, dof = [], int(model.body_dofadr[body] + model.body_dofnum[body] - 1)
    while dof >= 0:
        chain.append(dof)
        dof = int(model.dof_parentid[dof])
    return chain


class MujocoRobotState:
    """Keeps a :class:`RobotState` that mirrors ``data`` for the given arms."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, arms: Sequence[ArmHandles]) -> None:
        self.model = model
        self.data = data
        sites = np.array([a.tcp_site for a in arms], dtype=np.int64)
        chains = [dof_chain(model, int(model.site_bodyid[s])) for s in sites]
        self._chain_length = np.array([len(c) for c in chains], dtype=np.int64)
        self._chains = np.full((len(arms), max(1, int(self._chain_length.max(initial=0)))), -1, dtype=np.int64)
        for i, chain in enumerate(chains):
            self._chains[i, : len(chain)] = chain
        self._roots = np.array([model.body_rootid[model.site_bodyid[s]] for s in sites], dtype=np.int64)
        self._turn = np.empty(3)  # scratch of tcp_pose_errors
        self._mass_entries = arm_mass_entries(model, np.stack([a.dof_index for a in arms]))
        jacobian = np.zeros((len(arms), 6, model.nv))
        mass = np.zeros((len(arms), 7, 7))
        self.state = RobotState(
            qpos=data.qpos,
            qvel=data.qvel,
            bias=data.qfrc_bias,
            site_pos=data.site_xpos,
            site_mat=data.site_xmat,
            jacobian=jacobian,
            mass=mass,
            qpos_index=np.stack([a.qpos_index for a in arms]),
            dof_index=np.stack([a.dof_index for a in arms]),
            site_index=sites,
        )

    def state_calls(self, mass: bool = True) -> list[KernelCall]:
        """The kernel calls that recompute the tool Jacobians and (with ``mass``) the arms'
        mass matrices in place. A loop whose controller does not read the mass matrices
        leaves them out of its tick."""
        d, state = self.data, self.state
        jacobians = (d.cdof, d.subtree_com, d.site_xpos, state.site_index, self._roots, self._chains, self._chain_length, state.jacobian)
        calls = [KernelCall(site_jacobians, jacobians)]
        if mass:
            calls.append(KernelCall(arm_mass_matrices, (d.M, self._mass_entries, state.mass)))
        return calls

    def pose_errors(self, positions: np.ndarray, rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per arm: the distance (m) and angle (rad) from its TCP, as ``data`` has it now, to
        the world poses ``positions`` (n_arms, 3) and ``rotations`` (n_arms, 3, 3)."""
        n = self.state.n_arms
        positions = np.ascontiguousarray(positions, dtype=np.float64)
        rotations = np.ascontiguousarray(rotations, dtype=np.float64)
        if positions.shape != (n, 3) or rotations.shape != (n, 3, 3):
            raise ValueError(f"pose_errors needs positions ({n}, 3) and rotations ({n}, 3, 3), got {positions.shape}, {rotations.shape}")
        distance, angle = np.empty(n), np.empty(n)
        tcp_pose_errors(self.data.site_xpos, self.data.site_xmat, self.state.site_index, positions, rotations, distance, angle, self._turn)
        return distance, angle

    def refresh(self) -> RobotState:
        """Recompute the tool Jacobians and mass matrices for the current kinematics;
        returns the state."""
        for call in self.state_calls():
            call()
        return self.state
