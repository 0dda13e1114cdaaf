"""Rotation helpers and the synchronous cubic via-point paths."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.so3 import matrix_to_rotvec, orientation_error, rotvec_to_matrix
from controllers.trajectory import TrajectoryLimits, ViaPointTrajectory


def test_exp_log_round_trip_including_near_pi() -> None:
    rng = np.random.default_rng(3)
    for angle in [0.0, 1e-12, 1e-6, 0.3, 1.5, 2.9, 3.05, np.pi - 1e-6]:
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R = rotvec_to_matrix(axis * angle)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(rotvec_to_matrix(matrix_to_rotvec(R)), R, atol=1e-9)
    Ra, Rb = rotvec_to_matrix([0.1, -0.2, 0.3]), rotvec_to_matrix([0.4, 0.1, -0.2])
    np.testing.assert_allclose(rotvec_to_matrix(orientation_error(Ra, Rb)) @ Rb, Ra, atol=1e-12)


def test_cubic_path_endpoints_velocity_and_synchrony() -> None:
    limits = TrajectoryLimits(max_speed=0.2, max_angular_speed=1.0, min_duration=0.1)
    traj = ViaPointTrajectory(2, limits)
    start_rot = np.stack([np.eye(3), rotvec_to_matrix([0.0, 0.0, 0.5])])
    traj.reset(0.0, np.zeros((2, 3)), start_rot)
    goal_pos = np.array([[0.1, 0.0, 0.0], [0.0, 0.3, 0.0]])
    goal_rot = np.stack([rotvec_to_matrix([0.2, 0.0, 0.0]), start_rot[1]])
    duration = traj.set_via_points(1.0, goal_pos, goal_rot)
    assert duration == pytest.approx(1.5 * 0.3 / 0.2)  # set by the longer move, shared by both arms
    ref = traj.evaluate(1.0)
    np.testing.assert_allclose(ref.position, 0.0, atol=1e-15)
    np.testing.assert_allclose(ref.twist, 0.0, atol=1e-15)
    mid = traj.evaluate(1.0 + duration / 2)
    np.testing.assert_allclose(mid.position, goal_pos / 2, atol=1e-12)
    # Peak speed of the cubic is 1.5 d / T, along the straight line.
    np.testing.assert_allclose(mid.twist[1, :3], [0.0, 0.2, 0.0], atol=1e-12)
    np.testing.assert_allclose(matrix_to_rotvec(mid.rotation[0]), [0.1, 0.0, 0.0], atol=1e-12)
    end = traj.evaluate(1.0 + duration + 0.5)
    np.testing.assert_allclose(end.position, goal_pos, atol=1e-12)
    np.testing.assert_allclose(end.rotation, goal_rot, atol=1e-12)
    np.testing.assert_allclose(end.twist, 0.0, atol=1e-15)


def test_unchanged_set_point_does_not_restart_the_path() -> None:
    traj = ViaPointTrajectory(1)
    traj.reset(0.0, np.zeros((1, 3)), np.eye(3)[None])
    goal = np.array([[0.2, 0.0, 0.0]])
    duration = traj.set_via_points(0.0, goal, np.eye(3)[None])
    halfway = traj.evaluate(duration / 2).position.copy()
    traj.set_via_points(duration / 2, goal, np.eye(3)[None])
    np.testing.assert_allclose(traj.evaluate(duration / 2).position, halfway)
    np.testing.assert_allclose(traj.evaluate(duration).position, goal, atol=1e-12)


def test_trajectory_limits_validate() -> None:
    with pytest.raises(ValueError, match="max_speed"):
        TrajectoryLimits(max_speed=0.0)


def test_interrupting_a_path_keeps_pose_and_velocity_continuous() -> None:
    traj = ViaPointTrajectory(1)
    traj.reset(0.0, np.zeros((1, 3)), np.eye(3)[None])
    traj.set_via_points(0.0, np.array([[0.3, 0.0, 0.0]]), rotvec_to_matrix([0.0, 0.0, 0.8])[None])
    before = traj.evaluate(0.7)
    position, rotation, twist = before.position.copy(), before.rotation.copy(), before.twist.copy()
    assert np.linalg.norm(twist[0, :3]) > 0.05  # it is moving when interrupted
    duration = traj.set_via_points(0.7, np.array([[0.1, 0.2, 0.0]]), rotvec_to_matrix([0.3, 0.0, 0.0])[None])
    after = traj.evaluate(0.7)
    np.testing.assert_allclose(after.position, position, atol=1e-12)
    np.testing.assert_allclose(after.rotation, rotation, atol=1e-12)
    np.testing.assert_allclose(after.twist, twist, atol=1e-12)
    end = traj.evaluate(0.7 + duration)
    np.testing.assert_allclose(end.position, [[0.1, 0.2, 0.0]], atol=1e-12)
    np.testing.assert_allclose(end.rotation[0], rotvec_to_matrix([0.3, 0.0, 0.0]), atol=1e-12)
    np.testing.assert_allclose(end.twist, 0.0, atol=1e-12)


def test_twist_is_the_derivative_of_the_reference_pose() -> None:
    traj = ViaPointTrajectory(1)
    traj.reset(0.0, np.zeros((1, 3)), rotvec_to_matrix([0.2, -0.1, 0.4])[None])
    traj.set_via_points(0.0, np.array([[0.1, -0.2, 0.05]]), rotvec_to_matrix([1.0, 0.5, -0.3])[None])
    traj.set_via_points(0.4, np.array([[0.0, 0.1, 0.1]]), rotvec_to_matrix([-0.4, 0.9, 0.2])[None])
    h = 1e-6
    for t in (0.45, 0.8, 1.3):
        twist = traj.evaluate(t).twist[0].copy()
        p0, R0 = traj.evaluate(t - h).position[0].copy(), traj.evaluate(t - h).rotation[0].copy()
        p1, R1 = traj.evaluate(t + h).position[0].copy(), traj.evaluate(t + h).rotation[0].copy()
        np.testing.assert_allclose(twist[:3], (p1 - p0) / (2 * h), atol=1e-6)
        np.testing.assert_allclose(twist[3:], matrix_to_rotvec(R1 @ R0.T) / (2 * h), atol=1e-6)
