"""Train an operator policy with stable-baselines3 on any TeleCoop environment.

    python -m learned_operators.train --env TeleCoop/ViaPointReach-v0 --algo sac \
        [--controller fic] [--action-mode via_point] [--delay 0.25] [--timesteps 50000] \
        [--n-envs 4] [--seed 0] [--out runs/reach_sac]
    python -m learned_operators.train --config runs/reach_sac/config.json   # rerun

Hyperparameters come from ``learned_operators/hyperparams.toml`` (per env id and
algorithm, rl-zoo3 style); the command line overrides the step budget and the number of
envs. The run folder gets ``config.json`` (everything needed to rerun it),
``final_model.zip`` with ``vecnormalize.pkl`` (the observation and reward normalisation
at the end, which the policy needs), ``best_model.zip`` with ``best_vecnormalize.pkl``
(the best of the evaluations at the start and every ``eval_freq`` steps, each on the
same selection seeds 1000..., with the normalisation of that moment; the tables report on 3000...), ``evaluations.json``,
``pretraining.json`` (with ``demonstrations``: how well the behaviour clone fits) and ``tb/`` (TensorBoard, in
the train extra). Several envs run in threads of this process
(:mod:`learned_operators.threaded_vec_env`) in the via-point modes, whose steps are mostly
compiled ticks that release the GIL, and in subprocesses (``SubprocVecEnv``) in the haptic
and shared modes, whose 100 Hz steps are mostly Python; ``vec_env`` picks either. A progress bar shows the ETA when ``tqdm`` and ``rich``
are installed. At the end the learned operator's mean return is printed next to the
scripted operator's (when the env has one).
"""

from __future__ import annotations

import argparse
import functools
import importlib.util
import inspect
import json
import pathlib
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

import telecoop_envs  # noqa: F401  (registers the environments)
from controllers.registry import CONTROLLERS
from learned_operators.config import ALGORITHMS, TrainConfig, default_hyperparams
from learned_operators.demonstrations import clone, record
from learned_operators.evaluate import play
from learned_operators.policy_input import PolicyInputWrapper
from learned_operators.policy_operator import PolicyOperator, algorithm_class
from learned_operators.seeds import SELECTION_SEED
from scripted_operators.registry import scripted_operators_for
from telecoop_envs.teleop.operator_view import Operator


def score(env_id: str, env_kwargs: dict[str, Any], make_operator: Callable[[gym.Env], Operator], episodes: int) -> tuple[float, float]:
    """Success rate (``info["is_success"]`` at the end) and mean undiscounted return over
    the selection seeds 1000..1000+episodes-1 (:mod:`learned_operators.seeds`), a fresh env and operator
    per episode."""
    successes, returns = [], []
    for seed in range(SELECTION_SEED, SELECTION_SEED + episodes):
        env = gym.make(env_id, **env_kwargs)
        total, infos = play(env, make_operator(env), seed)
        env.close()
        successes.append(bool(infos[-1].get("is_success", False)))
        returns.append(total)
    return float(np.mean(successes)), float(np.mean(returns))


def _seeded_evaluation(config: TrainConfig, out: pathlib.Path, venv: Any, every: int) -> Any:
    """A callback that, at the start and every ``every`` env steps, scores the policy as it is on the fixed
    evaluation seeds (:func:`score`, deterministic actions, the training's normalisation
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


def _annealed_exploration(schedule: tuple[float, float], total: int) -> Any:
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


def make_env(env_id: str, policy_input: dict[str, Any] | None = None, **kwargs: Any) -> gym.Env:
    """``gym.make`` of a TeleCoop id with ``kwargs``, as the policy sees it when
    ``policy_input`` (:class:`~learned_operators.policy_input.PolicyInput`'s keyword
    arguments) is given. A subprocess worker unpickles this function, which imports this
    module and so registers the ids there too."""
    env = gym.make(env_id, **kwargs)
    return env if policy_input is None else PolicyInputWrapper(env, env_id, **policy_input)


def _training_env(config: TrainConfig, rank: int) -> gym.Env:
    """Training env ``rank`` (its kwargs :meth:`TrainConfig.worker_env_kwargs`), as SB3's
    ``make_vec_env`` builds one: its action space seeded ``seed + rank``, in a ``Monitor``."""
    from stable_baselines3.common.monitor import Monitor

    policy_input = config.policy_input_kwargs if config.shapes_policy_input else None
    env = make_env(config.env_id, policy_input, **config.worker_env_kwargs(rank))
    env.action_space.seed(config.seed + rank)
    return Monitor(env)


def _pretrain(config: TrainConfig, model: Any, normalizer: Any, out: pathlib.Path) -> None:
    """Record ``config.demonstrations`` under every env variant of the run, behaviour-clone
    them into ``model`` (:func:`learned_operators.demonstrations.clone`) and write the
    fit's summary to ``pretraining.json``."""
    demonstrations = config.demonstrations
    assert demonstrations is not None
    recorded = record(config.env_id, config.evaluation_env_kwargs, config.policy_input_kwargs, demonstrations)
    summary = clone(model, normalizer, recorded, demonstrations, config.seed)
    (out / "pretraining.json").write_text(json.dumps(summary, indent=1))


def _checked_algorithm_kwargs(config: TrainConfig, cls: Any) -> dict[str, Any]:
    accepted = set(inspect.signature(cls.__init__).parameters)
    unknown = sorted(set(config.algorithm_kwargs) - accepted)
    if unknown:
        raise ValueError(f"unknown {config.algo.upper()} hyperparameter(s) {unknown}")
    return config.algorithm_kwargs


def _subproc_vec_env() -> type:
    from stable_baselines3.common.vec_env import SubprocVecEnv

    return SubprocVecEnv


def _threaded_vec_env() -> type:
    from learned_operators.threaded_vec_env import ThreadedVecEnv

    return ThreadedVecEnv


# the config's vec_env -> its SB3 VecEnv class (imported when asked for: SB3 is the train extra's)
VEC_ENVS: dict[str, Callable[[], type]] = {"subproc": _subproc_vec_env, "threaded": _threaded_vec_env}


def train(config: TrainConfig, out: pathlib.Path, progress: bool = True) -> pathlib.Path:
    """Run ``config``; returns the run folder ``out`` (see the module docstring)."""
    import torch
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecNormalize

    torch.set_num_threads(1)  # the policies are small MLPs: threads only contend with the env workers
    cls = algorithm_class(config.algo)
    kwargs = _checked_algorithm_kwargs(config, cls)
    n_envs, normalize = int(config.hyperparams.get("n_envs", 1)), bool(config.hyperparams.get("normalize", True))
    vec_cls = VEC_ENVS[config.vec_env]() if n_envs > 1 else DummyVecEnv
    venv: VecEnv = vec_cls([functools.partial(_training_env, config, rank) for rank in range(n_envs)])
    venv.seed(config.seed)
    if normalize:
        venv = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=float(kwargs.get("gamma", 0.99)))
    out.mkdir(parents=True, exist_ok=True)
    config.save(out)
    tensorboard = str(out / "tb") if importlib.util.find_spec("tensorboard") is not None else None
    policy: Any = "MlpPolicy"
    if config.privileged_critic:
        from learned_operators.privileged_critic import PrivilegedCriticPolicy

        policy = PrivilegedCriticPolicy
        actor_dim = int(venv.get_attr("actor_observation_dim")[0])
        kwargs = {**kwargs, "policy_kwargs": {**kwargs.get("policy_kwargs", {}), "actor_observation_dim": actor_dim}}
    model = cls(policy, venv, seed=config.seed, device="cpu", verbose=0, tensorboard_log=tensorboard, **kwargs)
    if config.demonstrations is not None:
        _pretrain(config, model, venv if isinstance(venv, VecNormalize) else None, out)
    total = int(config.hyperparams.get("n_timesteps", 10_000))
    callbacks = [_seeded_evaluation(config, out, venv, config.eval_freq)]
    if config.log_std_schedule is not None:
        callbacks.append(_annealed_exploration(config.log_std_schedule, total))
    bar = progress and all(importlib.util.find_spec(m) is not None for m in ("tqdm", "rich"))
    model.learn(total_timesteps=total, callback=CallbackList(callbacks), progress_bar=bar)
    model.save(str(out / "final_model.zip"))
    if isinstance(venv, VecNormalize):
        venv.save(str(out / "vecnormalize.pkl"))
    venv.close()
    return out


def config_from_args(args: argparse.Namespace) -> TrainConfig:
    """The run's config: ``--config``'s, or the hyperparameter table's with the command
    line's overrides."""
    if args.config is not None:
        return TrainConfig.load(args.config)
    hyperparams = default_hyperparams(args.env, args.algo)
    if args.timesteps is not None:
        hyperparams["n_timesteps"] = args.timesteps
    if args.n_envs is not None:
        hyperparams["n_envs"] = args.n_envs
    env_kwargs: dict[str, Any] = {"controller": args.controller, "action_mode": args.action_mode, "delay": args.delay}
    return TrainConfig(args.env, args.algo, env_kwargs, hyperparams, args.seed, args.eval_freq, args.eval_episodes)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="TeleCoop/ViaPointReach-v0")
    parser.add_argument("--algo", default="sac", choices=ALGORITHMS)
    parser.add_argument("--controller", default="fic", choices=sorted(CONTROLLERS))
    parser.add_argument("--action-mode", default="via_point", choices=("via_point", "via_point_impedance", "haptic", "shared"))
    parser.add_argument("--delay", type=float, default=0.0, help="one-way channel delay, s")
    parser.add_argument("--timesteps", type=int, default=None, help="env steps (default: the hyperparameter table's)")
    parser.add_argument("--n-envs", type=int, default=None, help="parallel envs (default: the table's)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--eval-freq", type=int, default=5_000, help="env steps between evaluations")
    parser.add_argument("--eval-episodes", type=int, default=3)
    parser.add_argument("--config", type=pathlib.Path, default=None, help="rerun a saved config.json")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("runs/operator"))
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    try:
        config = config_from_args(args)
    except ValueError as exc:
        parser.error(str(exc))
    out = train(config, args.out, progress=not args.no_progress)
    print(f"saved {out}")
    success, mean = score(config.env_id, config.env_kwargs, lambda env: PolicyOperator.load(out, env), config.eval_episodes)
    print(f"learned operator: success {success:.2f}, mean return {mean:.2f} over {config.eval_episodes} episodes")
    scripted = scripted_operators_for(config.env_kwargs.get("action_mode", "via_point"))
    if config.env_id in scripted:
        success, mean = score(config.env_id, config.env_kwargs, scripted[config.env_id], config.eval_episodes)
        print(f"scripted operator: success {success:.2f}, mean return {mean:.2f}")


if __name__ == "__main__":
    main()
