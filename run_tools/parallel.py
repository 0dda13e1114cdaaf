"""Run a benchmark's independent cells serially, on local worker processes, or as Ray tasks.

Each cell is a pure function of its arguments (the env's seed fixes every random draw),
so the results do not depend on the backend, the number of workers or the order in which
they finish; :func:`map_cells` returns them in the order of ``cells``.

- ``serial``: in this process;
- ``process``: ``workers`` local processes (the standard library's process pool);
- ``ray``: Ray tasks (https://docs.ray.io), on a local Ray of ``workers`` CPUs started for
  the call, or on the cluster at ``ray_address`` (e.g. ``ray://head:10001`` or ``auto``),
  each cell a task of one CPU. Ray is an optional dependency (the ``ray`` extra).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any, TypeVar

R = TypeVar("R")
BACKENDS = ("serial", "process", "ray")


@dataclass(frozen=True)
class Parallelism:
    """Where a benchmark's cells run (see the module docstring)."""

    backend: str = "serial"
    workers: int = 1
    ray_address: str | None = None

    def __post_init__(self) -> None:
        if self.backend not in BACKENDS:
            raise ValueError(f"unknown backend {self.backend!r}; choose one of {BACKENDS}")
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")
        if self.ray_address is not None and self.backend != "ray":
            raise ValueError("a Ray address needs backend='ray'")


def add_parallel_arguments(parser: argparse.ArgumentParser) -> None:
    """``--backend``, ``--workers`` and ``--ray-address`` (read back by :func:`parallelism`)."""
    parser.add_argument("--backend", choices=BACKENDS, default="serial", help="where the cells run (the results do not depend on it)")
    parser.add_argument("--workers", type=int, default=1, help="local worker processes or Ray CPUs")
    parser.add_argument("--ray-address", default=None, help="a Ray cluster to run on (default: a local Ray)")


def parallelism(args: argparse.Namespace, parser: argparse.ArgumentParser) -> Parallelism:
    try:
        return Parallelism(args.backend, args.workers, args.ray_address)
    except ValueError as exc:
        parser.error(str(exc))
        raise  # unreachable: parser.error exits


def map_cells(run: Callable[..., R], cells: Sequence[tuple[Any, ...]], where: Parallelism | int = 1) -> list[R]:
    """``[run(*cell) for cell in cells]`` on the chosen backend (an int: that many local
    processes, 1 serially). ``run`` must be a module-level function (it is pickled)."""
    if isinstance(where, int):
        where = Parallelism("serial" if where == 1 else "process", where)
    if where.backend == "ray":
        return _on_ray(run, cells, where)
    if where.backend == "serial" or where.workers == 1 or len(cells) <= 1:
        return [run(*cell) for cell in cells]
    with ProcessPoolExecutor(max_workers=where.workers) as pool:
        return list(pool.map(run, *zip(*cells, strict=True)))


def _on_ray(run: Callable[..., R], cells: Sequence[tuple[Any, ...]], where: Parallelism) -> list[R]:
    try:
        import ray
    except ImportError as exc:
        raise ImportError('the Ray backend needs Ray: pip install -e ".[ray]"') from exc
    started = not ray.is_initialized()
    if started:
        if where.ray_address is None:
            ray.init(num_cpus=where.workers, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=where.ray_address, log_to_driver=False)
    try:
        task = ray.remote(num_cpus=1)(run)
        return list(ray.get([task.remote(*cell) for cell in cells]))
    finally:
        if started:
            ray.shutdown()
