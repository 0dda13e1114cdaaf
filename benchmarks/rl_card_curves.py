"""The learning curves of the RL card's runs at a real budget, one panel per env.

    python -m benchmarks.rl_card_curves [--records results/rl_card_runs] [--out results/rl_card_runs.png]

Reads every record ``benchmarks.rl_card_run`` wrote into ``--records`` and draws, per env,
one line per algorithm, controller and variant: the selection return along training (the
mean over :data:`benchmarks.rl_card_run.CURVE_EPISODES` episodes on seeds 1000...) against
env steps, averaged over the training seeds with its 95 % band over them
(:func:`benchmarks.intervals.trace_band`; one seed: its curve alone). The random and
scripted baselines' mean returns on the report seeds 3000..., under each controller a line
trains under, are the horizontal lines in its colour (other seeds than the curves', so a
level to read against, not a paired comparison).
``benchmarks.rl_card_run`` redraws the figure of its folder after every record it writes.
"""

from __future__ import annotations

import argparse
import json
import pathlib
from collections.abc import Sequence
from typing import Any

import numpy as np

from benchmarks.intervals import trace_band
from benchmarks.names import CONTROLLER_COLOURS, controller_label
from run_tools.figures import save_figure

BASELINE_STYLES = {"scripted": "--", "random": ":"}
VARIANT_STYLES = ("-", "-.", (0, (5, 1)), (0, (3, 1, 1, 1)), (0, (1, 1)))  # per variant, in the order they appear


def load_records(folder: pathlib.Path) -> list[dict[str, Any]]:
    """Every record in ``folder`` (``benchmarks.rl_card_run``'s JSON files), by file name."""
    return [json.loads(path.read_text()) for path in sorted(folder.glob("*.json"))]


def line_key(record: dict[str, Any]) -> tuple[str, str, str]:
    """(algorithm, controller, variant) of a training run's record: the runs one line averages."""
    config = record["config"]
    return config["algo"], config["env_kwargs"]["controller"], record.get("variant", "card")


def curve_groups(records: Sequence[dict[str, Any]]) -> dict[str, dict[tuple[str, str, str], list[dict[str, Any]]]]:
    """The training runs among ``records`` by env id, then by :func:`line_key`."""
    groups: dict[str, dict[tuple[str, str, str], list[dict[str, Any]]]] = {}
    for record in records:
        if "config" in record:
            groups.setdefault(record["config"]["env_id"], {}).setdefault(line_key(record), []).append(record)
    return groups


def seed_curve(runs: Sequence[dict[str, Any]]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(env steps, mean, low, high) of the runs' selection returns over their seeds. The
    runs share a config but their seed, so their evaluations fall on the same steps."""
    longest = max(runs, key=lambda r: len(r["curve"]))
    steps = np.array([point["timesteps"] * longest.get("decision_interval", 1) for point in longest["curve"]], dtype=float)
    mean, low, high = trace_band([[point["mean_return"] for point in r["curve"]] for r in runs])
    return steps, np.asarray(mean), np.asarray(low), np.asarray(high)


def baseline_returns(records: Sequence[dict[str, Any]], env_id: str, controller: str) -> dict[str, float]:
    """The baselines' mean report returns on ``env_id`` under ``controller``, by operator."""
    found = [r for r in records if "config" not in r and r["env_id"] == env_id and r["controller"] == controller]
    return {r["operator"]: float(np.mean([e["return"] for e in r["report"]])) for r in found}


def plot(records: Sequence[dict[str, Any]], path: pathlib.Path) -> pathlib.Path | None:
    """Draw every env's curves from ``records`` into ``path`` (nothing without a training run)."""
    groups = curve_groups(records)
    if not groups:
        return None
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(groups), figsize=(6.0 * len(groups), 4.2), squeeze=False)
    for ax, (env_id, lines) in zip(axes[0], sorted(groups.items()), strict=True):
        variants = list(dict.fromkeys(key[2] for key in sorted(lines)))
        for (algo, controller, variant), runs in sorted(lines.items()):
            steps, mean, low, high = seed_curve(runs)
            colour = CONTROLLER_COLOURS.get(controller, "black")
            seeds = ("seeds " if len(runs) > 1 else "seed ") + ", ".join(str(r["config"]["seed"]) for r in runs)
            label = f"{algo.upper()}, {controller_label(controller)}" + ("" if variants == ["card"] else f", {variant}")
            style = VARIANT_STYLES[variants.index(variant) % len(VARIANT_STYLES)]
            ax.plot(steps, mean, color=colour, ls=style, lw=1.4, label=f"{label} ({seeds})")
            if len(runs) > 1:
                ax.fill_between(steps, low, high, color=colour, alpha=0.15, lw=0)
        for controller in sorted({key[1] for key in lines}):  # the levels of the controllers trained under
            for name, level in sorted(baseline_returns(records, env_id, controller).items()):
                ax.axhline(level, color=CONTROLLER_COLOURS.get(controller, "grey"), ls=BASELINE_STYLES.get(name, "-."), lw=0.9,
                           alpha=0.7, label=f"{name}, {controller_label(controller)}, report seeds")  # fmt: skip
        ax.set_title(env_id.split("/")[-1])
        ax.set_xlabel("env steps")
        ax.set_ylabel("selection return (5 episodes)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    save_figure(fig, path)
    return path


def main(argv: list[str] | None = None) -> pathlib.Path | None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--records", type=pathlib.Path, default=pathlib.Path("results/rl_card_runs"), help="the records' folder")
    parser.add_argument("--out", type=pathlib.Path, default=None, help="the figure (default: the folder's name with .png)")
    args = parser.parse_args(argv)
    if not args.records.is_dir():
        parser.error(f"{args.records} is not a folder of rl_card_run records")
    path = plot(load_records(args.records), args.out or args.records.with_suffix(".png"))
    print(path if path is not None else f"no training run in {args.records}: nothing drawn")
    return path


if __name__ == "__main__":
    main()
