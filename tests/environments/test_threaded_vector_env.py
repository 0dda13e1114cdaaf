"""The threaded vector envs (Gymnasium's and SB3's API) give their serial twins' results."""

from __future__ import annotations

import functools
import json
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import telecoop_envs  # noqa: F401  (registers the environments)
from telecoop_envs import ThreadedVectorEnv

ENV_ID = "TeleCoop/ViaPointReach-v0"


def _vector_rollout(envs: gym.vector.VectorEnv, steps: int) -> list[Any]:
    obs, info = envs.reset(seed=7)
    envs.action_space.seed(7)
    out: list[Any] = [obs, repr(info)]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = envs.step(envs.action_space.sample())
        out += [obs, reward, terminated, truncated, repr(info)]
    envs.close()
    return out


@pytest.mark.parametrize("autoreset_mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_make_vec_steps_in_threads_with_the_sync_results(autoreset_mode: AutoresetMode) -> None:
    kwargs: dict[str, Any] = {"num_envs": 3, "max_episode_steps": 4, "controller": "ic"}  # episodes end, envs autoreset
    sync = gym.make_vec(ENV_ID, vectorization_mode="sync", vector_kwargs={"autoreset_mode": autoreset_mode}, **kwargs)
    threaded = gym.make_vec(ENV_ID, autoreset_mode=autoreset_mode, **kwargs)
    assert isinstance(threaded, ThreadedVectorEnv) and threaded.workers >= 1
    for a, b in zip(_vector_rollout(sync, 10), _vector_rollout(threaded, 10), strict=True):
        if isinstance(a, str):
            assert a == b
        else:
            np.testing.assert_array_equal(a, b)


def test_a_master_mode_steps_in_sync_unless_workers_are_asked_for() -> None:
    """At 100 Hz a haptic step is mostly Python: threads would cost more than they overlap."""
    kwargs: dict[str, Any] = {"num_envs": 2, "action_mode": "haptic", "frame_skip": 10, "max_episode_steps": 3}
    plain, threaded = gym.make_vec("TeleCoop/DrillWood-v0", **kwargs), gym.make_vec("TeleCoop/DrillWood-v0", workers=2, **kwargs)
    assert type(plain) is gym.vector.SyncVectorEnv and isinstance(threaded, ThreadedVectorEnv)
    for a, b in zip(_vector_rollout(plain, 4), _vector_rollout(threaded, 4), strict=True):
        if isinstance(a, str):
            assert a == b
        else:
            np.testing.assert_array_equal(a, b)


def test_the_threaded_spec_stays_json() -> None:
    spec = gym.spec(ENV_ID)
    assert json.loads(spec.to_json())["vector_entry_point"] == spec.vector_entry_point


@pytest.mark.slow
def test_sb3_threaded_vec_env_equals_subproc_vec_env() -> None:
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.vec_env import SubprocVecEnv

    from learned_operators.threaded_vec_env import ThreadedVecEnv
    from learned_operators.training_envs import make_env

    make = functools.partial(make_env, ENV_ID, max_episode_steps=3)  # picklable, for the subprocesses
    runs = []
    for cls in (SubprocVecEnv, ThreadedVecEnv):
        venv = cls([make, make])
        venv.seed(4)
        out = [venv.reset()]
        rng = np.random.default_rng(0)
        for _ in range(7):
            obs, reward, done, infos = venv.step(rng.uniform(-1.0, 1.0, (2, *(venv.action_space.shape or ()))).astype(np.float32))
            out += [obs, reward, done, *(info.get("terminal_observation", np.zeros(1)) for info in infos)]
            out.append(np.array([info["TimeLimit.truncated"] for info in infos]))
        venv.close()
        runs.append(out)
    for a, b in zip(*runs, strict=True):
        np.testing.assert_array_equal(a, b)


def test_bad_worker_counts_are_refused() -> None:
    with pytest.raises(ValueError, match="workers must be a positive integer"):
        gym.make_vec(ENV_ID, num_envs=2, workers=0)
    with pytest.raises(ValueError, match="num_envs must be a positive integer"):
        gym.make_vec(ENV_ID, num_envs=0)
