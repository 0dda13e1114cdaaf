"""What a learned operator sees and how its action reaches the env.

Two choices of a training run, saved in its config and applied the same way in training
(as Gymnasium wrappers) and when the trained policy acts (:class:`PolicyInput`, used by
:class:`~learned_operators.policy_operator.PolicyOperator`):

- ``exclude``: observation fields the policy does not see (``fnmatch`` patterns over the
  env's field names, e.g. ``"*/setpoint_*"``). Why it matters: the set-point fields echo
  the policy's own last via-point (in absolute mode they equal the previous action for
  all but the steps where a new one arrives), so a policy can score well early on by
  copying them and then never moves (the copycat problem of imitation and of RL with
  action-echo features; measured on ViaPointReach, README).
- ``residual``: the policy's action is a correction added to the scripted operator's
  action, ``a_env = clip(a_scripted + residual_scale * a_policy, -1, 1)``, the policy's
  action in ``[-1/residual_scale, 1/residual_scale]`` so that the correction can reach
  every env action. The scale sets the policy's units: with a small scale and an
  exploration std of about 1, a step of the optimiser moves the action's mean by a small
  share of its std, so PPO's probability ratios stay near 1 (measured:
  docs/learned_operators.md). A policy that
  outputs zeros is the scripted operator, so training starts from its score and explores
  around it (residual policy learning: Silver et al. 2018, Johannink et al., ICRA 2019).
- ``decision_interval``: env steps per decision of the policy, its action held in between
  (action repeat; the scripted operator of a residual still acts every step). One
  decision then moves the set-point for long enough to change the return measurably;
  the rewards of the held steps are summed in training.
- ``privileged``: the policy's observation ends with the env's ``privileged_observation()``
  for a privileged critic (:mod:`learned_operators.privileged_critic`); in training the
  wrapper fills them in, when the policy acts they are zeros (its actor never reads them).
- ``goal_reward``: the policy sees the task's goal-conditioned observation (a Dict of the
  selected fields but the goal's, the achieved and the desired goal:
  :mod:`telecoop_envs.goal_conditioned`) and trains on that goal reward, a function of
  the two goals alone, so that hindsight experience replay can relabel its goals.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Sequence
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from scripted_operators.registry import named_operator, scripted_operator
from scripted_operators.view import operator_view
from telecoop_envs.core.observations import Observation, ObservationLayout
from telecoop_envs.goal_conditioned import GOAL_REWARDS, GoalSplit, goal_spec_of
from telecoop_envs.teleop.operator_view import Operator


def selected_indices(layout: ObservationLayout, exclude: Sequence[str]) -> np.ndarray:
    """Flat indices of the fields no pattern of ``exclude`` matches (ValueError for a
    pattern that matches no field, or for one that leaves nothing)."""
    names = [f.name for f in layout.fields]
    for pattern in exclude:
        if not fnmatch.filter(names, pattern):
            raise ValueError(f"observation pattern {pattern!r} matches no field; the fields are {names}")
    kept = [n for n in names if not any(fnmatch.fnmatchcase(n, p) for p in exclude)]
    if not kept:
        raise ValueError(f"the patterns {list(exclude)} exclude every observation field")
    return np.concatenate([np.arange(layout.slices[n].start, layout.slices[n].stop) for n in kept])


class PolicyInput:
    """A run's observation selection and residual action for one env instance.

    Args:
        env: the env the policy acts in (flat observations).
        env_id: its registered id (names the scripted operator).
        exclude: observation field patterns the policy does not see.
        residual_scale: with a value > 0 the policy's action is a correction of this scale
            to the scripted operator's; 0 is no residual.
        residual_operator: the scripted operator a residual corrects, a name of
            :data:`~scripted_operators.registry.OPERATORS_BY_NAME` (None: the env's own).
        privileged: whether the observation ends with the env's privileged observation
            (ValueError for an env that has none).
        decision_interval: env steps per policy decision (>= 1).
        goal_reward: "sparse" or "dense" for a goal-conditioned policy (ValueError for a
            task without a goal); None: a flat observation and the env's reward.
    """

    def __init__(
        self,
        env: gym.Env,
        env_id: str,
        *,
        exclude: Sequence[str] = (),
        residual_scale: float = 0.0,
        residual_operator: str | None = None,
        privileged: bool = False,
        decision_interval: int = 1,
        goal_reward: str | None = None,
    ) -> None:
        view = operator_view(env)
        if view.observation_layout.mode != "flat":
            raise ValueError('learned operators need obs_mode="flat"')
        if not (np.isfinite(residual_scale) and residual_scale >= 0.0):
            raise ValueError(f"residual_scale must be finite and >= 0, got {residual_scale}")
        if not (isinstance(decision_interval, int) and decision_interval >= 1):
            raise ValueError(f"decision_interval must be an integer >= 1 env steps, got {decision_interval!r}")
        self.decision_interval = decision_interval
        self._observed = 0
        self.indices = selected_indices(view.observation_layout, exclude)
        self.goal_reward = goal_reward
        self.goal: GoalSplit | None = None
        if goal_reward is not None:
            if goal_reward not in GOAL_REWARDS:
                raise ValueError(f"unknown goal reward {goal_reward!r}; choose one of {GOAL_REWARDS}")
            self.goal = GoalSplit(goal_spec_of(env), view.observation_layout, kept=self.indices)
        self.privileged_size = len(env.unwrapped.privileged_observation()) if privileged else 0  # type: ignore[attr-defined]
        if privileged and self.privileged_size == 0:
            raise ValueError(f"{env_id} has no privileged observation for a privileged critic")
        self.residual_scale = float(residual_scale)
        self._env, self._env_id, self._residual_operator = env, env_id, residual_operator
        self.scripted = self._base_operator() if self.residual_scale > 0.0 else None
        self._base = np.zeros(env.action_space.shape or (), dtype=np.float32)

    def _base_operator(self) -> Operator:
        """A fresh scripted operator for the residual to correct."""
        if self._residual_operator is None:
            return scripted_operator(self._env_id, self._env)
        return named_operator(self._residual_operator, self._env)

    @property
    def action_space(self) -> gym.spaces.Box:
        """The policy's action space: the env's, or with a residual the correction's range."""
        space = self._env.action_space
        if self.scripted is None:
            return space  # type: ignore[return-value]
        bound = np.full(space.shape or (), 1.0 / self.residual_scale, dtype=np.float32)
        return gym.spaces.Box(-bound, bound, dtype=np.float32)

    @property
    def actor_observation_dim(self) -> int:
        """The entries the actor sees: the selected fields (the privileged ones follow)."""
        return len(self.indices)

    @property
    def observation_space(self) -> gym.spaces.Box | gym.spaces.Dict:
        if self.goal is not None:
            return self.goal.space()
        return gym.spaces.Box(-np.inf, np.inf, shape=(self.actor_observation_dim + self.privileged_size,), dtype=np.float64)

    def reset(self) -> None:
        """A new episode: a fresh scripted operator (as every benchmark uses one per episode)."""
        self._observed = 0
        if self.scripted is not None:
            self.scripted = self._base_operator()

    def observe(self, observation: Observation, privileged: np.ndarray | None = None) -> np.ndarray:
        """The policy's observation of the env's ``observation``, followed by the
        ``privileged`` entries (zeros where None) when the run has them; with a residual,
        the scripted operator's action for it is taken now (it acts once per observation).
        A goal-conditioned policy's is :meth:`observe_goal`'s."""
        if self.goal is not None:
            raise ValueError("a goal-conditioned policy sees a Dict observation: observe_goal")
        self._count(observation)
        selected = np.asarray(observation)[self.indices]
        if self.privileged_size == 0:
            return selected
        return np.concatenate([selected, np.zeros(self.privileged_size) if privileged is None else privileged])

    def observe_goal(self, observation: Observation) -> dict[str, np.ndarray]:
        """A goal-conditioned policy's observation of the env's ``observation``: the
        selected fields but the desired goal's, the achieved goal and the desired goal."""
        if self.goal is None:
            raise ValueError("observe_goal is a goal-conditioned policy's (goal_reward)")
        self._count(observation)
        return self.goal.split(np.asarray(observation))

    def policy_observation(self, observation: Observation, privileged: np.ndarray | None = None) -> np.ndarray | dict[str, np.ndarray]:
        """What the policy sees of ``observation``: :meth:`observe_goal`'s with a goal,
        else :meth:`observe`'s."""
        return self.observe(observation, privileged) if self.goal is None else self.observe_goal(observation)

    def _count(self, observation: Observation) -> None:
        """One more observation of the episode; a residual's scripted operator acts on it."""
        self._observed += 1
        if self.scripted is not None:
            self._base = np.asarray(self.scripted.act(observation), dtype=np.float32)

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any = None) -> np.ndarray:
        """The goal reward of goals of shape (..., goal_size) (a run with ``goal_reward``)."""
        if self.goal is None or self.goal_reward is None:
            raise ValueError("compute_reward is a goal-conditioned policy's (goal_reward)")
        return self.goal.spec.compute_reward(achieved_goal, desired_goal, self.goal_reward)

    @property
    def decides(self) -> bool:
        """Whether the policy decides on the last observed observation (else its last
        action is held): the first of every ``decision_interval`` of an episode."""
        return (self._observed - 1) % self.decision_interval == 0

    def action(self, policy_action: np.ndarray) -> np.ndarray:
        """The env's action for the policy's action on the last observed observation."""
        if self.scripted is None:
            return np.asarray(policy_action, dtype=np.float32)
        return np.clip(self._base + self.residual_scale * np.asarray(policy_action, dtype=np.float32), -1.0, 1.0)

    def policy_action_for(self, env_action: np.ndarray) -> np.ndarray:
        """The policy's action whose :meth:`action` is ``env_action`` on the last observed
        observation (with a residual: the correction from the scripted operator's action,
        in policy units, clipped to the policy's action space), e.g. to label a
        demonstrator's action for behaviour cloning."""
        env_action = np.asarray(env_action, dtype=np.float32)
        if self.scripted is None:
            return env_action
        space = self.action_space
        return np.clip((env_action - self._base) / self.residual_scale, space.low, space.high).astype(np.float32)


class PolicyInputWrapper(gym.Wrapper):
    """The env as the policy sees it during training (:class:`PolicyInput`, whose keyword
    arguments it takes): one step of the wrapper is one decision of the policy. With a
    goal, its reward is the goal reward of the decision's last observation (the env's
    summed reward in ``info["task_reward"]``), and ``compute_reward`` is the goal
    reward's, as hindsight experience replay calls it."""

    def __init__(self, env: gym.Env, env_id: str, **policy_input: Any) -> None:
        super().__init__(env)
        self.policy_input = PolicyInput(env, env_id, **policy_input)
        self.observation_space = self.policy_input.observation_space
        self.action_space = self.policy_input.action_space
        self.actor_observation_dim = self.policy_input.actor_observation_dim

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        return self.policy_input.compute_reward(achieved_goal, desired_goal, info)

    def _observe(self, observation: Observation) -> np.ndarray | dict[str, np.ndarray]:
        privileged = self.env.unwrapped.privileged_observation() if self.policy_input.privileged_size else None  # type: ignore[attr-defined]
        return self.policy_input.policy_observation(observation, privileged)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        observation, info = self.env.reset(seed=seed, options=options)
        self.policy_input.reset()
        return self._observe(observation), info

    def step(self, action: np.ndarray) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """One decision: ``decision_interval`` env steps (fewer at the episode's end), the
        rewards summed."""
        total = 0.0
        for _ in range(self.policy_input.decision_interval):
            observation, reward, terminated, truncated, info = self.env.step(self.policy_input.action(action))
            total += float(reward)
            seen = self._observe(observation)
            if terminated or truncated:
                break
        if isinstance(seen, dict):
            goal_reward = float(self.compute_reward(seen["achieved_goal"], seen["desired_goal"], info))
            return seen, goal_reward, terminated, truncated, {**info, "task_reward": total}
        return seen, total, terminated, truncated, info
