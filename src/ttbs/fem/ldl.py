"""Compiled triangular solves with a sparse ``L D L^T`` factor (numba).

SuperLU in symmetric mode (``ttbs.fem.factor``) factorizes ``P A P^T = L U`` with ``L`` unit
lower triangular and, for a symmetric matrix with no row interchange, ``U = D L^T`` up to
rounding. A solve then needs ``L`` alone: ``L y = P b``, then ``L^T z = D^-1 y``, then
``x = P^T z``, both passes reading the strictly lower entries of ``L`` column by column (CSC).
Compiled, one pass over ``L`` costs about 1.3 ns an entry (1.7 ns before its indices were
unsigned), where SuperLU's own solve spends most of its time in the call and LAPACK's banded
solve (``dpbtrs``) reads every entry of the band, the zeros inside it too
(``docs/performance.md``).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def ldl_solve(perm, Lp, Li, Lx, dinv, b):  # pragma: no cover - compiled
    """``x`` with ``A x = b`` for ``P A P^T = L D L^T``: ``perm`` the row order of ``P``
    (``(P b)[perm[i]] = b[i]``), ``Lp, Li, Lx`` the strictly lower entries of ``L`` (CSC),
    ``dinv`` the inverse pivots ``1 / D``."""
    n = b.shape[0]
    x = np.empty(n)
    ldl_solve_into(perm, Lp, Li, Lx, dinv, b, np.empty(n), x)
    return x


@njit(cache=True, nogil=True)
def ldl_solve_into(perm, Lp, Li, Lx, dinv, b, y, x):  # pragma: no cover - compiled
    """:func:`ldl_solve` into ``x``, with ``y`` (``n``) the room of the substitutions: no
    allocation (a time step's solves). ``x`` may be ``b``."""
    ldl_substitute(perm, Lp, Li, Lx, dinv, b, y)
    for i in range(b.shape[0]):
        x[i] = y[perm[i]]


@njit(cache=True, nogil=True, inline="always")
def ldl_substitute(perm, Lp, Li, Lx, dinv, b, y):  # pragma: no cover - compiled
    """The substitutions of :func:`ldl_solve`: ``y`` the solution in the factor's order
    (``x[i] = y[perm[i]]``). The loops over ``L``'s entries take unsigned indices: a signed
    one costs numba a test for a negative value (counted from the end) at each read, and
    these made the substitutions 1.3 to 1.6 times slower (``viaduct-10x32``'s 2612 and 1054
    DOFs, the same sums)."""
    for i in range(b.shape[0]):
        y[perm[i]] = b[i]
    ldl_forward(Lp, Li, Lx, y)
    ldl_back(Lp, Li, Lx, dinv, y, y, 0)


@njit(cache=True, nogil=True, inline="always")
def ldl_forward(Lp, Li, Lx, y):  # pragma: no cover - compiled
    """``y <- L^-1 y`` in place (``y`` by position in the factor's order)."""
    for j in range(y.shape[0]):  # unsigned indices: no test for a negative index at each read
        yj = y[j]
        for q in range(np.uint64(Lp[j]), np.uint64(Lp[j + 1])):
            y[np.uint64(Li[q])] -= Lx[q] * yj


@njit(cache=True, nogil=True, inline="always")
def ldl_back(Lp, Li, Lx, dinv, z, y, lo):  # pragma: no cover - compiled
    """``y = L^-T D^-1 z`` at the positions ``p >= lo`` (the back substitution stopped at
    ``lo``: ``y`` below it is not written); ``y`` may be ``z``."""
    for j in range(z.shape[0] - 1, lo - 1, -1):
        s = z[j] * dinv[j]
        for q in range(np.uint64(Lp[j]), np.uint64(Lp[j + 1])):
            s -= Lx[q] * y[np.uint64(Li[q])]
        y[j] = s


@njit(cache=True, nogil=True)
def band_solve(cbT, dinv, perm, b):  # pragma: no cover - compiled
    """``x`` with ``A x = b`` for the banded Cholesky factor of ``A[perm][:, perm]``:
    ``cbT[j, i] = L[j + i, j]`` (LAPACK's lower band storage ``dpbtrf`` gives, transposed so
    that each column of ``L`` is contiguous), ``dinv[j] = 1 / L[j, j]``; the substitutions of
    ``dpbtrs`` but for a product by ``dinv`` where it divides by the pivot (round-off: the
    divisions, each on the substitution's chain of dependent operations, made it 1.35 times
    slower), in one compiled call with the two permutations."""
    n = b.shape[0]
    out = np.empty(n)
    band_solve_into(cbT, dinv, perm, b, np.empty(n), out)
    return out


@njit(cache=True, nogil=True)
def band_solve_into(cbT, dinv, perm, b, x, out):  # pragma: no cover - compiled
    """:func:`band_solve` into ``out``, with ``x`` (``n``) the room of the substitutions.
    ``out`` may be ``b``."""
    band_substitute(cbT, dinv, perm, b, x)
    for k in range(b.shape[0]):
        out[perm[k]] = x[k]


@njit(cache=True, nogil=True, inline="always")
def band_substitute(cbT, dinv, perm, b, x):  # pragma: no cover - compiled
    """The substitutions of :func:`band_solve`: ``x`` the solution in the factor's order
    (``out[perm[k]] = x[k]``)."""
    n, width = cbT.shape
    kd = width - 1
    for k in range(n):
        x[k] = b[perm[k]]
    for j in range(n):
        xj = x[j] * dinv[j]
        x[j] = xj
        m = min(kd, n - 1 - j)
        for i in range(1, m + 1):
            x[j + i] -= cbT[j, i] * xj
    for j in range(n - 1, -1, -1):
        s = x[j]
        m = min(kd, n - 1 - j)
        for i in range(1, m + 1):
            s -= cbT[j, i] * x[j + i]
        x[j] = s * dinv[j]


@njit(cache=True, nogil=True)
def factor_solve(kind, perm, Lp, Li, Lx, dinv, cbT, b):  # pragma: no cover - compiled
    """:func:`ldl_solve` (``kind`` 0) or :func:`band_solve` (``kind`` 1) on the arrays of
    ``SPDFactor.compiled`` (the other kind's arrays are empty)."""
    if kind == 0:
        return ldl_solve(perm, Lp, Li, Lx, dinv, b)
    return band_solve(cbT, dinv, perm, b)


@njit(cache=True, nogil=True)
def factor_solve_into(kind, perm, Lp, Li, Lx, dinv, cbT, b, work, x):  # pragma: no cover
    """:func:`factor_solve` into ``x`` (``work``: ``n`` more of room), no allocation."""
    if kind == 0:
        ldl_solve_into(perm, Lp, Li, Lx, dinv, b, work, x)
    else:
        band_solve_into(cbT, dinv, perm, b, work, x)


@njit(cache=True, nogil=True)
def ldl_solve_block(perm, Lp, Li, Lx, dinv, B):  # pragma: no cover - compiled
    """:func:`ldl_solve` of every column of ``B`` ``(n, k)``, in one call: ``X`` ``(n, k)``."""
    n, k = B.shape
    X = np.empty((n, k))
    b = np.empty(n)
    for c in range(k):
        for i in range(n):
            b[i] = B[i, c]
        x = ldl_solve(perm, Lp, Li, Lx, dinv, b)
        for i in range(n):
            X[i, c] = x[i]
    return X
