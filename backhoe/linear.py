"""Batched solves of mass-matrix systems ``M x = b``, M symmetric positive definite.

``numpy.linalg.solve`` calls LAPACK once per matrix, a fixed cost of a few
tenths of a µs per small system in a batch.  A Cholesky factorisation
written over the batch axis (entry (i, j) of every matrix one contiguous
row of the batch; O(n³) numpy calls, each over the whole batch) costs
less per system in large batches and more for a few systems (measured on
4x4 systems: 0.44x numpy's time at 1,000 systems, 0.36x at 4,096, even at
about 250, 2.5x for one).  :func:`solve` takes the cheaper one for the batch
size.  A matrix that is not positive definite (a pivot <= 0) is left to
``numpy.linalg.solve``, so that both paths give the same answer or the
same error.  Small batches call the LAPACK gufunc behind
``numpy.linalg.solve`` directly (its Python checks cost 4 µs per call, five
times the solve of one 4x4 system); a result that is not finite is computed
again by ``numpy.linalg.solve``, which raises for a singular M.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

CHOLESKY_FROM = 256  # systems per call from which the batched Cholesky is the cheaper


def _private_lapack_solve() -> Callable[[np.ndarray, np.ndarray], np.ndarray] | None:
    """The gufunc behind numpy.linalg.solve: the same LAPACK call without ~4 µs of Python checks per call."""
    try:
        from numpy.linalg._umath_linalg import solve1
    except ImportError:  # a numpy without it: the public function alone
        return None
    return solve1


_lapack_solve = _private_lapack_solve()


def solve(mass, rhs) -> np.ndarray:
    """x with M x = b; M (..., n, n), b (..., n) -> (..., n).  Raises numpy.linalg.LinAlgError if M is singular."""
    count = math.prod(rhs.shape[:-1])
    if count >= CHOLESKY_FROM:
        x = _cholesky_solve(mass.reshape(count, *mass.shape[-2:]), rhs.reshape(count, rhs.shape[-1]))
        if x is not None:
            return x.reshape(rhs.shape)
    elif _lapack_solve is not None:
        x = _lapack_solve(mass, rhs)  # a singular M gives NaN here (numpy's wrapper turns that into the error)
        if math.isfinite(x.sum()):
            return x
    return np.linalg.solve(mass, rhs[..., None])[..., 0]


def _cholesky_solve(mass, rhs):
    """x (N, n) with M x = b for M (N, n, n) SPD, b (N, n), by M = L Lᵀ column by column; None where a pivot
    is not positive (M not positive definite)."""
    n = mass.shape[-1]
    lower = np.moveaxis(mass, 0, -1).copy()  # (n, n, N) C-ordered, a copy: overwritten by L from the diagonal down
    for j in range(n):
        column = lower[j:, j]                                # M's column j from the diagonal down
        for k in range(j):
            column -= lower[j:, k] * lower[j, k]
        if not (column[0] > 0.0).all():
            return None
        np.sqrt(column[0], out=column[0])
        column[1:] /= column[0]
    x = np.array(rhs.T)  # (n, N)
    for j in range(n):  # L y = b
        for k in range(j):
            x[j] -= lower[j, k] * x[k]
        x[j] /= lower[j, j]
    for j in reversed(range(n)):  # Lᵀ x = y
        for k in range(j + 1, n):
            x[j] -= lower[k, j] * x[k]
        x[j] /= lower[j, j]
    return x.T
