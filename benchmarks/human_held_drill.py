"""Exp. 5.1 of the paper: the robots hold a brick while a person drills it.

The scripted carrying operator (:class:`scripted_operators.CarryOperator`, the same
command for every controller) drives ``TeleCoop/HumanHeldDrill-v0`` for every controller
of the main job, seeds 0..N-1 (the seed draws the person's thrust profile, slip time and
tremor). Reported per controller (mean, standard deviation and 95 % interval; counts
with Wilson's 95 % interval, :mod:`benchmarks.intervals`): success, drops, where the hole
is on the brick against the mark the person aims at (the paper's "sub-millimetre drilling
accuracy"; the person follows the mark with a visuomotor delay), how far the brick moved
at the hole while pushed, the brick's peak speed and rise after the person's slip
(overshoot at the loss of contact), the person's thrust, the hole depth and the return
error.

    python -m benchmarks.human_held_drill [--seeds 20] [--quick] [--workers 2 --backend process] [--out results]

Writes ``results/human_held_drill.json`` and ``.png`` (the brick's height and the
person's thrust over time, mean over seeds with 95 % bands).
"""

from __future__ import annotations

import pathlib
from typing import Any

from benchmarks.coworker_runs import CoworkerRecord, Panel, compare_controllers, counted, plot_panels, spread
from benchmarks.names import MAIN_JOB_CONTROLLERS
from scripted_operators import CarryOperator

ENV_ID = "TeleCoop/HumanHeldDrill-v0"
CONTROLLERS = MAIN_JOB_CONTROLLERS


def sample(task: Any, info: dict[str, Any]) -> dict[str, float]:
    return {"time": info["time"], "height": float(task.object_pose()[0][2]), "thrust": info["drilling"]["mean_thrust"],
            "pushing": float(task.coworker.phase == "push")}  # fmt: skip


def summarise(records: list[CoworkerRecord]) -> dict[str, Any]:
    infos = [r.info for r in records]
    slipped = [i for i in infos if i["coworker"]["slip_time"] > 0.0 and not i["dropped"]]
    return {
        "episodes": len(records),
        "success": sum(bool(i.get("is_success")) for i in infos),
        "dropped": sum(bool(i.get("dropped")) for i in infos),
        "success_rate": counted([bool(i.get("is_success")) for i in infos]),
        "drop_rate": counted([bool(i.get("dropped")) for i in infos]),
        "hole_position_error_mm": spread([1e3 * i["hole_position_error"] for i in infos if i["hole_position_error"] >= 0.0]),
        "push_displacement_mm": spread([1e3 * i["coworker"]["push_displacement"] for i in infos if not i["dropped"]]),
        "slip_peak_speed_m_s": spread([i["coworker"]["slip_peak_speed"] for i in slipped]),
        "slip_rise_mm": spread([1e3 * i["coworker"]["slip_rise"] for i in slipped]),
        "peak_thrust_N": spread([i["coworker"]["peak_thrust"] for i in infos]),
        "hole_depth_mm": spread([1e3 * i["hole_depth"] for i in infos]),
        "max_slip_in_grip_mm": spread([1e3 * i["max_slip"] for i in infos]),
        "return_error_mm": spread([1e3 * i["return_error"] for i in infos if not i["dropped"]]),
    }


def plot(runs: dict[str, list[CoworkerRecord]], path: pathlib.Path) -> None:
    panels = (Panel("height", "brick height from start [mm]", lambda h: 1e3 * (h - h[0])), Panel("thrust", "bit thrust [N]"))
    seeds = len(next(iter(runs.values())))
    plot_panels(runs, panels, f"{ENV_ID}: mean over {seeds} seeds,\n95 % bands (a drop ends a trace)", path)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    paper = "Exp. 5.1: sub-millimetre hole accuracy for the person; smaller motion than an IC at a loss of contact"
    results = compare_controllers(
        __doc__, argv, name="human_held_drill", env_id=ENV_ID, controllers=CONTROLLERS, operator_type=CarryOperator,
        sample=sample, summarise=summarise, plot=plot, paper=paper,
    )  # fmt: skip
    for c, r in results.items():
        keys = ("hole_position_error_mm", "push_displacement_mm", "slip_peak_speed_m_s", "slip_rise_mm", "return_error_mm")
        hole, push, speed, rise, back = (r[k]["mean"] for k in keys)
        print(f"{c:12s} success {r['success']}/{r['episodes']} dropped {r['dropped']} hole {hole:.3f} mm off the mark,"
              f" displacement {push:.1f} mm,"
              f" after the slip {speed:.3f} m/s and {rise:.2f} mm up, return {back:.1f} mm")  # fmt: skip
    return results


if __name__ == "__main__":
    main()
