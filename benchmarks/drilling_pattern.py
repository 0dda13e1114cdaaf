"""Exp. 2-4 of the paper: a pattern of holes in wood, PLA and carton, workpiece secured by
the second arm.

For every material, pattern point and seed, the scripted drilling operator drills one
hole (target depth 10 mm; carton: through its 3 mm wall) with the right arm's pad
pressing the free workpiece onto the table. Reported per material and controller:
success rate (deep enough, within 2 mm), and over every hole drilled at a target (deep
enough or not) the accuracy (mean hole position error) and precision (standard deviation) along the
workpiece's x and y, the mean thrust while the bit touches the part, success rate, and
workpiece displacement.

The paper's Exp. 2-4 were teleoperated through the Sigma.7. Two operators are run:
``via_point`` (the scripted GUI-style operator, who knows the target exactly; the
default) and ``haptic`` (the scripted human at the simulated master,
:class:`scripted_operators.haptic_drilling_operator.HapticDrillingOperator`, over an ideal
channel, 100 Hz hand commands, at most 120 s per hole). Controllers: FIC, the paper's IC
and the critically damped IC.

    python -m benchmarks.drilling_pattern [--seeds 4] [--operator via_point|haptic] [--backend process|ray --workers 2] [--out results]

Writes ``results/drilling_pattern.json`` and ``.png`` (box plots); the haptic operator
writes ``drilling_pattern_haptic.*``.
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from benchmarks.cli_args import benchmark_parser, parse_benchmark_args, print_failures_and_path
from benchmarks.drilling_runs import DrillingRecord, mean_contact_thrust, run_drilling_episode
from benchmarks.haptic_delay import run_haptic_episode
from benchmarks.intervals import mean_interval, proportion_interval
from benchmarks.names import CONTROLLER_LABELS, MAIN_JOB_CONTROLLERS
from run_tools.figures import save_figure
from run_tools.parallel import Parallelism, add_parallel_arguments, map_cells, parallelism
from run_tools.results_file import write_json
from telecoop_envs.tasks.drilling import HOLE_PATTERN

MATERIAL_ENVS = {"wood": "TeleCoop/DrillWood-v0", "pla": "TeleCoop/DrillPLA-v0", "carton": "TeleCoop/DrillCarton-v0"}
TARGET_DEPTH = {"wood": 0.010, "pla": 0.010, "carton": 0.003}  # m
CONTROLLERS = MAIN_JOB_CONTROLLERS
OPERATORS = ("via_point", "haptic")
HAPTIC_EPISODE_S = 120.0  # longest haptic episode: one hole takes the scripted human 40-100 s
PAPER_MEAN_THRUST = {"wood": 10.0, "pla": 8.0, "carton": 4.0}  # N, paper Sec. V
# Seeds per pattern point: 4 x 6 points = 24 holes per material and controller, as the
# holes' count decides the rows (a 95 % Wilson interval of 24/24 reaches down to 86 %).
SEEDS_PER_POINT = 4


@dataclass(frozen=True)
class HoleOutcome:
    """One episode's hole, either operator: finished, its (x, y) error (m; NaN if no hole
    was started), mean thrust in contact (N), deepest hole (m), divergence, and the VIC's
    tanks (:meth:`benchmarks.tank_trace.TankTrace.summary`; NaN without a tank)."""

    success: bool
    error_xy: tuple[float, float]
    mean_thrust: float
    depth: float
    failure: str | None
    tank_lowest: float
    tank_cut_share: float


def via_point_outcome(record: DrillingRecord) -> HoleOutcome:
    holes = record.holes + ([record.unfinished_hole] if record.unfinished_hole else [])
    error = (holes[0][1], holes[0][2]) if holes else (float("nan"), float("nan"))
    depth = max(record.hole_depth, default=0.0)
    tank = record.tank.summary()
    return HoleOutcome(
        record.success, error, mean_contact_thrust(record), depth, record.failure, tank["tank_lowest_J"], tank["tank_cut_share"]
    )


def run_episode(material: str, controller: str, point: int, seed: int, operator: str, extra: dict[str, Any] | None) -> HoleOutcome:
    """One hole at pattern ``point`` in ``material`` by ``operator``."""
    env_kwargs = {"target_depth": TARGET_DEPTH[material], "targets": (point,), **(extra or {})}
    if operator == "via_point":
        return via_point_outcome(run_drilling_episode(MATERIAL_ENVS[material], controller, seed, env_kwargs))
    r = run_haptic_episode(MATERIAL_ENVS[material], controller, seed, HAPTIC_EPISODE_S, env_kwargs)
    error = (1e-3 * r["hole_error_x_mm"], 1e-3 * r["hole_error_y_mm"])
    return HoleOutcome(
        r["finished"], error, r["mean_thrust_N"], 1e-3 * r["hole_depth_mm"], r["failure"], r["tank_lowest_J"], r["tank_cut_share"]
    )


def run_material(
    material: str,
    controller: str,
    seeds: int,
    extra_kwargs: dict[str, Any] | None = None,
    operator: str = "via_point",
    where: Parallelism | int = 1,
) -> list[HoleOutcome]:
    """Every pattern point x seed of one material under one controller."""
    cells = [(material, controller, point, seed, operator, extra_kwargs) for point in range(len(HOLE_PATTERN)) for seed in range(seeds)]
    return map_cells(run_episode, cells, where)


def summarise(outcomes: list[HoleOutcome]) -> dict[str, Any]:
    errors = hole_errors_mm(outcomes)
    stable = [o for o in outcomes if o.failure is None]
    return {
        "holes_finished": sum(o.success for o in stable),
        "holes_finished_rate": proportion_interval(sum(o.success for o in stable), len(outcomes)),
        "holes_drilled": len(errors),
        "episodes": len(outcomes),
        "success_rate": float(np.mean([o.success for o in outcomes])),
        "hole_error_mm": mean_interval(np.hypot(errors[:, 0], errors[:, 1]).tolist()),
        "thrust_N": mean_interval([o.mean_thrust for o in stable]),
        "accuracy_x_mm": float(np.mean(errors[:, 0])) if len(errors) else float("nan"),
        "accuracy_y_mm": float(np.mean(errors[:, 1])) if len(errors) else float("nan"),
        "precision_x_mm": float(np.std(errors[:, 0])) if len(errors) else float("nan"),
        "precision_y_mm": float(np.std(errors[:, 1])) if len(errors) else float("nan"),
        "mean_abs_error_mm": float(np.mean(np.hypot(errors[:, 0], errors[:, 1]))) if len(errors) else float("nan"),
        "mean_thrust_N": float(np.mean([o.mean_thrust for o in stable])) if stable else float("nan"),
        "max_depth_mm": 1e3 * float(max((o.depth for o in outcomes), default=0.0)),
        "diverged": len(outcomes) - len(stable),
        "tank_lowest_J": float(min((o.tank_lowest for o in stable), default=float("nan"))),
        "tank_cut_share": float(np.mean([o.tank_cut_share for o in stable])) if stable else float("nan"),
    }


def hole_errors_mm(outcomes: list[HoleOutcome]) -> np.ndarray:
    """(x, y) position errors of every hole drilled at a target, finished (deep enough) or
    not, mm."""
    errors = [o.error_xy for o in outcomes if o.failure is None and np.all(np.isfinite(o.error_xy))]
    return 1e3 * np.array(errors).reshape(-1, 2)


def plot(runs: dict[str, dict[str, list[HoleOutcome]]], path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    controllers = list(next(iter(runs.values())))
    fig, axes = plt.subplots(1, len(controllers), figsize=(4.5 * len(controllers), 4), sharey=True)
    for ax, controller in zip(axes, controllers, strict=True):
        data, labels = [], []
        for material in runs:
            errors = hole_errors_mm(runs[material][controller])
            for axis, name in ((0, "x"), (1, "y")):
                data.append(errors[:, axis] if len(errors) else [np.nan])
                labels.append(f"{material}\n{name}")
        ax.boxplot(data)
        ax.set_xticks(range(1, len(labels) + 1), labels)
        ax.axhline(0.0, color="grey", lw=0.6)
        ax.set_title(f"{CONTROLLER_LABELS[controller]}: hole position error")
    axes[0].set_ylabel("error in the workpiece plane [mm]")
    save_figure(fig, path)


def main(argv: list[str] | None = None) -> dict[str, dict[str, dict[str, float]]]:
    parser = benchmark_parser(__doc__, SEEDS_PER_POINT, "episodes per pattern point (seeds 0..N-1)")
    parser.add_argument("--operator", choices=OPERATORS, default="via_point", help="who commands the drill")
    parser.add_argument("--controllers", nargs="+", choices=CONTROLLERS, default=list(CONTROLLERS))
    add_parallel_arguments(parser)
    args = parse_benchmark_args(parser, argv)
    where = parallelism(args, parser)
    runs = {m: {c: run_material(m, c, args.seeds, operator=args.operator, where=where) for c in args.controllers} for m in MATERIAL_ENVS}
    summary = {m: {c: summarise(runs[m][c]) for c in args.controllers} for m in MATERIAL_ENVS}
    failures = [o.failure for m in runs for c in args.controllers for o in runs[m][c] if o.failure]
    name = "drilling_pattern" if args.operator == "via_point" else "drilling_pattern_haptic"
    payload = {
        "envs": MATERIAL_ENVS,
        "operator": args.operator,
        "target_depth_m": TARGET_DEPTH,
        "pattern_points": len(HOLE_PATTERN),
        "seeds": args.seeds,
        "results": summary,
        "paper": {"accuracy_mm": [0.5, 1.5], "precision_mm": [0.5, 1.0], "mean_thrust_N": PAPER_MEAN_THRUST},
        "failures": failures,
    }
    controllers = " ".join(args.controllers)
    command = f"python -m benchmarks.drilling_pattern --seeds {args.seeds} --operator {args.operator} --controllers {controllers}"
    json_path = write_json(args.out, name, payload, command)
    if not args.no_plot:
        plot(runs, args.out / f"{name}.png")
    keys = ("success_rate", "accuracy_x_mm", "accuracy_y_mm", "precision_x_mm", "precision_y_mm", "mean_thrust_N", "max_depth_mm")
    print(f"{'material/ctrl':20s}" + "".join(f"{k:>16s}" for k in keys))
    for m in MATERIAL_ENVS:
        for c in args.controllers:
            print(f"{m + '/' + c:20s}" + "".join(f"{summary[m][c][k]:16.2f}" for k in keys))
    print_failures_and_path(failures, json_path)
    return summary


if __name__ == "__main__":
    main()
