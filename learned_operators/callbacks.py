"""What runs inside a training run's learning loop (SB3 callbacks): the seeded evaluation
that keeps the best checkpoint, and PPO's annealed exploration noise."""

from __future__ import annotations

import json
import pathlib
from typing import Any

import gymnasium as gym
import numpy as np

from learned_operators.config import TrainConfig
from learned_operators.episodes import score
from learned_operators.policy_operator import PolicyOperator


def seeded_evaluation(config: TrainConfig, out: pathlib.Path, venv: Any, every: int) -> Any:
    """A callback that, at the start and every ``every`` env steps, scores the policy as it is on the fixed
    evaluation seeds (:func:`learned_operators.episodes.score`, deterministic actions, the training's normalisation
    as it is then) under each of :attr:`TrainConfig.evaluation_env_kwargs`, averages the
    scores over them, and keeps the best, by success rate first and return second (a
    task's return can rise while its success falls: README): ``best_model.zip`` with its
    normalisation ``best_vecnormalize.pkl``, and the scores in ``evaluations.json`` (with
    each variant's when there are several)."""
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecNormalize

    class SeededEvaluation(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.best, self.history = (-np.inf, -np.inf), list[dict[str, Any]]()
            self._next = every

        def _on_training_start(self) -> None:
            self._evaluate()  # the policy RL starts from: the scripted operator for a residual, the clone after demonstrations

        def _on_step(self) -> bool:
            if self.num_timesteps >= self._next:
                self._next += every
                self._evaluate()
            return True

        def _evaluate(self) -> None:
            normalizer = venv if isinstance(venv, VecNormalize) else None

            def operator(env: gym.Env) -> PolicyOperator:
                return PolicyOperator.for_run(self.model, config, env, normalizer)

            variants = config.evaluation_env_kwargs
            scores = [score(config.env_id, kwargs, operator, config.eval_episodes) for kwargs in variants]
            success, mean = (float(np.mean(column)) for column in zip(*scores, strict=True))
            entry: dict[str, Any] = {"timesteps": int(self.num_timesteps), "success_rate": success, "mean_return": mean}
            if len(variants) > 1:
                entry["variants"] = [
                    {"env_kwargs": kwargs, "success_rate": s, "mean_return": m} for kwargs, (s, m) in zip(variants, scores, strict=True)
                ]
            self.history.append(entry)
            (out / "evaluations.json").write_text(json.dumps(self.history, indent=1))
            self.logger.record("eval/mean_return", mean)
            self.logger.record("eval/success_rate", success)
            if (success, mean) > self.best:
                self.best = (success, mean)
                self.model.save(str(out / "best_model.zip"))
                if normalizer is not None:
                    normalizer.save(str(out / "best_vecnormalize.pkl"))

    return SeededEvaluation()


def annealed_exploration(schedule: tuple[float, float], total: int) -> Any:
    """A callback that holds PPO's log standard deviation (not learned) at
    ``initial + (final - initial) * progress`` from each rollout's start, ``progress``
    being the share of the ``total`` env steps done."""
    from stable_baselines3.common.callbacks import BaseCallback

    initial, final = schedule

    class AnnealedExploration(BaseCallback):
        def _log_std(self) -> Any:
            return self.model.policy.log_std  # the diagonal Gaussian's parameter (a torch tensor)

        def _on_training_start(self) -> None:
            self._log_std().requires_grad = False

        def _on_rollout_start(self) -> None:
            value = initial + (final - initial) * min(1.0, self.num_timesteps / total)
            self._log_std().data.fill_(value)
            self.logger.record("train/annealed_log_std", value)

        def _on_step(self) -> bool:
            return True

    return AnnealedExploration()
