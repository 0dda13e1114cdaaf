"""Drilling a pattern of holes (the paper's Exp. 1-4): DrillWood, DrillPLA, DrillCarton.

The left arm holds the Dremel; the right arm's rubber pad secures the workpiece, a free
box on the table (``fixture="pad"``), or the workpiece is clamped to the table and the
right arm stays clear (``fixture="clamp"``, the paper's Exp. 1). The operator drives both
arms with via-points; the left arm's tool command runs the spindle (> 0).

A task is a sequence of targets from a fixed pattern of hole locations on the top face
(workpiece frame, below). Each target is to be drilled ``target_depth`` deep along the
face normal within ``lateral_tolerance``; a target is done once its hole is that deep and
the bit is back out of the hole, and the episode terminates when every target is done.

Reward per step, the sum of four terms reported in ``info`` (weights are kwargs):

- ``reward_depth = depth_reward_weight * depth gained at the target this step`` (m),
  counted in full within the lateral tolerance and fading to 0 at three times it;
- ``reward_lateral = -lateral_cost_weight * lateral error`` (m) of the hole (or of the bit
  before a hole exists) to the target;
- ``reward_thrust = -thrust_cost_weight * (peak thrust - excessive_thrust)`` (N) when the
  step's peak thrust exceeds ``excessive_thrust``;
- ``reward_tilt = -tilt_cost_weight * tilt`` (rad) of the bit axis from the face normal,
  while the bit touches the part.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from controllers.so3 import matrix_to_rotvec
from controllers.validation import checked_positive
from telecoop_envs.core.observations import ObservationField
from telecoop_envs.core.scene import TABLE_TOP_HEIGHT, ArmHandles, SceneConfig, add_tracking_camera
from telecoop_envs.env import TeleCoopEnv
from telecoop_envs.physics.drilling_model import DrillBit, DrillingModel, DrillingState, Hole
from telecoop_envs.physics.materials import DrillingMaterial
from telecoop_envs.physics.materials import material as material_preset
from telecoop_envs.physics.workpiece import (
    WORKPIECE_BODY,
    HoleMarkers,
    WorkpiecePlacement,
    add_workpiece,
)
from telecoop_envs.teleop.via_point_actions import WorkspaceBounds

DRILL_ARM, SECURE_ARM = 0, 1  # left holds the Dremel, right the pad
WORKPIECE_CENTRE_XY = (0.50, 0.0)  # m, world: between the arms, 0.5 m in front of them
# Hole pattern on the top face (workpiece frame, m): a 2 x 3 grid on the drill arm's half,
# 40 mm and 25 mm pitch; the pad secures the other half at SECURE_POINT.
HOLE_PATTERN = ((-0.02, 0.03), (0.02, 0.03), (-0.02, 0.055), (0.02, 0.055), (-0.02, 0.08), (0.02, 0.08))
SECURE_POINT = (0.0, -0.05)
MAX_HOLES = 8
# Set-points may lie this far under the table top: a set-point inside the material is how
# an impedance-controlled arm is told to push (the thrust grows with the offset).
SETPOINT_BELOW_TABLE = 0.05  # m

CAPTURE_FACTOR = 3.0  # a hole within this many tolerances of the target counts (fading)
REACH_CAP = 0.3  # m: v1's reach potential counts the bit tip's distance to the target up to this
RETRACT_CLEARANCE = 0.005  # m above the face: the bit is out

# World position of the ``workpiece`` camera, m: in front of the table, to the right, looking at the workpiece.
WORKPIECE_CAMERA_POSITION = (1.15, -0.25, TABLE_TOP_HEIGHT + 0.75)


@dataclass(frozen=True)
class DrillingTaskState:
    """The task's state beyond the joints: the holes, the workpiece start, the targets."""

    drilling: DrillingState
    targets: tuple[int, ...]
    target_index: int
    done: tuple[tuple[float, float, float], ...]  # (depth, error x, error y) of each finished target, m
    workpiece_start: np.ndarray


@dataclass(frozen=True)
class DrillingFacts:
    """What the drilling operator knows of its task (:class:`OperatorView.task`).

    Attributes:
        drill_arm, secure_arm: indices of the arm with the Dremel and of the pad arm.
        fixture: "pad" (the pad arm secures the free workpiece) or "clamp".
        secure_point: where the pad presses, (x, y) on the top face, workpiece frame, m.
        top_face_height: height of the top face above the workpiece origin, m.
    """

    drill_arm: int
    secure_arm: int
    fixture: str
    secure_point: tuple[float, float]
    top_face_height: float


class DrillingEnv(TeleCoopEnv):
    """Drill holes at pattern points of a workpiece.

    Description
        A workpiece of ``material`` (pine, PLA or a carton box; :mod:`telecoop_envs.physics.materials`)
        lies on the table in front of the arms. The left arm holds a Dremel-like rotary tool
        (0.77 kg, bit tip 0.265 m past the flange), the right arm a rubber pad that presses
        the free workpiece onto the table (``fixture="pad"``, Exp. 2-4), or the workpiece is
        clamped and the pad arm stays clear (``fixture="clamp"``, Exp. 1). The bit cuts
        through :class:`telecoop_envs.physics.DrillingModel` (thrust and torque from the
        feed, the flute's resistance, the bit's walk), a tick model in the 1 kHz loop.
        Each episode drills ``targets`` points of a fixed pattern on the top face, in turn.

    Action Space
        The base env's (``action_mode``): via-points for both arms, 14 numbers in [-1, 1]
        (``[px, py, pz, rx, ry, rz, tool]`` per arm, left first); each arm's box is its
        half of the workpiece, from 5 cm under the top face (a set-point inside the part
        is how an impedance-controlled arm pushes) to 30 cm above. The left arm's ``tool``
        runs the spindle when > 0. Haptic and shared modes as in the base env.

    Observation Space
        The 66 robot entries (per arm: joints, TCP pose, set-point, flange wrench, tool
        command) plus ``target_pos`` (3, world), ``target_axis`` (3, inward face normal),
        ``target_depth`` (1), ``hole_entry`` and ``hole_axis`` (3 + 3, workpiece frame,
        zeros before the hole exists), ``hole_depth``, ``bit_in_hole`` (1 each),
        ``workpiece_pos`` (3, world), ``workpiece_rot`` (3, rotation vector from the reset
        pose) and ``targets_left`` (1): 88 floats, SI units.

    Rewards
        v1 (``reward_type="dense"``), staged, each term in ``info``: ``reward_reach``, the
        rise of ``-reach_reward_weight`` times the bit tip's distance to the target point
        (capped at 0.3 m; each finished target counts as reached): about +3 for a 0.3 m
        approach; ``reward_depth``, the rise of ``depth_reward_weight`` times the target
        hole's depth (capped at ``target_depth``; in full within ``lateral_tolerance`` of
        the target, fading to 0 at three times it; each finished target counts in full): +10
        for a 10 mm hole; ``reward_thrust`` (``-thrust_cost_weight`` per N of peak thrust
        above ``excessive_thrust``, per step); ``reward_tilt`` (``-tilt_cost_weight`` per
        rad of tool tilt while the bit touches the part, per step); ``reward_success``
        (``success_bonus`` on the step a target is done within ``lateral_tolerance``). The
        reach and depth terms are potential differences (Ng, Harada and Russell 1999): an
        episode's sum of them is what it achieved, whatever its length, and holding still or
        hovering at the mark earns nothing. ``reward_type="sparse"``: ``reward_success``
        alone. v0 (``reward_type="v0"``): ``reward_depth`` as the depth gained at the target
        per step, ``reward_lateral`` (``-lateral_cost_weight`` per m of the hole's, or before
        it exists the bit's, lateral error, per step), ``reward_thrust`` and
        ``reward_tilt``.

    Starting State
        The home posture plus uniform joint noise of ``reset_noise_scale``; the targets
        drawn from the pattern without repetition (``np_random``), or the given ones.

    Episode End
        Terminated when every target is done (its hole ``target_depth`` deep and the bit
        back out); ``info["is_success"]`` when each hole is within ``lateral_tolerance`` of
        its target. Truncated by the time limit (250 steps, 25 s, per registered env: raise
        ``max_episode_steps`` for more targets) or a divergence (``info["diverged"]``).

    Arguments
        Below; the registered ids set ``material`` (DrillWood: "wood", DrillPLA: "pla",
        DrillCarton: "carton"; DrillCarton-v1 also ``target_depth=0.003``, through its
        wall).

    Version History
        v1: the staged reward above and ``reward_type="sparse"``; DrillCarton-v1 drills
        through the 3 mm wall (v0's 10 mm target could never be reached: the hole stops at
        the wall); the target hole is the deepest within the capture radius (0.21.0, v0
        too: a dimple where the bit bounced is not the hole drilled beside it).
        v0: first version.

    Args:
        material: "wood", "pla", "carton" or a :class:`DrillingMaterial`.
        fixture: "pad" (free workpiece secured by the right arm) or "clamp".
        targets: number of pattern points per episode (drawn without repetition from
            ``np_random``), or an explicit sequence of pattern indices.
        target_depth: hole depth to reach, m.
        lateral_tolerance: largest hole position error for success, m.
        spindle_speed_rpm: Dremel speed, rpm.
        depth_reward_weight: reward per m of depth gained at the target (1 per mm).
        lateral_cost_weight: cost per m of lateral hole error, per step (0.1 at 1 mm).
        thrust_cost_weight: cost per N of peak thrust above ``excessive_thrust``, per step.
        excessive_thrust: thrust that starts to cost, N (above the FIC's 17.5 N saturation:
            more risks the bit and the part).
        tilt_cost_weight: cost per rad of tool tilt while the bit touches the part, per step.
        reach_reward_weight: v1's reward per m the bit tip comes closer to the target.
        success_bonus: v1's reward for each target done within the lateral tolerance.
        slope: tilt of the workpiece about the world y axis on a wedge support, rad
            (within +-0.35); 0: flat on the table.
        **kwargs: :class:`TeleCoopEnv` arguments.
    """

    default_camera = "workpiece"

    def __init__(
        self,
        material: str | DrillingMaterial = "wood",
        fixture: str = "pad",
        targets: int | Sequence[int] = 1,
        target_depth: float = 0.010,
        lateral_tolerance: float = 0.002,
        spindle_speed_rpm: float = 10_000.0,
        depth_reward_weight: float = 1000.0,
        lateral_cost_weight: float = 100.0,
        thrust_cost_weight: float = 0.05,
        excessive_thrust: float = 20.0,
        tilt_cost_weight: float = 1.0,
        reach_reward_weight: float = 10.0,
        success_bonus: float = 10.0,
        slope: float = 0.0,
        **kwargs: Any,
    ) -> None:
        self.reach_reward_weight = checked_positive("reach_reward_weight", reach_reward_weight, allow_zero=True)
        self.success_bonus = checked_positive("success_bonus", success_bonus, allow_zero=True)
        self.material = material if isinstance(material, DrillingMaterial) else material_preset(material)
        self.placement = WorkpiecePlacement(WORKPIECE_CENTRE_XY, fixture, HOLE_PATTERN, MAX_HOLES, slope=slope)
        self._target_spec = _validated_targets(targets)
        if not (np.isfinite(target_depth) and target_depth > 0.0):
            raise ValueError(f"target_depth must be > 0 m, got {target_depth}")
        if not (np.isfinite(lateral_tolerance) and lateral_tolerance > 0.0):
            raise ValueError(f"lateral_tolerance must be > 0 m, got {lateral_tolerance}")
        self.target_depth = float(target_depth)
        self.lateral_tolerance = float(lateral_tolerance)
        self.depth_reward_weight = checked_positive("depth_reward_weight", depth_reward_weight, allow_zero=True)
        self.lateral_cost_weight = checked_positive("lateral_cost_weight", lateral_cost_weight, allow_zero=True)
        self.thrust_cost_weight = checked_positive("thrust_cost_weight", thrust_cost_weight, allow_zero=True)
        self.excessive_thrust = checked_positive("excessive_thrust", excessive_thrust, allow_zero=True)
        self.tilt_cost_weight = checked_positive("tilt_cost_weight", tilt_cost_weight, allow_zero=True)
        super().__init__(**kwargs)
        bit_geom = self.model.geom("left/tool/bit")
        self.bit = DrillBit(
            radius=float(bit_geom.size[0]), length=2.0 * float(bit_geom.size[1]), spindle_speed_rpm=float(spindle_speed_rpm)
        )
        drill = self.arms[DRILL_ARM]
        self.drilling = DrillingModel(
            self.model,
            self.data,
            material=self.material,
            bit=self.bit,
            tool_body=drill.tool_body,
            workpiece_body=self.model.body(WORKPIECE_BODY).id,
            tip_site=drill.tcp_site,
            max_holes=MAX_HOLES,
        )
        self.add_tick_model(self.drilling)
        limit = min(self.bit.length, self.material.geometry.drillable_thickness)
        if self.target_depth > limit and self.material.geometry.wall_thickness is None:
            raise ValueError(f"target_depth {self.target_depth} m exceeds what the bit can drill here ({limit} m)")
        self.workpiece_body = self.model.body(WORKPIECE_BODY).id
        self._hole_markers = HoleMarkers(self.model, MAX_HOLES, self.bit.radius)
        self._workpiece_start = np.zeros(7)
        self.targets: tuple[int, ...] = ()
        self.target_index = 0
        self._done: list[tuple[float, float, float]] = []
        self._last_target_depth = 0.0
        self._depth_gain = 0.0
        self._finished_now = False  # a target was done at this step

    # ------------------------------------------------------------------ scene
    def scene_config(self) -> SceneConfig:
        def workpiece(spec: mujoco.MjSpec) -> None:
            add_workpiece(spec, self.material, self.placement, TABLE_TOP_HEIGHT)
            add_tracking_camera(spec, "workpiece", WORKPIECE_CAMERA_POSITION, WORKPIECE_BODY)

        return SceneConfig(tools={"left": "dremel", "right": "pad"}, props=(workpiece,))

    def arm_workspace(self, arm: ArmHandles) -> WorkspaceBounds:
        """A box over the workpiece: the drill arm's half (+y) or the pad arm's half (-y),
        from ``SETPOINT_BELOW_TABLE`` under the table top (pushing set-points) to 30 cm above."""
        x, y = WORKPIECE_CENTRE_XY
        y_range = (y - 0.02, y + 0.16) if arm.name == "left" else (y - 0.16, y + 0.02)
        return WorkspaceBounds(
            low=(x - 0.12, y_range[0], TABLE_TOP_HEIGHT - SETPOINT_BELOW_TABLE),
            high=(x + 0.12, y_range[1], TABLE_TOP_HEIGHT + 0.30),
        )

    # ------------------------------------------------------------------ episode
    def initialize_episode(self) -> None:
        self.drilling.reset()
        if isinstance(self._target_spec, int):
            picks = self.np_random.choice(len(HOLE_PATTERN), size=self._target_spec, replace=False)
            self.targets = tuple(int(i) for i in picks)
        else:
            self.targets = self._target_spec
        self.target_index = 0
        self._done = []
        self._workpiece_start = self._workpiece_pose()
        self._last_target_depth = 0.0
        self._depth_gain = 0.0
        self._finished_now = False
        self._sync_markers()

    def get_task_state(self) -> DrillingTaskState:
        return DrillingTaskState(
            drilling=self.drilling.snapshot(),
            targets=self.targets,
            target_index=self.target_index,
            done=tuple(self._done),
            workpiece_start=self._workpiece_start.copy(),
        )

    def set_task_state(self, state: DrillingTaskState) -> None:
        self.drilling.restore(state.drilling)
        self.targets = tuple(state.targets)
        self.target_index = int(state.target_index)
        self._done = list(state.done)
        self._workpiece_start = state.workpiece_start.copy()
        self._last_target_depth = self._target_hole_depth()
        self._sync_markers()

    def _sync_markers(self) -> None:
        self._hole_markers.show(self.drilling.hole_rows)

    def after_tool_command(self, arm: int, command: float) -> None:
        if arm == DRILL_ARM:
            self.drilling.spindle_on = command > 0.0

    def after_step(self) -> None:
        self._sync_markers()
        depth = self._target_hole_depth()
        self._finished_now = False
        if self.target_index < len(self.targets) and depth >= self.target_depth and self._bit_out():
            error_x, error_y = (float(e) for e in self.hole_position_error())
            self._done.append((depth, error_x, error_y))
            self._finished_now = math.hypot(error_x, error_y) <= self.lateral_tolerance
            self.target_index += 1
            depth = self._target_hole_depth()  # the next target's
            self._last_target_depth = depth
        self._depth_gain = max(0.0, depth - self._last_target_depth)
        self._last_target_depth = depth

    def operator_facts(self) -> DrillingFacts:
        return DrillingFacts(
            drill_arm=DRILL_ARM,
            secure_arm=SECURE_ARM,
            fixture=self.placement.fixture,
            secure_point=SECURE_POINT,
            top_face_height=self.drilling.top_height,
        )

    # ------------------------------------------------------------------ geometry readouts
    def _workpiece_pose(self) -> np.ndarray:
        d = self.data
        return np.concatenate([d.xpos[self.workpiece_body], d.xquat[self.workpiece_body]])

    def _workpiece_frame(self) -> tuple[np.ndarray, np.ndarray]:
        d = self.data
        return d.xpos[self.workpiece_body].copy(), d.xmat[self.workpiece_body].reshape(3, 3).copy()

    def _current_target(self) -> int:
        """Pattern index of the current target (the last one once all are done)."""
        return self.targets[min(self.target_index, len(self.targets) - 1)]

    def _target_xy(self) -> tuple[float, float]:
        """Current target's (x, y) on the top face, workpiece frame (m)."""
        return HOLE_PATTERN[self._current_target()]

    def target_point(self) -> np.ndarray:
        """Current target on the top face, workpiece frame (m)."""
        x, y = self._target_xy()
        return np.array([x, y, self.drilling.top_height])

    def target_hole(self) -> Hole | None:
        """The deepest hole within the capture radius of the current target, or None (a
        dimple where the bit bounced is not the hole it then drilled beside it)."""
        k = self.drilling.deepest_hole(self._target_xy(), CAPTURE_FACTOR * self.lateral_tolerance)
        return None if k < 0 else self.drilling.hole(k)

    def _target_hole_depth(self) -> float:
        hole = self.target_hole()
        return 0.0 if hole is None else hole.depth

    def _tip_local(self) -> np.ndarray:
        origin, R = self._workpiece_frame()
        position, _ = self.tool_pose(DRILL_ARM)
        return R.T @ (position - origin)

    def _bit_out(self) -> bool:
        return bool(self._tip_local()[2] > self.drilling.top_height + RETRACT_CLEARANCE)

    def hole_position_error(self) -> np.ndarray:
        """(x, y) error in the workpiece plane of the target hole's entry (or, before it
        exists, of the bit tip) to the target, m."""
        return self._hole_error(self.target_hole())

    def _hole_error(self, hole: Hole | None) -> np.ndarray:
        """:meth:`hole_position_error` given the target hole (:meth:`target_hole`)."""
        point = self._tip_local() if hole is None else hole.entry
        x, y = self._target_xy()
        return np.array([point[0] - x, point[1] - y])

    def tool_inclination(self) -> float:
        """Angle between the bit axis and the face's inward normal, rad."""
        _, R = self._workpiece_frame()
        _, tool = self.tool_pose(DRILL_ARM)
        return _angle_between_axes(R, tool)

    def thrust_and_lateral_force(self) -> tuple[float, float]:
        """From the drill arm's F/T sensor at the step's end (:meth:`step_wrench`, tool weight
        removed), N: the force along the bit axis pushing the tool back (thrust), and the
        magnitude of the rest."""
        _, tool = self.tool_pose(DRILL_ARM)
        axis = tool[:, 2]
        force = self.step_wrench(DRILL_ARM)[:3]
        thrust = float(-force @ axis)
        lateral = force + thrust * axis
        return thrust, math.sqrt(float(lateral @ lateral))

    def workpiece_displacement(self) -> tuple[float, float]:
        """Distance (m) and rotation (rad) of the workpiece from where the episode started."""
        pose = self._workpiece_pose()
        start = self._workpiece_start
        q = np.empty(4)
        mujoco.mju_negQuat(q, start[3:])
        relative = np.empty(4)
        mujoco.mju_mulQuat(relative, pose[3:], q)
        angle = 2.0 * np.arctan2(np.linalg.norm(relative[1:]), abs(relative[0]))
        return float(np.linalg.norm(pose[:3] - start[:3])), float(angle)

    # ------------------------------------------------------------------ observation
    def task_observation_fields(self) -> list[ObservationField]:
        return [
            ObservationField("target_pos", 3, "current target on the top face, world frame, m"),
            ObservationField("target_axis", 3, "drilling direction at the target (inward face normal), world frame"),
            ObservationField("target_depth", 1, "hole depth to reach, m"),
            ObservationField("hole_entry", 3, "entry of the hole at the target, workpiece frame, m (0 if none)"),
            ObservationField("hole_axis", 3, "axis of that hole into the material, workpiece frame (0 if none)"),
            ObservationField("hole_depth", 1, "depth of that hole along its axis, m"),
            ObservationField("bit_in_hole", 1, "1 while the bit is in a hole, else 0"),
            ObservationField("workpiece_pos", 3, "workpiece centre, world frame, m"),
            ObservationField("workpiece_rot", 3, "workpiece rotation vector from its pose at reset, world frame, rad"),
            ObservationField("targets_left", 1, "targets not yet done"),
        ]

    def task_observation(self) -> dict[str, np.ndarray]:
        origin, R = self._workpiece_frame()
        hole = self.target_hole()
        start = np.empty(9)
        mujoco.mju_quat2Mat(start, self._workpiece_start[3:])
        return {
            "target_pos": origin + R @ self.target_point(),
            "target_axis": -R[:, 2],
            "target_depth": np.array([self.target_depth]),
            "hole_entry": np.zeros(3) if hole is None else hole.entry,
            "hole_axis": np.zeros(3) if hole is None else hole.axis,
            "hole_depth": np.array([0.0 if hole is None else hole.depth]),
            "bit_in_hole": np.array([float(self.drilling.engaged_hole >= 0)]),
            "workpiece_pos": origin,
            "workpiece_rot": matrix_to_rotvec(R @ start.reshape(3, 3).T),
            "targets_left": np.array([float(len(self.targets) - self.target_index)]),
        }

    # ------------------------------------------------------------------ reward, end, info
    def _capture_weight(self, error: float) -> float:
        """1 for a hole within the lateral tolerance of the target, fading to 0 at
        ``CAPTURE_FACTOR`` tolerances (``error`` in m)."""
        return min(1.0, max(0.0, (CAPTURE_FACTOR - error / self.lateral_tolerance) / (CAPTURE_FACTOR - 1.0)))

    def stage_potentials(self) -> dict[str, float]:
        """v1's reach and depth potentials (:meth:`TeleCoopEnv.progress`): each finished
        target counts as reached and drilled in full."""
        done = min(self.target_index, len(self.targets))
        if done == len(self.targets):
            distance, depth = 0.0, 0.0
        else:
            origin, R = self._workpiece_frame()
            target = origin + R @ self.target_point()
            distance = min(REACH_CAP, float(np.linalg.norm(self.tool_pose(DRILL_ARM)[0] - target)))
            error = float(np.hypot(*self.hole_position_error()))
            depth = min(self._target_hole_depth(), self.target_depth) * self._capture_weight(error)
        return {
            "reach": self.reach_reward_weight * (done * REACH_CAP - distance),
            "depth": self.depth_reward_weight * (done * self.target_depth + depth),
        }

    def get_reward(self) -> tuple[float, dict[str, float]]:
        error_x, error_y = self.hole_position_error()
        error = math.sqrt(error_x * error_x + error_y * error_y)
        peak_thrust, in_contact = self.drilling.peak_thrust_and_contact()
        costs = {
            "reward_thrust": -self.thrust_cost_weight * max(0.0, peak_thrust - self.excessive_thrust),
            "reward_tilt": -self.tilt_cost_weight * self.tool_inclination() if in_contact else 0.0,
        }
        if self.reward_type != "v0":
            stages = {"reward_reach": self.progress("reach"), "reward_depth": self.progress("depth"), **costs}
            return self.staged_reward(stages, self.success_bonus * float(self._finished_now))
        terms = {
            "reward_depth": self.depth_reward_weight * self._depth_gain * self._capture_weight(error),
            "reward_lateral": -self.lateral_cost_weight * error,
            **costs,
        }
        reward = terms["reward_depth"] + terms["reward_lateral"] + terms["reward_thrust"] + terms["reward_tilt"]
        return reward, terms

    def should_terminate(self) -> bool:
        return self.target_index >= len(self.targets)

    def _is_success(self) -> bool:
        """Every target done, each hole within the lateral tolerance."""
        if self.target_index < len(self.targets):
            return False
        return all(np.hypot(ex, ey) <= self.lateral_tolerance for _, ex, ey in self._done)

    @property
    def finished_holes(self) -> tuple[tuple[float, float, float], ...]:
        """(depth, error x, error y) in m of each finished target, in order; errors in the
        workpiece plane from the target to the hole entry."""
        return tuple(self._done)

    def task_info(self) -> dict[str, Any]:
        hole = self.target_hole()
        error = self._hole_error(hole)
        thrust, lateral = self.thrust_and_lateral_force()
        distance, rotation = self.workpiece_displacement()
        return {
            "hole_error_x_mm": float(1e3 * error[0]),
            "hole_error_y_mm": float(1e3 * error[1]),
            "hole_depth": 0.0 if hole is None else hole.depth,
            "thrust": thrust,
            "lateral_force": lateral,
            "tool_inclination": self.tool_inclination(),
            "workpiece_displacement": distance,
            "workpiece_rotation": rotation,
            "drilling": self.drilling.step_statistics,
            "target_index": self.target_index,
            "hole_count": self.drilling.hole_count,
            "is_success": self._is_success(),
        }


def _angle_between_axes(workpiece_rotation: np.ndarray, tool_rotation: np.ndarray) -> float:
    """Angle (rad) between the tool's z axis (the bit) and the workpiece's -z (the face's
    inward normal), both rotation matrices in the world frame."""
    cosine = -float(workpiece_rotation[:, 2] @ tool_rotation[:, 2])
    return math.acos(min(1.0, max(-1.0, cosine)))


def _validated_targets(targets: int | Sequence[int]) -> int | tuple[int, ...]:
    n = len(HOLE_PATTERN)
    if isinstance(targets, int | np.integer):
        if not 1 <= targets <= n:
            raise ValueError(f"targets must be between 1 and {n} pattern points, got {targets}")
        return int(targets)
    picks = tuple(int(i) for i in targets)
    if not picks or any(not 0 <= i < n for i in picks):
        raise ValueError(f"targets must index the {n}-point hole pattern, got {targets}")
    return picks
