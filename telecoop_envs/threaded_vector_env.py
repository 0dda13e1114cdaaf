"""A vector env that steps its envs in threads of one process.

Each TeleCoop env runs the ticks of a step as one compiled call that releases the GIL
(``tick_loop="compiled"``, :class:`telecoop_envs.env.TeleCoopEnv`), so threads step
the envs' physics and controllers in parallel, without the processes, pickling and pipes
of ``AsyncVectorEnv`` or SB3's ``SubprocVecEnv``. What holds the GIL (the action decode,
observation, reward and info of each step, and every tick of a step that runs the Python
loop: a person's device or a remote master) runs one env at a time, so the speed-up is
the share of a step spent in the compiled ticks (``benchmarks.throughput`` measures it).
In the haptic and shared modes a step is 10 ticks at 100 Hz and mostly Python, and
handing steps to threads costs more than it overlaps (measured on haptic DrillWood: two
envs on threads stepped slower than one after the other), so there
``gymnasium.make_vec`` gives Gymnasium's ``SyncVectorEnv`` unless ``workers`` is given.

:class:`ThreadedVectorEnv` is Gymnasium's ``SyncVectorEnv`` with the envs' ``step`` and
``reset`` run on a thread pool: the same envs, seeds and autoreset, so the same results
for the same seeds. ``gymnasium.make_vec(env_id, num_envs=N)`` builds one for every
TeleCoop env (their ``vector_entry_point`` is this module's attribute named by
:func:`vector_entry_point`; ``vectorization_mode="sync"`` or ``"async"`` give Gymnasium's
own). For stable-baselines3, ``learned_operators.threaded_vec_env.ThreadedVecEnv`` is the
same idea behind SB3's ``VecEnv`` API.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from copy import deepcopy
from typing import Any, SupportsFloat, TypeVar

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from gymnasium.vector.utils import concatenate, iterate

from telecoop_envs.teleop.operator_link import MASTER_ACTION_MODES

StepResult = tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]
T = TypeVar("T")


class EnvThreads:
    """``workers`` threads, each the home of the envs ``i`` with ``i % workers`` its index,
    so an env's model and data stay in the caches of the core that last stepped it.

    Args:
        n_envs: how many envs.
        workers: threads (default: the envs or the CPUs, whichever is fewer).
    """

    def __init__(self, n_envs: int, workers: int | None = None) -> None:
        n = workers if workers is not None else min(n_envs, os.cpu_count() or 1)
        if not (isinstance(n, int) and n >= 1):
            raise ValueError(f"workers must be a positive integer, got {workers!r}")
        self.n_envs, self.workers = n_envs, min(n, n_envs)
        self._homes = [list(range(w, n_envs, self.workers)) for w in range(self.workers)]
        self._threads = [ThreadPoolExecutor(max_workers=1, thread_name_prefix=f"telecoop-env-{w}") for w in range(self.workers)]

    def map(self, work: Callable[[int], T], envs: Sequence[int] | None = None) -> list[T]:
        """``work(i)`` for every env ``i`` of ``envs`` (default: all), each on its home
        thread, the envs of a thread in order; the results in the order of ``envs``."""
        order = range(self.n_envs) if envs is None else envs
        chosen = set(order)
        futures = [
            thread.submit(lambda home: [(i, work(i)) for i in home if i in chosen], home)
            for thread, home in zip(self._threads, self._homes, strict=True)
        ]
        results = dict(pair for future in futures for pair in future.result())
        return [results[i] for i in order]

    def close(self) -> None:
        for thread in self._threads:
            thread.shutdown(wait=True)


class ThreadedVectorEnv(SyncVectorEnv):
    """``SyncVectorEnv`` whose envs step and reset in parallel threads.

    Args:
        env_fns: callables that build the envs.
        workers: threads (default: the envs or the CPUs, whichever is fewer); env ``i``
            always steps on thread ``i % workers`` (:class:`EnvThreads`).
        copy, observation_mode, autoreset_mode: as in ``SyncVectorEnv``.
    """

    def __init__(
        self,
        env_fns: Sequence[Callable[[], gym.Env]],
        *,
        workers: int | None = None,
        copy: bool = True,
        observation_mode: str = "same",
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
    ) -> None:
        super().__init__(env_fns, copy=copy, observation_mode=observation_mode, autoreset_mode=autoreset_mode)
        self._threads = EnvThreads(self.num_envs, workers)
        self.workers = self._threads.workers

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        seeds: list[int | None]
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(f"seeds must be one per env ({self.num_envs}), got {len(seeds)}")
        mask = np.ones(self.num_envs, dtype=bool)
        if options is not None and "reset_mask" in options:
            options = dict(options)
            mask = np.asarray(options.pop("reset_mask"))
            if mask.shape != (self.num_envs,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},) with a True entry")
        chosen = [i for i in range(self.num_envs) if mask[i]]
        results = self._threads.map(lambda i: self.envs[i].reset(seed=seeds[i], options=options), chosen)
        infos: dict[str, Any] = {}
        for i, (observation, info) in zip(chosen, results, strict=True):
            self._env_obs[i] = observation
            self._terminations[i] = self._truncations[i] = self._autoreset_envs[i] = False
            infos = self._add_info(infos, info, i)
        self._observations = concatenate(self.single_observation_space, self._env_obs, self._observations)
        return deepcopy(self._observations) if self.copy else self._observations, infos

    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if self.autoreset_mode == AutoresetMode.DISABLED and self._autoreset_envs.any():
            raise RuntimeError(f"autoreset is disabled and envs {np.flatnonzero(self._autoreset_envs)} ended: reset them first")
        per_env = list(iterate(self.action_space, actions))
        results = self._threads.map(lambda i: self._step_one(i, per_env[i]))
        infos: dict[str, Any] = {}
        for i, ((observation, reward, terminated, truncated, info), final) in enumerate(results):
            self._env_obs[i] = observation
            self._rewards[i], self._terminations[i], self._truncations[i] = reward, terminated, truncated
            if final is not None:
                infos = self._add_info(infos, final, i)
            infos = self._add_info(infos, info, i)
        self._autoreset_envs = np.logical_or(self._terminations, self._truncations)
        self._observations = concatenate(self.single_observation_space, self._env_obs, self._observations)
        observations = deepcopy(self._observations) if self.copy else self._observations
        return observations, np.copy(self._rewards), np.copy(self._terminations), np.copy(self._truncations), infos

    def _step_one(self, i: int, action: Any) -> tuple[StepResult, dict[str, Any] | None]:
        """Env ``i``'s step under the autoreset mode (in a pool thread): its result (a
        reset's, next-step autoreset), and the ended episode's last observation and info
        (same-step autoreset)."""
        env = self.envs[i]
        if self.autoreset_mode == AutoresetMode.NEXT_STEP and self._autoreset_envs[i]:
            observation, info = env.reset()
            return (observation, 0.0, False, False, info), None
        result = env.step(action)
        if self.autoreset_mode == AutoresetMode.SAME_STEP and (result[2] or result[3]):
            final = {"final_obs": result[0], "final_info": result[4]}
            observation, info = env.reset()
            return (observation, result[1], result[2], result[3], info), final
        return result, None

    def close_extras(self, **kwargs: Any) -> None:
        self._threads.close()
        super().close_extras(**kwargs)


def threads_pay_off(action_mode: str) -> bool:
    """Whether envs in ``action_mode`` step faster on threads than one after the other: in
    the via-point modes, whose steps are mostly compiled ticks that release the GIL; not in
    the haptic and shared modes, whose 100 Hz steps are mostly Python (module docstring)."""
    return action_mode not in MASTER_ACTION_MODES


def make_threaded_vector_env(
    env_id: str, num_envs: int = 1, *, workers: int | None = None, autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
    **kwargs: Any,
) -> SyncVectorEnv:  # fmt: skip
    """``num_envs`` envs of ``env_id`` (each ``gymnasium.make(env_id, **kwargs)``) in a
    :class:`ThreadedVectorEnv`, or, in the haptic and shared modes without ``workers``, in
    a ``SyncVectorEnv`` (see the module docstring); the TeleCoop envs' ``vector_entry_point``."""
    if not (isinstance(num_envs, int) and num_envs >= 1):
        raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
    makers = [lambda: gym.make(env_id, **kwargs) for _ in range(num_envs)]
    if workers is None and not threads_pay_off(kwargs.get("action_mode", "via_point")):
        return SyncVectorEnv(makers, autoreset_mode=autoreset_mode)
    return ThreadedVectorEnv(makers, workers=workers, autoreset_mode=autoreset_mode)


def vector_entry_point(env_id: str) -> str:
    """The ``vector_entry_point`` string that makes ``gymnasium.make_vec(env_id, ...)`` build
    a :class:`ThreadedVectorEnv` (a string, so the env's spec stays JSON: Minari stores it)."""
    return f"{__name__}:{_attribute(env_id)}"


def _attribute(env_id: str) -> str:
    return env_id.replace("/", "__").replace("-", "_")


def __getattr__(name: str) -> Callable[..., SyncVectorEnv]:
    """The vector env creator of the registered env that :func:`vector_entry_point` names ``name``."""
    for env_id in gym.registry:
        if _attribute(env_id) == name:
            return functools.partial(make_threaded_vector_env, env_id)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
