"""The contract of a force model that runs inside the 1 kHz loop."""

from __future__ import annotations

from typing import Protocol

import numpy as np


class TickModel(Protocol):
    """A force model that runs every physics tick (a material, a co-worker's hand).

    A task builds its tick models after the base env is constructed and registers them
    with :meth:`telecoop_envs.core.env.TeleCoopEnv.add_tick_model`; the env then calls, in
    registration order:

    - ``begin_step(n_ticks, np_random)`` once per env step, before its ticks: every random
      draw of the step comes from ``np_random`` (the env's generator);
    - ``apply()`` once per tick, after MuJoCo's position and velocity stages
      (``mj_step1``) and the controllers: it adds its wrenches (world frame, N and N m, at
      each body's centre of mass) to ``data.xfrc_applied``, which the env clears every
      tick before the first model applies. Joint-space models (the joint friction) set
      their dofs' entries of ``data.qfrc_applied`` instead.
    """

    def begin_step(self, n_ticks: int, np_random: np.random.Generator) -> None: ...

    def apply(self) -> None: ...
