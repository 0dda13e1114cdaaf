"""The main job's sections of the report (tracking, Exp. 1-6), each with the paper's number
beside ours."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from benchmarks.names import CONTROLLER_LABELS
from benchmarks.report.cells import Section, Table, controllers_in, count_or_ratio, fmt, mean_cell


def tracking_section(record: dict[str, Any]) -> Section:
    r = record["results"]
    rows = [
        [CONTROLLER_LABELS[c], fmt(r[c]["tracking_error_mean_mm"]), fmt(r[c]["tracking_error_max_mm"]),
         fmt(r[c]["settled_reach_error_mean_mm"], 2), fmt(r[c]["commanded_force_max_N"]), str(r[c]["episodes_diverged"])]
        for c in controllers_in(r)
    ]  # fmt: skip
    table = Table(
        ["controller", "tracking error mean (mm)", "max (mm)", "settled reach error (mm)", "peak commanded force (N)", "diverged"], rows
    )
    return Section(
        "Free-space via-point tracking",
        "fic_vs_ic_tracking",
        record,
        [table],
        f"Both arms track random synchronous via-points ({record['seeds']} seeds). The paper has no number for this.",
        ["fic_vs_ic_tracking.png"],
    )


def exp1_section(record: dict[str, Any]) -> Section:
    h, paper = record["headline"], record["paper"]

    controllers = controllers_in(h)

    def row(label: str, key: str, paper_cell: str = "") -> list[str]:
        return [label, *(fmt(h[c][key]) for c in controllers), paper_cell]

    rows = [
        row("peak thrust while drilling (N)", "peak_thrust_N", f"{paper['fic_thrust_N']:g} / {paper['ic_thrust_N']:g}"),
        row("mean thrust in contact (N)", "mean_thrust_N"),
        row("hole depth reached (mm)", "depth_reached_mm", f"FIC ~{paper['fic_deeper_by_mm']:g} mm deeper"),
        row("final error along the drilling axis (mm)", "final_axial_error_mm", f"FIC ~{paper['fic_final_axial_error_mm']:g}"),
        row("impact on the face during the approach (N)", "approach_peak_thrust_N"),
    ]
    sweep = record["command_depth_sweep"]
    depths = sorted({int(k.split("@")[1].removesuffix("mm")) for k in sweep})
    sweep_rows = [
        [f"{d} mm", *(f"{fmt(sweep[f'{c}@{d}mm']['peak_thrust_N'])} / {fmt(sweep[f'{c}@{d}mm']['depth_reached_mm'])}" for c in controllers)]
        for d in depths
    ]
    names = [CONTROLLER_LABELS[c] for c in controllers]
    return Section(
        "Exp. 1: drilling clamped wood, same command",
        "drilling_exp1",
        record,
        [
            Table(["6 cm command", *names, "paper (FIC / IC)"], rows),
            Table(["command past the face (peak thrust N / depth mm)", *names], sweep_rows),
        ],
        f"{record['seeds']} seeds per run; the same command and gains for every controller.",
        ["drilling_exp1.png"],
    )


def pattern_section(record: dict[str, Any]) -> Section:
    paper = record["paper"]
    rows = []
    for material, by_controller in record["results"].items():
        for c in controllers_in(by_controller):
            r = by_controller[c]
            paper_cell = (
                f"{paper['accuracy_mm'][0]:g}-{paper['accuracy_mm'][1]:g} mm, "
                f"{paper['precision_mm'][0]:g}-{paper['precision_mm'][1]:g} mm, {paper['mean_thrust_N'][material]:g} N"
                if c == "fic"
                else ""
            )
            rows.append([
                material, CONTROLLER_LABELS[c], count_or_ratio(r, "holes_finished_rate", "holes_finished"),
                f"{r['accuracy_x_mm']:+.2f} / {r['accuracy_y_mm']:+.2f}", f"{r['precision_x_mm']:.2f} / {r['precision_y_mm']:.2f}",
                fmt(r["mean_thrust_N"]), paper_cell,
            ])  # fmt: skip
    header = [
        "material",
        "controller",
        "holes",
        "accuracy x / y (mm)",
        "precision x / y (mm)",
        "mean thrust (N)",
        "paper: accuracy, precision, thrust",
    ]
    teleoperated = ", teleoperated (the scripted human at the haptic master)" if record["operator"] == "haptic" else ""
    return Section(
        "Exp. 2-4: hole patterns in wood, PLA and carton" + teleoperated,
        record.get("_name", "drilling_pattern"),
        record,
        [Table(header, rows)],
        f"Operator: {record['operator']}; {record['seeds']} seed(s) per pattern point.",
        [f"{record.get('_name', 'drilling_pattern')}.png"],
    )


def human_held_drill_section(record: dict[str, Any]) -> Section:
    r = record["results"]
    rows = [
        [CONTROLLER_LABELS[c], count_or_ratio(r[c], "success_rate", "success"), count_or_ratio(r[c], "drop_rate", "dropped"),
         mean_cell(r[c]["hole_depth_mm"]), mean_cell(r[c]["hole_position_error_mm"], 3), mean_cell(r[c]["push_displacement_mm"]),
         mean_cell(r[c]["slip_rise_mm"]), mean_cell(r[c]["return_error_mm"])]
        for c in controllers_in(r)
    ]  # fmt: skip
    header = [
        "controller",
        "success",
        "dropped",
        "hole depth (mm)",
        "hole off the mark (mm)",
        "displacement under the push (mm)",
        "rise at the slip (mm)",
        "return error (mm)",
    ]
    return Section(
        "Exp. 5.1: the arms hold a brick while a person drills it",
        "human_held_drill",
        record,
        [Table(header, rows)],
        f"Paper: {record['paper']}.",
        ["human_held_drill.png"],
    )


def guided_drill_section(record: dict[str, Any]) -> Section:
    rows = []
    for c in controllers_in(record["results"]):
        for torque, r in record["results"][c].items():
            within = count_or_ratio(r, "within_funnel_rate", "within_funnel", "pushed")
            rows.append(
                [
                    CONTROLLER_LABELS[c],
                    torque,
                    within,
                    mean_cell(r["max_inclination_deg"], 2),
                    count_or_ratio(r, "success_rate", "success"),
                    mean_cell(r["hole_error_mm"], 2),
                ]
            )
    header = [
        "controller",
        "wrist torque",
        f"within +-{record['funnel_deg']:g} deg",
        "largest inclination (deg)",
        "holes within 2 mm",
        "hole error (mm)",
    ]
    return Section(
        "Exp. 5.2: guided drilling inside the FIC's tilt funnel",
        "guided_drill",
        record,
        [Table(header, rows)],
        f"Paper: {record['paper']}.",
        ["guided_drill.png"],
    )


def box_loading_section(record: dict[str, Any]) -> Section:
    r = record["results"]
    rows = [
        [CONTROLLER_LABELS[c], count_or_ratio(r[c], "success_rate", "success"), count_or_ratio(r[c], "drop_rate", "dropped"),
         mean_cell(r[c]["tracking_loaded_mean_mm"]),
         mean_cell(r[c]["tracking_loaded_max_mm"]), mean_cell(r[c]["tracking_empty_mean_mm"])]
        for c in controllers_in(r)
    ]  # fmt: skip
    header = ["controller", "success", "dropped", "tracking loaded, worse arm, mean (mm)", "max (mm)", "tracking empty, mean (mm)"]
    return Section(
        "Exp. 6: a box loaded with 2 kg while held",
        "box_loading",
        record,
        [Table(header, rows)],
        f"Paper: {record['paper']} (x_b = 50 mm).",
        ["box_loading.png"],
    )


SECTIONS: dict[str, Callable[[dict[str, Any]], Section]] = {
    "fic_vs_ic_tracking": tracking_section,
    "drilling_exp1": exp1_section,
    "drilling_pattern": pattern_section,
    "drilling_pattern_haptic": pattern_section,
    "human_held_drill": human_held_drill_section,
    "guided_drill": guided_drill_section,
    "box_loading": box_loading_section,
}
