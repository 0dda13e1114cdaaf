"""What sets the mean thrust of Exp. 2-4: the material model, the operator's command, or
the hold/retract logic.

For each material (wood, PLA, carton) and controller, the six pattern points (seed 0,
pad-secured, the Exp. 2-4 target depths) are drilled by the scripted via-point operator
with one factor changed at a time from the defaults:

- material: specific thrust ``K_t`` x0.5 and x2, thrust threshold x0.5 and x2;
- command: command depth 4 and 8 cm (default 6), descent speed 1 and 4 cm/s (default 2);
- hold/retract: a target depth of 20 mm instead of 10 (a longer hold in the material).

Reported per variant: the mean thrust while the bit touches the part over the whole
episode (the pattern benchmark's figure) and over the descent and hold only (without
the approach and the retraction), the contact time and the hole depth.

    python -m benchmarks.thrust_factors [--out results]

Writes ``results/thrust_factors.json``.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from benchmarks.cli_args import benchmark_parser, parse_benchmark_args
from benchmarks.drilling_pattern import MATERIAL_ENVS, TARGET_DEPTH
from benchmarks.drilling_runs import DrillingRecord, mean_contact_thrust, run_drilling_episode
from run_tools.parallel import add_parallel_arguments, map_cells, parallelism
from run_tools.results_file import write_json
from scripted_operators.drilling_operator import DrillingCommand
from telecoop_envs.physics.materials import material
from telecoop_envs.tasks.drilling import HOLE_PATTERN

CONTROLLERS = ("fic", "ic")
# name -> (material field scales, command overrides, target depth scale)
VARIANTS: dict[str, tuple[dict[str, float], dict[str, float], float]] = {
    "default": ({}, {}, 1.0),
    "K_t x0.5": ({"specific_thrust": 0.5}, {}, 1.0),
    "K_t x2": ({"specific_thrust": 2.0}, {}, 1.0),
    "threshold x0.5": ({"thrust_threshold": 0.5}, {}, 1.0),
    "threshold x2": ({"thrust_threshold": 2.0}, {}, 1.0),
    "command depth 4 cm": ({}, {"command_depth": 0.04}, 1.0),
    "command depth 8 cm": ({}, {"command_depth": 0.08}, 1.0),
    "descent 1 cm/s": ({}, {"descent_speed": 0.01}, 1.0),
    "descent 4 cm/s": ({}, {"descent_speed": 0.04}, 1.0),
    "target depth x2": ({}, {}, 2.0),
}


def run_variant(material_name: str, controller: str, variant: str) -> dict[str, Any]:
    """The six pattern points of one material under one variant; mean thrust and contact."""
    scales, command_overrides, depth_scale = VARIANTS[variant]
    base = material(material_name)
    changed = dataclasses.replace(base, **{k: getattr(base, k) * s for k, s in scales.items()})
    command = DrillingCommand(**command_overrides)
    target_depth = min(TARGET_DEPTH[material_name] * depth_scale, base.geometry.drillable_thickness)
    env_kwargs = {"material": changed, "target_depth": target_depth}
    env_id = MATERIAL_ENVS[material_name]
    records = [run_drilling_episode(env_id, controller, 0, {**env_kwargs, "targets": (p,)}, command) for p in range(len(HOLE_PATTERN))]
    return summarise(records)


def summarise(records: list[DrillingRecord]) -> dict[str, Any]:
    ok = [r for r in records if r.failure is None]
    drilling = [np.isin(r.arrays()["phase"], ("descend", "hold")) for r in ok]
    return {
        "holes_finished": sum(r.success for r in ok),
        "mean_thrust_N": float(np.mean([mean_contact_thrust(r) for r in ok])),
        "mean_thrust_descend_hold_N": float(np.mean([mean_contact_thrust(r, d) for r, d in zip(ok, drilling, strict=True)])),
        "contact_time_s": float(np.mean([np.sum(r.arrays()["contact_fraction"]) * np.diff(r.time[:2])[0] for r in ok])),
        "hole_depth_mm": 1e3 * float(np.mean([max(r.hole_depth, default=0.0) for r in ok])),
        "diverged": len(records) - len(ok),
    }


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = benchmark_parser(__doc__, 1, "unused (seed 0)")
    add_parallel_arguments(parser)
    args = parse_benchmark_args(parser, argv)
    cells = [(m, c, v) for m in MATERIAL_ENVS for c in CONTROLLERS for v in VARIANTS]
    rows = map_cells(run_variant, cells, parallelism(args, parser))
    results: dict[str, Any] = {m: {c: {} for c in CONTROLLERS} for m in MATERIAL_ENVS}
    for (m, c, v), row in zip(cells, rows, strict=True):
        results[m][c][v] = row
        print(f"{m:7s} {c:4s} {v:20s} " + " ".join(f"{k}={val:.2f}" for k, val in row.items()))
    path = write_json(args.out, "thrust_factors", {"results": results, "paper_mean_thrust_N": {"wood": 10, "pla": 8, "carton": 4}},
                      "python -m benchmarks.thrust_factors")  # fmt: skip
    print(f"wrote {path}")
    return results


if __name__ == "__main__":
    main()
