"""Train an operator policy with stable-baselines3 on a TeleCoop environment.

    python -m learned_operators.train --env TeleCoop/ViaPointReach-v0 --controller fic \
        --algo sac --timesteps 50000 --out runs/reach_fic

Saves ``<out>/policy.zip`` and prints the mean episode return of the trained policy next
to the scripted operator's (when the env has one), over ``--eval-episodes`` seeds.
"""

from __future__ import annotations

import argparse
import pathlib
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

import telecoop_envs  # noqa: F401  (registers the environments)
from learned_operators.policy_operator import ALGORITHMS, PolicyOperator, algorithm_class
from scripted_operators import DrillingOperator, ViaPointReachOperator
from telecoop_envs.teleop.operator_view import Operator

SCRIPTED = {
    "TeleCoop/ViaPointReach-v0": ViaPointReachOperator,
    "TeleCoop/DrillWood-v0": DrillingOperator,
    "TeleCoop/DrillPLA-v0": DrillingOperator,
    "TeleCoop/DrillCarton-v0": DrillingOperator,
}


def evaluate(env_id: str, env_kwargs: dict[str, Any], make_operator: Callable[[gym.Env], Operator], episodes: int) -> float:
    """Mean undiscounted return over seeds 1000..1000+episodes-1."""
    returns = []
    for seed in range(1000, 1000 + episodes):
        env = gym.make(env_id, **env_kwargs)
        operator = make_operator(env)
        obs, _ = env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(operator.act(obs))
            total += float(reward)
            done = terminated or truncated
        env.close()
        returns.append(total)
    return float(np.mean(returns))


def train(
    env_id: str,
    controller: str,
    algo: str,
    timesteps: int,
    out: pathlib.Path,
    seed: int = 0,
    n_envs: int = 1,
) -> pathlib.Path:
    """Train and save a policy; returns the saved file."""
    from stable_baselines3.common.env_util import make_vec_env

    env_kwargs = {"controller": controller}
    vec_env = make_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs)
    model = algorithm_class(algo)("MlpPolicy", vec_env, seed=seed, device="cpu", verbose=0)
    model.learn(total_timesteps=timesteps)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "policy.zip"
    model.save(str(path))
    vec_env.close()
    return path


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="TeleCoop/ViaPointReach-v0")
    parser.add_argument("--controller", default="fic", choices=("fic", "ic"))
    parser.add_argument("--algo", default="sac", choices=ALGORITHMS)
    parser.add_argument("--timesteps", type=int, default=50_000)
    parser.add_argument("--n-envs", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--eval-episodes", type=int, default=3)
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("runs/operator"))
    args = parser.parse_args(argv)
    path = train(args.env, args.controller, args.algo, args.timesteps, args.out, args.seed, args.n_envs)
    print(f"saved {path}")
    env_kwargs = {"controller": args.controller}
    policy = PolicyOperator.load(path, args.algo)
    learned = evaluate(args.env, env_kwargs, lambda env: policy, args.eval_episodes)
    print(f"learned operator: mean return {learned:.2f} over {args.eval_episodes} episodes")
    if args.env in SCRIPTED:
        scripted = evaluate(args.env, env_kwargs, SCRIPTED[args.env], args.eval_episodes)
        print(f"scripted operator: mean return {scripted:.2f}")


if __name__ == "__main__":
    main()
