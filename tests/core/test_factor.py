"""``SPDFactor`` (``ttbs.fem.factor``): its choice of factor and its bookkeeping against the
rules of its docstring and closed forms (issue 13).

A star graph (one node joined to all the others: every ordering has a band of half its order
or more, and its sparse ``L D L^T`` with the centre last has ``L`` of ``n - 1`` entries under
the diagonal) separates the banded and the sparse factors: the sparse solve reads
``2 (n - 1) + n`` entries, the stored factor ``L`` and ``U = D L^T`` with their diagonals
``4 n - 2``. Solutions against dense ``numpy.linalg.solve``.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import reverse_cuthill_mckee

import ttbs.fem.factor
from tests.conftest import HAS_CHOLESPY, HAS_CHOLMOD
from tests.core.test_fused_step import FACTORS
from ttbs.errors import SolverError
from ttbs.fem.factor import SPDFactor, available_backends
from ttbs.fem.ldl import factor_solve

NOT_PD = (r"^the effective matrix is not positive definite \(a mechanism or a negative "
          r"stiffness or mass\?\): check supports and layer properties$")


def _tridiagonal(n: int) -> sp.csr_matrix:
    return sp.csr_matrix(sp.diags([-np.ones(n - 1), 4 * np.ones(n), -np.ones(n - 1)],
                                  [-1, 0, 1]))


def _star(n: int) -> sp.csr_matrix:
    r = np.arange(1, n)
    A = sp.coo_matrix((-np.ones(n - 1), (np.zeros(n - 1, dtype=int), r)), (n, n))
    A = (A + A.T).tocsr()
    return sp.csr_matrix(A + sp.diags(np.r_[n + 1.0, 2.0 * np.ones(n - 1)]))


def test_backends_found_by_their_modules(monkeypatch) -> None:
    """``available_backends`` names the backends whose modules import, in the order of
    preference, SuperLU always last: both modules there, only ``cholespy``, none (the
    imports faked). Exact.

    Catches: a backend's name or module misspelt, the search stopped at the first missing
    module, a name lost."""
    real = importlib.import_module

    def fake(present):
        def imp(name, *a, **k):
            if name in ("sksparse.cholmod", "cholespy"):
                if name in present:
                    return object()
                raise ImportError(name)
            return real(name, *a, **k)
        return imp

    monkeypatch.setattr(importlib, "import_module", fake({"sksparse.cholmod", "cholespy"}))
    assert available_backends() == ["cholmod", "cholespy", "superlu"]
    monkeypatch.setattr(importlib, "import_module", fake({"cholespy"}))
    assert available_backends() == ["cholespy", "superlu"]
    monkeypatch.setattr(importlib, "import_module", fake(set()))
    assert available_backends() == ["superlu"]


def test_a_time_steppers_factor_is_one_the_compiled_solves_take(monkeypatch) -> None:
    """``compiled=True`` (a time stepper's factor) tries only the backends whose factor the
    compiled solves take: with all three installed CHOLMOD and SuperLU (not cholespy, whose
    factor cannot be read: with it first the default case's stepper kept the band, 2.2 times
    the step), with cholespy only SuperLU; without, the first available (the backends faked).
    A star of 64 with ``cholespy`` faked first takes SuperLU's factor, compiled. Exact.

    Catches: cholespy let into a stepper's factor, CHOLMOD left out of it, the default
    changed."""
    from ttbs.fem.factor import _sparse_candidates

    for names, want in ((["cholmod", "cholespy", "superlu"], ["cholmod", "superlu"]),
                        (["cholespy", "superlu"], ["superlu"]), (["superlu"], ["superlu"])):
        monkeypatch.setattr(ttbs.fem.factor, "available_backends", lambda names=names: names)
        assert _sparse_candidates(True) == want
        assert _sparse_candidates(False) == names[:1]
    f = SPDFactor(_star(64), compiled=True)
    assert f.kind == "superlu" and f.compiled is not None


def test_the_compiled_flag_reaches_the_choice_of_backend(monkeypatch) -> None:
    """``compiled`` (default ``False``) is what both choices of a sparse backend are asked
    with: the trial of a narrow band (a star of 64) and the wide band (``max_band = -1``),
    the choice itself recorded (``_sparse_candidates`` wrapped). Exact.

    Catches: the default flipped, the flag not passed (``None``) to either choice."""
    import ttbs.fem.factor as F

    calls: list = []
    real = F._sparse_candidates
    monkeypatch.setattr(F, "_sparse_candidates", lambda c: (calls.append(c), real(c))[1])
    for kw, want in (({}, [False]), ({"compiled": True}, [True]), ({"max_band": -1}, [False]),
                     ({"max_band": -1, "compiled": True}, [True])):
        calls.clear()
        SPDFactor(_star(64), **kw)
        assert calls == want, kw


def _tree_with_loops() -> sp.csr_matrix:
    """A random tree of 111 nodes with three extra edges (seed 0), diagonally dominant: its
    sparse factor reads far fewer entries than its band, SuperLU's fewer than CHOLMOD's."""
    rng = np.random.default_rng(0)
    n = int(rng.integers(64, 120))
    rows, cols = list(range(1, n)), [int(rng.integers(0, i)) for i in range(1, n)]
    for _ in range(int(rng.integers(0, 6))):
        a, b = rng.integers(0, n, 2)
        if a != b:
            rows.append(int(a))
            cols.append(int(b))
    B = sp.coo_matrix((-np.ones(len(rows)), (rows, cols)), (n, n))
    S = (B + B.T).tocsr()
    return sp.csr_matrix(S + sp.diags(np.asarray(abs(S).sum(axis=1)).ravel() + 1.0))


@pytest.mark.skipif(not HAS_CHOLMOD, reason="scikit-sparse (CHOLMOD) is not installed")
def test_a_steppers_trial_keeps_the_compiled_backend_of_fewest_entries() -> None:
    """With CHOLMOD installed, a stepper's sparse trial (``compiled=True``) factorizes with
    CHOLMOD and SuperLU and keeps the one whose solve reads fewer entries: on
    ``_tree_with_loops`` SuperLU's 361 against CHOLMOD's 365 (the premise checked), so
    SuperLU's, not the first tried; without ``compiled`` only CHOLMOD, the first available,
    is tried. Exact (kinds and counts).

    Catches: every trial made with the first backend (``backend=None`` or dropped), the
    choice not by the entries (the first kept)."""
    A = _tree_with_loops()
    entries = {b: SPDFactor(A, max_band=-1, backend=b).solve_entries
               for b in ("superlu", "cholmod")}
    assert entries == {"superlu": 361, "cholmod": 365}
    f = SPDFactor(A, compiled=True)
    assert (f.kind, f.solve_entries, f.compiled is not None) == ("superlu", 361, True)
    assert SPDFactor(A).kind == "cholmod"


@pytest.mark.skipif(not HAS_CHOLMOD, reason="scikit-sparse (CHOLMOD) is not installed")
@pytest.mark.parametrize("n", [64, 100])
def test_cholmods_factor_of_a_star_by_hand(n: int) -> None:
    """CHOLMOD orders a star's centre last (its minimum degree), so its ``L`` has the ``n - 1``
    entries of the centre's row under the diagonal: fill ``2 n - 1`` (``L`` with its
    diagonal, as CHOLMOD stores it), a solve reads ``3 n - 2`` entries (``L`` twice and the
    pivots); and it solves as the dense matrix. Exact (counts; solve 1e-15).

    Catches: the fill or the entries read counted wrong (``- n``, ``3 L``, ``2 / L``)."""
    A = _star(n)
    f = SPDFactor(A, max_band=-1, backend="cholmod")
    assert (f.kind, f.fill, f.solve_entries) == ("cholmod", 2 * n - 1, 3 * n - 2)
    b = np.linspace(-1.0, 2.0, n)
    x = np.linalg.solve(A.toarray(), b)
    assert np.abs(f.solve(b) - x).max() <= 1e-15 * np.abs(x).max()


@pytest.mark.skipif(not HAS_CHOLESPY, reason="cholespy is not installed")
def test_cholespy_solves_integer_right_hand_sides() -> None:
    """cholespy's solve takes float arrays only: an integer vector and an integer block of 3
    columns are converted first, and solve as the dense matrix (measured 2e-16; 1e-15).

    Catches: the conversion to float dropped (cholespy then refuses the integer array)."""
    A = _star(64)
    f = SPDFactor(A, max_band=-1, backend="cholespy")
    for b in (np.arange(64), np.arange(192).reshape(64, 3)):
        x = np.linalg.solve(A.toarray(), b.astype(float))
        got = f.solve(b)
        assert got.dtype == np.float64 and np.abs(got - x).max() <= 1e-15 * np.abs(x).max()


def test_an_empty_matrix() -> None:
    """Order 0: kind ``"empty"``, band 0, fill 0, no factorization, no compiled factor, the
    solve of nothing is nothing. Exact."""
    f = SPDFactor(sp.csr_matrix((0, 0)))
    assert (f.kind, f.bandwidth, f.fill, f.n_factorizations, f.compiled) == ("empty", 0, 0, 0,
                                                                            None)
    assert f.solve(np.zeros(0)).shape == (0,)


def test_refusals_compared_whole() -> None:
    """Non-finite entries; a zero matrix (no stored entry); an indefinite matrix of 10 DOFs
    on the banded path (below the sparse trial's 64): each message whole. Exact."""
    A = _tridiagonal(10).tolil()
    A[3, 3] = np.inf
    with pytest.raises(SolverError, match=r"^the effective matrix has non-finite entries "
                       r"\(NaN or inf\): check the material and section properties and the "
                       r"time step$"):
        SPDFactor(A.tocsr())
    with pytest.raises(SolverError, match=NOT_PD):
        SPDFactor(sp.csr_matrix((5, 5)))
    A = _tridiagonal(10).tolil()
    A[4, 4] = -10.0
    with pytest.raises(SolverError, match=NOT_PD):
        SPDFactor(A.tocsr())


def test_the_band_limit_and_a_given_backend(superlu_only) -> None:
    """A band is factorized as a band up to ``max_band`` (400 by default) included: a
    tridiagonal matrix (band 1) takes the band with ``max_band = 1``, the sparse factor with
    0, and the sparse factor whenever a backend is given; a 450-DOF matrix with every entry
    of its half band 401 set (reverse Cuthill-McKee: 401 too) takes the sparse factor by
    default and the band with ``max_band = 401``. Exact (kinds and bands).

    Catches: the limit's default 401, ``<`` for ``<=``, a given backend ignored for a narrow
    band (``or`` for ``and``)."""
    T = _tridiagonal(20)
    assert SPDFactor(T, max_band=1).kind == "band"
    assert SPDFactor(T, max_band=0).kind == "superlu"
    assert SPDFactor(T, backend="superlu").kind == "superlu"
    rng = np.random.default_rng(0)
    n, b = 450, 401
    offs = list(range(-b, b + 1))
    A = sp.diags([rng.standard_normal(n - abs(k)) for k in offs], offs, format="csr")
    A = A + A.T
    A = sp.csr_matrix(A + sp.diags(np.asarray(abs(A).sum(axis=1)).ravel() + 1.0))
    p = reverse_cuthill_mckee(A, symmetric_mode=True)
    Ap = A[p][:, p].tocoo()
    assert np.abs(Ap.row - Ap.col).max() == b
    assert SPDFactor(A).kind == "superlu"
    f = SPDFactor(A, max_band=b)
    assert f.kind == "band" and f.bandwidth == b


def test_a_given_order_must_be_strictly_better() -> None:
    """A tridiagonal matrix: reverse Cuthill-McKee numbers it backwards (band 1); the natural
    order has the same band, and the docstring takes a given order only when its band is
    smaller: the factor keeps the reverse order. Exact."""
    T = _tridiagonal(20)
    rcm = reverse_cuthill_mckee(T, symmetric_mode=True)
    np.testing.assert_array_equal(rcm, np.arange(20)[::-1])
    f = SPDFactor(T, order=np.arange(20))
    np.testing.assert_array_equal(f.perm, rcm)
    assert f.kind == "band" and f.bandwidth == 1


@pytest.mark.parametrize("n", [63, 64])
def test_the_sparse_trial_from_64_dofs_on_a_star(n: int, superlu_only) -> None:
    """A star of 63 nodes stays banded (below the trial's order); one of 64 takes the sparse
    factor, whose solve reads ``3 n - 2`` = 190 entries against the band's 33 x 64, with the
    fill ``4 n - 2`` = 254 (closed forms above); one factorization either way. Exact.

    Catches: the trial from 65 DOFs, the count of entries a sparse solve reads (``2 L - n``,
    ``3 L + n``)."""
    f = SPDFactor(_star(n))
    assert f.n_factorizations == 1
    if n == 63:
        assert f.kind == "band"
        return
    assert f.kind == "superlu" and f.bandwidth == -1
    assert f.solve_entries == 3 * n - 2 and f.fill == 4 * n - 2


def test_pivots_below_one_are_positive_too() -> None:
    """An SPD matrix scaled by 1e-6 (pivots about 1e-6) on the sparse path factorizes and
    solves: positive definiteness asks pivots above 0, not above 1. Measured: 1.1e-15 of the
    solution; tolerance 4e-15."""
    A = 1e-6 * _star(64)
    f = SPDFactor(A, max_band=-1)
    b = np.arange(64.0)
    x = np.linalg.solve(A.toarray(), b)
    assert np.abs(f.solve(b) - x).max() <= 4e-15 * np.abs(x).max()


@pytest.mark.parametrize("kind", FACTORS)
def test_the_compiled_factor_solves_as_the_factor(kind: str, superlu_only, monkeypatch) -> None:
    """The arrays of ``SPDFactor.compiled`` through the compiled solve
    (``ttbs.fem.ldl.factor_solve``) give the dense solution, for the band (a tridiagonal
    matrix) and for the sparse ``L D L^T`` (a star of 64) of SuperLU and, where scikit-sparse
    is installed, of CHOLMOD; ``solve`` of a vector and of a block of 3 too. Measured: 2.5e-16
    and 3.6e-16 of the solution (CHOLMOD: 2.2e-16); tolerance 1e-15.

    Catches: the compiled tuple lost, its kind flag wrong (the sparse factor solved as a
    band), its band array or its empty index arrays of the wrong type."""
    if kind == "cholmod":
        monkeypatch.setattr(ttbs.fem.factor, "available_backends", lambda: ["cholmod"])
    A = _tridiagonal(30) if kind == "band" else _star(64)
    f = SPDFactor(A)
    assert f.kind == kind and f.compiled is not None
    b = np.linspace(-1.0, 2.0, A.shape[0])
    x = np.linalg.solve(A.toarray(), b)
    B = np.column_stack([b, b[::-1], np.ones_like(b)])
    X = np.linalg.solve(A.toarray(), B)
    assert np.abs(f.solve(b) - x).max() <= 1e-15 * np.abs(x).max()
    assert np.abs(f.solve(B) - X).max() <= 1e-15 * np.abs(X).max()
    got = factor_solve(*f.compiled, b)
    assert np.abs(got - x).max() <= 1e-15 * np.abs(x).max()


def test_a_block_of_no_column_and_of_integers(superlu_only) -> None:
    """On the sparse path an ``(n, 0)`` block solves to an ``(n, 0)`` float block, and an
    integer block of 3 columns to the float solution. Measured: 6.0e-16; tolerance 2e-15.

    Catches: the empty block sent to ``column_stack`` (an error), its result of another shape
    or of integers."""
    A = _star(64)
    f = SPDFactor(A)
    assert f.kind == "superlu"
    out = f.solve(np.zeros((64, 0), dtype=np.int64))
    assert out.shape == (64, 0) and out.dtype == np.float64
    B = np.arange(192, dtype=np.int64).reshape(64, 3)
    X = np.linalg.solve(A.toarray(), B.astype(float))
    assert np.abs(f.solve(B) - X).max() <= 2e-15 * np.abs(X).max()



def test_an_entry_stored_twice_is_summed_on_the_banded_path() -> None:
    """A CSR matrix that stores its first diagonal entry 4 as two entries of 2 (not
    canonical: scipy keeps both) is ``diag(4, 4)``: the solve of ``[4, 4]`` is ``[1, 1]``
    on the banded path as on the sparse one. Catches the band assembled with ``+=`` on
    repeated indices, which kept one of the two (``[2, 1]``). Exact."""
    A = sp.csr_matrix((np.array([2.0, 2.0, 4.0]), np.array([0, 0, 1]), np.array([0, 2, 3])),
                      shape=(2, 2))
    assert A.nnz == 3 and not A.has_canonical_format
    f = SPDFactor(A)
    assert f.kind == "band"
    np.testing.assert_array_equal(f.solve(np.array([4.0, 4.0])), [1.0, 1.0])


def _grid(nx: int, ny: int) -> sp.csr_matrix:
    """The 5-point Laplacian of an ``nx x ny`` grid, shifted by 0.01 (SPD)."""
    def T(n: int) -> sp.spmatrix:
        return sp.diags([-np.ones(n - 1), 2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1])
    return sp.csr_matrix(sp.kron(sp.identity(ny), T(nx)) + sp.kron(T(ny), sp.identity(nx))
                         + 0.01 * sp.identity(nx * ny))


@pytest.mark.parametrize(("nx", "kind"), [(14, "band"), (15, "superlu")])
def test_the_band_or_sparse_choice_at_its_margin(nx: int, kind: str, superlu_only) -> None:
    """The rule of the module: the sparse factor is kept when its solve reads fewer entries
    than the band stores, ``(band + 1) n``. A 14 x 20 grid (band 14: 4200 stored) has a
    sparse solve of 4284 reads: the band; a 15 x 20 grid (band 15: 4800) one of 4660: the
    sparse factor. Each within 2 % of the margin, so that a rule of ``(band + 2) n`` or
    ``band n`` chooses the other. Exact (the counts measured with SciPy 1.17's SuperLU)."""
    A = _grid(nx, 20)
    n = A.shape[0]
    trial = SPDFactor(A, max_band=-1, backend="superlu")
    stored = (nx + 1) * n  # reverse Cuthill-McKee's band of a grid: its narrow side
    assert trial.solve_entries == {14: 4284, 15: 4660}[nx]
    assert (trial.solve_entries < stored) == (kind == "superlu")
    assert abs(trial.solve_entries - stored) < 0.03 * stored
    f = SPDFactor(A)
    assert f.kind == kind and (kind == "superlu" or f.bandwidth == nx)
