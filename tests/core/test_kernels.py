"""The compiled kernels (``ttbs.integrate.kernels``) one by one, on small arrays, against the
numpy expression each one stands for, written out here independently of the package (the
Python path of the step calls the same kernels, so a test of the compiled step against the
Python one cannot see a wrong kernel the two share).

Every array is small (at most 40 DOFs), so these tests also run in a second at Python speed
(``NUMBA_DISABLE_JIT=1``), which is how ``benchmarks/mutation.py`` mutates the kernels.
Measured errors are round-off (sums in another order): 0 to 4e-16 of each largest magnitude;
the bound is 1e-13 where not exact.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from tests.core.test_fused_step import (
    BASE,
    FACTORS,
    MTS_VARIANTS,
    VARIANTS,
    check_chunks,
    check_compiled_step,
    check_mts_windows,
    use_factor,
)
from ttbs.fem.factor import SPDFactor
from ttbs.integrate import kernels
from ttbs.integrate.stepper import Stepper

TOL = 1e-13


def _close(x: np.ndarray, y: np.ndarray) -> bool:
    scale = max(np.abs(y).max(initial=0.0), 1e-300)
    return bool(np.abs(np.asarray(x) - y).max(initial=0.0) <= TOL * scale)


def _sym(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, n))
    return X + X.T


def test_capacitance_is_the_two_einsums_and_keeps_the_blocks_of_unchanged_pairs() -> None:
    """``A = W^T S0^-1 H + A_vehicle + diag(1/kappa)`` over the stencils (``w = 3`` structure
    entries a contact, a fourth column in ``W`` and ``Hw`` for the vehicle, which the kernel
    must not read), then a second call after ``G`` changed in which only contact 1 moved: the
    blocks of the pairs without contact 1 stay those of the old ``G`` (the cache), those with
    it are read again, both halves of each mirror pair. It would catch a block gathered from
    the wrong slot, a mirror written wrong, ``W`` and ``Hw`` swapped, ``A_vehicle`` or
    ``1/kappa`` dropped or misplaced, and a stale or over-eager gather."""
    rng = np.random.default_rng(1)
    nc, w, ns = 3, 3, 11
    G = _sym(ns, 2)
    slots = rng.choice(ns, size=(nc, w), replace=False).astype(np.int64)
    W = rng.normal(size=(nc, w + 1))
    Hw = rng.normal(size=(nc, w + 1))
    Av = rng.normal(size=(nc, nc))
    ik = rng.uniform(1.0, 2.0, size=nc)
    Gs = np.full((nc, w, nc, w), np.nan)  # every block must be written by the first call

    def expect(Gblocks: np.ndarray) -> np.ndarray:
        return (np.einsum("ia,iajb,jb->ij", W[:, :w], Gblocks, Hw[:, :w]) + Av
                + np.diag(ik))

    A = kernels.capacitance(G, slots, np.ones(nc, dtype=np.bool_), Gs, W, Hw, Av, ik)
    G_old = G[slots[:, :, None, None], slots[None, None, :, :]]
    assert np.array_equal(Gs, G_old)
    assert _close(A, expect(G_old))
    G2 = G + _sym(ns, 3)
    changed = np.array([False, True, False])
    A2 = kernels.capacitance(G2, slots, changed, Gs, W, Hw, Av, ik)
    G_new = G2[slots[:, :, None, None], slots[None, None, :, :]]
    want = G_old.copy()
    want[1], want[:, :, 1] = G_new[1], G_new[:, :, 1]
    assert np.array_equal(Gs, want)
    assert _close(A2, expect(want))
    assert not np.allclose(A2, expect(G_old))  # the change shows


@pytest.mark.parametrize("kind", FACTORS)
def test_green_columns_are_the_inverse_at_the_occupied_slots(kind: str) -> None:
    """``green_columns`` for three new DOFs in slots 5, 0, 2 of a cache whose occupied slots
    hold DOFs (one of them the ground, -1): ``G[occ, s] = G[s, occ] = inv(S)[dof, d]`` (zero
    for the ground), nothing else written, with the banded and the sparse compiled factors
    (SuperLU's, CHOLMOD's where installed). It would catch a column put in the wrong slot,
    the row or the column half not written, the unit vector not cleared between columns, or
    the ground not read as zero."""
    n = 12
    rng = np.random.default_rng(4)
    B = rng.normal(size=(n, n)) * (np.abs(np.subtract.outer(range(n), range(n))) <= 2)
    S = B @ B.T + n * np.eye(n)
    f = SPDFactor(sp.csr_matrix(S), backend=None if kind == "band" else kind)
    assert f.kind == kind
    Sinv = np.linalg.inv(S)
    new = np.array([7, 3, 10], dtype=np.int64)
    ss = np.array([5, 0, 2], dtype=np.int64)
    occ = np.array([0, 1, 2, 4, 5], dtype=np.int64)
    occ_dof = np.array([3, -1, 10, 0, 7], dtype=np.int64)  # slot 1: the ground, 4: DOF 0
    G = np.full((8, 8), -7.0)
    kernels.green_columns(*f.compiled, new, ss, occ, occ_dof, G)
    want = np.full((8, 8), -7.0)
    ext = np.vstack([Sinv, np.zeros((1, n))])  # row -1: the ground
    for d, s in zip(new, ss, strict=True):
        want[occ, s] = ext[occ_dof, d]
        want[s, occ] = ext[occ_dof, d]
    assert _close(G, want)
    assert np.array_equal(G == -7.0, want == -7.0)  # slots 3, 6, 7 untouched


def test_stencil_dot_and_the_stencil_forces_skip_the_ground() -> None:
    """``stencil_dot = (W * [y, 0][D]).sum(1)`` and ``minus_stencil_forces = b -
    bincount(D, Hw P)[:n]``, with stencils sharing DOFs and reaching the ground (``D = n``).
    It would catch the ground read as a DOF, a shared DOF's forces not summed, or a sign."""
    rng = np.random.default_rng(5)
    n, nc, k = 9, 4, 5
    D = rng.integers(0, n + 1, size=(nc, k)).astype(np.int64)
    D[0, 0] = D[1, 2] = n
    D[2, 1] = D[3, 3] = 4
    W = rng.normal(size=(nc, k))
    y = rng.normal(size=n)
    ext = np.append(y, 0.0)
    assert _close(kernels.stencil_dot(W, D, y), (W * ext[D]).sum(axis=1))
    b, P = rng.normal(size=n), rng.normal(size=nc)
    want = b - np.bincount(D.ravel(), (W * P[:, None]).ravel(), minlength=n + 1)[:n]
    got = kernels.minus_stencil_forces(b, D, W, P)
    assert _close(got, want)
    assert not np.shares_memory(got, b)


def _mats(n: int, seed: int, sym: bool) -> tuple[sp.csr_matrix, ...]:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(3):
        X = sp.random(n, n, density=0.25, random_state=seed + i, format="csr")
        X = X + X.T if sym else X
        out.append(sp.csr_matrix(X + sp.diags(rng.uniform(1, 2, n))))
    K, M, C = out
    if sym:  # a row and column with no stiffness and no damping but mass: K's diagonal 0
        keep = sp.diags(np.where(np.arange(n) == 3, 0.0, 1.0))
        K, C = (sp.csr_matrix(keep @ X @ keep) for X in (K, C))
        K.eliminate_zeros()
        C.eliminate_zeros()
    return K, M, C


@pytest.mark.parametrize("sym", [True, False], ids=["symmetric", "general"])
def test_newmark_residual_is_the_three_products(sym: bool) -> None:
    """``newmark_residual`` with ``residual_operator``: ``r = F - K u - M pa - C pv``,
    ``pa = -v/(b dt) - (1/(2b) - 1) a``, ``pv = -(g/b - 1) v - dt (g/(2b) - 1) a``, at
    ``beta = 0.3025, gamma = 0.6`` (no coefficient 0 or 1) on random sparse matrices of 40
    DOFs, symmetric (with a DOF of zero stiffness, so that a stored zero diagonal is read) and
    not. It would catch a predictor's coefficient, an entry of the union pattern lost or
    doubled (the mirror of the upper triangle), the diagonal skipped or counted twice."""
    n = 40
    K, M, C = _mats(n, 7 if sym else 8, sym)
    b_, g_, dt = 0.3025, 0.6, 1e-3
    c = np.array([b_ * dt, 0.5 / b_ - 1.0, g_ / b_ - 1.0, dt * (0.5 * g_ / b_ - 1.0)])
    R = kernels.residual_operator(K, M, C, c)
    assert R[-1] is sym
    rng = np.random.default_rng(9)
    F, u, v, a = (rng.normal(size=n) for _ in range(4))
    pa = -v / (b_ * dt) - (0.5 / b_ - 1.0) * a
    pv = -(g_ / b_ - 1.0) * v - dt * (0.5 * g_ / b_ - 1.0) * a
    Kd, Md, Cd = (X.toarray() for X in (K, M, C))
    r, gpv, gpa = kernels.newmark_residual(F, *R, u, v, a, c)
    assert _close(gpa, pa) and _close(gpv, pv)
    want = F - Kd @ u - Md @ pa - Cd @ pv
    scale = max(np.abs(Kd @ u).max(), np.abs(Md @ pa).max(), np.abs(Cd @ pv).max())
    assert np.abs(r - want).max() <= TOL * scale


@pytest.mark.parametrize("sym", [True, False], ids=["symmetric", "general"])
def test_the_stiffness_products_are_summed_apart_from_the_inertia_and_damping_terms(
        sym: bool) -> None:
    """``K u`` as a sum of terms far larger than itself, each exact: ``K`` a graph Laplacian
    of 30 DOFs (integer weights times 2**40, every row summing to 0) and ``u`` a constant
    (3 * 2**-10), so that every product and partial sum is an integer times 2**30, exact in
    floating point, and ``K u = 0`` exactly; the mass and damping terms random, of order 1e4.
    The residual must then be ``F - M pa - C pv`` to round-off at its own scale. Summed with
    the stiffness's products, the mass terms are rounded to the last place of partial sums of
    some 2**38 (6e-5; measured with those sums: 4.5e-5 and 5.6e-5, 1e-9 of the residual, in
    the two forms below): the rounding that put a coherent load on a 10,000-element
    beam (``docs/method.md``, "Rounding in the residual"). Symmetric (the upper triangle, the
    mirrors scattered) and general (``C`` slightly asymmetric): it would catch either branch
    summing ``K``'s products, or scattering its mirrors, with the others."""
    n = 30
    rng = np.random.default_rng(31)
    W = np.triu(rng.integers(1, 17, size=(n, n)) * (rng.random((n, n)) < 0.2), 1)
    W = W + W.T if sym else W + np.triu(rng.integers(1, 17, size=(n, n)), 1).T * (W.T > 0)
    Kd = (np.diag(W.sum(axis=1)) - W) * 2.0**40
    assert np.all(Kd.sum(axis=1) == 0.0)
    _, M, C = _mats(n, 3, True)
    if not sym:
        C = C + sp.csr_matrix(([1e-6], ([0], [n - 1])), shape=(n, n))
    b_, g_, dt = 0.3025, 0.6, 1e-3
    c = np.array([b_ * dt, 0.5 / b_ - 1.0, g_ / b_ - 1.0, dt * (0.5 * g_ / b_ - 1.0)])
    R = kernels.residual_operator(sp.csr_matrix(Kd), M, C, c)
    assert R[-1] is sym
    u = np.full(n, 3.0 * 2.0**-10)
    F, v, a = (rng.normal(size=n) for _ in range(3))
    pa = -v / (b_ * dt) - (0.5 / b_ - 1.0) * a
    pv = -(g_ / b_ - 1.0) * v - dt * (0.5 * g_ / b_ - 1.0) * a
    assert np.array_equal(Kd @ u, np.zeros(n))
    want = F - M.toarray() @ pa - C.toarray() @ pv
    r, _, _ = kernels.newmark_residual(F, *R, u, v, a, c)
    assert np.abs(r - want).max() <= TOL * np.abs(want).max()


def test_the_residual_operator_keeps_the_upper_triangle_of_symmetric_matrices_only() -> None:
    """The operator's arrays: for symmetric ``K, M, C`` the upper triangle of their union
    pattern with every diagonal entry first in its row (stored even where all three are 0),
    int64 row pointers and int32 columns, ``X3[:, 0] = K``, ``X3[:, 1] = M/(b dt) +
    (g/b - 1) C``, ``X3[:, 2] = (1/(2b) - 1) M + dt (g/(2b) - 1) C`` on it; an asymmetry of
    1e-12 of the largest entry makes it general (every entry kept), one of 1e-14 does not.
    It would catch the symmetry bound, the triangle or the coefficients taken wrong."""
    n = 6
    K = sp.csr_matrix(np.diag([2.0, 0, 3, 4, 5, 6]) + np.diag([1.0] * 5, 1)
                      + np.diag([1.0] * 5, -1))
    M = sp.csr_matrix(np.diag(np.arange(1.0, n + 1)))
    C = sp.csr_matrix(([0.5, 0.5], ([0, 4], [4, 0])), shape=(n, n))
    c = np.array([0.25e-3, 1.0, 1.0, -0.5e-3])
    Rp, Ri, X3, sym = kernels.residual_operator(K, M, C, c)
    assert sym is True and Rp.dtype == np.int64 and Ri.dtype == np.int32
    for r in range(n):
        cols = Ri[Rp[r]:Rp[r + 1]]
        assert cols[0] == r and np.all(cols[1:] > r)
    dense = np.zeros((n, n, 3))
    for r in range(n):
        for q in range(Rp[r], Rp[r + 1]):
            dense[r, Ri[q]] = X3[q]
    Kd, Md, Cd = K.toarray(), M.toarray(), C.toarray()
    up = np.triu(np.ones((n, n)))
    assert np.array_equal(dense[:, :, 0], np.triu(Kd) * up)
    assert _close(dense[:, :, 1], np.triu(Md / c[0] + c[2] * Cd))
    assert _close(dense[:, :, 2], np.triu(c[1] * Md + c[3] * Cd))
    assert Rp[-1] == n + 5 + 1  # 6 diagonals (K[1, 1] = 0 kept), 5 + 1 above
    for eps, want in ((1e-12, False), (1e-14, True)):
        Kx = K.tolil()
        Kx[0, 1] += eps * 6.0
        assert kernels.residual_operator(Kx.tocsr(), M, C, c)[-1] is want


def test_the_residual_operators_symmetry_test_and_pattern_at_their_edges() -> None:
    """The symmetry test at its bound: an asymmetry of exactly 1e-13 of the largest entry
    (``K[1, 0] = 1e-13`` with ``K[0, 1] = 0`` and a largest entry 1, so that the two sides of
    the bound are the same float) is symmetric, a damping or a stiffness matrix of one
    off-diagonal entry is not; the union pattern keeps an entry where ``|K| + |M|`` equals
    ``|C|`` (they must add, not cancel), checked by the residual against the dense products;
    a matrix of 100 DOFs keeps ``int32`` columns. It would catch ``<`` for ``<=``, one entry
    taken as symmetric, the pattern as a difference, the ``int32`` threshold."""
    n = 6
    c = np.array([0.25e-3, 1.0, 1.0, -0.5e-3])
    eye = sp.identity(n, format="csr")
    K = sp.csr_matrix(([1e-13], ([1], [0])), shape=(n, n)) + eye
    assert abs(K - K.T).max() == 1e-13 * abs(K).max()
    assert kernels.residual_operator(K, eye, 0 * eye, c)[-1] is True
    C1 = sp.csr_matrix(([0.5], ([0], [4])), shape=(n, n))
    assert kernels.residual_operator(eye, eye, C1, c)[-1] is False
    zero = sp.csr_matrix((n, n))
    assert kernels.residual_operator(C1, zero, zero, c)[-1] is False  # K of one entry alone
    # an entry of K and C at (0, 3) of equal size and no mass there: in the pattern
    K2 = sp.csr_matrix(([2.0, 2.0], ([0, 3], [3, 0])), shape=(n, n)) + 4 * eye
    C2 = sp.csr_matrix(([2.0, 2.0], ([0, 3], [3, 0])), shape=(n, n)) + eye
    R = kernels.residual_operator(K2, eye, C2, c)
    rng = np.random.default_rng(12)
    F, u, v, a = (rng.normal(size=n) for _ in range(4))
    r, pv, pa = kernels.newmark_residual(F, *R, u, v, a, c)
    want = F - K2 @ u - eye @ pa - C2 @ pv
    assert np.abs(r - want).max() <= TOL * np.abs(want).max()
    big = sp.identity(100, format="csr")
    assert kernels.residual_operator(big, big, big, c)[1].dtype == np.int32


def test_add_pair_products_is_q_plus_sign_k_u_plus_c_v() -> None:
    """``add_pair_products = q + sign (K u + C v)`` on rectangular CSR matrices (4 x 15, rows
    of ``K`` and ``C`` with different patterns, one row empty), ``q`` left as it was. It would
    catch ``K`` read with ``C``'s pattern, ``u`` and ``v`` swapped or the sign lost."""
    rng = np.random.default_rng(11)
    K = sp.random(4, 15, density=0.3, random_state=3, format="csr")
    C = sp.random(4, 15, density=0.3, random_state=4, format="csr")
    K = sp.csr_matrix(sp.diags([1.0, 1.0, 0.0, 1.0]) @ K)
    K.eliminate_zeros()
    assert K.indptr[3] == K.indptr[2]  # row 2 empty
    q, u, v = rng.normal(size=4), rng.normal(size=15), rng.normal(size=15)
    q0 = q.copy()
    for sign in (-1.0, 2.0):
        got = kernels.add_pair_products(q, sign, K.indptr, K.indices, K.data, C.indptr,
                                        C.indices, C.data, u, v)
        assert _close(got, q0 + sign * (K @ u + C @ v))
    assert np.array_equal(q, q0)


def test_the_interface_pattern_is_k_and_c_on_the_rows_with_entries() -> None:
    """``interface_pattern(K, C)`` on 6 x 9 matrices with different patterns (row 1 only in
    ``C``, row 3 in neither, row 4 only in ``K``, a duplicate entry summed): the rows with an
    entry in either, their union pattern (sorted, unsigned), ``K`` and ``C`` interleaved on it
    with zeros where one has none; and the row sums of ``_pair_dots`` and ``_state_dots`` on
    it, the state read from the interleaved ``(-u, v, a)``, equal to scipy's products to the
    last bit. It would catch a row kept without entries or dropped with them, ``K`` and ``C``
    swapped or misplaced, a lost duplicate, the caller's matrix changed (scipy's ``abs`` sums
    duplicates in place), the sign of ``u`` or the ``a`` terms wrong."""
    rng = np.random.default_rng(12)
    # K's row 0 unsorted, with column 2 twice (2 + 1); rows 1 and 3 empty
    K = sp.csr_matrix((np.array([2.0, -1.5, 1.0, 1.25, -2.0, 4.0, 0.5]),
                       np.array([2, 7, 2, 8, 0, 3, 6]), np.array([0, 3, 3, 5, 5, 6, 7])),
                      shape=(6, 9))
    # C's row 5 with column 5 twice (1 + 0.5); at (0, 7) |K| = |C| (a difference of the two
    # patterns would lose it)
    C = sp.csr_matrix((np.array([1.5, 3.0, -0.5, 0.75, 1.0, 0.5]), np.array([7, 1, 4, 0, 5, 5]),
                       np.array([0, 2, 3, 4, 4, 4, 6])), shape=(6, 9))
    K_data, C_data = K.data.copy(), C.data.copy()
    rows, Ip, Ii, KC = kernels.interface_pattern(K, C)
    assert rows.tolist() == [0, 1, 2, 4, 5]
    assert Ip.dtype == np.uint64 and Ii.dtype == np.uint64
    assert Ip.tolist() == [0, 3, 4, 6, 7, 9]
    assert Ii.tolist() == [1, 2, 7, 4, 0, 8, 3, 5, 6]
    want = [[0.0, 3.0], [3.0, 0.0], [-1.5, 1.5], [0.0, -0.5], [-2.0, 0.75], [1.25, 0.0],
            [4.0, 0.0], [0.0, 1.5], [0.5, 0.0]]
    assert KC.tolist() == np.ravel(want).tolist()
    for X, data in ((K, K_data), (C, C_data)):  # the caller's matrices left as they were
        assert np.array_equal(X.data, data) and not X.has_canonical_format
    u, v, a = rng.normal(size=(3, 9))
    S = np.column_stack([-u, v, a])
    Kc, Cc = K.copy(), C.copy()
    for X in (Kc, Cc):  # scipy's products sum in the stored order: the summed, sorted ones'
        X.sum_duplicates()
    Ku, Kv, Ka, Cu, Cv, Ca = (X @ y for X in (Kc, Cc) for y in (u, v, a))
    for i, r in enumerate(rows):
        assert kernels._pair_dots(Ip, Ii, KC, S, i) == (Ku[r], Cv[r])
        assert kernels._state_dots(Ip, Ii, KC, S, True, i) == (Ku[r], Kv[r], Ka[r], Cu[r],
                                                              Cv[r], Ca[r])
        assert kernels._state_dots(Ip, Ii, KC, S, False, i) == (Ku[r], Kv[r], 0.0, Cu[r],
                                                               Cv[r], 0.0)


def test_misses_finds_a_stencil_dof_without_a_slot_in_the_instants_asked_only() -> None:
    """``_misses`` over instants ``j0 .. j0 + count - 1`` of stencils ``(instants, n_c, w)``
    with ``n_c = 5 != w = 2``: a DOF without a slot at the last contact's last column of
    instant 3 is found from ``j0 = 2`` over 2 instants, not over ``2 .. 2`` nor from 4 on
    (nor at all once it has a slot). It would catch the loops over the wrong axis or the
    wrong instants, or the test of the slot inverted."""
    D_all = np.arange(6 * 5 * 2, dtype=np.int64).reshape(6, 5, 2) % 7
    slot_of = np.arange(7, dtype=np.int64)
    D_all[3, 4, 1] = 7  # the only DOF without a slot
    slot_of = np.r_[slot_of, -1]
    assert kernels._misses(D_all, slot_of, 2, 2)
    assert kernels._misses(D_all, slot_of, 3, 1)
    assert not kernels._misses(D_all, slot_of, 2, 1)
    assert not kernels._misses(D_all, slot_of, 4, 2)
    assert not kernels._misses(D_all, slot_of, 0, 3)
    slot_of[7] = 0
    assert not kernels._misses(D_all, slot_of, 0, 6)


@pytest.mark.parametrize("kind", FACTORS)
def test_the_solves_into_room_and_onto_the_state_are_the_solve_and_the_newmark_update(
        kind: str) -> None:
    """``factor_solve_into`` (into room given, the result over ``b`` too) is ``factor_solve``
    to the last bit, and ``_solve_onto_state`` is that solve followed by Newmark's update of
    the interleaved state ``(-u, v, a)``, written out here: ``u1 = u + du``, ``v1 = pv + a1 du``
    with ``pv = -(g/b - 1) v - dt (g/(2b) - 1) a``, ``a1_ = pa + a0 du`` with ``pa = -v/(b dt)
    - (1/(2b) - 1) a`` (gamma 0.6, beta 0.3025: no coefficient 0 or 1), for the banded and the
    sparse factors of a matrix whose factor order is not the identity. It would catch a DOF
    updated with another's increment (the two permutations), a coefficient on the wrong term,
    or the room written over before it is read."""
    from ttbs.fem import ldl

    n = 14
    rng = np.random.default_rng(13)
    B = rng.normal(size=(n, n)) * (np.abs(np.subtract.outer(range(n), range(n))) <= 2)
    S0 = B @ B.T + n * np.eye(n)
    order = rng.permutation(n)
    f = SPDFactor(sp.csr_matrix(S0), order=order, backend=None if kind == "band" else kind)
    assert f.kind == kind
    assert not np.array_equal(f.compiled[1], np.arange(n))
    b = rng.normal(size=n)
    x = ldl.factor_solve(*f.compiled, b)
    assert np.allclose(S0 @ x, b, rtol=0.0, atol=1e-12 * np.abs(b).max())
    out, work = np.full(n, np.nan), np.full(n, np.nan)
    ldl.factor_solve_into(*f.compiled, b, work, out)
    assert np.array_equal(out, x)
    bb = b.copy()
    ldl.factor_solve_into(*f.compiled, bb, work, bb)
    assert np.array_equal(bb, x)
    g, be, dt = 0.6, 0.3025, 1e-3
    c = np.array([be * dt, 0.5 / be - 1.0, g / be - 1.0, dt * (0.5 * g / be - 1.0)])
    a0, a1 = 1.0 / (be * dt * dt), g / (be * dt)
    u, v, a = rng.normal(size=(3, n))
    S = np.column_stack([-u, v, a])
    iperm = np.argsort(f.compiled[1])  # the DOF at each position of the factor's order
    kernels._solve_onto_state(*f.compiled, iperm, b, np.full(n, np.nan), S, c, a0, a1)
    pv = -(g / be - 1.0) * v - dt * (g / (2 * be) - 1.0) * a
    pa = -v / (be * dt) - (1 / (2 * be) - 1.0) * a
    assert _close(-S[:, 0], u + x)
    assert _close(S[:, 1], pv + a1 * x)
    assert _close(S[:, 2], pa + a0 * x)


def _sparse_case(n: int, seed: int) -> tuple:
    """Symmetric positive definite ``K, M, C`` of ``n`` DOFs (diagonally dominant) and the
    sparse factor of ``S0 = K + a0 M + a1 C`` in a random order (its ``L`` with fill)."""
    rng = np.random.default_rng(seed)
    mats = []
    for i, scale in enumerate((1.0, 0.05, 0.3)):
        X = sp.random(n, n, density=0.15, random_state=seed + i)
        X = scale * (X + X.T)
        mats.append(sp.csr_matrix(X + sp.diags(np.abs(X).sum(axis=1).A1
                                               + rng.uniform(1, 2, n))))
    K, M, C = mats
    b_, g_, dt = 0.3025, 0.6, 1e-3
    c = np.array([b_ * dt, 0.5 / b_ - 1.0, g_ / b_ - 1.0, dt * (0.5 * g_ / b_ - 1.0)])
    a0, a1 = 1.0 / (b_ * dt * dt), g_ / (b_ * dt)
    S0 = sp.csr_matrix(K + a0 * M + a1 * C)
    order = rng.permutation(n)
    f = SPDFactor(S0, order=order, backend="superlu")
    R = kernels.residual_operator(K, M, C, c)
    return K, M, C, c, a0, a1, S0, f, R


def _dense_L(f: SPDFactor) -> np.ndarray:
    """The unit lower factor ``L`` (by position) of :func:`_sparse_case`'s factor, dense."""
    _, perm, Lp, Li, Lx = f.compiled[:5]
    n = perm.shape[0]
    L = np.eye(n)
    for j in range(n):
        L[Li[Lp[j]:Lp[j + 1]], j] = Lx[Lp[j]:Lp[j + 1]]
    return L


def test_the_passes_by_position_are_the_solve_and_write_the_newmark_update() -> None:
    """The sparse factor's passes as the compiled step takes them: the right-hand side put by
    position (``iperm``, the DOF at each), ``ldl_forward`` and ``_back_onto_state``, on 30 DOFs
    in a random factor order whose ``L`` has fill: ``S0 du = r`` checked with ``S0`` itself
    (not the factor), and the state is Newmark's update written out here (``u1 = u + du``,
    ``v1 = pv + a1 du``, ``a1_ = pa + a0 du``). It would catch a DOF
    given another's increment (a position taken for a DOF), a pass that skips the first or last
    position, a coefficient on the wrong term."""
    from ttbs.fem import ldl

    n = 30
    K, M, C, c, a0, a1, S0, f, R = _sparse_case(n, 21)
    _, perm, Lp, Li, Lx, dinv = f.compiled[:6]
    assert Lx.shape[0] > (R[1].shape[0] - n)  # the factor has fill here
    iperm = np.argsort(perm)
    rng = np.random.default_rng(5)
    u, v, a = rng.normal(size=(3, n))
    r = rng.normal(size=n)
    S = np.column_stack([-u, v, a])
    z = r[iperm].copy()
    ldl.ldl_forward(Lp, Li, Lx, z)
    kernels._back_onto_state(Lp, Li, Lx, dinv, iperm, z, S, c, a0, a1)
    du = z[perm]
    assert np.abs(S0 @ du - r).max() <= 1e-12 * np.abs(r).max()
    pv = -c[2] * v - c[3] * a
    pa = -v / c[0] - c[1] * a
    assert _close(-S[:, 0], u + du)
    assert _close(S[:, 1], pv + a1 * du)
    assert _close(S[:, 2], pa + a0 * du)


def test_the_partial_passes_are_the_full_ones_from_the_first_position_on() -> None:
    """``ldl_back`` stopped at position ``lo`` (the back substitution's values at ``p >= lo``,
    nothing written below) and ``_forward_from`` (``z + L^-1 e`` for ``e`` zero below ``lo``),
    against dense triangular solves with the factor's ``L`` and ``D``. It would catch a pass
    that starts or stops one position off, or writes where it must not."""
    from ttbs.fem import ldl

    n = 30
    K, M, C, c, a0, a1, S0, f, R = _sparse_case(n, 22)
    _, perm, Lp, Li, Lx, dinv = f.compiled[:6]
    L = _dense_L(f)
    rng = np.random.default_rng(6)
    lo = 11
    z = rng.normal(size=n)
    y = np.full(n, np.nan)
    ldl.ldl_back(Lp, Li, Lx, dinv, z, y, lo)
    full = np.linalg.solve(L.T, dinv * z)
    assert _close(y[lo:], full[lo:]) and np.all(np.isnan(y[:lo]))
    e = np.zeros(n)
    e[lo:] = rng.normal(size=n - lo)
    e[lo] = 1.0  # the first position is not zero
    z0 = rng.normal(size=n)
    z = z0.copy()
    kernels._forward_from(Lp, Li, Lx, e.copy(), z, lo)
    assert _close(z, z0 + np.linalg.solve(L, e))
    assert np.array_equal(z[:lo], z0[:lo])


# -- the step kernels on a small model ---------------------------------------------------------
# tests/core/test_fused_step.py holds the step kernels (fused_steps, mts_windows) to the Python
# path on a 60 m model over 600 steps; the same checks here on a 12 m model (a 6 m span, a
# 6 m vehicle of four wheelsets) over fewer steps, small enough to run at Python speed

SMALL_VEHICLE = {"type": "ice3-coach", "length": 6.0, "bogie_half_spacing": 1.5,
                 "half_wheelbase": 0.6}
SMALL = {**BASE, "train": {**BASE["train"], "vehicles": [SMALL_VEHICLE]},
         "track": {**BASE["track"], "approach": [3.0, 3.0]},
         "bridge": {**BASE["bridge"], "spans": [6.0], "EI": 1e10, "mass": 1e4},
         "irregularity": {**BASE["irregularity"], "wavelength": 3.0},
         "solver": {"dt": 5e-4, "t_end": 0.08}}
# a sprung mass of 1 m and two moving axles 2.5 m apart fit it; and Newmark with gamma 0.6,
# beta 0.3025 (average acceleration's coefficients are 1, 1 and 0 where gamma/beta - 1,
# 1/(2 beta) - 1 and dt (gamma/(2 beta) - 1) stand: a term on the wrong one would not show)
SMALL_VARIANTS = {**VARIANTS, "newmark-0.6": {
    "contact": {"model": "rigid"}, "train": VARIANTS["contact-dashpot"]["train"],
    "solver": {**SMALL["solver"], "beta": 0.3025, "gamma": 0.6}}}


@pytest.mark.parametrize("factor", FACTORS)
@pytest.mark.parametrize("extra", [False, True], ids=["plain", "extra-load"])
@pytest.mark.parametrize("name", list(SMALL_VARIANTS))
def test_the_compiled_step_is_the_python_step_on_a_small_model(name, extra, factor,
                                                               monkeypatch) -> None:
    """``Stepper.step`` compiled (``kernels.fused_steps``) and in Python, from a random state,
    over 150 steps of 5e-4 s (the wheels cross some 10 rail elements): the same states,
    contact forces and work counters (measured: 1e-16 to 1e-14 of each largest magnitude;
    bound 1e-11, as in ``test_fused_step.py``). It would catch any term of the fused step's
    arithmetic taken wrong: the residual's start, the moving forces' stencils, the contact's
    gap, dashpot and slope terms, the forces taken off, the new state."""
    use_factor(factor, monkeypatch, trial_n=0)
    check_compiled_step({**SMALL, **SMALL_VARIANTS[name]}, factor, extra, 150, monkeypatch)


@pytest.mark.parametrize("misses", [False, True], ids=["reserved", "misses-inside"])
@pytest.mark.parametrize("name", list(SMALL_VARIANTS))
def test_steps_in_one_call_are_the_steps_one_by_one_on_a_small_model(name, misses,
                                                                      monkeypatch) -> None:
    """``test_fused_step.py``'s chunked ``run_steps`` against ``step`` on the small model: 150
    steps in prepared blocks of 50, chunks of 7, the interface sum over the first 60 (measured:
    equal to the last bit; bound 1e-13). It would catch a geometry, load or recorded row
    taken at the wrong index (after a resume from a missing slot too), the recorded ground
    not zero, or the interface sum over the wrong steps or with a wrong sign."""
    monkeypatch.setattr(Stepper, "_fusable", Stepper._fusable)  # restored after the test
    check_chunks({**SMALL, **SMALL_VARIANTS[name]}, misses, (150, 50, 7, 60), monkeypatch)


@pytest.mark.parametrize("misses", [False, True], ids=["reserved", "misses"])
@pytest.mark.parametrize("name", list(MTS_VARIANTS))
def test_staggered_windows_in_one_call_are_the_windows_in_python_on_a_small_model(
        name, misses, monkeypatch) -> None:
    """``test_fused_step.py``'s compiled MTS windows (``kernels.mts_windows``) against the
    windows in Python on the small model over 0.02 s (200 fine steps of 1e-4 s), four windows
    a call (the run would make it one here: it keeps 200 units a run), two DOFs of each side
    recorded in displacement only: the same histories and counters (measured: 1e-15 to 1e-12
    of each largest magnitude; bound 1e-9). It would catch the predictor's coefficients, the
    average transfer's impulse, a Hermite weight, C's recorded columns, the second window of
    a call at the first one's rows or instants, or a fall-back window taken wrong in the
    kernel."""
    check_mts_windows(SMALL, 0.02, MTS_VARIANTS[name], misses, monkeypatch, group=4,
                      rec_w=True)
