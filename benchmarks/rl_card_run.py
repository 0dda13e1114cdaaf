"""One training run of the RL card at its real budget, kept as a record that can be committed.

    python -m benchmarks.rl_card_run --env TeleCoop/ViaPointReach-v1 --algo ppo \
        [--controller fic] [--seed 0] [--timesteps 1000000] [--episodes 10] \
        [--runs runs/rl_card] [--out results/rl_card_runs]
    python -m benchmarks.rl_card_run --env TeleCoop/ViaPointReach-v1 --baseline scripted [--controller fic]

The card at a real budget is about a hundred core-hours on this suite's 2-core reference
machine (PPO trains at about 140 env steps/s on one core, SAC at about 25), so it is made
one run at a time, over many sessions, each run a pure function of its arguments. A run
trains PPO or SAC from scratch (the ``rl-card`` tables of
``learned_operators/hyperparams.toml``: no residual, no demonstrations, every field seen,
one env, no channel delay) under ``--controller`` for ``--timesteps`` env steps, with
:data:`CURVE_POINTS` selection evaluations of :data:`CURVE_EPISODES` episodes each (seeds
1000..., which also pick the best checkpoint), then plays the best checkpoint on the
report seeds 3000... that neither training nor selection saw.

The record, ``<out>/<task>-<controller>-<algo>-seed<k>.json``, holds the config, the wall
time, the learning curve, what training did to the robot (:func:`safety_by_stage`: the
training episodes' divergences and peak forces in :data:`SAFETY_STAGES` stages of the
budget) and every report episode. The models stay in ``--runs`` (git-ignored).
``--variant`` trains one of an ablation's changes to the card's run (:data:`VARIANTS`;
its records go to ``--out results/rl_ablation`` by convention).
``--baseline random|scripted`` plays that operator on the same report seeds instead
(``<out>/<task>-<controller>-<operator>.json``): what a run is read against. The report
gathers every record into one table (``python -m benchmarks.report``); after each record,
the folder's learning curves are redrawn into ``<out>.png`` (:mod:`benchmarks.rl_card_curves`).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import time
from typing import Any

import numpy as np

import telecoop_envs
from benchmarks import rl_card_curves
from controllers.registry import CONTROLLERS
from learned_operators.config import ALGORITHMS, TrainConfig, default_hyperparams
from learned_operators.evaluate import run_episode
from learned_operators.seeds import REPORT_SEED
from learned_operators.train import train
from run_tools.results_file import write_json

CARD_TABLE = "rl-card"  # the hyperparameter tables of the card's from-scratch runs
CURVE_POINTS = 20  # selection evaluations after the one at the start
CURVE_EPISODES = 5  # selection episodes per evaluation
SAFETY_STAGES = 10  # stages of the budget the training episodes' safety is summarised over
# What an ablation changes in a card run (what standard SB3 PPO and SAC need here): the
# training's hyperparameters and env kwargs on top of the card's. The report episodes play
# the registered env, so every variant is scored on the same task and reward, with the
# variant's "action_kwargs" only: the env kwargs that change what an action means.
VARIANTS: dict[str, dict[str, dict[str, Any]]] = {
    "card": {},
    # each action moves the set-points by up to max_position_step / max_rotation_step from
    # where they are, instead of placing them in the workspace box
    "delta": {"env_kwargs": {"target_mode": "delta"}, "action_kwargs": {"target_mode": "delta"}},
    "held-5": {"hyperparams": {"decision_interval": 5}},  # each decision held 5 env steps (0.5 s)
    "sparse": {"env_kwargs": {"reward_type": "sparse"}},  # the success events only
    "unnormalised": {"hyperparams": {"normalize": False}},  # no VecNormalize of observations and rewards
    # ViaPointReach: reward_placing, potential-based shaping on the set-points' distance cost
    # to the targets (the env's placing_weight), 10 times the TCPs' weights, so a placement
    # 0.3 m nearer its target earns 3 per arm on the step it is made (python -m
    # benchmarks.reach_miss: the card's PPO points at its targets rather than placing on them)
    "placing": {"env_kwargs": {"placing_weight": 10.0}},
    # ViaPointReach: reward_setpoint, the same cost every step at the TCPs' weights (the
    # placing potential's credit is taken back the next step: see the env's Rewards)
    "setpoint-cost": {"env_kwargs": {"setpoint_cost_weight": 1.0}},
    # PPO only: exploration noise of std e^-2 = 0.14 of the action range's half-width at
    # the start, not SB3's 1 (rl-zoo3's tuned MuJoCo PPO entries, hyperparams/ppo.yml:
    # HalfCheetah-v3, Hopper-v3, Humanoid-v3), so a set-point is tried within a few cm of
    # where the policy puts it rather than anywhere in the workspace box
    "quiet": {"hyperparams": {"policy_kwargs": {"log_std_init": -2.0}}},
    # PPO only: tanh-squashed actions (SB3 squashes only with gSDE, Raffin et al. 2022's
    # state-dependent exploration, resampled every 4 decisions as rl-zoo3 does), so a mean
    # cannot drift past the action bounds, where a clipped Gaussian's gradient keeps pushing
    # it (Fujita and Maeda 2018), as it does the card's PPO (python -m benchmarks.reach_miss)
    "squashed": {"hyperparams": {"use_sde": True, "sde_sample_freq": 4, "policy_kwargs": {"squash_output": True}}},
    # SAC only: the goal-conditioned task (telecoop_envs.goal_conditioned) on its sparse goal
    # reward, with hindsight experience replay relabelling 4 goals per transition from the
    # episode's future (Andrychowicz et al. 2017's best strategy, SB3's defaults)
    "her": {
        "hyperparams": {
            "goal_reward": "sparse",
            "replay_buffer_class": "HerReplayBuffer",
            "replay_buffer_kwargs": {"n_sampled_goal": 4, "goal_selection_strategy": "future"},
        }
    },
}


def _stem(env_id: str, controller: str) -> str:
    """What every record's file name starts with, e.g. ``viapointreach-v1-fic``."""
    return f"{env_id.split('/')[-1].lower()}-{controller}"


def run_name(env_id: str, controller: str, algo: str, seed: int, variant: str = "card") -> str:
    """The record's file stem, e.g. ``viapointreach-v1-fic-ppo-seed0`` (``-held-5`` appended
    for a variant other than the card's)."""
    return f"{_stem(env_id, controller)}-{algo}-seed{seed}" + ("" if variant == "card" else f"-{variant}")


def card_config(env_id: str, algo: str, controller: str, seed: int, timesteps: int, variant: str = "card") -> TrainConfig:
    """The card's from-scratch run of ``algo`` on ``env_id`` under ``controller`` for
    ``timesteps`` env steps, changed as :data:`VARIANTS` says for ``variant``. SB3 counts
    decisions: with each held ``decision_interval`` env steps, the run makes
    ``timesteps // decision_interval`` of them, so every variant gets the same env steps."""
    change = VARIANTS[variant]
    hyperparams = {**default_hyperparams(CARD_TABLE, algo), **change.get("hyperparams", {})}
    decisions = max(1, timesteps // int(hyperparams.get("decision_interval", 1)))
    hyperparams["n_timesteps"] = decisions
    env_kwargs = {"controller": controller, **change.get("env_kwargs", {})}
    every = max(1, decisions // CURVE_POINTS)
    return TrainConfig(env_id, algo, env_kwargs, hyperparams, seed=seed, eval_freq=every, eval_episodes=CURVE_EPISODES)


def safety_by_stage(episodes: list[dict[str, Any]], timesteps: int, stages: int = SAFETY_STAGES) -> list[dict[str, Any]]:
    """The training episodes (:func:`learned_operators.callbacks.training_safety`) in
    ``stages`` equal stages of the ``timesteps`` budget, by the env step each ended at: per
    stage the episodes, the diverged ones, and the median and largest of the episodes' peak
    flange and commanded forces (N)."""
    out = []
    for k in range(stages):
        low, high = k * timesteps / stages, (k + 1) * timesteps / stages
        stage = [e for e in episodes if low < e["timesteps"] <= high]
        row: dict[str, Any] = {"until": int(high), "episodes": len(stage), "diverged": sum(e["diverged"] for e in stage)}
        for key in ("peak_flange_force_n", "peak_commanded_force_n"):
            values = np.array([e[key] for e in stage])
            row[key] = {"median": float(np.median(values)), "max": float(values.max())} if values.size else None
        out.append(row)
    return out


def run(
    env_id: str, algo: str, controller: str, seed: int, timesteps: int, episodes: int, runs: pathlib.Path, variant: str = "card"
) -> dict[str, Any]:
    """Train the card's run (or its ``variant``) into ``runs`` and report its best checkpoint
    (see the module doc)."""
    config = card_config(env_id, algo, controller, seed, timesteps, variant)
    action_kwargs = VARIANTS[variant].get("action_kwargs", {})
    folder = runs / run_name(env_id, controller, algo, seed, variant)
    start = time.perf_counter()
    train(config, folder, progress=False)
    wall_s = time.perf_counter() - start
    training_episodes = json.loads((folder / "training_episodes.json").read_text())
    training = {"episodes": len(training_episodes), "diverged": sum(e["diverged"] for e in training_episodes)}
    interval = config.decision_interval
    return {
        "config": dataclasses.asdict(config),
        "variant": variant,
        "env_steps": timesteps,
        "wall_s": wall_s,
        "env_steps_per_s": timesteps / wall_s,
        # the curve's and the stages' steps are SB3's (decisions): env steps are decision_interval times as many
        "decision_interval": interval,
        "curve": json.loads((folder / "evaluations.json").read_text()),
        "training": {**training, "by_stage": safety_by_stage(training_episodes, int(config.hyperparams["n_timesteps"]))},
        "report_seeds": f"{REPORT_SEED}-{REPORT_SEED + episodes - 1}",
        "report_env_kwargs": {"controller": controller, **action_kwargs},
        "report": report_episodes(env_id, str(folder), controller, episodes, action_kwargs),
    }


BASELINES = ("random", "scripted")


def report_episodes(
    env_id: str, operator: str, controller: str, episodes: int, action_kwargs: dict[str, Any] | None = None
) -> list[dict[str, Any]]:
    """``operator`` (a run folder or a :data:`BASELINES` name) on the report seeds
    3000... under ``controller``, no delay, the env made with ``action_kwargs`` (what the
    operator's actions mean): each episode's seed, return, success, divergence and task
    metrics."""
    played = [run_episode(env_id, action_kwargs or {}, operator, controller, 0.0, REPORT_SEED + e) for e in range(episodes)]
    return [
        {"seed": r.seed, "return": r.episode_return, "success": r.success, "diverged": r.diverged, "metrics": r.metrics} for r in played
    ]


def main(argv: list[str] | None = None) -> pathlib.Path:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", required=True, choices=sorted(telecoop_envs.ENVIRONMENTS))
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--algo", choices=ALGORITHMS, help="train this algorithm from scratch")
    what.add_argument("--baseline", choices=BASELINES, help="play this operator on the report seeds instead")
    parser.add_argument("--controller", default="fic", choices=sorted(CONTROLLERS))
    parser.add_argument("--seed", type=int, default=0, help="the training seed")
    parser.add_argument("--variant", choices=sorted(VARIANTS), default="card", help="an ablation's change to the card's run")
    parser.add_argument("--timesteps", type=int, default=1_000_000, help="env steps of training")
    parser.add_argument("--episodes", type=int, default=10, help="report episodes (seeds 3000...)")
    parser.add_argument("--runs", type=pathlib.Path, default=pathlib.Path("runs/rl_card"), help="where the models go")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results/rl_card_runs"), help="where the record goes")
    args = parser.parse_args(argv)
    if args.timesteps < CURVE_POINTS or args.episodes < 1:
        parser.error(f"--timesteps must be >= {CURVE_POINTS} and --episodes >= 1")
    if args.baseline is not None:
        report = report_episodes(args.env, args.baseline, args.controller, args.episodes)
        command = (
            f"python -m benchmarks.rl_card_run --env {args.env} --baseline {args.baseline} --controller {args.controller} "
            f"--episodes {args.episodes}"
        )
        payload = {"env_id": args.env, "operator": args.baseline, "controller": args.controller,
                   "report_seeds": f"{REPORT_SEED}-{REPORT_SEED + args.episodes - 1}", "report": report}  # fmt: skip
        name = f"{_stem(args.env, args.controller)}-{args.baseline}"
        record, path = payload, write_json(args.out, name, payload, command)
    else:
        record = run(args.env, args.algo, args.controller, args.seed, args.timesteps, args.episodes, args.runs, args.variant)
        command = (
            f"python -m benchmarks.rl_card_run --env {args.env} --algo {args.algo} --controller {args.controller} "
            f"--seed {args.seed} --timesteps {args.timesteps} --episodes {args.episodes}"
            + ("" if args.variant == "card" else f" --variant {args.variant}")
        )
        path = write_json(args.out, run_name(args.env, args.controller, args.algo, args.seed, args.variant), record, command)
    rl_card_curves.plot(rl_card_curves.load_records(args.out), args.out.with_suffix(".png"))
    successes = sum(r["success"] for r in record["report"])
    print(f"{path}: {successes}/{args.episodes} report successes, mean return {np.mean([r['return'] for r in record['report']]):.2f}")
    return path


if __name__ == "__main__":
    main()
