"""A result as a JSON file: the payload with the command that reproduces it, the date and
the machine it ran on (CPU, BLAS and its kernel family, library versions, commit and any
uncommitted code)."""

from __future__ import annotations

import importlib.metadata
import json
import os
import pathlib
import platform
import subprocess
import sys
import time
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


# What a result is a function of, as git pathspecs from the repository's root (from any
# folder in it): the packages that simulate, control, operate and train, the scene's
# assets and the benchmarks that drive them. The report (benchmarks/report) only reads results; docs, tests and the
# results themselves change no number.
CODE_FOLDERS = ("assets", "benchmarks", "controllers", "learned_operators", "run_tools", "scripted_operators", "telecoop", "telecoop_envs")
CODE_PATHSPEC = (*(f":(top){folder}" for folder in CODE_FOLDERS), ":(top,exclude)benchmarks/report")
REPOSITORY = pathlib.Path(__file__).resolve().parents[1]  # this checkout's root (run_tools is top-level)


def git(*args: str, repo: pathlib.Path = REPOSITORY, timeout_s: float = 5.0) -> str | None:
    """The output of ``git args`` in ``repo`` (None where git, the repository or a commit
    it names is missing)."""
    try:
        result = subprocess.run(["git", *args], capture_output=True, text=True, check=True, timeout=timeout_s, cwd=repo)
    except (OSError, subprocess.SubprocessError):
        return None
    return result.stdout


def source_state(repo: pathlib.Path = REPOSITORY) -> dict[str, Any]:
    """The commit the checkout ``repo`` is at and the tracked code files
    (:data:`CODE_PATHSPEC`) that differ from it, relative to its root: what a result
    computed now is a function of (None for either where git cannot tell)."""
    commit = git("rev-parse", "HEAD", repo=repo)
    status = git("status", "--porcelain", "--untracked-files=no", "--", *CODE_PATHSPEC, repo=repo)
    return {
        "commit": None if commit is None else commit.strip(),
        "uncommitted_code": None if status is None else sorted(line[3:] for line in status.splitlines() if line),
    }


# Read once, when the process imports this module (every benchmark does, at its start): a
# run that outlives a commit still names the code it ran, not the commit it ended at.
SOURCE_AT_START = source_state()


def machine_record() -> dict[str, Any]:
    """Where a result was computed: the CPU model, the loaded BLAS and its core type, the
    BLAS environment variables, the numeric libraries' versions, and the commit with the
    code that was uncommitted when the process started (:data:`SOURCE_AT_START`). Results
    are bit-reproducible only for the same machine, libraries and code; the BLAS core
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
        **SOURCE_AT_START,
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
