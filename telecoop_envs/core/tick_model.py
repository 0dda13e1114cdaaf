"""The contract of a force model that runs inside the 1 kHz loop."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from controllers.kernel_call import KernelCall


class TickModel(Protocol):
    """A force model that runs every physics tick (a material, a co-worker's hand).

    A task builds its tick models after the base env is constructed and registers them
    with :meth:`telecoop_envs.env.TeleCoopEnv.add_tick_model`. At the start of every
    env step the env calls, in registration order:

    - ``begin_step(n_ticks, np_random)``: every random draw of the step comes from
      ``np_random`` (the env's generator), into the model's packed arrays;
    - ``tick_call()``: the model's compiled kernel and its arguments for this step's ticks
      (:class:`~controllers.kernel_call.KernelCall`), or None when the model has
      nothing to do for the whole step (an idle co-worker). Its arguments are the
      model's own objects (its arrays, MuJoCo's, scalars held as attributes): the env keeps
      the compiled loop of each set of arguments, by identity, for the steps that pass the
      same ones.

    The env joins the step's calls, after the tool Jacobians and both arms' controllers,
    into one compiled call per tick (:func:`~controllers.kernel_call.fuse`), run after
    MuJoCo's position and velocity stages (``mj_step1``). A kernel adds its wrenches (world
    frame, N and N m, at each body's centre of mass) to ``data.xfrc_applied``, which is
    cleared every tick before the first kernel runs; joint-space models (the joint
    friction) set their dofs' entries of ``data.qfrc_applied`` instead. Anything the
    kernel needs that changes between ticks lives in the arrays it is passed.
    """

    def begin_step(self, n_ticks: int, np_random: np.random.Generator) -> None: ...

    def tick_call(self) -> KernelCall | None: ...
