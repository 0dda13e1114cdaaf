"""Exp. 1 of the paper: drilling clamped wood, the same command under FIC and IC.

The wood brick is clamped to the table (``fixture="clamp"``); the scripted drilling
operator approaches a pattern point, starts the spindle and moves the set-point at 2 cm/s
to ``command_depth`` below the face, holds it for ``hold_time`` and retracts. The target
depth is set beyond reach (30 mm) so the hold always lasts the full time. Recorded: the
thrust at the F/T sensor and the tip position along the drilling axis over time (the
paper's figure), peak and mean thrust, the hole depth reached, and the final error along
the drilling axis (set-point depth minus tip depth at the end of the hold).

The headline run uses the operator's default command (6 cm, 1 cm past the FIC's x_b); a
sweep over command depths (3-7 cm) shows where the FIC's advantage comes from.

    python -m benchmarks.drilling_exp1 [--seeds 10] [--sweep-seeds 3] [--workers 2 --backend process] [--out results]

Writes ``results/drilling_exp1.json`` and ``results/drilling_exp1.png``.
"""

from __future__ import annotations

import pathlib

import numpy as np

from benchmarks.cli_args import benchmark_parser, parse_benchmark_args, print_failures_and_path
from benchmarks.drilling_runs import DrillingRecord, mean_contact_thrust, run_drilling_episode
from benchmarks.intervals import mean_interval
from benchmarks.names import CONTROLLER_COLOURS, CONTROLLER_LABELS, MAIN_JOB_CONTROLLERS
from run_tools.figures import save_figure
from run_tools.parallel import add_parallel_arguments, map_cells, parallelism
from run_tools.results_file import write_json
from scripted_operators.drilling_operator import DrillingCommand

ENV_ID = "TeleCoop/DrillWood-v0"
CONTROLLERS = MAIN_JOB_CONTROLLERS
ENV_KWARGS = {"fixture": "clamp", "targets": (2,), "target_depth": 0.03}
SWEEP_DEPTHS = (0.03, 0.04, 0.05, 0.06, 0.07)  # m below the face
HOLD_TIME = 6.0  # s
# The metrics reported with a 95 % interval over seeds.
INTERVAL_METRICS = ("peak_thrust_N", "mean_thrust_N", "depth_reached_mm", "final_axial_error_mm")


def summarise(record: DrillingRecord) -> dict[str, float]:
    """Thrust, depth and errors of one episode; NaN where the operator never reached the
    hold (the tool never settled on the approach point, so drilling never started)."""
    a = record.arrays()
    drilling = np.isin(a["phase"], ("descend", "hold"))
    if not np.any(a["phase"] == "hold"):
        nan = float("nan")
        approach = float(a["thrust"][a["phase"] == "approach"].max()) if np.any(a["phase"] == "approach") else nan
        return {
            "peak_thrust_N": nan,
            "mean_thrust_N": nan,
            "approach_peak_thrust_N": approach,
            "depth_reached_mm": 0.0,
            "final_axial_error_mm": nan,
            **record.tank.summary(),
        }
    end_of_hold = np.flatnonzero(a["phase"] == "hold")[-1]
    return {
        "peak_thrust_N": float(a["thrust"][drilling].max()),
        "mean_thrust_N": mean_contact_thrust(record, drilling),
        "approach_peak_thrust_N": float(a["thrust"][a["phase"] == "approach"].max()),
        "depth_reached_mm": 1e3 * float(a["hole_depth"].max()),
        "final_axial_error_mm": 1e3 * float(a["setpoint_depth"][end_of_hold] - a["tip_depth"][end_of_hold]),
        **record.tank.summary(),
    }


def plot(records: dict[str, DrillingRecord], path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for controller, record in records.items():
        a = record.arrays()
        colour, label = CONTROLLER_COLOURS[controller], CONTROLLER_LABELS[controller]
        descents = np.flatnonzero(a["phase"] == "descend")
        if descents.size == 0:  # the tool never settled over the face: nothing to align on
            axes[0].plot([], [], color=colour, label=f"{label} (never descended)")
            continue
        t = a["time"] - a["time"][descents[0]]  # 0 at the start of the descent
        shown = t >= -1.0
        axes[0].plot(t[shown], a["thrust"][shown], color=colour, label=label)
        axes[1].plot(t[shown], 1e3 * a["tip_depth"][shown], color=colour, label=f"{label} tip")
        axes[1].plot(t[shown], 1e3 * a["setpoint_depth"][shown], color=colour, ls="--", lw=0.8, label=f"{label} set-point")
    axes[0].set_ylabel("thrust at F/T sensor [N]")
    axes[1].set_ylabel("depth below the face [mm]")
    axes[1].set_ylim(-35, 65)
    axes[1].set_xlabel("time from the start of the descent [s]")
    axes[0].legend()
    axes[1].legend(fontsize=8, ncol=2)
    axes[0].set_title(f"Exp. 1: clamped wood, same command ({1e2 * DrillingCommand().command_depth:.0f} cm set-point depth), seed 0")
    save_figure(fig, path)


def run_cell(controller: str, depth: float, seed: int) -> DrillingRecord:
    """One episode of ``controller`` with the set-point ``depth`` (m) below the face."""
    return run_drilling_episode(ENV_ID, controller, seed, ENV_KWARGS, DrillingCommand(command_depth=depth, hold_time=HOLD_TIME))


def main(argv: list[str] | None = None) -> dict[str, dict[str, float]]:
    parser = benchmark_parser(__doc__, 10, "episodes per controller at the 6 cm command (seeds 0..N-1)")
    parser.add_argument("--sweep-seeds", type=int, default=3, help="episodes per controller at the other command depths")
    add_parallel_arguments(parser)
    args = parse_benchmark_args(parser, argv)
    default_depth = DrillingCommand().command_depth
    seeds_at = {depth: args.seeds if depth == default_depth else min(args.seeds, args.sweep_seeds) for depth in SWEEP_DEPTHS}
    keys = [(c, depth) for depth in SWEEP_DEPTHS for c in CONTROLLERS]
    cells = [(c, depth, s) for c, depth in keys for s in range(seeds_at[depth])]
    records = iter(map_cells(run_cell, cells, parallelism(args, parser)))
    results: dict[str, dict] = {}
    failures: list[str] = []
    headline: dict[str, DrillingRecord] = {}
    for controller, depth in keys:
        runs = [next(records) for _ in range(seeds_at[depth])]
        failures += [f"{controller} {depth} m: {r.failure}" for r in runs if r.failure]
        good = [summarise(r) for r in runs if r.failure is None]
        key = f"{controller}@{1e3 * depth:.0f}mm"
        results[key] = {k: float(np.mean([g[k] for g in good])) for k in good[0]} if good else {}
        results[key]["episodes"] = len(good)
        results[key]["intervals"] = {k: mean_interval([g[k] for g in good]) for k in INTERVAL_METRICS} if good else {}
        if depth == default_depth:
            headline[controller] = runs[0]
    command_line = f"python -m benchmarks.drilling_exp1 --seeds {args.seeds} --sweep-seeds {args.sweep_seeds}"
    default_key = f"@{1e3 * DrillingCommand().command_depth:.0f}mm"
    payload = {
        "env": ENV_ID,
        "env_kwargs": {k: list(v) if isinstance(v, tuple) else v for k, v in ENV_KWARGS.items()},
        "hold_time_s": HOLD_TIME,
        "seeds": args.seeds,
        "headline": {c: results[c + default_key] for c in CONTROLLERS},
        "command_depth_sweep": results,
        "paper": {"fic_thrust_N": 15.0, "ic_thrust_N": 3.0, "fic_deeper_by_mm": 10.0, "fic_final_axial_error_mm": 3.0},
        "failures": failures,
    }
    json_path = write_json(args.out, "drilling_exp1", payload, command_line)
    if not args.no_plot and len(headline) == len(CONTROLLERS):
        plot(headline, args.out / "drilling_exp1.png")
    print(f"{'run':14s}{'peak N':>9s}{'mean N':>9s}{'depth mm':>10s}{'axial err mm':>14s}")
    for key, r in results.items():
        if r.get("episodes"):
            print(
                f"{key:14s}{r['peak_thrust_N']:9.2f}{r['mean_thrust_N']:9.2f}{r['depth_reached_mm']:10.2f}{r['final_axial_error_mm']:14.2f}"
            )
    print_failures_and_path(failures, json_path)
    return results


if __name__ == "__main__":
    main()
