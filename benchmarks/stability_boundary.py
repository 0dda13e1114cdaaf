"""Where haptic teleoperation loses stability, per controller: one factor at a time.

From a base cell (drilling wood through the simulated Sigma.7, one-way delay 0.25 s,
100 Hz, the default hand), each factor is pushed in steps until the loop diverges:

- stiffness: the replica's translational stiffness x1, x3, x10, x30 (IC: ``K_zeta``; the
  critically damped IC re-derives its damping from it; FIC: ``K_zeta`` and ``F_max``
  together, which keeps its profile's shape and ``x_b``);
- delay: 1, 2, 4 s one way;
- bandwidth: 5, 2, 1 Hz;
- hand damping: 2, 0.5, 0 N s/m (default 8: a relaxed grip);
- packet loss: 50, 80, 95 %.

Each step runs ``--seeds`` episodes (seeds 0..N-1, each ``--time`` seconds; the seed draws
the env's noise and the operator's tremor). Reported per step, over its seeds: how many
diverged and how many finished the hole, each with its 95 % Wilson interval (the env's
reasons listed), the highest peak joint speed of the replica, the mean late tip speed with
its 95 % interval, the passivity observer's lowest energy at the replica's controller and
at the master's channel port (negative: the element delivered net energy), and the
channel's own lowest margins (:mod:`telecoop_envs.teleop.time_domain_passivity`). The
boundary per controller and factor is the first step at which any seed diverged ("none"
if none did): with N seeds, a step reported "none" diverges in fewer than about 3/N of its
runs (the upper end of the Wilson interval of 0 of N is 28 % for 10). "First not finished"
is the first step at which fewer than half the seeds finished. A controller with
``+tdpa`` runs with the channel's passivity controllers on, ``+tdpa_er`` with them and
energy reflection.

    python -m benchmarks.stability_boundary [--seeds 10] [--time 40] [--controllers fic ic ic+tdpa ...]
        [--operator waiting|crossover] [--factors delay_s ...] [--delays 0.1 0.2 ...]
        [--backend process|ray --workers 2] [--out results]

``--operator crossover`` drives the master with the continuously correcting human
(:class:`scripted_operators.CrossoverDrillingOperator`) and writes
``results/stability_boundary_crossover.json``.

Writes ``results/stability_boundary.json``; a run with a ``+tdpa_er`` variant writes
``results/stability_boundary_tdpa_er.json``.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from benchmarks import haptic_delay
from benchmarks.cli_args import benchmark_parser
from benchmarks.intervals import mean_interval, proportion_interval
from benchmarks.names import MAIN_JOB_CONTROLLERS
from controllers import ControllerParams, FICAxisParams, TaskSpaceGains
from run_tools.parallel import add_parallel_arguments, map_cells, parallelism
from run_tools.results_file import write_json
from telecoop_envs.teleop import HumanHandParams
from telecoop_envs.teleop.haptic_coupling import HapticConfig

CONTROLLERS = (*MAIN_JOB_CONTROLLERS, "ic+tdpa", "osc+tdpa")
BASE = {"delay": 0.25, "bandwidth": 100.0}
FACTORS: dict[str, tuple[float, ...]] = {
    "stiffness_scale": (3.0, 10.0, 30.0),
    "delay_s": (1.0, 2.0, 4.0),
    "bandwidth_hz": (5.0, 2.0, 1.0),
    "hand_damping_N_s_per_m": (2.0, 0.5, 0.0),
    "packet_loss": (0.5, 0.8, 0.95),
}


def stiffer(scale: float) -> ControllerParams:
    """The default gains with the translational stiffness scaled (see the module doc)."""
    default = TaskSpaceGains()  # the IC reads only K_zeta; F_max scales too so the axis stays a valid FIC axis
    scaled = tuple(FICAxisParams(k_zeta=a.k_zeta * scale, x_b=a.x_b, f_max=a.f_max * scale) for a in default.axes[:3])
    return ControllerParams(gains=dataclasses.replace(default, axes=scaled + default.axes[3:]))


def cell_kwargs(controller: str, factor: str | None, value: float) -> tuple[float, float, dict[str, Any]]:
    """(delay, bandwidth, extra env kwargs) of one step of one factor (``None``: the base)."""
    delay, bandwidth = BASE["delay"], BASE["bandwidth"]
    extra: dict[str, Any] = {}
    if factor == "stiffness_scale":
        extra["controller_params"] = stiffer(value)
    elif factor == "delay_s":
        delay = value
    elif factor == "bandwidth_hz":
        bandwidth = value
    elif factor == "hand_damping_N_s_per_m":
        extra["haptic_config"] = HapticConfig(hand=HumanHandParams(damping=value))
    elif factor == "packet_loss":
        extra["loss"] = value
    return delay, bandwidth, extra


# what each seed of a step reports
SEED_KEYS = ("diverged", "failure", "finished", "peak_joint_speed_rad_s", "late_tip_speed_mm_s", "controller_left_minimum_J",
             "channel_master_minimum_J", "channel_master_lowest_margin_J", "channel_replica_lowest_margin_J")  # fmt: skip


def run_seed(controller: str, factor: str | None, value: float, seconds: float, seed: int, operator: str = "waiting") -> dict[str, Any]:
    """One seed of one step: the metrics of :func:`summarise_step`."""
    delay, bandwidth, extra = cell_kwargs(controller, factor, value)
    r = haptic_delay.run_cell(controller, delay, bandwidth, seconds, seed, extra, operator)
    return {k: r[k] for k in SEED_KEYS}


def summarise_step(factor: str | None, value: float, runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Over the seeds of one step: counts with 95 % Wilson intervals, the highest peak joint
    speed, the mean late tip speed with its 95 % interval, and the lowest energies."""
    diverged = sum(r["diverged"] for r in runs)
    finished = sum(r["finished"] for r in runs)
    lowest = {k: min(r[k] for r in runs) for k in SEED_KEYS if k.endswith("_J")}
    return {
        "factor": factor or "base", "value": value, "runs": len(runs), "diverged": diverged, "finished": finished,
        "diverged_rate": proportion_interval(diverged, len(runs)), "finished_rate": proportion_interval(finished, len(runs)),
        "failures": [r["failure"] for r in runs if r["diverged"]],
        "peak_joint_speed_rad_s": max(r["peak_joint_speed_rad_s"] for r in runs),
        "late_tip_speed_mm_s": mean_interval(r["late_tip_speed_mm_s"] for r in runs), **lowest,
    }  # fmt: skip


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = benchmark_parser(__doc__, 10, "episodes per step (seeds 0..N-1)")
    parser.add_argument("--time", type=float, default=40.0, help="episode length, s of simulated time")
    parser.add_argument("--controllers", nargs="+", default=list(CONTROLLERS), help="controllers, each optionally with +tdpa or +tdpa_er")
    parser.add_argument("--operator", choices=sorted(haptic_delay.OPERATORS), default="waiting", help="the scripted human")
    parser.add_argument("--factors", nargs="+", choices=sorted(FACTORS), default=list(FACTORS), help="the factors to push")
    parser.add_argument("--delays", nargs="+", type=float, default=None, help="the delay factor's steps, s (default 1 2 4)")
    add_parallel_arguments(parser)
    args = haptic_delay.parse_haptic_args(parser, argv)
    controllers = tuple(args.controllers)
    factors = {f: (tuple(args.delays) if f == "delay_s" and args.delays else FACTORS[f]) for f in args.factors}
    steps: list[tuple[str, str | None, float]] = [(c, None, 0.0) for c in controllers]
    steps += [(c, f, v) for c in controllers for f, values in factors.items() for v in values]
    seeds = range(args.seeds)
    runs = map_cells(run_seed, [(*step, args.time, seed, args.operator) for step in steps for seed in seeds], parallelism(args, parser))
    results: dict[str, list[dict[str, Any]]] = {c: [] for c in controllers}
    for i, (c, factor, value) in enumerate(steps):
        results[c].append(summarise_step(factor, value, runs[i * args.seeds : (i + 1) * args.seeds]))
    boundary = {
        c: {f: next((r["value"] for r in results[c] if r["factor"] == f and r["diverged"]), "none") for f in factors} for c in controllers
    }
    # the first step at which most seeds did not finish the hole (diverged, or a loop that never settles)
    unfinished = {
        c: {f: next((r["value"] for r in results[c] if r["factor"] == f and 2 * r["finished"] < r["runs"]), "none") for f in factors}
        for c in controllers
    }
    for c in controllers:
        print(
            c.upper(),
            f"base diverged: {results[c][0]['diverged']}/{args.seeds}",
            "| boundary:",
            boundary[c],
            "| first unfinished:",
            unfinished[c],
        )
        for r in results[c]:
            energies = f"controller min {r['controller_left_minimum_J']:.3g} J, channel min {r['channel_master_minimum_J']:.3g} J"
            peak = (
                f"peak {r['peak_joint_speed_rad_s']:.2f} rad/s, late tip {r['late_tip_speed_mm_s']['mean']:.1f} mm/s, "
                f"finished {r['finished']}/{r['runs']}"
            )
            print(f"   {r['factor']:24s} {r['value']:7g}  diverged {r['diverged']}/{r['runs']}, {peak}, {energies}")
    payload = {
        "env": haptic_delay.ENV_ID, "operator": args.operator, "base": BASE, "factors": factors, "episode_s": args.time,
        "seeds": args.seeds, "results": results, "boundary": boundary, "first_unfinished": unfinished,
    }  # fmt: skip
    command = f"python -m benchmarks.stability_boundary --seeds {args.seeds} --time {args.time:g} --controllers {' '.join(controllers)}"
    if args.operator != "waiting" or list(factors) != list(FACTORS) or args.delays:
        command += f" --operator {args.operator} --factors {' '.join(factors)}"
        command += f" --delays {' '.join(f'{d:g}' for d in args.delays)}" if args.delays else ""
    reflection = any(haptic_delay.controller_variant(c)[1] == "tdpa_er" for c in controllers)
    name = "stability_boundary" + ("_tdpa_er" if reflection else "") + ("_crossover" if args.operator == "crossover" else "")
    path = write_json(args.out, name, payload, command)
    print(f"wrote {path}")
    return payload


if __name__ == "__main__":
    main()
