"""Small dense solves of the per-tick filters without numpy's per-call set-up (same LAPACK call and bits)."""

from __future__ import annotations

import numpy as np
from numpy.linalg import _umath_linalg

_lapack_solve = _umath_linalg.solve  # the gufunc behind ``np.linalg.solve`` (matrix right-hand side)


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.linalg.solve(a, b)`` for float64 ``a`` (shape ``(m, m)``) and ``b`` (shape ``(m, n)``).

    The same LAPACK call without its per-call checks; a non-finite result (a singular ``a``) is redone by
    ``np.linalg.solve``, which raises as before.
    """
    x = _lapack_solve(a, b, signature="dd->d")
    if not np.isfinite(x).all():
        return np.linalg.solve(a, b)
    return x
