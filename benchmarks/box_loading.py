"""Exp. 6 of the paper: the box carried to the co-worker, loaded with 2 kg, carried back.

The scripted carrying operator (:class:`scripted_operators.CarryOperator`, the same
command for every controller) drives ``TeleCoop/BoxLoading-v0`` for every controller of
the main job, seeds 0..N-1 (the seed draws the loading plan). Reported per controller
(mean, standard deviation and 95 % interval over seeds; counts with Wilson's 95 %
interval, :mod:`benchmarks.intervals`): success, drops, each arm's
tracking error across the squeeze axis while carrying (and the worse arm's), without and
with the load, against the FIC's ``x_b`` = 5 cm (the paper: FIC keeps its accuracy with the load),
the pads' squeeze force, the box's slip in the grip and its return error.

    python -m benchmarks.box_loading [--seeds 20] [--quick] [--workers 2 --backend process] [--out results]

Writes ``results/box_loading.json`` and ``results/box_loading.png`` (the tracking error and
the load over time, mean over seeds with 95 % bands).
"""

from __future__ import annotations

import pathlib
from typing import Any

import numpy as np

from benchmarks.coworker_runs import CoworkerRecord, Panel, compare_controllers, counted, plot_panels, spread
from benchmarks.names import MAIN_JOB_CONTROLLERS
from scripted_operators import CarryOperator
from telecoop_envs.core.scene import ARM_NAMES

ENV_ID = "TeleCoop/BoxLoading-v0"
CONTROLLERS = MAIN_JOB_CONTROLLERS
X_B = 0.05  # m, the FIC's translational saturation boundary (the paper's claim is against it)


def sample(task: Any, info: dict[str, Any]) -> dict[str, float]:
    tracking = task.carry_tracking_errors()
    return {"time": info["time"], "tracking_left": tracking[0], "tracking_right": tracking[1],
            "loaded_mass": info["loaded_mass"], "squeeze": float(np.mean(info["squeeze_force"]))}  # fmt: skip


def _tracking(info: dict[str, Any], load: str, arm: str, kind: str) -> float:
    """An arm's (or the worse arm's) tracking error while carrying ``load`` ("empty" or
    "loaded"), its mean or max, mm (NaN if the box was never carried so)."""
    errors = info[f"tracking_error_{load}"]
    return 1e3 * errors[arm][kind] if errors["steps"] else float("nan")


def _mean_above(values: list[float], floor: float) -> float:
    v = np.asarray(values)
    return float(v[v > floor].mean()) if np.any(v > floor) else float("nan")


def summarise(records: list[CoworkerRecord]) -> dict[str, Any]:
    infos = [r.info for r in records]
    return {
        "episodes": len(records),
        "success": sum(bool(i.get("is_success")) for i in infos),
        "dropped": sum(bool(i.get("dropped")) for i in infos),
        "success_rate": counted([bool(i.get("is_success")) for i in infos]),
        "drop_rate": counted([bool(i.get("dropped")) for i in infos]),
        **{
            f"tracking_{load}_{kind}_mm{'' if arm == 'worse' else '_' + arm}": spread([_tracking(i, load, arm, kind) for i in infos])
            for load in ("empty", "loaded") for kind in ("mean", "max") for arm in ("worse", *ARM_NAMES)
        },
        "squeeze_mean_N": spread([_mean_above(r.trace["squeeze"], 1.0) for r in records]),
        "max_slip_mm": spread([1e3 * i["max_slip"] for i in infos]),
        "return_error_mm": spread([1e3 * i["return_error"] for i in infos]),
    }  # fmt: skip


def plot(runs: dict[str, list[CoworkerRecord]], path: pathlib.Path) -> None:
    for records in runs.values():
        for r in records:  # the worse arm, step by step
            r.trace["tracking_worse"] = list(np.maximum(r.trace["tracking_left"], r.trace["tracking_right"]))
    panels = (
        Panel("tracking_worse", "tracking error, worse arm,\nacross the squeeze [mm]", lambda t: 1e3 * t, (1e3 * X_B, "FIC x_b")),
        Panel("loaded_mass", "load in the box [kg]"),
    )
    seeds = len(next(iter(runs.values())))
    plot_panels(runs, panels, f"{ENV_ID}: mean over {seeds} seeds, 95 % bands;\nthe same command for every controller", path)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    paper = "Exp. 6: 2 kg loaded at via-point 6; tracking accuracy kept while the mass changes (no figure given)"
    results = compare_controllers(
        __doc__, argv, name="box_loading", env_id=ENV_ID, controllers=CONTROLLERS, operator_type=CarryOperator,
        sample=sample, summarise=summarise, plot=plot, paper=paper,
    )  # fmt: skip
    for c, r in results.items():
        empty, loaded, peak, slip, back = (
            r[k]["mean"]
            for k in ("tracking_empty_mean_mm", "tracking_loaded_mean_mm", "tracking_loaded_max_mm", "max_slip_mm", "return_error_mm")
        )
        per_arm = ", ".join(f"{arm} {r[f'tracking_loaded_mean_mm_{arm}']['mean']:.1f}" for arm in ARM_NAMES)
        print(f"{c:12s} success {r['success']}/{r['episodes']} dropped {r['dropped']} tracking empty {empty:.1f} mm, loaded {loaded:.1f} mm"
              f" ({per_arm}; max {peak:.1f}), slip {slip:.1f} mm, return {back:.1f} mm")  # fmt: skip
    return results


if __name__ == "__main__":
    main()
