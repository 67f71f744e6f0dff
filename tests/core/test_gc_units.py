"""The dual couplings' parts (``ttbs.integrate.gc``: GC, PH and the conserving coupling)
against answers computed here: the interface responses as Newmark steps from rest written out
with dense matrices, each coupling's interface solve against the dense system it stands for,
the interface conditions and both subsystems' equations at every window end, the cut springs
of the pad cut as the pads' own constants, the refusals and warnings whole, and a run saved and
resumed in the middle of a block of geometry to the last bit."""

import copy
import re
import sys
import warnings

import numpy as np
import pytest
import scipy.sparse as sp

import ttbs
import ttbs.integrate.gc as gcmod
from ttbs.case import load_case
from ttbs.errors import CaseError, SolverError
from ttbs.integrate.base import History
from ttbs.integrate.gc import LagrangeMTS, _sym, cut_springs, dual_subsystems
from ttbs.integrate.stability import free_vibration_case, undamped_start
from ttbs.integrate.stepper import State
from ttbs.model.system import build_system

# one coach on a 32 m span with 10 m approaches (as tests/core/test_mts_units.py)
SMALL = {"bridge.spans": [32.0], "track.approach": [10.0, 10.0],
         "train.vehicles": [{"type": "ice3-coach", "count": 1}], "train.head": 20.0,
         "solver.t_end": 0.03, "irregularity.model": "none", "output.every": 1,
         "solver.method": "mts", "solver.ratio": 4}
COUPLINGS = ("gc", "ph", "conserving")
_CACHE: dict = {}


def _system(**extra):  # noqa: ANN003, ANN202
    key = tuple(sorted((k, repr(v)) for k, v in extra.items()))
    if key not in _CACHE:
        _CACHE[key] = build_system(load_case("default").with_updates({**SMALL, **extra}))
    return _CACHE[key]


def _integ(coupling: str, partition: str = "bridge", rec=None, **extra):  # noqa: ANN001, ANN003, ANN202
    system = _system(**{"solver.coupling": coupling, "solver.partition": partition, **extra})
    rec = np.zeros(0, dtype=np.int64) if rec is None else rec
    return LagrangeMTS(system, rec)


def _quiet_run(integ, **kw):  # noqa: ANN001, ANN003, ANN202
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return integ.run(**kw)


# ----------------------------------------------------------------- the interface operators
def _newmark_from_rest(sub, rows, h, beta, gamma, steps):  # noqa: ANN001, ANN202
    """The velocity at ``rows`` after ``d = 0..steps-1`` further steps, a unit force on each
    of ``rows`` during the first step only, from rest: Newmark's rule in its textbook form
    (``(M + gamma h C + beta h^2 K) a_1 = f - C v_p - K u_p``, ``u_p = u + h v + h^2 (1/2 -
    beta) a``, ``v_p = v + h (1 - gamma) a``), dense."""
    M, C, K = (np.asarray(X.todense()) for X in (sub.M, sub.C, sub.K))
    Sa = np.linalg.inv(M + gamma * h * C + beta * h * h * K)
    n, ni = sub.n, len(rows)
    u, v, a = np.zeros((n, ni)), np.zeros((n, ni)), np.zeros((n, ni))
    out = np.zeros((steps, ni, ni))
    for d in range(steps):
        f = np.zeros((n, ni))
        if d == 0:
            f[rows, np.arange(ni)] = 1.0
        up = u + h * v + h * h * (0.5 - beta) * a
        vp = v + h * (1 - gamma) * a
        a = Sa @ (f - C @ vp - K @ up)
        u, v = up + beta * h * h * a, vp + gamma * h * a
        out[d] = v[rows]
    return out


@pytest.mark.parametrize(("partition", "beta", "gamma"),
                         [("bridge", 0.25, 0.5), ("rail", 0.25, 0.5), ("bridge", 0.3025, 0.6)])
def test_the_interface_responses_are_newmark_steps_from_rest(partition, beta, gamma) -> None:
    """PH's ``R_d`` (A, every ``d < m``) and ``W_B`` (B, one step) against Newmark's rule
    written out with dense matrices; the pad cut has 86 interface DOFs (three blocks of
    right-hand sides, the last one partial), the bridge cut 32 (one). ``R_0 = gamma / (beta
    dt) S_A^-1`` on the copies. Also with the case's other Newmark constants (``beta =
    0.3025``, ``gamma = 0.6``: both subsystems step with them). Measured: 2.5e-15 (bridge) and
    1.8e-15 (pads) of the largest entry of ``R``, 3e-16 and 6e-16 of ``W_B``; the bound 1e-10
    is round-off."""
    integ = _integ("ph", partition, **{"solver.beta": beta, "solver.gamma": gamma})
    assert (integ.s.beta, integ.s.gamma) == (beta, gamma)
    s = integ.s
    assert len(integ.iface) == {"bridge": 32, "rail": 86}[partition]
    ref = _newmark_from_rest(integ.asys, integ.zpos, integ.dt, s.beta, s.gamma, integ.m)
    assert integ.R.shape == ref.shape == (4, len(integ.iface), len(integ.iface))
    np.testing.assert_allclose(integ.R, ref, rtol=0, atol=1e-10 * np.abs(ref).max())
    assert np.array_equal(integ.W_A, integ.R[0])
    refB = _newmark_from_rest(integ.csys, integ.iface, integ.DT, s.beta, s.gamma, 1)[0]
    np.testing.assert_allclose(integ.W_B, refB, rtol=0, atol=1e-10 * np.abs(refB).max())
    # GC keeps one step of A's responses
    assert _integ("gc", partition).R.shape == (1, len(integ.iface), len(integ.iface))


def test_sym_is_the_symmetric_part() -> None:
    """``_sym(A) = (A + A^T) / 2``: exact on a small matrix."""
    A = np.array([[1.0, 2.0], [4.0, 8.0]])
    assert np.array_equal(_sym(A), [[1.0, 3.0], [3.0, 8.0]])


@pytest.mark.parametrize("partition", ["bridge", "rail"])
def test_the_gc_solve_is_the_interface_matrix_of_each_fine_step(partition) -> None:
    """GC's ``(W_A + (j/m) W_B)^-1 r`` through the generalized eigen-decomposition against a
    dense solve, for every ``j = 1..m``. Measured: 1.2e-15 (bridge), 2.0e-15 (pads) of the
    largest entry; the bound 1e-9 is round-off."""
    integ = _integ("gc", partition)
    r = np.random.default_rng(3).standard_normal(len(integ.iface))
    for j in range(1, integ.m + 1):
        ref = np.linalg.solve(integ.W_A + (j / integ.m) * integ.W_B, r)
        got = integ._gc_solve(j, r)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


def _dense_window(integ, kind: str) -> np.ndarray:  # noqa: ANN001
    """The window's interface matrix written out (rows ``j``, columns ``k``, blocks ``n_i``):
    PH (4): ``R_{j-k}`` for ``k <= j`` plus ``(j/m) W_B`` in the column of ``dlam_m``; the
    conserving coupling (6)-(7): ``v_z,j-1 + v_z,j`` gives ``R_{j-k} + R_{j-1-k}`` (``k <=
    j - 1``) and ``R_0`` on the diagonal, and B's velocity under its mean load ``2 lam_mean``
    adds ``(2/m) W_B omega_k`` to every row (``omega = 1``, the last ``1/2``)."""
    m, R, W_B, ni = integ.m, integ.R, integ.W_B, len(integ.iface)
    G = np.zeros((m * ni, m * ni))
    for j in range(m):
        for k in range(m):
            blk = np.zeros((ni, ni))
            if k <= j:
                blk += R[j - k]
            if kind == "ph":
                if k == m - 1:
                    blk += ((j + 1) / m) * W_B
            else:
                if k <= j - 1:
                    blk += R[j - 1 - k]
                blk += (2.0 / m) * (0.5 if k == m - 1 else 1.0) * W_B
            G[j * ni:(j + 1) * ni, k * ni:(k + 1) * ni] = blk
    return G


@pytest.mark.parametrize("kind", ["ph", "conserving"])
@pytest.mark.parametrize("partition", ["bridge", "rail"])
def test_the_window_solves_are_the_dense_window_systems(kind, partition) -> None:
    """PH's recursion (``dlam_j = alpha_j + beta_j dlam_m``) and the conserving coupling's
    elimination (``L^-1``, ``H``) against a dense solve of the window system they stand for,
    at ratio 4 and ratio 5 (an odd ratio: the recursions' inner sums over two and more
    terms). Measured: 1.2e-15 to 2.0e-15 of the largest entry (PH and conserving, both cuts,
    both ratios); the bound 1e-9 is round-off."""
    for ratio in (4, 5):
        integ = _integ(kind, partition, **{"solver.ratio": ratio})
        m, ni = integ.m, len(integ.iface)
        r = np.random.default_rng(ratio).standard_normal((m, ni))
        G = _dense_window(integ, kind)
        ref = np.linalg.solve(G, r.ravel()).reshape(m, ni)
        got = integ._ph_solve(r) if kind == "ph" else integ._cons_solve(r)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
        # the solve leaves its right-hand side alone
        assert np.array_equal(r, np.random.default_rng(ratio).standard_normal((m, ni)))


def test_the_conserving_load_is_twice_the_trapezoidal_mean_less_the_start() -> None:
    """``lamB_m = 2 lam_mean - lamB_0``, ``lam_mean = (lam_0/2 + lam_1 + ... + lam_{m-1} +
    lam_m/2) / m`` (the trapezoidal mean of the window's multipliers): with ``lam_0 = 1``,
    ``lamB_0 = 3``, increments 1, 2, 3, 4 (``lam = 1, 2, 3, 4, 5``): the mean 3, the load 3.
    Exact."""
    integ = _integ("conserving")
    ni = len(integ.iface)
    integ.lam0, integ.lamB0 = np.ones(ni), 3.0 * np.ones(ni)
    dlam = np.arange(1.0, 5.0)[:, None] * np.ones(ni)
    assert np.array_equal(integ._cons_load(dlam), 3.0 * np.ones(ni))
    integ.lamB0 = np.zeros(ni)
    assert np.array_equal(integ._cons_load(dlam), 6.0 * np.ones(ni))


# ----------------------------------------------------------------- the windows
def _windows(integ) -> list[dict]:  # noqa: ANN001
    """Wrap ``advance``: each window's start and end states and multipliers."""
    out: list[dict] = []
    advance = integ.advance

    def wrapped(w, hist):  # noqa: ANN001, ANN202
        start = {"sa": integ.sa, "sc": integ.sc, "lam0": integ.lam0.copy(),
                 "lamB0": integ.lamB0.copy()}
        res = advance(w, hist)
        out.append({**start, "sa1": integ.sa, "sc1": integ.sc, "lam_m": integ.lam0.copy(),
                    "lamB_m": integ.lamB0.copy(), "vz": integ._vz.copy(),
                    "lams": integ._lams.copy()})
        return res

    integ.advance = wrapped
    return out


def _resid(sub, s: State) -> np.ndarray:  # noqa: ANN001
    return sub.F - sub.K @ s.u - sub.C @ s.v - sub.M @ s.a


@pytest.mark.parametrize("coupling", COUPLINGS)
def test_every_window_meets_its_interface_conditions(coupling) -> None:
    """Bridge cut, ratio 4, the coach rolling on, tol 1e-12 (75 windows). At every window end
    B's equation holds with the load ``-lamB_m`` on the duplicated DOFs and nothing elsewhere,
    and A's on the massless copies with ``lam_m`` (the cut springs' force on them); GC and PH
    load B with A's last multiplier. The interface condition of each coupling, from the
    velocities alone: PH every fine step on B's final interpolated velocity; GC at ``T_m`` on
    B's final velocity; the conserving coupling ``v_z,j-1 + v_z,j = Q (v_B0 + v_Bm)`` at every
    fine step, the copies on B's interface displacement at the window end, and B's load the
    mean rule (twice the trapezoidal mean less the start). Measured: A's equation 1.8e-15 and
    B's 1.3e-12 of the largest multiplier (bound 1e-8); the conditions 1.3e-10 (GC), 2.7e-12
    (PH), 2.2e-10 (conserving) of the largest interface velocity (bound 3e-9: the tolerance
    1e-9 is relative to each window's scale)."""
    integ = _integ(coupling, **{"solver.tol": 1e-9, "solver.max_iter": 50})
    rec = _windows(integ)
    h = _quiet_run(integ)
    assert len(rec) == integ.n_windows == 75 and integ.unconverged == 0
    A, B, z, i, m = integ.asys, integ.csys, integ.zpos, integ.iface, integ.m
    lam_scale = max(np.abs(w["lam_m"]).max() for w in rec)
    v_scale = max(np.abs(w["sc1"].v[i]).max() for w in rec)
    tau = np.arange(1, m + 1)[:, None] / m
    for w in rec:
        rb = _resid(B, w["sc1"])
        on_b = np.zeros(B.n)
        on_b[i] = w["lamB_m"]
        np.testing.assert_allclose(rb, on_b, rtol=0, atol=1e-8 * lam_scale)
        np.testing.assert_allclose(-_resid(A, w["sa1"])[z], w["lam_m"], rtol=0,
                                   atol=1e-8 * lam_scale)
        assert np.array_equal(w["lams"][-1], w["lam_m"])
        assert np.array_equal(w["vz"][-1], w["sa1"].v[z])
        vB0, vBm = w["sc"].v[i], w["sc1"].v[i]
        if coupling == "ph":
            target = (1 - tau) * vB0 + tau * vBm
            np.testing.assert_allclose(w["vz"], target, rtol=0, atol=3e-9 * v_scale)
        elif coupling == "gc":
            np.testing.assert_allclose(w["vz"][-1], vBm, rtol=0, atol=3e-9 * v_scale)
        else:
            prev = np.vstack([w["sa"].v[z], w["vz"][:-1]])
            np.testing.assert_allclose(prev + w["vz"], np.tile(vB0 + vBm, (m, 1)), rtol=0,
                                       atol=3e-9 * v_scale)
            u_scale = np.abs(w["sc1"].u[i]).max()
            np.testing.assert_allclose(w["sa1"].u[z], w["sc1"].u[i], rtol=0,
                                       atol=1e-10 * u_scale)
            lams = np.vstack([w["lam0"], w["lams"]])
            trap = (0.5 * lams[0] + lams[1:-1].sum(axis=0) + 0.5 * lams[-1]) / m
            np.testing.assert_allclose(0.5 * (w["lamB0"] + w["lamB_m"]), trap, rtol=0,
                                       atol=1e-12 * lam_scale)
        if coupling != "conserving":
            assert np.array_equal(w["lamB_m"], w["lam_m"])
    # the iterations: every window converged within 50 corrections, the pass counts recorded
    assert np.array_equal(h.iterations, integ.iters) and (h.iterations >= 2).all()


def test_the_first_multiplier_is_the_cut_springs_force() -> None:
    """``begin``: ``lam_0`` is the cut springs' force on the copies, ``K[z, F] u_F + Kc u_z
    + C[z, F] v_F + Cc v_z`` (bridge cut, written out from the system's matrices and
    ``cut_springs``), for an arbitrary state (random ``u``, ``v``, ``a``: the copies are
    massless, so ``a`` does not enter); B's load at the start is the same (``lamB_0``).
    Measured: 1.5e-16 of the largest entry."""
    integ = _integ("conserving")
    system, p = integ.sys, integ.part
    rng = np.random.default_rng(5)
    st = State(*(rng.standard_normal(system.n) for _ in range(3)))
    hist = History.empty(integ.n_rows, integ.dt, integ.rec, system.contacts.n, integ.rec_w)
    integ.begin(st, hist)
    Kc, Cc = cut_springs(system, "bridge", p.C)
    zg = p.C[integ.iface]
    ii = np.ix_(integ.iface, integ.iface)
    K, C = system.K.tocsr(), system.C.tocsr()
    ref = (K[zg][:, p.F] @ st.u[p.F] + Kc[ii] @ st.u[zg]
           + C[zg][:, p.F] @ st.v[p.F] + Cc[ii] @ st.v[zg])
    np.testing.assert_allclose(integ.lam0, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    assert np.array_equal(integ.lamB0, integ.lam0)
    assert integ.work == 0.0 and integ.rate_work == 0.0 and integ.unconverged == 0


# ----------------------------------------------------------------- recording
@pytest.mark.parametrize("partition", ["bridge", "rail"])
def test_the_history_is_the_subsystems_motion(partition) -> None:
    """GC, ratio 4, every 5th DOF recorded and the first DOF of each subsystem, the same DOFs
    also in displacement only (``rec_w``). At every window end the history's row is the full
    state (A's DOFs from A, C's from B); inside a window C's rows are the cubic Hermite
    interpolation of B's two end states (written out here: ``h00 = 2 t^3 - 3 t^2 + 1``...),
    its velocity that cubic's derivative and its acceleration linear; the displacement-only
    record is the recorded displacement. Measured: exactly 0 (the same arithmetic), bound
    1e-12 of the largest term."""
    system = _system(**{"solver.coupling": "gc", "solver.partition": partition})
    probe = LagrangeMTS(system, np.zeros(0, dtype=np.int64))
    p = probe.part
    first_a = np.sort(np.concatenate([p.F, p.C[probe.iface]]))[0]  # A's first DOF
    # every 5th DOF, C's first (C-local 0) and A's first (A-local 0: in F on the pad cut)
    rec = np.unique(np.concatenate([np.arange(0, system.n, 5), [p.C[0], first_a]]))
    assert (first_a in p.F) == (partition == "rail")
    integ = LagrangeMTS(system, rec)
    integ.rec_w = rec.copy()
    ends: list[State] = []
    h = _quiet_run(integ, observer=lambda t, s: ends.append(s))
    m, DT = integ.m, integ.DT
    assert len(ends) == integ.n_windows and h.u.shape[0] == integ.n_out + 1
    assert np.array_equal(h.w, h.u)
    for w, s in enumerate(ends):
        row = (w + 1) * m
        for got, full in ((h.u, s.u), (h.v, s.v), (h.a, s.a)):
            scale = np.abs(full[rec]).max()
            np.testing.assert_allclose(got[row], full[rec], rtol=0, atol=1e-12 * scale)
    # C's recorded DOFs inside the windows
    cmask = np.isin(rec, integ.part.C)
    assert cmask.sum() > 0 and (~cmask).sum() > 0
    t = np.arange(1, m) / m
    h00, h10 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t
    h01, h11 = -2 * t**3 + 3 * t**2, t**3 - t**2
    d00, d10 = (6 * t**2 - 6 * t) / DT, 3 * t**2 - 4 * t + 1
    d01, d11 = (-6 * t**2 + 6 * t) / DT, 3 * t**2 - 2 * t
    for w in range(1, len(ends)):
        s0, s1 = ends[w - 1], ends[w]
        rows = slice(w * m + 1, (w + 1) * m)
        c = rec[cmask]
        u = (h00[:, None] * s0.u[c] + h10[:, None] * DT * s0.v[c] + h01[:, None] * s1.u[c]
             + h11[:, None] * DT * s1.v[c])
        v = (d00[:, None] * s0.u[c] + d10[:, None] * s0.v[c] + d01[:, None] * s1.u[c]
             + d11[:, None] * s1.v[c])
        a = (1 - t)[:, None] * s0.a[c] + t[:, None] * s1.a[c]
        su = max(np.abs(s0.u[c]).max(), np.abs(s1.u[c]).max(), DT * np.abs(s0.v[c]).max(),
                 DT * np.abs(s1.v[c]).max())
        for got, ref, scale in ((h.u[rows][:, cmask], u, su), (h.v[rows][:, cmask], v, su / DT),
                                (h.a[rows][:, cmask], a, np.abs(a).max())):
            np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("partition", ["bridge", "rail"])
def test_the_ground_recorded_reads_zero(partition) -> None:
    """A recorded DOF of -1 (the ground) is neither A's nor B's: it reads 0 in every row of
    ``u``, ``v``, ``a`` and ``w``, while the DOFs recorded with it (A's first two, B's first)
    move."""
    system = _system(**{"solver.coupling": "gc", "solver.partition": partition})
    probe = LagrangeMTS(system, np.zeros(0, dtype=np.int64))
    a_dofs = np.sort(np.concatenate([probe.part.F, probe.part.C[probe.iface]]))
    rec = np.array([-1, *a_dofs[:2], probe.part.C[0]], dtype=np.int64)
    integ = LagrangeMTS(system, rec)
    integ.rec_w = rec.copy()
    h = _quiet_run(integ)
    for x in (h.u, h.v, h.a, h.w):
        assert not np.any(x[:, 0]) and np.all(np.abs(x[1:, 1:]).max(axis=0) > 0)


# ----------------------------------------------------------------- refusals, warnings, ends
def test_the_history_is_cut_to_the_steps_asked_for() -> None:
    """``t_end = 0.0302`` at ``dt = 1e-4``, ratio 4: 302 steps, 76 windows (304 fine steps
    run), the history cut to the 303 rows of the steps asked for; the iterations one per
    window. ``t_end = dt``: one step, one window, two rows."""
    integ = _integ("ph", **{"solver.t_end": 0.0302})
    h = _quiet_run(integ)
    assert (integ.n_out, integ.n_windows, integ.n_steps, integ.n_rows) == (302, 76, 304, 304)
    assert h.u.shape[0] == 303 and len(h.iterations) == 76
    # one step (t_end = dt): one window, the history its two rows
    integ = _integ("ph", **{"solver.t_end": 1e-4})
    h = _quiet_run(integ)
    assert (integ.n_out, integ.n_windows, integ.n_steps, integ.n_rows) == (1, 1, 4, 4)
    assert h.u.shape[0] == 2 and len(h.iterations) == 1


@pytest.mark.parametrize("coupling", COUPLINGS)
@pytest.mark.parametrize("max_iter", [1, 3])
def test_windows_that_do_not_converge_are_counted_and_warned(coupling, max_iter) -> None:
    """``tol = 0`` (set on the integrator: the case refuses it): no window converges, each
    takes all its corrections: ``1 + max_iter`` A solves a fine step (GC) or A passes (PH,
    conserving) in every one of the 75 windows, and the warning says so, whole, from the
    line of this file that called ``run`` (not a line of ttbs: ``run`` -> the loop ->
    ``finish``)."""
    integ = _integ(coupling, **{"solver.max_iter": max_iter})
    integ.s = integ.s.model_copy(update={"tol": 0.0})  # below the case's bound: a unit test
    msg = (f"75 of 75 windows: the interface velocity of the '{coupling}' coupling did not "
           f"reach solver.tol = 0 in solver.max_iter = {max_iter} corrections (the "
           "wheels on the interface): raise max_iter, or lower solver.ratio")
    with pytest.warns(UserWarning, match="^" + re.escape(msg) + "$") as rec:
        line = sys._getframe().f_lineno + 1
        h = integ.run()
    assert len(rec) == 1 and integ.unconverged == 75
    assert (rec[0].filename, rec[0].lineno) == (__file__, line)
    assert np.array_equal(h.iterations, np.full(75, 1 + max_iter))


def test_a_resume_keeps_the_unconverged_count() -> None:
    """GC, ``tol = 0`` (no window converges), saved before window 40 of 75 and resumed: the
    40 unconverged windows before the stop are counted with the 35 after it (the warning
    says 75 of 75, whole), and the histories are the run's without a stop."""
    system = _system(**{"solver.coupling": "gc", "solver.max_iter": 1})
    rec = np.arange(0, system.n, 7, dtype=np.int64)

    def integ():  # noqa: ANN202
        out = LagrangeMTS(system, rec)
        out.s = out.s.model_copy(update={"tol": 0.0})
        return out

    ref = _quiet_run(integ())
    cap = _Capture(40)
    _quiet_run(integ(), checkpoint=cap)
    assert cap.data["integ"]["unconverged"] == 40
    msg = ("75 of 75 windows: the interface velocity of the 'gc' coupling did not reach "
           "solver.tol = 0 in solver.max_iter = 1 corrections")
    with pytest.warns(UserWarning, match="^" + re.escape(msg)):
        h = integ().run(resume=cap.data)
    for x, y in ((h.u, ref.u), (h.P, ref.P), (h.iterations, ref.iterations)):
        assert np.array_equal(x, y)


def test_the_warning_of_a_case_names_the_call_of_simulate() -> None:
    """Through the API (``ttbs.simulate`` -> ``Integrator.run`` -> the loop -> ``finish``, one
    frame more than a direct ``run``): GC with ``max_iter = 1`` at the case's smallest
    ``tol = 1e-14`` leaves every window of the coach on the bridge unconverged (75 of 75,
    measured), and the warning names this file's line that called ``simulate``."""
    case = load_case("default").with_updates({**SMALL, "solver.coupling": "gc",
                                              "solver.max_iter": 1, "solver.tol": 1e-14})
    msg = ("75 of 75 windows: the interface velocity of the 'gc' coupling did not reach "
           "solver.tol = 1e-14 in solver.max_iter = 1 corrections")
    with pytest.warns(UserWarning, match="^" + re.escape(msg)) as rec:
        line = sys._getframe().f_lineno + 1
        ttbs.simulate(case)
    mine = [r for r in rec if str(r.message).startswith(msg)]
    assert len(mine) == 1 and (mine[0].filename, mine[0].lineno) == (__file__, line)


def _structure_alone(coupling: str, ratio: int = 4):  # noqa: ANN202
    """The one-span structure alone, undamped (``free_vibration_case``: the train far away,
    no load on the structure), 0.03 s (76 windows at ratio 4), bridge cut."""
    fv = free_vibration_case(load_case("default").with_updates(SMALL), vehicle=False,
                             periods=0.15)
    key = ("alone", coupling, ratio)
    if key not in _CACHE:
        _CACHE[key] = build_system(fv.with_updates({
            "solver.coupling": coupling, "solver.ratio": ratio, "solver.max_iter": 1}))
    return _CACHE[key]


@pytest.mark.parametrize(("coupling", "ratio"),
                         [("gc", 4), ("gc", 1), ("ph", 4), ("conserving", 4)])
def test_a_linear_window_converges_in_one_correction(coupling, ratio) -> None:
    """Without wheels both subsystems are linear and the interface operators are exact: the
    first correction solves each coupling's interface problem (GC's fine step with B's
    provisional link, PH's and the conserving coupling's window systems, the latter's
    right-hand side with ``lamB_0 != lam_0``: 2.3e3 of 8e4 N here) to round-off, so with
    ``max_iter = 1`` every window of the free vibration (displaced at rest,
    ``undamped_start``) meets ``tol = 1e-12``: 2 passes each (GC: 2 A solves a fine step,
    ratio 1 as well), none unconverged, no warning. Measured: every window meets 1e-14."""
    system = _structure_alone(coupling, ratio)
    _, _, init = undamped_start(system)
    integ = LagrangeMTS(system, np.zeros(0, dtype=np.int64))
    integ.s = integ.s.model_copy(update={"tol": 1e-12})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        h = integ.run(initial=init)
    assert integ.unconverged == 0 and integ.n_windows == (76 if ratio == 4 else 301)
    assert np.array_equal(h.iterations, np.full(integ.n_windows, 2))


@pytest.mark.parametrize("coupling", COUPLINGS)
def test_a_structure_at_rest_meets_even_tol_zero(coupling) -> None:
    """The structure alone at rest under no load stays at rest to the last bit, every
    residual exactly 0: it meets ``tol = 0`` (a residual at most the tolerance converges) at
    the first check of every window: 2 passes each, no warning."""
    integ = LagrangeMTS(_structure_alone(coupling), np.zeros(0, dtype=np.int64))
    integ.s = integ.s.model_copy(update={"tol": 0.0})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        h = integ.run()
    assert integ.unconverged == 0
    assert np.array_equal(h.iterations, np.full(76, 2))
    for x in (integ.sa.u, integ.sa.v, integ.sc.u, integ.sc.v, integ.lam0, integ.lamB0):
        assert not np.any(x)


@pytest.mark.parametrize("coupling", ["gc", "ph"])
def test_the_tolerance_is_relative_to_the_copies_velocity_too(coupling) -> None:
    """The tolerance is relative to the largest interface velocity, the copies' at the
    window's start among them: from the copies at 1 m/s against B at rest (no load: B's
    free motion is zero, the floor ``1e-9 m / DT`` alone would ask for 2.5e-18 m/s), the
    first window's one correction, exact to round-off (measured: a residual between 1e-15
    and 1e-14 m/s), meets ``tol = 1e-12``; the copies then move with B."""
    system = _structure_alone(coupling)
    integ = LagrangeMTS(system, np.zeros(0, dtype=np.int64))
    integ.s = integ.s.model_copy(update={"tol": 1e-12})
    hist = History.empty(integ.n_rows, integ.dt, integ.rec, system.contacts.n, integ.rec_w)
    n = system.n
    integ.begin(State(np.zeros(n), np.zeros(n), np.zeros(n)), hist)
    v = integ.sa.v.copy()
    v[integ.zpos] = 1.0
    integ.sa = State(integ.sa.u, v, integ.sa.a)
    integ.advance(0, hist)
    assert integ.unconverged == 0 and integ.iters[0] == 2
    vb = integ.sc.v[integ.iface]
    assert 0 < np.abs(vb).max() < 1e-3  # B set moving by the copies (1.2e-4 m/s measured)
    np.testing.assert_allclose(integ._vz[-1], vb, rtol=0, atol=1e-12)


def test_the_conserving_corrections_on_the_bridge_cut_are_plain_newton_steps() -> None:
    """Bridge cut (the wheels on A's rails, off the interface): ``G``'s Newton step contracts
    the residual by more than a factor 10, so the IQN-ILS corrections are never taken: the
    run with them is the run without to the last bit, and both converge (tol 1e-9) in at most
    3 corrections a window (measured: 3 in 74 of the 75 windows, 2 in one)."""
    system = _system(**{"solver.coupling": "conserving", "solver.tol": 1e-9,
                        "solver.max_iter": 50})
    rec = np.arange(0, system.n, 5, dtype=np.int64)
    runs = []
    for qn in (True, False):
        integ = LagrangeMTS(system, rec)
        integ.qn_corrections = qn
        runs.append((_quiet_run(integ), integ.unconverged))
    (h1, n1), (h0, n0) = runs
    assert n1 == n0 == 0 and (h0.iterations <= 4).all()
    for x, y in ((h1.u, h0.u), (h1.P, h0.P), (h1.iterations, h0.iterations)):
        assert np.array_equal(x, y)


def test_the_iqn_ils_corrections_take_fewer_passes_on_the_pad_cut() -> None:
    """Pad cut (the wheels on the interface: ``G`` alone contracts slowly), ratio 20, 0.02 s
    (10 windows), tol 1e-8, ``max_iter = 20``: with the IQN-ILS corrections 156 passes
    (15-16 a window after the first), without 209 (most windows at ``max_iter``)
    (docs/mts.md: 15.4 against 21.0 over 0.2 s). Bound: fewer than 0.85 of the plain
    passes."""
    system = _system(**{"solver.coupling": "conserving", "solver.partition": "rail",
                        "solver.ratio": 20, "solver.t_end": 0.02})
    total = {}
    for qn in (True, False):
        integ = LagrangeMTS(system, np.zeros(0, dtype=np.int64))
        integ.qn_corrections = qn
        total[qn] = int(_quiet_run(integ).iterations.sum())
    assert total[False] >= 200 and total[True] < 0.85 * total[False]


def test_the_conserving_window_stops_at_twice_the_tolerance() -> None:
    """The conserving coupling's residual, ``v_z,j-1 + v_z,j - Q (v_B0 + v_Bm)`` (two
    velocities), is checked against twice ``tol`` of the window's scale (the largest of B's
    free interpolated velocity, the copies' at the start, and ``1e-9 m / DT``). Recomputed
    here from window 10's passes (A's copy velocities, B's free end velocity and ``W_B``, the
    load rule ``2 lam_mean - lamB_0``; the first 10 windows run as the case says) with no
    tolerance (3 corrections): its first correction leaves the residual ``rho`` of the scale;
    ``tol = rho / 2.5`` (``rho > 2 tol``) takes another correction, ``tol = rho / 1.9`` stops
    after the first (2 passes). Measured: rho = 0.32 of the scale 0.035 m/s, the next two
    corrections 2.2e-2 and 8.1e-4 (pad cut: the wheels on the interface)."""
    system = _system(**{"solver.coupling": "conserving", "solver.partition": "rail"})

    def window(tol: float):  # noqa: ANN202
        integ = LagrangeMTS(system, np.zeros(0, dtype=np.int64))
        integ.qn_corrections = False
        state, _ = integ.initial_state()
        hist = History.empty(integ.n_rows, integ.dt, integ.rec, system.contacts.n,
                             integ.rec_w)
        integ.begin(state, hist)
        for w in range(10):
            integ.advance(w, hist)
        integ.s = integ.s.model_copy(update={"tol": tol, "max_iter": 3})
        passes, coarse = [], []
        a_pass, c_step = integ._a_pass, integ.coarse.step

        def rec_pass(sa, wb, lam0, dlam=None):  # noqa: ANN001, ANN202
            out = a_pass(sa, wb, lam0, dlam)
            passes.append((None if dlam is None else dlam.copy(), out[1].copy()))
            return out

        def rec_step(*args):  # noqa: ANN002, ANN202
            out = c_step(*args)
            coarse.append(out[0])
            return out

        integ._a_pass, integ.coarse.step = rec_pass, rec_step
        start = (integ.sa, integ.sc, integ.lam0.copy(), integ.lamB0.copy())
        integ.advance(10, hist)
        return integ, start, passes, coarse

    integ, (sa, sc, lam0, lamB0), passes, coarse = window(1e-14)
    assert len(passes) == 4 and integ.iters[10] == 4
    m, i, z, W = integ.m, integ.iface, integ.zpos, integ.W_B
    vB0, vBf = sc.v[i], coarse[0].v[i]
    tau = np.arange(1, m + 1)[:, None] / m
    scale = max(np.abs((1 - tau) * vB0 + tau * vBf).max(), np.abs(sa.v[z]).max(),
                1e-9 / integ.DT)
    rho = []
    for dlam, g in passes[1:]:
        lamB_m = 2.0 * (lam0 + (dlam[:-1].sum(axis=0) + 0.5 * dlam[-1]) / m) - lamB0
        vBm = vBf - W @ (lamB_m - lamB0)
        r = (vB0 + vBm)[None, :] - np.vstack([sa.v[z], g[:-1]]) - g
        rho.append(np.abs(r).max() / scale)
    assert 1e-2 < rho[0] < 0.5 and rho[1] < rho[0] / 5  # the wheels' effect, contracting
    for tol, n_passes in ((rho[0] / 2.5, 3), (rho[0] / 1.9, 2)):
        integ, *_ = window(tol)
        assert integ.iters[10] == n_passes and integ.unconverged == 0, tol


@pytest.mark.parametrize("coupling", COUPLINGS)
def test_converged_windows_warn_nothing(coupling) -> None:
    """``tol = 0.5``: the first correction meets it in every window: 2 passes (GC: 2 A solves
    a fine step) each, counted as integers, no warning."""
    integ = _integ(coupling, **{"solver.tol": 0.5, "solver.max_iter": 5})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        h = integ.run()
    assert integ.unconverged == 0
    assert np.array_equal(h.iterations, np.full(75, 2)) and h.iterations.dtype == np.int64


def test_counters_name_the_cut() -> None:
    """The counters: A's own DOFs (the copies not counted) and the duplicated DOFs, whole
    (bridge cut: 476 + 32 = 508, the system's DOFs; pads: 356 and 86); the steps asked for;
    B's solves one a window plus one at setup."""
    for partition, nf, ni in (("bridge", 476, 32), ("rail", 356, 86)):
        integ = _integ("gc", partition)
        h = _quiet_run(integ)
        c = h.counters
        assert set(c) == {"factorizations", "solves", "contact_solves", "green_columns",
                          "n_steps", "n_dof_fine", "n_dof_coarse", "solves_fine",
                          "solves_coarse", "n_interface"}
        assert (c["n_dof_fine"], c["n_interface"]) == (nf, ni)
        assert c["n_dof_fine"] + c["n_dof_coarse"] == integ.sys.n == 508
        assert c["n_steps"] == 300
        assert c["solves"] == c["solves_fine"] + c["solves_coarse"]


def test_a_diverged_subsystem_is_reported_with_its_step() -> None:
    """``check``: a non-finite displacement in A names the fine step, in B the coarse one,
    whole."""
    integ = _integ("gc")
    _quiet_run(integ)
    sa, sc = integ.sa, integ.sc
    integ.sa = State(np.full_like(sa.u, np.nan), sa.v, sa.a)
    tail = r" s\) or check the case for a negative or huge parameter$"
    with pytest.raises(SolverError, match=r"^the solution diverged at t = 0\.03 s: reduce "
                                          r"solver\.ratio or solver\.dt \(now 0\.0001" + tail):
        integ.check(0.03)
    integ.sa = sa
    integ.check(0.03)  # finite again
    integ.sc = State(np.full_like(sc.u, np.inf), sc.v, sc.a)
    with pytest.raises(SolverError, match=r"^the solution diverged at t = 0\.03 s: reduce "
                                          r"solver\.ratio or solver\.dt \(now 0\.0004" + tail):
        integ.check(0.03)
    integ.sc = sc
    integ.bufP = np.full_like(integ.bufP, np.nan)
    with pytest.raises(SolverError, match=r"\(now 0\.0001 s\)"):
        integ.check(0.03)


@pytest.mark.parametrize("coupling", ["ph", "conserving"])
def test_the_refusal_names_both_limits(coupling, monkeypatch) -> None:
    """The size guard, whole, with each limit alone binding (lowered here): bridge cut, 32
    interface DOFs, ratio 20: ``20 * 32^2 = 20480`` entries (0.16 MB) and ``0.5 * 400 *
    32^3 = 6.6e6`` operations. GC keeps no such matrices: not refused."""
    msg = (f"solver.coupling: {coupling!r} needs 20 interface matrices of 32 x 32 here "
           "(0 MB, 6.6e+06 operations to set up): use 'gc', a smaller solver.ratio, or "
           "partition 'bridge'")
    system = _system(**{"solver.coupling": coupling, "solver.ratio": 20})
    for op, setup in ((20479, 1e12), (1e12, 6.5e6)):
        monkeypatch.setattr(gcmod, "MAX_OPERATOR", op)
        monkeypatch.setattr(gcmod, "MAX_SETUP", setup)
        with pytest.raises(CaseError, match="^" + re.escape(msg) + "$"):
            LagrangeMTS(system, np.zeros(0, dtype=np.int64))
    # at the limits exactly: accepted
    monkeypatch.setattr(gcmod, "MAX_OPERATOR", 20480)
    monkeypatch.setattr(gcmod, "MAX_SETUP", 0.5 * 400 * 32**3)
    LagrangeMTS(system, np.zeros(0, dtype=np.int64))
    monkeypatch.setattr(gcmod, "MAX_OPERATOR", 1.0)
    monkeypatch.setattr(gcmod, "MAX_SETUP", 1.0)
    LagrangeMTS(_system(**{"solver.coupling": "gc", "solver.ratio": 20}),
                np.zeros(0, dtype=np.int64))


def test_the_refusal_rounds_the_megabytes() -> None:
    """The size in the refusal is ``m n_i^2`` 8-byte numbers in MB (1e6 bytes) to the unit:
    pad cut (86 interface DOFs), ratio 46875: 2773.5 MB exactly, shown 2774 (Python's
    rounding, half to even)."""
    system = _system(**{"solver.coupling": "ph", "solver.partition": "rail",
                        "solver.ratio": 46875})
    with pytest.raises(CaseError, match=r"^solver\.coupling: 'ph' needs 46875 interface "
                                        r"matrices of 86 x 86 here \(2774 MB, 7\.0e\+14 "):
        LagrangeMTS(system, np.zeros(0, dtype=np.int64))


# ----------------------------------------------------------------- the cut
def test_the_pad_cut_springs_are_the_pads() -> None:
    """Pad cut with other pads on the bridge (``k = 1e8``, ``c = 1e5``) than on the approaches
    (the default 1.3e8, 1.5e5): the cut springs' terms on C are diagonal, on each sleeper
    the pad of its stack (exact), and nothing on the other DOFs but the pad of a fixed rail
    end (a spring to the ground, C's own: not duplicated)."""
    base = load_case("default").with_updates({**SMALL, "solver.partition": "rail"})
    layers = [lay.model_dump(exclude_none=True) for lay in base.track.bridge_layers]
    layers[0] = dict(layers[0], k=1e8, c=1e5)
    system = build_system(base.with_updates({"track.bridge_layers": layers}))
    part, A, B, zpos, iface = dual_subsystems(system, "rail")
    Kc, Cc = cut_springs(system, "rail", part.C)
    for X, vals in ((Kc, {1e8, 1.3e8}), (Cc, {1e5, 1.5e5})):
        X = sp.coo_matrix(X)
        X.eliminate_zeros()
        assert np.array_equal(X.row, X.col)  # diagonal
        on = np.isin(X.row, iface)
        assert set(np.round(X.data[on], 6)) == vals
        assert (~on).sum() <= 2 and np.isin(np.round(X.data[~on], 6), list(vals)).all()
        assert on.sum() == len(iface) == 86


def test_the_pad_cut_springs_of_the_3d_track_are_its_vertical_pads() -> None:
    """The 3D track (two rails on sleeper beams over a 12 m spine girder, 6 m approaches),
    pads ``k = 5e7``, ``c = 6e4``: the cut springs' terms on C are diagonal, the vertical
    pad on each of the 78 duplicated sleeper seats (exact); the lateral pads hold the rails to
    the ground and have no C-side terms (doubling them changes nothing on C)."""
    section = {"E": 3.45e10, "G": 1.44e10, "A": 8.89, "Iy": 10.95, "Iz": 95.0, "J": 24.0,
               "mass": 33900.0, "mass_polar": 4.0e5}
    system = build_system(load_case({
        "train": {"speed_kmh": 300.0, "vehicles": [{"type": "ice3-coach"}]},
        "track": {"model": "layered3d", "approach": [6.0, 6.0],
                  "pad": {"k": 5e7, "c": 6e4}},
        "bridge": {"model": "girder3d", "spans": [12.0], "section": section},
        "solver": {"method": "mts", "ratio": 4, "partition": "rail", "coupling": "gc",
                   "t_end": 0.01}}))
    part, A, B, zpos, iface = dual_subsystems(system, "rail")
    Kc, Cc = cut_springs(system, "rail", part.C)
    for X, val in ((Kc, 5e7), (Cc, 6e4)):
        X = sp.coo_matrix(X)
        X.eliminate_zeros()
        assert np.array_equal(X.row, X.col)
        assert np.isin(iface, X.row).all() and len(iface) == 78
        np.testing.assert_allclose(X.data, val, rtol=1e-12)


def test_the_bridge_cut_needs_the_bridge_first() -> None:
    """``cut_springs`` on the bridge cut refuses C's DOFs in another order, whole."""
    system = _system(**{"solver.coupling": "gc"})
    part, *_ = dual_subsystems(system, "bridge")
    with pytest.raises(AssertionError,
                       match=r"^the bridge's DOFs are not the first of the structure$"):
        cut_springs(system, "bridge", part.C[::-1].copy())


def test_a_split_that_does_not_add_up_is_refused(monkeypatch) -> None:
    """``dual_subsystems`` checks that A and B add up to the system's matrices (any cut
    springs cancel in the sum: the check guards the split itself). With A's and B's matrices
    embedded 1e-10 too large (relative) the split is refused, whole; 1e-13 is accepted (the
    bound is 1e-12 of the largest entry)."""
    system = _system(**{"solver.coupling": "gc"})
    real = gcmod._embed
    for excess, refused in ((1e-10, True), (1e-13, False)):
        def scaled(X, rows, n, e=excess):  # noqa: ANN001, ANN202
            return (1.0 + e) * real(X, rows, n)

        monkeypatch.setattr(gcmod, "_embed", scaled)
        if refused:
            with pytest.raises(AssertionError, match=r"^the dual split does not add up to the "
                                                     r"system's matrices$"):
                dual_subsystems(system, "bridge")
        else:
            dual_subsystems(system, "bridge")
    monkeypatch.undo()
    # a massless copy takes no weight: A's load is zero on the copies, B keeps the deck's
    part, A, B, zpos, iface = dual_subsystems(system, "bridge")
    assert np.all(A.F[zpos] == 0.0) and np.array_equal(B.F, system.F[part.C])
    assert A.M.nnz == sp.csr_matrix(A.M.toarray()).nnz  # no stored zeros left
    assert A.K.nnz == sp.csr_matrix(A.K.toarray()).nnz


# ----------------------------------------------------------------- checkpoints
class _Capture:
    """A checkpoint that keeps the payload saved before unit ``at`` (a deep copy, and the
    snapshot as handed over)."""

    every = 0.0

    def __init__(self, at: int) -> None:
        self.at, self.data, self.raw = at, None, None

    def save(self, data) -> None:  # noqa: ANN001
        if data["next_unit"] == self.at:
            self.data = copy.deepcopy(data)
            self.raw = data["integ"]


def _long(coupling: str):  # noqa: ANN202
    """Ratio 8, 0.06 s: 75 windows, 64 a block of geometry (512 fine steps)."""
    system = _system(**{"solver.coupling": coupling, "solver.ratio": 8, "solver.t_end": 0.06})
    rec = np.arange(0, system.n, 7, dtype=np.int64)
    return system, rec


@pytest.mark.parametrize("coupling", COUPLINGS)
def test_a_resume_in_the_middle_of_a_block_changes_no_step(coupling) -> None:
    """Saved before window 70 (in the second block of the fine steps' geometry, which the
    resumed run computes again from its start), restored into a new integrator: the same
    histories, passes, counters and interface work to the last bit as the run without a
    stop. The snapshot holds the interface loads, the works and the unconverged count, and
    its pass counts are a copy (the run goes on without changing them). A checkpoint of GC
    or PH from before B's load and the rate work were kept (without ``lamB0`` and
    ``rate_work``) resumes to the same histories, B's load A's last multiplier, the rate work
    counted from the resume on (to 1e-12 of its size)."""
    system, rec = _long(coupling)
    integ = LagrangeMTS(system, rec)
    ref = _quiet_run(integ)
    assert (integ.m, integ.per_block, integ.n_windows) == (8, 64, 75)
    cap = _Capture(70)
    first = LagrangeMTS(system, rec)
    _quiet_run(first, checkpoint=cap)
    assert cap.data is not None
    snap = cap.data["integ"]
    assert set(snap) == {"sa", "sc", "lam0", "lamB0", "iters", "work", "rate_work",
                         "unconverged", "fine", "coarse"}
    assert snap["unconverged"] == 0 and (snap["iters"][:70] >= 2).all()
    assert not snap["iters"][70:].any() and not cap.raw["iters"][70:].any()
    assert snap["work"] != 0.0 and snap["rate_work"] != 0.0
    again = LagrangeMTS(system, rec)
    h = _quiet_run(again, resume=cap.data)
    for x, y in ((h.u, ref.u), (h.v, ref.v), (h.a, ref.a), (h.P, ref.P),
                 (h.iterations, ref.iterations)):
        assert np.array_equal(x, y)
    assert h.counters == ref.counters
    assert (again.work, again.rate_work) == (integ.work, integ.rate_work)
    assert np.array_equal(again.lam0, integ.lam0) and np.array_equal(again.lamB0, integ.lamB0)
    if coupling == "conserving":
        return
    old = copy.deepcopy(cap.data)
    del old["integ"]["lamB0"], old["integ"]["rate_work"]
    late = LagrangeMTS(system, rec)
    h2 = _quiet_run(late, resume=old)
    for x, y in ((h2.u, ref.u), (h2.v, ref.v), (h2.iterations, ref.iterations)):
        assert np.array_equal(x, y)
    assert late.rate_work == pytest.approx(integ.rate_work - snap["rate_work"],
                                           rel=1e-12, abs=1e-12 * abs(integ.rate_work))
    assert late.rate_work != integ.rate_work


def test_at_ratio_1_the_unconverged_warning_advises_the_tolerance() -> None:
    """At ratio 1 a lower ratio is no cure: the warning names a larger solver.tol."""
    integ = _integ("conserving", **{"solver.max_iter": 1, "solver.ratio": 1})
    integ.s = integ.s.model_copy(update={"tol": 0.0})
    with pytest.warns(UserWarning) as rec:
        integ.run()
    assert str(rec[-1].message).endswith(
        "(the wheels on the interface): raise max_iter, or a larger solver.tol (at ratio 1 "
        "what is left is round-off)")
