"""A sweep of training runs, configs x seeds, each run one task: serially, on local
processes, or as Ray tasks on a local Ray (the default) or on a cluster.

    python -m learned_operators.sweep --configs A.json [B.json ...] --seeds 0 1 2 \
        [--timesteps N] [--out runs/sweep] [--backend ray --workers 2 --ray-address auto]

Each run is :func:`learned_operators.train.train` of its config with the run's seed, a
pure function of the two: the envs, the algorithm and the evaluations are seeded by it,
and torch runs one thread. So a run on Ray gives the same checkpoint, to the bit, as the
same run alone (tested on a tiny budget); only the wall time depends on where it ran.
The tasks go through :func:`run_tools.parallel.map_cells`, one CPU each; a run's
``n_envs`` above 1 starts its own env processes inside its task.

Run folders: ``<out>/<config name>/seed-<k>/`` (the train module's run folder, with
``config.json`` to rerun it alone). ``<out>/sweep.json`` lists each run with its folder,
its wall time and its evaluations during training.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import time
from dataclasses import dataclass
from typing import Any

from learned_operators.config import TrainConfig
from run_tools.parallel import Parallelism, add_parallel_arguments, map_cells, parallelism


@dataclass(frozen=True)
class TrainingRun:
    """One run of a sweep: ``config`` (its seed included) trained into ``folder``."""

    name: str
    config: TrainConfig
    folder: pathlib.Path


def plan(configs: dict[str, TrainConfig], seeds: list[int], out: pathlib.Path, timesteps: int | None = None) -> list[TrainingRun]:
    """Every config (by name) at every seed, its budget set to ``timesteps`` where given."""
    if not configs or not seeds:
        raise ValueError("a sweep needs at least one config and one seed")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"the seeds must differ, got {seeds}")
    runs = []
    for name, config in configs.items():
        hyperparams = config.hyperparams if timesteps is None else {**config.hyperparams, "n_timesteps": int(timesteps)}
        for seed in seeds:
            seeded = dataclasses.replace(config, seed=int(seed), hyperparams=hyperparams)
            runs.append(TrainingRun(name, seeded, out / name / f"seed-{seed}"))
    return runs


def train_run(config: dict[str, Any], folder: str) -> dict[str, Any]:
    """Train ``config`` (a :class:`TrainConfig` as a dict) into ``folder``: one task of a
    sweep. Returns the folder, the wall time (s) and the evaluations during training."""
    from learned_operators.train import train

    start = time.perf_counter()
    out = train(TrainConfig(**config), pathlib.Path(folder), progress=False)
    evaluations = json.loads((out / "evaluations.json").read_text())
    return {"folder": str(out), "wall_s": time.perf_counter() - start, "evaluations": evaluations}


def run_sweep(runs: list[TrainingRun], where: Parallelism | int = 1) -> list[dict[str, Any]]:
    """Every run of ``runs`` on the chosen backend; their results in the order of ``runs``."""
    cells = [(dataclasses.asdict(run.config), str(run.folder)) for run in runs]
    results = map_cells(train_run, cells, where)
    return [{"name": run.name, "seed": run.config.seed, **result} for run, result in zip(runs, results, strict=True)]


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--configs", nargs="+", type=pathlib.Path, required=True, help="run configs (config.json files)")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--timesteps", type=int, default=None, help="override every config's n_timesteps")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("runs/sweep"))
    add_parallel_arguments(parser)
    args = parser.parse_args(argv)
    where = parallelism(args, parser)
    try:
        configs = {path.stem if path.name != "config.json" else path.parent.name: TrainConfig.load(path) for path in args.configs}
        runs = plan(configs, args.seeds, args.out, args.timesteps)
    except (ValueError, OSError) as exc:
        parser.error(str(exc))
    results = run_sweep(runs, where)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "sweep.json").write_text(json.dumps(results, indent=1))
    for result in results:
        last = result["evaluations"][-1]
        print(f"{result['name']} seed {result['seed']}: {result['wall_s']:.0f} s, last evaluation: return {last['mean_return']:.2f}, "
              f"success {last['success_rate']:.2f}  ({result['folder']})")  # fmt: skip
    return results


if __name__ == "__main__":
    main()
