"""Do the main job's conclusions hold under another BLAS kernel? The main job again with
OpenBLAS forced to another core type, its conclusions set beside the reference run's.

numpy hands small matrix products to BLAS, and OpenBLAS picks its kernels for the CPU it
runs on, so the same code, seeds and libraries give rollouts that differ in the last bits
between two x86-64 machines (after a few hundred ticks of contact, by ~1e-3 in joint
positions). Forcing ``OPENBLAS_CORETYPE`` on one machine reproduces that difference by
hand. This benchmark runs the main job (``benchmarks.fic_vs_ic``, the same arguments as
the reference run) in a subprocess with ``OPENBLAS_CORETYPE=<core type>`` into
``<out>/reproducibility/<core type>/``, then compares, headline measure by headline
measure (:func:`benchmarks.report.headline_measures`), the conclusions of the two runs:
which controllers lead (the best and those whose 95 % interval overlaps the best's), and
which are behind. A conclusion that holds on any machine is the same in both.

Run it by hand, never in the tests or CI: they leave ``OPENBLAS_CORETYPE`` and
``OPENBLAS_L2_SIZE`` as the machine sets them (some processors need them set to compute
correctly).

    python -m benchmarks.reproducibility [--coretype Prescott] [--reference results]
        [--backend process --workers 2] [--out results]

Writes ``results/reproducibility.json``: both runs' machine records (the core type each
ran with), the measures whose conclusion differs, and every measure's conclusions.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
from typing import Any

from benchmarks.fic_vs_ic import RESULT_FILES
from benchmarks.report import headline_measures, load_results
from run_tools.parallel import add_parallel_arguments, parallelism
from run_tools.results_file import write_json


def conclusions(results_dir: pathlib.Path) -> dict[str, dict[str, Any]]:
    """Each headline measure's conclusion (:meth:`benchmarks.report.Measure.conclusion`),
    keyed ``experiment: measure``."""
    out, experiment = {}, ""
    for measure in headline_measures(load_results(results_dir)):
        experiment = measure.experiment or experiment
        out[f"{experiment}: {measure.name}"] = measure.conclusion()
    return out


def compare(reference: dict[str, dict[str, Any]], other: dict[str, dict[str, Any]]) -> list[str]:
    """The measures whose conclusion differs: the controllers tied for the lead, or those
    behind them (which of the tied has the best value is not a conclusion)."""
    keys = ("leading", "behind")
    return [m for m in reference if m in other and any(reference[m][k] != other[m][k] for k in keys)]


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--coretype", default="Prescott", help="the OpenBLAS core type to force (Prescott, Sandybridge, Haswell, ...)")
    parser.add_argument("--reference", type=pathlib.Path, default=pathlib.Path("results"), help="the reference run's result folder")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"), help="output folder")
    add_parallel_arguments(parser)
    args = parser.parse_args(argv)
    where = parallelism(args, parser)
    missing = [name for name in RESULT_FILES if not (args.reference / f"{name}.json").is_file()]
    if missing:
        parser.error(f"the reference folder {args.reference} lacks {missing}: run python -m benchmarks.fic_vs_ic first")
    folder = args.out / "reproducibility" / args.coretype
    command = [sys.executable, "-m", "benchmarks.fic_vs_ic", "--out", str(folder), "--no-plot",
               "--backend", where.backend, "--workers", str(where.workers)]  # fmt: skip
    environment = {**os.environ, "OPENBLAS_CORETYPE": args.coretype}
    subprocess.run(command, check=True, env=environment)
    reference, other = conclusions(args.reference), conclusions(folder)
    differ = compare(reference, other)
    machines = {
        "reference": json.loads((args.reference / "fic_vs_ic_tracking.json").read_text())["machine"],
        args.coretype: json.loads((folder / "fic_vs_ic_tracking.json").read_text())["machine"],
    }
    payload = {"coretype": args.coretype, "machines": machines, "differ": differ, "reference": reference, args.coretype: other}
    path = write_json(args.out, "reproducibility", payload, f"python -m benchmarks.reproducibility --coretype {args.coretype}")
    print(f"{len(differ)} of {len(reference)} conclusions differ under OPENBLAS_CORETYPE={args.coretype}: {differ}")
    print(f"wrote {path}")
    return payload


if __name__ == "__main__":
    main()
