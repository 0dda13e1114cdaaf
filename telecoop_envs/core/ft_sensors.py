"""The flange force/torque sensors, read as a tared real sensor would be read.

MuJoCo's force and torque sensors at each arm's ``ft`` site report the wrench the flange
applies to the tool subtree, in the site frame. :class:`FlangeWrenchSensors` turns them
into the wrench the *environment* applies to the tool, in world axes at the sensor, with
the tool's own weight removed; inertial loads of the tool are not removed (a real tared
sensor sees them too). One compiled call serves all arms, so it can run every tick.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from controllers.compiled import kernel
from controllers.kernel_call import KernelCall
from telecoop_envs.core.scene import ArmHandles

# Columns of the per-arm index array (n_arms, 4).
IX_FORCE_ADR, IX_TORQUE_ADR, IX_FT_SITE, IX_TOOL_BODY = range(4)


@kernel
def _flange_wrench_kernel(
    sensordata: np.ndarray, site_xmat: np.ndarray, site_xpos: np.ndarray, subtree_com: np.ndarray,
    index: np.ndarray, tool_weight: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """index rows: force adr, torque adr, F/T site, tool body; tool_weight (n, 3) N."""
    for a in range(index.shape[0]):
        f_adr, t_adr, site, body = index[a, IX_FORCE_ADR], index[a, IX_TORQUE_ADR], index[a, IX_FT_SITE], index[a, IX_TOOL_BODY]
        for r in range(3):
            f = 0.0
            t = 0.0
            for c in range(3):
                R = site_xmat[site, 3 * r + c]
                f += R * sensordata[f_adr + c]
                t += R * sensordata[t_adr + c]
            out[a, r] = -f - tool_weight[a, r]
            out[a, 3 + r] = -t
        lx = subtree_com[body, 0] - site_xpos[site, 0]
        ly = subtree_com[body, 1] - site_xpos[site, 1]
        lz = subtree_com[body, 2] - site_xpos[site, 2]
        w = tool_weight[a]
        out[a, 3] -= ly * w[2] - lz * w[1]
        out[a, 4] -= lz * w[0] - lx * w[2]
        out[a, 5] -= lx * w[1] - ly * w[0]


class FlangeWrenchSensors:
    """Environment wrench on each arm's tool at its F/T sensor, world axes (N, N m).

    ``wrench`` (n_arms, 6) is the 1 kHz loop's reading: :meth:`read_call` updates it after
    each physics tick (what the passivity observer and a haptic master's feedback use, the
    newest measurement at every tick), :meth:`refresh` when the state is set. An
    observation reads the sensor with :meth:`measure`, into its own buffer, so reading it
    for the operator never changes what the loop reads."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, arms: Sequence[ArmHandles]) -> None:
        self.data = data
        self._index = np.array([[a.force_sensor_adr, a.torque_sensor_adr, a.ft_site, a.tool_body] for a in arms], dtype=np.int64)
        self._weight = np.stack([model.body_subtreemass[a.tool_body] * model.opt.gravity for a in arms])
        self.wrench = np.zeros((len(arms), 6))
        self._measured = np.zeros((len(arms), 6))

    def measure(self) -> np.ndarray:
        """The wrench (n_arms, 6) from the current sensor data, in a buffer of its own
        (read it, do not keep it: the next call overwrites it)."""
        _flange_wrench_kernel(*self._arguments(self._measured))
        return self._measured

    def refresh(self) -> None:
        """Update the loop's ``wrench`` from the current sensor data (after the state is set)."""
        _flange_wrench_kernel(*self._arguments(self.wrench))

    def read_call(self) -> KernelCall:
        """The kernel call that updates ``wrench`` in place from the current sensor data."""
        return KernelCall(_flange_wrench_kernel, self._arguments(self.wrench))

    def _arguments(self, out: np.ndarray) -> tuple[np.ndarray, ...]:
        d = self.data
        return (d.sensordata, d.site_xmat, d.site_xpos, d.subtree_com, self._index, self._weight, out)
