"""FIC against a fair IC: the paper's IC, a critically damped IC, each with and without the
Panda's joint friction.

The paper's IC has the authors' 2.5 N s/m of damping; on the Panda's 4-11 kg of apparent
mass that is a damping ratio of about 0.05, and on frictionless joints it rings. Two
options take that artefact out: ``controller="ic_critical"`` (the same stiffness,
damping ``2 sqrt(K Lambda_ii)`` from each arm's task-space inertia) and
``joint_friction=True`` (Gaz et al. 2019's identified friction on every joint). This
benchmark runs the main job's parts for FIC (with its default 0.25 m/s rate dead-band and
with 1 mm/s), IC and the critically damped IC, each with and without friction:

- free-space tracking (ViaPointReach, seeds 0..N-1): mean and settled error, peak force;
- Exp. 1 (clamped wood, 6 cm command, seed 0): peak thrust, depth, approach impact;
- Exp. 2 (pad-secured wood, the six pattern points, seed 0): holes, mean error, thrust.

    python -m benchmarks.fair_baselines [--seeds 5] [--out results]

Writes ``results/fair_baselines.json``.
"""

from __future__ import annotations

import itertools

from benchmarks import drilling_exp1, drilling_pattern, fic_vs_ic
from benchmarks.deadband_sweep import gains
from benchmarks.drilling_runs import run_drilling_episode
from benchmarks.results_io import benchmark_parser, parse_benchmark_args, write_json
from controllers import ControllerParams

# (label, controller, controller params): the FIC also with a 1 mm/s rate dead-band (the
# earlier default), which decides whether it can settle against friction
CONTROLLERS = (
    ("fic", "fic", None),
    ("fic, 1 mm/s rate dead-band", "fic", gains(1e-3, 1e-3)),
    ("ic", "ic", None),
    ("ic_critical", "ic_critical", None),
)
FRICTION = (False, True)


def run_cell(controller: str, params: ControllerParams | None, joint_friction: bool, seeds: int) -> dict[str, float]:
    kwargs: dict[str, object] = {"joint_friction": joint_friction, "controller_params": params}
    tracking = fic_vs_ic.summarise([fic_vs_ic.run_episode(controller, s, kwargs) for s in range(seeds)])
    exp1 = drilling_exp1.summarise(run_drilling_episode(drilling_exp1.ENV_ID, controller, 0, {**drilling_exp1.ENV_KWARGS, **kwargs}))
    pattern = drilling_pattern.summarise(drilling_pattern.run_material("wood", controller, 1, kwargs))
    return {
        "tracking_error_mean_mm": tracking["tracking_error_mean_mm"],
        "settled_reach_error_mean_mm": tracking["settled_reach_error_mean_mm"],
        "commanded_force_max_N": tracking["commanded_force_max_N"],
        "tracking_episodes_diverged": tracking["episodes_diverged"],
        "exp1_peak_thrust_N": exp1["peak_thrust_N"],
        "exp1_depth_reached_mm": exp1["depth_reached_mm"],
        "exp1_approach_impact_N": exp1["approach_peak_thrust_N"],
        "exp2_wood_holes_finished": float(pattern["holes_finished"]),
        "exp2_wood_mean_hole_error_mm": pattern["mean_abs_error_mm"],
        "exp2_wood_mean_thrust_N": pattern["mean_thrust_N"],
    }


def main(argv: list[str] | None = None) -> dict[str, dict[str, float]]:
    parser = benchmark_parser(__doc__, 5, "tracking episodes per cell (seeds 0..N-1)")
    args = parse_benchmark_args(parser, argv)
    results = {}
    for (label, controller, params), friction in itertools.product(CONTROLLERS, FRICTION):
        key = f"{label}, {'joint friction' if friction else 'frictionless'}"
        results[key] = run_cell(controller, params, friction, args.seeds)
        print(key, {k: round(v, 2) for k, v in results[key].items()})
    path = write_json(args.out, "fair_baselines", {"results": results}, f"python -m benchmarks.fair_baselines --seeds {args.seeds}")
    print(f"wrote {path}")
    return results


if __name__ == "__main__":
    main()
