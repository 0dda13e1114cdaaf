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


def test_a_baseline_is_recorded_on_the_report_seeds_and_the_report_tabulates_it_before_the_runs(tmp_path: pathlib.Path) -> None:
    from benchmarks.report.other_benchmarks import rl_card_runs_table

    path = rl_card_run.main(["--env", "TeleCoop/ViaPointReach-v1", "--baseline", "scripted", "--episodes", "1", "--out", str(tmp_path)])
    baseline = json.loads(path.read_text())
    assert path.name == "viapointreach-v1-fic-scripted.json" and baseline["report"][0]["seed"] == 3000
    stage = {"episodes": 3, "diverged": 0, "peak_flange_force_n": {"median": 1.0, "max": 2.5},
             "peak_commanded_force_n": {"median": 3.0, "max": 7.25}}  # fmt: skip
    run = {
        "config": {"env_id": "TeleCoop/ViaPointReach-v1", "algo": "ppo", "seed": 1, "env_kwargs": {"controller": "fic"},
                   "hyperparams": {"n_timesteps": 1_000_000}},
        "wall_s": 7200.0, "training": {"episodes": 5000, "diverged": 2, "by_stage": [stage]},
        "curve": [{"timesteps": 0, "success_rate": 0.0, "mean_return": -80.0},
                  {"timesteps": 50_000, "success_rate": 0.2, "mean_return": -60.0},
                  {"timesteps": 100_000, "success_rate": 0.0, "mean_return": -40.0}],
        "report": [{"return": -50.0, "success": True}, {"return": -70.0, "success": False}],
    }  # fmt: skip
    table = rl_card_runs_table([run, baseline])
    (first, second) = table.rows
    assert first[2] == "scripted" and second[2] == "ppo seed 1" and second[3] == "1,000,000"
    assert second[5].startswith("1/2") and second[6] == "-60.0 (50,000)"  # the best by success first, then return
    assert second[7] == "2 of 5000" and second[8] == "2.5 / 7.2" and second[9] == "2.00" and second[10] == "139"


def test_an_ablation_variant_changes_only_what_it_names_and_is_tabulated_by_variant() -> None:
    from benchmarks.report.other_benchmarks import rl_ablation_table

    card = rl_card_run.card_config("TeleCoop/ViaPointReach-v1", "ppo", "fic", 0, 100_000)
    held = rl_card_run.card_config("TeleCoop/ViaPointReach-v1", "ppo", "fic", 0, 100_000, "held-5")
    sparse = rl_card_run.card_config("TeleCoop/ViaPointReach-v1", "ppo", "fic", 0, 100_000, "sparse")
    assert held.hyperparams == {**card.hyperparams, "decision_interval": 5, "n_timesteps": 20_000}  # decisions of 5 env steps
    assert held.env_kwargs == card.env_kwargs and held.eval_freq == card.eval_freq // 5
    assert sparse.env_kwargs == {"controller": "fic", "reward_type": "sparse"} and sparse.hyperparams == card.hyperparams
    delta = rl_card_run.card_config("TeleCoop/ViaPointReach-v1", "ppo", "fic", 0, 100_000, "delta")
    assert delta.env_kwargs == {"controller": "fic", "target_mode": "delta"} and delta.hyperparams == card.hyperparams
    squashed = rl_card_run.card_config("TeleCoop/ViaPointReach-v1", "ppo", "fic", 0, 100_000, "squashed")
    assert squashed.hyperparams == {**card.hyperparams, "use_sde": True, "sde_sample_freq": 4, "policy_kwargs": {"squash_output": True}}
    placing = rl_card_run.card_config("TeleCoop/ViaPointReach-v1", "ppo", "fic", 0, 100_000, "placing")
    assert placing.env_kwargs == {"controller": "fic", "placing_weight": 10.0} and placing.hyperparams == card.hyperparams
    assert "placing_weight" not in rl_card_run.VARIANTS["placing"].get("action_kwargs", {})  # reported on the v1 reward
    setpoint = rl_card_run.card_config("TeleCoop/ViaPointReach-v1", "ppo", "fic", 0, 100_000, "setpoint-cost")
    assert setpoint.env_kwargs == {"controller": "fic", "setpoint_cost_weight": 1.0}
    assert "action_kwargs" not in rl_card_run.VARIANTS["setpoint-cost"]
    quiet = rl_card_run.card_config("TeleCoop/ViaPointReach-v1", "ppo", "fic", 0, 100_000, "quiet")
    assert quiet.hyperparams == {**card.hyperparams, "policy_kwargs": {"log_std_init": -2.0}} and quiet.env_kwargs == card.env_kwargs
    for name, change in rl_card_run.VARIANTS.items():  # a report keeps what the actions mean, nothing else of the training env
        assert change.get("action_kwargs", {}).items() <= change.get("env_kwargs", {}).items(), name
    assert "reward_type" not in rl_card_run.VARIANTS["sparse"].get("action_kwargs", {})
    her = rl_card_run.card_config("TeleCoop/ViaPointReach-v1", "sac", "fic", 0, 30_000, "her")
    assert her.goal_reward == "sparse" and her.hyperparams["replay_buffer_class"] == "HerReplayBuffer" and her.env_kwargs == card.env_kwargs
    with pytest.raises(ValueError, match="off-policy"):
        rl_card_run.card_config("TeleCoop/ViaPointReach-v1", "ppo", "fic", 0, 30_000, "her")
    assert rl_card_run.run_name("TeleCoop/ViaPointReach-v1", "fic", "ppo", 1, "sparse") == "viapointreach-v1-fic-ppo-seed1-sparse"

    def record(variant: str, seed: int, returns: list[float]) -> dict[str, object]:
        config = rl_card_run.card_config("TeleCoop/ViaPointReach-v1", "ppo", "fic", seed, 100_000, variant)
        return {"config": {"env_id": config.env_id, "algo": "ppo", "seed": seed, "hyperparams": config.hyperparams},
                "variant": variant, "env_steps_per_s": 100.0, "curve": [{"mean_return": -80.0}, {"mean_return": -50.0 - seed}],
                "report": [{"return": r, "success": r > -30.0} for r in returns]}  # fmt: skip

    table = rl_ablation_table([record("sparse", 0, [-90.0]), record("card", 0, [-40.0, -20.0]), record("card", 1, [-50.0, -50.0])])
    (card_row, sparse_row) = table.rows
    assert card_row[2] == "card" and card_row[4] == "0, 1" and card_row[5].startswith("-40.0")  # seed means -30 and -50
    assert card_row[6].startswith("1/4") and card_row[7] == "-50.5" and sparse_row[2] == "sparse"


def _card_record(env_id: str, seed: int, returns: list[float], controller: str = "fic", variant: str = "card") -> dict:
    curve = [{"timesteps": 5 * k, "success_rate": 0.0, "mean_return": r} for k, r in enumerate(returns)]
    config = {"env_id": env_id, "algo": "ppo", "seed": seed, "env_kwargs": {"controller": controller}, "hyperparams": {}}
    return {"config": config, "variant": variant, "decision_interval": 2, "curve": curve}


def test_the_learning_curves_average_each_lines_seeds_over_env_steps_with_the_baselines_as_levels(tmp_path: pathlib.Path) -> None:
    from benchmarks import rl_card_curves

    reach, drill = "TeleCoop/ViaPointReach-v1", "TeleCoop/DrillWood-v1"
    records = [
        _card_record(reach, 0, [-80.0, -70.0, -60.0]), _card_record(reach, 1, [-80.0, -50.0, -40.0]),
        _card_record(reach, 0, [-80.0, -75.0, -75.0], controller="ic"), _card_record(drill, 0, [1.0, 2.0, 3.0]),
        {"env_id": reach, "operator": "scripted", "controller": "fic", "report": [{"return": -20.0}, {"return": -30.0}]},
    ]  # fmt: skip
    groups = rl_card_curves.curve_groups(records)
    assert sorted(groups) == [drill, reach] and sorted(groups[reach]) == [("ppo", "fic", "card"), ("ppo", "ic", "card")]
    steps, mean, low, high = rl_card_curves.seed_curve(groups[reach][("ppo", "fic", "card")])
    np.testing.assert_array_equal(steps, [0.0, 10.0, 20.0])  # decisions of 2 env steps each
    np.testing.assert_array_equal(mean, [-80.0, -60.0, -50.0])
    assert low[1] == -70.0 and high[1] == -50.0  # the band stays within the seeds' values
    assert rl_card_curves.baseline_returns(records, reach, "fic") == {"scripted": -25.0}
    assert rl_card_curves.baseline_returns(records, reach, "ic") == {}
    assert rl_card_curves.plot(records, tmp_path / "curves.png") == tmp_path / "curves.png" and (tmp_path / "curves.png").stat().st_size
    assert rl_card_curves.plot(records[-1:], tmp_path / "none.png") is None and not (tmp_path / "none.png").exists()


def test_the_cards_plan_lists_each_missing_record_once_and_prices_its_training_at_the_measured_speed() -> None:
    from benchmarks import rl_card_plan

    plan = rl_card_plan.card_plan()
    assert len(plan) == len(set(plan)) == 22 + 21 + 12 + 12  # baselines for 11 env-controller pairs; PPO, SAC, PPO under IC and OSC
    reach = "TeleCoop/ViaPointReach-v1"
    run = {"config": {"env_id": reach, "algo": "ppo", "seed": 0, "env_kwargs": {"controller": "fic"},
                      "hyperparams": {"n_timesteps": 1_000_000}}, "env_steps": 1_000_000, "env_steps_per_s": 100.0}  # fmt: skip
    short = {**run, "env_steps": 100_000}  # another budget: not the card's run
    variant = {**run, "variant": "held-5"}
    baseline = {"env_id": reach, "controller": "fic", "operator": "scripted"}
    todo = rl_card_plan.missing([run, short, variant, baseline])
    assert len(todo) == len(plan) - 2
    assert (
        rl_card_plan.PlannedRun(reach, "fic", "ppo", 1, 1_000_000) in todo
        and rl_card_plan.PlannedRun(reach, "fic", "ppo", 0, 1_000_000) not in todo
    )
    ppo_left = sum(r.algo == "ppo" for r in todo)
    sac_left = sum(r.algo == "sac" for r in todo)
    expected = (ppo_left * 1_000_000 / 100.0 + sac_left * 300_000 / rl_card_plan.NOMINAL_STEPS_PER_S["sac"]) / 3600.0
    assert rl_card_plan.core_hours(todo, [run]) == pytest.approx(expected)
    assert todo[0].command == f"python -m benchmarks.rl_card_run --env {reach} --controller fic --baseline random"
    assert "--algo ppo --seed 1 --timesteps 1000000" in rl_card_plan.PlannedRun(reach, "fic", "ppo", 1, 1_000_000).command
