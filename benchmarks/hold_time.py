"""How the scripted drilling command's timing shapes the FIC-vs-IC drilling results.

The scripted drilling operator is closed-loop. It starts the descent only once the tool
has settled within 1 mm of the approach point, and it retracts when the hole is deep
enough or when its hold cap (``DrillingCommand.hold_time``, 6 s by default) runs out.
This benchmark drills wood (pad-secured, the Exp. 2 set-up, one hole 10 mm deep at each
of the six pattern points, seed 0) under both controllers for several hold caps, in
episodes long enough (80 s) that the cap, not the time limit, ends the attempt. Reported
per controller and cap: holes finished, when the descent started (the settle wait), the
time from the start of the descent to 10 mm, and the mean thrust in contact.

    python -m benchmarks.hold_time [--seeds 1] [--out results]

Writes ``results/hold_time.json``.
"""

from __future__ import annotations

import numpy as np

from benchmarks.cli_args import benchmark_parser, parse_benchmark_args
from benchmarks.drilling_pattern import MATERIAL_ENVS
from benchmarks.drilling_runs import DrillingRecord, mean_contact_thrust, run_drilling_episode
from run_tools.results_file import write_json
from scripted_operators.drilling_operator import DrillingCommand
from telecoop_envs.tasks.drilling import HOLE_PATTERN

HOLD_TIMES = (6.0, 15.0, 30.0, 60.0)  # s
TARGET_DEPTH = 0.010  # m
EPISODE_STEPS = 800  # 80 s at 10 Hz


def timing(record: DrillingRecord) -> dict[str, float]:
    """Descent start (s), time from it to the target depth (s, NaN if never), success."""
    a = record.arrays()
    descending = np.flatnonzero(a["phase"] == "descend")
    start = float(a["time"][descending[0]]) if len(descending) else float("nan")
    deep = np.flatnonzero(a["hole_depth"] >= TARGET_DEPTH)
    reached = float(a["time"][deep[0]]) - start if len(deep) else float("nan")
    return {"descent_start_s": start, "time_to_depth_s": reached, "finished": float(record.success)}


def run_cell(controller: str, hold_time: float, seeds: int) -> dict[str, float]:
    command = DrillingCommand(hold_time=hold_time)
    kwargs = {"target_depth": TARGET_DEPTH, "max_episode_steps": EPISODE_STEPS}
    records = [
        run_drilling_episode(MATERIAL_ENVS["wood"], controller, seed, {**kwargs, "targets": (point,)}, command)
        for point in range(len(HOLE_PATTERN))
        for seed in range(seeds)
    ]
    times = [timing(r) for r in records if r.failure is None]
    reached = [t["time_to_depth_s"] for t in times if np.isfinite(t["time_to_depth_s"])]
    return {
        "episodes": float(len(records)),
        "diverged": float(sum(r.failure is not None for r in records)),
        "holes_finished": float(sum(t["finished"] for t in times)),
        "descent_start_mean_s": float(np.mean([t["descent_start_s"] for t in times])),
        "time_to_depth_mean_s": float(np.mean(reached)) if reached else float("nan"),
        "time_to_depth_max_s": float(np.max(reached)) if reached else float("nan"),
        "reached_depth": float(len(reached)),
        "mean_thrust_N": float(np.mean([mean_contact_thrust(r) for r in records if r.failure is None])),
    }


def main(argv: list[str] | None = None) -> dict[str, dict[str, dict[str, float]]]:
    parser = benchmark_parser(__doc__, 1, "seeds per pattern point")
    args = parse_benchmark_args(parser, argv)
    results: dict[str, dict[str, dict[str, float]]] = {}
    for controller in ("fic", "ic"):
        results[controller] = {}
        for hold in HOLD_TIMES:
            results[controller][f"{hold:g}s"] = cell = run_cell(controller, hold, args.seeds)
            print(controller, f"hold {hold:g} s", {k: round(v, 2) for k, v in cell.items()})
    payload = {"env": MATERIAL_ENVS["wood"], "target_depth_m": TARGET_DEPTH, "episode_s": EPISODE_STEPS / 10, "results": results}
    path = write_json(args.out, "hold_time", payload, f"python -m benchmarks.hold_time --seeds {args.seeds}")
    print(f"wrote {path}")
    return results


if __name__ == "__main__":
    main()
