"""Exploration is safe: random actions never make the simulation diverge, in any env and
action mode, under either controller (a training run must never see a divergence that the
action space allows).

CI-sized: 20 seeds of 1 s per env, mode and controller. The divergence this guards against
built up over 15 s of clutching (the haptic set-point's orientation ratcheting past the
wrist's range); ``tests/teleoperation/test_haptic.py`` replays that case at full length, and the full
episodes of every env were checked once (docs/results.md, "Measured in 0.4.0")."""

from __future__ import annotations

import gymnasium as gym
import pytest

import telecoop_envs  # noqa: F401  (registers the environments)

EPISODES = 20  # per env, action mode and controller, seeds 0..19
STEPS = 10  # 1 s of 10 Hz actions each


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["fic", "ic"])
@pytest.mark.parametrize("action_mode", ["via_point", "haptic", "shared"])
def test_random_actions_never_diverge(env_id: str, action_mode: str, controller: str) -> None:
    env = gym.make(env_id, controller=controller, action_mode=action_mode, delay=0.1 if action_mode != "via_point" else 0.0)
    for seed in range(EPISODES):
        env.action_space.seed(seed)
        env.reset(seed=seed)
        for _ in range(STEPS):
            _, _, terminated, truncated, info = env.step(env.action_space.sample())
            # a divergence truncates with a reason (a dropped object terminates: not a divergence)
            assert not (truncated and info["failure"] is not None), f"seed {seed}: {info.get('failure')}"
            if terminated or truncated:
                break
    env.close()


@pytest.mark.slow
def test_a_bit_that_reaches_a_hole_through_the_part_side_is_not_pulled_into_it() -> None:
    """The random-action case that found it (GuidedDrill, haptic, IC, seed 0, 0.25 s delay):
    at 22.4 s the bit tip, 2.6 cm inside the plate through its side, crossed the line of an
    earlier hole, was taken as in it, and the hole's bottom spring pushed 5 kN; the arm
    diverged at 22.9 s. A hole now takes in only a tip that came onto the face from above."""
    env = gym.make("TeleCoop/GuidedDrill-v0", controller="ic", action_mode="haptic", delay=0.25, max_episode_steps=240)
    env.action_space.seed(0)
    env.reset(seed=0)
    for _ in range(240):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        assert not (truncated and info["failure"] is not None), info.get("failure")
        if terminated or truncated:
            break
    env.close()
