"""A sweep of training runs: each run a pure function of its config and seed, so the same
tiny sweep gives the same checkpoints, to the bit, serially and as Ray tasks."""

from __future__ import annotations

import importlib.util
import pathlib

import numpy as np
import pytest

from learned_operators.config import TrainConfig
from learned_operators.sweep import plan, run_sweep
from run_tools.parallel import Parallelism

needs = pytest.mark.skipif(
    importlib.util.find_spec("stable_baselines3") is None or importlib.util.find_spec("ray") is None,
    reason="the train and ray extras are not installed",
)
TINY = {"n_envs": 1, "n_timesteps": 32, "n_steps": 16, "batch_size": 16, "n_epochs": 1}


def parameters(folder: pathlib.Path) -> list[np.ndarray]:
    from stable_baselines3 import PPO

    model = PPO.load(str(folder / "final_model.zip"), device="cpu")
    return [p.detach().numpy().copy() for p in model.policy.parameters()]


@pytest.mark.slow
@pytest.mark.training
@pytest.mark.ray
@needs
def test_a_sweep_on_ray_gives_the_checkpoints_of_the_same_runs_alone(tmp_path: pathlib.Path) -> None:
    config = TrainConfig("TeleCoop/ViaPointReach-v0", "ppo", {"max_episode_steps": 10}, TINY, eval_freq=1000, eval_episodes=1)
    serial = run_sweep(plan({"tiny": config}, [0, 1], tmp_path / "serial"), Parallelism("serial"))
    on_ray = run_sweep(plan({"tiny": config}, [0, 1], tmp_path / "ray"), Parallelism("ray", workers=2))
    assert [(r["name"], r["seed"]) for r in on_ray] == [("tiny", 0), ("tiny", 1)]
    for alone, remote in zip(serial, on_ray, strict=True):
        assert alone["evaluations"] == remote["evaluations"]
        for a, b in zip(parameters(pathlib.Path(alone["folder"])), parameters(pathlib.Path(remote["folder"])), strict=True):
            np.testing.assert_array_equal(a, b)
    seed_0, seed_1 = (parameters(pathlib.Path(r["folder"])) for r in serial)
    assert any(not np.array_equal(a, b) for a, b in zip(seed_0, seed_1, strict=True))  # the seed matters


def test_a_sweep_plan_is_refused_without_runs_or_with_repeated_seeds() -> None:
    config = TrainConfig("TeleCoop/ViaPointReach-v0", "ppo", {}, TINY)
    with pytest.raises(ValueError, match="at least one"):
        plan({}, [0], pathlib.Path("x"))
    with pytest.raises(ValueError, match="must differ"):
        plan({"tiny": config}, [0, 0], pathlib.Path("x"))
    (run,) = plan({"tiny": config}, [3], pathlib.Path("x"), timesteps=64)
    assert run.config.seed == 3 and run.config.hyperparams["n_timesteps"] == 64 and run.folder == pathlib.Path("x/tiny/seed-3")


@pytest.mark.slow
@needs
def test_the_rl_card_reports_every_operator_on_the_report_seeds(tmp_path: pathlib.Path) -> None:
    """The card's smoke run on ViaPointReach, as an update of a card that holds another
    env: random, scripted, the shipped policies and PPO and SAC from scratch, each with a
    return and a success count on seed 3000, each trained run with its learning curve, the
    file and the plot written; the other env's entry kept, the update recorded."""
    import json

    from benchmarks import rl_card

    other = {"operators": {}, "episode_steps": 1}
    earlier = {**_quick_card_payload(), "command": "earlier", "envs": {"TeleCoop/Other-v0": other}}
    (tmp_path / "rl_card.json").write_text(json.dumps(earlier))
    rl_card.main(["--quick", "--update", "--envs", "TeleCoop/ViaPointReach-v0", "--out", str(tmp_path)])
    record = json.loads((tmp_path / "rl_card.json").read_text())
    assert record["report_seeds"] == "3000-3000" and (tmp_path / "rl_card_viapointreach.png").is_file()
    assert record["envs"]["TeleCoop/Other-v0"] == other and record["command"] == "earlier"
    assert [u["envs"] for u in record["updates"]] == [["TeleCoop/ViaPointReach-v0"]]
    rows = record["envs"]["TeleCoop/ViaPointReach-v0"]["operators"]
    assert {"random", "scripted", "reach-fic", "ppo from scratch", "sac from scratch"} <= set(rows)
    assert all(row["success"]["n"] == 1 and np.isfinite(row["return"]["mean"]) for row in rows.values())
    assert rows["scripted"]["return"]["mean"] > rows["random"]["return"]["mean"]
    assert len(rows["sac from scratch"]["curves"][0]) == 1 + rl_card.EVALUATIONS


def _quick_card_payload() -> dict:
    """What a ``--quick`` card records about its budget and setting."""
    return {"timesteps": 256, "training_seeds": [0], "report_seeds": "3000-3000", "controller": "fic", "delay_s": 0.0}


@needs
def test_the_rl_card_runs_only_the_policies_of_its_via_point_setting() -> None:
    """A haptic-mode policy acts on other spaces: the card (via-point mode) leaves it out."""
    from benchmarks import rl_card

    assert rl_card.shipped_for("TeleCoop/DrillWood-v0") == ["drill-wood-fic"]


@needs
def test_the_rl_card_refuses_to_update_a_card_of_another_budget(tmp_path: pathlib.Path) -> None:
    import json

    from benchmarks import rl_card

    with pytest.raises(SystemExit):  # no card to update
        rl_card.main(["--quick", "--update", "--envs", "TeleCoop/ViaPointReach-v0", "--out", str(tmp_path)])
    (tmp_path / "rl_card.json").write_text(json.dumps({**_quick_card_payload(), "timesteps": 5000, "command": "x", "envs": {}}))
    with pytest.raises(SystemExit):
        rl_card.main(["--quick", "--update", "--envs", "TeleCoop/ViaPointReach-v0", "--out", str(tmp_path)])


@pytest.mark.slow
@pytest.mark.training
@needs
def test_a_run_on_threaded_envs_gives_the_checkpoint_of_subprocess_envs(tmp_path: pathlib.Path) -> None:
    from learned_operators.train import train

    runs = {}
    for vec_env in ("threaded", "subproc"):
        hyperparams = {**TINY, "n_envs": 2, "vec_env": vec_env}
        config = TrainConfig("TeleCoop/ViaPointReach-v0", "ppo", {"max_episode_steps": 10}, hyperparams, eval_freq=1000, eval_episodes=1)
        runs[vec_env] = parameters(train(config, tmp_path / vec_env, progress=False))
    for a, b in zip(runs["threaded"], runs["subproc"], strict=True):
        np.testing.assert_array_equal(a, b)
    auto = TrainConfig("TeleCoop/DrillWood-v0", "ppo", {"action_mode": "haptic"}, {**TINY, "n_envs": 2})
    assert auto.vec_env == "subproc" and TrainConfig("TeleCoop/DrillWood-v0", "ppo", {}, TINY).vec_env == "threaded"
    with pytest.raises(ValueError, match="unknown vec_env 'gpu'"):
        TrainConfig("TeleCoop/DrillWood-v0", "ppo", {}, {**TINY, "vec_env": "gpu"})


@pytest.mark.slow
@pytest.mark.training
@pytest.mark.ray
def test_a_run_on_ray_actors_gives_the_checkpoint_of_subprocess_envs(tmp_path: pathlib.Path) -> None:
    """``vec_env="ray"``: each training env in a Ray actor (here a local Ray of 2 CPUs,
    started for the run and shut down with it) gives the run on ``SubprocVecEnv`` to the bit."""
    pytest.importorskip("ray")
    import ray

    from learned_operators.train import train

    runs = {}
    for vec_env in ("ray", "subproc"):
        hyperparams = {**TINY, "n_envs": 2, "vec_env": vec_env}
        config = TrainConfig("TeleCoop/ViaPointReach-v0", "ppo", {"max_episode_steps": 10}, hyperparams, eval_freq=1000, eval_episodes=1)
        runs[vec_env] = parameters(train(config, tmp_path / vec_env, progress=False))
        assert not ray.is_initialized()
    for a, b in zip(runs["ray"], runs["subproc"], strict=True):
        np.testing.assert_array_equal(a, b)
