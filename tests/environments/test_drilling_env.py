"""The drilling envs: scripted drilling in each material, hole state, Exp. 1 ordering."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from benchmarks.drilling_exp1 import ENV_KWARGS as EXP1_KWARGS
from benchmarks.drilling_exp1 import summarise as summarise_exp1
from benchmarks.drilling_runs import run_drilling_episode
from scripted_operators.drilling_operator import DrillingCommand, DrillingOperator
from telecoop_envs import DrillingEnv, unwrap
from telecoop_envs.physics.drilling_model import H_AXIS, H_DEPTH, H_ENTRY, N_HOLE_COLUMNS, Hole
from telecoop_envs.physics.workpiece import HoleMarkers


@pytest.mark.parametrize(
    ("env_id", "depth"), [("TeleCoop/DrillWood-v0", 0.01), ("TeleCoop/DrillPLA-v0", 0.01), ("TeleCoop/DrillCarton-v0", 0.003)]
)
def test_scripted_operator_drills_a_hole_under_fic(env_id: str, depth: float) -> None:
    record = run_drilling_episode(env_id, "fic", seed=0, env_kwargs={"targets": (3,), "target_depth": depth})
    assert record.failure is None
    assert record.success, f"holes {record.holes}"
    (hole_depth, error_x, error_y) = record.holes[0]
    assert hole_depth >= depth
    assert np.hypot(error_x, error_y) <= 0.002


def _drill_until_hole(env, steps: int = 200):
    operator = DrillingOperator(env)
    obs, _ = env.reset(seed=1)
    for _ in range(steps):
        obs, *_ = env.step(operator.act(obs))
        drilling = unwrap(env, DrillingEnv).drilling
        if drilling.hole_count and drilling.holes[0].depth > 0.002:
            return obs
    raise AssertionError("no hole drilled")


def test_hole_state_survives_set_state_and_is_restored_from_a_snapshot() -> None:
    env = gym.make("TeleCoop/DrillWood-v0")
    task = unwrap(env, DrillingEnv)
    obs = _drill_until_hole(env)
    snapshot = task.get_state()
    holes = task.drilling.holes
    layout = task.observation_layout
    # set_state without a task state keeps the holes
    task.set_state(snapshot.qpos, snapshot.qvel)
    assert task.drilling.holes[0].depth == holes[0].depth
    # a reset wipes them, the snapshot brings them back
    env.reset(seed=2)
    assert task.drilling.hole_count == 0
    task.set_state(snapshot.qpos, snapshot.qvel, snapshot.task)
    restored = task.drilling.holes
    assert len(restored) == len(holes)
    np.testing.assert_array_equal(restored[0].entry, holes[0].entry)
    assert restored[0].depth == holes[0].depth
    observation = task._observation()
    assert layout.get(observation, "hole_depth")[0] == pytest.approx(layout.get(obs, "hole_depth")[0])
    # the hole is rendered: its marker is visible and reaches the hole's bottom
    marker = task.model.site("workpiece/hole0").id
    assert task.model.site_rgba[marker][3] == 1.0
    bottom = task.model.site_pos[marker] + task.model.site_size[marker][1] * holes[0].axis
    np.testing.assert_allclose(bottom, holes[0].entry + holes[0].depth * holes[0].axis, atol=1e-12)
    env.close()


def test_hole_markers_grow_with_depth_and_hide_when_unused() -> None:
    env = gym.make("TeleCoop/DrillWood-v0")
    task = unwrap(env, DrillingEnv)
    axis = np.array([0.0, 0.0, -1.0])
    holes = [Hole(entry=np.array([0.0, 0.03, 0.025]), axis=axis, depth=d, through=False) for d in (0.002, 0.008)]
    rows = np.zeros((2, N_HOLE_COLUMNS))
    for row, hole in zip(rows, holes, strict=True):
        row[H_ENTRY : H_ENTRY + 3], row[H_AXIS : H_AXIS + 3], row[H_DEPTH] = hole.entry, hole.axis, hole.depth
    markers = HoleMarkers(task.model, 3, bit_radius=0.0016)
    sites = markers.sites
    markers.show(rows)
    lengths = [2.0 * task.model.site_size[s][1] for s in sites[:2]]
    assert lengths[1] - lengths[0] == pytest.approx(0.006, abs=1e-12)  # one marker per hole, as deep as it
    for site, hole in zip(sites[:2], holes, strict=True):
        bottom = task.model.site_pos[site] + task.model.site_size[site][1] * axis
        np.testing.assert_allclose(bottom, hole.entry + hole.depth * axis, atol=1e-12)
    assert task.model.site_rgba[sites[2]][3] == 0.0  # no third hole: hidden
    # only changed markers are rewritten, and every change is: a deeper hole grows, a hole gone hides
    rows[0, H_DEPTH] = 0.004
    markers.show(rows)
    assert 2.0 * task.model.site_size[sites[0]][1] - lengths[0] == pytest.approx(0.002, abs=1e-12)
    markers.show(rows[:1])
    assert task.model.site_rgba[sites[1]][3] == 0.0
    markers.show(rows)
    assert task.model.site_rgba[sites[1]][3] == 1.0
    with pytest.raises(ValueError, match="markers"):
        markers.show(np.zeros((4, N_HOLE_COLUMNS)))
    env.close()


@pytest.mark.slow
def test_exp1_fic_drills_deeper_and_pushes_harder_than_ic() -> None:
    command = DrillingCommand(hold_time=3.0)
    fic = summarise_exp1(run_drilling_episode("TeleCoop/DrillWood-v0", "fic", 0, EXP1_KWARGS, command))
    ic = summarise_exp1(run_drilling_episode("TeleCoop/DrillWood-v0", "ic", 0, EXP1_KWARGS, command))
    assert fic["depth_reached_mm"] > ic["depth_reached_mm"] + 3.0
    assert fic["peak_thrust_N"] > 2.0 * ic["peak_thrust_N"]


@pytest.mark.slow
def test_the_drilled_workpiece_feels_the_drill() -> None:
    """Secured by the pad, the free workpiece takes the reaction: the drilling model pushes it
    down with the thrust it pushes the bit back with (equal and opposite wrenches)."""
    env = gym.make("TeleCoop/DrillWood-v0")
    _drill_until_hole(env)
    task = unwrap(env, DrillingEnv)
    thrust = task.drilling.step_statistics["mean_thrust"]
    assert thrust > 1.0
    wrench = task.data.xfrc_applied[task.workpiece_body, :3]
    assert wrench[2] == pytest.approx(-thrust, rel=0.3)
    env.close()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"material": "steel"}, "unknown material 'steel'"),
        ({"fixture": "vice"}, "unknown fixture 'vice'"),
        ({"targets": 0}, "targets must be between 1 and 6"),
        ({"targets": (9,)}, "targets must index the 6-point hole pattern"),
        ({"target_depth": 0.1}, "exceeds what the bit can drill"),
        ({"lateral_tolerance": -1.0}, "lateral_tolerance must be > 0"),
        ({"spindle_speed_rpm": 40_000}, "spindle_speed_rpm must be in"),
    ],
)
def test_bad_drilling_kwargs_raise(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        gym.make("TeleCoop/DrillWood-v0", **kwargs)
