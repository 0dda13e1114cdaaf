"""How the FIC's results depend on its phase dead-bands, the evidence behind the defaults.

The FIC switches an axis from divergence to convergence when the error shrinks faster
than the rate dead-band, and not while the error is inside the error dead-band. The
authors' Panda code uses 0.01 and 0.25 (mixed units); this suite's defaults are 1 mm and
0.25 m/s on translation, chosen by this sweep. It runs the main job's FIC parts for every
pair of translational dead-bands below, with the rotational ones at their defaults, on
frictionless joints or (``--joint-friction``) with the Panda's joint friction. IC has no
phases, so its numbers do not move:

- free-space tracking (ViaPointReach, seeds 0..N-1): mean and settled error, peak force;
- Exp. 1 (clamped wood, 6 cm command, seed 0): peak thrust while drilling, depth reached,
  and the impact on the face during the approach;
- Exp. 2 (pad-secured wood, the six pattern points, seed 0): holes finished, mean hole
  error, mean thrust.

    python -m benchmarks.deadband_sweep [--seeds 5] [--joint-friction] [--out results]

Writes ``results/deadband_sweep.json`` (``deadband_sweep_friction.json`` with friction).
"""

from __future__ import annotations

import itertools

from benchmarks.cli_args import benchmark_parser, parse_benchmark_args
from benchmarks.main_job_cell import run_main_job_cell
from controllers import ControllerParams, TaskSpaceGains
from run_tools.results_file import write_json

ERROR_DEADBANDS = (1e-3, 1e-2)  # m: the default, the authors' 0.01 read as metres
RATE_DEADBANDS = (1e-3, 1e-2, 0.25)  # m/s: small, intermediate, the authors' 0.25 (the default)


def gains(error_deadband: float, rate_deadband: float) -> ControllerParams:
    """The default gains with the given translational dead-bands."""
    defaults = TaskSpaceGains()
    return ControllerParams(
        gains=TaskSpaceGains(
            error_deadband=(error_deadband,) * 3 + defaults.error_deadband[3:],
            rate_deadband=(rate_deadband,) * 3 + defaults.rate_deadband[3:],
        )
    )


def run_cell(params: ControllerParams, seeds: int, joint_friction: bool = False) -> dict[str, float]:
    """The main job's FIC parts with these gains."""
    return run_main_job_cell("fic", {"controller_params": params, "joint_friction": joint_friction}, seeds)


def main(argv: list[str] | None = None) -> dict[str, dict[str, float]]:
    parser = benchmark_parser(__doc__, 5, "tracking episodes per cell (seeds 0..N-1)")
    parser.add_argument("--joint-friction", action="store_true", help="with the Panda's joint friction (Gaz et al. 2019)")
    args = parse_benchmark_args(parser, argv)
    results = {}
    for error_db, rate_db in itertools.product(ERROR_DEADBANDS, RATE_DEADBANDS):
        key = f"error {error_db:g} m, rate {rate_db:g} m/s"
        results[key] = run_cell(gains(error_db, rate_db), args.seeds, args.joint_friction)
        print(key, {k: round(v, 2) for k, v in results[key].items()})
    defaults = TaskSpaceGains()
    payload = {
        "controller": "fic",
        "joint_friction": args.joint_friction,
        "defaults": {"error_deadband": defaults.error_deadband, "rate_deadband": defaults.rate_deadband},
        "results": results,
    }
    name = "deadband_sweep_friction" if args.joint_friction else "deadband_sweep"
    flag = " --joint-friction" if args.joint_friction else ""
    path = write_json(args.out, name, payload, f"python -m benchmarks.deadband_sweep --seeds {args.seeds}{flag}")
    print(f"wrote {path}")
    return results


if __name__ == "__main__":
    main()
