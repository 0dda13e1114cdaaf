"""Behaviour that plausible one-line bugs would change, pinned down on purpose-built states:
the held-brick person's slip is once per episode; the divergence detector watches both
directions of a joint's speed; the OSC's eigenvalue threshold is relative; robosuite's
null-space damping is ``2 sqrt(k_p)``; the crossover human's lead leads and it waits a round
trip before pushing again; the seed sets never overlap; the drilling target captures holes
within three tolerances and reads the hole, not the tip, once the hole exists."""

from __future__ import annotations

import itertools
import math

import gymnasium as gym
import numpy as np
import pytest

from controllers import ControllerParams, TaskReference, TorqueLimits, make_controller
from controllers.linalg import thresholded_inverse
from controllers.operational_space import ROBOSUITE_NULL_KP
from controllers.robot_model import PandaModel
from learned_operators.seeds import DEMONSTRATION_SEED, REPORT_SEED, SELECTION_SEED, UNSEEN_SEED
from scripted_operators import CrossoverDrillingOperator, CrossoverParams
from telecoop_envs import unwrap
from telecoop_envs.core.divergence import SOUND, TOO_FAST, fault_kernel
from telecoop_envs.physics.coworkers.hand_drill import PL_FALL, PL_HOLD, PL_RISE, PL_SLIP_AT, PUSH, S_PHASE, S_PHASE_TIME, S_SLIPPED
from telecoop_envs.physics.drilling_model import H_AXIS, H_DEPTH, H_ENTRY, S_HOLE_COUNT
from telecoop_envs.tasks.drilling import CAPTURE_FACTOR, DrillingEnv
from telecoop_envs.tasks.human_held_drill import HumanHeldDrillEnv


@pytest.mark.parametrize("slipped", [False, True])
def test_the_held_brick_person_slips_once_per_episode(slipped: bool) -> None:
    """A push past its drawn slip time: the person slips (withdraws) if it has not slipped
    yet this episode, and pushes on if it has."""
    env = gym.make("TeleCoop/HumanHeldDrill-v0")
    env.reset(seed=0)
    task = unwrap(env, HumanHeldDrillEnv)
    aim, axis = task._aim()
    task.coworker.engage(aim, axis, np.diag([1.0, -1.0, -1.0]))
    plan, state, stats, spindle, delay, seen = task.coworker.snapshot()
    duration = plan[PL_RISE] + plan[PL_HOLD] + plan[PL_FALL]
    state[S_PHASE], state[S_PHASE_TIME], state[S_SLIPPED] = PUSH, (plan[PL_SLIP_AT] + 0.05) * duration, float(slipped)
    task.coworker.restore((plan, state, stats, spindle, delay, seen))
    task._simulate(5)
    assert task.coworker.phase == ("push" if slipped else "withdraw")
    env.close()


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_the_divergence_detector_catches_a_joint_spinning_either_way(sign: float) -> None:
    limits = np.full(7, 2.0)  # rad/s
    qvel = np.zeros(7)
    found = np.zeros(2, dtype=np.int64)
    none = np.zeros(0, dtype=np.int64)
    args = (np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64), none, np.zeros(7))
    qvel[4] = sign * 1.9
    fault_kernel(*args, qvel, np.arange(7), limits, found)
    assert found[0] == SOUND
    qvel[4] = sign * 2.1
    fault_kernel(*args, qvel, np.arange(7), limits, found)
    assert (found[0], found[1]) == (TOO_FAST, 4)


def test_the_osc_eigenvalue_threshold_is_relative_to_the_largest() -> None:
    """A well-conditioned matrix of tiny eigenvalues (1e-9 to 1e-8) keeps every direction:
    the threshold scales with the largest eigenvalue, so an absolute 1e-6 would drop all."""
    rng = np.random.default_rng(1)
    u = np.linalg.qr(rng.normal(size=(6, 6)))[0]
    A = u @ np.diag(np.linspace(1e-9, 1e-8, 6)) @ u.T
    out, V = np.empty((6, 6)), np.empty((6, 6))
    assert thresholded_inverse(A.copy(), V, out, 6, 1e-6) == 0
    np.testing.assert_allclose(out @ A, np.eye(6), atol=1e-6)


def test_robosuites_null_space_torque_is_critically_damped_times_the_mass() -> None:
    """Tool on its set-point and still, the joints moving in the null space only: the
    torque is ``F_ND + N^T M (k (q0 - q) - 2 sqrt(k) qdot)``, ``k = 10`` 1/s^2, with the
    dynamically consistent ``N^T = I - J^T Lambda J M^-1``."""
    model = PandaModel("dremel")
    q = np.array([0.2, -0.6, 0.1, -2.2, 0.15, 1.7, 0.6])
    J, M = model.jacobian(q), model.mass_matrix(q)[:7, :7]
    Lambda = np.linalg.inv(J @ np.linalg.solve(M, J.T))
    projector_t = np.eye(7) - J.T @ Lambda @ J @ np.linalg.inv(M)  # N^T
    dq = (np.eye(7) - np.linalg.pinv(J) @ J) @ np.array([0.3, -0.2, 0.1, 0.2, -0.3, 0.1, 0.2])  # J dq = 0
    state = model.robot_state(q, dq)
    reference = TaskReference.zeros(1)
    reference.position[0] = state.site_pos[0]
    reference.rotation[0] = state.site_mat[0].reshape(3, 3)
    params = ControllerParams(limits=TorqueLimits(torque=(1e6,) * 7, rate=1e12))
    controller = make_controller("osc_robosuite", params, tools=["dremel"])
    controller.reset(np.zeros((1, 7)))
    torque = controller.compute(state, reference)[0]
    posture = ControllerParams().null_space.posture
    k = ROBOSUITE_NULL_KP
    expected = state.bias[:7] + projector_t @ M @ (k * (np.asarray(posture) - q) - 2.0 * math.sqrt(k) * dq)
    np.testing.assert_allclose(torque, expected, rtol=1e-7, atol=1e-7)


def _crossover(params: CrossoverParams) -> tuple[gym.Env, CrossoverDrillingOperator]:
    env = gym.make("TeleCoop/DrillWood-v0", action_mode="haptic", frame_skip=10, targets=(2,), delay=0.25, bandwidth=100.0)
    operator = CrossoverDrillingOperator(env, params=params)
    operator.reset()
    return env, operator


def test_the_crossover_humans_lead_leads_and_its_lag_lags() -> None:
    """On a growing seen error (a ramp), the lead ``T_L s + 1`` answers ahead of the error
    by ``T_L`` times its slope; the lag ``1 / (T_I s + 1)`` answers behind it."""
    slope = 0.01  # m/s
    for params, ahead in ((CrossoverParams(lead_time=0.5), True), (CrossoverParams(lag_time=0.5), False)):
        env, operator = _crossover(params)
        for k in range(1, 200):
            error = np.array([slope * k * operator._dt, 0.0, 0.0])
            out = operator._lead_lag(error)
        if ahead:
            assert out[0] == pytest.approx(error[0] + 0.5 * slope, rel=1e-6)
        else:
            assert out[0] < error[0] - 0.4 * slope
        env.close()


def test_the_crossover_human_pushes_again_only_once_its_last_push_could_be_seen() -> None:
    env, operator = _crossover(CrossoverParams())
    operator._pushed_at = 2.0
    wait = operator.reaction_time + operator._latency
    assert operator._latency >= 0.5  # the channel's round trip at 0.25 s each way
    operator._time = 2.0 + wait - 0.01
    assert not operator._may_push()
    operator._time = 2.0 + wait + 0.01
    assert operator._may_push()
    env.close()


def test_the_seed_sets_never_overlap() -> None:
    """Each set has a thousand seeds before the next begins (the largest run uses 24
    seeds per cell, the longest demonstration 40 episodes per variant)."""
    starts = sorted([SELECTION_SEED, REPORT_SEED, UNSEEN_SEED, DEMONSTRATION_SEED])
    assert len(set(starts)) == 4
    assert all(b - a >= 1000 for a, b in itertools.pairwise(starts))
    assert starts[0] >= 1000  # training envs start at the run's seed (0...)


def _drilling_task_with_a_hole(offset: float) -> DrillingEnv:
    """DrillWood at reset with one 5 mm hole at ``offset`` lateral tolerances from the first
    target along x, the bit held far away."""
    env = gym.make("TeleCoop/DrillWood-v0")
    env.reset(seed=0)
    task = unwrap(env, DrillingEnv)
    snapshot = task.drilling.snapshot()
    x, y = task._target_xy()
    snapshot.holes[0, H_ENTRY : H_ENTRY + 3] = (x + offset * task.lateral_tolerance, y, task.drilling.top_height)
    snapshot.holes[0, H_AXIS : H_AXIS + 3] = (0.0, 0.0, -1.0)
    snapshot.holes[0, H_DEPTH] = 0.005
    snapshot.state[S_HOLE_COUNT] = 1
    task.drilling.restore(snapshot)
    return task


@pytest.mark.parametrize("offset", [0.5, 2.9, 3.1])
def test_the_drilling_target_captures_holes_within_three_tolerances_and_reads_the_hole(offset: float) -> None:
    assert CAPTURE_FACTOR == 3.0
    task = _drilling_task_with_a_hole(offset)
    hole = task.target_hole()
    error_x, _ = task.hole_position_error()
    tip_x = float(task._tip_local()[0] - task._target_xy()[0])
    if offset < CAPTURE_FACTOR:
        assert hole is not None and hole.depth == 0.005
        assert error_x == pytest.approx(offset * task.lateral_tolerance, abs=1e-12)  # the hole's, not the tip's
        assert abs(tip_x - error_x) > 1e-3
    else:
        assert hole is None
        assert error_x == pytest.approx(tip_x, abs=1e-12)  # no hole yet: the tip is what there is
    task.close()
