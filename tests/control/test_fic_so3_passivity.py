"""Passivity of the controllers' rotational law on SO(3), through the controller's own tick.

A one-arm :class:`RobotState` whose tool Jacobian is the identity on the first six joints
lets the test set the tool's orientation ``R`` and angular velocity ``omega`` directly; the
set-point is still (``R_d = I``). The tool's orientation is driven along closed loops in
rotation-vector space, from rest at the set-point out to a circle about a centre, around
it, and back, at 1 kHz. Each tick the controller reads ``R_k`` and the angular velocity of
the last tick, and its wrench (the rotational law mapped onto SO(3), and the damping) is
held over the next tick, as in the loop; its work on the robot over the tick is ``tau_k .
omega_{k+1} dt``, with ``exp([omega_{k+1} dt]) = R_{k+1} R_k^T`` exactly.

Slow loops (0.08 rad/s, inside a 0.1 rad/s rate dead-band; the defaults' 0.01 rad/s would
need ten times the ticks for the same result; a light damping) hold every axis in its divergence phase: the
per-axis law is then a fixed field in rotation-vector coordinates that is not isotropic
(each component stiffens with its own magnitude; F_max 30 N m about x, 20 N m about y and
z). Applied per component as a torque, it is not a gradient on SO(3): around these loops
its work is +-0.25 to +-0.7 J, the sign set by the direction. Faster loops (0.3 rad/s,
the defaults' dead-bands) switch the phases.
"""

from __future__ import annotations

import numpy as np
import pytest
from so3_reference import right_jacobian

from controllers import ControllerParams, RobotState, TaskReference, TaskSpaceGains, TaskSpaceImpedanceController, make_controller

DT = 0.001  # s


def _rotvec_to_matrices(r: np.ndarray) -> np.ndarray:
    """Rodrigues' formula for a batch of rotation vectors (n, 3) -> (n, 3, 3)."""
    theta = np.linalg.norm(r, axis=1)
    safe = np.where(theta < 1e-12, 1.0, theta)
    a = np.where(theta < 1e-12, 1.0, np.sin(theta) / safe)
    b = np.where(theta < 1e-12, 0.5, (1.0 - np.cos(theta)) / safe**2)
    K = np.zeros((r.shape[0], 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -r[:, 2], r[:, 1], -r[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = r[:, 2], -r[:, 1], r[:, 0]
    return np.eye(3) + a[:, None, None] * K + b[:, None, None] * K @ K


def _matrices_to_rotvecs(R: np.ndarray) -> np.ndarray:
    """log of a batch of rotation matrices well inside pi (n, 3, 3) -> (n, 3)."""
    w = 0.5 * np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1)
    s = np.linalg.norm(w, axis=1)
    theta = np.arctan2(s, 0.5 * (np.trace(R, axis1=1, axis2=2) - 1.0))
    return w * np.where(s < 1e-12, 1.0, theta / np.where(s < 1e-12, 1.0, s))[:, None]


# The held-phase loops' gains: a wider rate dead-band, and a light rotational damping, 0.2 N
# m s/rad (above the 0.14 that the held force needs on the law's steepest slope, 271 N
# m/rad at x_b), so that the damping does not hide a field that does net work.
HELD_PHASES = TaskSpaceGains(damping=(2.5, 2.5, 2.5, 0.2, 0.2, 0.2), rate_deadband=(0.25, 0.25, 0.25, 0.1, 0.1, 0.1))


def _controller(name: str, gains: TaskSpaceGains | None = None) -> TaskSpaceImpedanceController:
    controller = make_controller(name, ControllerParams(gains=gains or TaskSpaceGains()), tools=["hand"])
    controller.reset(np.zeros((1, 7)))
    return controller


def _loop(centre: np.ndarray, radius: float, normal: np.ndarray, direction: int, speed: float) -> np.ndarray:
    """1 kHz samples of the tool's rotation vector: from 0 straight to the circle's start,
    once around it (``direction`` +1 or -1 about ``normal``), back to 0, at ``speed`` rad/s."""
    u = np.cross(normal, [0.3, -0.5, 0.8])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u) * direction
    start = centre + radius * u
    out = np.linspace(0.0, 1.0, round(np.linalg.norm(start) / (speed * DT)) + 1)[:, None] * start
    angles = np.linspace(0.0, 2.0 * np.pi, round(2.0 * np.pi * radius / (speed * DT)) + 1)[1:, None]
    around = centre + radius * (np.cos(angles) * u + np.sin(angles) * v)
    return np.concatenate([out, around, out[::-1][1:]])


def _angular_velocities(rotation_vectors: np.ndarray) -> np.ndarray:
    """(n, 3) world angular velocity over the tick that ends at each sample (0 at the first)."""
    R = _rotvec_to_matrices(rotation_vectors)
    omega = np.zeros_like(rotation_vectors)
    omega[1:] = _matrices_to_rotvecs(R[1:] @ np.transpose(R[:-1], (0, 2, 1))) / DT
    return omega


def _drive(controller: TaskSpaceImpedanceController, rotation_vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run the controller along the path; (running work on the robot per tick (J), the
    rotational law's torques per tick without the damping (N m), the errors (rad))."""
    R = _rotvec_to_matrices(rotation_vectors)
    omega = _angular_velocities(rotation_vectors)
    state = RobotState(
        qpos=np.zeros(7), qvel=np.zeros(7), bias=np.zeros(7), site_pos=np.zeros((1, 3)), site_mat=np.eye(3).reshape(1, 9),
        jacobian=np.hstack([np.eye(6), np.zeros((6, 1))])[None], mass=np.eye(7)[None], qpos_index=np.arange(7)[None],
        dof_index=np.arange(7)[None], site_index=np.array([0]),
    )  # fmt: skip
    reference = TaskReference.zeros(1)
    damping = np.diag(controller.damping[0])[3:]
    n = R.shape[0]
    torque, error = np.empty((n - 1, 3)), np.empty((n - 1, 3))
    for k in range(n - 1):
        state.site_mat[0] = R[k].ravel()
        state.qvel[3:6] = omega[k]
        controller.compute(state, reference)
        torque[k] = controller.wrench[0, 3:]
        error[k] = controller.error[0, 3:]
    work = np.cumsum(np.einsum("ki,ki->k", torque, omega[1:]) * DT)
    law = torque + damping * omega[:-1]
    return work, law, error


LOOPS = [  # centre (rad), radius (rad), unit normal
    (np.array([0.5, 0.0, 0.0]), 0.3, np.array([1.0, 1.0, 0.0]) / np.sqrt(2.0)),
    (np.array([0.5, 0.2, 0.0]), 0.25, np.array([0.0, 1.0, 1.0]) / np.sqrt(2.0)),
    (np.array([-0.3, 0.4, 0.2]), 0.4, np.array([1.0, 1.0, 1.0]) / np.sqrt(3.0)),
]


@pytest.mark.slow
@pytest.mark.parametrize("direction", [1, -1])
@pytest.mark.parametrize("loop", range(len(LOOPS)))
def test_slow_closed_rotation_loops_never_do_positive_work(loop: int, direction: int) -> None:
    """Phases held in divergence: the FIC's running work on the robot stays <= 1e-9 J at
    every tick; applied per component without the SO(3) map, the same law's torques do
    more than 0.1 J of work, of either sign, over the same closed loop."""
    centre, radius, normal = LOOPS[loop]
    path = _loop(centre, radius, normal, direction, speed=0.08)
    work, law, error = _drive(_controller("fic", HELD_PHASES), path)
    assert work.max() <= 1e-9
    # The same per-axis law as a torque per component (the earlier controller), its work
    # over the same motion; the loop closes, so only a non-gradient field does net work.
    per_axis = np.einsum("kij,ki->kj", np.stack([right_jacobian(e) for e in error]), law)  # J_r^T tau = F_r
    assert abs(float(np.sum(np.einsum("ki,ki->k", per_axis, _angular_velocities(path)[1:])) * DT)) > 0.1


@pytest.mark.parametrize("controller", ["fic", "ic"])
@pytest.mark.parametrize("direction", [1, -1])
def test_phase_switching_rotation_loops_never_do_positive_work(controller: str, direction: int) -> None:
    """0.3 rad/s, beyond the defaults' dead-band: the FIC's phases switch around the loop
    (and the IC, isotropic, is the control); the running work stays <= 1e-9 J."""
    centre, radius, normal = LOOPS[0]
    work, _, _ = _drive(_controller(controller), _loop(centre, radius, normal, direction, speed=0.3))
    assert work.max() <= 1e-9


@pytest.mark.slow
def test_anisotropic_impedance_stays_passive_on_so3() -> None:
    """A commanded anisotropic rotational stiffness (the IC's law, 15 N m/rad about x,
    5/3 about y and z) on a slow loop: no positive work either."""
    centre, radius, normal = LOOPS[1]
    controller = _controller("ic")
    controller.set_impedance(0, np.array([100.0, 100.0, 100.0, 15.0, 5.0 / 3.0, 5.0 / 3.0]), np.ones(6))
    work, _, _ = _drive(controller, _loop(centre, radius, normal, 1, speed=0.05))
    assert work.max() <= 1e-9
