"""SPDFactor (banded / sparse Cholesky / SuperLU) and the lowest modes by shift-invert Lanczos.

The sparse backends that are not installed (``cholmod``: scikit-sparse, ``cholespy``) are
skipped; SuperLU and the band are always there.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg import lapack
from scipy.sparse.csgraph import reverse_cuthill_mckee

from ttbs.errors import SolverError
from ttbs.fem import beam
from ttbs.fem.eigen import DENSE_MAX, frequencies, lowest_modes
from ttbs.fem.factor import BACKENDS, SPDFactor, available_backends

SPARSE = [
    pytest.param(b, marks=pytest.mark.skipif(b not in available_backends(),
                                             reason=f"{b} not installed"))
    for b in BACKENDS
]


# -- matrices ---------------------------------------------------------------------------------


def random_spd(n: int, band: int | None, seed: int, density: float = 0.01) -> sp.csr_matrix:
    """Random sparse SPD matrix: banded (half band ``band``) or with entries anywhere."""
    rng = np.random.default_rng(seed)
    if band is None:
        B = sp.random(n, n, density=density, random_state=rng, format="coo")
    else:
        offs = rng.integers(-band, band + 1, size=6 * n)
        rows = rng.integers(0, n, size=6 * n)
        cols = np.clip(rows + offs, 0, n - 1)
        B = sp.coo_matrix((rng.standard_normal(6 * n), (rows, cols)), (n, n))
    S = (B + B.T).tocsr()
    # diagonally dominant, with a spread of scales
    d = np.asarray(abs(S).sum(axis=1)).ravel() + rng.uniform(0.1, 10.0, n)
    return sp.csr_matrix(S + sp.diags(d))


def full_band(n: int, band: int, seed: int) -> sp.csr_matrix:
    """Random SPD matrix with every entry of its half band ``band`` set: its sparse factor is
    no smaller than the band, so :class:`SPDFactor` keeps the band."""
    rng = np.random.default_rng(seed)
    offsets = list(range(-band, band + 1))
    diags = [rng.standard_normal(n - abs(k)) for k in offsets]
    S = sp.diags(diags, offsets, format="csr")
    S = S + S.T
    d = np.asarray(abs(S).sum(axis=1)).ravel() + rng.uniform(0.1, 10.0, n)
    return sp.csr_matrix(S + sp.diags(d))


def indefinite(A: sp.csr_matrix) -> sp.csr_matrix:
    """``A`` with one diagonal entry made strongly negative (one negative eigenvalue)."""
    A = A.tolil(copy=True)
    i = A.shape[0] // 2
    A[i, i] = -10.0 * abs(A).max()
    return A.tocsr()


def hermite_beam(ne: int, L: float, EI: float, m: float, supports: str = "ss") -> tuple:
    """``K, M`` of a uniform Hermite beam of ``ne`` elements (DOFs ``w, theta`` a node).

    ``supports``: ``"ss"`` simply supported (``w = 0`` at both ends, removed) or ``"free"``.
    """
    h = L / ne
    ke, me = beam.stiffness(h, EI), beam.consistent_mass(h, m)
    dofs = 2 * np.arange(ne)[:, None] + np.arange(4)
    rows = np.repeat(dofs, 4, axis=1).ravel()
    cols = np.tile(dofs, (1, 4)).ravel()
    n = 2 * ne + 2
    K = sp.csr_matrix((np.tile(ke.ravel(), ne), (rows, cols)), (n, n))
    M = sp.csr_matrix((np.tile(me.ravel(), ne), (rows, cols)), (n, n))
    if supports == "ss":
        keep = np.ones(n, bool)
        keep[[0, n - 2]] = False
        K, M = K[keep][:, keep].tocsr(), M[keep][:, keep].tocsr()
    return K, M


def dense_lowest(K, M) -> tuple:
    lam, Phi = sla.eigh(K.toarray(), M.toarray())
    return np.sign(lam) * np.sqrt(np.abs(lam)) / (2 * np.pi), Phi


def random_pencil(n: int, seed: int) -> tuple:
    """Sparse SPD ``K`` (well spread spectrum) and SPD ``M`` (non-diagonal)."""
    K = random_spd(n, None, seed, density=0.02)
    rng = np.random.default_rng(seed + 1)
    off = sp.random(n, n, density=0.01, random_state=rng) * 0.05
    M = sp.csr_matrix(off + off.T + sp.diags(rng.uniform(1.0, 2.0, n)))
    return K, M


# -- SPDFactor --------------------------------------------------------------------------------


def _old_band_solve(A: sp.csr_matrix, b: np.ndarray, order=None) -> np.ndarray:
    """The banded path as it was before the sparse backends: the reference, bit for bit."""
    candidates = [reverse_cuthill_mckee(A, symmetric_mode=True).astype(np.int64)]
    if order is not None:
        candidates.append(np.asarray(order, dtype=np.int64))
    best = None
    for perm in candidates:
        Ap = A[perm][:, perm].tocoo()
        band = int(np.max(np.abs(Ap.row - Ap.col)))
        if best is None or band < best[0]:
            best = (band, perm, Ap)
    band, perm, Ap = best
    iperm = np.empty_like(perm)
    iperm[perm] = np.arange(A.shape[0])
    ab = np.zeros((band + 1, A.shape[0]))
    low = Ap.row >= Ap.col
    ab[Ap.row[low] - Ap.col[low], Ap.col[low]] += Ap.data[low]
    c, info = lapack.dpbtrf(ab, lower=1)
    assert info == 0
    return lapack.dpbtrs(c, b[perm], lower=1)[0][iperm]


def test_band_path_unchanged_bit_for_bit():
    A = full_band(500, 7, seed=3)
    rng = np.random.default_rng(0)
    b = rng.standard_normal(500)
    B = rng.standard_normal((500, 4))
    order = np.argsort(rng.permutation(500))
    for o in (None, order):
        f = SPDFactor(A, order=o)
        assert f.kind == "band"
        assert np.array_equal(f.solve(b), _old_band_solve(A, b, o))
        assert np.array_equal(f.solve(B), _old_band_solve(A, B, o))


@pytest.mark.parametrize("path", ["band", *SPARSE])
def test_factor_matches_spsolve(path):
    n = 800
    A = full_band(n, 6, seed=1) if path == "band" else random_spd(n, None, seed=1)
    if path == "band":
        f = SPDFactor(A)
        assert f.kind == "band" and f.bandwidth >= 6
        assert f.fill == (f.bandwidth + 1) * n
    else:
        f = SPDFactor(A, max_band=0, backend=path)
        assert f.kind == path and f.bandwidth == -1
        if path == "cholespy":
            assert f.fill == -1  # cholespy does not report its factor
        else:  # L (and U) hold at least the lower triangle of A
            assert f.fill >= sp.tril(A).nnz
    assert f.n_factorizations == 1 and f.n_solves == 0
    rng = np.random.default_rng(2)
    b = rng.standard_normal(n)
    B = rng.standard_normal((n, 8))
    x = f.solve(b)
    X = f.solve(B)
    assert f.n_solves == 9
    assert x.shape == (n,) and X.shape == (n, 8)
    ref = spla.spsolve(sp.csc_matrix(A), b)
    REF = spla.spsolve(sp.csc_matrix(A), B)
    assert np.linalg.norm(x - ref) <= 1e-10 * np.linalg.norm(ref)
    assert np.linalg.norm(X - REF, axis=0).max() <= 1e-10 * np.linalg.norm(REF, axis=0).min()


def test_default_wide_backend_is_first_available():
    A = random_spd(300, None, seed=4)
    f = SPDFactor(A, max_band=0)
    assert f.kind == available_backends()[0]
    assert available_backends()[-1] == "superlu"
    with pytest.raises(ValueError, match="backend"):
        SPDFactor(A, backend="umfpack")


@pytest.mark.parametrize("path", ["band", *SPARSE])
def test_not_positive_definite_raises(path):
    A = indefinite(full_band(400, 5, seed=5) if path == "band" else random_spd(400, None, seed=5))
    kw = {} if path == "band" else {"max_band": 0, "backend": path}
    with pytest.raises(SolverError, match="not positive definite"):
        SPDFactor(A, **kw)


@pytest.mark.parametrize("path", ["band", *SPARSE])
def test_singular_raises(path):
    A = (full_band(300, 4, seed=6) if path == "band" else random_spd(300, None, seed=6)).tolil()
    A[7, :] = 0.0
    A[:, 7] = 0.0
    kw = {} if path == "band" else {"max_band": 0, "backend": path}
    with pytest.raises(SolverError, match="not positive definite"):
        SPDFactor(A.tocsr(), **kw)


def test_a_sparse_band_takes_the_sparse_factor(superlu_only):
    """A tree inside a band (a rail on sleepers: each sleeper's stack hangs off one rail
    node, numbered far from it): the band holds mostly zeros, the sparse ``L D L^T`` of
    SuperLU few entries. ``SPDFactor`` keeps the sparse factor, and its compiled vector solve
    (``ttbs.fem.ldl``) and SuperLU's block solve agree with a dense solve to 1e-13."""
    rng = np.random.default_rng(8)
    n_rail, depth = 200, 3
    n = n_rail * (1 + depth)
    rows, cols = [], []
    for i in range(n_rail - 1):  # the rail: a chain
        rows.append(i)
        cols.append(i + 1)
    for i in range(n_rail):  # under each rail node a chain of depth 3, numbered by layer
        up = i
        for k in range(depth):
            me = n_rail * (k + 1) + i
            rows.append(up)
            cols.append(me)
            up = me
    B = sp.coo_matrix((-rng.uniform(1.0, 2.0, len(rows)), (rows, cols)), (n, n))
    S = (B + B.T).tocsr()
    A = sp.csr_matrix(S + sp.diags(np.asarray(abs(S).sum(axis=1)).ravel() + 1.0))
    f = SPDFactor(A, order=np.arange(n))
    assert f.kind == "superlu" and f.bandwidth == -1
    assert f.solve_entries < 0.2 * (n_rail + 1) * n  # the band it left: n_rail wide
    b = rng.standard_normal(n)
    B2 = rng.standard_normal((n, 3))
    dense = A.toarray()
    assert np.abs(f.solve(b) - np.linalg.solve(dense, b)).max() <= 1e-13 * np.abs(
        np.linalg.solve(dense, b)).max()
    assert np.abs(f.solve(B2) - np.linalg.solve(dense, B2)).max() <= 1e-13 * np.abs(
        np.linalg.solve(dense, B2)).max()


def test_nonfinite_and_empty():
    A = random_spd(50, 3, seed=7).tolil()
    A[3, 3] = np.nan
    with pytest.raises(SolverError, match="non-finite"):
        SPDFactor(A.tocsr())
    f = SPDFactor(sp.csr_matrix((0, 0)))
    assert f.kind == "empty" and f.fill == 0 and f.solve(np.zeros(0)).shape == (0,)


# -- lowest_modes -----------------------------------------------------------------------------


def test_modes_small_beam_against_dense():
    # 60 DOFs: the Lanczos path. Few elements, as dense eigh loses about 1e-16 times the
    # largest over the lowest eigenvalue (2e-8 already with 100 elements; lowest_modes agrees
    # with a 40-digit reference to 1e-15 there)
    K, M = hermite_beam(30, 32.0, 2.5e10, 1.5e4)
    assert K.shape[0] > DENSE_MAX
    f, Phi = lowest_modes(K, M, n_modes=12)
    fd, _ = dense_lowest(K, M)
    np.testing.assert_allclose(f, fd[:12], rtol=1e-9)
    assert np.all(np.diff(f) > 0)
    np.testing.assert_allclose(Phi.T @ (M @ Phi), np.eye(12), atol=1e-10)
    R = K @ Phi - (M @ Phi) * (2 * np.pi * f) ** 2
    assert np.linalg.norm(R, axis=0).max() <= 1e-8 * np.linalg.norm(K @ Phi, axis=0).min()


def test_modes_random_pencil_against_dense():
    K, M = random_pencil(200, seed=8)
    f, Phi = lowest_modes(K, M, n_modes=15)
    fd, Phid = dense_lowest(K, M)
    np.testing.assert_allclose(f, fd[:15], rtol=1e-9)
    np.testing.assert_allclose(Phi.T @ (M @ Phi), np.eye(15), atol=1e-10)
    # same modes as dense (up to sign): |cosine| in the M inner product is 1
    c = np.abs(np.einsum("ij,ij->j", Phid[:, :15], M @ Phi))
    np.testing.assert_allclose(c, 1.0, atol=1e-8)
    assert np.allclose(frequencies(K, M, 15), f, rtol=1e-12, atol=0)


def test_f_max_returns_exactly_the_modes_below():
    K, M = random_pencil(200, seed=9)
    fd, _ = dense_lowest(K, M)
    for j in (3, 27):  # inside the first block of 10, and past two doublings of it
        f_max = 0.5 * (fd[j - 1] + fd[j])  # between mode j and mode j + 1
        f, Phi = lowest_modes(K, M, f_max=f_max)
        assert len(f) == j and Phi.shape == (200, j)
        np.testing.assert_allclose(f, fd[:j], rtol=1e-9)
    f, Phi = lowest_modes(K, M, f_max=0.5 * fd[0])
    assert f.shape == (0,) and Phi.shape == (200, 0)


def test_free_beam_rigid_modes():
    K, M = hermite_beam(40, 20.0, 1e9, 1e3, supports="free")  # K singular: 2 rigid modes
    f, Phi = lowest_modes(K, M, n_modes=6)
    fd, _ = dense_lowest(K, M)
    assert np.all(np.abs(f[:2]) < 1e-5 * fd[2])
    np.testing.assert_allclose(f[2:], fd[2:6], rtol=1e-9)
    np.testing.assert_allclose(Phi.T @ (M @ Phi), np.eye(6), atol=1e-10)


def test_small_problem_dense_path():
    K, M = hermite_beam(10, 8.0, 1e8, 500.0)  # 20 DOFs
    fd, _ = dense_lowest(K, M)
    f, Phi = lowest_modes(K, M, n_modes=5)
    np.testing.assert_allclose(f, fd[:5], rtol=1e-12)
    f, Phi = lowest_modes(K, M, f_max=0.5 * (fd[6] + fd[7]))
    assert len(f) == 7
    f, Phi = lowest_modes(K, M, n_modes=K.shape[0])  # all of them
    np.testing.assert_allclose(f, fd, rtol=1e-12)


def test_arguments_and_bad_shift():
    K, M = random_pencil(100, seed=10)
    with pytest.raises(ValueError, match="exactly one"):
        lowest_modes(K, M)
    with pytest.raises(ValueError, match="exactly one"):
        lowest_modes(K, M, n_modes=3, f_max=10.0)
    with pytest.raises(ValueError, match="modes"):
        lowest_modes(K, M, n_modes=101)
    fd, _ = dense_lowest(K, M)
    with pytest.raises(SolverError, match="sigma"):  # above the lowest: K - sigma M indefinite
        lowest_modes(K, M, n_modes=3, sigma=(2 * np.pi * fd[5]) ** 2)
    f, _ = lowest_modes(K, M, n_modes=3, sigma=-1.0)  # a valid given shift
    np.testing.assert_allclose(f, fd[:3], rtol=1e-9)


def test_simply_supported_beam_20000_dofs():
    """10,000 cubic Hermite elements (20,000 DOFs, once too big for a dense eigh).

    ``K`` is ill-conditioned (largest / lowest eigenvalue ~ 4e16): without the refined
    Rayleigh-Ritz step of ``lowest_modes`` the first frequencies come out ~3e-5 off.
    """
    L, EI, m = 30.0, 2.5e10, 1.5e4
    K, M = hermite_beam(10_000, L, EI, m)
    assert K.shape == (20_000, 20_000)
    t0 = time.perf_counter()
    f, Phi = lowest_modes(K, M, n_modes=5)
    elapsed = time.perf_counter() - t0
    exact = (np.arange(1, 6) * np.pi / L) ** 2 * np.sqrt(EI / m) / (2 * np.pi)
    np.testing.assert_allclose(f, exact, rtol=1e-6)
    np.testing.assert_allclose(Phi.T @ (M @ Phi), np.eye(5), atol=1e-9)
    # timing note only (a shared machine): a fraction of a second on 2 cores
    print(f"\n20,000-DOF beam, 5 modes: {elapsed:.2f} s")
