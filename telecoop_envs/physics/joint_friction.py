"""Joint friction of the Franka Emika Panda, as identified by Gaz et al. (2019).

C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano and A. De Luca, "Dynamic
Identification of the Franka Emika Panda Robot With Retrieval of Feasible Parameters
Using Penalty-Based Optimization", IEEE RA-L 4(4), 2019. Per joint the friction torque is
a sigmoid of the joint velocity (N m):

    tau_f(qd) = phi1 / (1 + exp(-phi2 (qd + phi3))) - phi1 / (1 + exp(-phi2 phi3))

It is zero at rest, about viscous near zero speed (slope ``phi1 phi2 / 4`` per rad/s),
and saturates like Coulomb friction at speed. The values are those the authors publish
with their model (repository marcocognetti/FrankaEmikaPandaDynModel, ``franka_model.h``).
``phi1`` is in N m, ``phi2`` in s/rad, ``phi3`` in rad/s.

Which share a simulated torque-controlled Panda should keep: all of it. The parameters
were identified from the joint torques the robot's link-side sensors measure, which are
what its torque interface controls. Friction that acts before the sensors (motor and
gearbox) is hidden by the robot's joint torque loop and does not appear in these
numbers. What the identification finds is what a torque command still has to overcome.

The model runs in the 1 kHz loop as a tick model: it sets ``data.qfrc_applied`` on the
arms' joints to ``-tau_f(qd)`` (the env leaves that array to it).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from controllers.compiled import kernel
from controllers.kernel_call import KernelCall
from controllers.state import ARM_DOF


@dataclass(frozen=True)
class JointFrictionParams:
    """Per-joint sigmoid friction (joints 1-7), Gaz et al. 2019.

    Attributes:
        phi1: saturation scale, N m.
        phi2: sharpness, s/rad.
        phi3: velocity offset, rad/s.
        scale: share of the identified friction applied (1: all of it).
    """

    phi1: tuple[float, ...] = (0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489)
    phi2: tuple[float, ...] = (5.1181, 9.0657, 10.136, 5.5903, 8.3469, 17.133, 10.336)
    phi3: tuple[float, ...] = (0.039533, 0.025882, -0.04607, 0.036194, 0.026226, -0.021047, 0.0035526)
    scale: float = 1.0

    def __post_init__(self) -> None:
        for name in ("phi1", "phi2", "phi3"):
            values = np.asarray(getattr(self, name), dtype=np.float64)
            if values.shape != (ARM_DOF,) or not np.all(np.isfinite(values)):
                raise ValueError(f"JointFrictionParams.{name} needs {ARM_DOF} finite values, got {getattr(self, name)}")
        if np.any(np.asarray(self.phi1) < 0.0) or np.any(np.asarray(self.phi2) <= 0.0):
            raise ValueError("JointFrictionParams needs phi1 >= 0 and phi2 > 0 (friction that opposes motion)")
        if not (np.isfinite(self.scale) and self.scale >= 0.0):
            raise ValueError(f"JointFrictionParams.scale must be finite and >= 0, got {self.scale}")

    def torque(self, velocity: np.ndarray) -> np.ndarray:
        """The friction torque ``tau_f`` (7) at joint velocities ``velocity`` (7), N m."""
        phi1, phi2, phi3 = (np.asarray(p) for p in (self.phi1, self.phi2, self.phi3))
        return self.scale * (phi1 / (1.0 + np.exp(-phi2 * (velocity + phi3))) - phi1 / (1.0 + np.exp(-phi2 * phi3)))


@kernel
def _apply_friction(qvel: np.ndarray, dofs: np.ndarray, coefficients: np.ndarray, out: np.ndarray) -> None:
    """``out[dof] = -tau_f(qvel[dof])`` for every arm joint; coefficient rows: phi1, phi2,
    phi3, the constant term, per joint (column)."""
    for a in range(dofs.shape[0]):
        for j in range(dofs.shape[1]):
            d = dofs[a, j]
            phi1, phi2, phi3, offset = coefficients[0, j], coefficients[1, j], coefficients[2, j], coefficients[3, j]
            out[d] = -(phi1 / (1.0 + np.exp(-phi2 * (qvel[d] + phi3))) - offset)


class JointFriction:
    """The friction of every arm joint, as a tick model (no random draws).

    Args:
        data: the simulation data.
        dof_indices: each arm's 7 joint dofs.
        params: the friction model.
    """

    def __init__(self, data: mujoco.MjData, dof_indices: Sequence[np.ndarray], params: JointFrictionParams) -> None:
        self.data = data
        self.params = params
        self._dofs = np.stack([np.asarray(d, dtype=np.int64) for d in dof_indices])
        phi1 = params.scale * np.asarray(params.phi1)
        phi2, phi3 = np.asarray(params.phi2), np.asarray(params.phi3)
        self._coefficients = np.stack([phi1, phi2, phi3, phi1 / (1.0 + np.exp(-phi2 * phi3))])

    def begin_step(self, n_ticks: int, np_random: np.random.Generator) -> None:
        """Nothing to draw: the model is deterministic."""

    def tick_call(self) -> KernelCall:
        return KernelCall(_apply_friction, (self.data.qvel, self._dofs, self._coefficients, self.data.qfrc_applied))
