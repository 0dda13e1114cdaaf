"""Demonstrations as Minari datasets: any operator's episodes recorded, loaded and replayed.

`Minari <https://minari.farama.org>`_ is Farama's dataset standard for Gymnasium. A
recorded dataset holds, per episode, the observations (one more than the steps: the
reset's first), the actions, rewards, terminations and truncations, the infos that matter
(below), the episode's reset seed in its metadata, and the env's spec (id, kwargs and
episode length), so ``dataset.recover_environment()`` rebuilds the env that made it. The
envs are deterministic for a seed, so replaying an episode's actions from its seed in the
recovered env gives its observations again (on the same machine and libraries; across
CPUs, contact amplifies BLAS round-off, see ``benchmarks/intervals.py``).

The infos kept are every numeric leaf of the env's info (flattened, ``"left/phase"``),
the same keys at every step, as Minari requires: the keys are those of a probe step of a
fresh env; a value the env does not give at a step (the reward terms at the reset) is
recorded as NaN (False for a flag), a scalar as shape (1,), and ``diverged`` marks the
step at which the env's divergence detector truncated the episode (whose floats the env
gives as NaN).

    telecoop record TeleCoop/ViaPointReach-v0 --operator scripted --episodes 20
        [--dataset telecoop/viapointreach/scripted-v0] [--seed 0] [--controller fic]

Datasets are written under Minari's local root (``MINARI_DATASETS_PATH``, default
``~/.minari/datasets``). Needs the ``datasets`` extra (``pip install -e ".[datasets]"``).
"""

from __future__ import annotations

import json
import re
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from learned_operators.operators import make_operator

INFO_SEPARATOR = "/"  # "left/phase": the key of info["left"]["phase"]
DIVERGED_KEY = "diverged"
DATA_FORMAT = "arrow"  # Minari's Apache Arrow storage (pyarrow); its HDF5 storage would need h5py too
DATASET_ID = re.compile(r"^[a-z0-9_.-]+(/[a-z0-9_.-]+)*-v\d+$")
AUTHOR = "TeleCoop maintainers"


def _minari() -> Any:
    try:
        import minari
    except ImportError as exc:
        raise ImportError('Minari datasets need the datasets extra: pip install -e ".[datasets]"') from exc
    return minari


def numeric_leaves(info: dict[str, Any], prefix: str = "") -> dict[str, np.ndarray]:
    """Every numeric (bool, int, float, numeric array) leaf of the nested ``info``, by its
    flattened key; strings and other leaves are left out."""
    leaves: dict[str, np.ndarray] = {}
    for key, value in info.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            leaves.update(numeric_leaves(value, name + INFO_SEPARATOR))
            continue
        array = np.asarray(value)
        if array.dtype.kind in "biuf":
            leaves[name] = np.atleast_1d(array)  # a scalar as (1,): Minari's Arrow storage cannot store shape ()
    return leaves


def info_template(env: gym.Env) -> dict[str, np.ndarray]:
    """The recorded info keys of ``env``'s task with the value each takes where the env
    does not give it (NaN, or False for a flag), from a probe reset and one step at the
    middle of the action space, on a fresh copy of the env (``env`` is not touched)."""
    assert env.spec is not None
    probe = gym.make(env.spec)
    try:
        _, first = probe.reset(seed=0)
        space = probe.action_space
        assert isinstance(space, gym.spaces.Box)  # every TeleCoop env's
        finite = np.isfinite(space.low) & np.isfinite(space.high)
        middle = np.where(finite, (space.low + space.high) / 2, 0.0).astype(space.dtype)
        _, _, _, _, after = probe.step(middle)
    finally:
        probe.close()
    leaves = {**numeric_leaves(first), **numeric_leaves(after)}
    template = {k: (np.zeros_like(v, dtype=bool) if v.dtype.kind == "b" else np.full(v.shape, np.nan)) for k, v in leaves.items()}
    template[DIVERGED_KEY] = np.zeros(1, dtype=bool)
    return template


def recorded_info(info: dict[str, Any], template: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """``info`` as the dataset records it: the template's keys, each the env's value where
    it gives one of the template's shape, else the template's fill."""
    leaves = numeric_leaves(info)
    out = {}
    for key, fill in template.items():
        value = leaves.get(key)
        out[key] = np.asarray(value, dtype=fill.dtype) if value is not None and value.shape == fill.shape else fill.copy()
    out[DIVERGED_KEY] = np.array([bool(info.get(DIVERGED_KEY, False))])
    return out


def default_dataset_id(env_id: str, operator: str) -> str:
    """``telecoop/<task>/<operator>-v0`` for ``env_id`` = ``TeleCoop/<Task>-v<k>``."""
    task = env_id.split("/")[-1].rsplit("-v", 1)[0].lower()
    return f"telecoop/{task}/{re.sub(r'[^a-z0-9_.-]', '-', operator.lower())}-v0"


def _check_dataset_id(dataset_id: str) -> None:
    if not DATASET_ID.match(dataset_id):
        raise ValueError(f"a dataset id is namespace/name-vN in lower case (e.g. telecoop/viapointreach/scripted-v0), got {dataset_id!r}")


def _check_new_dataset(minari: Any, dataset_id: str) -> None:
    _check_dataset_id(dataset_id)
    if dataset_id in minari.list_local_datasets():
        raise ValueError(f"the dataset {dataset_id!r} exists already; delete it (minari delete {dataset_id}) or choose another id")


def _check_serialisable(env_id: str, env_kwargs: dict[str, Any]) -> None:
    try:
        json.dumps(env_kwargs)
    except TypeError as exc:
        raise ValueError(
            f"a dataset stores {env_id}'s kwargs as JSON so that recover_environment() can rebuild the env; {exc} "
            "(pass plain values: numbers, strings, lists)"
        ) from exc


def record_dataset(
    env_id: str,
    operator: str,
    episodes: int,
    *,
    dataset_id: str | None = None,
    seed: int = 0,
    env_kwargs: dict[str, Any] | None = None,
    max_episode_steps: int | None = None,
    description: str | None = None,
) -> Any:
    """Record ``episodes`` episodes of ``operator`` (``scripted``, ``random``, a scripted
    operator's or a shipped policy's name: :func:`learned_operators.operators.make_operator`)
    on ``env_id`` with ``env_kwargs`` (and ``max_episode_steps``, default the registered
    length), reset seeds ``seed``, ``seed + 1``..., as the Minari dataset ``dataset_id``
    (default :func:`default_dataset_id`). Returns the dataset; nothing is left behind
    if the recording fails."""
    dataset_id = dataset_id or default_dataset_id(env_id, operator)
    if not (isinstance(episodes, int) and episodes >= 1):
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    recorder = DatasetRecorder(dataset_id, env_id, dict(env_kwargs or {}), max_episode_steps)
    env = recorder.env
    try:
        for episode_seed in range(seed, seed + episodes):
            try:
                agent = make_operator(operator, env_id, env, episode_seed)  # made before the reset, as the evaluations do
            except FileNotFoundError as exc:
                raise ValueError(f"unknown operator {operator!r}: {exc}") from exc
            observation, info = env.reset(seed=episode_seed)
            recorder.reset(episode_seed, observation, info)
            if hasattr(agent, "reset"):
                agent.reset()
            done = False
            while not done:
                action = agent.act(observation)
                observation, reward, terminated, truncated, info = env.step(action)
                recorder.step(action, observation, float(reward), terminated, truncated, info)
                done = terminated or truncated
        return recorder.save(
            operator, description or f"{episodes} episodes of the {operator} operator on {env_id} (seeds {seed}-{seed + episodes - 1})"
        )
    finally:
        recorder.close()


class DatasetRecorder:
    """Episodes recorded step by step as they happen, written as one Minari dataset at the
    end. :func:`record_dataset` drives :attr:`env` with an operator; a person's session
    (``telecoop teleop --dataset``) steps an env of its own, whose actions are known only
    once each step is done, and records what the dataset's env would replay.

    The dataset ``dataset_id`` (checked to be new before anything is recorded) has the env
    ``env_id`` made with ``env_kwargs`` (plain values, JSON) and ``max_episode_steps``. The
    steps are kept in lists (about 0.2 ms a step: a real-time session cannot wait for more;
    Minari's ``EpisodeBuffer.add_step_data`` took 21 ms) and written by :meth:`save`.
    """

    def __init__(self, dataset_id: str, env_id: str, env_kwargs: dict[str, Any], max_episode_steps: int | None = None) -> None:
        _check_new_dataset(_minari(), dataset_id)
        _check_serialisable(env_id, env_kwargs)
        self.dataset_id = dataset_id
        self.env = gym.make(env_id, max_episode_steps=max_episode_steps, **env_kwargs)
        self._template = info_template(self.env)
        self._episodes: list[dict[str, Any]] = []

    def reset(self, seed: int, observation: np.ndarray, info: dict[str, Any]) -> None:
        """Start an episode: its reset ``seed`` and the reset's ``observation`` and ``info``."""
        self._episodes.append({"seed": int(seed), "observations": [np.array(observation)], "actions": [], "rewards": [],
                               "terminations": [], "truncations": [], "infos": [recorded_info(info, self._template)]})  # fmt: skip

    def step(
        self, action: np.ndarray, observation: np.ndarray, reward: float, terminated: bool, truncated: bool, info: dict[str, Any]
    ) -> None:
        """One step of the current episode: the ``action`` the dataset records for it and
        what the env returned."""
        if not self._episodes:
            raise RuntimeError("DatasetRecorder.step() before reset()")
        episode = self._episodes[-1]
        episode["actions"].append(np.asarray(action, dtype=self.env.action_space.dtype))
        episode["observations"].append(np.array(observation))
        episode["rewards"].append(float(reward))
        episode["terminations"].append(bool(terminated))
        episode["truncations"].append(bool(truncated))
        episode["infos"].append(recorded_info(info, self._template))

    def truncate(self) -> None:
        """End the current episode at its last recorded step, marked truncated (a session
        interrupted before its episode ended)."""
        if self._episodes and self._episodes[-1]["truncations"]:
            self._episodes[-1]["truncations"][-1] = True

    def save(self, operator: str, description: str) -> Any:
        """Write the episodes as the dataset, made by ``operator``; returns it. Nothing is
        left behind if the writing fails."""
        minari = _minari()
        if not any(e["actions"] for e in self._episodes):
            raise ValueError("a recording with no step has nothing to write")
        _check_new_dataset(minari, self.dataset_id)
        from minari.data_collector import EpisodeBuffer

        buffers = [
            EpisodeBuffer(
                id=k, seed=e["seed"], observations=e["observations"], actions=e["actions"], rewards=e["rewards"],
                terminations=e["terminations"], truncations=e["truncations"],
                infos={key: [info[key] for info in e["infos"]] for key in self._template},
            )
            for k, e in enumerate(self._episodes)
            if e["actions"]
        ]  # fmt: skip
        try:
            with warnings.catch_warnings():  # the suite has no contact address or versioned URL to give
                warnings.filterwarnings("ignore", message="`(author_email|code_permalink)` is set to None")
                return minari.create_dataset_from_buffers(
                    dataset_id=self.dataset_id, buffer=buffers, env=self.env.spec, eval_env=self.env.spec, algorithm_name=operator,
                    author=AUTHOR, description=description, data_format=DATA_FORMAT,
                    observation_space=self.env.observation_space, action_space=self.env.action_space,
                )  # fmt: skip
        except BaseException:
            if self.dataset_id in minari.list_local_datasets():
                minari.delete_dataset(self.dataset_id)
            raise

    def close(self) -> None:
        self.env.close()


def load_dataset_for(dataset_id: str, env_id: str, env_kwargs: dict[str, Any] | None = None) -> Any:
    """The local Minari dataset ``dataset_id``, checked to be ``env_id``'s and to have the
    observation and action spaces of ``env_id`` made with ``env_kwargs`` (default: the
    dataset's own kwargs), ValueError naming what differs."""
    minari = _minari()
    if dataset_id not in minari.list_local_datasets():
        raise ValueError(f"no local dataset {dataset_id!r}; record one with: telecoop record {env_id} --dataset {dataset_id}")
    dataset = minari.load_dataset(dataset_id)
    spec = dataset.spec.env_spec
    if spec is None or spec.id != env_id:
        raise ValueError(f"the dataset {dataset_id!r} was recorded on {spec.id if spec else 'no env'}, not {env_id}")
    kwargs = spec.kwargs if env_kwargs is None else env_kwargs
    env = gym.make(env_id, **kwargs)
    try:
        for name in ("observation_space", "action_space"):
            if getattr(dataset, name) != getattr(env, name):
                raise ValueError(
                    f"the dataset {dataset_id!r} (recorded with {spec.kwargs}) has the {name} {getattr(dataset, name)}; "
                    f"{env_id} with {kwargs} has {getattr(env, name)}"
                )
    finally:
        env.close()
    return dataset


@dataclass(frozen=True)
class RecordedEpisode:
    """One recorded episode: its reset seed, the env's actions (T, m), the observations
    (T + 1, n) and the rewards (T,)."""

    seed: int
    actions: np.ndarray
    observations: np.ndarray
    rewards: np.ndarray


def recorded_episodes(dataset: Any) -> Iterator[RecordedEpisode]:
    """The episodes of ``dataset`` in order, each with its reset seed."""
    metadata = {m["id"]: m for m in dataset.storage.get_episode_metadata(dataset.episode_indices)}
    for episode in dataset.iterate_episodes():
        seed = metadata[episode.id].get("seed")
        if seed is None:
            raise ValueError(
                f"episode {episode.id} of {dataset.spec.dataset_id!r} was recorded without a reset seed; it cannot be replayed"
            )
        yield RecordedEpisode(int(seed), np.asarray(episode.actions), np.asarray(episode.observations), np.asarray(episode.rewards))
