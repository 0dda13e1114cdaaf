"""The learning algorithm of a training run: the stable-baselines3 class of its ``algo``,
its constructor arguments checked against that class, and the model built on the training
envs (with the privileged critic, or a Dict observation's policy for a goal, when the run
asks for it)."""

from __future__ import annotations

import importlib.util
import inspect
import pathlib
from typing import Any

from learned_operators.config import ALGORITHMS, TrainConfig


def algorithm_class(name: str) -> Any:
    """The stable-baselines3 class for ``name`` ("ppo" or "sac")."""
    if name not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {name!r}; choose one of {ALGORITHMS}")
    if importlib.util.find_spec("stable_baselines3") is None:
        raise ImportError('learned operators need the train extra: pip install torch==2.13.0 -e ".[train]"')
    import stable_baselines3

    return {"ppo": stable_baselines3.PPO, "sac": stable_baselines3.SAC}[name]


def checked_algorithm_kwargs(config: TrainConfig, cls: Any) -> dict[str, Any]:
    """The run's constructor arguments of ``cls`` (ValueError for one it does not take), a
    replay buffer named by its class's name (``REPLAY_BUFFERS``) resolved to the class."""
    accepted = set(inspect.signature(cls.__init__).parameters)
    unknown = sorted(set(config.algorithm_kwargs) - accepted)
    if unknown:
        raise ValueError(f"unknown {config.algo.upper()} hyperparameter(s) {unknown}")
    kwargs = dict(config.algorithm_kwargs)
    if "replay_buffer_class" in kwargs:
        import stable_baselines3

        kwargs["replay_buffer_class"] = getattr(stable_baselines3, kwargs["replay_buffer_class"])
    return kwargs


def build_model(config: TrainConfig, venv: Any, out: pathlib.Path) -> Any:
    """The run's SB3 model on the vectorised training envs ``venv``, on the CPU, seeded by
    the run's seed, logging to ``out/tb`` when TensorBoard is installed."""
    cls = algorithm_class(config.algo)
    kwargs = checked_algorithm_kwargs(config, cls)
    tensorboard = str(out / "tb") if importlib.util.find_spec("tensorboard") is not None else None
    policy: Any = "MultiInputPolicy" if config.goal_reward is not None else "MlpPolicy"
    if config.privileged_critic:
        from learned_operators.privileged_critic import PrivilegedCriticPolicy

        policy = PrivilegedCriticPolicy
        actor_dim = int(venv.get_attr("actor_observation_dim")[0])
        kwargs = {**kwargs, "policy_kwargs": {**kwargs.get("policy_kwargs", {}), "actor_observation_dim": actor_dim}}
    return cls(policy, venv, seed=config.seed, device="cpu", verbose=0, tensorboard_log=tensorboard, **kwargs)


def load_model(config: TrainConfig, checkpoint: pathlib.Path) -> Any:
    """The model of a run's ``checkpoint``, on the CPU, to act with. A model that trained
    with hindsight experience replay is loaded with a one-transition plain replay buffer
    instead (SB3 rebuilds a HER buffer only on an env, and acting needs no buffer)."""
    custom_objects: dict[str, Any] = {}
    if config.hyperparams.get("replay_buffer_class") is not None:
        from stable_baselines3.common.buffers import DictReplayBuffer

        custom_objects = {"replay_buffer_class": DictReplayBuffer, "replay_buffer_kwargs": {}, "buffer_size": 1}
    return algorithm_class(config.algo).load(str(checkpoint), device="cpu", custom_objects=custom_objects)
