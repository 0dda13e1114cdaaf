"""Which Exp. 1 set-ups agree with all three of the paper's numbers at once.

The paper reports, for the same command on clamped wood: FIC thrust ~15 N against the IC's
~3 N, the FIC's hole ~10 mm deeper, and the FIC's final error along the drilling axis
~3 mm. This benchmark varies what the paper leaves open: the FIC's saturation boundary
``x_b`` (translation; ``K_zeta`` = 100 N/m and ``F_max`` = 17.5 N are the authors'), the
command depth below the face, and the wood's thrust threshold; the IC keeps the authors'
100 N/m and 2.5 N s/m. For each combination it runs Exp. 1 (clamped wood, seed 0, the
6 s hold) under FIC and IC, and scores the distance to the paper's numbers::

    |F_FIC - 15|/15 + |F_IC - 3|/3 + |(d_FIC - d_IC) - 10 mm|/10 mm + |e_FIC - 3 mm|/3 mm

It also writes the static prediction of a stalled hold for each combination (the FIC's
convergence field pulls the error toward ``e_max/2``, so a bit that stalls at the wood's
threshold ends at ``e_max/2 + F_th/K_c``; the IC ends at ``F_th/K_zeta``).

    python -m benchmarks.exp1_consistency [--backend process|ray --workers 2] [--out results]

Writes ``results/exp1_consistency.json``.
"""

from __future__ import annotations

import dataclasses
import itertools
from typing import Any

from benchmarks import drilling_exp1
from benchmarks.cli_args import benchmark_parser, parse_benchmark_args
from benchmarks.drilling_runs import run_drilling_episode
from controllers import ControllerParams, FICAxisParams, TaskSpaceGains
from controllers.fic import convergence_stiffness, divergence_force
from run_tools.parallel import add_parallel_arguments, map_cells, parallelism
from run_tools.results_file import write_json
from scripted_operators.drilling_operator import DrillingCommand
from telecoop_envs.physics.materials import WOOD

PAPER = {"fic_thrust_N": 15.0, "ic_thrust_N": 3.0, "deeper_mm": 10.0, "fic_final_error_mm": 3.0}
X_B = (0.05, 0.02, 0.01, 0.005)  # m; 0.05 is the authors'
COMMAND_DEPTHS = (0.02, 0.03, 0.045, 0.06)  # m below the face
THRESHOLDS = (3.0, 1.3)  # N; 3.0 is the wood preset
K_ZETA, F_MAX = 100.0, 17.5  # the authors' translation values


def fic_params(x_b: float) -> ControllerParams:
    default = TaskSpaceGains()
    translation = FICAxisParams(k_zeta=K_ZETA, x_b=x_b, f_max=F_MAX)
    return ControllerParams(gains=dataclasses.replace(default, axes=(translation,) * 3 + default.axes[3:]))


def run_case(controller: str, x_b: float, depth: float, threshold: float) -> dict[str, float]:
    """Exp. 1 under one controller for one combination (seed 0)."""
    kwargs = {**drilling_exp1.ENV_KWARGS, "material": dataclasses.replace(WOOD, thrust_threshold=threshold)}
    if controller == "fic":
        kwargs["controller_params"] = fic_params(x_b)
    command = DrillingCommand(command_depth=depth, hold_time=drilling_exp1.HOLD_TIME)
    record = run_drilling_episode(drilling_exp1.ENV_ID, controller, 0, kwargs, command)
    return {**drilling_exp1.summarise(record), "failure": record.failure}  # type: ignore[dict-item]


def stalled_prediction(x_b: float, depth: float, threshold: float) -> dict[str, float]:
    """Final errors of a hold that lasts until the bit stalls, mm (errors measured from
    the set-point to the tip; the FIC's largest error taken as the command depth)."""
    axis = FICAxisParams(k_zeta=K_ZETA, x_b=x_b, f_max=F_MAX)
    peak = float(divergence_force(depth, axis))
    k_c = float(convergence_stiffness(depth, axis))
    fic = depth / 2 + threshold / k_c if peak > threshold else depth
    ic = min(threshold / K_ZETA, depth)
    return {"fic_peak_N": peak, "fic_final_error_mm": 1e3 * fic, "ic_final_error_mm": 1e3 * ic, "deeper_mm": 1e3 * (ic - fic)}


def score(fic: dict[str, float], ic: dict[str, float]) -> float:
    deeper = fic["depth_reached_mm"] - ic["depth_reached_mm"]
    return (
        abs(fic["peak_thrust_N"] - PAPER["fic_thrust_N"]) / PAPER["fic_thrust_N"]
        + abs(ic["peak_thrust_N"] - PAPER["ic_thrust_N"]) / PAPER["ic_thrust_N"]
        + abs(deeper - PAPER["deeper_mm"]) / PAPER["deeper_mm"]
        + abs(fic["final_axial_error_mm"] - PAPER["fic_final_error_mm"]) / PAPER["fic_final_error_mm"]
    )


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = benchmark_parser(__doc__, 1, "unused (seed 0)")
    add_parallel_arguments(parser)
    args = parse_benchmark_args(parser, argv)
    fic_cells = [("fic", x_b, d, th) for x_b, d, th in itertools.product(X_B, COMMAND_DEPTHS, THRESHOLDS)]
    ic_cells = [("ic", X_B[0], d, th) for d, th in itertools.product(COMMAND_DEPTHS, THRESHOLDS)]
    runs = dict(zip(fic_cells + ic_cells, map_cells(run_case, fic_cells + ic_cells, parallelism(args, parser)), strict=True))
    rows: list[dict[str, Any]] = []
    for _, x_b, d, th in fic_cells:
        fic, ic = runs[("fic", x_b, d, th)], runs[("ic", X_B[0], d, th)]
        rows.append({
            "x_b_m": x_b, "command_depth_m": d, "thrust_threshold_N": th,
            "fic": fic, "ic": ic, "deeper_mm": fic["depth_reached_mm"] - ic["depth_reached_mm"],
            "score": score(fic, ic), "stalled_prediction": stalled_prediction(x_b, d, th),
        })  # fmt: skip
    rows.sort(key=lambda r: r["score"])
    for r in rows:
        f, i = r["fic"], r["ic"]
        print(f"x_b {1e3 * r['x_b_m']:4.0f} mm, cmd {1e3 * r['command_depth_m']:3.0f} mm, F_th {r['thrust_threshold_N']:.1f} N: "
              f"F {f['peak_thrust_N']:5.1f}/{i['peak_thrust_N']:4.1f} N, deeper {r['deeper_mm']:5.1f} mm, "
              f"FIC error {f['final_axial_error_mm']:5.1f} mm (stalled: {r['stalled_prediction']['fic_final_error_mm']:5.1f}), "
              f"score {r['score']:.2f}")  # fmt: skip
    payload = {"paper": PAPER, "k_zeta_N_per_m": K_ZETA, "f_max_N": F_MAX, "cases": rows, "closest": rows[0]}
    path = write_json(args.out, "exp1_consistency", payload, "python -m benchmarks.exp1_consistency")
    print(f"wrote {path}")
    return payload


if __name__ == "__main__":
    main()
