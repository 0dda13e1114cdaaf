"""The reach-miss diagnosis tells an operator's miss (set-point off the target) from the arm's."""

from __future__ import annotations

import json

import pytest

from benchmarks import reach_miss


def test_the_scripted_operators_set_points_sit_on_the_targets_and_randoms_do_not(tmp_path) -> None:
    path = reach_miss.main(["--operators", "scripted", "random", "pointing_reach", "--episodes", "1", "--out", str(tmp_path)])
    scripted, random, pointing = (reach_miss.ReachMiss(**row) for row in json.loads(path.read_text())["operators"])
    # the scripted operator places each set-point on its target, and the TCP arrives before the switch
    assert scripted.setpoint_error_before_switch_mm < 1.0
    assert scripted.tcp_error_before_switch_mm < 10.0 < scripted.tcp_error_mm
    assert scripted.position_actions_at_bound == scripted.rotation_actions_at_bound == 0.0
    # uniform random set-points land anywhere in the workspace box, tens of cm from a target
    assert random.setpoint_error_mm > 100.0 and random.tcp_error_before_switch_mm > 50.0
    assert (scripted.successes, random.successes) == (1, 0)
    # the pointing operator asks for points 0.3 m past its targets (less where the box clips them)
    assert 150.0 < pointing.setpoint_error_before_switch_mm <= 300.0 + 1e-6
    assert "python -m benchmarks.reach_miss" in json.loads(path.read_text())["command"]


def test_only_a_via_point_reach_version_is_measured() -> None:
    with pytest.raises(ValueError, match="not a ViaPointReach"):
        reach_miss.measure("TeleCoop/DrillWood-v1", "fic", "scripted", 1)
    with pytest.raises(ValueError, match="action mode"):
        reach_miss.measure("TeleCoop/ViaPointReach-v1", "fic", "scripted", 1, env_kwargs={"action_mode": "haptic"})
