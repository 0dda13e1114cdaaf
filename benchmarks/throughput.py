"""Throughput of training and of sweeps on this machine, measured side by side in one run.

    python -m benchmarks.throughput [--steps 4000] [--workers 1 2 4] [--quick] [--out results]

- single env: ``env.step`` per second of ``TeleCoop/ViaPointReach-v0`` with random actions
  in this process (no vectorisation);
- vectorised env: steps per second (summed over the envs) of SB3's ``SubprocVecEnv``
  (one worker process per env) and of the threaded vector env
  (``learned_operators.threaded_vec_env.ThreadedVecEnv``: the envs in threads of this
  process, as many threads as cores) and of Ray actors
  (``learned_operators.ray_vec_env.RayVecEnv``: one actor per env on a local Ray) with 1,
  2, 4 and 8 envs, random actions;
- training: env steps per second of PPO ``learn()`` (the suite's ViaPointReach
  hyperparameters: VecNormalize, 512 steps per env per rollout, 10 epochs) with 1, 2
  and 4 envs on either vector env, the updates included;
- sweep: the wall time of one small evaluation sweep (scripted operator, FIC and IC, 0 and
  0.25 s delay, 2 seeds: 8 episodes) serial and as Ray tasks on a local Ray of 2 workers
  (the Ray start is timed separately), with the results checked equal.

This machine has 2 cores: 4 workers share them. Writes ``results/throughput.json``.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import time
from typing import Any

import gymnasium as gym
import numpy as np

import telecoop_envs  # noqa: F401  (registers the environments)
from run_tools.parallel import Parallelism, map_cells
from run_tools.results_file import write_json

ENV_ID = "TeleCoop/ViaPointReach-v0"
VECTOR_ENVS = ("subproc", "threaded", "ray")  # learned_operators.training_envs.VEC_ENVS


def single_env_rate(steps: int) -> float:
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    env.action_space.seed(0)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    rate = steps / (time.perf_counter() - start)
    env.close()
    return rate


def vector_env_rate(n_envs: int, steps: int, vec_env: str) -> float:
    from stable_baselines3.common.env_util import make_vec_env

    from learned_operators.training_envs import VEC_ENVS, make_env

    venv = make_vec_env(make_env, n_envs=n_envs, seed=0, env_kwargs={"env_id": ENV_ID}, vec_env_cls=VEC_ENVS[vec_env]())
    venv.reset()
    rng, shape = np.random.default_rng(0), (n_envs, *(venv.action_space.shape or ()))
    rounds = max(steps // n_envs, 1)
    start = time.perf_counter()
    for _ in range(rounds):
        venv.step(rng.uniform(-1.0, 1.0, shape).astype(np.float32))
    rate = rounds * n_envs / (time.perf_counter() - start)
    venv.close()
    return rate


def training_rate(n_envs: int, steps: int, vec_env: str) -> float:
    import pathlib
    import tempfile

    from learned_operators.config import TrainConfig, default_hyperparams
    from learned_operators.train import train

    hyperparams = default_hyperparams(ENV_ID, "ppo") | {"n_envs": n_envs, "n_timesteps": steps, "vec_env": vec_env}
    config = TrainConfig(ENV_ID, "ppo", {}, hyperparams, seed=0, eval_freq=10**9, eval_episodes=1)
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        train(config, pathlib.Path(folder), progress=False)
        return steps / (time.perf_counter() - start)


def sweep_times() -> dict[str, Any]:
    from learned_operators.evaluate import run_episode
    from learned_operators.seeds import REPORT_SEED

    grid = [("fic", 0.0), ("fic", 0.25), ("ic", 0.0), ("ic", 0.25)]
    cells: list[tuple[Any, ...]] = [(ENV_ID, {}, "scripted", c, d, REPORT_SEED + s) for c, d in grid for s in range(2)]
    start = time.perf_counter()
    serial = map_cells(run_episode, cells, Parallelism("serial"))
    serial_s = time.perf_counter() - start
    import ray

    start = time.perf_counter()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    ray_start_s = time.perf_counter() - start
    try:
        start = time.perf_counter()
        on_ray = map_cells(run_episode, cells, Parallelism("ray", workers=2))  # on the Ray started above
        ray_s = time.perf_counter() - start
    finally:
        ray.shutdown()
    return {"episodes": len(cells), "serial_s": serial_s, "ray_2_workers_s": ray_s, "ray_start_s": ray_start_s,
            "speed_up": serial_s / ray_s, "identical": serial == on_ray}  # fmt: skip


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=4000, help="env steps per measurement")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2, 4, 8], help="envs per vector env")
    parser.add_argument("--quick", action="store_true", help="CI size: 600 steps, 1 and 2 envs, no Ray sweep")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"))
    args = parser.parse_args(argv)
    steps, workers = (600, [1, 2]) if args.quick else (args.steps, args.workers)
    if steps < 1 or any(w < 1 for w in workers):
        parser.error("--steps and --workers must be >= 1")
    results: dict[str, Any] = {"cpus": os.cpu_count(), "single_env_steps_per_s": single_env_rate(steps)}
    for vec_env in VECTOR_ENVS:
        results[f"{vec_env}_vector_env_steps_per_s"] = {str(n): vector_env_rate(n, steps, vec_env) for n in workers}
        results[f"{vec_env}_training_steps_per_s"] = {str(n): training_rate(n, max(steps, 1024 * n), vec_env) for n in workers if n <= 4}
    if not args.quick:
        results["sweep"] = sweep_times()
    options = " --quick" if args.quick else f" --steps {steps} --workers {' '.join(map(str, workers))}"
    command = "python -m benchmarks.throughput" + options
    path = write_json(args.out, "throughput", results, command)
    print(f"single env: {results['single_env_steps_per_s']:.0f} steps/s")
    for vec_env in VECTOR_ENVS:
        for n in workers:
            training = results[f"{vec_env}_training_steps_per_s"].get(str(n))
            print(f"{vec_env}, {n} env(s): vector env {results[f'{vec_env}_vector_env_steps_per_s'][str(n)]:.0f} steps/s"
                  + ("" if training is None else f", PPO training {training:.0f} steps/s"))  # fmt: skip
    if "sweep" in results:
        sweep = results["sweep"]
        print(f"sweep of {sweep['episodes']} episodes: serial {sweep['serial_s']:.1f} s, Ray (2 workers) {sweep['ray_2_workers_s']:.1f} s "
              f"(+ {sweep['ray_start_s']:.1f} s to start Ray), identical: {sweep['identical']}")  # fmt: skip
    print(f"wrote {path}")
    return results


if __name__ == "__main__":
    main()
