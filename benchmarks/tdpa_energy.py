"""The haptic channel's TDPA energies over time: what the passivity controllers dissipate
and what energy reflection sends back, per side, through one drilling episode.

The same task as :mod:`benchmarks.haptic_delay` (the scripted human drilling one hole in
wood through the master, 100 Hz hand commands, at most ``--time`` s), for each controller
variant (``ic+tdpa``, ``ic+tdpa_er``...) and one-way delay, at one bandwidth and seed 0.
Every step records, per side (master, replica), the energy its passivity controller has
dissipated, the energy it has reflected (``+tdpa_er`` only) and its margin ``W``, each
summed over the translation and rotation ports (J). The replica's "dissipated" counts the
energy it refused, tick by tick (:mod:`telecoop_envs.teleop.time_domain_passivity`).

    python -m benchmarks.tdpa_energy [--controllers ic+tdpa ic+tdpa_er osc+tdpa osc+tdpa_er]
        [--delays 0.25 1] [--bandwidth 100] [--time 120] [--backend process --workers 2] [--out results]

Writes ``results/tdpa_energy.json`` (the traces, every ``TRACE_EVERY``-th step) and
``results/tdpa_energy.png``. The default 8 episodes take about 1 min with 2 workers here.
"""

from __future__ import annotations

import itertools
import pathlib
from typing import Any

from benchmarks import haptic_delay
from benchmarks.cli_args import benchmark_parser
from benchmarks.names import controller_label
from run_tools.figures import save_figure
from run_tools.parallel import add_parallel_arguments, map_cells, parallelism
from run_tools.results_file import write_json

CONTROLLERS = ("ic+tdpa", "ic+tdpa_er", "osc+tdpa", "osc+tdpa_er")
DELAYS = (0.25, 1.0)  # s, one way
BANDWIDTH = 100.0  # Hz
TRACE_EVERY = 10  # steps (0.1 s at 100 Hz steps) between stored samples
# Columns of a trace row: time, then per side its dissipated, reflected and margin energies.
TRACE_COLUMNS = ("time_s", *(f"{side}_{kind}_J" for side in haptic_delay.CHANNEL_SIDES for kind in ("dissipated", "reflected", "margin")))


def run_trace(controller: str, delay: float, bandwidth: float, seconds: float) -> dict[str, Any]:
    """One episode's outcome and its channel trace (rows of ``TRACE_COLUMNS``)."""
    name, passivity = haptic_delay.controller_variant(controller)
    kwargs = {"delay": delay, "bandwidth": bandwidth, "passivity": passivity, "targets": (haptic_delay.TARGET,)}
    trace: list[list[float]] = []
    outcome = haptic_delay.run_haptic_episode(haptic_delay.ENV_ID, name, 0, seconds, kwargs, channel_trace=trace)
    return {"finished": outcome["finished"], "diverged": outcome["diverged"], "trace": trace[::TRACE_EVERY] + trace[-1:]}


def plot(results: dict[str, dict[str, Any]], delays: tuple[float, ...], path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = (("replica_dissipated_J", "replica: refused [J]"), ("master_dissipated_J", "master: dissipated [J]"),
              ("replica_reflected_J", "replica: reflected [J]"), ("master_reflected_J", "master: reflected [J]"))  # fmt: skip
    fig, axes = plt.subplots(len(delays), len(panels), figsize=(4 * len(panels), 3.2 * len(delays)), squeeze=False, sharex=True)
    for row, delay in enumerate(delays):
        for col, (column, title) in enumerate(panels):
            ax = axes[row, col]
            index = TRACE_COLUMNS.index(column)
            for controller, cells in results.items():
                trace = cells[f"{delay:g}s"]["trace"]
                ax.plot([r[0] for r in trace], [r[index] for r in trace], label=controller_label(controller))
            ax.set_title(f"{delay:g} s one way: {title}", fontsize=9)
            ax.set_xlabel("time [s]")
    axes[0, 0].legend(fontsize=8)
    save_figure(fig, path)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = benchmark_parser(__doc__, 1, "unused (seed 0)")
    parser.add_argument("--controllers", nargs="+", default=list(CONTROLLERS), help="controller variants, e.g. ic+tdpa")
    parser.add_argument("--delays", nargs="+", type=float, default=list(DELAYS), help="one-way delays, s")
    parser.add_argument("--bandwidth", type=float, default=BANDWIDTH, help="channel rate, Hz")
    parser.add_argument("--time", type=float, default=120.0, help="longest episode, s of simulated time")
    add_parallel_arguments(parser)
    args = haptic_delay.parse_haptic_args(parser, argv)
    delays = tuple(args.delays)
    grid = list(itertools.product(args.controllers, delays))
    runs = map_cells(run_trace, [(c, d, args.bandwidth, args.time) for c, d in grid], parallelism(args, parser))
    results: dict[str, dict[str, Any]] = {c: {} for c in args.controllers}
    for (c, d), run in zip(grid, runs, strict=True):
        results[c][f"{d:g}s"] = run
    command = (
        f"python -m benchmarks.tdpa_energy --controllers {' '.join(args.controllers)} --delays {' '.join(f'{d:g}' for d in delays)}"
        f" --bandwidth {args.bandwidth:g} --time {args.time:g}"
    )
    payload = {"env": haptic_delay.ENV_ID, "bandwidth_hz": args.bandwidth, "columns": TRACE_COLUMNS, "results": results}
    path = write_json(args.out, "tdpa_energy", payload, command)
    if not args.no_plot:
        plot(results, delays, args.out / "tdpa_energy.png")
    for c, cells in results.items():
        for key, run in cells.items():
            last = dict(zip(TRACE_COLUMNS, run["trace"][-1], strict=True))
            print(f"{c:12s} {key:6s} finished={run['finished']!s:5s} "
                  + ", ".join(f"{k} {v:.3g}" for k, v in last.items() if k != "time_s"))  # fmt: skip
    print(f"wrote {path}")
    return payload


if __name__ == "__main__":
    main()
