"""What runs inside a training run's learning loop (SB3 callbacks): the seeded evaluation
that keeps the best checkpoint, the log of how safely the training episodes went, and
PPO's annealed exploration noise."""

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


ARMS = ("left", "right")
SAFETY_LOG_EVERY = 50  # training episodes between rewrites of the safety log, so a cut-off run keeps most of it


def peak_arm_force(info: dict[str, Any], key: str) -> float:
    """The larger arm's force magnitude (N) of the wrench ``info[arm][key]`` (its first three
    components, world frame), non-finite values (a diverged step) left out; 0 when no arm has it."""
    forces = [float(np.linalg.norm(info[arm][key][:3])) for arm in ARMS if isinstance(info.get(arm), dict) and key in info[arm]]
    finite = [f for f in forces if np.isfinite(f)]
    return max(finite, default=0.0)


def training_safety(out: pathlib.Path) -> Any:
    """A callback that books every training episode as it ends: the env steps so far, whether
    it diverged (``info["failure"]`` and ``info["diverged"]``) and its peak forces (N) over
    both arms, the flange's measured force (``flange_wrench``) and the controller's commanded
    force (``commanded_wrench``); written to ``training_episodes.json`` every
    :data:`SAFETY_LOG_EVERY` episodes and at the end. What a policy does to the robot while it
    learns, which the evaluations of its deterministic checkpoints do not see."""
    from stable_baselines3.common.callbacks import BaseCallback

    class TrainingSafety(BaseCallback):
        def _on_training_start(self) -> None:
            self.episodes: list[dict[str, Any]] = []
            self._flange = np.zeros(self.training_env.num_envs)
            self._commanded = np.zeros(self.training_env.num_envs)

        def _on_step(self) -> bool:
            for i, (info, done) in enumerate(zip(self.locals["infos"], self.locals["dones"], strict=True)):
                self._flange[i] = max(self._flange[i], peak_arm_force(info, "flange_wrench"))
                self._commanded[i] = max(self._commanded[i], peak_arm_force(info, "commanded_wrench"))
                if done:
                    self.episodes.append({
                        "timesteps": int(self.num_timesteps), "diverged": bool(info.get("diverged", False)),
                        "failure": info.get("failure"), "peak_flange_force_n": float(self._flange[i]),
                        "peak_commanded_force_n": float(self._commanded[i]),
                    })  # fmt: skip
                    self._flange[i] = self._commanded[i] = 0.0
                    if len(self.episodes) % SAFETY_LOG_EVERY == 0:
                        self._write()
            return True

        def _on_training_end(self) -> None:
            self._write()

        def _write(self) -> None:
            (out / "training_episodes.json").write_text(json.dumps(self.episodes))

    return TrainingSafety()
