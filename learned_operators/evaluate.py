"""Evaluate operators (scripted, random, trained) on any TeleCoop env under FIC and IC,
with and without channel delay.

    python -m learned_operators.evaluate --env TeleCoop/ViaPointReach-v0 \
        --operators scripted random reach-fic [runs/my_run ...] \
        [--controllers fic ic] [--delays 0 0.25 1] [--episodes 5] [--seed-set report|unseen] \
        [--env-kwargs '{"action_mode": "haptic", "frame_skip": 10}'] \
        [--backend serial|process|ray --workers 2 --ray-address auto] [--out results] [--name NAME]

An operator is ``scripted`` (the env's scripted operator), ``random`` (uniform actions from
a generator seeded by the episode's seed), a scripted operator's name
(:data:`scripted_operators.registry.OPERATORS_BY_NAME`, with its default arguments, e.g.
``anticipating_reach``), a shipped policy's name
(:func:`learned_operators.policy_operator.shipped_policies`) or a training run folder.
Every (operator, controller, delay) cell runs episodes with seeds 3000, 3001... (the report
seeds, :mod:`learned_operators.seeds`: neither training nor the choice of its checkpoint
sees them; ``--seed-set unseen``: 4000, 4001..., which no operator's design looked at
either), each episode one task of the chosen backend
(:mod:`run_tools.parallel`): the results are the same on every backend.

Reported per cell, with the standard deviation over episodes: the return, the success
rate (``info["is_success"]`` at the episode's end), the episode length, divergences, and
the task's metrics (:data:`TASK_METRICS`: ViaPointReach's mean distance to the targets;
the drilling envs' hole error, depth and mean thrust, GuidedDrill's also the tool's largest
inclination while pushed; the carrying envs' return error and
drops, HumanHeldDrill's brick displacement under the push and after the slip, BoxLoading's
loaded tracking error and largest inclination).
Each cell keeps its per-episode returns by seed; when ``scripted`` is evaluated too, every
other cell gets ``return_minus_scripted``: its return minus the scripted operator's on the
same seed, same controller and delay (mean, standard deviation, standard error). Seeds
set most of a return's spread (the targets drawn), so this paired difference is what
says whether an operator beats the scripted one.
Writes ``<out>/<name>.json`` (the command that made it inside) and ``<out>/<name>.png``
(the default name: ``evaluation_<task>``, with ``_unseen`` for the unseen set).
"""

from __future__ import annotations

import argparse
import json
import pathlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

import telecoop_envs
from controllers.registry import CONTROLLERS
from learned_operators.episodes import play
from learned_operators.operators import OPERATOR_KINDS, make_operator
from learned_operators.policy_operator import shipped_policies
from learned_operators.seeds import REPORT_SEED, SELECTION_SEED, UNSEEN_SEED
from run_tools.figures import save_figure
from run_tools.parallel import Parallelism, add_parallel_arguments, map_cells, parallelism
from run_tools.results_file import write_json
from scripted_operators.registry import OPERATORS_BY_NAME

Metric = Callable[[list[dict[str, Any]]], float]


def _mean_over_steps_mm(key: str) -> Metric:
    """The per-arm distance ``info[key]`` (m), in mm, averaged over the arms and the steps."""
    return lambda infos: 1e3 * float(np.mean([np.mean(i[key]) for i in infos]))


def _hole_error_mm(infos: list[dict[str, Any]]) -> float:
    last = infos[-1]
    return float(np.hypot(last["hole_error_x_mm"], last["hole_error_y_mm"])) if last.get("hole_count", 0) else float("nan")


def _mean_thrust(infos: list[dict[str, Any]]) -> float:
    thrust = [i["drilling"]["mean_thrust"] for i in infos if i["drilling"]["contact_fraction"] > 0.0]
    return float(np.mean(thrust)) if thrust else float("nan")


_DRILLING: dict[str, Metric] = {
    "hole_error_mm": _hole_error_mm,
    "hole_depth_mm": lambda infos: 1e3 * float(infos[-1]["hole_depth"]),
    "mean_thrust_N": _mean_thrust,
}


def _loaded_tracking_error_mm(infos: list[dict[str, Any]]) -> float:
    errors = infos[-1]["tracking_error_loaded"]
    return 1e3 * float(errors["worse"]["mean"]) if errors["steps"] else float("nan")


_CARRYING: dict[str, Metric] = {
    "return_error_mm": lambda infos: 1e3 * float(infos[-1]["return_error"]),
    "dropped": lambda infos: float(infos[-1]["dropped"]),
}
# Per env family (every version): metric name -> its value from the episode's infos (one per step).
TASK_METRICS: dict[str, dict[str, Metric]] = {
    "TeleCoop/ViaPointReach": {
        "target_error_mm": _mean_over_steps_mm("target_error_pos"),  # the TCPs' to their targets
        "setpoint_error_mm": _mean_over_steps_mm("setpoint_error_pos"),  # the set-points' to the targets
    },
    "TeleCoop/DrillWood": _DRILLING,
    "TeleCoop/DrillPLA": _DRILLING,
    "TeleCoop/DrillCarton": _DRILLING,
    "TeleCoop/GuidedDrill": {
        **_DRILLING,
        "max_inclination_deg": lambda infos: float(np.degrees(infos[-1]["max_inclination"])),  # the tool's, while pushed (funnel: 5 deg)
    },
    "TeleCoop/HumanHeldDrill": {
        **_CARRYING,
        "push_displacement_mm": lambda infos: 1e3 * float(infos[-1]["coworker"]["push_displacement"]),  # the brick under the push
        "slip_rise_mm": lambda infos: 1e3 * float(infos[-1]["coworker"]["slip_rise"]),  # and after the slip
    },
    "TeleCoop/BoxLoading": {
        **_CARRYING,
        "loaded_tracking_error_mm": _loaded_tracking_error_mm,  # the worse arm's, mean while loaded
        "max_tilt_deg": lambda infos: float(np.degrees(max(i["object_tilt"] for i in infos))),  # the box's inclination
    },
}


@dataclass(frozen=True)
class EpisodeResult:
    """One evaluated episode."""

    operator: str
    controller: str
    delay: float
    seed: int
    episode_return: float
    length: int
    success: bool
    diverged: bool
    metrics: dict[str, float] = field(default_factory=dict)


def run_episode(env_id: str, env_kwargs: dict[str, Any], operator_name: str, controller: str, delay: float, seed: int) -> EpisodeResult:
    """One episode of ``operator_name`` on ``env_id`` under ``controller`` at one-way
    channel ``delay`` (s), from ``seed``."""
    env = gym.make(env_id, **{**env_kwargs, "controller": controller, "delay": delay})
    total, infos = play(env, make_operator(operator_name, env_id, env, seed), seed)
    env.close()
    info = infos[-1]
    diverged = bool(info.get("diverged", False))
    metrics = {} if diverged else {name: f(infos) for name, f in TASK_METRICS.get(telecoop_envs.env_family(env_id), {}).items()}
    return EpisodeResult(
        operator_name, controller, float(delay), seed, total, len(infos), bool(info.get("is_success", False)), diverged, metrics
    )


def _spread(values: list[float]) -> dict[str, float]:
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    return {"mean": float(v.mean()) if v.size else float("nan"), "std": float(v.std()) if v.size else float("nan"), "n": int(v.size)}


def _cell_key(operator: str, controller: str, delay: float) -> str:
    return f"{operator}/{controller}/{delay:g}"


def summarise(results: list[EpisodeResult]) -> dict[str, Any]:
    """Per cell (``operator/controller/delay``): return, success rate, length and metrics
    with their spread over episodes; divergences counted; the returns and metrics by seed;
    and, when the scripted operator ran the same cell's seeds, the paired
    ``return_minus_scripted`` and ``metrics_minus_scripted``."""
    cells: dict[str, list[EpisodeResult]] = {}
    for r in sorted(results, key=lambda r: r.seed):
        cells.setdefault(_cell_key(r.operator, r.controller, r.delay), []).append(r)
    summary: dict[str, dict[str, Any]] = {}
    for key, runs in cells.items():
        metric_names = sorted({m for r in runs for m in r.metrics})
        summary[key] = {
            "operator": runs[0].operator, "controller": runs[0].controller, "delay_s": runs[0].delay, "episodes": len(runs),
            "return": _spread([r.episode_return for r in runs]), "success_rate": float(np.mean([r.success for r in runs])),
            "length": _spread([float(r.length) for r in runs]), "diverged": sum(r.diverged for r in runs),
            "metrics": {m: _spread([r.metrics.get(m, float("nan")) for r in runs]) for m in metric_names},
            "returns_by_seed": {str(r.seed): r.episode_return for r in runs},
            "metrics_by_seed": {m: {str(r.seed): r.metrics.get(m, float("nan")) for r in runs} for m in metric_names},
        }  # fmt: skip
    for cell in summary.values():
        scripted = summary.get(_cell_key("scripted", cell["controller"], cell["delay_s"]))
        if cell["operator"] == "scripted" or scripted is None:
            continue
        if scripted["returns_by_seed"].keys() == cell["returns_by_seed"].keys():
            cell["return_minus_scripted"] = _paired_difference(cell["returns_by_seed"], scripted["returns_by_seed"])
            cell["metrics_minus_scripted"] = {
                m: _paired_difference(by_seed, scripted["metrics_by_seed"][m])
                for m, by_seed in cell["metrics_by_seed"].items()
                if m in scripted["metrics_by_seed"]
            }
    return summary


def _paired_difference(values: dict[str, float], baseline: dict[str, float]) -> dict[str, float]:
    """Mean, standard deviation and standard error of ``values - baseline`` seed by seed,
    over the seeds where both are finite (a metric is NaN where the episode had none of
    it, e.g. no hole); ``n`` says how many."""
    d = np.array([values[seed] - baseline[seed] for seed in values], dtype=np.float64)
    d = d[np.isfinite(d)]
    if d.size == 0:
        return {"mean": float("nan"), "std": float("nan"), "standard_error": float("nan"), "n": 0}
    std = float(d.std(ddof=1)) if d.size > 1 else float("nan")
    return {"mean": float(d.mean()), "std": std, "standard_error": std / float(np.sqrt(d.size)), "n": int(d.size)}


def plot(summary: dict[str, Any], title: str, path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    operators = sorted({c["operator"] for c in summary.values()})
    controllers = sorted({c["controller"] for c in summary.values()})
    delays = sorted({c["delay_s"] for c in summary.values()})
    fig, axes = plt.subplots(1, len(controllers), figsize=(4.5 * len(controllers), 3.6), sharey=True, squeeze=False)
    width = 0.8 / max(len(operators), 1)
    for ax, controller in zip(axes[0], controllers, strict=True):
        for k, operator in enumerate(operators):
            cells = [summary.get(_cell_key(operator, controller, d)) for d in delays]
            means = [c["return"]["mean"] if c else np.nan for c in cells]
            stds = [c["return"]["std"] if c else 0.0 for c in cells]
            ax.bar(np.arange(len(delays)) + k * width, means, width, yerr=stds, label=operator, capsize=2)
        ax.set_xticks(np.arange(len(delays)) + 0.4 - width / 2, [f"{d:g} s" for d in delays])
        ax.set_title(controller.upper())
        ax.set_xlabel("one-way delay")
    axes[0][0].set_ylabel("episode return")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(title)
    save_figure(fig, path)


def _operator_name(value: str) -> str:
    if value in OPERATOR_KINDS or value in OPERATORS_BY_NAME or value in shipped_policies():
        return value
    if (pathlib.Path(value) / "config.json").is_file():
        return value
    raise argparse.ArgumentTypeError(
        f"unknown operator {value!r}: use scripted, random, a scripted operator {sorted(OPERATORS_BY_NAME)}, "
        f"a shipped policy {list(shipped_policies())} or a training run folder"
    )


# The seed sets a table can be reported on, by name: their first seed.
SEED_SETS = {"report": REPORT_SEED, "unseen": UNSEEN_SEED}


def evaluate(
    env_id: str, operators: list[str], *, controllers: list[str], delays: list[float], episodes: int,
    where: Parallelism | int = 1, env_kwargs: dict[str, Any] | None = None, seed_set: str = "report",
) -> dict[str, Any]:  # fmt: skip
    """Every (operator, controller, delay) cell over ``episodes`` seeds of ``seed_set``
    (:data:`SEED_SETS`); the summary."""
    if env_id not in telecoop_envs.ENVIRONMENTS:
        raise ValueError(f"unknown env id {env_id!r}; choose one of {sorted(telecoop_envs.ENVIRONMENTS)}")
    if episodes < 1 or any(not (np.isfinite(d) and d >= 0.0) for d in delays):
        raise ValueError("episodes must be >= 1 and every delay finite and >= 0 s")
    if seed_set not in SEED_SETS:
        raise ValueError(f"unknown seed set {seed_set!r}; choose one of {sorted(SEED_SETS)}")
    kwargs, first = env_kwargs or {}, SEED_SETS[seed_set]
    cells = [(env_id, kwargs, o, c, float(d), first + s) for o in operators for c in controllers for d in delays for s in range(episodes)]
    return summarise(map_cells(run_episode, cells, where))


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="TeleCoop/ViaPointReach-v0", choices=sorted(telecoop_envs.ENVIRONMENTS))
    parser.add_argument("--operators", nargs="+", type=_operator_name, default=["scripted", "random"])
    parser.add_argument("--controllers", nargs="+", default=["fic", "ic"], choices=CONTROLLERS)
    parser.add_argument("--delays", nargs="+", type=float, default=[0.0, 0.25, 1.0], help="one-way channel delays, s")
    parser.add_argument("--episodes", type=int, default=5, help="episodes per cell")
    parser.add_argument(
        "--seed-set", choices=sorted(SEED_SETS), default="report", help=f"seeds {REPORT_SEED}... (report) or {UNSEEN_SEED}... (unseen)"
    )
    example = '{"action_mode": "haptic", "frame_skip": 10}'
    parser.add_argument("--env-kwargs", type=json.loads, default={}, help=f"more gym.make arguments as JSON, e.g. '{example}'")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"))
    parser.add_argument("--name", default=None, help="file name (default: evaluation_<env>)")
    add_parallel_arguments(parser)
    args = parser.parse_args(argv)
    where = parallelism(args, parser)
    try:
        if not isinstance(args.env_kwargs, dict):
            raise ValueError(f"--env-kwargs must be a JSON object, got {args.env_kwargs!r}")
        summary = evaluate(
            args.env, args.operators, controllers=args.controllers, delays=args.delays, episodes=args.episodes, where=where,
            env_kwargs=args.env_kwargs, seed_set=args.seed_set,
        )  # fmt: skip
    except ValueError as exc:
        parser.error(str(exc))
    unseen = args.seed_set == "unseen"
    name = args.name or "evaluation_" + args.env.split("/")[-1].split("-")[0].lower() + ("_unseen" if unseen else "")
    command = (
        f"python -m learned_operators.evaluate --env {args.env} --operators {' '.join(args.operators)} --controllers "
        f"{' '.join(args.controllers)} --delays {' '.join(f'{d:g}' for d in args.delays)} --episodes {args.episodes}"
        + (" --seed-set unseen" if unseen else "")
        + (f" --name {args.name}" if args.name else "")
        + (f" --env-kwargs '{json.dumps(args.env_kwargs)}'" if args.env_kwargs else "")
    )
    first = SEED_SETS[args.seed_set]
    seeds = {"report": f"{first}-{first + args.episodes - 1}", "set": args.seed_set, "checkpoint_selection": f"{SELECTION_SEED}..."}
    path = write_json(args.out, name, {"env_id": args.env, "seeds": seeds, "cells": summary}, command)
    plot(summary, f"{args.env}: {args.episodes} episodes per bar (seeds {first}...)", args.out / f"{name}.png")
    for key, cell in summary.items():
        metrics = ", ".join(f"{m} {v['mean']:.2f}" for m, v in cell["metrics"].items())
        paired = cell.get("return_minus_scripted")
        versus = f"  minus scripted {paired['mean']:+.3f} (s.e. {paired['standard_error']:.3f})" if paired else ""
        for m, d in cell.get("metrics_minus_scripted", {}).items():
            versus += f", {m} {d['mean']:+.2f} ({d['standard_error']:.2f})"
        print(f"{key:36s} return {cell['return']['mean']:8.2f} +- {cell['return']['std']:6.2f}{versus}  "
              f"success {cell['success_rate']:.2f}  diverged {cell['diverged']}  {metrics}")  # fmt: skip
    print(f"wrote {path}")
    return summary


if __name__ == "__main__":
    main()
