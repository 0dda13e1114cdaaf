"""Exp. 5.2 of the paper: a person drills with the robot-held Dremel; the FIC funnels its
inclination within +-5 deg.

``TeleCoop/GuidedDrill-v0`` with its scripted operator (the same command for every
controller) for every controller of the main job, over the person's wrist torque (the
tilting bias: 0.5, 1.0, 1.5, 2.0 N m; the env's default draw is 0.3-0.6 N m) and seeds
0..N-1. Reported per cell (mean, standard deviation and 95 % interval; counts with
Wilson's 95 % interval, :mod:`benchmarks.intervals`): the largest and mean inclination from
the face normal while the person pushes, whether it stayed within the funnel, the hole
depth and position error, the person's push and work.

    python -m benchmarks.guided_drill [--seeds 20] [--quick] [--workers 2 --backend process] [--out results]

Writes ``results/guided_drill.json`` and ``.png`` (inclination over time at 1.5 N m,
mean over seeds with 95 % bands).
"""

from __future__ import annotations

import itertools
import pathlib
from typing import Any

import numpy as np

from benchmarks.cli_args import benchmark_parser, parse_benchmark_args
from benchmarks.coworker_runs import DEFAULT_SEEDS, CoworkerRecord, Panel, counted, plot_panels, run_coworker_episode, spread
from benchmarks.names import MAIN_JOB_CONTROLLERS
from benchmarks.tank_trace import TankTrace
from run_tools.parallel import add_parallel_arguments, map_cells, parallelism
from run_tools.results_file import write_json
from scripted_operators import GuidedDrillOperator
from telecoop_envs.physics.coworkers import PushParams
from telecoop_envs.tasks.guided_drill import FUNNEL_ANGLE

ENV_ID = "TeleCoop/GuidedDrill-v0"
CONTROLLERS = MAIN_JOB_CONTROLLERS
BIAS_TORQUES = (0.5, 1.0, 1.5, 2.0)  # N m
PLOTTED_BIAS = 1.5  # N m


def sample(task: Any, info: dict[str, Any]) -> dict[str, float]:
    return {"time": info["time"], "inclination": info["tool_inclination"], "push": task.pusher.current_push}


def run(controller: str, bias: float, seed: int) -> CoworkerRecord:
    kwargs = {"coworker": PushParams(bias_torque=(bias, bias))}
    return run_coworker_episode(ENV_ID, controller, seed, GuidedDrillOperator, sample, kwargs)


def summarise(records: list[CoworkerRecord]) -> dict[str, Any]:
    infos = [r.info for r in records]
    pushed = [i["coworker"]["mean_push"] > 0.0 for i in infos]  # the person pushed at all: the funnel was tested
    return {
        "episodes": len(records),
        "success": sum(bool(i.get("is_success")) for i in infos),
        "success_rate": counted([bool(i.get("is_success")) for i in infos]),
        "pushed": int(sum(pushed)),
        "within_funnel": int(sum(p and i["max_inclination"] < FUNNEL_ANGLE for p, i in zip(pushed, infos, strict=True))),
        "within_funnel_rate": counted([i["max_inclination"] < FUNNEL_ANGLE for p, i in zip(pushed, infos, strict=True) if p]),
        "max_inclination_deg": spread([float(np.degrees(i["max_inclination"])) for i in infos]),
        "mean_inclination_deg": spread([float(np.degrees(i["mean_inclination"])) for i in infos]),
        "hole_depth_mm": spread([1e3 * i["hole_depth"] for i in infos]),
        "hole_error_mm": spread([float(np.hypot(i["hole_error_x_mm"], i["hole_error_y_mm"])) for i in infos]),
        "mean_push_N": spread([i["coworker"]["mean_push"] for i in infos]),
        "hand_work_J": spread([i["coworker"]["hand_work"] for i in infos]),
        **TankTrace.pooled(r.tank for r in records).summary(),
    }


def plot(runs: dict[str, list[CoworkerRecord]], path: pathlib.Path) -> None:
    funnel = (float(np.degrees(FUNNEL_ANGLE)), "funnel (5 deg)")
    panels = (Panel("inclination", "bit inclination from\nthe face normal [deg]", np.degrees, funnel), Panel("push", "person's push [N]"))
    seeds = len(next(iter(runs.values())))
    plot_panels(runs, panels, f"{ENV_ID}, wrist torque {PLOTTED_BIAS} N m:\nmean over {seeds} seeds, 95 % bands", path)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = benchmark_parser(__doc__, DEFAULT_SEEDS, "episodes per cell (seeds 0..N-1)")
    parser.add_argument("--quick", action="store_true", help="two seeds, the 1.5 N m torque only (a CI-sized run)")
    add_parallel_arguments(parser)
    args = parse_benchmark_args(parser, argv)
    seeds, biases = (2, (PLOTTED_BIAS,)) if args.quick else (args.seeds, BIAS_TORQUES)
    keys = list(itertools.product(CONTROLLERS, biases))
    records = map_cells(run, [(c, b, s) for c, b in keys for s in range(seeds)], parallelism(args, parser))
    runs = {key: records[i * seeds : (i + 1) * seeds] for i, key in enumerate(keys)}
    results = {c: {f"{b:g} N m": summarise(runs[(c, b)]) for b in biases} for c in CONTROLLERS}
    paper = "Exp. 5.2: the FIC's saturation funnels the inclination within +-5 deg while the person drills"
    payload = {"env": ENV_ID, "seeds": seeds, "funnel_deg": float(np.degrees(FUNNEL_ANGLE)), "results": results, "paper": paper}
    command = f"python -m benchmarks.guided_drill --seeds {seeds}" + (" --quick" if args.quick else "")
    path = write_json(args.out, "guided_drill", payload, command)
    if not args.no_plot:
        plot({c: runs[(c, PLOTTED_BIAS)] for c in CONTROLLERS}, args.out / "guided_drill.png")
    for c in CONTROLLERS:
        for b, r in results[c].items():
            incl, depth, error = (r[k]["mean"] for k in ("max_inclination_deg", "hole_depth_mm", "hole_error_mm"))
            within = f"{r['within_funnel']}/{r['pushed']} pushed"
            print(f"{c:13s} {b:8s} within {within} max incl {incl:.2f} deg, depth {depth:.1f} mm, error {error:.2f} mm")
    print(f"wrote {path}")
    return results


if __name__ == "__main__":
    main()
