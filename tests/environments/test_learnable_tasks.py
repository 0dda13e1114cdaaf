"""What a learner meets at the registered defaults of the v1 envs: a success every task can
reach, a staged reward whose stage terms sum to what an episode achieved, its sparse form,
and the v0 ids keeping the first version's reward and success."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import telecoop_envs
from learned_operators.episodes import play
from scripted_operators.registry import scripted_operator
from telecoop_envs import DrillingEnv, TeleCoopEnv, unwrap

V1_ENVS = sorted(e for e in telecoop_envs.ENVIRONMENTS if e.endswith("-v1"))
SEEDS = range(3000, 3010)  # the report seeds


def _episode(env: gym.Env, operator: Any, seed: int) -> tuple[float, dict[str, Any], dict[str, float]]:
    """One episode of ``operator`` (:func:`learned_operators.episodes.play`: reset with the
    env): its return, its last info and each reward term's sum."""
    total, infos = play(env, operator, seed)
    sums = {key: sum(info[key] for info in infos) for key in infos[-1] if key.startswith("reward_")}
    return total, infos[-1], sums


class _Holding:
    """An operator that repeats one action."""

    def __init__(self, action: np.ndarray) -> None:
        self.action = action

    def act(self, _observation: Any) -> np.ndarray:
        return self.action


class _Random:
    """Uniform random actions from its own generator."""

    def __init__(self, env: gym.Env, seed: int) -> None:
        self.space, self.rng = env.action_space, np.random.default_rng(seed)

    def act(self, _observation: Any) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, self.space.shape)


def test_every_env_has_a_v1_and_a_v0() -> None:
    families = {telecoop_envs.env_family(e) for e in telecoop_envs.ENVIRONMENTS}
    assert len(families) == 7
    for family in families:
        assert {f"{family}-v0", f"{family}-v1"} <= set(telecoop_envs.ENVIRONMENTS)
    assert telecoop_envs.env_family("TeleCoop/DrillWood-v12") == "TeleCoop/DrillWood"


@pytest.mark.slow
@pytest.mark.parametrize("env_id", V1_ENVS)
def test_the_scripted_operator_succeeds_on_most_seeds_at_registered_defaults(env_id: str) -> None:
    """Measured at 0.21.0: ViaPointReach 9/10, the three drilling envs 10/10, GuidedDrill
    8/10 (the misses draw a person too weak to drill in 40 s), HumanHeldDrill and
    BoxLoading 10/10."""
    env = gym.make(env_id)
    operator = scripted_operator(env_id, env)
    successes = 0
    for seed in SEEDS:
        _, info, sums = _episode(env, operator, seed)
        successes += bool(info["is_success"])
        assert sums["reward_success"] > 0.0 or not info["is_success"]
    assert successes >= 6, f"{env_id}: {successes}/10"
    env.close()


@pytest.mark.slow
@pytest.mark.parametrize("env_id", V1_ENVS)
def test_an_operator_that_holds_still_never_succeeds(env_id: str) -> None:
    """Holding the first action (the workspace's centre, pads open) for a whole episode."""
    env = gym.make(env_id)
    hold = _Holding(np.zeros(env.action_space.shape or ()))
    for seed in SEEDS[:2]:
        _, info, sums = _episode(env, hold, seed)
        assert not info["is_success"]
        assert sums["reward_success"] == 0.0
    env.close()


@pytest.mark.slow
@pytest.mark.parametrize("env_id", V1_ENVS)
def test_a_random_operators_return_varies_with_what_it_does(env_id: str) -> None:
    """60 steps of uniform random actions on three seeds: three different returns (v0's
    HumanHeldDrill gave -193.57 on every seed: no term moved before a lift)."""
    env = gym.make(env_id, max_episode_steps=60)
    returns = []
    for seed in (0, 1, 2):
        total, _, _ = _episode(env, _Random(env, seed), seed)
        returns.append(total)
    assert len({round(r, 9) for r in returns}) == 3, returns
    env.close()


@pytest.mark.slow
def test_stage_terms_are_potential_differences_that_sum_to_what_the_episode_achieved() -> None:
    """DrillWood-v1 under its scripted operator: the reach and depth terms' sums are the
    final potentials less the first (0.3 m of approach, the 10 mm hole: +3 and +10 for a
    finished target), and every step's terms sum to its reward."""
    env = gym.make("TeleCoop/DrillWood-v1")
    operator = scripted_operator("TeleCoop/DrillWood-v1", env)
    task = unwrap(env, TeleCoopEnv)
    obs, _ = env.reset(seed=3000)
    first = task.stage_potentials()
    sums: dict[str, float] = {}
    while True:
        obs, reward, terminated, truncated, info = env.step(operator.act(obs))
        terms = {k: v for k, v in info.items() if k.startswith("reward_")}
        assert reward == pytest.approx(sum(terms.values()), abs=1e-12)
        for key, value in terms.items():
            sums[key] = sums.get(key, 0.0) + value
        if terminated or truncated:
            break
    last = task.stage_potentials()
    assert info["is_success"]
    assert sums["reward_reach"] == pytest.approx(last["reach"] - first["reach"], abs=1e-9)
    assert sums["reward_depth"] == pytest.approx(last["depth"] - first["depth"], abs=1e-9)
    assert sums["reward_depth"] == pytest.approx(10.0)
    assert sums["reward_success"] == 10.0
    env.close()


@pytest.mark.slow
def test_the_sparse_reward_is_the_success_reward_alone() -> None:
    env = gym.make("TeleCoop/DrillWood-v1", reward_type="sparse")
    operator = scripted_operator("TeleCoop/DrillWood-v1", env)
    total, info, sums = _episode(env, operator, 3000)
    assert info["is_success"] and total == 10.0
    assert set(sums) == {"reward_success"}
    env.close()
    with pytest.raises(ValueError, match="unknown reward_type"):
        gym.make("TeleCoop/DrillWood-v1", reward_type="shaped")


@pytest.mark.slow
def test_via_point_reach_is_judged_per_target_over_the_episode() -> None:
    """v1 counts the targets reached before their switch and succeeds at the last step when
    every one was; v0's rule reads the last step, where the target has just switched."""
    results = {}
    for version in ("v0", "v1"):
        env = gym.make(f"TeleCoop/ViaPointReach-{version}")
        operator = scripted_operator(f"TeleCoop/ViaPointReach-{version}", env)
        _, info, sums = _episode(env, operator, 3000)
        results[version] = (info, sums)
        env.close()
    v0, v1 = results["v0"][0], results["v1"][0]
    assert not v0["is_success"]  # the new targets of the last step are 5 s away
    assert v1["is_success"] and v1["targets_ended"] == v1["targets_reached"] == 4
    assert results["v1"][1]["reward_success"] == 4.0
    assert "reward_success" not in results["v0"][1]


def test_v0_keeps_the_first_versions_reward_and_defaults() -> None:
    env = gym.make("TeleCoop/DrillCarton-v0")
    task = unwrap(env, DrillingEnv)
    assert task.target_depth == 0.010 and task.reward_type == "v0"
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(env.action_space.shape))
    assert {"reward_depth", "reward_lateral", "reward_thrust", "reward_tilt"} == {k for k in info if k.startswith("reward_")}
    assert unwrap(gym.make("TeleCoop/DrillCarton-v1"), DrillingEnv).target_depth == 0.003  # through the wall
    env.close()
