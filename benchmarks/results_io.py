"""Where benchmarks write: ``results/<name>.json`` (and PNG plots) under a chosen folder."""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import os
import pathlib
import platform
import subprocess
import sys
import time
from collections.abc import Iterable
from typing import Any

# The environment variables that change which OpenBLAS kernels run (set by hand only: tests
# and CI leave them as the machine sets them).
BLAS_ENVIRONMENT = ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")


def _cpu_model() -> str:
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _blas_libraries() -> list[dict[str, Any]]:
    """The BLAS libraries loaded in this process, with the kernel family (core type) each
    dispatched to (threadpoolctl)."""
    import numpy  # noqa: F401  (loads its BLAS, if the caller has not)

    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        return [{"note": "threadpoolctl is not installed (the bench extra has it): BLAS not recorded"}]
    keys = ("internal_api", "version", "architecture", "num_threads", "threading_layer", "prefix")
    return [{k: library.get(k) for k in keys} for library in threadpool_info() if library.get("user_api") == "blas"]


def _commit() -> str | None:
    try:
        result = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True, timeout=5,
                                cwd=pathlib.Path(__file__).resolve().parent)  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return result.stdout.strip()


def machine_record() -> dict[str, Any]:
    """Where a result was computed: the CPU model, the loaded BLAS and its core type, the
    BLAS environment variables, the numeric libraries' versions and the commit. Results
    are bit-reproducible only for the same machine, libraries and commit; the BLAS core
    type is what changed rollouts between two x86-64 machines here."""
    versions: dict[str, str | None] = {}
    for package in ("numpy", "mujoco", "numba", "pin", "gymnasium"):
        try:
            versions[package] = importlib.metadata.version(package)
        except importlib.metadata.PackageNotFoundError:
            versions[package] = None
    return {
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "processor": platform.processor(),
        "cpu_model": _cpu_model(),
        "cpu_count": os.cpu_count(),
        "blas": _blas_libraries(),
        "blas_environment": {name: os.environ.get(name) for name in BLAS_ENVIRONMENT},
        "versions": versions,
        "commit": _commit(),
    }


def write_json(folder: pathlib.Path, name: str, payload: dict[str, Any], command: str) -> pathlib.Path:
    """Write ``payload`` with the command that reproduces it and the machine it ran on
    (:func:`machine_record`)."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.json"
    record = {
        "command": command,
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
        "machine": machine_record(),
        **payload,
    }
    path.write_text(json.dumps(record, indent=2))
    return path


def benchmark_parser(doc: str, default_seeds: int, seeds_help: str) -> argparse.ArgumentParser:
    """The arguments every benchmark takes: ``--seeds``, ``--out``, ``--no-plot``."""
    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=default_seeds, help=seeds_help)
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"), help="output folder")
    parser.add_argument("--no-plot", action="store_true", help="skip the PNG (no matplotlib needed)")
    return parser


def parse_benchmark_args(parser: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace:
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error("--seeds must be >= 1")
    return args


def rl_card_image(env_id: str) -> str:
    """The file name of ``env_id``'s learning curve on the RL card (``benchmarks.rl_card``)."""
    return f"rl_card_{env_id.split('/')[-1].split('-')[0].lower()}.png"


def save_figure(fig: Any, path: pathlib.Path) -> None:
    """Lay out, write and close a matplotlib figure."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def print_failures_and_path(failures: list[str], path: pathlib.Path) -> None:
    for failure in failures:
        print("diverged:", failure)
    print(f"wrote {path}")


# How every benchmark names and colours a controller.
CONTROLLER_LABELS = {
    "fic": "FIC",
    "ic": "IC",
    "ic_critical": "IC critical",
    "osc": "OSC matched",
    "osc_robosuite": "OSC robosuite",
    "vic_tank": "VIC tank",
}
# The controllers every part of the main job compares, in its tables' column order.
MAIN_JOB_CONTROLLERS = tuple(CONTROLLER_LABELS)


PASSIVITY_LABELS = {"tdpa": "TDPA", "tdpa_er": "TDPA-ER"}


def controller_label(name: str) -> str:
    """A controller's label, and a passivity variant's ("ic+tdpa" -> "IC + TDPA",
    "ic+tdpa_er" -> "IC + TDPA-ER"); other names as they are."""
    base, separator, passivity = name.partition("+")
    label = CONTROLLER_LABELS.get(base, base)
    return f"{label} + {PASSIVITY_LABELS.get(passivity, passivity)}" if separator else label


CONTROLLER_COLOURS = {
    "fic": "tab:blue",
    "ic": "tab:orange",
    "ic_critical": "tab:purple",
    "osc": "tab:green",
    "osc_robosuite": "tab:olive",
    "vic_tank": "tab:red",
}


class TankTrace:
    """The energy tanks of a run, sampled once per env step: the lowest energy over the
    arms (J) and the smallest share of the scheduled variable force the tanks paid in the
    step's last tick (1: all of it). Empty under a controller without a tank."""

    def __init__(self) -> None:
        self.energy: list[float] = []
        self.scale: list[float] = []

    def sample(self, info: dict[str, Any]) -> None:
        arms = [v for v in info.values() if isinstance(v, dict) and "tank_energy" in v]
        if arms:
            self.energy.append(min(a["tank_energy"] for a in arms))
            self.scale.append(min(a["tank_scale"] for a in arms))

    @classmethod
    def pooled(cls, traces: Iterable[TankTrace]) -> TankTrace:
        """The samples of several runs as one trace."""
        pooled = cls()
        for trace in traces:
            pooled.energy += trace.energy
            pooled.scale += trace.scale
        return pooled

    def summary(self) -> dict[str, float]:
        """``tank_lowest_J``: the lowest sampled energy; ``tank_cut_share``: the share of
        steps in which a tank could not pay the whole variable force. NaN without a tank."""
        if not self.energy:
            return {"tank_lowest_J": float("nan"), "tank_cut_share": float("nan")}
        return {"tank_lowest_J": float(min(self.energy)), "tank_cut_share": float(sum(s < 1.0 for s in self.scale) / len(self.scale))}
