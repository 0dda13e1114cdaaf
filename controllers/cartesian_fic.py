"""FIC on a Cartesian device: the haptic master's safety and haptic-enhancement law.

The paper's eq. 5 drives the Sigma.7 with ``F_M = K_M(e) e - D_M xdot + K_A F_FB``; this
module is its first two terms, ``FIC_SHE``: the same per-axis fractal law as the arms'
(:func:`controllers.fic.fic_packed_axis_update`), applied directly to a device whose pose is
measured in its own frame, so no Jacobian is involved. Errors are ``e = x_0 - x`` from the
device's rest pose (translation m, rotation vector rad).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from controllers.compiled import kernel
from controllers.fic import AXIS_DAMPING, DIVERGENCE, fic_packed_axis_update
from controllers.params import TaskSpaceGains

# Rows of the per-axis state (N_STATE_ROWS, 6).
STATE_E_MAX, STATE_PHASE, N_STATE_ROWS = range(3)


class CartesianFICArrays(NamedTuple):
    """What compiled callers of :func:`cartesian_fic_kernel` pass for one device.

    Attributes:
        axis: (N_AXIS_ROWS, 6) per-axis parameters, rows ``controllers.params.AXIS_*``.
        continuous: the continuous-at-switch convergence variant.
        passive: the passive law (:mod:`controllers.fic`).
        state: (N_STATE_ROWS, 6) e_max and phase per axis, updated in place.
    """

    axis: np.ndarray
    continuous: bool
    passive: bool
    state: np.ndarray


@kernel
def cartesian_fic_kernel(
    error: np.ndarray, velocity: np.ndarray, axis: np.ndarray, continuous: bool, passive: bool, state: np.ndarray, wrench: np.ndarray
) -> None:
    """Wrench for one tick into ``wrench`` (6), N and N m, from the pose ``error`` (6)
    and the device ``velocity`` (6); see :class:`CartesianFICArrays` for the rest."""
    for i in range(6):
        f, e_max, phase = fic_packed_axis_update(
            error[i], -velocity[i], state[STATE_E_MAX, i], int(state[STATE_PHASE, i]), axis, i, continuous, passive
        )
        state[STATE_E_MAX, i] = e_max
        state[STATE_PHASE, i] = phase
        wrench[i] = f - axis[AXIS_DAMPING, i] * velocity[i]


class CartesianFIC:
    """Six-axis FIC with damping for a device measured in its own frame.

    Args:
        gains: per-axis FIC parameters, damping and dead-bands (the master's values).
    """

    def __init__(self, gains: TaskSpaceGains) -> None:
        self.gains = gains
        self.arrays = CartesianFICArrays(
            axis=gains.packed_axes(), continuous=gains.continuous, passive=gains.passive, state=np.zeros((N_STATE_ROWS, 6))
        )
        self.wrench = np.zeros(6)
        self.reset()

    def reset(self) -> None:
        self.arrays.state[STATE_E_MAX] = 0.0
        self.arrays.state[STATE_PHASE] = DIVERGENCE
        self.wrench[:] = 0.0

    @property
    def phase(self) -> np.ndarray:
        return self.arrays.state[STATE_PHASE].copy()

    def compute(self, error: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        """Wrench (N, N m) for the pose error ``x_0 - x`` and the device velocity (6 each);
        returns the controller's own buffer."""
        cartesian_fic_kernel(error, velocity, *self.arrays, self.wrench)
        return self.wrench
