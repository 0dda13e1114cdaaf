"""Goal-conditioned views of the tasks that have a goal, for hindsight experience replay.

A task has a goal when it defines ``goal_spec()`` (:class:`PoseGoalSpec`): per arm, the
observation fields of the pose it reaches for (the desired goal) and of the pose it has
(the achieved goal). Its goal-conditioned form follows Gymnasium-Robotics' ``GoalEnv``
convention (Plappert et al., "Multi-Goal Reinforcement Learning", 2018): a Dict
observation of ``observation`` (every other field), ``achieved_goal`` and
``desired_goal``, and a reward that is a function of the two goals alone,
``compute_reward(achieved_goal, desired_goal, info)``, vectorised over a batch, so that a
learner may relabel a transition with a goal it reached later and recompute its reward
(HER: Andrychowicz et al., NeurIPS 2017; stable-baselines3's ``HerReplayBuffer``).

Both goals are read from the observation itself, so behind a delayed channel they are as
old as the rest of what the operator sees. A goal's pose is per arm a position (world
frame, m) and an orientation as a rotation vector from the arm's nominal orientation
(rad); the angle between an achieved and a desired orientation is that of
``exp(d) exp(a)^T``, which does not depend on the nominal.

Rewards (``GOAL_REWARDS``):

- ``"sparse"``: 0 when every arm is within the task's position and rotation tolerances of
  its goal, else -1 (the HER papers' convention);
- ``"dense"``: ``-(position_weight * sum |p_d - p_a| + rotation_weight * sum angle)``,
  summed over the arms: ViaPointReach's own distance terms, without its success reward
  (which depends on the episode's history, not on the goals).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from telecoop_envs.core.observations import ObservationLayout

GOAL_REWARDS = ("sparse", "dense")
GOAL_KEYS = ("observation", "achieved_goal", "desired_goal")


@dataclass(frozen=True)
class PoseGoalSpec:
    """What a task's goal is: per arm, the observation fields of the achieved and of the
    desired pose (position, world frame, m; rotation vector from nominal, rad), the
    tolerances within which it is met, and the weights of its dense reward.

    Attributes:
        achieved_fields: per arm, (position field, rotation field) of the pose reached.
        desired_fields: per arm, (position field, rotation field) of the goal pose.
        position_tolerance: largest distance to a met goal, m (> 0).
        rotation_tolerance: largest angle to a met goal, rad (> 0).
        position_weight: dense reward per m of distance, per arm (>= 0).
        rotation_weight: dense reward per rad of angle, per arm (>= 0).
    """

    achieved_fields: tuple[tuple[str, str], ...]
    desired_fields: tuple[tuple[str, str], ...]
    position_tolerance: float
    rotation_tolerance: float
    position_weight: float = 1.0
    rotation_weight: float = 0.1

    def __post_init__(self) -> None:
        if not self.achieved_fields or len(self.achieved_fields) != len(self.desired_fields):
            raise ValueError("a pose goal needs one achieved and one desired (position, rotation) pair per arm")
        if not (self.position_tolerance > 0.0 and self.rotation_tolerance > 0.0):
            raise ValueError("the goal's tolerances must be > 0")
        if not (self.position_weight >= 0.0 and self.rotation_weight >= 0.0):
            raise ValueError("the goal's reward weights must be >= 0")

    @property
    def n_arms(self) -> int:
        return len(self.achieved_fields)

    @property
    def goal_size(self) -> int:
        """Floats in one goal: 6 per arm."""
        return 6 * self.n_arms

    def goal_field_names(self) -> tuple[str, ...]:
        """Every field either goal is read from."""
        return tuple(name for pair in (*self.achieved_fields, *self.desired_fields) for name in pair)

    def distances(self, achieved_goal: np.ndarray, desired_goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per arm distance (m) and angle (rad) between goals of shape (..., goal_size):
        arrays of shape (..., n_arms)."""
        achieved = np.asarray(achieved_goal, dtype=np.float64).reshape(*np.shape(achieved_goal)[:-1], self.n_arms, 6)
        desired = np.asarray(desired_goal, dtype=np.float64).reshape(*np.shape(desired_goal)[:-1], self.n_arms, 6)
        distance = np.linalg.norm(desired[..., :3] - achieved[..., :3], axis=-1)
        return distance, relative_angle(achieved[..., 3:], desired[..., 3:])

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, reward: str) -> np.ndarray:
        """The ``reward`` (``GOAL_REWARDS``) of goals of shape (..., goal_size): shape (...)."""
        distance, angle = self.distances(achieved_goal, desired_goal)
        if reward == "sparse":
            met = np.all((distance < self.position_tolerance) & (angle < self.rotation_tolerance), axis=-1)
            return met.astype(np.float64) - 1.0
        if reward == "dense":
            return -(self.position_weight * distance.sum(axis=-1) + self.rotation_weight * angle.sum(axis=-1))
        raise ValueError(f"unknown goal reward {reward!r}; choose one of {GOAL_REWARDS}")


def relative_angle(a: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The angle (rad, in [0, pi]) of ``exp(d) exp(a)^T`` for rotation vectors ``a`` and
    ``d`` of shape (..., 3), by Rodrigues' formula on a batch."""
    r_a, r_d = _rotation_matrices(a), _rotation_matrices(d)
    trace = np.einsum("...ij,...ij->...", r_d, r_a)  # trace(R_d R_a^T)
    return np.arccos(np.clip(0.5 * (trace - 1.0), -1.0, 1.0))


def _rotation_matrices(r: np.ndarray) -> np.ndarray:
    """exp([r]x) for rotation vectors of shape (..., 3): shape (..., 3, 3)."""
    theta = np.linalg.norm(r, axis=-1)[..., None, None]
    k = np.zeros((*r.shape[:-1], 3, 3))
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -r[..., 2], r[..., 1], -r[..., 0]
    k = k - np.swapaxes(k, -1, -2)
    small = theta < 1e-8
    safe = np.where(small, 1.0, theta)
    first = np.where(small, 1.0 - theta**2 / 6.0, np.sin(safe) / safe)
    second = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    return np.eye(3) + first * k + second * (k @ k)


class GoalSplit:
    """A task's flat observation split into the three parts of a goal-conditioned one.

    Args:
        spec: the task's goal.
        layout: the task's flat observation layout.
        kept: the flat indices the ``observation`` part may hold (default: all). The
            desired goal's are always left out of it, since the ``desired_goal`` part
            carries them and a relabelled goal must not disagree with a copy.
    """

    def __init__(self, spec: PoseGoalSpec, layout: ObservationLayout, kept: np.ndarray | None = None) -> None:
        if layout.mode != "flat":
            raise ValueError('a goal-conditioned view needs obs_mode="flat"')
        missing = sorted(set(spec.goal_field_names()) - set(layout.slices))
        if missing:
            raise ValueError(f"the goal's fields {missing} are not in the observation")
        self.spec = spec
        self.achieved = _indices(layout, spec.achieved_fields)
        self.desired = _indices(layout, spec.desired_fields)
        self.observation = np.setdiff1d(np.arange(layout.size) if kept is None else np.asarray(kept), self.desired)

    def space(self) -> gym.spaces.Dict:
        sizes = (self.observation.size, self.spec.goal_size, self.spec.goal_size)
        return gym.spaces.Dict(
            {k: gym.spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float64) for k, n in zip(GOAL_KEYS, sizes, strict=True)}
        )

    def split(self, flat: np.ndarray) -> dict[str, np.ndarray]:
        """The goal-conditioned observation of a flat one."""
        flat = np.asarray(flat, dtype=np.float64)
        return {"observation": flat[self.observation], "achieved_goal": flat[self.achieved], "desired_goal": flat[self.desired]}


def _indices(layout: ObservationLayout, pairs: tuple[tuple[str, str], ...]) -> np.ndarray:
    return np.concatenate([np.arange(layout.slices[n].start, layout.slices[n].stop) for pair in pairs for n in pair])


def goal_spec_of(env: gym.Env) -> PoseGoalSpec:
    """The goal of ``env``'s task (ValueError for a task without one)."""
    goal_spec = getattr(env.unwrapped, "goal_spec", None)
    if goal_spec is None:
        raise ValueError(f"{type(env.unwrapped).__name__} has no goal (no goal_spec()): only tasks with one are goal-conditioned")
    return goal_spec()


class GoalConditioned(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """A task with a goal as a goal-conditioned env (Gymnasium-Robotics' convention): Dict
    observations (``GOAL_KEYS``), the reward ``compute_reward(achieved_goal,
    desired_goal, info)`` of the step's observation, and the task's own reward terms and
    ``is_success`` kept in ``info`` (``info["task_reward"]`` its reward).

    Args:
        env: a TeleCoop env made with ``obs_mode="flat"`` whose task has a goal.
        reward: "sparse" or "dense" (``GOAL_REWARDS``).
    """

    def __init__(self, env: gym.Env, reward: str = "sparse") -> None:
        gym.utils.RecordConstructorArgs.__init__(self, reward=reward)
        gym.Wrapper.__init__(self, env)
        if reward not in GOAL_REWARDS:
            raise ValueError(f"unknown goal reward {reward!r}; choose one of {GOAL_REWARDS}")
        self.reward = reward
        self.goal_split = GoalSplit(goal_spec_of(env), env.unwrapped.observation_layout)  # type: ignore[attr-defined]
        self.observation_space = self.goal_split.space()

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        """The reward of goals of shape (..., goal_size) (``info`` is unused: the reward is
        the goals' alone)."""
        return self.goal_split.spec.compute_reward(achieved_goal, desired_goal, self.reward)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        observation, info = self.env.reset(seed=seed, options=options)
        return self.goal_split.split(observation), info

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], SupportsFloat, bool, bool, dict[str, Any]]:
        observation, task_reward, terminated, truncated, info = self.env.step(action)
        seen = self.goal_split.split(observation)
        reward = float(self.compute_reward(seen["achieved_goal"], seen["desired_goal"], info))
        return seen, reward, terminated, truncated, {**info, "task_reward": float(task_reward)}
