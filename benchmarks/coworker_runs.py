"""One scripted episode of a co-worker task, recorded step by step, and what the
benchmarks of Exp. 5.1, 5.2 and 6 share: their main, the intervals of their summaries and
their seed-averaged plots."""

from __future__ import annotations

import pathlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

import telecoop_envs  # noqa: F401  (registers the environments)
from benchmarks.cli_args import benchmark_parser, parse_benchmark_args
from benchmarks.intervals import mean_interval, proportion_interval, trace_band
from benchmarks.names import CONTROLLER_COLOURS, CONTROLLER_LABELS
from benchmarks.tank_trace import TankTrace
from run_tools.figures import save_figure
from run_tools.parallel import add_parallel_arguments, map_cells, parallelism
from run_tools.results_file import write_json

# Seeds per controller: counts (successes, drops) decide these rows, so 20 (a 95 % Wilson
# interval of 20/20 reaches down to 84 %, of 10/10 to 72 %).
DEFAULT_SEEDS = 20
# Line styles per controller, so that lines that coincide (the VIC tank follows the FIC)
# stay visible: one dashed over the other.
LINE_STYLES = {"fic": "-", "ic": "-", "ic_critical": "-.", "osc": ":", "osc_robosuite": "--", "vic_tank": (0, (4, 3))}


@dataclass
class CoworkerRecord:
    """Per-step samples (``trace``: name -> list), the VIC's tanks and the last step's info."""

    trace: dict[str, list[float]] = field(default_factory=dict)
    tank: TankTrace = field(default_factory=TankTrace)
    info: dict[str, Any] = field(default_factory=dict)
    terminated: bool = False

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v) for k, v in self.trace.items()}


def run_coworker_episode(
    env_id: str,
    controller: str,
    seed: int,
    operator_type: type,
    sample: Callable[[Any, dict[str, Any]], dict[str, float]],
    env_kwargs: dict[str, Any] | None = None,
) -> CoworkerRecord:
    """Drive ``env_id`` with ``operator_type`` until the episode ends; ``sample(task, info)``
    gives each step's trace values."""
    env = gym.make(env_id, controller=controller, **(env_kwargs or {}))
    operator = operator_type(env)
    obs, _ = env.reset(seed=seed)
    task = env.unwrapped
    record = CoworkerRecord()
    while True:
        obs, _, terminated, truncated, info = env.step(operator.act(obs))
        for key, value in sample(task, info).items():
            record.trace.setdefault(key, []).append(value)
        record.tank.sample(info)
        if terminated or truncated:
            record.info, record.terminated = info, terminated
            break
    env.close()
    return record


def spread(values: list[float]) -> dict[str, float]:
    """Mean, standard deviation, count and 95 % interval of the finite values
    (:func:`benchmarks.intervals.mean_interval`)."""
    return mean_interval(values)


def counted(flags: list[bool]) -> dict[str, float]:
    """How many of the episodes ``flags`` holds for, with a 95 % Wilson interval."""
    return proportion_interval(int(sum(bool(f) for f in flags)), len(flags))


Transform = Callable[[np.ndarray], np.ndarray]


def seed_band(records: list[CoworkerRecord], key: str, transform: Transform | None = None) -> tuple[np.ndarray, ...]:
    """A trace averaged over seeds, step by step: (time, mean, low, high) with a 95 %
    t-interval per step, over the episodes still running at that step."""
    traces = [np.asarray(r.trace[key], dtype=float) for r in records]
    if transform is not None:
        traces = [transform(t) for t in traces]
    longest = max(records, key=lambda r: len(r.trace["time"]))
    return (np.asarray(longest.trace["time"]), *(np.asarray(x) for x in trace_band(traces)))


def plot_band(
    ax: Any, records: list[CoworkerRecord], controller: str, key: str, transform: Callable[[np.ndarray], np.ndarray] | None = None
) -> None:
    """One controller's seed-averaged trace with its 95 % band on ``ax``."""
    time, mean, low, high = seed_band(records, key, transform)
    colour = CONTROLLER_COLOURS[controller]
    ax.plot(time, mean, color=colour, ls=LINE_STYLES[controller], lw=1.4, label=CONTROLLER_LABELS[controller])
    ax.fill_between(time, low, high, color=colour, alpha=0.15, lw=0)


@dataclass(frozen=True)
class Panel:
    """One panel of a co-worker benchmark's figure: a trace of every controller's runs.

    Attributes:
        trace: the :attr:`CoworkerRecord.trace` key.
        ylabel: the axis label, with its unit.
        transform: applied to each run's trace before averaging (e.g. m -> mm).
        reference: a horizontal line, (value in the plotted unit, its legend label).
    """

    trace: str
    ylabel: str
    transform: Callable[[np.ndarray], np.ndarray] | None = None
    reference: tuple[float, str] | None = None


def plot_panels(runs: dict[str, list[CoworkerRecord]], panels: tuple[Panel, Panel], title: str, path: pathlib.Path) -> None:
    """A two-panel figure over time, one seed-averaged trace with its 95 % band per
    controller in each panel (:func:`plot_band`), written to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for ax, panel in zip(axes, panels, strict=True):
        for controller, records in runs.items():
            plot_band(ax, records, controller, panel.trace, panel.transform)
        if panel.reference is not None:
            ax.axhline(panel.reference[0], color="grey", ls="--", lw=0.8, label=panel.reference[1])
        ax.set_ylabel(panel.ylabel)
    axes[1].set_xlabel("time [s]")
    axes[0].legend(fontsize=8)
    axes[0].set_title(title)
    save_figure(fig, path)


def compare_controllers(
    doc: str,
    argv: list[str] | None,
    *,
    name: str,
    env_id: str,
    controllers: tuple[str, ...],
    operator_type: type,
    sample: Callable[[Any, dict[str, Any]], dict[str, float]],
    summarise: Callable[[list[CoworkerRecord]], dict[str, Any]],
    plot: Callable[[dict[str, list[CoworkerRecord]], pathlib.Path], None],
    paper: str,
) -> dict[str, Any]:
    """A co-worker benchmark's main: parse ``--seeds/--quick/--out/--no-plot`` and the
    parallel backend's arguments, run every controller on seeds 0..N-1 with the same
    operator, write ``results/<name>.json`` (and the PNG of the seed-averaged traces) and
    return the summaries per controller."""
    parser = benchmark_parser(doc, DEFAULT_SEEDS, "episodes per controller (seeds 0..N-1)")
    parser.add_argument("--quick", action="store_true", help="two seeds (a CI-sized run)")
    add_parallel_arguments(parser)
    args = parse_benchmark_args(parser, argv)
    seeds = 2 if args.quick else args.seeds
    cells = [(env_id, c, s, operator_type, sample) for c in controllers for s in range(seeds)]
    records = map_cells(run_coworker_episode, cells, parallelism(args, parser))
    runs = {c: records[i * seeds : (i + 1) * seeds] for i, c in enumerate(controllers)}
    results = {c: {**summarise(runs[c]), **TankTrace.pooled(r.tank for r in runs[c]).summary()} for c in controllers}
    payload = {"env": env_id, "seeds": seeds, "results": results, "paper": paper}
    path = write_json(args.out, name, payload, f"python -m benchmarks.{name} --seeds {seeds}")
    if not args.no_plot:
        plot(runs, args.out / f"{name}.png")
    print(f"wrote {path}")
    return results
