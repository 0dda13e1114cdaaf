"""FIC against fair baselines: the paper's IC, a critically damped IC, the two OSC gain
settings, with the damping on the velocity or on its error, each with and without the
Panda's joint friction.

The paper's IC has the authors' 2.5 N s/m of damping; on the Panda's 4-11 kg of apparent
mass that is a damping ratio of about 0.05, and on frictionless joints it rings. Two
options take that artefact out: ``controller="ic_critical"`` (the same stiffness, the
damping matrix ``2 Lambda sqrt(A K)`` that damps every mode of each arm's task-space
dynamics critically) and
``joint_friction=True`` (Gaz et al. 2019's identified friction on every joint). Damping
the tool's velocity, ``-D xdot`` (the paper's eq. 4), also brakes a moving set-point: a
path at speed ``v`` lags by ``D v / K``, ``2 zeta v / omega`` (17 cm at 0.25 m/s for
the critically damped IC along x); damping the velocity error, ``D (xdot_d - xdot)``
(``TaskSpaceGains(damping_on="velocity_error")``), removes that lag, and the rows with
it measure what it changes. This benchmark runs the main job's parts for FIC (with its
default 0.25 m/s rate dead-band and with 1 mm/s), IC, the critically damped IC and the
OSC (compliance-matched, and robosuite's defaults), each with and without friction:

- free-space tracking (ViaPointReach, seeds 0..N-1): mean and settled error, peak force;
- Exp. 1 (clamped wood, 6 cm command, seed 0): peak thrust, depth, approach impact;
- Exp. 2 (pad-secured wood, the six pattern points, seed 0): holes, mean error, thrust.

    python -m benchmarks.fair_baselines [--seeds 5] [--out results]

Writes ``results/fair_baselines.json``.
"""

from __future__ import annotations

import itertools

from benchmarks.cli_args import benchmark_parser, parse_benchmark_args
from benchmarks.deadband_sweep import gains
from benchmarks.main_job_cell import run_main_job_cell
from controllers import ControllerParams, TaskSpaceGains
from run_tools.results_file import write_json

VELOCITY_ERROR_DAMPING = ControllerParams(gains=TaskSpaceGains(damping_on="velocity_error"))
# (label, controller, controller params): the FIC also with a 1 mm/s rate dead-band (the
# earlier default), which decides whether it can settle against friction; the critically
# damped baselines with either damping
CONTROLLERS = (
    ("fic", "fic", None),
    ("fic, 1 mm/s rate dead-band", "fic", gains(1e-3, 1e-3)),
    ("ic", "ic", None),
    ("ic_critical", "ic_critical", None),
    ("ic_critical, velocity-error damping", "ic_critical", VELOCITY_ERROR_DAMPING),
    ("osc", "osc", None),
    ("osc, velocity-error damping", "osc", VELOCITY_ERROR_DAMPING),
    ("osc_robosuite", "osc_robosuite", None),
)
FRICTION = (False, True)


def run_cell(controller: str, params: ControllerParams | None, joint_friction: bool, seeds: int) -> dict[str, float]:
    """The main job's parts for this controller, gains and joints."""
    return run_main_job_cell(controller, {"joint_friction": joint_friction, "controller_params": params}, seeds)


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
