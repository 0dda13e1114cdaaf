"""The ``via_point`` action space: per arm a target pose and a tool command in [-1, 1].

Layout of one arm's 7 entries: ``[px, py, pz, rx, ry, rz, tool]``.

- ``target_mode="absolute"``: ``p`` maps linearly onto the arm's workspace box (world
  frame, m); ``r`` times ``max_tilt`` is a rotation vector (world frame, rad) applied to
  the arm's nominal tool orientation, ``R_d = exp(r max_tilt) R_nominal``.
- ``target_mode="delta"``: ``p`` times ``max_position_step`` (m) and ``r`` times
  ``max_rotation_step`` (rad) move the current set-point; the result is clipped to the
  workspace box and to ``max_tilt`` from the nominal orientation.
- ``tool``: the tool command; for the Panda hand -1 closes and +1 opens the fingers, for
  the Dremel a positive value runs the spindle, the pad ignores it.

With an :class:`~telecoop_envs.teleop.impedance_actions.ImpedanceActionMap`
(``action_mode="via_point_impedance"``) each arm's 7 entries are followed by 12 more: a
stiffness and a damping ratio per axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from controllers.compiled import kernel
from controllers.so3 import clip_tilt_into, matmul3_into, orientation_error, rotvec_to_matrix_into
from telecoop_envs.teleop.impedance_actions import IMPEDANCE_ACTION_SIZE, ImpedanceActionMap

ARM_ACTION_SIZE = 7
TARGET_MODES = ("absolute", "delta")


@dataclass(frozen=True)
class WorkspaceBounds:
    """Axis-aligned box of allowed TCP set-points, world frame, m."""

    low: tuple[float, float, float]
    high: tuple[float, float, float]

    def __post_init__(self) -> None:
        low, high = np.asarray(self.low, dtype=np.float64), np.asarray(self.high, dtype=np.float64)
        if low.shape != (3,) or high.shape != (3,) or not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
            raise ValueError(f"WorkspaceBounds needs finite 3-vectors, got low={self.low}, high={self.high}")
        if np.any(high <= low):
            raise ValueError(f"WorkspaceBounds needs high > low on every axis, got low={self.low}, high={self.high}")

    def clip(self, position: np.ndarray) -> np.ndarray:
        return np.clip(position, self.low, self.high)


@dataclass(frozen=True)
class ViaPointActionConfig:
    """Scaling of the normalised via-point action.

    Attributes:
        target_mode: "absolute" or "delta".
        max_tilt: largest orientation offset from the nominal tool orientation, rad.
        max_position_step: largest set-point move per action in delta mode, m.
        max_rotation_step: largest set-point rotation per action in delta mode, rad.
    """

    target_mode: str = "absolute"
    max_tilt: float = 0.6
    max_position_step: float = 0.05
    max_rotation_step: float = 0.15

    def __post_init__(self) -> None:
        if self.target_mode not in TARGET_MODES:
            raise ValueError(f"unknown target_mode {self.target_mode!r}; choose one of {TARGET_MODES}")
        for name in ("max_tilt", "max_position_step", "max_rotation_step"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"ViaPointActionConfig.{name} must be finite and > 0, got {value}")
        if self.max_tilt >= np.pi:
            raise ValueError(f"ViaPointActionConfig.max_tilt must be < pi rad, got {self.max_tilt}")


def clip_rotvec(rotvec: np.ndarray, max_norm: float) -> np.ndarray:
    """``rotvec`` scaled down to at most ``max_norm`` (rad)."""
    norm = float(np.linalg.norm(rotvec))
    return rotvec if norm <= max_norm else rotvec * (max_norm / norm)


@kernel
def decode_set_points(
    action: np.ndarray, goal_position: np.ndarray, goal_rotation: np.ndarray, low: np.ndarray, high: np.ndarray,
    nominal: np.ndarray, absolute: bool, max_tilt: float, max_position_step: float, max_rotation_step: float,
    position: np.ndarray, rotation: np.ndarray, scratch: np.ndarray,
) -> None:  # fmt: skip
    """Per arm ``i``, the set-point the clipped action row ``action[i]`` asks for (module
    docstring) into ``position[i]`` (m) and ``rotation[i]`` (3, 3), world frame; ``low``,
    ``high`` (n, 3) are the workspace boxes, ``nominal`` (n, 3, 3) the nominal tool
    orientations and ``scratch`` (2, 3, 3) holds intermediate rotations. Plain arithmetic
    in a fixed order (no BLAS), so every CPU decodes the same set-points."""
    turn, moved = scratch[0], scratch[1]
    rotvec = np.empty(3)
    for i in range(action.shape[0]):
        if absolute:  # R_d = exp(r max_tilt) R_nominal
            for k in range(3):
                position[i, k] = low[i, k] + 0.5 * (action[i, k] + 1.0) * (high[i, k] - low[i, k])
                rotvec[k] = action[i, 3 + k] * max_tilt
            rotvec_to_matrix_into(rotvec, turn)
            matmul3_into(turn, nominal[i], rotation[i])
        else:  # the set-point moved, then clipped to the box and to max_tilt from the nominal
            for k in range(3):
                position[i, k] = min(max(goal_position[i, k] + action[i, k] * max_position_step, low[i, k]), high[i, k])
                rotvec[k] = action[i, 3 + k] * max_rotation_step
            rotvec_to_matrix_into(rotvec, turn)
            matmul3_into(turn, goal_rotation[i], moved)
            clip_tilt_into(moved, nominal[i], max_tilt, rotation[i])


class ViaPointActionMap:
    """Decodes (and, for scripted operators, encodes) normalised via-point actions."""

    def __init__(
        self,
        config: ViaPointActionConfig,
        workspaces: tuple[WorkspaceBounds, ...],
        nominal_rotations: np.ndarray,
        impedance: ImpedanceActionMap | None = None,
    ) -> None:
        self.config = config
        self.workspaces = workspaces
        self.n_arms = len(workspaces)
        self.nominal_rotations = np.ascontiguousarray(nominal_rotations, dtype=np.float64)
        self._low = np.array([box.low for box in workspaces], dtype=np.float64)
        self._high = np.array([box.high for box in workspaces], dtype=np.float64)
        self._scratch = np.empty((2, 3, 3))  # decode_set_points' rotation scratch
        self.impedance = impedance
        self.arm_size = ARM_ACTION_SIZE + (IMPEDANCE_ACTION_SIZE if impedance is not None else 0)
        self.space = gym.spaces.Box(-1.0, 1.0, shape=(self.n_arms * self.arm_size,), dtype=np.float32)

    def _rotation_offset(self, rotation: np.ndarray, arm: int) -> np.ndarray:
        """World-frame rotation vector of ``rotation`` relative to the nominal, rad."""
        return orientation_error(rotation, self.nominal_rotations[arm])

    def decode(self, action: np.ndarray, goal_position: np.ndarray, goal_rotation: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Set-points (n_arms, 3) m, (n_arms, 3, 3) and tool commands (n_arms,) in [-1, 1].

        ``action`` must already be validated (shape, finite); it is clipped to [-1, 1].
        """
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0).reshape(self.n_arms, self.arm_size)
        cfg = self.config
        position = np.empty((self.n_arms, 3))
        rotation = np.empty((self.n_arms, 3, 3))
        decode_set_points(
            a, np.ascontiguousarray(goal_position, dtype=np.float64), np.ascontiguousarray(goal_rotation, dtype=np.float64),
            self._low, self._high, self.nominal_rotations, cfg.target_mode == "absolute", cfg.max_tilt, cfg.max_position_step,
            cfg.max_rotation_step, position, rotation, self._scratch,
        )  # fmt: skip
        return position, rotation, a[:, 6].copy()

    def decode_impedance(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Stiffness (n_arms, 6) and damping ratio (n_arms, 6) of a via-point-impedance action."""
        if self.impedance is None:
            raise ValueError("this action space has no impedance entries (action_mode='via_point')")
        return self.impedance.decode(np.asarray(action, dtype=np.float64).reshape(self.n_arms, self.arm_size)[:, ARM_ACTION_SIZE:])

    def encode(
        self,
        position: np.ndarray,
        rotation: np.ndarray,
        tool: np.ndarray,
        goal_position: np.ndarray | None = None,
        goal_rotation: np.ndarray | None = None,
        stiffness: np.ndarray | None = None,
        damping_ratio: np.ndarray | None = None,
    ) -> np.ndarray:
        """The action that asks for the given set-points (the inverse of :meth:`decode`).

        In delta mode the current set-points ``goal_position``/``goal_rotation`` are needed;
        a move larger than one step is clipped to one step toward the target. With
        impedance entries, ``stiffness`` and ``damping_ratio`` (n_arms, 6) fill them; left
        out, they ask for the range's middle.
        """
        cfg = self.config
        action = np.empty((self.n_arms, self.arm_size))
        for i, box in enumerate(self.workspaces):
            low, high = np.asarray(box.low), np.asarray(box.high)
            if cfg.target_mode == "absolute":
                action[i, :3] = 2.0 * (np.asarray(position[i]) - low) / (high - low) - 1.0
                action[i, 3:6] = self._rotation_offset(rotation[i], i) / cfg.max_tilt
            else:
                if goal_position is None or goal_rotation is None:
                    raise ValueError("delta-mode encoding needs the current set-points")
                action[i, :3] = (np.asarray(position[i]) - goal_position[i]) / cfg.max_position_step
                step = orientation_error(rotation[i], goal_rotation[i]) / cfg.max_rotation_step
                action[i, 3:6] = clip_rotvec(step, 1.0)
            action[i, 6] = tool[i]
        if self.impedance is not None:
            if stiffness is None or damping_ratio is None:
                action[:, ARM_ACTION_SIZE:] = self.impedance.neutral(self.n_arms)
            else:
                action[:, ARM_ACTION_SIZE:] = self.impedance.encode(stiffness, damping_ratio)
        return np.clip(action, -1.0, 1.0).astype(np.float32).ravel()
