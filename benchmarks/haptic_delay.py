"""Haptic teleoperation of drilling wood across a delayed, band-limited channel.

The scripted human operator (:class:`scripted_operators.haptic_drilling_operator.HapticDrillingOperator`)
drills one hole in the pad-secured pine brick through the simulated Sigma.7 master, for
every one-way delay x bandwidth x controller of the grid (the same delay and rate in both
directions; 100 Hz hand commands, ``frame_skip=10``; at most ``--time`` seconds per
episode). Reported per cell: stability (no divergence; peak joint speed; the
passivity observer's energy and running minimum per port), whether the hole was finished (10 mm deep within 2 mm) and
how long it took, the hole's position error and depth, and the mean thrust while the bit
touched the wood. The paper claims FIC stays stable up to 1 s and 20 Hz.

    python -m benchmarks.haptic_delay [--time 60] [--out results]

Writes ``results/haptic_delay.json`` and ``results/haptic_delay.png`` (heatmaps).
"""

from __future__ import annotations

import argparse
import pathlib
from typing import Any

import gymnasium as gym
import numpy as np

import telecoop_envs  # noqa: F401  (registers the environments)
from benchmarks.results_io import save_figure, write_json
from scripted_operators.haptic_drilling_operator import HapticDrillingOperator
from telecoop_envs import DrillingEnv, unwrap

ENV_ID = "TeleCoop/DrillWood-v0"
DELAYS = (0.0, 0.1, 0.25, 0.5, 1.0)  # s, one way
BANDWIDTHS = (1000.0, 100.0, 20.0, 10.0)  # Hz
CONTROLLERS = ("fic", "ic")
FRAME_SKIP = 10  # 100 Hz hand commands
TARGET = 2  # pattern point


def run_cell(controller: str, delay: float, bandwidth: float, seconds: float, seed: int = 0) -> dict[str, Any]:
    env = gym.make(
        ENV_ID, controller=controller, action_mode="haptic", frame_skip=FRAME_SKIP, delay=delay, bandwidth=bandwidth,
        targets=(TARGET,), max_episode_steps=int(round(seconds * 1000 / FRAME_SKIP)),
    )  # fmt: skip
    task = unwrap(env, DrillingEnv)
    operator = HapticDrillingOperator(env, seed=seed)
    obs, info = env.reset(seed=seed)
    peak_speed, thrust_sum, contact = 0.0, 0.0, 0.0
    failure, finished_at = None, float("nan")
    dof = task.arms[0].dof_index
    while True:
        obs, _, terminated, truncated, info = env.step(operator.act(obs))
        if "failure" in info:
            failure = info["failure"]
            break
        peak_speed = max(peak_speed, float(np.max(np.abs(task.data.qvel[dof]))))
        stats = info["drilling"]
        thrust_sum += stats["mean_thrust"] * stats["contact_fraction"]
        contact += stats["contact_fraction"]
        if terminated:
            finished_at = info["time"]
        if terminated or truncated:
            break
    holes = task.finished_holes
    hole = task.target_hole()
    error = (
        (np.hypot(holes[0][1], holes[0][2]) if holes else float(np.linalg.norm(task.hole_position_error())))
        if (holes or hole)
        else float("nan")
    )
    observed = info.get("passivity", {})
    env.close()
    return {
        "diverged": failure is not None,
        "failure": failure,
        "finished": bool(holes) and bool(info.get("is_success", False)),
        "time_to_finish_s": finished_at,
        "hole_error_mm": 1e3 * error,
        "hole_depth_mm": 1e3 * (holes[0][0] if holes else (hole.depth if hole else 0.0)),
        "mean_thrust_N": thrust_sum / contact if contact else 0.0,
        "peak_joint_speed_rad_s": peak_speed,
        # passivity observer, energy into each element (J): its value at the end and its minimum
        **{
            f"{port}_{kind}_J": float(observed.get(port, {}).get(kind, float("nan")))
            for port in ("controller_left", "reference_left", "environment_left", "hand", "master_she", "channel_master")
            for kind in ("energy", "minimum")
        },
    }


def plot(results: dict, path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    metrics = (("time_to_finish_s", "time to finish the hole [s] (blank: not finished)"), ("hole_error_mm", "hole position error [mm]"),
               ("mean_thrust_N", "mean thrust in contact [N]"))  # fmt: skip
    fig, axes = plt.subplots(len(metrics), len(CONTROLLERS), figsize=(9, 9))
    for row, (key, title) in enumerate(metrics):
        for col, controller in enumerate(CONTROLLERS):
            grid = np.array([[results[controller][f"{d}s@{b:g}Hz"][key] for b in BANDWIDTHS] for d in DELAYS], dtype=float)
            diverged = np.array([[results[controller][f"{d}s@{b:g}Hz"]["diverged"] for b in BANDWIDTHS] for d in DELAYS])
            ax = axes[row, col]
            image = ax.imshow(np.where(diverged, np.nan, grid), cmap="viridis", aspect="auto")
            for i in range(len(DELAYS)):
                for j in range(len(BANDWIDTHS)):
                    text = "DIV" if diverged[i, j] else ("-" if np.isnan(grid[i, j]) else f"{grid[i, j]:.1f}")
                    ax.text(j, i, text, ha="center", va="center", color="w", fontsize=8)
            ax.set_xticks(range(len(BANDWIDTHS)), [f"{b:g}" for b in BANDWIDTHS])
            ax.set_yticks(range(len(DELAYS)), [f"{d:g}" for d in DELAYS])
            ax.set_xlabel("bandwidth [Hz]")
            ax.set_ylabel("one-way delay [s]")
            ax.set_title(f"{controller.upper()}: {title}", fontsize=8)
            fig.colorbar(image, ax=ax)
    save_figure(fig, path)


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--time", type=float, default=60.0, help="longest episode, s of simulated time")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"), help="output folder")
    parser.add_argument("--no-plot", action="store_true", help="skip the PNG (no matplotlib needed)")
    args = parser.parse_args(argv)
    if not args.time > 0.0:
        parser.error("--time must be > 0")
    results = {c: {f"{d}s@{b:g}Hz": run_cell(c, d, b, args.time) for d in DELAYS for b in BANDWIDTHS} for c in CONTROLLERS}
    payload = {
        "env": ENV_ID, "operator": "HapticDrillingOperator (scripted human)", "frame_skip": FRAME_SKIP, "target": TARGET,
        "episode_limit_s": args.time, "delays_s": DELAYS, "bandwidths_hz": BANDWIDTHS, "results": results,
        "paper": "FIC stays stable with delays up to 1 s and bandwidth down to 20 Hz (paper, citing Babarahmati 2020)",
    }  # fmt: skip
    path = write_json(args.out, "haptic_delay", payload, f"python -m benchmarks.haptic_delay --time {args.time:g}")
    if not args.no_plot:
        plot(results, args.out / "haptic_delay.png")
    print(f"{'cell':16s}" + "".join(f"{c.upper() + ' ' + k:>22s}" for c in CONTROLLERS for k in ("finish s", "err mm", "thrust N")))
    for d in DELAYS:
        for b in BANDWIDTHS:
            key = f"{d}s@{b:g}Hz"
            row = ""
            for c in CONTROLLERS:
                r = results[c][key]
                row += "".join(
                    f"{'DIV' if r['diverged'] else r[k]:>22}" if r["diverged"] else f"{r[k]:22.2f}"
                    for k in ("time_to_finish_s", "hole_error_mm", "mean_thrust_N")
                )
            print(f"{key:16s}{row}")
    print(f"wrote {path}")
    return results


if __name__ == "__main__":
    main()
