"""Compiled kernels and a cache of them that cannot go stale.

Every kernel of the suite is compiled with numba and cached on disk, so a new process
loads it instead of compiling it again. Numba keys a cached kernel on its own source
file only: a kernel that calls a kernel of another module keeps the old compiled callee
after that module is edited. So the cache lives in a folder named by a digest of every
kernel source of the suite (each file under ``controllers/`` and ``telecoop_envs/`` that
uses numba): editing any of them starts a fresh folder, and nothing compiled from an
older source is ever loaded.

The folder is ``$TELECOOP_KERNEL_CACHE`` (default ``~/.cache/telecoop/kernels``) /
``<digest>``. Clearing it is always safe: ``rm -rf ~/.cache/telecoop/kernels``.

Use :func:`kernel` for ``numba.njit`` functions and :func:`ufunc` for numpy ufuncs;
importing this module configures the cache before any of them is compiled.
"""

from __future__ import annotations

import hashlib
import os
import pathlib
from collections.abc import Callable, Sequence
from typing import Any, TypeVar, cast

import numba

KERNEL_PACKAGES = ("controllers", "telecoop_envs")
CACHE_ENVIRONMENT_VARIABLE = "TELECOOP_KERNEL_CACHE"
DEFAULT_CACHE_ROOT = pathlib.Path.home() / ".cache" / "telecoop" / "kernels"
_REPOSITORY_ROOT = pathlib.Path(__file__).resolve().parent.parent

F = TypeVar("F", bound=Callable[..., Any])


def kernel_sources_digest(root: pathlib.Path = _REPOSITORY_ROOT, packages: Sequence[str] = KERNEL_PACKAGES) -> str:
    """A digest of every Python source under ``root/<package>`` that uses numba (names
    and contents, in a fixed order)."""
    digest = hashlib.sha256()
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            text = path.read_bytes()
            if b"numba" in text or b"controllers.compiled" in text:
                digest.update(path.relative_to(root).as_posix().encode())
                digest.update(b"\0")
                digest.update(text)
    return digest.hexdigest()[:16]


def cache_directory() -> pathlib.Path:
    """The kernel cache folder for the sources as they are now."""
    root = pathlib.Path(os.environ.get(CACHE_ENVIRONMENT_VARIABLE, DEFAULT_CACHE_ROOT))
    return root / kernel_sources_digest()


numba.config.CACHE_DIR = str(cache_directory())  # type: ignore[attr-defined]  # numba.config is set up at run time


def kernel(function: F) -> F:
    """``numba.njit`` with the suite's cache."""
    return cast(F, numba.njit(cache=True)(function))


def ufunc(signatures: list[str]) -> Callable[[Callable[..., Any]], Any]:
    """``numba.vectorize`` with the suite's cache."""
    return cast(Callable[[Callable[..., Any]], Any], numba.vectorize(signatures, cache=True))
