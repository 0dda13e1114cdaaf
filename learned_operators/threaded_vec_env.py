"""stable-baselines3's ``DummyVecEnv`` with its envs stepped in threads of one process.

The TeleCoop envs release the GIL while their compiled ticks run
(:mod:`telecoop_envs.threaded_vector_env`), so training can step its envs in threads
instead of ``SubprocVecEnv``'s processes: no pickled envs, no pipes, no process start.
Each env's step and its autoreset are exactly ``DummyVecEnv``'s (SB3's API: ``dones``,
``terminal_observation``, ``TimeLimit.truncated``), and the rewards are float64 as
``SubprocVecEnv`` returns them (``DummyVecEnv`` rounds them to float32, which moves
``VecNormalize``'s statistics), so for the same seeds a run equals the same run on
``SubprocVecEnv`` to the bit. Each thread writes only its env's slots of the buffers.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from copy import deepcopy

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from telecoop_envs.threaded_vector_env import EnvThreads


class ThreadedVecEnv(DummyVecEnv):
    """``DummyVecEnv`` whose ``step_wait`` steps the envs on ``workers`` threads (default:
    the envs or the CPUs, whichever is fewer; env ``i`` on thread ``i % workers``)."""

    def __init__(self, env_fns: Sequence[Callable[[], gym.Env]], workers: int | None = None) -> None:
        super().__init__(list(env_fns))
        self.buf_rews = np.zeros(self.num_envs, dtype=np.float64)  # SubprocVecEnv's rewards: float64, not float32
        self._threads = EnvThreads(self.num_envs, workers)

    def step_wait(self) -> VecEnvStepReturn:
        self._threads.map(self._step_one)
        return self._obs_from_buf(), np.copy(self.buf_rews), np.copy(self.buf_dones), deepcopy(self.buf_infos)

    def _step_one(self, env_idx: int) -> None:
        """``DummyVecEnv.step_wait``'s work for env ``env_idx`` (in a pool thread)."""
        obs, self.buf_rews[env_idx], terminated, truncated, self.buf_infos[env_idx] = self.envs[env_idx].step(self.actions[env_idx])
        self.buf_dones[env_idx] = terminated or truncated
        self.buf_infos[env_idx]["TimeLimit.truncated"] = truncated and not terminated
        if self.buf_dones[env_idx]:
            self.buf_infos[env_idx]["terminal_observation"] = obs
            obs, self.reset_infos[env_idx] = self.envs[env_idx].reset()
        self._save_obs(env_idx, obs)

    def close(self) -> None:
        self._threads.close()
        super().close()
