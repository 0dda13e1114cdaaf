"""ViaPointReach: both arms track random synchronous via-points in free space.

Every ``target_period`` seconds a new target pose is drawn for each arm (uniformly in a
dexterous box inside its workspace, orientation within ``max_target_tilt`` of the
nominal), both at the same instant. The operator sees the targets and issues
via-points. A task for tracking comparisons (FIC vs IC) and for RL sanity checks.

Reward per step, the sum of the terms reported in ``info``:

- ``reward_position = -position_cost_weight * sum over arms of |p_target - p_TCP|`` (m);
- ``reward_rotation = -rotation_cost_weight * sum over arms of angle(R_target R_TCP^T)``
  (rad); the default 0.1 per rad makes 0.1 rad (5.7 deg) cost as much as 1 cm;
- ``reward_success = success_bonus`` on the step both arms first reach the current target
  (v1; the sparse reward is this term alone);
- with ``placing_weight > 0`` (dense v1 only; 0 by default), ``reward_placing``: the rise
  over the step of the potential ``-placing_weight`` times the position and rotation cost
  above read at the set-points instead of the TCPs, potential-based shaping (Ng, Harada
  and Russell 1999) that pays for placing a set-point on its target as soon as it is
  placed, before the arm arrives;
- with ``setpoint_cost_weight > 0`` (dense v1 only; 0 by default), ``reward_setpoint =
  -setpoint_cost_weight`` times that cost at the set-points, every step.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers.so3 import orientation_error, rotvec_to_matrix
from controllers.validation import checked_positive
from telecoop_envs.core.observations import ObservationField
from telecoop_envs.env import TeleCoopEnv
from telecoop_envs.goal_conditioned import PoseGoalSpec

# Targets are drawn in a box inside the workspace (world frame offsets from the arm base,
# m). With the hand pointing down, points lower than ~20 cm above the table close to the
# base need a straight wrist (joint 6 near pi: joints 5 and 7 collinear, a singularity)
# and the far corners a straight elbow; the box keeps every target dexterous.
TARGET_BOX_FROM_BASE = ((0.35, -0.25, 0.20), (0.60, 0.25, 0.50))
SUCCESS_POSITION_TOLERANCE = 0.01  # m
# rad. v0's 0.05 rad lies inside the band where the Panda's wrist friction (Gaz et al. 2019)
# holds the tool against the authors' 5 N m/rad: the scripted operator's settled
# orientation errors are 0.05-0.09 rad on most targets under the FIC, so v1 judges 0.1 rad
# (5.7 deg), what the reward weighs as much as 1 cm.
SUCCESS_ROTATION_TOLERANCE = 0.1
SUCCESS_RULES = ("every_target", "at_step")


@dataclass(frozen=True)
class ViaPointReachFacts:
    """What the reach operator knows of its task: the arms, in action order, and the centre
    of each arm's target box (world frame, m), where its next target is expected."""

    arm_names: tuple[str, ...]
    target_box_centres: tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class ViaPointReachTaskState:
    """The targets now and next (world positions, m; rotation matrices) and the time of
    the next switch (s), for :meth:`ViaPointReachEnv.get_task_state`."""

    target_position: np.ndarray
    target_rotation: np.ndarray
    upcoming_position: np.ndarray
    upcoming_rotation: np.ndarray
    next_switch: float
    target_reached: bool = False
    targets_ended: int = 0
    targets_reached: int = 0


class ViaPointReachEnv(TeleCoopEnv):
    """Both arms reach random synchronous targets.

    Description
        Free space, both arms with the Panda hand. Every ``target_period`` seconds a new
        target pose is drawn for each arm, at the same instant: a position uniformly in a
        dexterous box in front of its base (0.35-0.60 m ahead, +-0.25 m aside, 0.20-0.50 m
        above the table) and an orientation within ``max_target_tilt`` of the nominal
        (hand pointing down). The operator sees the targets and issues via-points; the
        task serves FIC-vs-IC tracking comparisons and RL checks.

    Action Space
        The base env's (``action_mode``): via-points for both arms, 14 numbers in [-1, 1]
        (``[px, py, pz, rx, ry, rz, tool]`` per arm, left first), absolute or delta
        (``target_mode``); haptic and shared modes as in the base env.

    Observation Space
        The 66 robot entries (per arm: joints, TCP pose, set-point, flange wrench, tool
        command) plus, per arm, ``target_pos`` (3, world, m) and ``target_rot`` (3,
        rotation vector from the nominal orientation, rad), and ``time_to_switch`` (1, s):
        79 floats.

    Rewards
        ``reward_position`` (``-position_cost_weight`` per m of TCP distance to the target,
        summed over the arms) plus ``reward_rotation`` (``-rotation_cost_weight`` per rad
        of TCP angle to the target) plus, in v1, ``reward_success`` (``success_bonus`` on
        the step both arms first reach the current target, else 0; the whole reward with
        ``reward_type="sparse"``), each in ``info``. Two terms for learners, off by default
        (dense v1 only), read the same position and rotation cost at the set-points
        (``info["setpoint_error_pos"]``, ``["setpoint_error_rot"]``) instead of the TCPs,
        so they pay for placing a set-point on its target when it is placed, where the
        terms above pay only as the arm arrives (a set-point past the target moves the arm
        as fast while it travels: ``python -m benchmarks.reach_miss``):

        - ``reward_placing`` (``placing_weight > 0``): the rise over the step of the
          potential ``-placing_weight`` times that cost, potential-based shaping (Ng, Harada
          and Russell 1999): the optimal operator is unchanged and the episode's sum is the
          last potential less the first (each switch drops it by the new targets' distance
          from the set-points). As the set-point is the last action's, the next step takes
          back what this one paid: a discounted return keeps ``1 - gamma`` of the credit
          (GAE's advantage ``1 - gamma lambda``, 6 % at SB3's defaults, until the critic
          learns the potential).
        - ``reward_setpoint`` (``setpoint_cost_weight > 0``): ``-setpoint_cost_weight``
          times that cost, every step. It keeps its whole credit but changes the task: it
          pays for the command as well as for what the arm does, so v1's best operator
          stays best only where a set-point on its target serves the TCP best, as it does
          with a speed-limited via-point path and no delay.

    Info
        Per arm: ``target_error_pos`` (m) and ``target_error_rot`` (rad), the TCP's
        distance and angle to its target; ``setpoint_error_pos`` (m) and
        ``setpoint_error_rot`` (rad), the distance and angle from the set-point its
        controller holds or heads to (behind the channel) to the target, so a miss reads
        as the operator's (a set-point off the target) or the arm's (a TCP short of a
        set-point on it). ``targets_ended``, ``targets_reached``.

    Privileged Observation
        ``privileged_observation()``: the targets after the next switch (per arm position
        and rotation vector, 12 floats), drawn one period in advance, then the TCPs'
        distances and angles to the current and the upcoming targets (8 floats). No
        operator sees them; a training critic may (learned_operators, ``privileged_critic``).

    Goal
        ``goal_spec()``: per arm the TCP pose reaching for the target pose, met within 1 cm
        and ``success_rotation_tolerance``; ``telecoop_envs.GoalConditioned(env)`` is the
        task as a goal-conditioned env (Dict observations, ``compute_reward``) for
        hindsight experience replay.

    Starting State
        The home posture plus uniform joint noise of ``reset_noise_scale``; the first
        targets and the ones after them drawn at reset (``np_random``).

    Episode End
        Never terminated; truncated by the time limit (200 steps, 20 s) or a divergence
        (``info["diverged"]``). A target counts as reached when both arms are within 1 cm
        and ``success_rotation_tolerance`` of it at some step before it switches;
        ``info["is_success"]`` (v1, ``success_rule="every_target"``) once at least one
        target has ended and every ended target was reached, so it is judged at the last
        step over the whole episode (``info["targets_ended"]``, ``["targets_reached"]``);
        v0 (``"at_step"``): while both arms are within the tolerances of the target of the
        step, which at the last step has just switched.

    Arguments
        Below, and the base env's (:class:`TeleCoopEnv`).

    Version History
        v1: success per target over the episode, judged at 0.1 rad; ``reward_success`` on
        reaching each target; ``reward_type="sparse"`` for that term alone.
        v0: first version (success at the step, 0.05 rad; no success reward).

    Args:
        target_period: seconds between target switches (a multiple of the step is not needed).
        max_target_tilt: largest target orientation offset from nominal, rad.
        position_cost_weight: reward per m of TCP distance to the target, per arm and step.
        rotation_cost_weight: reward per rad of TCP angle to the target, per arm and step.
        success_rule: "every_target" (v1) or "at_step" (v0), above.
        success_rotation_tolerance: largest angle to a reached target, rad (v0: 0.05).
        success_bonus: ``reward_success`` on the step both arms first reach a target.
        placing_weight: scale of the ``reward_placing`` potential (dimensionless: 1 weighs a
            set-point's distance and angle to its target as the position and rotation terms
            weigh the TCP's); 0 (the default) leaves the term out.
        setpoint_cost_weight: scale of the ``reward_setpoint`` cost (dimensionless, as
            ``placing_weight``); 0 (the default) leaves the term out.
        **kwargs: :class:`TeleCoopEnv` arguments.
    """

    def __init__(
        self,
        target_period: float = 5.0,
        max_target_tilt: float = 0.3,
        position_cost_weight: float = 1.0,
        rotation_cost_weight: float = 0.1,
        success_rule: str = "every_target",
        success_rotation_tolerance: float = SUCCESS_ROTATION_TOLERANCE,
        success_bonus: float = 1.0,
        placing_weight: float = 0.0,
        setpoint_cost_weight: float = 0.0,
        **kwargs: Any,
    ) -> None:
        if success_rule not in SUCCESS_RULES:
            raise ValueError(f"unknown success_rule {success_rule!r}; choose one of {SUCCESS_RULES}")
        self.success_rule = success_rule
        self.success_rotation_tolerance = checked_positive("success_rotation_tolerance", success_rotation_tolerance)
        self.success_bonus = checked_positive("success_bonus", success_bonus, allow_zero=True)
        self.position_cost_weight = checked_positive("position_cost_weight", position_cost_weight, allow_zero=True)
        self.rotation_cost_weight = checked_positive("rotation_cost_weight", rotation_cost_weight, allow_zero=True)
        self.placing_weight = checked_positive("placing_weight", placing_weight, allow_zero=True)
        self.setpoint_cost_weight = checked_positive("setpoint_cost_weight", setpoint_cost_weight, allow_zero=True)
        if not (np.isfinite(target_period) and target_period > 0.0):
            raise ValueError(f"target_period must be finite and > 0 s, got {target_period}")
        if not (np.isfinite(max_target_tilt) and 0.0 <= max_target_tilt < np.pi):
            raise ValueError(f"max_target_tilt must be in [0, pi) rad, got {max_target_tilt}")
        self.target_period = float(target_period)
        self.max_target_tilt = float(max_target_tilt)
        super().__init__(**kwargs)
        if self.max_target_tilt > self.action_map.config.max_tilt:
            raise ValueError(
                f"max_target_tilt {self.max_target_tilt} rad exceeds the action space's max_tilt "
                f"{self.action_map.config.max_tilt} rad: targets would be unreachable"
            )
        self.target_position = np.zeros((self.n_arms, 3))
        self.target_rotation = np.tile(np.eye(3), (self.n_arms, 1, 1))
        self.upcoming_position, self.upcoming_rotation = self.target_position.copy(), self.target_rotation.copy()
        self._next_switch = 0.0
        self._target_reached = False  # both arms have been within the tolerances of the current target
        self._reached_now = False  # ... first at this step
        self._targets_ended = 0
        self._targets_reached = 0

    def _draw_target_set(self) -> tuple[np.ndarray, np.ndarray]:
        """One target pose per arm (world positions, m, and rotation matrices), from ``np_random``."""
        low, high = (np.asarray(corner) for corner in TARGET_BOX_FROM_BASE)
        positions, rotations = np.zeros((self.n_arms, 3)), np.zeros((self.n_arms, 3, 3))
        for i, arm in enumerate(self.arms):
            positions[i] = arm.base_position + self.np_random.uniform(low, high)
            direction = self.np_random.normal(size=3)
            direction /= np.linalg.norm(direction)
            angle = self.np_random.uniform(0.0, self.max_target_tilt)
            rotations[i] = rotvec_to_matrix(direction * angle) @ self.nominal_rotations[i]
        return positions, rotations

    def _switch_targets(self) -> None:
        """The upcoming targets become the current ones and the next are drawn; the set
        after the current one is always drawn in advance (the privileged observation)."""
        self.target_position, self.target_rotation = self.upcoming_position, self.upcoming_rotation
        self.upcoming_position, self.upcoming_rotation = self._draw_target_set()
        self._next_switch = self.data.time + self.target_period

    def initialize_episode(self) -> None:
        self.upcoming_position, self.upcoming_rotation = self._draw_target_set()
        self._switch_targets()
        self._target_reached, self._reached_now = False, False
        self._targets_ended, self._targets_reached = 0, 0

    def within_tolerance(self) -> bool:
        """Both arms within 1 cm and ``success_rotation_tolerance`` of the current target."""
        position, angle = self.target_errors()
        return bool(np.all(position < SUCCESS_POSITION_TOLERANCE) and np.all(angle < self.success_rotation_tolerance))

    def after_step(self) -> None:
        self._reached_now = not self._target_reached and self.within_tolerance()
        self._target_reached = self._target_reached or self._reached_now
        if self.data.time >= self._next_switch - 1e-9:
            self._targets_ended += 1
            self._targets_reached += int(self._target_reached)
            self._target_reached = False
            self._switch_targets()

    def task_observation_fields(self) -> list[ObservationField]:
        fields = []
        for arm in self.arms:
            fields += [
                ObservationField(f"{arm.name}/target_pos", 3, "target TCP position, world frame, m"),
                ObservationField(f"{arm.name}/target_rot", 3, "target orientation from nominal, rotation vector, rad"),
            ]
        return [*fields, ObservationField("time_to_switch", 1, "time until the next targets, s")]

    def task_observation(self) -> dict[str, np.ndarray]:
        values: dict[str, np.ndarray] = {}
        for i, arm in enumerate(self.arms):
            values[f"{arm.name}/target_pos"] = self.target_position[i]
            values[f"{arm.name}/target_rot"] = orientation_error(self.target_rotation[i], self.nominal_rotations[i])
        values["time_to_switch"] = np.array([self._next_switch - self.data.time])
        return values

    def privileged_observation(self) -> np.ndarray:
        """For a training critic (20 floats): the upcoming targets, which no operator
        observes, per arm the position (world, m) and the orientation from nominal
        (rotation vector, rad), left first; then the TCPs' distances (m) and angles (rad)
        to the current and to the upcoming targets, the terms the reward and the return to
        come are made of."""
        rotations = [orientation_error(self.upcoming_rotation[i], self.nominal_rotations[i]) for i in range(self.n_arms)]
        upcoming = [np.concatenate([p, r]) for p, r in zip(self.upcoming_position, rotations, strict=True)]
        errors = (*self.target_errors(), *self.pose_errors(self.upcoming_position, self.upcoming_rotation))
        return np.concatenate([*upcoming, *errors])

    def get_task_state(self) -> ViaPointReachTaskState:
        return ViaPointReachTaskState(
            target_position=self.target_position.copy(),
            target_rotation=self.target_rotation.copy(),
            upcoming_position=self.upcoming_position.copy(),
            upcoming_rotation=self.upcoming_rotation.copy(),
            next_switch=self._next_switch,
            target_reached=self._target_reached,
            targets_ended=self._targets_ended,
            targets_reached=self._targets_reached,
        )

    def set_task_state(self, state: ViaPointReachTaskState) -> None:
        self.target_position, self.target_rotation = state.target_position.copy(), state.target_rotation.copy()
        self.upcoming_position, self.upcoming_rotation = state.upcoming_position.copy(), state.upcoming_rotation.copy()
        self._next_switch = state.next_switch
        self._target_reached, self._reached_now = state.target_reached, False
        self._targets_ended, self._targets_reached = state.targets_ended, state.targets_reached

    def goal_spec(self) -> PoseGoalSpec:
        """The task's goal (:mod:`telecoop_envs.goal_conditioned`): each arm's TCP pose
        (``tcp_pos``, ``tcp_rot``) reaching for its target's (``target_pos``,
        ``target_rot``), met within 1 cm and ``success_rotation_tolerance``, its dense
        reward the task's distance terms."""
        names = [arm.name for arm in self.arms]
        return PoseGoalSpec(
            achieved_fields=tuple((f"{n}/tcp_pos", f"{n}/tcp_rot") for n in names),
            desired_fields=tuple((f"{n}/target_pos", f"{n}/target_rot") for n in names),
            position_tolerance=SUCCESS_POSITION_TOLERANCE,
            rotation_tolerance=self.success_rotation_tolerance,
            position_weight=self.position_cost_weight,
            rotation_weight=self.rotation_cost_weight,
        )

    def operator_facts(self) -> ViaPointReachFacts:
        centre = np.mean(TARGET_BOX_FROM_BASE, axis=0)
        return ViaPointReachFacts(
            arm_names=tuple(arm.name for arm in self.arms),
            target_box_centres=tuple(tuple(float(x) for x in arm.base_position + centre) for arm in self.arms),
        )

    def target_errors(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-arm distance (m) and angle (rad) from the TCP to the task target."""
        return self.pose_errors(self.target_position, self.target_rotation)

    def setpoint_errors(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-arm distance (m) and angle (rad) from the set-point its controller holds or
        heads to (behind the channel) to the task target."""
        distance, angle = np.empty(self.n_arms), np.empty(self.n_arms)
        for i in range(self.n_arms):
            position, rotation = self.link.setpoint(i)
            distance[i] = np.linalg.norm(position - self.target_position[i])
            angle[i] = np.linalg.norm(orientation_error(self.target_rotation[i], rotation))
        return distance, angle

    def distance_cost(self, distance: np.ndarray, angle: np.ndarray) -> float:
        """The position and rotation terms' cost of per-arm distances (m) and angles (rad)
        to the targets: ``position_cost_weight * sum(distance) + rotation_cost_weight *
        sum(angle)``."""
        return self.position_cost_weight * float(np.sum(distance)) + self.rotation_cost_weight * float(np.sum(angle))

    def stage_potentials(self) -> dict[str, float]:
        """The placing potential (dense v1 with ``placing_weight > 0``): ``-placing_weight``
        times :meth:`distance_cost` of the set-points."""
        if self.placing_weight == 0.0 or self.reward_type != "dense":
            return {}
        return {"placing": -self.placing_weight * self.distance_cost(*self.setpoint_errors())}

    def get_reward(self) -> tuple[float, dict[str, float]]:
        position, angle = self.target_errors()
        terms = {
            "reward_position": -self.position_cost_weight * float(np.sum(position)),
            "reward_rotation": -self.rotation_cost_weight * float(np.sum(angle)),
        }
        if self.reward_type == "v0":
            return terms["reward_position"] + terms["reward_rotation"], terms
        if self.placing_weight > 0.0:
            terms["reward_placing"] = self.progress("placing")
        if self.setpoint_cost_weight > 0.0:
            terms["reward_setpoint"] = -self.setpoint_cost_weight * self.distance_cost(*self.setpoint_errors())
        return self.staged_reward(terms, self.success_bonus * float(self._reached_now))

    def _is_success(self) -> bool:
        if self.success_rule == "at_step":
            return self.within_tolerance()
        return self._targets_ended >= 1 and self._targets_reached == self._targets_ended

    def task_info(self) -> dict[str, Any]:
        position, angle = self.target_errors()
        setpoint_distance, setpoint_angle = self.setpoint_errors()
        return {
            "target_error_pos": position,
            "target_error_rot": angle,
            "setpoint_error_pos": setpoint_distance,
            "setpoint_error_rot": setpoint_angle,
            "targets_ended": self._targets_ended,
            "targets_reached": self._targets_reached,
            "is_success": self._is_success(),
        }
