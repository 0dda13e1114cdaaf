"""Demonstrations as Minari datasets: a recording round-trips (load, iterate, recover the
env, replay the actions to the same observations), behaviour cloning learns from it, and
bad input is refused by name."""

from __future__ import annotations

import importlib.util
import json
import pathlib
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import telecoop_envs  # noqa: F401  (registers the environments)
from learned_operators.config import DemonstrationConfig
from learned_operators.datasets import default_dataset_id, load_dataset_for, record_dataset, recorded_episodes
from learned_operators.demonstrations import record

pytestmark = pytest.mark.skipif(importlib.util.find_spec("minari") is None, reason="the datasets extra is not installed")
needs_sb3 = pytest.mark.skipif(importlib.util.find_spec("stable_baselines3") is None, reason="the train extra is not installed")
ENV = "TeleCoop/ViaPointReach-v0"
STEPS = 30


@pytest.fixture(autouse=True)
def local_datasets(tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch) -> pathlib.Path:
    """Every test writes its datasets under its own folder, not the user's ~/.minari."""
    root = tmp_path / "datasets"
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(root))
    return root


@pytest.mark.slow
def test_a_recorded_dataset_round_trips_through_minari() -> None:
    dataset = record_dataset(ENV, "scripted", 2, seed=7, max_episode_steps=STEPS)
    assert dataset.spec.dataset_id == default_dataset_id(ENV, "scripted") == "telecoop/viapointreach/scripted-v0"
    loaded = load_dataset_for("telecoop/viapointreach/scripted-v0", ENV)
    assert (loaded.total_episodes, loaded.total_steps) == (2, 2 * STEPS)
    episodes = list(recorded_episodes(loaded))
    assert [e.seed for e in episodes] == [7, 8]
    first = next(loaded.iterate_episodes())
    assert first.observations.shape == (STEPS + 1, 79) and first.actions.shape == (STEPS, 14)
    assert bool(first.truncations[-1]) and not first.terminations.any()
    # the infos that matter, the same keys at every step; the reward terms NaN at the reset only
    assert {"is_success", "reward_position", "left/tracking_error_pos", "diverged"} <= set(first.infos)
    assert np.isnan(first.infos["reward_position"][0]).all() and np.isfinite(first.infos["reward_position"][1:]).all()
    assert not first.infos["diverged"].any()
    np.testing.assert_allclose(first.infos["reward_position"][1:].sum() + first.infos["reward_rotation"][1:].sum(), first.rewards.sum())
    # the recovered env, replayed from each seed, gives the recorded observations again
    env = loaded.recover_environment()
    assert env.spec is not None and env.spec.id == ENV and env.spec.max_episode_steps == STEPS
    for episode in episodes:
        observation, _ = env.reset(seed=episode.seed)
        replayed = [observation]
        for action in episode.actions:
            observation, *_ = env.step(action)
            replayed.append(observation)
        np.testing.assert_array_equal(np.asarray(replayed), episode.observations)
    env.close()


@pytest.mark.slow
def test_the_scripted_demonstrations_of_a_dataset_are_the_live_ones() -> None:
    """Cloning from a recorded scripted operator sees the same decisions as cloning the
    live one: the replayed states are the recorded ones."""
    record_dataset(ENV, "via_point_reach", 1, seed=5000, max_episode_steps=STEPS, dataset_id="telecoop/viapointreach/live-v0")
    seen = {"exclude": ("*/setpoint_*",), "decision_interval": 5}
    replayed = record(ENV, [{}], seen, DemonstrationConfig(dataset="telecoop/viapointreach/live-v0", episodes=1, noise=0.0))
    env_kwargs: list[dict[str, Any]] = [{}]
    live = record(ENV, env_kwargs, seen, DemonstrationConfig("via_point_reach", episodes=1, noise=0.0))
    n = len(replayed.actions)
    assert n == STEPS // 5
    np.testing.assert_array_equal(replayed.actions, live.actions[:n])
    np.testing.assert_array_equal(replayed.observations, live.observations[:n])


def test_bad_datasets_and_recordings_are_refused_by_name() -> None:
    with pytest.raises(ValueError, match="no local dataset 'telecoop/none/x-v0'"):
        load_dataset_for("telecoop/none/x-v0", ENV)
    record_dataset(ENV, "random", 1, max_episode_steps=3)
    with pytest.raises(ValueError, match="recorded on TeleCoop/ViaPointReach-v0, not TeleCoop/DrillWood-v0"):
        load_dataset_for("telecoop/viapointreach/random-v0", "TeleCoop/DrillWood-v0")
    with pytest.raises(ValueError, match="exists already"):
        record_dataset(ENV, "random", 1, max_episode_steps=3)
    with pytest.raises(ValueError, match="namespace/name-vN"):
        record_dataset(ENV, "random", 1, dataset_id="Reach")
    with pytest.raises(ValueError, match="as JSON"):
        record_dataset(ENV, "random", 1, env_kwargs={"controller_params": object()}, dataset_id="telecoop/x/y-v0")
    with pytest.raises(ValueError, match="unknown operator 'nope'"):
        record_dataset(ENV, "nope", 1, max_episode_steps=3, dataset_id="telecoop/x/nope-v0")
    from minari import list_local_datasets

    assert "telecoop/x/nope-v0" not in list_local_datasets()  # a failed recording leaves nothing behind
    with pytest.raises(ValueError, match="exactly one"):
        DemonstrationConfig("via_point_reach", dataset="telecoop/viapointreach/random-v0")
    with pytest.raises(ValueError, match="noise must be 0 with a dataset"):
        DemonstrationConfig(dataset="telecoop/viapointreach/random-v0")
    with pytest.raises(ValueError, match="replay = false is for a dataset"):
        DemonstrationConfig("via_point_reach", replay=False)
    with pytest.raises(ValueError, match="no privileged observations"):
        record(ENV, [{}], {"privileged": True}, DemonstrationConfig(dataset="telecoop/viapointreach/random-v0", noise=0.0, replay=False))


def test_a_dataset_with_other_spaces_than_the_run_is_refused() -> None:
    """A haptic-mode recording sees the master too: another observation space than the
    via-point env a run uses."""
    record_dataset("TeleCoop/DrillWood-v0", "random", 1, max_episode_steps=2, env_kwargs={"action_mode": "haptic"})
    load_dataset_for("telecoop/drillwood/random-v0", "TeleCoop/DrillWood-v0")  # against its own kwargs: fine
    with pytest.raises(ValueError, match=r"observation_space Box\(-inf, inf, \(114,\).*has Box\(-inf, inf, \(88,\)"):
        load_dataset_for("telecoop/drillwood/random-v0", "TeleCoop/DrillWood-v0", {})


@pytest.mark.slow
@pytest.mark.training
@needs_sb3
def test_a_policy_cloned_from_a_recorded_dataset_beats_holding_the_centre(tmp_path: pathlib.Path) -> None:
    """Behaviour cloning of 20 recorded scripted episodes (no RL to speak of: 64 steps)
    gives a policy whose return on held-out seeds closes at least half the gap from the
    zero action's (the set-points held at the centre of the action range) to the
    demonstrator's. The policy sees the targets only, the fields the scripted operator
    reads: 20 short episodes hold about 40 targets, too few for a network to learn to
    ignore 67 other fields (measured: with every field the clone explains 0.03-0.45 of
    the held-out decisions' variance and ends below holding the centre; with the targets,
    0.68, and 84 % of the gap is closed)."""
    from learned_operators import PolicyOperator, TrainConfig
    from learned_operators.episodes import play
    from learned_operators.operators import make_operator
    from learned_operators.train import train

    steps = 100
    record_dataset(ENV, "via_point_reach", 20, seed=5000, max_episode_steps=steps, dataset_id="telecoop/viapointreach/bc-v0")
    hyperparams = {
        "n_envs": 1, "n_timesteps": 64, "n_steps": 64, "batch_size": 64, "n_epochs": 1, "learning_rate": 1e-5,
        "decision_interval": 5,
        "exclude_observations": ["*/joint_*", "*/tcp_*", "*/setpoint_*", "*/flange_wrench", "*/tool_command", "time_to_switch"],
        "demonstrations": {"dataset": "telecoop/viapointreach/bc-v0", "episodes": 20, "epochs": 300, "batch_size": 64,
                           "learning_rate": 3e-3, "holdout": 0.1, "noise": 0.0},
    }  # fmt: skip
    config = TrainConfig(ENV, "ppo", {"controller": "fic"}, hyperparams, eval_freq=1000, eval_episodes=1)
    run = train(config, tmp_path / "run", progress=False)
    fit = json.loads((run / "pretraining.json").read_text())
    assert fit["decisions"] == 20 * steps // 5 and fit["actions_explained_held_out"] > 0.3
    env = gym.make(ENV, max_episode_steps=steps)
    cloned = PolicyOperator.load(run, env)

    class HoldTheCentre:
        def act(self, observation: np.ndarray) -> np.ndarray:
            return np.zeros(14, dtype=np.float32)  # the via-point action of both arms

    seeds = (1000, 1001, 1002)
    clone_return = np.mean([play(env, cloned, s)[0] for s in seeds])
    centre_return = np.mean([play(env, HoldTheCentre(), s)[0] for s in seeds])
    scripted_return = np.mean([play(env, make_operator("via_point_reach", ENV, env, s), s)[0] for s in seeds])
    env.close()
    assert clone_return - centre_return > 0.5 * (scripted_return - centre_return) > 0.0


def sweeping_hand(tick: int) -> tuple[np.ndarray, bool, bool]:
    """A person's 2 s sweep: 2 cm along x and back, 2 cm along -y and back, a small turn about
    z, clutch closed after 0.1 s."""
    t = tick * 0.001
    return np.array([0.02 * np.sin(np.pi * t), -0.01 * (1 - np.cos(np.pi * t)), 0.0, 0.0, 0.0, 0.05 * np.sin(t)]), t > 0.1, False


@pytest.mark.slow
def test_a_persons_session_is_recorded_as_a_dataset_that_replays_with_the_simulated_hand() -> None:
    """``telecoop teleop --dataset``: a 2 s session of a person (the scripted device) on
    DrillWood becomes one episode of a dataset whose env is the same task with the simulated
    hand (no device in its spec), whose driven-arm actions are the master's equivalent
    actions, and whose replay from the episode's seed follows the person's set-point path
    (168 mm long) within 5 mm, ending within 1 mm: the hand's dynamics are the difference.
    Behaviour cloning takes its recorded observations as they are (``replay=False``)."""
    from scripted_operators.view import operator_view
    from telecoop.teleop import run_teleop

    run_teleop("TeleCoop/DrillWood-v0", device="scripted", device_kwargs={"trajectory": sweeping_hand}, seconds=2.0, viewer=False,
               dataset="telecoop/drillwood/person-scripted-v0", status=lambda line: None)  # fmt: skip
    dataset = load_dataset_for("telecoop/drillwood/person-scripted-v0", "TeleCoop/DrillWood-v0")
    assert dataset.total_steps == 200 and dataset.spec.env_spec.kwargs["action_mode"] == "haptic"
    assert "haptic_config" not in dataset.spec.env_spec.kwargs and "render_mode" not in dataset.spec.env_spec.kwargs
    (episode,) = recorded_episodes(dataset)
    infos = next(dataset.iterate_episodes()).infos
    np.testing.assert_allclose(episode.actions[:, :8], infos["master/equivalent_action"][1:], atol=1e-6)
    assert episode.actions[50, 6] == 1.0  # the clutch, closed
    env = dataset.recover_environment()
    layout = operator_view(env).observation_layout
    observation, _ = env.reset(seed=episode.seed)
    replayed = [layout.get(observation, "left/setpoint_pos")]
    for action in episode.actions:
        observation, *_ = env.step(action)
        replayed.append(layout.get(observation, "left/setpoint_pos"))
    env.close()
    recorded = np.array([layout.get(o, "left/setpoint_pos") for o in episode.observations])
    assert np.linalg.norm(np.diff(recorded, axis=0), axis=1).sum() > 0.1  # m: the person moved it
    deviation = np.linalg.norm(np.array(replayed) - recorded, axis=1)
    assert deviation.max() < 5e-3 and deviation[-1] < 1e-3, deviation.max()
    # behaviour cloning learns from it as recorded; a replay (not exact here) is refused
    kwargs = [dict(dataset.spec.env_spec.kwargs)]  # the run's env: haptic mode, 10 ms steps
    cloned = record("TeleCoop/DrillWood-v0", kwargs, {"decision_interval": 2},
                    DemonstrationConfig(dataset="telecoop/drillwood/person-scripted-v0", noise=0.0, replay=False, episodes=1))  # fmt: skip
    assert cloned.observations.shape == (100, episode.observations.shape[1])
    np.testing.assert_array_equal(cloned.actions, episode.actions[::2])
    np.testing.assert_allclose(cloned.returns, [episode.rewards.sum()])
    with pytest.raises(ValueError, match="left its recorded states"):
        record("TeleCoop/DrillWood-v0", kwargs, {}, DemonstrationConfig(dataset="telecoop/drillwood/person-scripted-v0", noise=0.0))
