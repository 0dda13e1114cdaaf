"""stable-baselines3's ``VecEnv`` with each env in a Ray actor, so one training run's envs can
live on a Ray cluster (https://docs.ray.io): more envs than one machine's cores.

Each actor holds one env and does exactly what a ``SubprocVecEnv`` worker does (SB3's API:
``dones``, ``terminal_observation``, ``TimeLimit.truncated``, the reset seeds and options,
the autoreset), and the results are stacked as ``SubprocVecEnv`` stacks them, so for the
same seeds a run equals the same run on ``SubprocVecEnv`` to the bit (tested on a local
Ray). Where the envs run is Ray's choice: a local Ray of one CPU per env, started for the
run and shut down with it, or the cluster that ``RAY_ADDRESS`` names (e.g. ``auto`` on a
cluster's node, or ``ray://head:10001``), each env an actor of one CPU. Ray is the ``ray``
extra.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn
from stable_baselines3.common.vec_env.subproc_vec_env import _stack_obs


class _EnvActor:
    """One env in a Ray actor: a ``SubprocVecEnv`` worker's commands as methods."""

    def __init__(self, make_env: Callable[[], gym.Env]) -> None:
        self.env = make_env()

    def spaces(self) -> tuple[gym.Space, gym.Space]:
        return self.env.observation_space, self.env.action_space

    def reset(self, seed: int | None, options: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
        return self.env.reset(seed=seed, **({"options": options} if options else {}))

    def step(self, action: np.ndarray) -> tuple[Any, float, bool, dict[str, Any], dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        done = terminated or truncated
        info["TimeLimit.truncated"] = truncated and not terminated
        reset_info: dict[str, Any] = {}
        if done:
            info["terminal_observation"] = observation
            observation, reset_info = self.env.reset()
        return observation, float(reward), done, info, reset_info

    def get_attr(self, name: str) -> Any:
        return self.env.get_wrapper_attr(name)

    def set_attr(self, name: str, value: Any) -> None:
        setattr(self.env, name, value)

    def env_method(self, name: str, args: tuple[Any, ...], kwargs: dict[str, Any]) -> Any:
        return self.env.get_wrapper_attr(name)(*args, **kwargs)

    def is_wrapped(self, wrapper_class: type[gym.Wrapper]) -> bool:
        from stable_baselines3.common.env_util import is_wrapped

        return is_wrapped(self.env, wrapper_class)

    def close(self) -> None:
        self.env.close()


class RayVecEnv(VecEnv):
    """``num_envs`` envs, each built by its ``env_fns`` entry inside a Ray actor of one CPU
    (see the module docstring for where they run)."""

    def __init__(self, env_fns: Sequence[Callable[[], gym.Env]]) -> None:
        try:
            import ray
        except ImportError as exc:
            raise ImportError('vec_env="ray" needs Ray: pip install -e ".[ray]"') from exc
        self._ray: Any = ray
        self._started = not ray.is_initialized()
        if self._started:
            local = None if os.environ.get("RAY_ADDRESS") else len(env_fns)  # a local Ray: one CPU per env
            ray.init(num_cpus=local, include_dashboard=False, log_to_driver=False)
        actor: Any = ray.remote(num_cpus=1)(_EnvActor)
        self._actors: list[Any] = [actor.remote(make_env) for make_env in env_fns]
        observation_space, action_space = ray.get(self._actors[0].spaces.remote())
        self._pending: list[Any] = []
        self.closed = False
        super().__init__(len(env_fns), observation_space, action_space)

    def _all(self, calls: list[Any]) -> list[Any]:
        return list(self._ray.get(calls))

    def reset(self) -> Any:
        results = self._all([a.reset.remote(self._seeds[i], self._options[i]) for i, a in enumerate(self._actors)])
        observations, reset_infos = zip(*results, strict=True)
        self.reset_infos = list(reset_infos)
        self._reset_seeds()
        self._reset_options()
        return _stack_obs(observations, self.observation_space)

    def step_async(self, actions: np.ndarray) -> None:
        self._pending = [a.step.remote(action) for a, action in zip(self._actors, actions, strict=True)]

    def step_wait(self) -> VecEnvStepReturn:
        results = self._all(self._pending)
        self._pending = []
        observations, rewards, dones, infos, reset_infos = zip(*results, strict=True)
        self.reset_infos = list(reset_infos)
        return _stack_obs(observations, self.observation_space), np.stack(rewards), np.stack(dones), list(infos)

    def close(self) -> None:
        if self.closed:
            return
        self._all([a.close.remote() for a in self._actors])
        for a in self._actors:
            self._ray.kill(a)
        if self._started:
            self._ray.shutdown()
        self.closed = True

    def _chosen(self, indices: VecEnvIndices) -> list[Any]:
        return [self._actors[i] for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return self._all([a.get_attr.remote(attr_name) for a in self._chosen(indices)])

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        self._all([a.set_attr.remote(attr_name, value) for a in self._chosen(indices)])

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any) -> list[Any]:
        return self._all([a.env_method.remote(method_name, method_args, method_kwargs) for a in self._chosen(indices)])

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return self._all([a.is_wrapped.remote(wrapper_class) for a in self._chosen(indices)])
