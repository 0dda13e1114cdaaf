"""Compiled kernels that the kernel-call tests fuse (fuse imports them by module and name)."""

from __future__ import annotations

import numpy as np

from controllers.compiled import kernel
from telecoop_envs.core.step_noise import next_noise_row


@kernel
def add_scaled(out: np.ndarray, values: np.ndarray, scale: float) -> None:
    out += scale * values


@kernel
def record_noise(table: np.ndarray, tick: np.ndarray, seen: np.ndarray) -> None:
    row = tick[0]
    seen[row] = next_noise_row(table, tick)
