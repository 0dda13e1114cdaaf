"""MuJoCo's C step functions, callable from compiled kernels.

``mj_step1`` and ``mj_step2`` of the ``libmujoco`` that the ``mujoco`` package loaded, as
numba external functions: a kernel calls them with the addresses of an ``mjModel`` and an
``mjData`` (``MjModel._address``, ``MjData._address``), so a whole env step runs in one
compiled call (:func:`controllers.kernel_call.fuse_ticks`) and can release the GIL. The
symbols are resolved by name when a kernel is linked, so kernels that call them are cached
on disk like every other kernel.

Their work and results are those of ``mujoco.mj_step1`` and ``mujoco.mj_step2`` (the same
C functions). One difference remains: an ``mju_error`` inside them (for example the
``mjData`` arena overflowing) raises ``mujoco.FatalError`` from the Python bindings but
cannot cross a compiled frame; MuJoCo then prints the error and exits the process.
Instabilities are warnings (``mjWARN_BADQACC``...), not errors, and reach the env's
divergence check either way.
"""

from __future__ import annotations

import pathlib

import llvmlite.binding
import mujoco
from numba import types


def _library() -> pathlib.Path:
    folder = pathlib.Path(mujoco.__file__).parent
    candidates = sorted(folder.glob("libmujoco.so*")) + sorted(folder.glob("libmujoco*.dylib")) + sorted(folder.glob("mujoco*.dll"))
    if not candidates:
        raise ImportError(f"no MuJoCo shared library next to the mujoco package in {folder}")
    return candidates[0]


LIBRARY = _library()
llvmlite.binding.load_library_permanently(str(LIBRARY))

_STEP_SIGNATURE = types.void(types.intp, types.intp)  # (const mjModel*, mjData*) as addresses
mj_step1 = types.ExternalFunction("mj_step1", _STEP_SIGNATURE)
mj_step2 = types.ExternalFunction("mj_step2", _STEP_SIGNATURE)
