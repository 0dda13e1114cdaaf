"""The RL baseline card: how hard each registered env is for standard RL at a stated budget.

    python -m benchmarks.rl_card [--envs ID ...] [--timesteps 5000] [--seeds 0 1 2]
        [--episodes 5] [--backend ray --workers 2] [--update] [--quick]

Per env, under FIC with no channel delay: the random operator, the scripted one, PPO and
SAC trained from scratch (the ``rl-card`` tables of ``learned_operators/hyperparams.toml``:
no residual, no demonstrations, every field seen, one env) for ``--timesteps`` env steps
at each training seed, and the policies shipped for the env in its via-point action mode. Training runs are a sweep
(:mod:`learned_operators.sweep`), each run a task of the chosen backend. Each run keeps
the checkpoint best on the selection seeds 1000... (evaluated at the start and four times
more); the card reports every operator on the report seeds 3000... that neither training
nor selection saw (:mod:`learned_operators.seeds`).

Reported per operator: the mean return with its 95 % Student-t interval (for PPO and SAC
over the training seeds, each seed's return the mean of its report episodes; for the
others over the episodes), the success rate (``info["is_success"]`` at the end) pooled
over all report episodes with Wilson's interval (pooling ignores that a seed's episodes
share a policy), and each run's training wall time. The learning curve per env plots the
selection evaluations' mean return against env steps, mean and range over the seeds.
Writes ``results/rl_card.json`` and ``results/rl_card_<task>.png``. With ``--update`` only
the ``--envs`` given are rerun and replace their entries in the existing card, which must
have the same budget, training seeds and report episodes (every run being a pure function
of its config and seed, the other entries are what a full rerun gives); the card records
each update's command and envs under ``updates``.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import tempfile
import time
from typing import Any

import numpy as np

import telecoop_envs
from benchmarks.intervals import mean_interval, proportion_interval
from benchmarks.names import rl_card_image
from learned_operators.config import TrainConfig, default_hyperparams
from learned_operators.evaluate import run_episode
from learned_operators.policy_operator import MODELS_FOLDER, shipped_policies
from learned_operators.seeds import REPORT_SEED
from learned_operators.sweep import plan, run_sweep
from run_tools.figures import save_figure
from run_tools.parallel import add_parallel_arguments, map_cells, parallelism
from run_tools.results_file import write_json

CARD_TABLE = "rl-card"  # the hyperparameter tables of the card's from-scratch runs
ALGOS = ("ppo", "sac")
EVALUATIONS = 4  # selection evaluations after the one at the start: the learning curve's points
QUICK = {"timesteps": 256, "seeds": [0], "episodes": 1}


def shipped_for(env_id: str) -> list[str]:
    """The shipped policies trained on ``env_id`` in the card's setting, its default action
    mode (a haptic-mode policy acts on other spaces)."""
    names = []
    for name in shipped_policies():
        config = TrainConfig.load(MODELS_FOLDER / name / "config.json")
        if config.env_id == env_id and config.env_kwargs.get("action_mode", "via_point") == "via_point":
            names.append(name)
    return names


def training_configs(env_id: str, timesteps: int) -> dict[str, TrainConfig]:
    """PPO's and SAC's from-scratch runs on ``env_id`` at ``timesteps`` env steps."""
    every = max(1, timesteps // EVALUATIONS)
    return {
        f"{env_id.split('/')[-1]}-{algo}": TrainConfig(
            env_id, algo, {}, {**default_hyperparams(CARD_TABLE, algo), "n_timesteps": timesteps}, eval_freq=every, eval_episodes=1
        )
        for algo in ALGOS
    }


def _return_row(returns: list[float], successes: list[bool]) -> dict[str, Any]:
    return {"return": mean_interval(returns), "success": proportion_interval(int(sum(successes)), len(successes))}


def card(env_ids: list[str], timesteps: int, seeds: list[int], episodes: int, where: Any, runs_folder: pathlib.Path) -> dict[str, Any]:
    """Every env's card (see the module doc)."""
    configs = {name: config for env_id in env_ids for name, config in training_configs(env_id, timesteps).items()}
    trained = run_sweep(plan(configs, seeds, runs_folder), where)
    operators = {env_id: ["random", "scripted", *shipped_for(env_id)] for env_id in env_ids}
    cells: list[tuple[Any, ...]] = [
        (env_id, {}, name, "fic", 0.0, REPORT_SEED + e) for env_id in env_ids for name in operators[env_id] for e in range(episodes)
    ]
    cells += [(configs[r["name"]].env_id, {}, r["folder"], "fic", 0.0, REPORT_SEED + e) for r in trained for e in range(episodes)]
    results = map_cells(run_episode, cells, where)
    by_operator: dict[tuple[str, str], list[Any]] = {}
    for cell, result in zip(cells, results, strict=True):
        by_operator.setdefault((cell[0], cell[2]), []).append(result)
    out: dict[str, Any] = {}
    for env_id in env_ids:
        rows = {}
        for name in operators[env_id]:
            episodes_run = by_operator[(env_id, name)]
            rows[name] = _return_row([r.episode_return for r in episodes_run], [r.success for r in episodes_run])
        for algo in ALGOS:
            runs = [r for r in trained if configs[r["name"]].env_id == env_id and configs[r["name"]].algo == algo]
            per_seed = [by_operator[(env_id, r["folder"])] for r in runs]
            row = _return_row([float(np.mean([e.episode_return for e in s])) for s in per_seed], [e.success for s in per_seed for e in s])
            row["wall_s"] = [r["wall_s"] for r in runs]
            row["diverged"] = sum(e.diverged for s in per_seed for e in s)
            row["curves"] = [[(e["timesteps"], e["mean_return"]) for e in r["evaluations"]] for r in runs]
            rows[f"{algo} from scratch"] = row
        out[env_id] = {"operators": rows, "episode_steps": telecoop_envs.ENVIRONMENTS[env_id][1]}
    return out


def _card_to_update(path: pathlib.Path, payload: dict[str, Any], parser: argparse.ArgumentParser) -> dict[str, Any]:
    """The card at ``path`` that ``--update`` replaces entries of; it must have been made
    with the budget, seeds and setting in ``payload`` (parser error otherwise)."""
    if not path.is_file():
        parser.error(f"--update needs an existing card at {path}")
    existing: dict[str, Any] = json.loads(path.read_text())
    differing = [key for key, value in payload.items() if existing.get(key) != value]
    if differing:
        parser.error(f"--update: the card at {path} was made with other {', '.join(differing)}; rerun the whole card instead")
    return existing


def plot(env_id: str, rows: dict[str, Any], timesteps: int, path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    for algo in ALGOS:
        curves = rows[f"{algo} from scratch"]["curves"]
        steps = [s for s, _ in curves[0]]
        values = np.array([[v for _, v in c] for c in curves])
        ax.plot(steps, values.mean(axis=0), marker="o", label=f"{algo.upper()} (mean of {len(curves)} seeds)")
        ax.fill_between(steps, values.min(axis=0), values.max(axis=0), alpha=0.2)
    for name in ("random", "scripted"):
        colour = "grey" if name == "random" else "black"
        ax.axhline(rows[name]["return"]["mean"], linestyle="--", color=colour, label=f"{name} (report seeds)")
    ax.set_xlabel("env steps")
    ax.set_ylabel("return (selection seeds 1000...)")
    ax.set_title(f"{env_id}: from scratch, {timesteps} env steps")
    ax.legend(fontsize=7)
    save_figure(fig, path)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--envs", nargs="+", default=sorted(telecoop_envs.ENVIRONMENTS), choices=sorted(telecoop_envs.ENVIRONMENTS))
    parser.add_argument("--timesteps", type=int, default=5_000, help="env steps per training run")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2], help="training seeds")
    parser.add_argument("--episodes", type=int, default=5, help="report episodes per operator and training seed (seeds 3000...)")
    parser.add_argument("--runs", type=pathlib.Path, default=None, help="where the training runs go (default: a temporary folder)")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"))
    parser.add_argument("--update", action="store_true", help="rerun --envs only, replacing their entries in the existing card")
    parser.add_argument("--quick", action="store_true", help=f"a smoke run: {QUICK}")
    add_parallel_arguments(parser)
    args = parser.parse_args(argv)
    if args.quick:
        args.timesteps, args.seeds, args.episodes = QUICK["timesteps"], QUICK["seeds"], QUICK["episodes"]
    if args.timesteps < 1 or args.episodes < 1:
        parser.error("--timesteps and --episodes must be >= 1")
    report_seeds = f"{REPORT_SEED}-{REPORT_SEED + args.episodes - 1}"
    payload = {"timesteps": args.timesteps, "training_seeds": args.seeds, "report_seeds": report_seeds, "controller": "fic",
               "delay_s": 0.0}  # fmt: skip
    existing = _card_to_update(args.out / "rl_card.json", payload, parser) if args.update else None
    where = parallelism(args, parser)
    with tempfile.TemporaryDirectory() as scratch:
        summary = card(args.envs, args.timesteps, args.seeds, args.episodes, where, args.runs or pathlib.Path(scratch))
    command = (
        f"python -m benchmarks.rl_card --envs {' '.join(args.envs)} --timesteps {args.timesteps} --seeds "
        f"{' '.join(map(str, args.seeds))} --episodes {args.episodes} --backend {args.backend} --workers {args.workers}"
    )
    if existing is None:
        path = write_json(args.out, "rl_card", {**payload, "envs": summary}, command)
    else:
        update = {"command": f"{command} --update", "date": time.strftime("%Y-%m-%d %H:%M:%S"), "envs": args.envs}
        merged = {**payload, "envs": {**existing["envs"], **summary}, "updates": [*existing.get("updates", []), update]}
        path = write_json(args.out, "rl_card", merged, existing["command"])
    for env_id, entry in summary.items():
        plot(env_id, entry["operators"], args.timesteps, args.out / rl_card_image(env_id))
        for name, row in entry["operators"].items():
            r, s = row["return"], row["success"]
            print(f"{env_id:28s} {name:18s} return {r['mean']:9.2f} [{r['low']:.2f}, {r['high']:.2f}]  success {s['count']}/{s['n']}")
    print(f"wrote {path}")
    return summary


if __name__ == "__main__":
    main()
