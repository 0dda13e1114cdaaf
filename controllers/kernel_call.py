"""Kernel calls, and one compiled call for several of them.

A :class:`KernelCall` is a compiled kernel with the arguments to call it with: packed
arrays and MuJoCo data arrays that it reads or writes in place. The 1 kHz loop is a few
such calls per tick (the tool Jacobians, both arms' controllers, the tick models, the F/T
sensors, the passivity observer). Calling a kernel from Python costs about 70 ns per
array argument to unbox, which over the loop's calls is as much as the physics of the
models. :func:`fuse` joins calls into one compiled function that runs them in order and
takes each distinct array once: the arrays they share (``qvel``, ``cvel``, ``site_xpos``,
``xfrc_applied``...) are unboxed once per tick instead of once per kernel.

The generated function is written, as Python source, into the kernel cache folder of
:mod:`controllers.compiled` and compiled with numba's cache, so a new process loads it
instead of compiling it again; the folder is named by a digest of every kernel source,
so a generated function never outlives the kernels it calls.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import os
import pathlib
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers.compiled import cache_directory, kernel


@dataclass(frozen=True)
class KernelCall:
    """A tick model's kernel and its arguments for the ticks of one step.

    Attributes:
        kernel: a compiled kernel (:func:`controllers.compiled.kernel`) that does one tick;
            it must be importable by its module and name.
        arguments: what it is called with; arrays are passed by reference (the kernel
            updates them in place), so state that changes between ticks lives in them.
    """

    kernel: Callable[..., None]
    arguments: tuple[Any, ...]

    def __call__(self) -> None:
        """One tick of this model alone (tests and benchmarks)."""
        self.kernel(*self.arguments)


@kernel
def clear(array: np.ndarray) -> None:
    """Zero ``array`` (for example ``data.xfrc_applied`` before the tick models add to it)."""
    array[:] = 0.0


class FusedCall:
    """Several kernel calls as one compiled call: ``fused()`` (or ``fused.run()``, the
    same without a Python frame around it, for the loop) runs each once, in order."""

    def __init__(self, function: Callable[..., None], arguments: tuple[Any, ...]) -> None:
        self.arguments = arguments
        self.run = functools.partial(function, *arguments)

    def __call__(self) -> None:
        self.run()


_compiled: dict[str, Callable[..., None]] = {}


def fuse(calls: Sequence[KernelCall]) -> FusedCall:
    """One compiled call that runs ``calls`` in order."""
    arguments, slots = _arguments_and_slots([calls])
    source = _source(_layout(calls, slots[0]), len(arguments))
    return FusedCall(_compiled_function(source, "fused"), arguments)


def repeated(call: KernelCall) -> Callable[[int], None]:
    """``run(n)`` runs ``call`` ``n`` times in one compiled loop: what the call costs inside
    the fused loop, without the argument unboxing of a call from Python (benchmarks)."""
    arguments, slots = _arguments_and_slots([[call]])
    source = _source(_layout([call], slots[0]), len(arguments), repeat=True)
    return functools.partial(_compiled_function(source, "repeated"), *arguments)


class FusedTicks:
    """The 1 kHz loop of one env step as one compiled call that releases the GIL:
    ``fused_ticks.run(model, data, n_ticks, step1_done, time, dt, clock)`` runs ``n_ticks``
    times ``mj_step1`` -> ``clock[0] = time`` -> the before-physics calls -> ``mj_step2`` ->
    the after-physics calls -> ``time += dt``. ``model`` and ``data`` are the addresses of
    the ``mjModel`` and ``mjData`` (``MjModel._address``), ``time`` (s) the data's time at
    the start, ``dt`` (s) the model's timestep; with ``step1_done`` the first tick's
    ``mj_step1`` has been run already (by a caller that had work after it).

    ``time += dt`` is how MuJoCo advances ``mjData.time`` in ``mj_step2``, so ``clock``
    holds, bit for bit, the time the Python loop reads from ``data.time`` after
    ``mj_step1``."""

    def __init__(self, function: Callable[..., None], arguments: tuple[Any, ...]) -> None:
        self.arguments = arguments
        self._function = function

    def run(self, model: int, data: int, n_ticks: int, step1_done: bool, time: float, dt: float, clock: np.ndarray) -> None:
        self._function(model, data, n_ticks, step1_done, time, dt, clock, *self.arguments)


def fuse_ticks(before: Sequence[KernelCall], after: Sequence[KernelCall]) -> FusedTicks:
    """The 1 kHz loop around ``before`` and ``after`` as one compiled call (:class:`FusedTicks`)."""
    arguments, (before_slots, after_slots) = _arguments_and_slots([before, after])
    source = _source(_layout(before, before_slots), len(arguments), after=_layout(after, after_slots), ticks=True)
    return FusedTicks(_compiled_function(source, "fused_ticks"), arguments)


def _arguments_and_slots(groups: Sequence[Sequence[KernelCall]]) -> tuple[tuple[Any, ...], list[list[tuple[int, ...]]]]:
    """Every distinct argument of the calls once (arrays by identity; each scalar its own
    slot, its value may differ between steps), and each call's slots, per group."""
    distinct: list[Any] = []
    array_slots: dict[int, int] = {}
    slots: list[list[tuple[int, ...]]] = []
    for calls in groups:
        group = []
        for call in calls:
            indices = []
            for argument in call.arguments:
                if isinstance(argument, np.ndarray):
                    if id(argument) not in array_slots:
                        array_slots[id(argument)] = len(distinct)
                        distinct.append(argument)
                    indices.append(array_slots[id(argument)])
                else:
                    indices.append(len(distinct))
                    distinct.append(argument)
            group.append(tuple(indices))
        slots.append(group)
    return tuple(distinct), slots


Layout = list[tuple[str, str, tuple[int, ...]]]  # per call: its kernel's module, name and argument slots


def _layout(calls: Sequence[KernelCall], slots: Sequence[tuple[int, ...]]) -> Layout:
    layout = []
    for call, indices in zip(calls, slots, strict=True):
        python_function = getattr(call.kernel, "py_func", None)
        if python_function is None:
            raise TypeError(f"fuse() needs compiled kernels (controllers.compiled.kernel), got {call.kernel!r}")
        layout.append((python_function.__module__, python_function.__name__, indices))
    return layout


def _source(before: Layout, n_arguments: int, *, after: Layout | None = None, ticks: bool = False, repeat: bool = False) -> str:
    """The generated module: ``fused(a0, ...)`` runs ``before`` once; with ``ticks``,
    ``fused_ticks(model, data, n_ticks, step1_done, time, dt, clock, a0, ...)`` runs the loop of
    :class:`FusedTicks`; with ``repeat``, ``repeated(a0, ..., n)`` runs ``before`` ``n`` times."""
    parameters = ", ".join(f"a{i}" for i in range(n_arguments))
    calls = [*before, *(after or [])]
    lines = ["# generated by controllers.kernel_call: several kernel calls as one", "import numba"]
    if ticks:
        lines.append("from controllers.mujoco_c import mj_step1, mj_step2")
    lines += [f"from {module} import {name} as k{i}" for i, (module, name, _) in enumerate(calls)]

    def call_lines(first: int, layout: Layout, indent: str) -> list[str]:
        return [f"{indent}k{first + i}({', '.join(f'a{j}' for j in indices)})" for i, (_, _, indices) in enumerate(layout)]

    if repeat:
        lines += ["", "", "@numba.njit(cache=True)", f"def repeated({parameters}, n):", "    for _ in range(n):"]
        lines += call_lines(0, before, "        ")
    elif not ticks:
        lines += ["", "", "@numba.njit(cache=True)", f"def fused({parameters}):"]
        lines += call_lines(0, before, "    ")
    else:
        signature = f"def fused_ticks(model, data, n_ticks, step1_done, time, dt, clock, {parameters}):"
        lines += ["", "", "@numba.njit(cache=True, nogil=True)", signature]
        lines += ["    for tick in range(n_ticks):", "        if tick > 0 or not step1_done:", "            mj_step1(model, data)"]
        lines += ["        clock[0] = time"]
        lines += call_lines(0, before, "        ")
        lines += ["        mj_step2(model, data)"]
        lines += call_lines(len(before), after or [], "        ")
        lines += ["        time += dt"]
    return "\n".join(lines) + "\n"


def _compiled_function(source: str, name: str) -> Callable[..., None]:
    key = hashlib.sha256(source.encode()).hexdigest()[:16]
    if key not in _compiled:
        _compiled[key] = getattr(_load(source, key), name)
    return _compiled[key]


def _load(source: str, key: str) -> Any:
    folder = cache_directory() / "fused"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"fused_{key}.py"
    if not path.exists() or path.read_text() != source:  # same source, same file: numba's cache stays valid
        _write_atomically(path, source)
    name = f"telecoop_fused_{key}"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def _write_atomically(path: pathlib.Path, text: str) -> None:
    temporary = path.with_suffix(f".{os.getpid()}.tmp")  # processes that race each write their own
    temporary.write_text(text)
    temporary.replace(path)


class TickWork:
    """One tick's compiled work around the physics, in both forms: ``before()`` and
    ``after()`` (each one fused call, for a loop that returns to Python every tick) and
    :meth:`ticks` (the whole loop as one call, fused on first use)."""

    def __init__(self, before: Sequence[KernelCall], after: Sequence[KernelCall]) -> None:
        self._before_calls, self._after_calls = tuple(before), tuple(after)
        self.before = fuse(before).run
        self.after = fuse(after).run
        self._ticks: FusedTicks | None = None

    @property
    def calls(self) -> tuple[KernelCall, ...]:
        """A tick's calls in order: those before the physics, then those after it."""
        return (*self._before_calls, *self._after_calls)

    def ticks(self) -> FusedTicks:
        if self._ticks is None:
            self._ticks = fuse_ticks(self._before_calls, self._after_calls)
        return self._ticks
