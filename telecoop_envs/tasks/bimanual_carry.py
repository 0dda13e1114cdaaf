"""The shared part of the two-arm carrying tasks (HumanHeldDrill, BoxLoading).

Both arms wear the rubber pad (``assets/tools/pad.xml``) turned sideways: each arm's
nominal tool orientation is its home orientation turned 90 deg about the world x axis, so
the pads face each other across the world y axis. An object stands on the table between
the arms; the operator squeezes it between the pads (set-points inside the object push
it with the controller's force, as for drilling), lifts, carries and puts it back.
Friction between rubber and the object's faces holds it: with the pad's 0.85 and the
FIC's 17.5 N saturation the two pads carry up to 2 x 0.85 x 17.5 N = 29.8 N of weight and
push, so a task's load is checked against that at construction.

This module owns what the tasks share: the scene (pads, the object as a free body),
the set-point boxes, the grip readouts (squeeze force per pad from MuJoCo's contact
forces, slip of each pad over the object since the grasp, lift), the drop check, and the
observation fields of the object. A drop (the object falls with no pad touching it)
terminates the episode: the object is on the floor or the table and the task cannot go
on; ``info["failure"]`` says so.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from controllers.so3 import matrix_to_rotvec, rotvec_to_matrix
from controllers.validation import checked_positive
from telecoop_envs.core.observations import ObservationField
from telecoop_envs.core.scene import TABLE_TOP_HEIGHT, ArmHandles, SceneConfig, add_tracking_camera
from telecoop_envs.env import TeleCoopEnv
from telecoop_envs.teleop.via_point_actions import WorkspaceBounds

OBJECT_BODY = "object/body"
OBJECT_START_XY = (0.50, 0.0)  # m, world: between the arms
PAD_FRICTION = 0.85  # rubber pad (assets/tools/pad.xml); MuJoCo takes the larger of the two surfaces'
GRASP_FORCE = 1.0  # N of normal force per pad that counts as holding
LIFT_CLEARANCE = 0.01  # m of the object's bottom above the table: lifted
DROP_SPEED = 0.2  # m/s downward with no pad touching: falling
DROP_CLEARANCE = 0.005  # m above the table: not resting on it
REACH_CAP = 0.3  # m: v1's reach potential counts each pad's distance to its face up to this

# World position of the ``object`` camera, m: in front of the table, to the right, looking at the object.
OBJECT_CAMERA_POSITION = (1.5, -0.6, TABLE_TOP_HEIGHT + 0.7)


@dataclass(frozen=True)
class CarriedObject:
    """A box carried between the pads, SI units.

    Attributes:
        name: what it is.
        size: full extents (x, y, z), m; the pads squeeze its +-y faces.
        mass: kg (the empty box, for an open one).
        friction: Coulomb friction of its faces.
        wall_thickness: for an open-top box, its walls' thickness, m; None for a solid block.
        rgba: colour.
    """

    name: str
    size: tuple[float, float, float]
    mass: float
    friction: float
    wall_thickness: float | None = None
    rgba: tuple[float, float, float, float] = (0.7, 0.55, 0.35, 1.0)

    def __post_init__(self) -> None:
        if len(self.size) != 3 or not all(np.isfinite(s) and s > 0.0 for s in self.size):
            raise ValueError(f"CarriedObject.size must be three positive lengths in m, got {self.size}")
        if not (np.isfinite(self.mass) and self.mass > 0.0):
            raise ValueError(f"CarriedObject.mass must be > 0 kg, got {self.mass}")
        if self.wall_thickness is not None and not 0.0 < self.wall_thickness < 0.5 * min(self.size):
            raise ValueError(f"CarriedObject.wall_thickness must be in (0, half the smallest extent), got {self.wall_thickness}")

    @property
    def floor_height(self) -> float:
        """Top of the floor inside (open box) or the top face (block), object frame z, m."""
        hz = 0.5 * self.size[2]
        return -hz + self.wall_thickness if self.wall_thickness is not None else hz


def add_carried_object(spec: mujoco.MjSpec, obj: CarriedObject) -> None:
    """The object as a free body standing on the table at ``OBJECT_START_XY``."""
    hx, hy, hz = (0.5 * s for s in obj.size)
    body = spec.worldbody.add_body(name=OBJECT_BODY, pos=[*OBJECT_START_XY, TABLE_TOP_HEIGHT + hz])
    body.add_freejoint(name="object/free")
    common = {"type": mujoco.mjtGeom.mjGEOM_BOX, "rgba": list(obj.rgba), "friction": [obj.friction, 0.005, 0.0001]}
    if obj.wall_thickness is None:
        parts = {"solid": ([0.0, 0.0, 0.0], [hx, hy, hz])}
    else:
        t = 0.5 * obj.wall_thickness
        parts = {
            "bottom": ([0.0, 0.0, -hz + t], [hx, hy, t]),
            "front": ([hx - t, 0.0, t], [t, hy, hz - t]),
            "back": ([-hx + t, 0.0, t], [t, hy, hz - t]),
            "side_left": ([0.0, hy - t, t], [hx - 2 * t, t, hz - t]),
            "side_right": ([0.0, -hy + t, t], [hx - 2 * t, t, hz - t]),
        }
    volumes = {name: 8.0 * float(np.prod(size)) for name, (_, size) in parts.items()}
    density = obj.mass / sum(volumes.values())
    for name, (pos, size) in parts.items():
        body.add_geom(name=f"object/{name}", pos=pos, size=size, density=density, **common)


@dataclass(frozen=True)
class CarryFacts:
    """What a carrying operator knows of its task: the object's size (m), where it
    started and where the co-worker takes it (world, m), and the observation field that
    turns 1 when the co-worker is done with it (the operator then carries it back)."""

    object_size: tuple[float, float, float]
    start_position: tuple[float, float, float]
    present_position: tuple[float, float, float]
    coworker_done_field: str


class BimanualCarryEnv(TeleCoopEnv):
    """Base of the carrying tasks: pads, the object, grip readouts and the drop check.

    A task subclass sets the class attributes ``carried`` (a :class:`CarriedObject`),
    ``present_position`` (world, m) and ``coworker_done_field`` (a field of its
    observation that turns 1 when the co-worker is done), adds its co-worker, and builds
    its reward from :meth:`carry_stage_potentials` (v1) or :meth:`position_reward` (v0)
    and :meth:`grip_info`.

    The v1 stages (potentials, :meth:`TeleCoopEnv.progress`): *reach*, ``-reach_reward_weight``
    times the pads' summed distance to the faces they squeeze (each capped at 0.3 m; done
    once the object is held or has been lifted); *squeeze*, ``squeeze_reward_weight``
    times each pad's normal force over what holds the object with a 50 % margin (``1.5 m
    g / (2 mu)`` per pad), averaged and capped at 1 (done once the co-worker is); *carry*,
    ``-carry_reward_weight`` times the object's distance to its goal, the co-worker's
    point and then its start, the second leg counted after the first.

    Args:
        position_cost_weight: v0's reward per m of the object's distance to its goal, per step.
        drop_cost: reward lost on the step the object drops.
        reach_reward_weight: v1's reward per m the pads come closer to the object's faces.
        squeeze_reward_weight: v1's reward for squeezing the object fully.
        carry_reward_weight: v1's reward per m the object comes closer to its goal.
        success_bonus: v1's reward on the step the task succeeds.
        **kwargs: :class:`TeleCoopEnv` arguments.
    """

    carried: CarriedObject
    present_position: tuple[float, float, float]
    coworker_done_field: str

    default_camera = "object"

    def __init__(
        self,
        position_cost_weight: float = 1.0,
        drop_cost: float = 100.0,
        reach_reward_weight: float = 10.0,
        squeeze_reward_weight: float = 1.0,
        carry_reward_weight: float = 10.0,
        success_bonus: float = 10.0,
        **kwargs: Any,
    ) -> None:
        self.position_cost_weight = checked_positive("position_cost_weight", position_cost_weight, allow_zero=True)
        self.drop_cost = checked_positive("drop_cost", drop_cost, allow_zero=True)
        self.reach_reward_weight = checked_positive("reach_reward_weight", reach_reward_weight, allow_zero=True)
        self.squeeze_reward_weight = checked_positive("squeeze_reward_weight", squeeze_reward_weight, allow_zero=True)
        self.carry_reward_weight = checked_positive("carry_reward_weight", carry_reward_weight, allow_zero=True)
        self.success_bonus = checked_positive("success_bonus", success_bonus, allow_zero=True)
        super().__init__(**kwargs)
        self.object_body = self.model.body(OBJECT_BODY).id
        self._is_object_geom = self.model.geom_bodyid == self.object_body  # per geom id
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        self._corners = signs * 0.5 * np.asarray(self.carried.size)  # the object's corners, its frame, m
        self._pad_geoms = np.array([self.model.geom(f"{a.name}/tool/rubber").id for a in self.arms])
        self._grasp_points: np.ndarray | None = None  # pad TCPs in the object frame when the grasp began
        self.max_slip = 0.0
        self.lifted = False
        self.dropped = False
        self._squeeze = np.zeros(self.n_arms)
        self.start_position = np.array([*OBJECT_START_XY, TABLE_TOP_HEIGHT + 0.5 * self.carried.size[2]])

    # ------------------------------------------------------------------ scene
    def object_props(self) -> list:
        """Prop builders of the carried object (tasks add theirs after it)."""

        def carried(spec: mujoco.MjSpec) -> None:
            add_carried_object(spec, self.carried)
            add_tracking_camera(spec, "object", OBJECT_CAMERA_POSITION, OBJECT_BODY)

        return [carried]

    def scene_config(self) -> SceneConfig:
        return SceneConfig(tools={"left": "pad", "right": "pad"}, props=tuple(self.object_props()))

    def nominal_tool_rotation(self, arm: ArmHandles, home: np.ndarray) -> np.ndarray:
        """The pad turned to face the other arm: -y for the left arm, +y for the right."""
        angle = -0.5 * np.pi if arm.base_position[1] > 0.0 else 0.5 * np.pi
        return rotvec_to_matrix(np.array([angle, 0.0, 0.0])) @ home

    def arm_workspace(self, arm: ArmHandles) -> WorkspaceBounds:
        """In front of the arms, from the table top to 45 cm above it; across the middle by
        15 cm (squeezing set-points lie inside the object)."""
        x, y = OBJECT_START_XY
        y_range = (y - 0.15, y + 0.30) if arm.base_position[1] > 0.0 else (y - 0.30, y + 0.15)
        return WorkspaceBounds(low=(x - 0.20, y_range[0], TABLE_TOP_HEIGHT), high=(x + 0.25, y_range[1], TABLE_TOP_HEIGHT + 0.45))

    # ------------------------------------------------------------------ episode
    def initialize_episode(self) -> None:
        self._grasp_points = None
        self.max_slip = 0.0
        self.lifted = False
        self.dropped = False
        self._squeeze[:] = 0.0
        self.start_position = self.object_pose()[0]

    def get_task_state(self) -> dict[str, Any]:
        return {
            "grasp_points": None if self._grasp_points is None else self._grasp_points.copy(),
            "max_slip": self.max_slip, "lifted": self.lifted, "dropped": self.dropped, "start": self.start_position.copy(),
        }  # fmt: skip

    def set_task_state(self, state: dict[str, Any]) -> None:
        self._grasp_points = None if state["grasp_points"] is None else state["grasp_points"].copy()
        self.max_slip, self.lifted, self.dropped = state["max_slip"], state["lifted"], state["dropped"]
        self.start_position = state["start"].copy()

    def after_step(self) -> None:
        """Update the grip readouts and the drop check."""
        self._squeeze = self.squeeze_forces()
        position, R = self.object_pose()
        pads = np.stack([self.tool_pose(i)[0] for i in range(self.n_arms)])
        holding = bool(np.all(self._squeeze > GRASP_FORCE))
        if holding and self._grasp_points is None:
            self._grasp_points = (pads - position) @ R
        elif not np.any(self._squeeze > GRASP_FORCE):
            self._grasp_points = None  # released: the next grasp is a new one
        if self._grasp_points is not None:
            slip = np.linalg.norm((pads - position) @ R - self._grasp_points, axis=1)
            self.max_slip = max(self.max_slip, float(slip.max()))
        clearance = self.object_clearance()
        self.lifted = self.lifted or clearance > LIFT_CLEARANCE
        falling = self.object_velocity()[2] < -DROP_SPEED and clearance > DROP_CLEARANCE
        if self.lifted and falling and not np.any(self._squeeze > 0.0):
            self.dropped = True

    def operator_facts(self) -> CarryFacts:
        return CarryFacts(
            object_size=tuple(float(s) for s in self.carried.size),  # type: ignore[arg-type]
            start_position=tuple(float(v) for v in self.start_position),  # type: ignore[arg-type]
            present_position=tuple(float(v) for v in self.present_position),  # type: ignore[arg-type]
            coworker_done_field=self.coworker_done_field,
        )

    # ------------------------------------------------------------------ readouts
    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Object centre (m) and rotation matrix, world frame."""
        return self.data.xpos[self.object_body].copy(), self.data.xmat[self.object_body].reshape(3, 3).copy()

    def object_velocity(self) -> np.ndarray:
        """Linear velocity of the object's centre of mass, world frame, m/s."""
        return self.data.cvel[self.object_body, 3:6].copy()

    def object_clearance(self) -> float:
        """Height of the object's lowest corner above the table top, m."""
        position, R = self.object_pose()
        return float(np.min(position[2] + self._corners @ R[2]) - TABLE_TOP_HEIGHT)

    def object_tilt(self) -> float:
        """Angle between the object's z axis and the world's, rad."""
        return float(np.arccos(np.clip(self.object_pose()[1][2, 2], -1.0, 1.0)))

    def squeeze_forces(self) -> np.ndarray:
        """Normal force of each arm's pad on the object, N (MuJoCo's contact forces)."""
        forces = np.zeros(self.n_arms)
        wrench = np.zeros(6)
        geoms = self.data.contact.geom  # (ncon, 2)
        on_object = self._is_object_geom[geoms].any(axis=1)
        for arm, pad in enumerate(self._pad_geoms):
            for i in np.flatnonzero(on_object & (geoms == pad).any(axis=1)):  # in contact order
                mujoco.mj_contactForce(self.model, self.data, int(i), wrench)
                forces[arm] += abs(wrench[0])
        return forces

    def carry_observation_fields(self) -> list[ObservationField]:
        return [
            ObservationField("object_pos", 3, "carried object's centre, world frame, m"),
            ObservationField("object_rot", 3, "its rotation vector, world frame, rad"),
            ObservationField("object_vel", 3, "its centre-of-mass velocity, world frame, m/s"),
            ObservationField("squeeze_force", 2, "normal force of each pad (left, right) on it, N"),
            ObservationField("present_pos", 3, "where the co-worker takes the object, world frame, m"),
            ObservationField("start_pos", 3, "where the object stood at reset, world frame, m"),
        ]

    def carry_observation(self) -> dict[str, np.ndarray]:
        position, R = self.object_pose()
        return {
            "object_pos": position,
            "object_rot": matrix_to_rotvec(R),
            "object_vel": self.object_velocity(),
            "squeeze_force": self._squeeze.copy(),
            "present_pos": np.asarray(self.present_position, dtype=np.float64),
            "start_pos": self.start_position,
        }

    def grip_info(self) -> dict[str, Any]:
        """The grip's readouts (SI) and, after a drop, ``failure``."""
        info: dict[str, Any] = {
            "squeeze_force": self._squeeze.copy(),
            "max_slip": self.max_slip,
            "object_clearance": self.object_clearance(),
            "object_tilt": self.object_tilt(),
            "lifted": self.lifted,
            "dropped": self.dropped,
        }
        if self.dropped:
            info["failure"] = "dropped: the object fell with no pad touching it (terminated)"
        return info

    def carry_tracking_errors(self) -> np.ndarray:
        """Per arm, the distance from the TCP to its desired position across the squeeze
        axis (world y left out: there the set-point lies inside the object by design), m."""
        reference = self.trajectory.evaluate(self.data.time)
        self.link.override_reference(reference)
        errors = np.empty(self.n_arms)
        for i in range(self.n_arms):
            error = reference.position[i] - self.tool_pose(i)[0]
            errors[i] = float(np.hypot(error[0], error[2]))
        return errors

    def position_reward(self, coworker_done: bool) -> float:
        """``-position_cost_weight * |object - goal|``, the goal the co-worker's point until
        the co-worker is done, then the start."""
        goal = self.start_position if coworker_done else np.asarray(self.present_position)
        return -self.position_cost_weight * float(np.linalg.norm(self.object_pose()[0] - goal))

    def carry_stage_potentials(self, coworker_done: bool) -> dict[str, float]:
        """v1's reach, squeeze and carry potentials (the class docstring), given whether the
        co-worker is done."""
        position, R = self.object_pose()
        held = bool(np.all(self._squeeze > GRASP_FORCE))
        reach = 0.0
        if not (held or self.lifted):
            half_width = 0.5 * self.carried.size[1]
            for i, arm in enumerate(self.arms):  # the left arm's pad squeezes the +y face
                face = position + (half_width if arm.base_position[1] > 0.0 else -half_width) * R[:, 1]
                reach += min(REACH_CAP, float(np.linalg.norm(self.tool_pose(i)[0] - face)))
        needed = 1.5 * self.carried.mass * float(np.linalg.norm(self.model.opt.gravity)) / (2.0 * PAD_FRICTION)
        squeeze = 1.0 if coworker_done else float(np.mean(np.minimum(1.0, self._squeeze / needed)))
        present = np.asarray(self.present_position)
        if coworker_done:
            carry = -float(np.linalg.norm(position - self.start_position))
        else:
            carry = -float(np.linalg.norm(position - present)) - float(np.linalg.norm(present - self.start_position))
        return {
            "reach": -self.reach_reward_weight * reach,
            "squeeze": self.squeeze_reward_weight * squeeze,
            "carry": self.carry_reward_weight * carry,
        }

    def carry_stage_rewards(self) -> dict[str, float]:
        """v1's stage terms of this step: the rise of each carry potential, and the drop."""
        return {
            "reward_reach": self.progress("reach"),
            "reward_squeeze": self.progress("squeeze"),
            "reward_carry": self.progress("carry"),
            "reward_drop": -self.drop_cost if self.dropped else 0.0,
        }

    def present_dwell(self, dwell: float, tolerance: float, speed: float) -> float:
        """Time the lifted object has now been within ``tolerance`` (m) of the co-worker's
        point and slower than ``speed`` (m/s), given the time so far ``dwell`` (s)."""
        position, _ = self.object_pose()
        near = np.linalg.norm(position - np.asarray(self.present_position)) < tolerance
        still = np.linalg.norm(self.object_velocity()) < speed
        return dwell + self.dt if (near and still and self.lifted) else 0.0

    def return_error(self) -> float:
        """Distance of the object from where it started, m."""
        return float(np.linalg.norm(self.object_pose()[0] - self.start_position))

    def released(self) -> bool:
        """No pad touches the object."""
        return not np.any(self._squeeze > 0.0)
