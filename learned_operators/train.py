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
``training_episodes.json`` (each training episode's divergence and peak forces:
:func:`~learned_operators.callbacks.training_safety`), ``pretraining.json`` (with
``demonstrations``: how well the behaviour clone fits) and ``tb/`` (TensorBoard, in
the train extra). The run is one pipeline, each step in its own module: the config
(:mod:`~learned_operators.config`) -> the training envs (:mod:`~learned_operators.training_envs`)
-> demonstrations cloned into the model, if any (:mod:`~learned_operators.demonstrations`)
-> the algorithm (:mod:`~learned_operators.algorithm`) -> its callbacks
(:mod:`~learned_operators.callbacks`) -> the artifacts, written here. Several envs run in threads of this process
(:mod:`learned_operators.threaded_vec_env`) in the via-point modes, whose steps are mostly
compiled ticks that release the GIL, and in subprocesses (``SubprocVecEnv``) in the haptic
and shared modes, whose 100 Hz steps are mostly Python; ``vec_env`` picks either. A progress bar shows the ETA when ``tqdm`` and ``rich``
are installed. At the end the learned operator's mean return is printed next to the
scripted operator's (when the env has one).
"""

from __future__ import annotations

import argparse
import importlib.util
import pathlib
from typing import Any

from controllers.registry import CONTROLLERS
from learned_operators.algorithm import build_model
from learned_operators.callbacks import annealed_exploration, seeded_evaluation, training_safety
from learned_operators.config import ALGORITHMS, TrainConfig, default_hyperparams
from learned_operators.demonstrations import pretrain
from learned_operators.episodes import score
from learned_operators.policy_operator import PolicyOperator
from learned_operators.training_envs import vectorised_envs
from scripted_operators.registry import scripted_operators_for


def train(config: TrainConfig, out: pathlib.Path, progress: bool = True) -> pathlib.Path:
    """Run ``config``, one step after the other: the training envs, the demonstrations
    (if any) cloned into the model, the algorithm's learning with its callbacks, and the
    artifacts; returns the run folder ``out`` (see the module docstring)."""
    import torch
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)  # the policies are small MLPs: threads only contend with the env workers
    venv = vectorised_envs(config, gamma=float(config.algorithm_kwargs.get("gamma", 0.99)))
    normalizer = venv if isinstance(venv, VecNormalize) else None
    out.mkdir(parents=True, exist_ok=True)
    config.save(out)
    try:
        model = build_model(config, venv, out)
    except (ValueError, ImportError):
        venv.close()
        raise
    if config.demonstrations is not None:
        pretrain(config, model, normalizer, out)
    total = int(config.hyperparams.get("n_timesteps", 10_000))
    callbacks = [seeded_evaluation(config, out, venv, config.eval_freq), training_safety(out)]
    if config.log_std_schedule is not None:
        callbacks.append(annealed_exploration(config.log_std_schedule, total))
    bar = progress and all(importlib.util.find_spec(m) is not None for m in ("tqdm", "rich"))
    model.learn(total_timesteps=total, callback=CallbackList(callbacks), progress_bar=bar)
    model.save(str(out / "final_model.zip"))
    if normalizer is not None:
        normalizer.save(str(out / "vecnormalize.pkl"))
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
