"""A trained stable-baselines3 policy behind the same ``act(observation)`` interface as the
scripted operators, so benchmarks can swap one for the other."""

from __future__ import annotations

import pathlib
from typing import Any

import gymnasium as gym
import numpy as np

from learned_operators.algorithm import load_model
from learned_operators.config import TrainConfig
from learned_operators.policy_input import PolicyInput
from telecoop_envs.core.observations import Observation

MODELS_FOLDER = pathlib.Path(__file__).with_name("models")  # the shipped policies, one run folder each


def shipped_policies() -> tuple[str, ...]:
    """Names of the policies shipped with the package (``PolicyOperator.load(name, env)``)."""
    return tuple(sorted(p.name for p in MODELS_FOLDER.iterdir() if (p / "config.json").is_file())) if MODELS_FOLDER.is_dir() else ()


def _run_folder(run: str | pathlib.Path) -> pathlib.Path:
    """A training run folder, or the shipped policy named ``run``."""
    folder = pathlib.Path(run)
    if (folder / "config.json").is_file():
        return folder
    if isinstance(run, str) and run in shipped_policies():
        return MODELS_FOLDER / run
    raise FileNotFoundError(f"{run} is neither a training run (no config.json) nor a shipped policy; shipped: {list(shipped_policies())}")


def _spaces_only(model: Any) -> Any:
    """A one-env VecEnv with the policy's spaces, for VecNormalize.load to attach to."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    class SpacesOnly(gym.Env):
        observation_space, action_space = model.observation_space, model.action_space

    return DummyVecEnv([SpacesOnly])


def _shapes(space: gym.Space) -> Any:
    """A space's shape, or a Dict space's shapes by key."""
    if isinstance(space, gym.spaces.Dict):
        return {key: sub.shape for key, sub in space.spaces.items()}
    return space.shape


class PolicyOperator:
    """Operator that acts with a trained policy (deterministic actions by default) on the
    env's observation: the fields the run selected, normalised as in training when the run
    used ``normalize``; with a residual run, its action corrects the scripted operator's;
    with a ``decision_interval`` > 1, it decides on the first of every that many steps
    and holds its action in between, as in training.

    Call :meth:`reset` at the start of each episode (a residual run's scripted operator
    and the decision count start their episode there).
    """

    def __init__(
        self, model: Any, policy_input: PolicyInput | None = None, normalizer: Any = None, config: TrainConfig | None = None,
        deterministic: bool = True,
    ) -> None:  # fmt: skip
        self.model = model
        self.policy_input = policy_input
        self.normalizer = normalizer
        self.config = config
        self.deterministic = deterministic
        self._held = np.zeros(model.action_space.shape, dtype=np.float32)  # the last decision, held between decisions

    @classmethod
    def load(cls, run: str | pathlib.Path, env: gym.Env | None = None, deterministic: bool = True) -> PolicyOperator:
        """The policy of a training run folder (``config.json``, ``best_model.zip`` with
        ``best_vecnormalize.pkl``, or else ``final_model.zip`` with ``vecnormalize.pkl``),
        or of a shipped policy by its name
        (:func:`shipped_policies`). With ``env`` (needed for runs that
        select observation fields or act as a residual), the spaces are checked against
        the policy's (a clear error when they differ)."""
        folder = _run_folder(run)
        config = TrainConfig.load(folder / "config.json")
        checkpoint, statistics = folder / "best_model.zip", folder / "best_vecnormalize.pkl"
        if not checkpoint.is_file():
            checkpoint, statistics = folder / "final_model.zip", folder / "vecnormalize.pkl"
        model = load_model(config, checkpoint)
        normalizer = None
        if statistics.is_file():
            from stable_baselines3.common.vec_env import VecNormalize

            normalizer = VecNormalize.load(str(statistics), _spaces_only(model))
            normalizer.training, normalizer.norm_reward = False, False
        try:
            return cls.for_run(model, config, env, normalizer, deterministic)
        except ValueError as exc:
            raise ValueError(f"the policy in {folder}: {exc}") from exc

    @classmethod
    def for_run(
        cls, model: Any, config: TrainConfig, env: gym.Env | None = None, normalizer: Any = None, deterministic: bool = True
    ) -> PolicyOperator:
        """The operator of ``model`` trained with ``config`` (its observation selection and
        residual set up for ``env``, whose spaces are checked against the policy's)."""
        policy_input = None
        if config.shapes_policy_input:
            if env is None:
                raise ValueError(
                    "its input differs from the env's (selected fields, a residual, a privileged critic or held decisions): "
                    "load it with its env"
                )
            if env.spec is not None and env.spec.id != config.env_id:
                raise ValueError(f"it was trained on {config.env_id}; this env is {env.spec.id}")
            policy_input = PolicyInput(env, config.env_id, **config.policy_input_kwargs)
        if env is not None:
            spaces = {"observation_space": env.observation_space if policy_input is None else policy_input.observation_space,
                      "action_space": env.action_space}  # fmt: skip
            for kind, theirs in spaces.items():
                ours = getattr(model, kind)
                if _shapes(theirs) != _shapes(ours):
                    raise ValueError(f"it was trained with an {kind} of shape {_shapes(ours)}; this env has {_shapes(theirs)}")
        return cls(model, policy_input, normalizer, config, deterministic)

    def reset(self) -> None:
        if self.policy_input is not None:
            self.policy_input.reset()

    def act(self, observation: Observation) -> np.ndarray:
        if self.policy_input is None:
            return self._decide(np.asarray(observation))
        seen = self.policy_input.policy_observation(observation)
        if self.policy_input.decides:
            self._held = self._decide(seen)
        return self.policy_input.action(self._held)

    def _decide(self, observation: np.ndarray | dict[str, np.ndarray]) -> np.ndarray:
        if self.normalizer is not None:
            observation = self.normalizer.normalize_obs(observation)
        action, _ = self.model.predict(observation, deterministic=self.deterministic)
        return np.asarray(action, dtype=np.float32)
