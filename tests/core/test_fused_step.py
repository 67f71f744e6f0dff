"""The step in one compiled call (``kernels.fused_steps``) against the step in Python
(``Stepper.step`` with ``_fusable`` off): the same arithmetic, so the same states and contact
forces to round-off, over steps in which wheels move onto new elements (the Green cache grows,
the stencil blocks are gathered again), with contact dashpots, with an extra load (an MTS fine
step), with moving forces and without contacts, and on the sparse and the banded factor.

Measured: 1e-15 to 1e-13 of each quantity's largest magnitude (sums in another order); bound
1e-11. Each variant's bug it would catch is in its id: a dropped dashpot term, the extra load
lost, a stale stencil block, a wrong solve.
"""

from __future__ import annotations

import numpy as np
import pytest

import ttbs
from tests.conftest import HAS_CHOLMOD
from ttbs.integrate.stepper import State, Stepper
from ttbs.integrate.uts import UTSIntegrator
from ttbs.model.system import build_system
from ttbs.results import record_plan

BASE = {"train": {"speed_kmh": 300.0, "vehicles": [{"type": "ice3-coach", "count": 1}]},
        "track": {"model": "layered", "approach": [20.0, 20.0]},
        "bridge": {"model": "beam", "spans": [20.0], "EI": 1e11, "mass": 2e4,
                   "mass_includes_track": False},
        "irregularity": {"model": "harmonic", "amplitude": 1e-3, "wavelength": 7.0},
        "solver": {"dt": 2e-4, "t_end": 0.2}}

VARIANTS = {
    "vehicles": {},
    "contact-dashpot": {"contact": {"model": "rigid"},  # the suspension is the contact
                        "train": {"speed_kmh": 300.0, "vehicles": [
                            {"type": "sprung-mass", "mass": 5e3, "stiffness": 1e6,
                             "damping": 1e4, "length": 1.0}]}},
    "moving-forces": {"train": {"speed_kmh": 300.0, "vehicles": [
        {"type": "moving-force", "axles": [{"offset": 0.0, "load": 1e5},
                                           {"offset": 2.5, "load": 1e5}], "length": 3.0}]}},
}


def _stepper(raw: dict) -> Stepper:
    case = ttbs.load_case(raw)
    system = build_system(case)
    return UTSIntegrator(system, record_plan(system).dofs).stepper


def _run(st: Stepper, fused: bool, extra: bool, steps: int) -> list:
    type(st)._fusable = property(lambda self: fused and self.factor.compiled is not None
                                 and not self.contact.nonlinear)
    rng = np.random.default_rng(3)
    n = st.n
    s = State(1e-5 * rng.normal(size=n), 1e-4 * rng.normal(size=n), 1e-3 * rng.normal(size=n))
    load = rng.normal(size=n) if extra else None
    st.prepare(st.scheme.dt * np.arange(1, steps + 1))
    out = []
    for i in range(steps):
        s, P = st.step(s, i, load)
        out.append((s.u.copy(), s.v.copy(), s.a.copy(), P.copy()))
    return out


# the factors a compiled step solves with: the band, SuperLU's L D L^T, CHOLMOD's (installed)
SPARSE_FACTORS = ["superlu", pytest.param("cholmod", marks=pytest.mark.skipif(
    not HAS_CHOLMOD, reason="scikit-sparse (CHOLMOD) is not installed"))]
FACTORS = ["band", *SPARSE_FACTORS]


def use_factor(factor: str, monkeypatch: pytest.MonkeyPatch, trial_n: int = 64) -> None:
    """Make the steppers built next factorize as ``factor``: the band (the sparse trial never
    made) or the sparse trial from ``trial_n`` DOFs with ``factor`` the one sparse backend."""
    import ttbs.fem.factor

    if factor == "band":  # never try the sparse factor: the band stays
        monkeypatch.setattr(ttbs.fem.factor, "SPARSE_TRIAL_N", 10**12)
        return
    monkeypatch.setattr(ttbs.fem.factor, "SPARSE_TRIAL_N", trial_n)
    monkeypatch.setattr(ttbs.fem.factor, "available_backends", lambda: [factor])


@pytest.mark.parametrize("factor", FACTORS)
@pytest.mark.parametrize("extra", [False, True], ids=["plain", "extra-load"])
@pytest.mark.parametrize("name", list(VARIANTS))
def test_the_compiled_step_is_the_python_step(name, extra, factor, monkeypatch) -> None:
    use_factor(factor, monkeypatch)
    # 600 steps: 36 m at 300 km/h, the wheels cross some 150 rail elements
    check_compiled_step({**BASE, **VARIANTS[name]}, factor, extra, 600, monkeypatch)


def check_compiled_step(raw: dict, factor: str, extra: bool, steps: int,
                        monkeypatch: pytest.MonkeyPatch) -> None:
    """The compiled and the Python step of case ``raw`` over ``steps`` steps from a random
    state (``extra``: with an extra load): the same states, forces and work counters."""
    monkeypatch.setattr(Stepper, "_fusable", Stepper._fusable)  # restored after the test
    a = _stepper(raw)
    b = _stepper(raw)
    assert a.factor.kind == b.factor.kind == factor
    fused = _run(a, True, extra, steps)
    plain = _run(b, False, extra, steps)
    assert a.contact.cache.n_columns == b.contact.cache.n_columns
    for k, what in enumerate(("u", "v", "a", "P")):
        x = np.array([f[k] for f in fused])
        y = np.array([p[k] for p in plain])
        scale = max(np.abs(y).max(initial=0.0), 1e-300)
        err = np.abs(x - y).max(initial=0.0) / scale
        assert err <= 1e-11, (what, err)
    assert a.factor.n_solves == b.factor.n_solves
    assert a.contact.n_solves == b.contact.n_solves
    assert a.contact.cache.clock == b.contact.cache.clock  # one tick a step with contacts


def test_the_residual_in_one_pass_is_the_three_products() -> None:
    """``kernels.newmark_residual`` over the union pattern of ``K, M, C`` against scipy's three
    products ``F - K u - M pa - C pv`` with the predictors written out here (Newmark with
    beta 0.3025, gamma 0.6, so that no coefficient is 0 or 1), on the default case's matrices:
    measured 3e-16 of the largest term; bound 1e-13. It would catch a value put at the wrong
    place of the union (a pattern entry of one matrix missing from another) or a predictor's
    coefficient."""
    from ttbs.integrate import kernels

    st = _stepper({**BASE})
    b_, g_, dt = 0.3025, 0.6, 2e-4
    c = np.array([b_ * dt, 0.5 / b_ - 1.0, g_ / b_ - 1.0, dt * (0.5 * g_ / b_ - 1.0)])
    K, M, C = st._K, st._M, st._C
    R = kernels.residual_operator(K, M, C, c)
    rng = np.random.default_rng(5)
    u, v, a = rng.normal(size=(3, st.n))
    F = rng.normal(size=st.n)
    pa = -v / (b_ * dt) - (0.5 / b_ - 1.0) * a
    pv = -(g_ / b_ - 1.0) * v - dt * (0.5 * g_ / b_ - 1.0) * a
    want = F - K @ u - M @ pa - C @ pv
    got, gpv, gpa = kernels.newmark_residual(F, *R, u, v, a, c)
    scale = max(np.abs(K @ u).max(), np.abs(M @ pa).max(), np.abs(C @ pv).max())
    assert np.abs(got - want).max() <= 1e-13 * scale
    assert np.allclose(gpv, pv, rtol=1e-14, atol=0) and np.allclose(gpa, pa, rtol=1e-14, atol=0)


def test_the_residual_of_a_nonsymmetric_damping_keeps_every_entry() -> None:
    """The symmetric storage (the upper triangle, each entry serving its mirror) is taken for
    the assembled matrices only: a damping matrix with a skew part (a gyroscopic term) keeps
    the whole pattern, and the residual is scipy's three products (bound 1e-13 of the largest
    term). It would catch a symmetric test that passes a nonsymmetric matrix (the skew part
    lost) or a mirror written into the wrong row."""
    import scipy.sparse as sp

    from ttbs.integrate import kernels

    st = _stepper({**BASE})
    c = st._c
    K, M = st._K, st._M
    assert kernels.residual_operator(K, M, st._C, c)[-1] is True  # the default: symmetric
    rng = np.random.default_rng(6)
    S = sp.random(st.n, st.n, density=2e-3, random_state=7, format="csr")
    C = (st._C + 1e3 * (S - S.T)).tocsr()
    R = kernels.residual_operator(K, M, C, c)
    assert R[-1] is False
    u, v, a = rng.normal(size=(3, st.n))
    F = rng.normal(size=st.n)
    got, gpv, gpa = kernels.newmark_residual(F, *R, u, v, a, c)
    want = F - K @ u - M @ gpa - C @ gpv
    scale = max(np.abs(K @ u).max(), np.abs(M @ gpa).max(), np.abs(C @ gpv).max())
    assert np.abs(got - want).max() <= 1e-13 * scale


@pytest.mark.parametrize("misses", [False, True], ids=["reserved", "misses-inside"])
@pytest.mark.parametrize("name", list(VARIANTS))
def test_steps_in_one_call_are_the_steps_one_by_one(name, misses, monkeypatch) -> None:
    """``Stepper.run_steps`` (a chunk of steps in one compiled call, ``kernels.fused_steps``)
    against ``Stepper.step`` called a step at a time, with an extra load per step, the
    recorded rows written by hand and an interface load summed over the first steps: the same
    states, forces, rows and interface sum (measured: equal to the last bit; bound 1e-13),
    the same work counters. Chunks of 7 steps over 600 steps (prepared blocks of 200), so
    chunks straddle nothing but start anywhere in a block; ``misses-inside``: the Green
    cache's batch reservation is off, so wheels meet DOFs without a slot inside a chunk and
    the call resumes after adding them. It would catch a geometry, load or row taken at the
    wrong index after a resume, the moving forces' stencils dropped or the interface sum
    over the wrong steps."""
    check_chunks({**BASE, **VARIANTS[name]}, misses, (600, 200, 7, 250), monkeypatch)


def check_chunks(raw: dict, misses: bool, sizes: tuple[int, int, int, int],
                 monkeypatch: pytest.MonkeyPatch) -> None:
    """``run_steps`` in chunks against ``step`` a step at a time on case ``raw``; ``sizes``:
    the steps, the prepared block, the chunk and the steps of the interface sum."""
    import scipy.sparse as sp

    from ttbs.integrate import kernels
    from ttbs.integrate.contact import GreenCache
    from ttbs.integrate.stepper import Interface, Rows

    if misses:
        monkeypatch.setattr(GreenCache, "reserve", lambda self, dofs: None)
    calls = [0]
    compiled = kernels.fused_steps

    def counted(*args):  # noqa: ANN002, ANN202
        calls[0] += 1
        return compiled(*args)

    monkeypatch.setattr(kernels, "fused_steps", counted)
    a, b = _stepper(raw), _stepper(raw)
    assert a._fusable
    n, nc = a.n, a.contact.nc
    rng = np.random.default_rng(8)
    s0 = State(1e-5 * rng.normal(size=n), 1e-4 * rng.normal(size=n), 1e-3 * rng.normal(size=n))
    steps, block, chunk, n_acc = sizes
    loads = rng.normal(size=(steps, n))
    rec = np.array([0, 3, n - 1, -1, n // 2], dtype=np.int64)
    wrec = np.array([0, 1, -1, 2], dtype=np.int64)  # DOF 0 a DOF, -1 the ground
    Ki = sp.random(4, n, density=0.01, random_state=1, format="csr")
    Ci = sp.random(4, n, density=0.01, random_state=2, format="csr")

    def rows() -> Rows:
        return Rows(np.zeros((steps, 5)), np.zeros((steps, 5)), np.zeros((steps, 5)),
                    np.zeros((steps, 4)), np.zeros((steps, nc)), 0, rec, wrec)

    ra, rb = rows(), rows()
    qa, qb = np.ones(4), np.ones(4)
    sa, sb = s0, s0
    b_calls = 0
    for k0 in range(0, steps, block):
        a.prepare(a.scheme.dt * np.arange(k0 + 1, k0 + 1 + block))
        b.prepare(b.scheme.dt * np.arange(k0 + 1, k0 + 1 + block))
        for j in range(block):
            k = k0 + j
            sa, P = a.step(sa, j, loads[k])
            ra.write(k, sa, P)
            if k < n_acc:
                qa = kernels.add_pair_products(qa, -1.0, Ki.indptr, Ki.indices, Ki.data,
                                               Ci.indptr, Ci.indices, Ci.data, sa.u, sa.v)
        before = calls[0]  # Stepper.step is a call of one step: count b's calls only
        for j in range(0, block, chunk):
            c = min(chunk, block - j)
            k = k0 + j
            part = Rows(rb.U, rb.V, rb.A, rb.W, rb.P, k, rec, wrec)
            sb, _ = b.run_steps(sb, j, c, loads[k : k + c], part,
                                Interface(Ki, Ci, qb, max(n_acc - k, 0)))
        b_calls += calls[0] - before
    for x, y in ((sa.u, sb.u), (sa.v, sb.v), (sa.a, sb.a), (qa, qb), (ra.U, rb.U),
                 (ra.V, rb.V), (ra.A, rb.A), (ra.W, rb.W), (ra.P, rb.P)):
        scale = max(np.abs(x).max(initial=0.0), 1e-300)
        assert np.abs(x - y).max(initial=0.0) <= 1e-13 * scale
    assert a.counters() == b.counters()
    assert a.contact.cache.clock == b.contact.cache.clock
    chunks = (steps // block) * -(-block // chunk)
    # reserved: every slot is there when a chunk starts; else some chunks resume after a miss
    assert b_calls == chunks if not (misses and nc) else b_calls > chunks


def test_green_columns_without_a_compiled_factor(monkeypatch) -> None:
    """A factor without compiled solves (CHOLMOD, cholespy: ``compiled`` None) fills the Green
    cache by block solves of at most ``GREEN_BLOCK`` columns (3 here, so that a block
    reservation is split): the steps, the forces and the cache's entries are those of the
    compiled path (``kernels.green_columns``), to round-off (measured 1e-16 to 1e-15; bound
    1e-12). It would catch a block whose columns land in the wrong slots."""
    import ttbs.integrate.contact as contact

    monkeypatch.setattr(contact, "GREEN_BLOCK", 3)
    raw = {**BASE}
    a, b = _stepper(raw), _stepper(raw)
    b.factor.compiled = None  # the other factors' path: block solves, the Python step
    assert a._fusable and not b._fusable
    rng = np.random.default_rng(9)
    n = a.n
    s0 = State(1e-5 * rng.normal(size=n), 1e-4 * rng.normal(size=n), 1e-3 * rng.normal(size=n))
    out = []
    for st in (a, b):
        st.prepare(st.scheme.dt * np.arange(1, 301))
        s, P = st.run_steps(s0, 0, 300)
        out.append((s.u, P))
    for x, y in zip(out[0], out[1], strict=True):
        assert np.abs(x - y).max() <= 1e-12 * np.abs(x).max()
    ca, cb = a.contact.cache, b.contact.cache
    assert ca.n_columns == cb.n_columns > 3
    for d in np.flatnonzero(ca.slot_of[:-1] >= 0):
        for e in np.flatnonzero(ca.slot_of[:-1] >= 0)[:20]:
            ga, gb = ca.G[ca.slot_of[d], ca.slot_of[e]], cb.G[cb.slot_of[d], cb.slot_of[e]]
            assert abs(ga - gb) <= 1e-12 * np.abs(ca.G).max()


MTS_VARIANTS = {
    "bridge-end-constant": {"partition": "bridge", "transfer": "end", "ratio": 5},
    "bridge-average-linear": {"partition": "bridge", "transfer": "average",
                              "predictor": "linear", "ratio": 4},
    "rail-end-constant": {"partition": "rail", "transfer": "end", "ratio": 2},
}


@pytest.mark.parametrize("misses", [False, True], ids=["reserved", "misses"])
@pytest.mark.parametrize("name", list(MTS_VARIANTS))
def test_staggered_windows_in_one_call_are_the_windows_in_python(name, misses,
                                                                monkeypatch) -> None:
    """MTS's staggered windows in one compiled call (``kernels.mts_windows``: the predicted
    interface load, the fine steps, the interface load on C, its average with ``transfer =
    "average"``, the coarse step and C's interpolated records) against the window in Python
    (``MTSIntegrator.advance`` with ``compiled`` off), over 0.25 s of the sprung vehicles of
    ``BASE`` crossing the beam on the layered track: the same histories (every recorded
    column, F's and C's, and the contact forces) and the same work counters. ``misses``: the
    Green cache's batch reservation off, so that windows meet DOFs without a slot and fall
    back to Python (with the cache's clock kept). Measured: 2e-18 (u), 5e-14 (v), 3e-12 (a),
    4e-14 (P) of each largest magnitude, the predicted loads summed in another order (over
    the default case's whole run, 42,000 steps: 2e-15, 2e-12, 2e-11, 1e-13); bound 1e-9. It
    would catch the predictor's coefficients, the average transfer's impulse, a Hermite
    weight or a recorded column taken wrong in the kernel."""
    check_mts_windows(BASE, 0.25, MTS_VARIANTS[name], misses, monkeypatch)


def check_mts_windows(base: dict, t_end: float, variant: dict, misses: bool,
                      monkeypatch: pytest.MonkeyPatch, group: int | None = None,
                      rec_w: bool = False) -> None:
    """MTS's compiled and Python staggered windows on case ``base`` over ``t_end`` (dt 1e-4)
    with the MTS settings ``variant``: the same histories and counters (``group``: windows a
    compiled call, in place of the run's choice; ``rec_w``: two DOFs of each side recorded
    in displacement only too)."""
    from ttbs.integrate import mts as M
    from ttbs.integrate.contact import GreenCache

    if misses:
        monkeypatch.setattr(GreenCache, "reserve", lambda self, dofs: None)
    if group is not None:
        monkeypatch.setattr(M.MTSIntegrator, "_group", lambda self, system: group)
    raw = {**base, "solver": {**base["solver"], "t_end": t_end, "dt": 1e-4, "method": "mts",
                              "coupling": "staggered", **variant}}
    system = build_system(ttbs.load_case(raw))
    rec = record_plan(system).dofs
    a = M.MTSIntegrator(system, rec)
    b = M.MTSIntegrator(system, rec)
    assert a.compiled and b.compiled
    assert group is None or a.group == group
    b.compiled = False
    if rec_w:
        a.rec_w = b.rec_w = np.concatenate([a.part.F[[0, 5]], a.part.C[[0, 5]]])
    fell_back = [0]
    python_window = M.MTSIntegrator._advance_compiled

    def counted(self, w, count, hist):  # noqa: ANN001, ANN202
        done = python_window(self, w, count, hist)
        fell_back[0] += done < count
        return done

    monkeypatch.setattr(M.MTSIntegrator, "_advance_compiled", counted)
    ha, hb = a.run(), b.run()
    for what in ("u", "v", "a", "P", "w"):
        x, y = getattr(ha, what), getattr(hb, what)
        scale = max(np.abs(y).max(initial=0.0), 1e-300)
        assert np.abs(x - y).max(initial=0.0) <= 1e-9 * scale, what
    assert np.abs(ha.u[:, a.ccols]).max() > 0  # C's columns are recorded (not left zero)
    if rec_w:  # both sides' displacement-only columns are written, C's between its steps
        assert len(a.wfcols) == len(a.wccols) == 2
        assert np.all(np.abs(ha.w[1:]).max(axis=0) > 0)
    assert ha.counters == hb.counters
    assert (fell_back[0] > 0) == misses
