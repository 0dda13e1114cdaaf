"""Rotation helpers on SO(3), compiled with numba for use inside the 1 kHz loop.

Rotation vectors are axis * angle in radians, expressed in the frame the rotation acts in
(here always the world frame). Matrices are 3x3 rotation matrices, row-major numpy arrays.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from controllers.compiled import kernel

_SMALL_ANGLE = 1e-9  # rad; below it the first-order expansions are exact to float64


@kernel
def rotvec_to_matrix_into(r: np.ndarray, out: np.ndarray) -> None:
    """Rodrigues' formula: write exp([r]x) into ``out`` (3x3)."""
    theta = np.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    if theta < _SMALL_ANGLE:
        a = 1.0
        b = 0.5
    else:
        a = np.sin(theta) / theta
        b = (1.0 - np.cos(theta)) / (theta * theta)
    x, y, z = r[0], r[1], r[2]
    out[0, 0] = 1.0 - b * (y * y + z * z)
    out[0, 1] = -a * z + b * x * y
    out[0, 2] = a * y + b * x * z
    out[1, 0] = a * z + b * x * y
    out[1, 1] = 1.0 - b * (x * x + z * z)
    out[1, 2] = -a * x + b * y * z
    out[2, 0] = -a * y + b * x * z
    out[2, 1] = a * x + b * y * z
    out[2, 2] = 1.0 - b * (x * x + y * y)


@kernel
def matrix_to_rotvec_into(R: np.ndarray, out: np.ndarray) -> None:
    """Logarithm of a rotation matrix: write the rotation vector (rad) into ``out`` (3,).

    Accurate over the whole range, including angles close to pi, where the skew part
    vanishes and the axis is read from the symmetric part instead.
    """
    _rotvec_of_entries(R[0, 0], R[0, 1], R[0, 2], R[1, 0], R[1, 1], R[1, 2], R[2, 0], R[2, 1], R[2, 2], out)


@kernel
def _rotvec_of_entries(
    r00: float, r01: float, r02: float, r10: float, r11: float, r12: float, r20: float, r21: float, r22: float, out: np.ndarray
) -> None:
    """:func:`matrix_to_rotvec_into` of the matrix with these entries (row-major), so a
    caller that forms the matrix from products needs no array for it."""
    cos_theta = 0.5 * (r00 + r11 + r22 - 1.0)
    cos_theta = min(1.0, max(-1.0, cos_theta))
    wx = 0.5 * (r21 - r12)
    wy = 0.5 * (r02 - r20)
    wz = 0.5 * (r10 - r01)
    sin_theta = np.sqrt(wx * wx + wy * wy + wz * wz)
    theta = np.arctan2(sin_theta, cos_theta)
    if theta < _SMALL_ANGLE:
        out[0], out[1], out[2] = wx, wy, wz
    elif theta < 3.0:
        k = theta / sin_theta
        out[0], out[1], out[2] = k * wx, k * wy, k * wz
    else:
        # Near pi: (R + I) / 2 = u u^T (1 - cos) / 2 + cos I; take the axis from its
        # largest diagonal entry.
        one_minus_cos = 1.0 - cos_theta
        i, largest = 0, r00
        if r11 > largest:
            i, largest = 1, r11
        if r22 > largest:
            i, largest = 2, r22
        ui = np.sqrt(max(0.0, (largest - cos_theta) / one_minus_cos))
        if i == 0:
            u0, u1, u2 = ui, (r10 + r01) / (2.0 * one_minus_cos * ui), (r20 + r02) / (2.0 * one_minus_cos * ui)
        elif i == 1:
            u0, u1, u2 = (r01 + r10) / (2.0 * one_minus_cos * ui), ui, (r21 + r12) / (2.0 * one_minus_cos * ui)
        else:
            u0, u1, u2 = (r02 + r20) / (2.0 * one_minus_cos * ui), (r12 + r21) / (2.0 * one_minus_cos * ui), ui
        # Pick the sign that agrees with the (small but non-zero) skew part.
        if u0 * wx + u1 * wy + u2 * wz < 0.0:
            u0, u1, u2 = -u0, -u1, -u2
        out[0], out[1], out[2] = theta * u0, theta * u1, theta * u2


@kernel
def orientation_error_into(R_desired: np.ndarray, R: np.ndarray, out: np.ndarray) -> None:
    """World-frame rotation-vector error ``log(R_d R^T)`` (rad) written into ``out``."""
    D, A = R_desired, R
    _rotvec_of_entries(
        D[0, 0] * A[0, 0] + D[0, 1] * A[0, 1] + D[0, 2] * A[0, 2],
        D[0, 0] * A[1, 0] + D[0, 1] * A[1, 1] + D[0, 2] * A[1, 2],
        D[0, 0] * A[2, 0] + D[0, 1] * A[2, 1] + D[0, 2] * A[2, 2],
        D[1, 0] * A[0, 0] + D[1, 1] * A[0, 1] + D[1, 2] * A[0, 2],
        D[1, 0] * A[1, 0] + D[1, 1] * A[1, 1] + D[1, 2] * A[1, 2],
        D[1, 0] * A[2, 0] + D[1, 1] * A[2, 1] + D[1, 2] * A[2, 2],
        D[2, 0] * A[0, 0] + D[2, 1] * A[0, 1] + D[2, 2] * A[0, 2],
        D[2, 0] * A[1, 0] + D[2, 1] * A[1, 1] + D[2, 2] * A[1, 2],
        D[2, 0] * A[2, 0] + D[2, 1] * A[2, 1] + D[2, 2] * A[2, 2],
        out,
    )


def rotvec_to_matrix(r: ArrayLike) -> np.ndarray:
    """exp([r]x) for a rotation vector ``r`` (rad, shape (3,))."""
    out = np.empty((3, 3))
    rotvec_to_matrix_into(np.ascontiguousarray(r, dtype=np.float64), out)
    return out


def matrix_to_rotvec(R: np.ndarray) -> np.ndarray:
    """log of a rotation matrix as a rotation vector (rad, shape (3,))."""
    out = np.empty(3)
    matrix_to_rotvec_into(np.ascontiguousarray(R, dtype=np.float64), out)
    return out


def orientation_error(R_desired: np.ndarray, R: np.ndarray) -> np.ndarray:
    """World-frame rotation-vector error ``log(R_d R^T)`` (rad, shape (3,))."""
    out = np.empty(3)
    orientation_error_into(np.ascontiguousarray(R_desired, dtype=np.float64), np.ascontiguousarray(R, dtype=np.float64), out)
    return out


@kernel
def inverse_right_jacobian_apply(e: np.ndarray, y: np.ndarray, transpose: bool, out: np.ndarray) -> None:
    """``J_r(e)^-1 y`` (or ``J_r(e)^-T y`` with ``transpose``) into ``out`` (3,), for the
    rotation vector ``e`` (rad, |e| < 2 pi) and any 3-vector ``y``.

    ``J_r`` is the right Jacobian of SO(3): ``exp([e + d]) = exp([e]) exp([J_r(e) d])`` to
    first order. Its inverse is ``I + [e]/2 + c(theta) [e]^2`` with ``theta = |e|`` and
    ``c = 1/theta^2 - cot(theta/2)/(2 theta)`` (Chirikjian, Stochastic Models, Information
    Theory, and Lie Groups, vol. 2, 2011, sec. 10.2; 1/12 + theta^2/720 for a small
    angle). It maps a rotation's body-frame angular velocity to the rate of its rotation
    vector, and its transpose maps a potential's gradient in rotation-vector coordinates
    to the torque that does the same work (:mod:`controllers.impedance`).
    """
    theta = np.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    if theta < 1e-2:
        c = 1.0 / 12.0 + theta * theta / 720.0
    else:
        half = 0.5 * theta
        c = 1.0 / (theta * theta) - np.cos(half) / np.sin(half) / (2.0 * theta)
    half_sign = -0.5 if transpose else 0.5  # [e]^T = -[e]; [e]^2 is symmetric
    skew_series_apply(e, y, half_sign, c, out)


@kernel
def skew_series_apply(e: np.ndarray, y: np.ndarray, first: float, second: float, out: np.ndarray) -> None:
    """``out = y + first [e] y + second [e]^2 y`` (3,): the form of every SO(3) Jacobian and
    its inverse, with their angle-dependent coefficients. ``out`` may not alias ``y``."""
    c0 = e[1] * y[2] - e[2] * y[1]
    c1 = e[2] * y[0] - e[0] * y[2]
    c2 = e[0] * y[1] - e[1] * y[0]
    out[0] = y[0] + first * c0 + second * (e[1] * c2 - e[2] * c1)
    out[1] = y[1] + first * c1 + second * (e[2] * c0 - e[0] * c2)
    out[2] = y[2] + first * c2 + second * (e[0] * c1 - e[1] * c0)


@kernel
def norm3(v: np.ndarray) -> float:
    """The Euclidean norm of a 3-vector (a rotation vector's angle, rad)."""
    return np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


@kernel
def matmul3_into(A: np.ndarray, B: np.ndarray, out: np.ndarray) -> None:
    """``out = A B`` for 3x3 matrices (``out`` may not alias ``A`` or ``B``); a fixed order of
    operations, the same on every CPU (no BLAS)."""
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]


@kernel
def clip_tilt_into(rotation: np.ndarray, nominal: np.ndarray, max_tilt: float, out: np.ndarray) -> None:
    """``rotation`` (3x3) turned back, if needed, to within ``max_tilt`` (rad) of ``nominal``,
    into ``out`` (may alias ``rotation``): the orientations a set-point may ask of an arm
    (beyond them the wrist folds to its limits or through a singularity)."""
    offset = np.empty(3)
    orientation_error_into(rotation, nominal, offset)
    norm = norm3(offset)
    if norm <= max_tilt:
        out[:, :] = rotation
        return
    for i in range(3):
        offset[i] *= max_tilt / norm
    turn = np.empty((3, 3))
    rotvec_to_matrix_into(offset, turn)
    matmul3_into(turn, nominal, out)
