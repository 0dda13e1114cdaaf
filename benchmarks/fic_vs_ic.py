"""Main job: FIC vs IC on the same commands, same seeds, same gains.

1. Free-space tracking (this file, ``TeleCoop/ViaPointReach-v0``): both arms track random
   synchronous via-points, driven by the scripted GUI-style operator. For each controller
   and seed it records, every 100 ms step, the TCP's distance to the cubic path's desired
   pose (tracking error) and to the task target (reach error), and the reach error just
   before each target switch (settled accuracy). Writes ``results/fic_vs_ic_tracking.*``.
2. Exp. 1, drilling clamped wood (:mod:`benchmarks.drilling_exp1`): ``results/drilling_exp1.*``.
3. Exp. 2-4, hole patterns in wood, PLA and carton (:mod:`benchmarks.drilling_pattern`):
   ``results/drilling_pattern.*``.
4. Exp. 5.1, a person drills a brick the arms hold (:mod:`benchmarks.human_held_drill`),
   Exp. 5.2, a person drills with the robot-held Dremel inside the FIC's tilt funnel
   (:mod:`benchmarks.guided_drill`), and Exp. 6, a box loaded with 2 kg while held
   (:mod:`benchmarks.box_loading`): ``results/{human_held_drill,guided_drill,box_loading}.*``.

    python -m benchmarks.fic_vs_ic [--seeds 10] [--out results] [--tracking-only] [--quick]
        [--backend process --workers 2]

``--quick`` runs every part CI-sized (2 tracking seeds, two seeds per co-worker task) into
``results/quick`` (``QUICK_RESULTS``, with its own report) unless ``--out`` names another
folder: a smoke run never overwrites the committed results or the README's headline.
Each part's cells are independent runs of one seed, so ``--backend process --workers N``
(or ``ray``) gives the serial results in less time (:mod:`run_tools.parallel`). Every
count and mean is reported with its 95 % interval over seeds (:mod:`benchmarks.intervals`).
"""

from __future__ import annotations

import argparse
import pathlib
from typing import Any

import gymnasium as gym
import numpy as np

import telecoop_envs  # noqa: F401  (registers the environments)
from benchmarks import box_loading, drilling_exp1, drilling_pattern, guided_drill, human_held_drill, report
from benchmarks.cli_args import benchmark_parser, parse_benchmark_args
from benchmarks.coworker_runs import LINE_STYLES
from benchmarks.intervals import mean_interval, trace_band
from benchmarks.names import CONTROLLER_COLOURS, CONTROLLER_LABELS, MAIN_JOB_CONTROLLERS
from benchmarks.tank_trace import TankTrace
from run_tools.figures import save_figure
from run_tools.parallel import Parallelism, add_parallel_arguments, map_cells, parallelism
from run_tools.results_file import write_json
from scripted_operators import ViaPointReachOperator
from telecoop_envs import ViaPointReachEnv, unwrap

ENV_ID = "TeleCoop/ViaPointReach-v0"
DEFAULT_RESULTS = pathlib.Path("results")
QUICK_RESULTS = DEFAULT_RESULTS / "quick"  # where a smoke run (--quick) writes
# The result files (results/<name>.json) of the main job's parts.
RESULT_FILES = ("fic_vs_ic_tracking", "drilling_exp1", "drilling_pattern", "human_held_drill", "guided_drill", "box_loading")
CONTROLLERS = MAIN_JOB_CONTROLLERS


def run_episode(controller: str, seed: int, env_kwargs: dict[str, Any] | None = None) -> dict[str, Any]:
    """One full episode; per-step arrays of shape (steps, 2 arms) and, if the simulation
    diverged, ``failure`` (the env's reason; the episode's samples stop there)."""
    env = gym.make(ENV_ID, controller=controller, **(env_kwargs or {}))
    operator = ViaPointReachOperator(env)
    obs, _ = env.reset(seed=seed)
    u = unwrap(env, ViaPointReachEnv)
    time, tracking_pos, tracking_rot, reach_pos, settled, force = [], [], [], [], [], []
    layout = u.observation_layout
    failure = None
    tank = TankTrace()
    while True:
        obs, _, terminated, truncated, info = env.step(operator.act(obs))
        if info["failure"] is not None:
            failure = f"seed {seed}: {info['failure']}"
            break
        tank.sample(info)
        time.append(info["time"])
        tracking_pos.append([info[a]["tracking_error_pos"] for a in ("left", "right")])
        tracking_rot.append([info[a]["tracking_error_rot"] for a in ("left", "right")])
        reach_pos.append(info["target_error_pos"])
        force.append([np.linalg.norm(info[a]["commanded_wrench"][:3]) for a in ("left", "right")])
        # The last step before a target switch: how well the arm settled on the target.
        if 0.0 < layout.get(obs, "time_to_switch")[0] <= u.dt + 1e-9:
            settled.append(info["target_error_pos"])
        if terminated or truncated:
            break
    env.close()
    return {
        "time": np.array(time),
        "tracking_pos": np.array(tracking_pos),
        "tracking_rot": np.array(tracking_rot),
        "reach_pos": np.array(reach_pos),
        "settled_pos": np.array(settled),
        "force": np.array(force),
        "tank": tank,
        "failure": failure,
    }


def summarise(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    cat = {k: np.concatenate([e[k] for e in episodes]) for k in ("tracking_pos", "tracking_rot", "reach_pos", "settled_pos", "force")}
    return {
        "tracking_error_mean_mm": 1e3 * float(cat["tracking_pos"].mean()),
        "tracking_error_rms_mm": 1e3 * float(np.sqrt((cat["tracking_pos"] ** 2).mean())),
        "tracking_error_max_mm": 1e3 * float(cat["tracking_pos"].max()),
        "tracking_error_rot_mean_deg": float(np.degrees(cat["tracking_rot"].mean())),
        "settled_reach_error_mean_mm": 1e3 * float(cat["settled_pos"].mean()),
        "settled_reach_error_max_mm": 1e3 * float(cat["settled_pos"].max()),
        "commanded_force_mean_N": float(cat["force"].mean()),
        "commanded_force_max_N": float(cat["force"].max()),
        "samples": int(cat["tracking_pos"].size),
        "episodes": len(episodes),
        "episodes_diverged": sum(e["failure"] is not None for e in episodes),
        **TankTrace.pooled(e["tank"] for e in episodes).summary(),
        # over episodes, each episode's mean: the unit that is independent between seeds
        "tracking_error_mm": mean_interval([1e3 * float(e["tracking_pos"].mean()) for e in episodes if len(e["tracking_pos"])]),
        "settled_reach_error_mm": mean_interval([1e3 * float(e["settled_pos"].mean()) for e in episodes if len(e["settled_pos"])]),
    }


def plot(runs: dict[str, list[dict[str, Any]]], path: pathlib.Path) -> None:
    """Left arm, mean over seeds with 95 % bands: tracking error, distance to target, and
    the lower tank's energy (the VIC)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    for controller, episodes in runs.items():
        colour, label, style = CONTROLLER_COLOURS[controller], CONTROLLER_LABELS[controller], LINE_STYLES[controller]
        time = max((e["time"] for e in episodes), key=len)
        panels = [(axes[0], [1e3 * e["tracking_pos"][:, 0] for e in episodes]), (axes[1], [1e3 * e["reach_pos"][:, 0] for e in episodes])]
        if episodes[0]["tank"].energy:
            panels.append((axes[2], [np.asarray(e["tank"].energy) for e in episodes]))
        for ax, traces in panels:
            mean, low, high = trace_band(traces)
            ax.plot(time[: len(mean)], mean, color=colour, ls=style, lw=1.3, label=label)
            ax.fill_between(time[: len(mean)], low, high, color=colour, alpha=0.15, lw=0)
    axes[0].set_ylabel("tracking error to path [mm]")
    axes[1].set_ylabel("distance to target [mm]")
    axes[1].set_yscale("log")
    axes[2].set_ylabel("tank energy, lower arm [J]")
    axes[2].set_xlabel("time [s]")
    axes[0].legend(fontsize=8, ncol=3)
    axes[0].set_title(f"{ENV_ID}, left arm: mean over {len(next(iter(runs.values())))} seeds,\n95 % bands; the same operator and gains")
    save_figure(fig, path)


def main(argv: list[str] | None = None) -> dict[str, dict[str, float]]:
    parser = benchmark_parser(__doc__, 10, "episodes per controller (seeds 0..N-1)")
    parser.add_argument("--tracking-only", action="store_true", help="run part 1 only (skip the drilling and co-worker experiments)")
    parser.add_argument("--quick", action="store_true", help="every part CI-sized (a smoke run; its numbers are not the README's)")
    add_parallel_arguments(parser)
    args = parse_benchmark_args(parser, argv)
    if args.quick:
        args.seeds = min(args.seeds, 2)
    args.out = results_folder(args.out, args.quick)
    summary = tracking(args, parallelism(args, parser))
    if not args.tracking_only:
        shared = ["--out", str(args.out), "--backend", args.backend, "--workers", str(args.workers)]
        shared += (["--no-plot"] if args.no_plot else []) + (["--ray-address", args.ray_address] if args.ray_address else [])
        small = ["--seeds", "1"] if args.quick else []
        print("\n# Exp. 1: drilling clamped wood")
        drilling_exp1.main(shared + small)
        print("\n# Exp. 2-4: hole patterns")
        drilling_pattern.main(shared + small)
        for title, part in (("Exp. 5.1: a person drills a held brick", human_held_drill), ("Exp. 5.2: guided drilling", guided_drill),
                            ("Exp. 6: box loading", box_loading)):  # fmt: skip
            print(f"\n# {title}")
            part.main(shared + (["--quick"] if args.quick else []))
        report.write_report(args.out)
    return summary


def results_folder(out: pathlib.Path, quick: bool) -> pathlib.Path:
    """Where a run writes: ``out``, but a smoke run (``quick``) asked for the default
    folder writes into :data:`QUICK_RESULTS`, leaving the committed results alone."""
    return QUICK_RESULTS if quick and out == DEFAULT_RESULTS else out


def tracking(args: argparse.Namespace, where: Parallelism) -> dict[str, dict[str, float]]:
    """Part 1: free-space tracking."""
    episodes = map_cells(run_episode, [(c, seed) for c in CONTROLLERS for seed in range(args.seeds)], where)
    runs = {c: episodes[i * args.seeds : (i + 1) * args.seeds] for i, c in enumerate(CONTROLLERS)}
    summary = {c: summarise(runs[c]) for c in CONTROLLERS}
    command = f"python -m benchmarks.fic_vs_ic --seeds {args.seeds} --tracking-only"
    failures = {c: [e["failure"] for e in runs[c] if e["failure"] is not None] for c in CONTROLLERS}
    payload = {"env": ENV_ID, "seeds": args.seeds, "results": summary, "failures": failures}
    json_path = write_json(args.out, "fic_vs_ic_tracking", payload, command)
    if not args.no_plot:
        plot(runs, args.out / "fic_vs_ic_tracking.png")
    header = f"{'metric':34s}" + "".join(f"{c.upper():>15s}" for c in CONTROLLERS)
    print(header)
    for key in summary[CONTROLLERS[0]]:
        if not isinstance(summary[CONTROLLERS[0]][key], dict):
            print(f"{key:34s}" + "".join(f"{summary[c][key]:15.2f}" for c in CONTROLLERS))
    for c in CONTROLLERS:
        for e in runs[c]:
            if e["failure"] is not None:
                print(f"{c.upper()} diverged, {e['failure']}")
    print(f"wrote {json_path}")
    return summary


if __name__ == "__main__":
    main()
