"""The headline table: one row per experiment, each measure with its 95 % interval and a
star where it separates from the FIC's."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from benchmarks.intervals import intervals_separate
from benchmarks.names import CONTROLLER_LABELS
from benchmarks.report.cells import Results, Table, count_cell, interval_cell


@dataclass(frozen=True)
class Measure:
    """One headline measure: per controller, a 95 % interval (a mean's, or a count's with
    ``count`` set), which way is better (``higher``: True, False, or None where neither
    is), and the paper's number."""

    experiment: str
    name: str
    by_controller: dict[str, dict[str, float]]
    higher_is_better: bool | None
    paper: str
    count: bool = False

    def cell(self, controller: str) -> str:
        if controller not in self.by_controller:
            return ""
        stat, fic = self.by_controller[controller], self.by_controller.get("fic")
        return count_cell(stat, fic) if self.count else interval_cell(stat, fic)

    def value(self, controller: str) -> float:
        stat = self.by_controller[controller]
        return float(stat["rate"] if self.count else stat["mean"])

    def conclusion(self) -> dict[str, Any]:
        """What the data show for this measure: the controller with the best value
        (``best``), the controllers whose 95 % interval does not separate from the best's
        (``leading``, the best among them: statistically tied), and those behind it. Only
        ``leading`` and ``behind`` are conclusions; which of the tied leads is not. Empty
        where no direction is better."""
        finite = [c for c in self.by_controller if math.isfinite(self.value(c))]
        if self.higher_is_better is None or not finite:
            return {"best": None, "leading": [], "behind": []}
        sign = 1.0 if self.higher_is_better else -1.0
        best = max(finite, key=lambda c: sign * self.value(c))
        top = self.by_controller[best]
        behind = sorted(c for c in finite if intervals_separate(top, self.by_controller[c]))
        return {"best": best, "leading": sorted(c for c in finite if c not in behind), "behind": behind}


def _exp1_interval(metric: str, record: dict[str, Any]) -> dict[str, float] | None:
    return record.get("intervals", {}).get(metric)


def headline_measures(results: Results) -> list[Measure]:
    """The main job's headline, one measure per row (result files that are missing leave
    their rows out)."""
    measures: list[Measure] = []

    def add(experiment: str, name: str, by_controller: dict[str, Any], key: Callable[[Any], Any], higher: bool | None, paper: str,
            count: bool = False) -> None:  # fmt: skip
        stats = {c: key(r) for c, r in by_controller.items()}
        measures.append(Measure(experiment, name, {c: v for c, v in stats.items() if v}, higher, paper, count))

    if "fic_vs_ic_tracking" in results:
        r = results["fic_vs_ic_tracking"]["results"]
        add("free-space tracking", "mean tracking error (mm)", r, lambda x: x.get("tracking_error_mm"), False, "no number")
    if "drilling_exp1" in results:
        h, p = results["drilling_exp1"]["headline"], results["drilling_exp1"]["paper"]
        exp1: list[tuple[str, str, bool | None, str]] = [
            ("peak thrust (N)", "peak_thrust_N", None, f"{p['fic_thrust_N']:g} / {p['ic_thrust_N']:g}"),
            ("depth reached (mm)", "depth_reached_mm", True, f"FIC ~{p['fic_deeper_by_mm']:g} deeper"),
            ("final axial error (mm)", "final_axial_error_mm", False, f"FIC ~{p['fic_final_axial_error_mm']:g}"),
        ]
        for name, metric, higher, paper in exp1:
            add("Exp. 1 (wood, clamped)", name, h, functools.partial(_exp1_interval, metric), higher, paper)
    if "drilling_pattern" in results:
        record = results["drilling_pattern"]
        for material, r in record["results"].items():
            paper = f"{record['paper']['mean_thrust_N'][material]:g} N"
            add(f"Exp. 2-4 ({material})", "holes", r, lambda x: x.get("holes_finished_rate"), True, "all drilled", count=True)
            add(f"Exp. 2-4 ({material})", "mean thrust (N)", r, lambda x: x.get("thrust_N"), None, paper)
    if "human_held_drill" in results:
        r = results["human_held_drill"]["results"]
        add("Exp. 5.1 (held brick)", "holes drilled", r, lambda x: x.get("success_rate"), True, "all drilled", count=True)
        add("Exp. 5.1 (held brick)", "drops", r, lambda x: x.get("drop_rate"), False, "stable at the loss of contact", count=True)
    if "guided_drill" in results:
        record = results["guided_drill"]
        torque = "1.5 N m" if "1.5 N m" in record["results"]["fic"] else next(iter(record["results"]["fic"]))
        at_torque = {c: by_torque[torque] for c, by_torque in record["results"].items()}
        funnel = f"within +-{record['funnel_deg']:g} deg"
        add("Exp. 5.2 (guided drill)", f"{funnel} of the pushed, at {torque}", at_torque, lambda x: x.get("within_funnel_rate"), True,
            funnel, count=True)  # fmt: skip
        add("Exp. 5.2 (guided drill)", f"holes within 2 mm, at {torque}", at_torque, lambda x: x.get("success_rate"), True, "no number",
            count=True)  # fmt: skip
    if "box_loading" in results:
        r = results["box_loading"]["results"]
        add("Exp. 6 (2 kg box)", "loaded tracking, worse arm (mm)", r, lambda x: x.get("tracking_loaded_mean_mm"), False, "<= x_b (50)")
        add("Exp. 6 (2 kg box)", "loaded, returned and released", r, lambda x: x.get("success_rate"), True, "no number", count=True)
        add("Exp. 6 (2 kg box)", "drops", r, lambda x: x.get("drop_rate"), False, "none", count=True)
    return measures


def headline(results: Results) -> Table:
    """One row per headline measure; a column per controller (blank where an experiment
    did not run it). Each value carries its 95 % interval over seeds, and ``*`` marks a
    controller whose interval separates from the FIC's: only those differences are shown
    by the data."""
    rows = []
    previous = ""
    for m in headline_measures(results):
        rows.append(["" if m.experiment == previous else m.experiment, m.name, *(m.cell(c) for c in CONTROLLER_LABELS), m.paper])
        previous = m.experiment
    return Table(["experiment", "measure", *CONTROLLER_LABELS.values(), "paper"], rows)
