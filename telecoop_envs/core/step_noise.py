"""A tick model's per-step table of random draws, read one row per tick by its kernel."""

from __future__ import annotations

import numpy as np

from controllers.compiled import kernel


class StepNoise:
    """A step's standard-normal draws, ``width`` per tick, and the tick that reads them.

    :meth:`draw` fills the table from the env's generator at the start of each step; the
    model's kernel takes row ``tick`` (:func:`next_noise_row`), the last one again if a
    step runs longer than drawn.
    """

    def __init__(self, width: int) -> None:
        self.width = int(width)
        self.table = np.zeros((1, self.width))
        self.tick = np.zeros(1, dtype=np.int64)

    def draw(self, n_ticks: int, np_random: np.random.Generator) -> None:
        draws = np_random.standard_normal((n_ticks, self.width))
        if draws.shape == self.table.shape:  # in place: the same array every step
            self.table[:] = draws
        else:
            self.table = draws
        self.tick[0] = 0


@kernel
def next_noise_row(table: np.ndarray, tick: np.ndarray) -> np.ndarray:
    """This tick's row of a :class:`StepNoise` table; advances its tick."""
    row = table[min(tick[0], table.shape[0] - 1)]
    tick[0] += 1
    return row
