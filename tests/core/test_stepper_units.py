"""The stepper (``ttbs.integrate.stepper``) on a hand-made five-DOF subsystem (issue 13).

Three structure DOFs (x = 0, 2, 4 m, masses on springs to the ground and to each other)
carry a line of two linear elements; two vehicle bodies ride on it, the first on a
suspension to the line, the second on a spring and dashpot to the rigid ground line, and a
moving force runs on the line. A step is checked against what it solves, written out here
and not through the stepper's incremental form: the Newmark relations between the two
states, ``v1 = v0 + dt ((1 - gamma) a0 + gamma a1)``, ``u1 = u0 + dt v0 + dt^2 ((1/2 - beta)
a0 + beta a1)``, the equation of motion at the new instant, ``M a1 + C v1 + K u1 + H P = F +
extra - P_f N(x_f)`` (``H`` the contacts' ``N - e_w``, the moving force's load on the two
nodes of its element by hand), and each contact's law ``P = k delta + c d(delta)/dt``. Then
the bookkeeping around the step: the recorded rows and the interface load of ``run_steps``,
the checkpoint's ``snapshot`` and ``restore``, the window's ``same_matrices`` and
``rebind``, the work counters and the factor's description, each on the compiled path and
on the Python one where both exist.
"""

from __future__ import annotations

import copy
from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse as sp

from ttbs.errors import SolverError
from ttbs.excitation.irregularity import Harmonic
from ttbs.fem.lines import GroundLine, Line
from ttbs.integrate.newmark import Newmark
from ttbs.integrate.stepper import Interface, Rows, State, Stepper
from ttbs.model.system import ContactLine, ContactSet, Subsystem

MS, KS, KC, MB = 2.0, 50.0, 30.0, 3.0  # structure masses, springs to ground and between
KW, CW, K2, C2 = 20.0, 4.0, 7.0, 1.5  # the suspensions (the contacts' k and c)
LEL, V, HEAD, OFF, FOFF, PF = 2.0, 5.0, 1.0, 0.1, 0.6, 40.0
AMP, WAVE, PHI = 1e-2, 3.0, 0.4
DT, BETA, GAMMA = 0.01, 0.3025, 0.6  # no predictor coefficient 0 or 1
STEPS = 40  # the first contact crosses x = 2 m at t = 0.22 s, the moving force at 0.32 s
F0 = np.array([1.0, -2.0, 0.5, -MB * 9.81, -MB * 9.81])


def _sub(forces: bool = True, head: float = HEAD, F: np.ndarray = F0, phase: float = PHI,
         load: float = PF) -> Subsystem:
    M = sp.diags([MS, MS, MS, MB, MB]).tocsr()
    k = sp.diags([[KS + KC, KS + 2 * KC, KS + KC, 0.0, 0.0], [-KC, -KC, 0.0, 0.0]], [0, 1])
    K = sp.csr_matrix(k + sp.triu(k, 1).T)
    C = sp.csr_matrix(sp.diags([[0.1, 0.2, 0.3, 0.0, 0.0], [-0.05, -0.05, 0.0, 0.0]], [0, 1])
                      + sp.diags([[-0.05, -0.05, 0.0, 0.0]], [-1]))
    line = Line(np.array([0.0, LEL]), np.array([LEL, LEL]), np.array([[0, 1], [1, 2]]),
                "linear-z")
    cs = ContactSet(np.array([OFF, 0.0]), np.array([3, 4]), np.array([KW, K2]),
                    np.array([CW, C2]), np.array([MB * 9.81, MB * 9.81]), line=np.array([0, 1]))
    return Subsystem(n=5, M=M, C=C, K=K, F=np.array(F, dtype=float), n_structure=3,
                     dof_x=np.array([0.0, LEL, 2 * LEL]),
                     lines=(ContactLine("beam", line, Harmonic(AMP, WAVE, phase)),
                            ContactLine("ground", GroundLine(), Harmonic(2 * AMP, WAVE, 0.0))),
                     contacts=cs, force_offset=np.array([FOFF]) if forces else np.zeros(0),
                     force_load=np.array([load]) if forces else np.zeros(0), speed=V,
                     head=head, force_line=np.zeros(1 if forces else 0, dtype=np.int64))


def _stepper(sub: Subsystem | None = None) -> Stepper:
    return Stepper(sub if sub is not None else _sub(), Newmark(DT, BETA, GAMMA))


@pytest.fixture(params=["compiled", "python"])
def path(request, monkeypatch) -> str:
    """The compiled step (``kernels.fused_steps``) or the Python one (``_fusable`` off)."""
    if request.param == "python":
        monkeypatch.setattr(Stepper, "_fusable", property(lambda self: False))
    return request.param


def _times(n: int = STEPS) -> np.ndarray:
    return DT * np.arange(1, n + 1)


def _start() -> State:
    rng = np.random.default_rng(11)
    return State(1e-2 * rng.normal(size=5), 1e-1 * rng.normal(size=5), rng.normal(size=5))


def _r(x, amp=AMP, phi=PHI):
    return amp * np.cos(2 * np.pi * x / WAVE + phi)


def _dr(x, amp=AMP, phi=PHI):
    return -amp * 2 * np.pi / WAVE * np.sin(2 * np.pi * x / WAVE + phi)


def _on_line(x: float) -> tuple[np.ndarray, np.ndarray]:
    """The line's two DOFs and linear shape functions at ``x`` (0 <= x <= 4 m)."""
    e = min(int(x // LEL), 1)
    xi = (x - e * LEL) / LEL
    return np.array([e, e + 1]), np.array([1.0 - xi, xi])


def _check_step(sub: Subsystem, s0: State, s1: State, P: np.ndarray, t: float,
                extra: np.ndarray, phase: float = PHI) -> float:
    """The Newmark relations, the equation of motion at ``t`` and the contact laws of the
    step ``s0 -> s1`` with forces ``P``; returns the largest residual relative to its scale."""
    u0, v0, a0 = s0.u, s0.v, s0.a
    u1, v1, a1 = s1.u, s1.v, s1.a
    errs = []
    v_want = v0 + DT * ((1 - GAMMA) * a0 + GAMMA * a1)
    u_want = u0 + DT * v0 + DT**2 * ((0.5 - BETA) * a0 + BETA * a1)
    errs.append(np.abs(v1 - v_want).max() / np.abs(v1).max())
    errs.append(np.abs(u1 - u_want).max() / np.abs(u1).max())
    x = sub.head - np.array([OFF, 0.0]) + V * t
    dofs, N = _on_line(x[0])
    H = np.zeros((5, 2))
    H[dofs, 0], H[3, 0], H[4, 1] = N, -1.0, -1.0
    rhs = sub.F + extra
    for off, load, i in zip(sub.force_offset, sub.force_load, sub.force_line, strict=True):
        fd, fN = _on_line(sub.head - off + V * t)
        rhs = rhs.copy()
        rhs[fd if i == 0 else 2 - fd] -= load * fN  # line 1: the line 0's DOFs reversed
    lhs = sub.M @ a1 + sub.C @ v1 + sub.K @ u1 + H @ P
    scale = max(np.abs(sub.M @ a1).max(), np.abs(sub.K @ u1).max(), np.abs(rhs).max())
    errs.append(np.abs(lhs - rhs).max() / scale)
    delta = np.array([N @ u1[dofs] + _r(x[0], phi=phase) - u1[3], _r(x[1], 2 * AMP, 0.0) - u1[4]])
    rate = np.array([N @ v1[dofs] + V * np.array([-1.0, 1.0]) / LEL @ u1[dofs]
                     + V * _dr(x[0], phi=phase) - v1[3],
                     V * _dr(x[1], 2 * AMP, 0.0) - v1[4]])
    law = np.array([KW, K2]) * delta + np.array([CW, C2]) * rate
    errs.append(np.abs(P - law).max() / np.abs(P).max())
    return max(errs)


def test_a_step_is_newmark_on_the_equation_of_motion(path) -> None:
    """40 steps from a random state, an extra load on every other step (an MTS fine step's
    interface load), the first contact and the moving force each crossing onto the second
    element: every step satisfies the Newmark relations, the equation of motion with the
    moving force's load ``-P_f [1 - xi, xi]`` on its element's nodes and the contact laws
    (module docstring), on both paths. Measured: 3e-14 of each residual's scale; bound
    1e-11. Catches: a predictor's coefficient, the update ``u + du``, ``pv + a1 du``, ``pa + a0
    du``, the extra load or the moving force's load lost or taken at another step, the
    contacts' geometry not selected for the step."""
    sub = _sub()
    st = _stepper(sub)
    assert st._fusable == (path == "compiled")
    st.prepare(_times())
    rng = np.random.default_rng(12)
    s = _start()
    worst = 0.0
    for i in range(STEPS):
        extra = rng.normal(size=5) if i % 2 else None
        s1, P = st.step(s, i, extra)
        worst = max(worst, _check_step(sub, s, s1, P, _times()[i],
                                       extra if extra is not None else np.zeros(5)))
        s = s1
    assert worst <= 1e-11, worst
    assert np.abs(P).max() > 1.0  # the contacts carry the bodies' weight


def test_steps_without_moving_forces_or_contacts(path) -> None:
    """Without moving forces the step is the equation of motion without their load; without
    contacts either (the bodies held by the structure's matrices alone), ``M a1 + C v1 + K u1
    = F``, no force returned and one solve a step. Measured: 5e-15; bound 1e-11. Catches: the
    load of moving forces that are not there, a contact selected where there is none, the
    solves counted wrong."""
    sub = _sub(forces=False)
    st = _stepper(sub)
    assert not st.has_forces
    st.prepare(_times(10))
    s = _start()
    for i in range(10):
        s1, P = st.step(s, i)
        assert _check_step(sub, s, s1, P, _times()[i], np.zeros(5)) <= 1e-11
        s = s1
    empty = ContactSet(np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0),
                       np.zeros(0), line=np.zeros(0, dtype=np.int64))
    bare = replace(sub, contacts=empty, K=sp.csr_matrix(sub.K + sp.diags([0, 0, 0, 9.0, 9.0])))
    st = _stepper(bare)
    st.prepare(_times(10))
    s = _start()
    for i in range(10):
        s1, P = st.step(s, i)
        assert P.shape == (0,)
        lhs = bare.M @ s1.a + bare.C @ s1.v + bare.K @ s1.u
        assert np.abs(lhs - bare.F).max() <= 1e-11 * np.abs(bare.M @ s1.a).max()
        s = s1
    assert st.counters() == {"factorizations": 1, "solves": 10, "contact_solves": 0,
                             "green_columns": 0}


def test_run_steps_records_the_rows_and_sums_the_interface_load(path) -> None:
    """12 steps in one ``run_steps`` call, with a load a step, written from row 3 of 20 and
    the interface load ``-(K_i u + C_i v)`` added to ``q`` over the first 5 steps only: the
    same last state and forces as ``step`` called 12 times (bit for bit), the rows by hand
    (the displacement, velocity, acceleration at the recorded DOFs, zero at the ground's
    -1, the displacement at ``wrec``, the forces), nothing outside rows 3 to 14, and ``q``
    by hand with scipy's products. Measured: the rows and ``q`` equal to the last bit on
    both paths; bound 1e-13 (the compiled sums could be in another order). Catches: a
    step's load, a row or a recorded DOF taken at another index, the rows' offset, the
    interface sum over the wrong steps, with the wrong sign or with ``K`` and ``C``
    swapped."""
    a, b = _stepper(), _stepper()
    a.prepare(_times())
    b.prepare(_times())
    rng = np.random.default_rng(13)
    loads = rng.normal(size=(12, 5))
    rec = np.array([4, -1, 0, 2], dtype=np.int64)
    wrec = np.array([-1, 3], dtype=np.int64)
    Ki = sp.random(3, 5, density=0.5, random_state=1, format="csr")
    Ci = sp.random(3, 5, density=0.5, random_state=2, format="csr")
    q0 = np.array([1.0, -2.0, 3.0])
    rows = Rows(np.zeros((20, 4)), np.zeros((20, 4)), np.zeros((20, 4)), np.zeros((20, 2)),
                np.zeros((20, 2)), 3, rec, wrec)
    q = q0.copy()
    s, P = b.run_steps(_start(), 2, 12, loads, rows, Interface(Ki, Ci, q, 5))
    want_q = q0.copy()
    sa = _start()
    for k in range(12):
        sa, Pa = a.step(sa, 2 + k, loads[k])
        for X, x in ((rows.U, sa.u), (rows.V, sa.v), (rows.A, sa.a)):
            want = np.array([x[4], 0.0, x[0], x[2]])
            assert np.abs(X[3 + k] - want).max() <= 1e-13 * np.abs(want).max()
        assert rows.W[3 + k, 0] == 0.0 and abs(rows.W[3 + k, 1] - sa.u[3]) <= 1e-13 * abs(sa.u[3])
        assert np.abs(rows.P[3 + k] - Pa).max() <= 1e-13 * np.abs(Pa).max()
        if k < 5:
            want_q -= Ki @ sa.u + Ci @ sa.v
    for X in (rows.U, rows.V, rows.A, rows.W, rows.P):
        assert not X[:3].any() and not X[15:].any()
    assert np.abs(q - want_q).max() <= 1e-13 * np.abs(want_q).max()
    for x, y in ((s.u, sa.u), (s.v, sa.v), (s.a, sa.a), (P, Pa)):
        assert np.array_equal(x, y)
    assert a.counters() == b.counters()


def test_run_steps_without_rows_or_interface_and_no_steps(path) -> None:
    """``run_steps`` without rows or interface is ``step`` repeated (the same last state and
    forces, bit for bit); no step returns the state given and no force. ``Rows.none``: no
    column but the contact forces' ``(count, nc)``, from row 0, empty integer DOF lists;
    ``Interface.none``: nothing summed. Exact."""
    a, b = _stepper(), _stepper()
    a.prepare(_times())
    b.prepare(_times())
    s, P = b.run_steps(_start(), 0, 7)
    sa = _start()
    for k in range(7):
        sa, Pa = a.step(sa, k)
    for x, y in ((s.u, sa.u), (s.v, sa.v), (s.a, sa.a), (P, Pa)):
        assert np.array_equal(x, y)
    s0 = _start()
    s, P = b.run_steps(s0, 7, 0)
    assert np.array_equal(s.u, s0.u) and np.array_equal(s.a, s0.a) and P.tolist() == [0.0, 0.0]
    r = Rows.none(6, 2)
    assert [X.shape for X in (r.U, r.V, r.A, r.W)] == [(6, 0)] * 4
    assert r.P.shape == (6, 2) and not r.P.any() and r.row0 == 0
    assert r.rec.dtype == r.wrec.dtype == np.int64 and len(r.rec) == len(r.wrec) == 0
    i = Interface.none()
    assert i.n_acc == 0 and i.K.shape == i.C.shape == (0, 0) and len(i.q) == 0


def test_same_matrices_compares_the_pattern_and_the_values_to_rtol() -> None:
    """``same_matrices``: a subsystem of the same ``M, C, K`` is (whatever its loads, lines
    and head); one of another size, or whose ``M``, ``C`` or ``K`` (each in turn: the loop
    does not stop at the first) has another value beyond ``rtol`` or another sparsity
    pattern (an entry stored as an explicit zero, the values all equal; a column index
    moved) is not; its largest value off by 0.5e-12 of itself is within the default
    ``rtol`` 1e-12 and off by 2e-12 is not, and ``rtol`` is the argument's. No absolute
    tolerance: a change of 1e-9 of a value of order 0.1 to 100 is seen. Exact."""
    st = _stepper()
    sub = _sub()
    assert st.same_matrices(sub)
    assert st.same_matrices(_sub(forces=False, head=7.0, F=np.zeros(5), phase=0.0))
    grown = replace(sub, n=6, M=sp.csr_matrix(sp.block_diag([sub.M, sp.eye(1)])))
    assert not st.same_matrices(grown)
    for name in ("M", "C", "K"):
        A = sp.csr_matrix(getattr(sub, name), copy=True)
        big = int(np.argmax(np.abs(A.data)))
        for rel, same in ((0.5e-12, True), (2e-12, False)):
            B = A.copy()
            B.data[big] *= 1 + rel
            assert st.same_matrices(replace(sub, **{name: B})) == same, (name, rel)
            assert st.same_matrices(replace(sub, **{name: B}), rtol=1e-11)
        B = A.copy()
        B.data[big] += 1e-9
        assert not st.same_matrices(replace(sub, **{name: B})), name
        # the same values with one more stored entry (an explicit zero at (4, 0))
        C = sp.csr_matrix((np.append(A.tocoo().data, 0.0),
                           (np.append(A.tocoo().row, 4), np.append(A.tocoo().col, 0))),
                          shape=A.shape)
        C.sum_duplicates()
        assert C.nnz == A.nnz + 1 and not st.same_matrices(replace(sub, **{name: C})), name
    # a pattern of the same length with a column moved: the indices differ, not indptr
    M2 = sp.csr_matrix(sub.M, copy=True)
    M2.indices[-1] = 3
    M2.has_sorted_indices = False
    assert not st.same_matrices(replace(sub, M=M2))


def test_a_rebound_stepper_steps_as_a_new_one_on_the_new_subsystem() -> None:
    """The window's reuse of F's factorization: a stepper that has run 20 steps on one
    subsystem, rebound to another of the same matrices (another head, constant load, rail
    profile and moving force), steps from a given state as a stepper made on the new one:
    the same states and forces (measured: bit for bit, the Green cache's columns of the same
    matrix; bound 1e-15 of their scale), and each step satisfies the Newmark relations, the
    equation of motion and the contact laws of the new subsystem (measured 1e-14; bound
    1e-11).
    Catches: the subsystem, the contacts' subsystem or lines, or the constant load not
    taken from the new one."""
    old = _stepper()
    old.prepare(_times())
    s = _start()
    for i in range(20):
        s, _ = old.step(s, i)
    new_sub = _sub(head=HEAD + 0.4, F=F0 + np.array([0.5, 0.0, -1.0, 2.0, 0.0]), phase=1.3,
                   load=2 * PF)
    assert old.same_matrices(new_sub)
    old.rebind(new_sub)
    fresh = _stepper(new_sub)
    times = _times(10)
    old.prepare(times)
    fresh.prepare(times)
    sa = sb = _start()
    for i in range(10):
        s1, Pa = old.step(sa, i)
        sb, Pb = fresh.step(sb, i)
        assert _check_step(new_sub, sa, s1, Pa, times[i], np.zeros(5), phase=1.3) <= 1e-11
        sa = s1
        for x, y in ((sa.u, sb.u), (sa.v, sb.v), (sa.a, sb.a), (Pa, Pb)):
            assert np.abs(x - y).max() <= 1e-15 * np.abs(y).max()


def test_a_snapshot_restores_the_stepper_to_the_same_steps(path) -> None:
    """Steps 0-14, a snapshot (deep-copied, as a checkpoint's pickle would), steps 15-29
    kept, ten more steps elsewhere, the snapshot restored into the same stepper and into a
    new one (geometry prepared again): steps 15-29 again bit for bit, and the work counters
    those of the run without a stop. Catches: the contacts' state or the solves counter left
    out of the snapshot or of the restore. Exact."""
    st = _stepper()
    st.prepare(_times())
    s = _start()
    for i in range(15):
        s, _ = st.step(s, i)
    snap = copy.deepcopy(st.snapshot())
    at_snap = st.counters()
    mid = s
    ref = []
    for i in range(15, 30):
        s, P = st.step(s, i)
        ref.append((s, P))
    end = st.counters()
    for i in range(30, 40):
        s, _ = st.step(s, i)
    for target in (st, _stepper()):
        target.prepare(_times())
        target.restore(copy.deepcopy(snap))
        assert target.counters() == at_snap
        s = mid
        for i in range(15, 30):
            s, P = target.step(s, i)
            r, Pr = ref[i - 15]
            assert np.array_equal(s.u, r.u) and np.array_equal(s.a, r.a)
            assert np.array_equal(P, Pr)
        assert target.counters() == end


def test_the_work_counters_and_the_factor(path) -> None:
    """After 25 steps with contacts: one factorization, two solves a step and one a Green
    column, one contact solve a step, the cache's columns (the line's three DOFs, which the
    stencils meet; the bodies' block is the vehicles' own, without a solve); the same on
    both paths. The factor: the band of the effective
    matrix, tridiagonal on the structure and diagonal on the bodies (half bandwidth 1, fill
    ``2 n`` = 10 entries); a sparse SuperLU factor in its place: its kind, its fill (its
    ``L`` and ``U``), no band. Exact."""
    st = _stepper()
    st.prepare(_times())
    s = _start()
    for i in range(25):
        s, _ = st.step(s, i)
    g = st.contact.cache.n_columns
    assert g == 3
    assert st.counters() == {"factorizations": 1, "solves": 2 * 25 + g, "contact_solves": 25,
                             "green_columns": g}
    assert st.factor_info() == {"kind": "band", "fill": 10, "bandwidth": 1, "n": 5}
    from ttbs.fem.factor import SPDFactor

    st.factor = f = SPDFactor(st.scheme.effective(st.sys.M, st.sys.C, st.sys.K),
                              backend="superlu")
    assert f.fill > 0
    assert st.factor_info() == {"kind": "superlu", "fill": f.fill, "bandwidth": -1, "n": 5}


def test_a_stepper_without_degrees_of_freedom() -> None:
    """A subsystem of no DOF (MTS's C when the whole model is F's): steps of nothing, no
    force, no work (not even a factorization: the empty factor has none), and the empty
    factor described as such (no band entry: ``(0 + 1) x 0``). Exact."""
    z = sp.csr_matrix((0, 0))
    empty = ContactSet(np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0),
                       np.zeros(0), line=np.zeros(0, dtype=np.int64))
    sub = Subsystem(n=0, M=z, C=z, K=z, F=np.zeros(0), n_structure=0, dof_x=np.zeros(0),
                    lines=(), contacts=empty, force_offset=np.zeros(0),
                    force_load=np.zeros(0), speed=V, head=HEAD)
    st = _stepper(sub)
    assert st.factor_info() == {"kind": "empty", "fill": 0, "bandwidth": 0, "n": 0}
    assert st.counters() == {"factorizations": 0, "solves": 0, "contact_solves": 0,
                             "green_columns": 0}
    st.prepare(_times(3))
    s, P = st.run_steps(State(np.zeros(0), np.zeros(0), np.zeros(0)), 0, 3)
    assert s.u.shape == (0,) and P.shape == (0,)


def test_singular_contacts_are_refused_with_the_message(path) -> None:
    """Two rigid contacts of one body at one point of the ground make the contact equations
    singular: the step is refused on either path, the message compared whole. Exact."""
    sub = _sub(forces=False)
    two = ContactSet(np.zeros(2), np.array([4, 4]), np.array([np.inf, np.inf]), np.zeros(2),
                     np.ones(2), line=np.array([1, 1]))
    st = _stepper(replace(sub, contacts=two))
    st.prepare(_times(3))
    with pytest.raises(SolverError, match=r"^the contact equations are singular: check the "
                       r"contact stiffness$"):
        st.step(_start(), 0)


def test_moving_forces_on_two_lines_add(path) -> None:
    """Two moving forces, each on its own line (the first on the line, the second on a line
    over the same nodes numbered the other way, as a rail of a two-rail track), the contacts
    on the first line and on the ground (the third): every step satisfies the equation of
    motion with both forces' loads by hand, on both paths. Measured: 2e-14; bound 1e-11.
    Catches: one line's load kept in place of the sum, or subtracted, or a line's stencils
    left out of the compiled call's."""
    base = _sub()
    line0 = base.lines[0]
    other = Line(np.array([0.0, LEL]), np.array([LEL, LEL]), np.array([[2, 1], [1, 0]]),
                 "linear-z")
    sub = replace(base, lines=(line0, ContactLine("other", other, Harmonic(0.0, WAVE)),
                               base.lines[1]),
                  contacts=replace(base.contacts, line=np.array([0, 2])),
                  force_offset=np.array([FOFF, 0.2]), force_load=np.array([PF, 25.0]),
                  force_line=np.array([0, 1]))
    st = _stepper(sub)
    st.prepare(_times())
    s = _start()
    for i in range(STEPS):
        s1, P = st.step(s, i)
        assert _check_step(sub, s, s1, P, _times()[i], np.zeros(5)) <= 1e-11
        s = s1


def test_a_moving_force_on_a_track_of_one_line(path) -> None:
    """Moving forces on a subsystem of one line and no contact (a moving-force model): every
    step satisfies ``M a1 + C v1 + K u1 = F - P_f [1 - xi, xi]`` on the force's element by
    hand, on both paths. Measured: 7e-14 of the inertia's scale; bound 1e-11. Catches: the
    forces taken for none when there is one line (or one force)."""
    empty = ContactSet(np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0),
                       np.zeros(0), line=np.zeros(0, dtype=np.int64))
    base = _sub()
    sub = replace(base, lines=base.lines[:1], contacts=empty,
                  K=sp.csr_matrix(base.K + sp.diags([0, 0, 0, 9.0, 9.0])))
    st = _stepper(sub)
    assert st.has_forces
    st.prepare(_times())
    s = _start()
    for i in range(STEPS):
        s1, P = st.step(s, i)
        assert P.shape == (0,)
        rhs = sub.F.copy()
        fd, fN = _on_line(sub.head - FOFF + V * _times()[i])
        rhs[fd] -= PF * fN
        lhs = sub.M @ s1.a + sub.C @ s1.v + sub.K @ s1.u
        assert np.abs(lhs - rhs).max() <= 1e-11 * np.abs(sub.M @ s1.a).max()
        s = s1


def test_the_factor_takes_the_x_order_when_its_band_is_narrower() -> None:
    """Eight structure DOFs along x (no vehicle, no line) whose stiffness couples DOF 2 to 4,
    3 to 4 and 4, 5, 6 to each other: in the x order the farthest entry from the diagonal is
    two places off (half bandwidth 2), reverse Cuthill-McKee's order is three (checked here
    with scipy's): the stepper's factor is the band of the x order, ``(2 + 1) x 8`` entries.
    Catches: the subsystem's order not given to the factor. Exact."""
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    pairs = [(2, 4), (3, 4), (4, 5), (4, 6), (5, 6)]
    A = 10.0 * np.eye(8)
    for i, j in pairs:
        A[i, j] = A[j, i] = -1.0
    K = sp.csr_matrix(A)
    p = reverse_cuthill_mckee(K, symmetric_mode=True)
    rc = K[p][:, p].tocoo()
    assert np.max(np.abs(rc.row - rc.col)) == 3
    empty = ContactSet(np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0),
                       np.zeros(0), line=np.zeros(0, dtype=np.int64))
    sub = Subsystem(n=8, M=sp.identity(8, format="csr"), C=sp.csr_matrix((8, 8)), K=K,
                    F=np.zeros(8), n_structure=8, dof_x=np.arange(8.0), lines=(),
                    contacts=empty, force_offset=np.zeros(0), force_load=np.zeros(0),
                    speed=V, head=HEAD)
    assert _stepper(sub).factor_info() == {"kind": "band", "fill": 24, "bandwidth": 2, "n": 8}
