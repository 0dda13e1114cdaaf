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
    limits = TrajectoryLimits(max_speed=0.2, max_angular_speed=1.0, max_acceleration=5.0)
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


@pytest.mark.slow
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


def _path_derivatives(traj: ViaPointTrajectory, t0: float, t1: float, dt: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """Speed and finite-difference acceleration of arm 0's reference over [t0, t1] (s)."""
    velocity = np.array([traj.evaluate(t).twist[0, :3].copy() for t in np.arange(t0, t1, dt)])
    return np.linalg.norm(velocity, axis=1), np.linalg.norm(np.diff(velocity, axis=0), axis=1) / dt


@pytest.mark.parametrize("distance", [0.002, 0.01, 0.05, 0.3])
def test_a_move_from_rest_takes_the_shortest_time_within_the_limits(distance: float) -> None:
    limits = TrajectoryLimits()
    traj = ViaPointTrajectory(1, limits)
    traj.reset(0.0, np.zeros((1, 3)), np.eye(3)[None])
    duration = traj.set_via_points(0.0, np.array([[distance, 0.0, 0.0]]), np.eye(3)[None])
    expected = max(
        1.5 * distance / limits.max_speed,
        np.sqrt(6.0 * distance / limits.max_acceleration),
        np.cbrt(12.0 * distance / limits.max_jerk),
    )
    assert duration == pytest.approx(expected, rel=1e-9)
    speed, acceleration = _path_derivatives(traj, 0.0, duration)
    assert speed.max() <= limits.max_speed * (1 + 1e-6)
    assert acceleration.max() <= limits.max_acceleration * (1 + 1e-2)


def test_a_goal_moved_in_small_steps_keeps_within_the_speed_limit() -> None:
    """A delta action: the goal jumps 9 cm ahead at every 10 Hz step, each jump short, the
    sum long; the path gets the time the accumulated distance needs."""
    limits = TrajectoryLimits()
    traj = ViaPointTrajectory(1, limits)
    traj.reset(0.0, np.zeros((1, 3)), np.eye(3)[None])
    for k in range(5):
        end = k * 0.1 + traj.set_via_points(k * 0.1, np.array([[0.09 * (k + 1), 0.0, 0.0]]), np.eye(3)[None])
    speed, acceleration = _path_derivatives(traj, 0.0, end)
    assert speed.max() <= limits.max_speed * (1 + 1e-3)  # checked at 33 points per path
    assert acceleration.max() <= limits.max_acceleration * (1 + 1e-2)
    assert end >= 0.45 / limits.max_speed


def test_streamed_small_steps_are_followed_without_stopping() -> None:
    """A 2 cm/s descent sent as 2 mm steps at 10 Hz: the reference keeps moving (the jerk
    limit spreads each step over more than the 0.1 s between them)."""
    traj = ViaPointTrajectory(1)
    traj.reset(0.0, np.zeros((1, 3)), np.eye(3)[None])
    for k in range(20):
        traj.set_via_points(k * 0.1, np.array([[0.0, 0.0, -0.002 * (k + 1)]]), np.eye(3)[None])
        if k >= 5:
            speeds = [abs(traj.evaluate(k * 0.1 + dt).twist[0, 2]) for dt in np.linspace(0.0, 0.0999, 20)]
            assert min(speeds) > 0.005


def test_paths_are_continuous_in_the_set_point() -> None:
    """Re-planning mid-path toward a goal moved by delta moves the reference by O(delta):
    a policy's exploration noise must not change the path's time law."""

    def path_after(offset: float) -> np.ndarray:
        traj = ViaPointTrajectory(1)
        traj.reset(0.0, np.zeros((1, 3)), np.eye(3)[None])
        goal = np.array([[0.3, 0.1, 0.0]])
        traj.set_via_points(0.0, goal, rotvec_to_matrix([0.0, 0.0, 0.4])[None])
        traj.set_via_points(0.5, goal + offset, rotvec_to_matrix([0.0, 0.0, 0.4 + offset])[None])
        return np.array([traj.evaluate(t).position[0].copy() for t in np.linspace(0.5, 3.0, 60)])

    unchanged = path_after(0.0)
    for delta in (1e-3, 1e-5):
        moved = path_after(delta)
        assert np.max(np.abs(moved - unchanged)) <= 2.0 * delta
