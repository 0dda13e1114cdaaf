"""Small dense linear algebra for the compiled controllers (no allocation, no LAPACK call):
Cholesky factorisation and solves of symmetric positive-definite n x n systems, and a
symmetric eigen-decomposition with the thresholded inverse built on it."""

from __future__ import annotations

import numpy as np

from controllers.compiled import kernel


@kernel
def cholesky_in_place(A: np.ndarray, n: int) -> None:
    """Overwrite the lower triangle of the SPD matrix ``A[:n, :n]`` with its Cholesky
    factor L (A = L L^T); the upper triangle is left as it was."""
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        d = np.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / d


@kernel
def cholesky_solve(L: np.ndarray, b: np.ndarray, out: np.ndarray, n: int) -> None:
    """Solve L L^T out = b for the factor of :func:`cholesky_in_place` (``out`` may not alias ``b``)."""
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, n):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]


@kernel
def symmetric_eigen_in_place(A: np.ndarray, V: np.ndarray, n: int) -> None:
    """Eigen-decomposition of the symmetric ``A[:n, :n]`` by cyclic Jacobi rotations
    (Golub and Van Loan, Matrix Computations, sec. 8.5): on return the diagonal of ``A``
    holds the eigenvalues and the columns of ``V[:n, :n]`` the orthonormal eigenvectors.
    A fixed sequence of plain arithmetic, so the result is the same on every CPU (no BLAS
    or LAPACK dispatch); 6 x 6 converges to round-off in 5-8 sweeps."""
    for r in range(n):
        for c in range(n):
            V[r, c] = 1.0 if r == c else 0.0
    jacobi_sweeps(A, V, n)


@kernel
def jacobi_sweeps(A: np.ndarray, V: np.ndarray, n: int) -> None:
    """Cyclic Jacobi rotations on the symmetric ``A[:n, :n]`` until its off-diagonal part
    is round-off, each rotation also applied to the columns of ``V[:n, :n]``."""
    for _ in range(30):
        off = 0.0
        scale = 0.0
        for r in range(n):
            scale += A[r, r] * A[r, r]
            for c in range(r + 1, n):
                off += A[r, c] * A[r, c]
        if off <= 1e-30 * scale:
            return
        for p in range(n - 1):
            for q in range(p + 1, n):
                apq = A[p, q]
                if apq == 0.0:
                    continue
                # The rotation that zeroes A[p, q] (the smaller of the two angles).
                tau = (A[q, q] - A[p, p]) / (2.0 * apq)
                t = 1.0 / (abs(tau) + np.sqrt(1.0 + tau * tau))
                if tau < 0.0:
                    t = -t
                cs = 1.0 / np.sqrt(1.0 + t * t)
                sn = t * cs
                for k in range(n):
                    akp, akq = A[k, p], A[k, q]
                    A[k, p] = cs * akp - sn * akq
                    A[k, q] = sn * akp + cs * akq
                for k in range(n):
                    apk, aqk = A[p, k], A[q, k]
                    A[p, k] = cs * apk - sn * aqk
                    A[q, k] = sn * apk + cs * aqk
                for k in range(n):
                    vkp, vkq = V[k, p], V[k, q]
                    V[k, p] = cs * vkp - sn * vkq
                    V[k, q] = sn * vkp + cs * vkq


@kernel
def thresholded_inverse(A: np.ndarray, V: np.ndarray, out: np.ndarray, n: int, rcond: float) -> int:
    """The pseudo-inverse of the symmetric positive semi-definite ``A[:n, :n]`` into
    ``out[:n, :n]``, dropping the eigen-directions whose eigenvalue is below ``rcond``
    times the largest (as ``numpy.linalg.pinv`` does with its ``rcond``). ``A`` is
    destroyed, ``V`` is scratch (n x n). Returns how many directions were dropped. The
    cold-started form of :func:`tracked_thresholded_inverse`, which the controllers use
    (and which is tested against this one)."""
    symmetric_eigen_in_place(A, V, n)
    return _pseudo_inverse_from_eigen(A, V, out, n, rcond)


@kernel
def _pseudo_inverse_from_eigen(D: np.ndarray, V: np.ndarray, out: np.ndarray, n: int, rcond: float) -> int:
    """``out = sum_k V[:, k] V[:, k]^T / D[k, k]`` over the eigenvalues ``D[k, k]`` above
    ``rcond`` times the largest; the number of those dropped."""
    largest = 0.0
    for k in range(n):
        largest = max(largest, D[k, k])
    dropped = 0
    for r in range(n):
        for c in range(n):
            out[r, c] = 0.0
    for k in range(n):
        value = D[k, k]
        if value <= rcond * largest:
            dropped += 1
            continue
        for r in range(n):
            vr = V[r, k] / value
            for c in range(n):
                out[r, c] += vr * V[c, k]
    return dropped


@kernel
def _product_into(A: np.ndarray, B: np.ndarray, out: np.ndarray, n: int, transpose_a: bool) -> None:
    """``out = A B`` (or ``A^T B``) for n x n blocks, summed in a fixed order; ``out`` may
    not alias ``A`` or ``B``."""
    for r in range(n):
        for c in range(n):
            acc = 0.0
            for k in range(n):
                acc += (A[k, r] if transpose_a else A[r, k]) * B[k, c]
            out[r, c] = acc


@kernel
def tracked_thresholded_inverse(
    A: np.ndarray, basis: np.ndarray, B: np.ndarray, V: np.ndarray, out: np.ndarray, n: int, rcond: float
) -> int:
    """:func:`thresholded_inverse` of a matrix that changes little between calls, warm
    started: ``A`` is first turned into the last call's eigenbasis ``basis`` (n x n,
    orthonormal columns; updated), where it is nearly diagonal, so the Jacobi rotations
    converge in a sweep or two instead of five to eight. The result is the same
    pseudo-inverse to round-off. ``A`` is kept; ``B`` and ``V`` are n x n scratch."""
    _product_into(A, basis, out, n, False)  # B = basis^T A basis
    _product_into(basis, out, B, n, True)
    for r in range(n):
        for c in range(n):
            V[r, c] = 1.0 if r == c else 0.0
    jacobi_sweeps(B, V, n)
    _product_into(basis, V, out, n, False)  # the eigenvectors of A, kept as the next call's basis
    for c in range(n):  # re-orthonormalised (modified Gram-Schmidt), so round-off cannot build up over the calls
        for p in range(c):
            projection = 0.0
            for r in range(n):
                projection += basis[r, p] * out[r, c]
            for r in range(n):
                out[r, c] -= projection * basis[r, p]
        norm = 0.0
        for r in range(n):
            norm += out[r, c] * out[r, c]
        norm = np.sqrt(norm)
        for r in range(n):
            basis[r, c] = out[r, c] / norm
    return _pseudo_inverse_from_eigen(B, basis, out, n, rcond)
