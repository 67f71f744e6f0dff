"""Compiled kernels of the time step (numba): the contact's small dense algebra and the
Newmark right-hand side, fused so that a step costs little more than its solves.

Each kernel does exactly the arithmetic of the numpy expression it replaces (named in its
docstring), in one pass and without temporaries; the sums run in another order, so results
agree to round-off (the regression tests hold them to 1e-12 of each peak).
``benchmarks/step_cost.py`` measures what they buy (``docs/performance.md``).

The kernels are compiled on first use and cached on disk (``cache=True``: numba's cache
directory, by default next to this file or in the user's cache).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ttbs.fem.ldl import (
    band_substitute,
    factor_solve,
    factor_solve_into,
    ldl_back,
    ldl_forward,
)


@njit(cache=True, nogil=True)
def capacitance(G, slots, changed, Gs, W, Hw, A_vehicle, inv_kappa):  # pragma: no cover
    """``A = W^T S0^-1 H + A_vehicle + diag(1/kappa)`` over the contact stencils.

    ``Gs[i, a, j, b] = G[slots[i, a], slots[j, b]]`` is the block of ``S0^-1`` between the
    stencils of contacts ``i`` and ``j``; it depends on their DOFs only, so it is gathered
    again only for the pairs where a contact has ``changed`` its DOFs (moved to another
    element) since the last call. Then ``X[(i, a), j] = sum_b Gs[i, a, j, b] Hw[j, b]``,
    ``A[i, j] = sum_a W[i, a] X[(i, a), j]`` over the ``w`` structure entries of each stencil
    (the vehicle entry is in ``A_vehicle``), and ``A_vehicle`` and ``1/kappa`` added: the two
    einsums of the numpy form, in their order.
    """
    nc, w = slots.shape
    # G is symmetric (each entry and its mirror are written together, kernels.green_columns;
    # SciPy's block solve of other factors makes it symmetric to round-off), so
    # the blocks of a changed contact are read along rows of G only: Gs[i, a, j, b] and its
    # mirror Gs[j, b, i, a] from row slots[i, a] (the column reads of the other block would
    # each miss the cache: measured 10 us a step on the default case)
    for i in range(nc):
        if changed[i]:
            for a in range(w):
                ra = slots[i, a]
                for j in range(nc):
                    for b in range(w):
                        g = G[ra, slots[j, b]]
                        Gs[i, a, j, b] = g
                        Gs[j, b, i, a] = g
    A = np.empty((nc, nc))
    for i in range(nc):
        for j in range(nc):
            acc = 0.0
            for a in range(w):
                x = 0.0
                for b in range(w):
                    x += Gs[i, a, j, b] * Hw[j, b]
                acc += W[i, a] * x
            A[i, j] = acc + A_vehicle[i, j]
    for i in range(nc):
        A[i, i] += inv_kappa[i]
    return A


@njit(cache=True, nogil=True)
def green_columns(kind, perm, Lp, Li, Lx, dinv, cbT, new, slots, occ, occ_dof, G
                  ):  # pragma: no cover - compiled
    """The Green cache's new columns (``GreenCache._add``): for each DOF ``new[c]`` (its slot
    ``slots[c]``) the column ``x = S0^-1 e`` by one solve with the compiled factor
    (:func:`ttbs.fem.ldl.factor_solve`), and its entries at the occupied slots ``occ`` (their
    DOFs ``occ_dof``; the ground, -1, reads zero) written into ``G`` as a row and a column,
    so that ``G`` stays exactly symmetric. No ``n x k`` block is formed (SciPy's block solve
    of a thousand columns, after a move of the window, took seconds)."""
    n = perm.shape[0]
    e = np.zeros(n)
    for c in range(new.shape[0]):
        d = new[c]
        s = slots[c]
        e[d] = 1.0
        x = factor_solve(kind, perm, Lp, Li, Lx, dinv, cbT, e)
        e[d] = 0.0
        for q in range(occ.shape[0]):
            od = occ_dof[q]
            g = x[od] if od >= 0 else 0.0
            G[occ[q], s] = g
            G[s, occ[q]] = g


@njit(cache=True, nogil=True)
def stencil_dot(W, D, y):  # pragma: no cover - compiled
    """``(W * y_ext[D]).sum(axis=1)`` with ``y_ext = [y, 0]`` (``D == len(y)``: the ground)."""
    nc, k = D.shape
    n = y.shape[0]
    out = np.zeros(nc)
    for i in range(nc):
        acc = 0.0
        for a in range(k):
            d = D[i, a]
            if d < n:
                acc += W[i, a] * y[d]
        out[i] = acc
    return out


@njit(cache=True, nogil=True)
def minus_stencil_forces(b, D, Hw, P):  # pragma: no cover - compiled
    """``b - bincount(D, Hw * P)[:n]``: the right-hand side less the contact forces."""
    n = b.shape[0]
    corr = np.zeros(n)
    nc, k = D.shape
    for i in range(nc):
        p = P[i]
        for a in range(k):
            d = D[i, a]
            if d < n:
                corr[d] += Hw[i, a] * p
    return b - corr


@njit(cache=True, nogil=True, inline="always")
def _row_dot(indptr, indices, data, x, r):  # pragma: no cover - compiled
    """Row ``r`` of a CSR matrix times ``x``, summed in CSR order as scipy does."""
    acc = 0.0
    for q in range(indptr[r], indptr[r + 1]):
        acc += data[q] * x[indices[q]]
    return acc


@njit(cache=True, nogil=True)
def newmark_residual(F, Rp, Ri, X3, sym, u, v, a, c):  # pragma: no cover - compiled
    """The step in incremental form: ``S0 du = r`` with
    ``r = F - K u - M pa - C pv``, ``pa = -v/(b dt) - (1/(2b) - 1) a`` and
    ``pv = -(g/b - 1) v - dt (g/(2b) - 1) a`` (``c``: ``[b dt, 1/(2b) - 1, g/b - 1,
    dt (g/(2b) - 1)]``), so that ``u1 = u + du``, ``v1 = pv + a1 du``, ``a1_ = pa + a0 du``.

    The three products in one pass over the union of the patterns of ``K, M, C`` (CSR
    ``Rp, Ri``): ``r = F - K u + V v + A a`` with ``V = M / (b dt) + (g/b - 1) C`` and
    ``A = (1/(2b) - 1) M + dt (g/(2b) - 1) C`` on it, ``X3[q] = (K, V, A)`` of entry ``q``
    (:func:`residual_operator`), and the state read as one interleaved ``(-u, v, a)`` a DOF:
    each index and each DOF's cache line read once instead of three times (measured: 20 %
    less time than three CSR products, and 15 to 20 % less again interleaved). With ``sym``
    (the three matrices symmetric) only the upper triangle is stored, the diagonal first in
    each row, and each entry serves its row and its mirror (the default case: 11 us against
    15 us a residual).

    The total form ``S0 u1 = F - M ap - C vp`` (``ap = pa - a0 u``, ``vp = pv - a1 u``) has a
    right-hand side dominated by ``a0 M u``, which the solve's relative error (its condition
    number times the rounding unit) puts on ``u1`` itself every step; here it falls on ``du``
    only. Returns ``r, pv, pa``.
    """
    n = u.shape[0]
    pa = np.empty(n)
    pv = np.empty(n)
    res = np.empty(n)
    s = np.empty((n, 3))
    for r in range(n):
        pa[r] = -v[r] / c[0] - c[1] * a[r]
        pv[r] = -c[2] * v[r] - c[3] * a[r]
        res[r] = F[r]
        s[r, 0] = -u[r]
        s[r, 1] = v[r]
        s[r, 2] = a[r]
    _residual_into(res, Rp, Ri, X3, sym, s, np.zeros(n))
    return res, pv, pa


def residual_operator(K, M, C, c):  # noqa: ANN001, ANN201 - sparse in, arrays out
    """The arrays of :func:`newmark_residual`: the union pattern of ``K, M, C`` (CSR
    ``indptr`` int64, ``indices`` int32), ``K, V, A`` on it (``(nnz, 3)``) and ``sym``. When
    the three are symmetric (to 1e-13 of their largest entry: assembled element matrices, sums in
    another order) only the upper triangle is kept, each row's diagonal entry first (stored,
    zero or not)."""
    import scipy.sparse as sp

    K, M, C = (sp.csr_matrix(X) for X in (K, M, C))
    V = M / c[0] + c[2] * C
    A = c[1] * M + c[3] * C
    n = K.shape[0]

    def symmetric(X):  # noqa: ANN001, ANN202
        big = abs(X).max() if X.nnz else 0.0
        return X.nnz == 0 or abs(X - X.T).max() <= 1e-13 * big

    sym = n == K.shape[1] and all(symmetric(X) for X in (K, V, A))
    pat = (abs(K) + abs(M) + abs(C)).tocsr()
    if sym:  # the upper triangle with the whole diagonal (a zero diagonal entry stored too)
        pat = (sp.triu(pat, 1) + sp.identity(n, format="csr")).tocsr()
    pat.sort_indices()

    rows = np.repeat(np.arange(pat.shape[0]), np.diff(pat.indptr))
    key = rows * pat.shape[1] + pat.indices  # sorted: rows, then sorted columns

    def on(X):  # noqa: ANN001, ANN202 - X's entries at their places in the union
        X = sp.csr_matrix(sp.triu(X) if sym else X)
        X.sum_duplicates()
        xr = np.repeat(np.arange(X.shape[0]), np.diff(X.indptr))
        out = np.zeros(pat.nnz)
        out[np.searchsorted(key, xr * X.shape[1] + X.indices)] = X.data
        return out

    X3 = np.ascontiguousarray(np.stack([on(K), on(V), on(A)], axis=1))
    # int32 column indices (the residual reads one a matrix entry: 4 bytes less of its 32)
    idx = np.int32 if n < 2**31 else np.int64
    return pat.indptr.astype(np.int64), pat.indices.astype(idx), X3, bool(sym)


@njit(cache=True, nogil=True)
def add_pair_products(q, sign, Kp, Ki, Kx, Cp, Ci, Cx, u, v):  # pragma: no cover - compiled
    """``q + sign (K u + C v)`` with ``K``, ``C`` in CSR arrays (same rows): the load of the
    interface springs and dashpots on the other subsystem, in scipy's summation order."""
    out = np.empty_like(q)
    for r in range(q.shape[0]):
        out[r] = q[r] + sign * (_row_dot(Kp, Ki, Kx, u, r) + _row_dot(Cp, Ci, Cx, v, r))
    return out


@njit(cache=True, nogil=True, inline="always")
def _residual_into(res, Rp, Ri, X3, sym, S, kr):  # pragma: no cover - compiled
    """``res += V v + A a - K u`` (:func:`newmark_residual`'s pass over the union pattern)
    with the state read from ``S``, the interleaved ``(-u, v, a)`` of each DOF, and ``kr``
    ``(n,)`` the room of the stiffness's share in the symmetric form: zeros, which it leaves
    zero (each entry is cleared once read, so that no pass of its own clears it: measured 1.15
    times the pass that summed the three products together where a clearing pass made it 1.3;
    ``benchmarks/step_passes.py``, inlined in a loop, has 1.2-1.3).

    The products of ``K`` are summed apart from the others and added to them last, when
    they have cancelled: ``K u`` is a sum of terms far larger than itself (a 2 mm beam
    element: entries of 6e20 N/m times 1e-4 m), and a small term added to such a partial sum
    is rounded to the partial sum's last place by a rule that depends on the small term alone.
    The inertia terms are smooth along a member, so that rounding was the same on every row:
    a coherent load error (a 20 m beam of 10,000 elements: -3,200 N on its first mode, against
    15 N with the shares apart) and a midspan error of a quarter of the peak
    (``docs/method.md``, "Rounding in the residual").

    ``X3`` and ``S`` are read through flat views and every index is unsigned: a signed index
    costs numba a test for a negative value (counted from the end) at each read, and these
    tests were a fifth of the pass (``benchmarks/step_passes.py``: 1.2 times faster on the
    viaduct's 2612 and 1054 DOFs)."""
    n = res.shape[0]
    X = X3.reshape(X3.size)
    T = S.reshape(S.size)
    one, two, three = np.uint64(1), np.uint64(2), np.uint64(3)
    if sym:
        for r in range(n):
            r3 = three * np.uint64(r)
            s0, s1, s2 = T[r3], T[r3 + one], T[r3 + two]
            q0 = np.uint64(Rp[r])
            q1 = np.uint64(Rp[r + 1])
            acc = res[r]
            kacc = kr[r]
            kr[r] = 0.0
            if q0 < q1:  # the diagonal
                d = three * q0
                kacc += X[d] * s0
                acc += X[d + one] * s1 + X[d + two] * s2
            for q in range(q0 + one, q1):
                j = np.uint64(Ri[q])
                j3 = three * j
                q3 = three * q
                k0, k1, k2 = X[q3], X[q3 + one], X[q3 + two]
                kacc += k0 * T[j3]
                acc += k1 * T[j3 + one] + k2 * T[j3 + two]
                kr[j] += k0 * s0
                res[j] += k1 * s1 + k2 * s2
            res[r] = acc + kacc
        return
    for r in range(n):
        acc = res[r]
        kacc = 0.0
        for q in range(np.uint64(Rp[r]), np.uint64(Rp[r + 1])):
            j3 = three * np.uint64(Ri[q])
            q3 = three * q
            kacc += X[q3] * T[j3]
            acc += X[q3 + one] * T[j3 + one] + X[q3 + two] * T[j3 + two]
        res[r] = acc + kacc


@njit(cache=True, nogil=True, inline="always")
def _solve_onto_state(kind, perm, Lp, Li, Lx, dinv, cbT, iperm, b, y, S, c, a0, a1
                      ):  # pragma: no cover - compiled
    """``du`` with ``S0 du = b`` (:func:`ttbs.fem.ldl.factor_solve`'s substitutions, ``y`` their
    room) and the new state over the old in the interleaved ``S = (-u, v, a)``: ``u1 = u +
    du``, ``v1 = pv + a1 du``, ``a1_ = pa + a0 du`` (:func:`newmark_residual`'s predictors,
    ``c`` its coefficients), each DOF as its ``du`` is found: the solve's last pass and the
    update in one (``benchmarks/step_passes.py``). With the sparse factor the back pass writes
    the state by position (:func:`_back_onto_state`, ``iperm`` the DOF at each), with the
    band the pass out of the factor's order does."""
    if kind == 0:
        for i in range(b.shape[0]):
            y[perm[i]] = b[i]
        ldl_forward(Lp, Li, Lx, y)
        _back_onto_state(Lp, Li, Lx, dinv, iperm, y, S, c, a0, a1)
    else:
        band_substitute(cbT, dinv, perm, b, y)
        for k in range(b.shape[0]):  # the band's x[perm[k]] = y[k]
            _new_state(S, perm[k], y[k], c, a0, a1)


@njit(cache=True, nogil=True, inline="always")
def _new_state(S, i, x, c, a0, a1):  # pragma: no cover - compiled
    """DOF ``i`` of the interleaved state ``S`` after a step of ``du_i = x``."""
    vi = S[i, 1]
    ai = S[i, 2]
    S[i, 0] = S[i, 0] - x
    S[i, 1] = (-c[2] * vi - c[3] * ai) + a1 * x
    S[i, 2] = (-vi / c[0] - c[1] * ai) + a0 * x


@njit(cache=True, nogil=True, inline="always")
def _forward_from(Lp, Li, Lx, e, z, lo):  # pragma: no cover - compiled
    """``z <- z + L^-1 e`` for an ``e`` (by position) zero before position ``lo``: the forward
    substitution from ``lo`` on (``e`` overwritten)."""
    for p in range(lo, e.shape[0]):
        ep = e[p]
        z[p] += ep
        for q in range(np.uint64(Lp[p]), np.uint64(Lp[p + 1])):
            e[np.uint64(Li[q])] -= Lx[q] * ep


@njit(cache=True, nogil=True, inline="always")
def _back_onto_state(Lp, Li, Lx, dinv, iperm, z, S, c, a0, a1):  # pragma: no cover - compiled
    """The back substitution of ``z`` in place (``du`` by position) with each DOF's new state
    written as its ``du`` is found (:func:`_new_state`)."""
    for p in range(z.shape[0] - 1, -1, -1):
        s = z[p] * dinv[p]
        for q in range(np.uint64(Lp[p]), np.uint64(Lp[p + 1])):
            s -= Lx[q] * z[np.uint64(Li[q])]
        z[p] = s
        _new_state(S, iperm[p], s, c, a0, a1)


@njit(cache=True, nogil=True)
def fused_steps(j0, count, F, Rp, Ri, X3, sym, iperm, u, v, a, c, loads, fdofs, fw,
                kind, perm, Lp, Li, Lx, dinv, cbT,
                D_all, N_all, dN_all, r_all, dr_all, D, Hw, Pw, speed, c_over, k_over,
                inv_kappa, has_damper, G, slot_of, stamp, clock, Gs, D_last, A_vehicle, a0, a1,
                rec, U, V, Aout, wrec, Wout, Pout, row0,
                Kp, Ki, Kxc, Cp, Ci, Cxc, q, n_acc):  # pragma: no cover - compiled
    """``count`` steps of :meth:`ttbs.integrate.stepper.Stepper.step` from the ``j0``-th
    prepared instant, in one call, with linear contacts and the banded or the sparse
    ``L D L^T`` factor: the arithmetic of the Python path (``newmark_residual``, the contact
    solve of ``MovingContact``, the new state), in its order but for the extra loads, which are
    added to ``F`` before the residual's sums (round-off).

    Step ``k`` (``j = j0 + k``) takes the contacts' geometry of instant ``j`` (what
    ``MovingContact.select(j)`` copies: the stencils ``D_all[j]``, shapes ``N_all[j]``, their
    slopes ``dN_all[j]``, irregularity ``r_all[j]`` and slope ``dr_all[j]``), the extra load
    ``loads[k]`` (when ``loads`` has rows) plus the moving forces' stencils ``fdofs[j], fw[j]``
    (DOF ``n``: the ground), and writes its recorded row ``row0 + k``: ``U, V, Aout`` at the DOFs
    ``rec`` (``-1``: zero), ``Wout`` the displacements at ``wrec``, ``Pout`` the contact forces.
    For the first ``n_acc`` steps it adds ``-(K u + C v)`` of the new state to ``q`` (the CSR
    arrays ``Kp, Ki, Kxc`` and ``Cp, Ci, Cxc``: the load of MTS's interface springs on the
    other side, :func:`add_pair_products`).

    A step is four passes over the DOFs besides its two solves: the right-hand side's start
    (``F`` and the extra load), the residual (:func:`_residual_into`), the contact forces taken
    off in place, and the new state written over the old. With the sparse factor (``kind``
    0) the solves' passes are taken one by one, by position in the factor's order (``iperm``:
    the DOF at each): the forward pass of the right-hand side once (``z``); the back pass of
    the first solve only down to the first position of a stencil DOF (the contact needs that
    solve at the stencils alone); the contact forces' share ``L^-1 (-P H^T p)`` added to ``z``
    by a forward pass from that same position (below it, it is zero); the last back pass
    writing the new state (:func:`_back_onto_state`). The second solve's forward pass and the
    first one's back pass cost then from 0 (a train at the end of the factor's order) to all
    of a pass (``docs/performance.md``, round 19). The state lives in one interleaved
    array ``S = (-u, v, a)`` a DOF for the whole call (the residual reads each DOF's three
    values from one cache line; the predictors ``pv, pa`` are formed where they are used),
    unpacked into ``u, v, a`` at the end (:func:`steps_on`, which :func:`mts_windows` calls on
    states it keeps interleaved from window to window).

    Returns ``(u, v, a, P, done, status, clock)``: the state and forces after ``done`` steps;
    ``status`` 1 when step ``done`` found a stencil DOF without a Green cache slot (nothing of
    that step is done: the caller adds the slots and calls again from ``j0 + done``), else 0.
    ``clock`` is the Green cache's clock after the steps (one tick a step with contacts).
    """
    S = _interleave(u, v, a)
    P = np.zeros(D.shape[0])
    done, status, clock = steps_on(
        S, P, np.zeros((4, u.shape[0])), j0, count, F, Rp, Ri, X3, sym, iperm, c, loads,
        fdofs, fw,
        kind, perm, Lp, Li, Lx, dinv, cbT, D_all, N_all, dN_all, r_all, dr_all, D, Hw, Pw,
        speed, c_over, k_over, inv_kappa, has_damper, G, slot_of, stamp, clock, Gs, D_last,
        A_vehicle, a0, a1, rec, U, V, Aout, wrec, Wout, Pout, row0, Kp, Ki, Kxc, Cp, Ci, Cxc, q,
        n_acc)
    u1, v1, acc1 = _split(S)
    return u1, v1, acc1, P, done, status, clock


@njit(cache=True, nogil=True)
def steps_on(S, P, ws, j0, count, F, Rp, Ri, X3, sym, iperm, c, loads, fdofs, fw,
             kind, perm, Lp, Li, Lx, dinv, cbT,
             D_all, N_all, dN_all, r_all, dr_all, D, Hw, Pw, speed, c_over, k_over,
             inv_kappa, has_damper, G, slot_of, stamp, clock, Gs, D_last, A_vehicle, a0, a1,
             rec, U, V, Aout, wrec, Wout, Pout, row0,
             Kp, Ki, Kxc, Cp, Ci, Cxc, q, n_acc):  # pragma: no cover - compiled
    """:func:`fused_steps` on the interleaved state ``S = (-u, v, a)`` ``(n, 3)``, advanced in
    place, with the contact forces written into ``P`` ``(n_c,)`` and ``ws`` ``(4, n)`` the
    room of the right-hand side and the solves (rows 0 to 2: their content is not read) and of
    the residual's stiffness share (row 3: zeros, left zero, :func:`_residual_into`): a step
    allocates nothing but the contact solve's. Returns ``(done, status, clock)``."""
    n = S.shape[0]
    nc = D.shape[0]
    w = D.shape[1] - 1
    res, y, work, kr = ws[0], ws[1], ws[2], ws[3]
    has_loads = loads.shape[0] > 0
    nf = fdofs.shape[1]
    slots = np.empty((nc, w), dtype=np.int64)
    changed = np.zeros(nc, dtype=np.bool_)
    W = Hw.copy()
    rho = np.empty(nc)
    rhs = np.empty(nc)
    c2, c3 = c[2], c[3]
    sparse = kind == 0  # the solves' passes one by one, the contact's two stopped early
    done = 0
    status = 0
    for k in range(count):
        j = j0 + k
        if nc:
            for i in range(nc):
                for kk in range(w):
                    D[i, kk] = D_all[j, i, kk]
                    Hw[i, kk] = N_all[j, i, kk]
                    if has_damper:
                        Pw[i, kk] = dN_all[j, i, kk]
            miss = False
            for i in range(nc):
                for kk in range(w):
                    s = slot_of[D[i, kk]]
                    if s < 0:
                        miss = True
                    slots[i, kk] = s
            if miss:
                status = 1
                break
        # the right-hand side: F, the extra load, the moving forces, then the residual
        if has_loads:
            for i in range(n):
                res[i] = F[i] + loads[k, i]
        else:
            for i in range(n):
                res[i] = F[i]
        for i in range(nf):
            d = fdofs[j, i]
            if d < n:
                res[d] += fw[j, i]
        _residual_into(res, Rp, Ri, X3, sym, S, kr)
        if nc == 0:
            _solve_onto_state(kind, perm, Lp, Li, Lx, dinv, cbT, iperm, res, work, S, c, a0,
                              a1)
        else:
            r = r_all[j]
            dr = dr_all[j] if has_damper else r
            for i in range(nc):
                changed[i] = False
                for kk in range(w):
                    stamp[slots[i, kk]] = clock
                    if D[i, kk] != D_last[i, kk]:
                        changed[i] = True
                    D_last[i, kk] = D[i, kk]
            if has_damper:
                for i in range(nc):
                    f = c_over[i] * speed
                    for kk in range(w + 1):
                        W[i, kk] = Hw[i, kk] + f * Pw[i, kk]
            else:
                for i in range(nc):
                    for kk in range(w + 1):
                        W[i, kk] = Hw[i, kk]
            A = capacitance(G, slots, changed, Gs, W, Hw, A_vehicle, inv_kappa)
            if sparse:  # z (work) by position: the forward pass; y: the back pass, from the
                # last position down to the stencils' first
                for i in range(n):
                    work[perm[i]] = res[i]
                ldl_forward(Lp, Li, Lx, work)
                lo = n
                for i in range(nc):
                    for kk in range(w + 1):
                        d = D[i, kk]
                        if d < n and perm[d] < lo:
                            lo = perm[d]
                ldl_back(Lp, Li, Lx, dinv, work, y, lo)
            else:
                factor_solve_into(kind, perm, Lp, Li, Lx, dinv, cbT, res, work, y)
            for i in range(nc):  # rho: kappa-scaled gap (stencil_dot of u, pv, the slopes)
                su = 0.0
                for kk in range(w + 1):
                    d = D[i, kk]
                    if d < n:
                        su += Hw[i, kk] * -S[d, 0]
                rho[i] = k_over[i] * (su + r[i])
                if has_damper:
                    sv = 0.0
                    sp_ = 0.0
                    for kk in range(w + 1):
                        d = D[i, kk]
                        if d < n:
                            sv += Hw[i, kk] * (-c2 * S[d, 1] - c3 * S[d, 2])
                            sp_ += Pw[i, kk] * -S[d, 0]
                    rho[i] = rho[i] + c_over[i] * (sv + speed * (sp_ + dr[i]))
                sy = 0.0
                for kk in range(w + 1):
                    d = D[i, kk]
                    if d < n:
                        sy += W[i, kk] * (y[perm[d]] if sparse else y[d])
                rhs[i] = sy + rho[i]
            P[:] = np.linalg.solve(A, rhs)
            if sparse:  # z + L^-1 (-P H^T p): the forward substitution from the stencils' first
                for i in range(lo, n):
                    res[i] = 0.0
                for i in range(nc):
                    p = P[i]
                    for kk in range(w + 1):
                        d = D[i, kk]
                        if d < n:
                            res[perm[d]] -= Hw[i, kk] * p
                _forward_from(Lp, Li, Lx, res, work, lo)
                _back_onto_state(Lp, Li, Lx, dinv, iperm, work, S, c, a0, a1)
            else:
                for i in range(nc):  # the contact forces off the right-hand side, in place
                    p = P[i]
                    for kk in range(w + 1):
                        d = D[i, kk]
                        if d < n:
                            res[d] -= Hw[i, kk] * p
                _solve_onto_state(kind, perm, Lp, Li, Lx, dinv, cbT, iperm, res, work, S, c,
                                  a0, a1)
            clock += 1
        done = k + 1
        row = row0 + k
        for i in range(rec.shape[0]):
            d = rec[i]
            if d >= 0:
                U[row, i] = -S[d, 0]
                V[row, i] = S[d, 1]
                Aout[row, i] = S[d, 2]
            else:
                U[row, i] = 0.0
                V[row, i] = 0.0
                Aout[row, i] = 0.0
        for i in range(wrec.shape[0]):
            d = wrec[i]
            Wout[row, i] = -S[d, 0] if d >= 0 else 0.0
        for i in range(nc):
            Pout[row, i] = P[i]
        if k < n_acc:
            for i in range(q.shape[0]):
                ku = 0.0
                for qq in range(Kp[i], Kp[i + 1]):
                    ku += Kxc[qq] * S[Ki[qq], 0]
                cv = 0.0
                for qq in range(Cp[i], Cp[i + 1]):
                    cv += Cxc[qq] * S[Ci[qq], 1]
                q[i] = q[i] - (-ku + cv)
    return done, status, clock


def interface_pattern(K, C):  # noqa: ANN001, ANN201 - sparse in, arrays out
    """The rows of ``K`` and ``C`` (same shape) with an entry in either, and the two on the
    union of their patterns: ``(rows, indptr, indices, KC)``, ``indptr`` and ``indices``
    unsigned (:func:`_residual_into` says why), ``KC`` the interleaved ``(K, C)`` of each
    entry, flat, ``0`` where one of them has none. A row's sums over it run in its sorted
    columns, as scipy's CSR products over sorted indices run: the added zeros change no sum."""
    import scipy.sparse as sp

    # copies: scipy's abs() sums a matrix's duplicates in place, and these are the caller's
    K, C = sp.csr_matrix(K, copy=True), sp.csr_matrix(C, copy=True)
    K.sum_duplicates()
    C.sum_duplicates()
    pat = (abs(K) + abs(C)).tocsr()
    rows = np.flatnonzero(np.diff(pat.indptr))
    pat = sp.csr_matrix(pat[rows])
    pat.sort_indices()
    ncol = pat.shape[1]
    key = np.repeat(np.arange(len(rows)), np.diff(pat.indptr)) * ncol + pat.indices
    where = np.full(K.shape[0], -1)
    where[rows] = np.arange(len(rows))
    KC = np.zeros((pat.nnz, 2))
    for c, X in enumerate((K, C)):
        xr = where[np.repeat(np.arange(X.shape[0]), np.diff(X.indptr))]
        KC[np.searchsorted(key, xr * ncol + X.indices), c] = X.data
    return (rows.astype(np.int64), pat.indptr.astype(np.uint64), pat.indices.astype(np.uint64),
            KC.ravel())


@njit(cache=True, nogil=True, inline="always")
def _pair_dots(Ip, Ii, KC, S, i):  # pragma: no cover - compiled
    """Row ``i`` of ``K u`` and of ``C v`` on :func:`interface_pattern`'s arrays, ``u, v``
    read from the interleaved state ``S = (-u, v, a)``."""
    kx = 0.0
    cy = 0.0
    one, two = np.uint64(1), np.uint64(2)
    for q in range(Ip[i], Ip[i + 1]):
        j = Ii[q]
        kx += KC[two * q] * -S[j, 0]
        cy += KC[two * q + one] * S[j, 1]
    return kx, cy


@njit(cache=True, nogil=True, inline="always")
def _state_dots(Ip, Ii, KC, S, with_a, i):  # pragma: no cover - compiled
    """Row ``i`` of ``K u, K v, K a, C u, C v, C a`` (``K a``, ``C a`` zero without
    ``with_a``) on :func:`interface_pattern`'s arrays, in one pass over the row, the state read
    from the interleaved ``S = (-u, v, a)``."""
    ku, kv, ka, cu, cv, ca = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    one, two = np.uint64(1), np.uint64(2)
    for q in range(Ip[i], Ip[i + 1]):
        j = Ii[q]
        k = KC[two * q]
        c = KC[two * q + one]
        x, y = -S[j, 0], S[j, 1]
        ku += k * x
        kv += k * y
        cu += c * x
        cv += c * y
        if with_a:
            z = S[j, 2]
            ka += k * z
            ca += c * z
    return ku, kv, ka, cu, cv, ca


@njit(cache=True, nogil=True, inline="always")
def _misses(D_all, slot_of, j0, count):  # pragma: no cover - compiled
    """Whether a stencil DOF of the prepared instants ``j0 .. j0 + count - 1`` (``D_all``
    ``(instants, n_c, w)``) has no Green cache slot (``slot_of`` negative): what
    :func:`steps_on` would stop at, found before the steps start."""
    for k in range(count):
        for i in range(D_all.shape[1]):
            for kk in range(D_all.shape[2]):
                if slot_of[D_all[j0 + k, i, kk]] < 0:
                    return True
    return False


@njit(cache=True, nogil=True, inline="always")
def _interleave(u, v, a):  # pragma: no cover - compiled
    """The interleaved state ``(-u, v, a)`` ``(n, 3)``."""
    S = np.empty((u.shape[0], 3))
    for i in range(u.shape[0]):
        S[i, 0] = -u[i]
        S[i, 1] = v[i]
        S[i, 2] = a[i]
    return S


@njit(cache=True, nogil=True, inline="always")
def _split(S):  # pragma: no cover - compiled
    """``u, v, a`` of an interleaved state (:func:`_interleave`)."""
    n = S.shape[0]
    u, v, a = np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        u[i] = -S[i, 0]
        v[i] = S[i, 1]
        a[i] = S[i, 2]
    return u, v, a


@njit(cache=True, nogil=True)
def mts_windows(count, j0, m, fA, fc, fB, fclock, fC, uF, vF, aF, rows_f,
                cA, cc, cB, cC, uC, vC, aC, no_rows, no_iface,
                iface_f, iface_c, KC, CC, coef_k, coef_c, const_acc, loads,
                average, q_start, load_star,
                H, dH, tau, DT, ccols, cidx, wccols, wcidx, U, V, Aout, Wout, row0
                ):  # pragma: no cover - compiled
    """``count`` staggered windows of MTS (``MTSIntegrator``'s window with ``coupling =
    "staggered"``) in one call, window ``g`` from the prepared instant ``j0 + g m`` and the
    history row ``row0 + g m``: F's load from C's predicted motion, F's ``m`` fine steps
    (:func:`fused_steps`, recorded into ``U, V, Aout, Wout`` and the contact forces of
    ``rows_f``), the interface load on C (its average over the window with ``average``), C's
    coarse step, and C's recorded columns interpolated over the window (cubic Hermite for
    ``u, v``, linear for ``a``). The arithmetic of the Python window, the products summed row
    by row.

    ``fA, fB, fC`` and ``cA, cB, cC`` are the groups of :meth:`Stepper.kernel_parts` of F and
    C (C without contacts or moving forces); ``rows_f`` F's recording arguments of
    :func:`fused_steps` (its ``rec`` F's local DOF of every recorded column, -1 for C's and
    the ground: zero there, C's columns written after; its row is replaced a window);
    ``iface_f``: :func:`interface_pattern` of ``K_FC, C_FC`` (F's rows that the coupling
    reaches), ``iface_c`` that of ``K_CF, C_CF``; ``coef_k, coef_c`` the predictor's
    coefficients of ``(u, v, a)`` at the fine steps; ``loads`` F's extra loads (zero but on
    the rows of ``iface_f``, overwritten there); ``KC, CC`` the CSR arrays of ``K_CF, C_CF``
    (:func:`fused_steps`'s sum of the interface load over the window). The interface's
    products run over the rows with entries only, ``K`` and ``C`` in one pass (the predicted
    load 2.6 times faster on ``viaduct-10x32``, the same sums: ``benchmarks/step_passes.py``).

    Returns ``(uF, vF, aF, P, uC, vC, aC, q_start, load_star, fclock, done, status)``: F's and
    C's states after ``done`` windows, F's last contact forces, the interface load at the
    last window's end and C's load over it, the Green cache's clock; ``status`` 1: a fine step
    of window ``done`` met a stencil DOF without a Green cache slot (nothing of that window
    is committed; the caller runs it the other way).
    """
    nF = uF.shape[0]
    nC = uC.shape[0]
    irows, Ip, Ii, IKC = iface_f
    crows, Cp, Ci, CKC = iface_c
    Kcp, Kci, Kcx = KC
    Ccp, Cci, Ccx = CC
    rec, Uf, Vf, Af, wrec, Wf, Pf, _ = rows_f
    D_all, slot_of = fB[9], fB[23]
    n_acc = m - 1 if average else 0
    # both states interleaved for the whole call (steps_on), C's recorded DOFs kept at the
    # window's start for the interpolation
    SF, SC = _interleave(uF, vF, aF), _interleave(uC, vC, aC)
    ws_f, ws_c = np.zeros((4, nF)), np.zeros((4, nC))
    P, P_c = np.zeros(Pf.shape[1]), np.zeros(0)
    c_u, c_v, c_a = np.empty(cidx.shape[0]), np.empty(cidx.shape[0]), np.empty(cidx.shape[0])
    w_u, w_v = np.empty(wcidx.shape[0]), np.empty(wcidx.shape[0])
    # the interface load at the window's start and end, C's load over the last window and
    # over this one: two buffers each, swapped a window. All are zero but on the rows of C
    # that the coupling reaches (crows), and only those are written
    q = np.zeros(nC)
    q_a, q_b = q_start.copy(), q_start.copy()
    l_a, load_c = load_star.copy(), np.zeros((1, nC))
    for g in range(count):
        if _misses(D_all, slot_of, j0 + g * m, m):  # stop before the window
            uF, vF, aF = _split(SF)
            uC, vC, aC = _split(SC)
            return uF, vF, aF, P, uC, vC, aC, q_a, l_a, fclock, g, 1
        for i in range(irows.shape[0]):
            r = irows[i]
            ku, kv, ka, cu, cv, ca = _state_dots(Ip, Ii, IKC, SC, const_acc, i)
            for k in range(m):
                loads[k, r] = -((coef_k[k, 0] * ku + coef_k[k, 1] * kv + coef_k[k, 2] * ka)
                                + (coef_c[k, 0] * cu + coef_c[k, 1] * cv + coef_c[k, 2] * ca))
        if average:  # (without, F's steps do not touch q)
            for i in range(crows.shape[0]):
                q[crows[i]] = 0.5 * q_a[crows[i]]
        r0 = row0 + g * m
        _, _, fclock = steps_on(
            SF, P, ws_f, j0 + g * m, m, *fA, fc, loads, *fB, fclock, *fC,
            rec, Uf, Vf, Af, wrec, Wf, Pf, r0, Kcp, Kci, Kcx, Ccp, Cci, Ccx, q, n_acc)
        for i in range(crows.shape[0]):
            ku, cv = _pair_dots(Cp, Ci, CKC, SF, i)
            r = crows[i]
            q_b[r] = 0.0 - (ku + cv)
            if average:
                load_c[0, r] = 2.0 * ((q[r] + 0.5 * q_b[r]) / m) - l_a[r]
            else:
                load_c[0, r] = q_b[r]
        for c in range(cidx.shape[0]):
            d = cidx[c]
            c_u[c], c_v[c], c_a[c] = -SC[d, 0], SC[d, 1], SC[d, 2]
        for c in range(wcidx.shape[0]):
            d = wcidx[c]
            w_u[c], w_v[c] = -SC[d, 0], SC[d, 1]
        steps_on(SC, P_c, ws_c, 0, 1, *cA, cc, load_c, *cB, 0, *cC, *no_rows, *no_iface)
        for k in range(m):
            row = r0 + k
            h0, h1, h2, h3 = H[0, k], H[1, k] * DT, H[2, k], H[3, k] * DT
            for c in range(ccols.shape[0]):
                d = cidx[c]
                col = ccols[c]
                u1, v1 = -SC[d, 0], SC[d, 1]
                U[row, col] = h0 * c_u[c] + h1 * c_v[c] + h2 * u1 + h3 * v1
                V[row, col] = (dH[0, k] * c_u[c] / DT + dH[1, k] * c_v[c]
                               + dH[2, k] * u1 / DT + dH[3, k] * v1)
                Aout[row, col] = (1 - tau[k]) * c_a[c] + tau[k] * SC[d, 2]
            for c in range(wccols.shape[0]):
                d = wcidx[c]
                Wout[row, wccols[c]] = (h0 * w_u[c] + h1 * w_v[c] + h2 * -SC[d, 0]
                                        + h3 * SC[d, 1])
        q_a, q_b = q_b, q_a
        for i in range(crows.shape[0]):
            l_a[crows[i]] = load_c[0, crows[i]]
    uF, vF, aF = _split(SF)
    uC, vC, aC = _split(SC)
    return uF, vF, aF, P, uC, vC, aC, q_a, l_a, fclock, count, 0
