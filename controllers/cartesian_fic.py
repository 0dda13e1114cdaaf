"""FIC on a Cartesian device: the haptic master's safety and haptic-enhancement law.

The seed's eq. 5 drives the Sigma.7 with ``F_M = K_M(e) e - D_M xdot + K_A F_FB``; this
module is its first two terms, ``FIC_SHE``: the same per-axis fractal law as the arms'
(:func:`controllers.fic.fic_axis_update`), applied directly to a device whose pose is
measured in its own frame, so no Jacobian is involved. Errors are ``e = x_0 - x`` from the
device's rest pose (translation m, rotation vector rad).
"""

from __future__ import annotations

import numba
import numpy as np

from controllers.fic import DIVERGENCE, fic_axis_update
from controllers.params import TaskSpaceGains


@numba.njit(cache=True)
def cartesian_fic_kernel(error, velocity, axis, continuous, state, wrench):  # type: ignore[no-untyped-def]
    """Wrench for one tick into ``wrench`` (6). axis rows: k_zeta, x_b, f_max, beta,
    damping, error and rate dead-bands; state rows: e_max, phase (updated)."""
    for i in range(6):
        f, e_max, phase = fic_axis_update(
            error[i],
            -velocity[i],
            state[0, i],
            int(state[1, i]),
            axis[0, i],
            axis[1, i],
            axis[2, i],
            axis[3, i],
            axis[5, i],
            axis[6, i],
            continuous,
        )
        state[0, i] = e_max
        state[1, i] = phase
        wrench[i] = f - axis[4, i] * velocity[i]


class CartesianFIC:
    """Six-axis FIC with damping for a device measured in its own frame.

    Args:
        gains: per-axis FIC parameters, damping and dead-bands (the master's values).
    """

    def __init__(self, gains: TaskSpaceGains) -> None:
        self.gains = gains
        a = gains.axis_arrays()
        self._axis = np.stack(
            [a["k_zeta"], a["x_b"], a["f_max"], a["beta"], a["damping"], a["error_deadband"], a["rate_deadband"]]
        )
        self._continuous = gains.convergence == "continuous"
        self._state = np.zeros((2, 6))
        self.wrench = np.zeros(6)
        self.reset()

    def reset(self) -> None:
        self._state[0] = 0.0
        self._state[1] = DIVERGENCE
        self.wrench[:] = 0.0

    @property
    def phase(self) -> np.ndarray:
        return self._state[1].copy()

    def kernel_arguments(self) -> tuple[np.ndarray, bool, np.ndarray]:
        """(axis parameters, continuous variant, state) for compiled callers of
        :func:`cartesian_fic_kernel`; the state is updated in place."""
        return self._axis, self._continuous, self._state

    def compute(self, error: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        """Wrench (N, N m) for the pose error ``x_0 - x`` and the device velocity (6 each);
        returns the controller's own buffer."""
        cartesian_fic_kernel(error, velocity, self._axis, self._continuous, self._state, self.wrench)
        return self.wrench
