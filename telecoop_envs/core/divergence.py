"""Detect a diverging simulation, so that a blown-up state is reported, never returned."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from controllers.compiled import kernel
from controllers.state import ARM_DOF
from telecoop_envs.core.scene import ArmHandles

# A joint faster than this multiple of its rated limit means the simulation diverged.
DIVERGENCE_VELOCITY_FACTOR = 4.0
INSTABILITY_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL)


SOUND, WARNED, NON_FINITE, TOO_FAST = 0, 1, 2, 3  # what fault_kernel finds


@kernel
def fault_kernel(
    counts: np.ndarray, counts_before: np.ndarray, warnings: np.ndarray, qpos: np.ndarray, qvel: np.ndarray,
    dofs: np.ndarray, limits: np.ndarray, found: np.ndarray,
) -> None:  # fmt: skip
    """The first fault of a step into ``found`` = (kind, index): a warning counter of
    ``warnings`` (indices into ``counts``, MuJoCo's ``warning.number``) above its count at
    the step's start (index: its position in ``warnings``); a non-finite ``qpos`` or
    ``qvel``; an arm joint faster than its limit (``dofs`` and ``limits``, rad/s, 7 per arm:
    the first such arm's fastest joint relative to its limit, index: arm * 7 + joint)."""
    found[0], found[1] = SOUND, 0
    for k in range(warnings.shape[0]):
        if counts[warnings[k]] > counts_before[k]:
            found[0], found[1] = WARNED, k
            return
    for x in qpos:
        if not np.isfinite(x):
            found[0] = NON_FINITE
            return
    for x in qvel:
        if not np.isfinite(x):
            found[0] = NON_FINITE
            return
    for arm in range(dofs.shape[0] // ARM_DOF):
        worst, worst_ratio = -1, 1.0
        for j in range(ARM_DOF):
            i = arm * ARM_DOF + j
            ratio = abs(qvel[dofs[i]]) / limits[i]
            if ratio > worst_ratio:  # strictly: the first of equal ratios, as argmax
                worst, worst_ratio = j, ratio
        if worst >= 0:
            found[0], found[1] = TOO_FAST, arm * ARM_DOF + worst
            return


class DivergenceDetector:
    """Checks, after each env step, for a MuJoCo instability warning raised during the
    step, a non-finite joint state, or an arm joint faster than
    ``DIVERGENCE_VELOCITY_FACTOR`` times its rated velocity (one compiled check,
    :func:`fault_kernel`)."""

    def __init__(self, data: mujoco.MjData, arms: Sequence[ArmHandles]) -> None:
        self.data = data
        self.arms = tuple(arms)
        self._counts = data.warning.number  # a view of MuJoCo's counters
        self._warnings = np.array([int(w) for w in INSTABILITY_WARNINGS])
        self._counts_before = np.zeros(len(INSTABILITY_WARNINGS), dtype=self._counts.dtype)
        self._dofs = np.concatenate([arm.dof_index for arm in self.arms])
        self._limits = DIVERGENCE_VELOCITY_FACTOR * np.concatenate([arm.velocity_limit for arm in self.arms])
        self._found = np.zeros(2, dtype=np.int64)

    def begin_step(self) -> None:
        """Remember the warning counters at the start of a step."""
        self._counts_before[:] = self._counts[self._warnings]

    def reason(self) -> str | None:
        """Why the simulation diverged during the step, or None while it is sound."""
        d = self.data
        fault_kernel(self._counts, self._counts_before, self._warnings, d.qpos, d.qvel, self._dofs, self._limits, self._found)
        kind, index = int(self._found[0]), int(self._found[1])
        if kind == WARNED:
            return f"MuJoCo reported {INSTABILITY_WARNINGS[index].name} (unstable simulation) before t = {d.time:.3f} s"
        if kind == NON_FINITE:
            return f"non-finite joint state at t = {d.time:.3f} s"
        if kind == TOO_FAST:
            arm, j = self.arms[index // ARM_DOF], index % ARM_DOF
            speed = abs(float(d.qvel[arm.dof_index[j]]))
            return (
                f"{arm.name} joint {j + 1} at {speed:.2f} rad/s, over {DIVERGENCE_VELOCITY_FACTOR:g}x its "
                f"{arm.velocity_limit[j]:.3f} rad/s limit, at t = {d.time:.3f} s"
            )
        return None
