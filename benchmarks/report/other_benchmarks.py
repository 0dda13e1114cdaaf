"""The report's sections of every other benchmark (sweeps, haptic delay, TDPA, stability,
evaluations, the RL card, speed, reproducibility) and the energy-tank tables."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from benchmarks.intervals import mean_interval, proportion_interval
from benchmarks.names import controller_label, rl_card_image
from benchmarks.report.cells import Section, Table, any_cell, count_cell, fmt, interval_cell, markdown_table, metric_table


def _simple(
    title: str, images: Sequence[str] = ()
) -> Callable[[Callable[[dict[str, Any]], Sequence[Table]]], Callable[[dict[str, Any]], Section]]:
    """A section of ``title`` whose tables the decorated function builds from the record."""

    def wrap(tables: Callable[[dict[str, Any]], Sequence[Table]]) -> Callable[[dict[str, Any]], Section]:
        def section(record: dict[str, Any]) -> Section:
            return Section(title, record["_name"], record, tables(record), images=images)

        return section

    return wrap


# The columns of the fair-baseline and dead-band sweeps (the same cells, the same metrics).
_SWEEP_COLUMNS = [
    ("tracking_error_mean_mm", "tracking error (mm)", 1), ("settled_reach_error_mean_mm", "settled (mm)", 2),
    ("commanded_force_max_N", "peak force (N)", 1), ("tracking_episodes_diverged", "diverged", 0),
    ("exp1_peak_thrust_N", "Exp. 1 peak thrust (N)", 1), ("exp1_depth_reached_mm", "depth (mm)", 1),
    ("exp1_approach_impact_N", "approach impact (N)", 1), ("exp2_wood_holes_finished", "wood holes", 0),
    ("exp2_wood_mean_hole_error_mm", "error (mm)", 2), ("exp2_wood_mean_thrust_N", "thrust (N)", 1),
    ("exp3_pla_holes_finished", "PLA holes", 0), ("exp3_pla_mean_thrust_N", "thrust (N)", 1),
    ("exp4_carton_holes_finished", "carton holes", 0), ("exp4_carton_mean_thrust_N", "thrust (N)", 1),
]  # fmt: skip


@_simple("Fair baselines: damping and joint friction")
def fair_baselines_tables(record: dict[str, Any]) -> Sequence[Table]:
    return [metric_table(record["results"], _SWEEP_COLUMNS, "controller, joints")]


def _deadband_tables(record: dict[str, Any]) -> Sequence[Table]:
    return [metric_table(record["results"], _SWEEP_COLUMNS, "FIC phase dead-bands")]


@_simple("Hold cap against time to depth (DrillWood, 10 mm)")
def hold_time_tables(record: dict[str, Any]) -> Sequence[Table]:
    rows = {f"{controller_label(c)}, hold cap {cap}": r for c, caps in record["results"].items() for cap, r in caps.items()}
    columns = [("holes_finished", "holes", 0), ("descent_start_mean_s", "descent starts (s)", 1),
               ("time_to_depth_mean_s", "time to depth, mean (s)", 1), ("time_to_depth_max_s", "max (s)", 1),
               ("mean_thrust_N", "mean thrust (N)", 1)]  # fmt: skip
    return [metric_table(rows, columns)]


@_simple("What sets the drilling thrust (mean thrust in contact, N)")
def thrust_factors_tables(record: dict[str, Any]) -> Sequence[Table]:
    results = record["results"]
    pairs = [(m, c) for m in results for c in results[m]]
    variants = list(results[pairs[0][0]][pairs[0][1]])
    rows = [[v, *(fmt(results[m][c][v]["mean_thrust_N"]) for m, c in pairs)] for v in variants]
    paper = record.get("paper_mean_thrust_N", {})
    rows.append(["paper", *(f"{paper[m]:g}" if c == "fic" and m in paper else "" for m, c in pairs)])
    return [Table(["variant", *(f"{m} {controller_label(c)}" for m, c in pairs)], rows)]


@_simple("Which Exp. 1 set-ups fit the paper (closest six, scored against its four numbers)")
def exp1_consistency_tables(record: dict[str, Any]) -> Sequence[Table]:
    cases = sorted(record["cases"], key=lambda case: case["score"])[:6]
    rows = [[fmt(1e3 * c["x_b_m"], 0), fmt(1e3 * c["command_depth_m"], 0), fmt(c["thrust_threshold_N"]),
             f"{fmt(c['fic']['peak_thrust_N'])} / {fmt(c['ic']['peak_thrust_N'])}", fmt(c["deeper_mm"]),
             fmt(c["fic"]["final_axial_error_mm"]), fmt(c["score"], 2)] for c in cases]  # fmt: skip
    paper = record["paper"]
    rows.append(
        [
            "paper",
            "",
            "",
            f"{paper['fic_thrust_N']:g} / {paper['ic_thrust_N']:g}",
            f"{paper['deeper_mm']:g}",
            f"{paper['fic_final_error_mm']:g}",
            "0",
        ]
    )
    header = [
        "x_b (mm)",
        "command past the face (mm)",
        "wood threshold (N)",
        "peak thrust FIC / IC (N)",
        "FIC deeper by (mm)",
        "FIC final axial error (mm)",
        "distance",
    ]
    return [Table(header, rows)]


def _haptic_delay_tables(record: dict[str, Any]) -> Sequence[Table]:
    rows = {f"{controller_label(c)}, {cell}": r for c, cells in record["results"].items() for cell, r in cells.items()}
    first = next(iter(rows.values()))
    intervals = "finished_rate" in first  # results written before the intervals have counts and means only
    columns = [("runs", "runs", 0), ("diverged_rate" if intervals else "diverged", "diverged", 0),
               ("finished_rate" if intervals else "finished", "holes finished", 0),
               ("time_to_finish_s_interval" if intervals else "time_to_finish_s", "time to finish (s)", 1),
               ("hole_error_mm_interval" if intervals else "hole_error_mm", "hole error (mm)", 2),
               ("hole_depth_mm", "depth (mm)", 1), ("channel_master_lowest_margin_J", "channel W, master (J)", 3),
               ("channel_replica_lowest_margin_J", "channel W, replica (J)", 3),
               ("channel_replica_dissipated_J", "TDPA dissipated, replica (J)", 2)]  # fmt: skip
    return [metric_table(rows, columns, "controller, delay @ bandwidth")]


def _tdpa_energy_tables(record: dict[str, Any]) -> Sequence[Table]:
    """Per controller variant and delay: finished, and each side's energies at the end."""
    columns = record["columns"]
    rows = {
        f"{controller_label(c)}, {delay}": {"finished": float(run["finished"]), **dict(zip(columns, run["trace"][-1], strict=True))}
        for c, cells in record["results"].items()
        for delay, run in cells.items()
    }
    metrics = [("finished", "hole finished", 0), ("time_s", "end (s)", 1)]
    metrics += [(k, k.replace("_J", " (J)").replace("_", " "), 3) for k in columns if k != "time_s"]
    return [metric_table(rows, metrics, f"controller, delay (at {record['bandwidth_hz']:g} Hz, seed 0)")]


def _stability_boundary_tables(record: dict[str, Any]) -> Sequence[Table]:
    boundary = record["boundary"]
    factors = list(record["factors"])
    rows = [[controller_label(c), *(any_cell(boundary[c].get(f), 2) for f in factors)] for c in boundary]
    tables = [Table(["controller", *(f"{f}: first diverged" for f in factors)], rows)]
    # where the hole stopped being drilled (diverged, or a loop that never settled): for the
    # crossover human only, whose holes take 20-60 s; the waiting one's take longer than a run
    if record.get("operator") == "crossover" and "first_unfinished" in record:
        unfinished = record["first_unfinished"]
        rows = [[controller_label(c), *(any_cell(unfinished[c].get(f), 2) for f in factors)] for c in unfinished]
        tables.append(Table(["controller", *(f"{f}: first not finished" for f in factors)], rows))
    runs = [[controller_label(c), r["factor"], any_cell(r["value"], 2), any_cell(r.get("diverged_rate", r["diverged"]), 0),
             any_cell(r.get("finished_rate", r.get("finished")), 0), fmt(r["peak_joint_speed_rad_s"], 2),
             any_cell(r.get("late_tip_speed_mm_s", float("nan")), 1)]
            for c, steps in record["results"].items() for r in steps]  # fmt: skip
    seeds = f"{record['seeds']} seeds" if "seeds" in record else "seed 0"
    header = ["controller", "factor", "value", f"diverged ({seeds})", "finished", "highest peak joint speed (rad/s)",
              "late tip speed (mm/s)"]  # fmt: skip
    tables.append(Table(header, runs))
    return tables


def reproducibility_table(record: dict[str, Any]) -> Table:
    """Each headline measure's conclusion in the reference run and under the forced
    OpenBLAS core type (:mod:`benchmarks.reproducibility`)."""
    other = record["coretype"]

    def names(cs: Sequence[str]) -> str:
        return ", ".join(controller_label(c) for c in cs) or "-"

    rows = [[measure, names(ref["leading"]), names(ref["behind"]), "same" if measure not in record["differ"] else
             f"differs: leading {names(record[other][measure]['leading'])}, behind {names(record[other][measure]['behind'])}"]
            for measure, ref in record["reference"].items() if ref["best"] is not None]  # fmt: skip
    return Table(["headline measure", "leading (tied within 95 %)", "behind (intervals separate)", f"OPENBLAS_CORETYPE={other}"], rows)


def _reproducibility_tables(record: dict[str, Any]) -> Sequence[Table]:
    return [reproducibility_table(record)]


@_simple("Speed: env tick against raw mj_step")
def speed_tables(record: dict[str, Any]) -> Sequence[Table]:
    rows = {f"{case}, {controller_label(c)}": r for case, by_c in record["results"].items() for c, r in by_c.items()}
    columns = [("env_tick_us", "env tick (us)", 1), ("raw_mj_step_us", "raw mj_step (us)", 1), ("env_over_raw", "env / raw", 2),
               ("compiled_loop", "compiled ticks", 0), ("compiled_ticks_over_raw", "ticks alone / raw", 2),
               ("step_python_us_per_tick", "step's Python (us per tick)", 1), ("python_loop_over_raw", "Python loop / raw", 2),
               ("controller_per_arm_tick_us", "controller per arm (us)", 2),
               ("kernel_per_arm_tick_us", "kernel alone (us)", 2)]  # fmt: skip
    return [metric_table(rows, columns, "case, controller")]


@_simple("Throughput (env steps per second)")
def throughput_tables(record: dict[str, Any]) -> Sequence[Table]:
    if "vector_env_steps_per_s" in record:  # older files: SubprocVecEnv only
        record = {**record, "subproc_vector_env_steps_per_s": record["vector_env_steps_per_s"],
                  "subproc_training_steps_per_s": record["training_steps_per_s"]}  # fmt: skip
    labels = [("subproc", "SubprocVecEnv"), ("threaded", "threaded vector env"), ("ray", "Ray actors")]
    kinds = [(kind, label) for kind, label in labels if f"{kind}_vector_env_steps_per_s" in record]  # those the file measured
    envs = list(record["subproc_vector_env_steps_per_s"])
    rows = [["one env, this process", fmt(record["single_env_steps_per_s"], 0), *[""] * (len(envs) - 1)]]
    for kind, label in kinds:
        rates, training = record[f"{kind}_vector_env_steps_per_s"], record[f"{kind}_training_steps_per_s"]
        rows += [[f"{label}, random actions", *(fmt(rates[n], 0) for n in envs)],
                 [f"{label}, PPO training", *(fmt(training[n], 0) if n in training else "-" for n in envs)]]  # fmt: skip
    sweep = record["sweep"]
    sweep_rows = [
        [
            str(sweep["episodes"]),
            fmt(sweep["serial_s"]),
            fmt(sweep["ray_2_workers_s"]),
            fmt(sweep["ray_start_s"]),
            any_cell(sweep["identical"], 0),
        ]
    ]
    return [
        Table(["", *(f"{n} env(s)" for n in envs)], rows),
        Table(["sweep episodes", "serial (s)", "Ray, 2 workers (s)", "Ray start (s)", "identical"], sweep_rows),
    ]


def _paired(d: dict[str, Any] | None) -> str:
    return "-" if d is None else f"{d['mean']:+.2f} (s.e. {fmt(d['standard_error'], 2)})"


def _evaluation_tables(record: dict[str, Any]) -> Sequence[Table]:
    columns = [("return", "return", 1), ("paired", "minus scripted, same seeds", 0)]
    columns += [("success_rate", "success rate", 2), ("diverged", "diverged", 0)]
    metrics = sorted({m for cell in record["cells"].values() for m in cell.get("metrics", {})})
    paired_metrics = sorted({m for cell in record["cells"].values() for m in cell.get("metrics_minus_scripted", {})})
    rows = {
        name: {
            **cell, **cell.get("metrics", {}), "paired": _paired(cell.get("return_minus_scripted")),
            **{f"{m} paired": _paired(cell.get("metrics_minus_scripted", {}).get(m)) for m in paired_metrics},
        }
        for name, cell in record["cells"].items()
    }  # fmt: skip
    columns += [(m, m, 2) for m in metrics] + [(f"{m} paired", f"{m} minus scripted", 0) for m in paired_metrics]
    seeds = record.get("seeds")
    unseen = (
        " (unseen: no operator's design, training or checkpoint choice looked at them)" if seeds and seeds.get("set") == "unseen" else ""
    )
    said = (
        f"seeds {seeds['report']}{unseen}; checkpoints chosen on {seeds['checkpoint_selection']}"
        if seeds
        else "seeds 1000..., the checkpoints' selection seeds too"  # files before 0.14.0
    )
    return [metric_table(rows, columns, f"operator / controller / delay (s); {said}")]


def _reach_probes_tables(record: dict[str, Any]) -> Sequence[Table]:
    held = record["held_offset"]
    cost = record["offset_cost"]
    blends = list(next(iter(record["anticipation"].values()))["return_by_blend"])
    return [
        Table(
            [f"steps +{held['offset']:g} held", "TCP peak displacement (mm)"],
            [[k, fmt(v)] for k, v in held["tcp_peak_displacement_mm"].items()],
        ),
        Table(
            ["constant offset eps", "return change (mean of directions)"],
            [[k, fmt(v["mean"], 3)] for k, v in cost["by_eps"].items()] + [["fitted exponent", fmt(cost["exponent"], 2)]],
        ),
        Table(
            ["delay (s)", "lead time (s)", *(f"blend {b}" for b in blends), "gain per blend at 0"],
            [[d, fmt(c["lead_time_s"]), *(fmt(r, 2) for r in c["return_by_blend"].values()), fmt(c["gain_per_blend_at_0"])]
             for d, c in record["anticipation"].items()],
        ),
    ]  # fmt: skip


def _named(
    title: str, tables: Callable[[dict[str, Any]], Sequence[Table]], image: str | None = None
) -> Callable[[dict[str, Any]], Section]:
    return lambda record: Section(title, record["_name"], record, tables(record), images=(image,) if image else ())


_RL_CARD_COLUMNS = ["operator", "return [95 % interval]", "success [95 %]", "training wall time (s, mean over seeds)"]


def _rl_card_rows(entry: dict[str, Any]) -> list[list[str]]:
    """One env's card rows: per operator, the return and success with their 95 % intervals
    on the report seeds, and the training wall time."""
    rows = []
    for name, row in entry["operators"].items():
        wall = row.get("wall_s")
        wall_cell = fmt(sum(wall) / len(wall), 0) if wall else "-"
        rows.append([name, interval_cell(row["return"], None, 1), count_cell(row["success"], None), wall_cell])
    return rows


def rl_card_table(record: dict[str, Any]) -> Table:
    """The RL baseline card: every env's rows (:func:`_rl_card_rows`) in one table."""
    rows = [[env_id.split("/")[-1], *row] for env_id, entry in record["envs"].items() for row in _rl_card_rows(entry)]
    return Table(["env", *_RL_CARD_COLUMNS], rows)


def rl_card_by_env(record: dict[str, Any], results_link: str) -> str:
    """The card as one section per env (for the envs' docs): its budget, its table and its
    learning curve, linked through ``results_link`` (the results folder, relative to the
    document)."""
    budget = (
        f"{record['timesteps']} env steps from scratch at training seeds {', '.join(map(str, record['training_seeds']))}; "
        f"report seeds {record['report_seeds']}; FIC, no delay"
    )
    parts = []
    for env_id, entry in sorted(record["envs"].items()):
        table = markdown_table(Table(_RL_CARD_COLUMNS, _rl_card_rows(entry)))
        parts += [f"### {env_id}", "", f"{budget}.", "", table, "", f"![learning curve]({results_link}/{rl_card_image(env_id)})", ""]
    return "\n".join(parts).rstrip("\n")


RL_CARD_RUNS_COLUMNS = [
    "env", "controller", "operator", "env steps", "return, report seeds [95 %]", "success [95 %]",
    "best selection return (at env steps)", "training episodes diverged", "peak flange / commanded force in training (N)",
    "wall time (h)", "env steps/s (one core)",
]  # fmt: skip


def _env_steps(record: dict[str, Any]) -> int:
    """A card run's budget in env steps (SB3's ``n_timesteps`` counts decisions)."""
    return int(record.get("env_steps", record["config"]["hyperparams"]["n_timesteps"]))


def _run_row(record: dict[str, Any]) -> list[str]:
    """One record of ``benchmarks.rl_card_run``: a training run's or a baseline's row."""
    report = record["report"]
    returns = mean_interval([episode["return"] for episode in report])
    success = proportion_interval(sum(episode["success"] for episode in report), len(report))
    if "config" not in record:  # a baseline: no training
        return [record["env_id"].split("/")[-1], record["controller"], record["operator"], "-",
                interval_cell(returns, None, 1), count_cell(success, None), "-", "-", "-", "-", "-"]  # fmt: skip
    config, training = record["config"], record["training"]
    interval = record.get("decision_interval", 1)  # the curve counts decisions
    best = max(record["curve"], key=lambda point: (point["success_rate"], point["mean_return"]))
    peaks = [stage for stage in training["by_stage"] if stage["episodes"]]
    flange = max(stage["peak_flange_force_n"]["max"] for stage in peaks) if peaks else float("nan")
    commanded = max(stage["peak_commanded_force_n"]["max"] for stage in peaks) if peaks else float("nan")
    variant = record.get("variant", "card")
    name = f"{config['algo']} seed {config['seed']}" + ("" if variant == "card" else f" ({variant})")
    return [
        config["env_id"].split("/")[-1], config["env_kwargs"]["controller"], name, f"{_env_steps(record):,}",
        interval_cell(returns, None, 1), count_cell(success, None), f"{fmt(best['mean_return'], 1)} ({interval * best['timesteps']:,})",
        f"{training['diverged']} of {training['episodes']}", f"{fmt(flange, 1)} / {fmt(commanded, 1)}", fmt(record["wall_s"] / 3600.0, 2),
        fmt(_env_steps(record) / record["wall_s"], 0),
    ]  # fmt: skip


def rl_card_runs_table(records: Sequence[dict[str, Any]]) -> Table:
    """The RL card's runs at a real budget and their baselines (``benchmarks.rl_card_run``),
    by env, controller and operator: a row each."""
    rows = sorted((_run_row(record) for record in records), key=lambda row: (row[0], row[1], row[2] not in ("random", "scripted"), row[2]))
    return Table(RL_CARD_RUNS_COLUMNS, rows)


RL_ABLATION_COLUMNS = [
    "env", "algo", "variant", "env steps", "seeds", "return, report seeds [95 % over seeds]", "success, pooled [95 %]",
    "best selection return, mean over seeds", "env steps/s",
]  # fmt: skip


def rl_ablation_table(records: Sequence[dict[str, Any]]) -> Table:
    """An ablation of the card's runs (``benchmarks.rl_card_run --variant``): per env,
    algorithm, variant and budget, the report return over the training seeds (each seed
    the mean of its report episodes), the success pooled over every report episode, the
    best selection return along the curve and the training speed."""
    groups: dict[tuple[str, str, str, int], list[dict[str, Any]]] = {}
    for record in records:
        config = record["config"]
        key = (config["env_id"].split("/")[-1], config["algo"], record.get("variant", "card"), _env_steps(record))
        groups.setdefault(key, []).append(record)
    rows = []
    for (env, algo, variant, steps), runs in sorted(groups.items(), key=lambda item: (*item[0][:2], item[0][2] != "card", item[0])):
        per_seed = [sum(e["return"] for e in r["report"]) / len(r["report"]) for r in runs]
        episodes = [e for r in runs for e in r["report"]]
        success = proportion_interval(sum(e["success"] for e in episodes), len(episodes))
        best = [max(point["mean_return"] for point in r["curve"]) for r in runs]
        rows.append([
            env, algo, variant, f"{steps:,}", ", ".join(str(r["config"]["seed"]) for r in runs),
            interval_cell(mean_interval(per_seed), None, 1), count_cell(success, None),
            fmt(sum(best) / len(best), 1), fmt(sum(r["env_steps_per_s"] for r in runs) / len(runs), 0),
        ])  # fmt: skip
    return Table(RL_ABLATION_COLUMNS, rows)


def rl_card_section(record: dict[str, Any]) -> Section:
    """The RL baseline card's table and a learning curve per env."""
    title = (
        f"RL baseline card: {record['timesteps']} env steps from scratch, training seeds "
        f"{', '.join(map(str, record['training_seeds']))}, report seeds {record['report_seeds']} (FIC, no delay)"
    )
    images = tuple(rl_card_image(env_id) for env_id in record["envs"])
    return Section(title, record["_name"], record, [rl_card_table(record)], images=images)


def reach_miss_table(record: dict[str, Any]) -> Table:
    """Why operators miss ViaPointReach's targets (``benchmarks.reach_miss``): per operator and
    controller its return and success, where its set-points and its TCPs are from the targets (mm, mean over
    the steps and at the last step before each switch), and its actions at the bounds."""
    header = [
        "operator", "controller", "return", "success", "set-point to target (mm): mean / before switch",
        "TCP to target (mm): mean / before switch", "position / rotation actions at the bounds",
    ]  # fmt: skip
    rows = [
        [
            r["operator"],
            r["controller"],
            f"{r['mean_return']:.1f}",
            f"{r['successes']}/{r['episodes']}",
            f"{r['setpoint_error_mm']:.0f} / {r['setpoint_error_before_switch_mm']:.0f}",
            f"{r['tcp_error_mm']:.0f} / {r['tcp_error_before_switch_mm']:.0f}",
            f"{100 * r['position_actions_at_bound']:.0f} % / {100 * r['rotation_actions_at_bound']:.0f} %",
        ]
        for r in record["operators"]
    ]
    return Table(header, rows)


# Every other benchmark's tables, after the main job's.
MORE_SECTIONS: dict[str, Callable[[dict[str, Any]], Section]] = {
    "fair_baselines": fair_baselines_tables,
    "deadband_sweep": _named("FIC phase dead-bands, frictionless joints", _deadband_tables),
    "deadband_sweep_friction": _named("FIC phase dead-bands, joint friction", _deadband_tables),
    "hold_time": hold_time_tables,
    "thrust_factors": thrust_factors_tables,
    "exp1_consistency": exp1_consistency_tables,
    "haptic_delay": _named("Haptic teleoperation of drilling over delay and bandwidth", _haptic_delay_tables, "haptic_delay.png"),
    "haptic_delay_frictionless": _named("Haptic teleoperation, frictionless joints", _haptic_delay_tables, "haptic_delay_frictionless.png"),
    "haptic_delay_tdpa": _named("Haptic teleoperation with time-domain passivity control", _haptic_delay_tables, "haptic_delay_tdpa.png"),
    "tdpa_energy": _named("TDPA energies over one drilling episode", _tdpa_energy_tables, "tdpa_energy.png"),
    "stability_boundary": _named(
        "Stability boundary of the haptic loop (the first value that diverged, per factor)", _stability_boundary_tables
    ),
    "stability_boundary_tdpa_er": _named("Stability boundary with TDPA, plain and with energy reflection", _stability_boundary_tables),
    "evaluation_viapointreach": _named(
        "Learned against scripted operators: ViaPointReach", _evaluation_tables, "evaluation_viapointreach.png"
    ),
    "evaluation_drillwood": _named("Learned against scripted operators: DrillWood", _evaluation_tables, "evaluation_drillwood.png"),
    "evaluation_boxloading": _named("Learned against scripted operators: BoxLoading", _evaluation_tables, "evaluation_boxloading.png"),
    "evaluation_guideddrill": _named(
        "Learned against scripted operators: GuidedDrill (the slow-descent operator and its residual)",
        _evaluation_tables,
        "evaluation_guideddrill.png",
    ),
    "evaluation_drillwood_haptic": _named(
        "Learned against scripted operators: DrillWood at the haptic master (the waiting human, the regressing crossover and its residual)",
        _evaluation_tables,
        "evaluation_drillwood_haptic.png",
    ),
    "evaluation_humanhelddrill": _named(
        "Learned against scripted operators: HumanHeldDrill (the placing operator; no learned policy ships)",
        _evaluation_tables,
        "evaluation_humanhelddrill.png",
    ),
    "reach_miss": _named("Why operators miss ViaPointReach's targets: their set-points, or the arm", lambda r: [reach_miss_table(r)]),
    "reach_learning_probes": _named("What a learner faces on ViaPointReach (probes of the scripted operator)", _reach_probes_tables),
    "rl_card": rl_card_section,
    "speed": speed_tables,
    "throughput": throughput_tables,
    "reproducibility": _named("Reproducibility: the main job's conclusions under another BLAS kernel", _reproducibility_tables),
    "stability_boundary_crossover": _named(
        "Stability boundary with the crossover-model human (continuous correction)", _stability_boundary_tables
    ),
    "haptic_delay_tdpa_crossover": _named(
        "Haptic teleoperation over delay, crossover-model human, with and without TDPA",
        _haptic_delay_tables,
        "haptic_delay_tdpa_crossover.png",
    ),
}
# The learned-operator evaluations rerun on the unseen seeds (learned_operators.evaluate --seed-set unseen).
MORE_SECTIONS.update(
    {
        f"evaluation_{name}_unseen": _named(
            f"Learned against scripted operators: {task}, on the unseen seeds", _evaluation_tables, f"evaluation_{name}_unseen.png"
        )
        for name, task in (
            ("viapointreach", "ViaPointReach"),
            ("drillwood", "DrillWood"),
            ("boxloading", "BoxLoading"),
            ("guideddrill", "GuidedDrill"),
            ("drillwood_haptic", "DrillWood at the haptic master"),
            ("humanhelddrill", "HumanHeldDrill"),
        )
    }
)


def tank_tables(record: dict[str, Any]) -> list[Table]:
    """The VIC's energy tanks in a benchmark's runs: every summary with a tank (a finite
    ``tank_lowest_J``), named by where it sits in the results."""
    rows: list[list[str]] = []

    def walk(node: Any, path: list[str]) -> None:
        if not isinstance(node, dict):
            return
        if "tank_lowest_J" in node:
            if node["tank_lowest_J"] == node["tank_lowest_J"]:  # not NaN: the run had tanks
                rows.append([", ".join(path), fmt(node["tank_lowest_J"], 3), fmt(100.0 * node["tank_cut_share"], 1)])
            return
        for key, value in node.items():
            walk(value, [*path, controller_label(str(key))])

    walk(record.get("headline", record.get("results")), [])
    header = ["run", "lowest tank energy (J)", "steps in which the tank could not pay the whole variable force (%)"]
    return [Table(header, rows)] if rows else []
