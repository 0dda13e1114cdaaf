"""One run of the RL card at its real budget: the training episodes' safety log, its
summary by stage of the budget, and the committed record of a run."""

from __future__ import annotations

import importlib.util
import json
import pathlib

import numpy as np
import pytest

from benchmarks import rl_card_run
from learned_operators.callbacks import peak_arm_force

needs = pytest.mark.skipif(importlib.util.find_spec("stable_baselines3") is None, reason="the train extra is not installed")


def test_the_peak_arm_force_is_the_larger_arms_force_leaving_out_a_diverged_steps_nan() -> None:
    info = {"left": {"flange_wrench": np.array([3.0, 4.0, 0.0, 9.0, 9.0, 9.0])}, "right": {"flange_wrench": np.full(6, np.nan)}}
    assert peak_arm_force(info, "flange_wrench") == 5.0  # the torque part is not a force
    assert peak_arm_force(info, "commanded_wrench") == 0.0
    assert peak_arm_force({"left": {"flange_wrench": np.full(6, np.inf)}}, "flange_wrench") == 0.0


def test_the_training_safety_is_summarised_by_stage_of_the_budget() -> None:
    episodes = [
        {"timesteps": t, "diverged": d, "peak_flange_force_n": f, "peak_commanded_force_n": 2 * f}
        for t, d, f in [(100, False, 1.0), (250, False, 3.0), (500, True, 40.0), (1000, False, 2.0)]
    ]
    stages = rl_card_run.safety_by_stage(episodes, 1000, stages=4)
    assert [s["until"] for s in stages] == [250, 500, 750, 1000]
    assert [s["episodes"] for s in stages] == [2, 1, 0, 1] and [s["diverged"] for s in stages] == [0, 1, 0, 0]
    assert stages[0]["peak_flange_force_n"] == {"median": 2.0, "max": 3.0}
    assert stages[1]["peak_commanded_force_n"] == {"median": 80.0, "max": 80.0}
    assert stages[2]["peak_flange_force_n"] is None


@pytest.mark.slow
@pytest.mark.training
@needs
def test_a_card_run_records_its_curve_its_training_safety_and_its_report_episodes(
    tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(rl_card_run, "CURVE_POINTS", 2)
    monkeypatch.setattr(rl_card_run, "CURVE_EPISODES", 1)
    path = rl_card_run.main([
        "--env", "TeleCoop/ViaPointReach-v1", "--algo", "ppo", "--controller", "ic", "--seed", "4", "--timesteps", "400",
        "--episodes", "2", "--runs", str(tmp_path / "runs"), "--out", str(tmp_path / "out"),
    ])  # fmt: skip
    assert path == tmp_path / "out" / "viapointreach-v1-ic-ppo-seed4.json"
    record = json.loads(path.read_text())
    assert record["config"]["env_kwargs"] == {"controller": "ic"} and record["config"]["seed"] == 4
    assert record["curve"][0]["timesteps"] == 0 and len(record["curve"]) >= 3
    assert record["training"]["episodes"] == 2 and record["training"]["diverged"] == 0  # 400 steps of 200-step episodes
    assert all(stage["peak_commanded_force_n"]["max"] > 0 for stage in record["training"]["by_stage"] if stage["episodes"])
    assert [episode["seed"] for episode in record["report"]] == [3000, 3001] and record["report_seeds"] == "3000-3001"
    assert "--controller ic --seed 4 --timesteps 400" in record["command"]
