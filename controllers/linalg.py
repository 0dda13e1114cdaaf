"""Small dense linear algebra for the compiled controllers (no allocation, no LAPACK call):
Cholesky factorisation and solves of symmetric positive-definite n x n systems."""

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
