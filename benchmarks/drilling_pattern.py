"""Exp. 2-4 of the paper: a pattern of holes in wood, PLA and carton, workpiece secured by
the second arm.

For every material, pattern point and seed, the scripted drilling operator drills one
hole (target depth 10 mm; carton: through its 3 mm wall) with the right arm's pad
pressing the free workpiece onto the table. Reported per material and controller:
success rate (deep enough, within 2 mm), and over every hole drilled at a target (deep
enough or not) the accuracy (mean hole position error) and precision (standard deviation) along the
workpiece's x and y, the mean thrust while the bit touches the part, success rate, and
workpiece displacement. The paper's Exp. 2-4 were teleoperated by a human; here the
scripted via-point operator gives the command (the haptic operator is a later issue).

    python -m benchmarks.drilling_pattern [--seeds 2] [--out results]

Writes ``results/drilling_pattern.json`` and ``results/drilling_pattern.png`` (box plots).
"""

from __future__ import annotations

import pathlib
from typing import Any

import numpy as np

from benchmarks.drilling_runs import DrillingRecord, mean_contact_thrust, run_drilling_episode
from benchmarks.results_io import benchmark_parser, parse_benchmark_args, print_failures_and_path, save_figure, write_json
from telecoop_envs.tasks.drilling import HOLE_PATTERN

MATERIAL_ENVS = {"wood": "TeleCoop/DrillWood-v0", "pla": "TeleCoop/DrillPLA-v0", "carton": "TeleCoop/DrillCarton-v0"}
TARGET_DEPTH = {"wood": 0.010, "pla": 0.010, "carton": 0.003}  # m
CONTROLLERS = ("fic", "ic")
PAPER_MEAN_THRUST = {"wood": 10.0, "pla": 8.0, "carton": 4.0}  # N, paper Sec. V


def run_material(material: str, controller: str, seeds: int, extra_kwargs: dict[str, Any] | None = None) -> list[DrillingRecord]:
    env_kwargs = {"target_depth": TARGET_DEPTH[material], **(extra_kwargs or {})}
    return [
        run_drilling_episode(MATERIAL_ENVS[material], controller, seed, {**env_kwargs, "targets": (point,)})
        for point in range(len(HOLE_PATTERN))
        for seed in range(seeds)
    ]


def summarise(records: list[DrillingRecord]) -> dict[str, float]:
    errors = hole_errors_mm(records)
    return {
        "holes_finished": sum(len(r.holes) for r in records if r.failure is None),
        "holes_drilled": len(errors),
        "episodes": len(records),
        "success_rate": float(np.mean([r.success for r in records])),
        "accuracy_x_mm": float(np.mean(errors[:, 0])) if len(errors) else float("nan"),
        "accuracy_y_mm": float(np.mean(errors[:, 1])) if len(errors) else float("nan"),
        "precision_x_mm": float(np.std(errors[:, 0])) if len(errors) else float("nan"),
        "precision_y_mm": float(np.std(errors[:, 1])) if len(errors) else float("nan"),
        "mean_abs_error_mm": float(np.mean(np.hypot(errors[:, 0], errors[:, 1]))) if len(errors) else float("nan"),
        "mean_thrust_N": float(np.mean([mean_contact_thrust(r) for r in records if r.failure is None])),
        "max_depth_mm": 1e3 * float(np.max([max(r.hole_depth, default=0.0) for r in records])),
        "diverged": sum(r.failure is not None for r in records),
    }


def hole_errors_mm(records: list[DrillingRecord]) -> np.ndarray:
    """(x, y) position errors of every hole drilled at a target, finished (deep enough) or
    not, mm."""
    holes = [h for r in records if r.failure is None for h in r.holes + ([r.unfinished_hole] if r.unfinished_hole else [])]
    return 1e3 * np.array([h[1:] for h in holes]).reshape(-1, 2)


def plot(runs: dict[str, dict[str, list[DrillingRecord]]], path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(CONTROLLERS), figsize=(10, 4), sharey=True)
    for ax, controller in zip(axes, CONTROLLERS, strict=True):
        data, labels = [], []
        for material in MATERIAL_ENVS:
            errors = hole_errors_mm(runs[material][controller])
            for axis, name in ((0, "x"), (1, "y")):
                data.append(errors[:, axis] if len(errors) else [np.nan])
                labels.append(f"{material}\n{name}")
        ax.boxplot(data)
        ax.set_xticks(range(1, len(labels) + 1), labels)
        ax.axhline(0.0, color="grey", lw=0.6)
        ax.set_title(f"{controller.upper()}: hole position error")
    axes[0].set_ylabel("error in the workpiece plane [mm]")
    save_figure(fig, path)


def main(argv: list[str] | None = None) -> dict[str, dict[str, dict[str, float]]]:
    parser = benchmark_parser(__doc__, 2, "episodes per pattern point (seeds 0..N-1)")
    args = parse_benchmark_args(parser, argv)
    runs = {m: {c: run_material(m, c, args.seeds) for c in CONTROLLERS} for m in MATERIAL_ENVS}
    summary = {m: {c: summarise(runs[m][c]) for c in CONTROLLERS} for m in MATERIAL_ENVS}
    failures = [r.failure for m in runs for c in CONTROLLERS for r in runs[m][c] if r.failure]
    payload = {
        "envs": MATERIAL_ENVS,
        "target_depth_m": TARGET_DEPTH,
        "pattern_points": len(HOLE_PATTERN),
        "seeds": args.seeds,
        "results": summary,
        "paper": {"accuracy_mm": [0.5, 1.5], "precision_mm": [0.5, 1.0], "mean_thrust_N": PAPER_MEAN_THRUST},
        "failures": failures,
    }
    json_path = write_json(args.out, "drilling_pattern", payload, f"python -m benchmarks.drilling_pattern --seeds {args.seeds}")
    if not args.no_plot:
        plot(runs, args.out / "drilling_pattern.png")
    keys = ("success_rate", "accuracy_x_mm", "accuracy_y_mm", "precision_x_mm", "precision_y_mm", "mean_thrust_N", "max_depth_mm")
    print(f"{'material/ctrl':14s}" + "".join(f"{k:>16s}" for k in keys))
    for m in MATERIAL_ENVS:
        for c in CONTROLLERS:
            print(f"{m + '/' + c:14s}" + "".join(f"{summary[m][c][k]:16.2f}" for k in keys))
    print_failures_and_path(failures, json_path)
    return summary


if __name__ == "__main__":
    main()
