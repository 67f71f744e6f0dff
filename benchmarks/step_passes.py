"""The passes of a step that rounds 18 to 20 rewrote (and round 21 tried), each against the
form it replaced, side by side.

On a case's MTS partition (default ``viaduct-10x32``: its 2612-DOF fine and 1054-DOF coarse
subsystems), each pass is timed in a compiled loop, the old form and the new one alternated in
rounds (``--rounds``, 5), and the median of the per-round ratios printed with their spread
(the machine is shared and its speed drifts: only times taken seconds apart compare):

- the residual with unsigned indices on flat views (round 18's, written out below) against
  the same sums with signed indices on 2-D arrays (the form before, written out below);
- a solve and Newmark's update in one pass (``kernels._solve_onto_state``) against the solve
  into an array and then the update (the form before);
- F's load predicted from C's motion over ``kernels.interface_pattern`` (``_state_dots``)
  against the three pairs of CSR products a row of the form before.

Round 19 (where the factor is the sparse ``L D L^T``):

- the substitutions (``ldl.ldl_substitute``) with unsigned indices against the signed ones of
  the form before (written out below); the banded ones (``ldl.band_substitute``, where a
  subsystem has the band: the default case's C) multiplying by the pivots' inverses against
  dividing by the pivots;
- a step without contacts: the residual, the substitutions and the update as round 18 left
  them (signed indices; the update a pass of its own out of the factor's order, dividing by
  ``b dt``) against round 19's (the forward pass by position, then the back pass writing each
  DOF's new state as it goes, multiplying by ``1 / (b dt)``: ``kernels._back_onto_state``).

Round 20: the residual as ``kernels._residual_into`` sums it now, the stiffness's products
apart from the others (they were rounded together, ``docs/method.md``, "Rounding in the
residual"), against round 18's form.

Round 21, an experiment not adopted: the residual of the momentum form of the average
acceleration rule (``r1 = F2 + F1 - 2 K u1 + (4/dt) M v1``, the step's equilibrium put for
``M a1``: two values an entry, ``K`` and ``M``, and two a DOF) against today's three
(``docs/performance.md``, "Why 1.5 cannot be met"). It times the pass only: the values are
``K`` and ``V`` of today's arrays, so its sums are not today's residual.

Each pair is also checked to give the same numbers (the residual of round 18, the predicted
load and the substitutions to the last bit; round 20's residual, the update and the steps to
round-off). The figures are in ``docs/performance.md`` (rounds 18 to 20).

Usage: python benchmarks/step_passes.py [CASE] [--rounds R]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from numba import njit

import ttbs
from ttbs.fem import ldl
from ttbs.integrate import kernels
from ttbs.integrate.mts import MTSIntegrator
from ttbs.model.system import build_system
from ttbs.results import record_plan


@njit(cache=False)
def _residual_old(res, Rp, Ri, X3, S):
    """The symmetric residual pass before round 18: signed indices, 2-D reads."""
    for r in range(res.shape[0]):
        s0, s1, s2 = S[r, 0], S[r, 1], S[r, 2]
        q0 = Rp[r]
        acc = res[r]
        if q0 < Rp[r + 1]:
            acc += X3[q0, 0] * s0 + X3[q0, 1] * s1 + X3[q0, 2] * s2
        for q in range(q0 + 1, Rp[r + 1]):
            j = Ri[q]
            k0, k1, k2 = X3[q, 0], X3[q, 1], X3[q, 2]
            acc += k0 * S[j, 0] + k1 * S[j, 1] + k2 * S[j, 2]
            res[j] += k0 * s0 + k1 * s1 + k2 * s2
        res[r] = acc


@njit(cache=False)
def _residual_mixed(res, Rp, Ri, X3, S):
    """The symmetric residual pass of rounds 18 and 19: unsigned indices on flat views, the
    stiffness's products summed with the others (round 20 sums them apart)."""
    X = X3.reshape(X3.size)
    T = S.reshape(S.size)
    one, two, three = np.uint64(1), np.uint64(2), np.uint64(3)
    for r in range(res.shape[0]):
        r3 = three * np.uint64(r)
        s0, s1, s2 = T[r3], T[r3 + one], T[r3 + two]
        q0 = np.uint64(Rp[r])
        q1 = np.uint64(Rp[r + 1])
        acc = res[r]
        if q0 < q1:
            d = three * q0
            acc += X[d] * s0 + X[d + one] * s1 + X[d + two] * s2
        for q in range(q0 + one, q1):
            j = np.uint64(Ri[q])
            j3 = three * j
            q3 = three * q
            k0, k1, k2 = X[q3], X[q3 + one], X[q3 + two]
            acc += k0 * T[j3] + k1 * T[j3 + one] + k2 * T[j3 + two]
            res[j] += k0 * s0 + k1 * s1 + k2 * s2
        res[r] = acc


@njit(cache=False)
def _residual_two(res, Rp, Ri, X2, S, kr):
    """The symmetric pass of the momentum form: two values an entry (``K`` apart, as
    ``kernels._residual_into`` sums it) and two a DOF."""
    X = X2.reshape(X2.size)
    T = S.reshape(S.size)
    one, two = np.uint64(1), np.uint64(2)
    for r in range(res.shape[0]):
        r2 = two * np.uint64(r)
        s0, s1 = T[r2], T[r2 + one]
        q0 = np.uint64(Rp[r])
        q1 = np.uint64(Rp[r + 1])
        acc = res[r]
        kacc = kr[r]
        kr[r] = 0.0
        if q0 < q1:
            d = two * q0
            kacc += X[d] * s0
            acc += X[d + one] * s1
        for q in range(q0 + one, q1):
            j = np.uint64(Ri[q])
            j2 = two * j
            q2 = two * q
            k0, k1 = X[q2], X[q2 + one]
            kacc += k0 * T[j2]
            acc += k1 * T[j2 + one]
            kr[j] += k0 * s0
            res[j] += k1 * s1
        res[r] = acc + kacc


@njit(cache=False)
def _two_loop(F, Rp, Ri, X2, S, count):
    res = np.empty(F.shape[0])
    kr = np.zeros(F.shape[0])
    for _ in range(count):
        res[:] = F
        _residual_two(res, Rp, Ri, X2, S, kr)
    return res


@njit(cache=False)
def _residual_loop(form, F, Rp, Ri, X3, sym, S, count):
    """``form`` 0: before round 18; 1: rounds 18-19; 2: today's (``kernels._residual_into``)."""
    res = np.empty(F.shape[0])
    kr = np.zeros(F.shape[0])
    for _ in range(count):
        res[:] = F
        if form == 0:
            _residual_old(res, Rp, Ri, X3, S)
        elif form == 1:
            _residual_mixed(res, Rp, Ri, X3, S)
        else:
            kernels._residual_into(res, Rp, Ri, X3, sym, S, kr)
    return res


@njit(cache=False)
def _update_loop(old, kind, perm, Lp, Li, Lx, dinv, cbT, b, S, c, a0, a1, count):
    n = b.shape[0]
    iperm = np.argsort(perm)  # the DOF at each position (the sparse factor's passes)
    work, du = np.empty(n), np.empty(n)
    for _ in range(count):
        if old:
            ldl.factor_solve_into(kind, perm, Lp, Li, Lx, dinv, cbT, b, work, du)
            for i in range(n):
                x = du[i]
                vi, ai = S[i, 1], S[i, 2]
                S[i, 0] = S[i, 0] - x
                S[i, 1] = (-c[2] * vi - c[3] * ai) + a1 * x
                S[i, 2] = (-vi / c[0] - c[1] * ai) + a0 * x
        else:
            kernels._solve_onto_state(kind, perm, Lp, Li, Lx, dinv, cbT, iperm, b, work, S, c,
                                      a0, a1)
    return S


@njit(cache=False, inline="always")
def _pair_rows(Kp, Ki, Kx, Cp, Ci, Cx, x, y, i):
    """Row ``i`` of ``K x`` and of ``C y`` (CSR), the helper before round 18."""
    kx = 0.0
    for q in range(Kp[i], Kp[i + 1]):
        kx += Kx[q] * x[Ki[q]]
    cy = 0.0
    for q in range(Cp[i], Cp[i + 1]):
        cy += Cx[q] * y[Ci[q]]
    return kx, cy


@njit(cache=False)
def _predicted_old(rows, Kp, Ki, Kx, Cp, Ci, Cx, u, v, a, coef_k, coef_c, loads, count):
    """F's predicted load before round 18: three pairs of CSR products a row (int64 CSR)."""
    for _ in range(count):
        for i in range(rows.shape[0]):
            ku, cu = _pair_rows(Kp, Ki, Kx, Cp, Ci, Cx, u, u, i)
            kv, cv = _pair_rows(Kp, Ki, Kx, Cp, Ci, Cx, v, v, i)
            ka, ca = _pair_rows(Kp, Ki, Kx, Cp, Ci, Cx, a, a, i)
            for k in range(loads.shape[0]):
                loads[k, rows[i]] = -((coef_k[k, 0] * ku + coef_k[k, 1] * kv + coef_k[k, 2] * ka)
                                      + (coef_c[k, 0] * cu + coef_c[k, 1] * cv
                                         + coef_c[k, 2] * ca))
    return loads


@njit(cache=False)
def _predicted_new(rows, Ip, Ii, IKC, S, coef_k, coef_c, loads, count):
    for _ in range(count):
        for i in range(rows.shape[0]):
            ku, kv, ka, cu, cv, ca = kernels._state_dots(Ip, Ii, IKC, S, True, i)
            for k in range(loads.shape[0]):
                loads[k, rows[i]] = -((coef_k[k, 0] * ku + coef_k[k, 1] * kv + coef_k[k, 2] * ka)
                                      + (coef_c[k, 0] * cu + coef_c[k, 1] * cv
                                         + coef_c[k, 2] * ca))
    return loads


@njit(cache=False)
def _substitute_old(perm, Lp, Li, Lx, dinv, b, y):
    """``ldl.ldl_substitute`` before round 19: signed indices."""
    n = b.shape[0]
    for i in range(n):
        y[perm[i]] = b[i]
    for j in range(n):
        yj = y[j]
        for q in range(Lp[j], Lp[j + 1]):
            y[Li[q]] -= Lx[q] * yj
    for j in range(n - 1, -1, -1):
        s = y[j] * dinv[j]
        for q in range(Lp[j], Lp[j + 1]):
            s -= Lx[q] * y[Li[q]]
        y[j] = s


@njit(cache=False)
def _band_old(cbT, perm, b, x):
    """``ldl.band_substitute`` before round 19: a division by the pivot a row and pass."""
    n, width = cbT.shape
    kd = width - 1
    for k in range(n):
        x[k] = b[perm[k]]
    for j in range(n):
        xj = x[j] / cbT[j, 0]
        x[j] = xj
        m = min(kd, n - 1 - j)
        for i in range(1, m + 1):
            x[j + i] -= cbT[j, i] * xj
    for j in range(n - 1, -1, -1):
        s = x[j]
        m = min(kd, n - 1 - j)
        for i in range(1, m + 1):
            s -= cbT[j, i] * x[j + i]
        x[j] = s / cbT[j, 0]


@njit(cache=False)
def _band_loop(old, cbT, dinv, perm, b, count):
    x = np.empty(b.shape[0])
    for _ in range(count):
        if old:
            _band_old(cbT, perm, b, x)
        else:
            ldl.band_substitute(cbT, dinv, perm, b, x)
    return x


@njit(cache=False)
def _substitute_loop(old, perm, Lp, Li, Lx, dinv, b, count):
    y = np.empty(b.shape[0])
    for _ in range(count):
        if old:
            _substitute_old(perm, Lp, Li, Lx, dinv, b, y)
        else:
            ldl.ldl_substitute(perm, Lp, Li, Lx, dinv, b, y)
    return y


@njit(cache=False)
def _step_loop(old, F, Rp, Ri, X3, sym, iperm, cmp, S, c, a0, a1, count):
    """A step without contacts with the sparse factor: round 18's passes (``old``: the
    substitutions with signed indices, then the update out of the factor's order, dividing by
    ``b dt``) or round 19's (the forward pass by position, the back pass writing the state)."""
    kind, perm, Lp, Li, Lx, dinv, cbT = cmp
    n = F.shape[0]
    res, work, kr = np.empty(n), np.empty(n), np.zeros(n)
    for _ in range(count):
        for i in range(n):
            res[i] = F[i]
        kernels._residual_into(res, Rp, Ri, X3, sym, S, kr)
        if old:
            _substitute_old(perm, Lp, Li, Lx, dinv, res, work)
            for i in range(n):
                x = work[perm[i]]
                vi, ai = S[i, 1], S[i, 2]
                S[i, 0] = S[i, 0] - x
                S[i, 1] = (-c[2] * vi - c[3] * ai) + a1 * x
                S[i, 2] = (-vi / c[0] - c[1] * ai) + a0 * x
        else:
            for i in range(n):
                work[perm[i]] = res[i]
            ldl.ldl_forward(Lp, Li, Lx, work)
            kernels._back_onto_state(Lp, Li, Lx, dinv, iperm, work, S, c, a0, a1)
    return S


def _time(f, args: tuple, count: int) -> float:
    f(*args, 1)
    t0 = time.perf_counter()
    f(*args, count)
    return (time.perf_counter() - t0) / count


def _pair(name: str, old: tuple, new: tuple, count: int, rounds: int) -> None:
    """``old`` and ``new`` (a compiled loop and its arguments but the count) alternated,
    ``rounds`` times; the median ratio old/new and its spread."""
    t_old, t_new = [], []
    for _ in range(rounds):
        t_old.append(_time(*old, count))
        t_new.append(_time(*new, count))
    ratios = sorted(o / n for o, n in zip(t_old, t_new, strict=True))
    print(f"  {name:<34s} before {np.median(t_old) * 1e6:7.2f} us   now "
          f"{np.median(t_new) * 1e6:7.2f} us   before/now {ratios[len(ratios) // 2]:5.2f} "
          f"({ratios[0]:.2f}-{ratios[-1]:.2f} over {rounds} rounds)")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("case", nargs="?", default="viaduct-10x32")
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    case = ttbs.load_case(args.case)
    if case.solver.method != "mts":
        case = case.with_updates({"solver.method": "mts", "solver.partition": "bridge",
                                  "solver.coupling": "staggered", "solver.ratio": 2})
    system = build_system(case)
    mts = MTSIntegrator(system, record_plan(system).dofs)
    rng = np.random.default_rng(0)
    print(f"case {case.name!r}, MTS {case.solver.partition}: F {mts.fine.n} DOFs, "
          f"C {mts.coarse.n} DOFs")
    for label, st in (("F", mts.fine), ("C", mts.coarse)):
        F, Rp, Ri, X3, sym = st._F, *st._R
        S = rng.normal(size=(st.n, 3))
        print(f"{label} ({st.n} DOFs, {Ri.shape[0]} residual entries, symmetric {sym}):")
        if sym:
            r0, r1, r2 = (_residual_loop(f, F, Rp, Ri, X3, sym, S, 1) for f in (0, 1, 2))
            assert np.array_equal(r0, r1)  # the same sums in the same order
            assert np.abs(r1 - r2).max() <= 1e-12 * np.abs(X3).max() * np.abs(S).max()
            _pair("the residual", (_residual_loop, (0, F, Rp, Ri, X3, sym, S)),
                  (_residual_loop, (1, F, Rp, Ri, X3, sym, S)), 5000, args.rounds)
            _pair("round 20: K's share apart", (_residual_loop, (1, F, Rp, Ri, X3, sym, S)),
                  (_residual_loop, (2, F, Rp, Ri, X3, sym, S)), 5000, args.rounds)
            X2, S2 = np.ascontiguousarray(X3[:, :2]), np.ascontiguousarray(S[:, :2])
            r3 = _residual_loop(2, F, Rp, Ri, X2 @ np.eye(2, 3), sym, S2 @ np.eye(2, 3), 1)
            assert np.abs(_two_loop(F, Rp, Ri, X2, S2, 1) - r3).max() <= 1e-13 * np.abs(r3).max()
            _pair("round 21 (not adopted): two values", (_residual_loop, (2, F, Rp, Ri, X3, sym,
                                                                           S)),
                  (_two_loop, (F, Rp, Ri, X2, S2)), 5000, args.rounds)
        cmp = st.factor.compiled
        if cmp is None:
            continue
        b = rng.normal(size=st.n)
        sch = st.scheme
        S1, S2 = S.copy(), S.copy()
        _update_loop(True, *cmp, b, S1, st._c, sch.a0, sch.a1, 1)
        _update_loop(False, *cmp, b, S2, st._c, sch.a0, sch.a1, 1)
        assert np.allclose(S1, S2, rtol=1e-13, atol=0.0)
        _pair("a solve and the update",
              (_update_loop, (True, *cmp, b, S1, st._c, sch.a0, sch.a1)),
              (_update_loop, (False, *cmp, b, S2, st._c, sch.a0, sch.a1)), 2000, args.rounds)
        if cmp[0] == 1:  # the band
            band = (cmp[6], cmp[5], cmp[1], b)
            x_old, x_new = _band_loop(True, *band, 1), _band_loop(False, *band, 1)
            assert np.abs(x_old - x_new).max() <= 1e-13 * np.abs(x_old).max()
            print(f"  round 19 (a band of {cmp[6].shape[1]}):")
            _pair("the banded substitutions", (_band_loop, (True, *band)),
                  (_band_loop, (False, *band)), 20000, args.rounds)
        if cmp[0] != 0:
            continue
        print(f"  round 19 ({cmp[3].shape[0]} entries of L):")
        sub = (cmp[1], cmp[2], cmp[3], cmp[4], cmp[5], b)
        assert np.array_equal(_substitute_loop(True, *sub, 1), _substitute_loop(False, *sub, 1))
        _pair("the substitutions", (_substitute_loop, (True, *sub)),
              (_substitute_loop, (False, *sub)), 2000, args.rounds)
        S0 = 1e-6 * rng.normal(size=(st.n, 3))
        S1, S2 = S0.copy(), S0.copy()
        step = (F, Rp, Ri, X3, sym, st._iperm, cmp)
        _step_loop(True, *step, S1, st._c, sch.a0, sch.a1, 1)
        _step_loop(False, *step, S2, st._c, sch.a0, sch.a1, 1)
        assert np.allclose(S1, S2, rtol=0.0, atol=1e-12 * np.abs(S1).max())
        _pair("a step without contacts", (_step_loop, (True, *step, S0.copy(), st._c, sch.a0,
                                                        sch.a1)),
              (_step_loop, (False, *step, S0.copy(), st._c, sch.a0, sch.a1)), 2000, args.rounds)
    if getattr(mts, "compiled", False):
        (rows, Ip, Ii, IKC), _, _, _, coef_k, coef_c, _ = mts._c_args
        K, C = mts._K_FC_i, mts._C_FC_i
        S = rng.normal(size=(mts.coarse.n, 3))
        u, v, a = -S[:, 0].copy(), S[:, 1].copy(), S[:, 2].copy()
        loads = np.zeros((mts.m, mts.fine.n))
        i64 = np.int64
        old = (rows, K.indptr.astype(i64), K.indices.astype(i64), K.data, C.indptr.astype(i64),
               C.indices.astype(i64), C.data, u, v, a, coef_k, coef_c)
        assert np.array_equal(_predicted_old(*old, loads.copy(), 1),
                              _predicted_new(rows, Ip, Ii, IKC, S, coef_k, coef_c, loads.copy(),
                                             1))
        print(f"the interface ({len(rows)} of F's rows):")
        _pair("F's predicted load", (_predicted_old, (*old, loads)),
              (_predicted_new, (rows, Ip, Ii, IKC, S, coef_k, coef_c, loads)), 5000,
              args.rounds)


if __name__ == "__main__":
    main()
