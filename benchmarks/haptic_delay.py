"""Haptic teleoperation of drilling wood across a delayed, band-limited channel.

The scripted human operator (:class:`scripted_operators.haptic_drilling_operator.HapticDrillingOperator`)
drills one hole in the pad-secured pine brick through the simulated Sigma.7 master, for
every one-way delay x bandwidth x controller x seed of the grid (the same delay and rate in
both directions; 100 Hz hand commands, ``frame_skip=10``; at most ``--time`` seconds per
episode). The seed sets the env's draws and the operator's tremor. Reported per cell, over
the seeds (mean and standard deviation): stability (runs without divergence; peak joint
speed; the passivity observer's energy and running minimum per port), whether the hole was
finished (10 mm deep within 2 mm) and how long it took, the hole's position error and
depth, and the mean thrust while the bit touched the wood. The paper claims FIC stays
stable up to 1 s and 20 Hz.

A controller name with ``+tdpa`` (``ic+tdpa``, ``osc+tdpa``...) runs it with the channel's
time-domain passivity controllers on, ``+tdpa_er`` with them and energy reflection
(:mod:`telecoop_envs.teleop.time_domain_passivity`).
Every run also reports the channel's own passivity observers (their lowest margin ``W``
on each side, J) and what the controllers dissipated.

    python -m benchmarks.haptic_delay [--seeds 3] [--time 120] [--backend process|ray --workers 2] [--frictionless]
        [--controllers fic ic ic_critical ic+tdpa] [--delays ...] [--bandwidths ...] [--operator waiting|crossover]
        [--out results]

``--operator crossover`` drives the master with the continuously correcting human
(:class:`scripted_operators.CrossoverDrillingOperator`, McRuer's crossover model) instead
of the one who moves and then waits a round trip before correcting.

Writes ``results/haptic_delay.json`` and ``results/haptic_delay.png`` (heatmaps);
``--frictionless`` writes ``haptic_delay_frictionless.*`` (joints without friction), a
grid with a ``+tdpa`` or ``+tdpa_er`` variant ``haptic_delay_tdpa.*``, and the crossover
operator adds ``_crossover``.
"""

from __future__ import annotations

import argparse
import itertools
import pathlib
from typing import Any

import gymnasium as gym
import numpy as np

import telecoop_envs  # noqa: F401  (registers the environments)
from benchmarks.cli_args import benchmark_parser, parse_benchmark_args
from benchmarks.intervals import mean_interval, proportion_interval
from benchmarks.names import MAIN_JOB_CONTROLLERS
from benchmarks.tank_trace import TankTrace
from controllers.registry import CONTROLLERS as ALL_CONTROLLERS
from run_tools.figures import save_figure
from run_tools.parallel import add_parallel_arguments, map_cells, parallelism
from run_tools.results_file import write_json
from scripted_operators.crossover_drilling_operator import CrossoverDrillingOperator
from scripted_operators.haptic_drilling_operator import HapticDrillingOperator
from telecoop_envs import DrillingEnv, unwrap
from telecoop_envs.teleop.channel import PASSIVITY_MODES

ENV_ID = "TeleCoop/DrillWood-v0"
DELAYS = (0.0, 0.1, 0.25, 0.5, 1.0)  # s, one way
BANDWIDTHS = (1000.0, 100.0, 20.0, 10.0)  # Hz
CONTROLLERS = MAIN_JOB_CONTROLLERS  # every controller; variants with +tdpa on request
FRAME_SKIP = 10  # 100 Hz hand commands
TARGET = 2  # pattern point
PORTS = ("controller_left", "reference_left", "environment_left", "hand", "master_she", "channel_master")
SPREAD_KEYS = ("time_to_finish_s", "hole_error_mm", "hole_depth_mm", "mean_thrust_N", "peak_joint_speed_rad_s", "late_tip_speed_mm_s")
LATE_WINDOW_S = 5.0  # s: the window of late_tip_speed_mm_s
VARIANT_SEPARATOR = "+"  # "ic+tdpa": a controller and the channel's passivity mode
# The scripted humans at the master: the one who moves, then waits a round trip before
# correcting, and the crossover-model one who corrects continuously.
OPERATORS = {"waiting": HapticDrillingOperator, "crossover": CrossoverDrillingOperator}
CHANNEL_SIDES = ("master", "replica")


def controller_variant(name: str) -> tuple[str, str]:
    """``"ic+tdpa"`` -> ("ic", "tdpa"); ``"ic+tdpa_er"`` -> ("ic", "tdpa_er"); ``"ic"`` ->
    ("ic", "none")."""
    controller, separator, passivity = name.partition(VARIANT_SEPARATOR)
    modes = [m for m in PASSIVITY_MODES if m != "none"]
    if controller not in ALL_CONTROLLERS or (separator and passivity not in modes):
        raise ValueError(
            f"unknown controller variant {name!r}: a controller of {sorted(ALL_CONTROLLERS)}, optionally with "
            + " or ".join(f"{VARIANT_SEPARATOR}{m}" for m in modes)
        )
    return controller, passivity if separator else "none"


def parse_haptic_args(parser: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace:
    """The common arguments checked: ``--seeds``, ``--time`` (> 0) and every
    ``--controllers`` entry a known controller variant (:func:`controller_variant`)."""
    args = parse_benchmark_args(parser, argv)
    if not args.time > 0.0:
        parser.error("--time must be > 0")
    try:
        for name in args.controllers:
            controller_variant(name)
    except ValueError as exc:
        parser.error(str(exc))
    return args


def run_haptic_episode(
    env_id: str, controller: str, seed: int, seconds: float, env_kwargs: dict[str, Any], channel_trace: list[list[float]] | None = None,
    operator: str = "waiting",
) -> dict[str, Any]:  # fmt: skip
    """One haptic drilling episode of at most ``seconds`` with the scripted human
    ``operator`` (:data:`OPERATORS`); its outcome (SI, mm, N). With ``channel_trace``,
    each step appends ``[time, then per side (master, replica): its dissipated, reflected
    and margin energies summed over the ports]`` (s, J) to it."""
    env = gym.make(
        env_id, controller=controller, action_mode="haptic", frame_skip=FRAME_SKIP,
        max_episode_steps=int(round(seconds * 1000 / FRAME_SKIP)), **env_kwargs,
    )  # fmt: skip
    task = unwrap(env, DrillingEnv)
    human = OPERATORS[operator](env, seed=seed)
    obs, info = env.reset(seed=seed)
    peak_speed, thrust_sum, contact = 0.0, 0.0, 0.0
    failure, finished_at = None, float("nan")
    dof = task.arms[0].dof_index
    tank = TankTrace()
    tip_speeds: list[float] = []  # per step, m/s
    tip = task.tool_pose(0)[0].copy()
    lowest_margin = dict.fromkeys(CHANNEL_SIDES, 0.0)
    dissipated = dict.fromkeys(CHANNEL_SIDES, 0.0)
    reflected = dict.fromkeys(CHANNEL_SIDES, 0.0)
    while True:
        obs, _, terminated, truncated, info = env.step(human.act(obs))
        if info["failure"] is not None:
            failure = info["failure"]
            break
        tank.sample(info)
        ports = info["master"]["channel_ports"]
        for side in CHANNEL_SIDES:
            lowest_margin[side] = min(lowest_margin[side], *ports[side]["margin_J"])
            dissipated[side] = float(sum(ports[side]["dissipated_J"]))
            reflected[side] = float(sum(ports[side]["reflected_J"]))
        if channel_trace is not None:
            channel_trace.append(
                [info["time"], *(v for side in CHANNEL_SIDES for v in (dissipated[side], reflected[side], sum(ports[side]["margin_J"])))]
            )
        peak_speed = max(peak_speed, float(np.max(np.abs(task.data.qvel[dof]))))
        new_tip = task.tool_pose(0)[0].copy()
        tip_speeds.append(float(np.linalg.norm(new_tip - tip)) / task.dt)
        tip = new_tip
        stats = info["drilling"]
        thrust_sum += stats["mean_thrust"] * stats["contact_fraction"]
        contact += stats["contact_fraction"]
        if terminated:
            finished_at = info["time"]
        if terminated or truncated:
            break
    holes = task.finished_holes
    hole = task.target_hole()
    if holes:
        depth, error_x, error_y = holes[0]
    elif hole is not None:
        depth, (error_x, error_y) = hole.depth, (float(e) for e in task.hole_position_error())
    else:
        depth, error_x, error_y = 0.0, float("nan"), float("nan")
    observed = info.get("passivity", {})
    env.close()
    return {
        "diverged": failure is not None,
        "failure": failure,
        "finished": bool(holes) and bool(info.get("is_success", False)),
        "time_to_finish_s": finished_at,
        "hole_error_mm": 1e3 * float(np.hypot(error_x, error_y)),
        "hole_error_x_mm": 1e3 * error_x,
        "hole_error_y_mm": 1e3 * error_y,
        "hole_depth_mm": 1e3 * depth,
        "mean_thrust_N": thrust_sum / contact if contact else 0.0,
        "peak_joint_speed_rad_s": peak_speed,
        # RMS speed of the drill's tip over the episode's last LATE_WINDOW_S: a loop that
        # oscillates without diverging keeps it moving (mm/s)
        "late_tip_speed_mm_s": 1e3 * float(np.sqrt(np.mean(np.square(tip_speeds[-int(LATE_WINDOW_S / task.dt) :])))) if tip_speeds else 0.0,
        **tank.summary(),
        # the channel's passivity observers (translation and rotation ports): the lowest
        # margin W on each side (J; < 0: the channel generated energy), the energy the
        # passivity controllers dissipated (J; 0 without them) and what each side reflected
        # (J; 0 without energy reflection)
        **{f"channel_{side}_lowest_margin_J": lowest_margin[side] for side in CHANNEL_SIDES},
        **{f"channel_{side}_dissipated_J": dissipated[side] for side in CHANNEL_SIDES},
        **{f"channel_{side}_reflected_J": reflected[side] for side in CHANNEL_SIDES},
        # passivity observer, energy into each element (J): its value at the end and its minimum
        **{f"{port}_{kind}_J": float(observed.get(port, {}).get(kind, float("nan"))) for port in PORTS for kind in ("energy", "minimum")},
    }


def run_cell(
    controller: str, delay: float, bandwidth: float, seconds: float, seed: int = 0, extra: dict[str, Any] | None = None,
    operator: str = "waiting",
) -> dict[str, Any]:  # fmt: skip
    """One grid cell and seed: drilling wood at pattern point ``TARGET`` through the channel."""
    name, passivity = controller_variant(controller)
    kwargs = {"delay": delay, "bandwidth": bandwidth, "passivity": passivity, "targets": (TARGET,), **(extra or {})}
    return run_haptic_episode(ENV_ID, name, seed, seconds, kwargs, operator=operator)


def cell_key(delay: float, bandwidth: float) -> str:
    return f"{delay}s@{bandwidth:g}Hz"


def summarise_seeds(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Over the seeds of one cell: the counts with their 95 % Wilson intervals
    (``diverged_rate``, ``finished_rate``), and each metric's mean, standard deviation
    (ddof 1) and 95 % t-interval (``<metric>_interval``): time to finish over the finished
    runs, the rest over the runs that did not diverge."""
    stable = [r for r in runs if not r["diverged"]]
    finished = [r for r in stable if r["finished"]]
    summary: dict[str, Any] = {"runs": len(runs), "diverged": len(runs) - len(stable), "finished": len(finished),
                               "diverged_rate": proportion_interval(len(runs) - len(stable), len(runs)),
                               "finished_rate": proportion_interval(len(finished), len(runs))}  # fmt: skip
    for key in SPREAD_KEYS:
        pool = finished if key == "time_to_finish_s" else stable
        interval = mean_interval(r[key] for r in pool)
        summary[key], summary[f"{key}_std"], summary[f"{key}_interval"] = interval["mean"], interval["std"], interval
    for port in PORTS:
        summary[f"{port}_minimum_J"] = float(min((r[f"{port}_minimum_J"] for r in stable), default=float("nan")))
    for side in CHANNEL_SIDES:
        summary[f"channel_{side}_lowest_margin_J"] = float(
            min((r[f"channel_{side}_lowest_margin_J"] for r in stable), default=float("nan"))
        )
        for kind in ("dissipated", "reflected"):
            key = f"channel_{side}_{kind}_J"
            summary[key] = float(np.mean([r[key] for r in stable])) if stable else float("nan")
    summary["failures"] = [r["failure"] for r in runs if r["diverged"]]
    return summary


def plot(results: dict, delays: tuple[float, ...], bandwidths: tuple[float, ...], path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    metrics = (("time_to_finish_s", "mean time to finish [s]"), ("hole_error_mm", "hole position error [mm]"),
               ("mean_thrust_N", "mean thrust in contact [N]"))  # fmt: skip
    controllers = list(results)
    fig, axes = plt.subplots(len(metrics), len(controllers), figsize=(4 * len(controllers), 9), squeeze=False)
    for row, (key, title) in enumerate(metrics):
        for col, controller in enumerate(controllers):
            cells = [[results[controller][cell_key(d, b)] for b in bandwidths] for d in delays]
            grid = np.array([[c[key] for c in line] for line in cells], dtype=float)
            ax = axes[row, col]
            image = ax.imshow(grid, cmap="viridis", aspect="auto")
            for i, line in enumerate(cells):
                for j, c in enumerate(line):
                    text = "-" if np.isnan(grid[i, j]) else f"{grid[i, j]:.1f}"
                    if c["diverged"]:
                        text += f"\n{c['diverged']}/{c['runs']} DIV"
                    ax.text(j, i, text, ha="center", va="center", color="w", fontsize=7)
            ax.set_xticks(range(len(bandwidths)), [f"{b:g}" for b in bandwidths])
            ax.set_yticks(range(len(delays)), [f"{d:g}" for d in delays])
            ax.set_xlabel("bandwidth [Hz]")
            ax.set_ylabel("one-way delay [s]")
            ax.set_title(f"{controller.upper()}: {title}", fontsize=8)
            fig.colorbar(image, ax=ax)
    save_figure(fig, path)


def main(argv: list[str] | None = None) -> dict:
    parser = benchmark_parser(__doc__, 3, "episodes per cell (seeds 0..N-1)")
    parser.add_argument("--time", type=float, default=120.0, help="longest episode, s of simulated time")
    add_parallel_arguments(parser)
    parser.add_argument("--frictionless", action="store_true", help="joints without friction (writes haptic_delay_frictionless.*)")
    parser.add_argument("--controllers", nargs="+", default=list(CONTROLLERS), help="controllers, each optionally with +tdpa or +tdpa_er")
    parser.add_argument("--delays", nargs="+", type=float, default=list(DELAYS), help="one-way delays, s")
    parser.add_argument("--bandwidths", nargs="+", type=float, default=list(BANDWIDTHS), help="channel rates, Hz")
    parser.add_argument("--operator", choices=sorted(OPERATORS), default="waiting", help="the scripted human (writes *_crossover.*)")
    args = parse_haptic_args(parser, argv)
    tdpa = any(controller_variant(c)[1] != "none" for c in args.controllers)
    delays, bandwidths = tuple(args.delays), tuple(args.bandwidths)
    extra = {"joint_friction": not args.frictionless}
    grid = list(itertools.product(args.controllers, delays, bandwidths, range(args.seeds)))
    runs = map_cells(run_cell, [(c, d, b, args.time, s, extra, args.operator) for c, d, b, s in grid], parallelism(args, parser))
    by_cell: dict[str, dict[str, list[dict[str, Any]]]] = {c: {} for c in args.controllers}
    for (c, d, b, _), run in zip(grid, runs, strict=True):
        by_cell[c].setdefault(cell_key(d, b), []).append(run)
    results = {c: {key: summarise_seeds(cell) for key, cell in cells.items()} for c, cells in by_cell.items()}
    crossover = args.operator == "crossover"
    name = "haptic_delay" + ("_frictionless" if args.frictionless else "") + ("_tdpa" if tdpa else "") + ("_crossover" if crossover else "")
    command = (
        f"python -m benchmarks.haptic_delay --seeds {args.seeds} --time {args.time:g}"
        + (" --frictionless" if args.frictionless else "")
        + (" --operator crossover" if crossover else "")
        + f" --controllers {' '.join(args.controllers)} --delays {' '.join(f'{d:g}' for d in delays)}"
        + f" --bandwidths {' '.join(f'{b:g}' for b in bandwidths)}"
    )
    payload = {
        "env": ENV_ID, "operator": f"{OPERATORS[args.operator].__name__} (scripted human, {args.operator})", "frame_skip": FRAME_SKIP,
        "target": TARGET,
        "joint_friction": not args.frictionless, "episode_limit_s": args.time, "seeds": args.seeds,
        "delays_s": delays, "bandwidths_hz": bandwidths, "results": results,
        "paper": "FIC stays stable with delays up to 1 s and bandwidth down to 20 Hz (paper, citing Babarahmati 2020)",
    }  # fmt: skip
    path = write_json(args.out, name, payload, command)
    if not args.no_plot:
        plot(results, delays, bandwidths, args.out / f"{name}.png")
    print(f"{'cell':14s}" + "".join(f"{c.upper():>34s}" for c in args.controllers))
    for d, b in itertools.product(delays, bandwidths):
        row = ""
        for c in args.controllers:
            r = results[c][cell_key(d, b)]
            finish = f"{r['time_to_finish_s']:5.1f}+-{r['time_to_finish_s_std']:4.1f} s"
            row += f"{r['diverged']}/{r['runs']} div, {r['finished']} done, {finish}".rjust(34)
        print(f"{cell_key(d, b):14s}{row}")
    print(f"wrote {path}")
    return results


if __name__ == "__main__":
    main()
