"""Detect a diverging simulation, so that a blown-up state is reported, never returned."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from telecoop_envs.core.scene import ArmHandles

# A joint faster than this multiple of its rated limit means the simulation diverged.
DIVERGENCE_VELOCITY_FACTOR = 4.0
INSTABILITY_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL)


class DivergenceDetector:
    """Checks, after each env step, for a MuJoCo instability warning raised during the
    step, a non-finite joint state, or an arm joint faster than
    ``DIVERGENCE_VELOCITY_FACTOR`` times its rated velocity."""

    def __init__(self, data: mujoco.MjData, arms: Sequence[ArmHandles]) -> None:
        self.data = data
        self.arms = tuple(arms)
        self._warnings_before = [0] * len(INSTABILITY_WARNINGS)

    def begin_step(self) -> None:
        """Remember the warning counters at the start of a step."""
        self._warnings_before = [self.data.warning[w].number for w in INSTABILITY_WARNINGS]

    def reason(self) -> str | None:
        """Why the simulation diverged during the step, or None while it is sound."""
        d = self.data
        for w, before in zip(INSTABILITY_WARNINGS, self._warnings_before, strict=True):
            if d.warning[w].number > before:
                return f"MuJoCo reported {w.name} (unstable simulation) before t = {d.time:.3f} s"
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            return f"non-finite joint state at t = {d.time:.3f} s"
        for arm in self.arms:
            speed = np.abs(d.qvel[arm.dof_index])
            limit = DIVERGENCE_VELOCITY_FACTOR * arm.velocity_limit
            if np.any(speed > limit):
                j = int(np.argmax(speed / limit))
                return (
                    f"{arm.name} joint {j + 1} at {speed[j]:.2f} rad/s, over {DIVERGENCE_VELOCITY_FACTOR:g}x its "
                    f"{arm.velocity_limit[j]:.3f} rad/s limit, at t = {d.time:.3f} s"
                )
        return None
