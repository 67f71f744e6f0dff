"""MTS's parts (``ttbs.integrate.mts``) against answers computed here: the interface loads
of the predicted and the interpolated motion of C against the motion itself (a constant
acceleration and a cubic, which the predictor and the Hermite interpolation reproduce
exactly), the windows a unit (``single_windows``) changing no step, and a run saved and resumed
in the middle of a block of geometry to the last bit, for both couplings."""

import numpy as np
import pytest

from tests.core.test_uts_units import _Capture  # the checkpoint that keeps one save
from ttbs.case import load_case
from ttbs.integrate.mts import MTSIntegrator, _hermite
from ttbs.integrate.stepper import State
from ttbs.model.system import build_system

SMALL = {"bridge.spans": [32.0], "track.approach": [10.0, 10.0],
         "train.vehicles": [{"type": "ice3-coach", "count": 1}], "train.head": 20.0,
         "solver.t_end": 0.11, "irregularity.model": "none", "output.every": 1,
         "solver.method": "mts", "solver.ratio": 4}


def _system(**extra):  # noqa: ANN003, ANN202
    return build_system(load_case("default").with_updates({**SMALL, **extra}))


COUPLINGS = [{"solver.coupling": "staggered"}, {"solver.coupling": "iterated"},
             {"solver.coupling": "staggered", "solver.transfer": "average"}]


@pytest.fixture(scope="module", params=COUPLINGS, ids=["staggered", "iterated", "average"])
def system(request):
    return _system(**request.param)


def _motion(n: int, seed: int):
    """C's motion ``u(t) = p0 + p1 t + p2 t^2 + p3 t^3`` (random coefficients) and its rate."""
    p = np.random.default_rng(seed).standard_normal((4, n)) * np.array([1e-3, 1e-2, 1e-1, 1.0])[
        :, None]

    def u(t):  # noqa: ANN001, ANN202
        return p[0] + p[1] * t + p[2] * t**2 + p[3] * t**3

    def v(t):  # noqa: ANN001, ANN202
        return p[1] + 2 * p[2] * t + 3 * p[3] * t**2

    def a(t):  # noqa: ANN001, ANN202
        return 2 * p[2] + 6 * p[3] * t

    return u, v, a


def _direct(integ, u, v, times):  # noqa: ANN001, ANN202
    """``-(K_FC u(t) + C_FC v(t))`` at each time, written out (rows: the times)."""
    p = integ.part
    return np.array([-(p.K_FC @ u(t) + p.C_FC @ v(t)) for t in times])


def test_the_interface_loads_reproduce_the_motion_they_interpolate() -> None:
    """F's load over a window from C's motion: the constant-acceleration predictor is exact
    for a motion of constant acceleration (``u + v t + a t^2 / 2``), the linear one for a
    motion of constant velocity, and the cubic Hermite interpolation between C's two states
    is exact for a cubic; each against ``-(K_FC u(t_j) + C_FC v(t_j))`` at the fine instants
    ``t_j = j dt``, ``j = 1..m``. Measured: 1e-16 of the load."""
    for predictor in ("constant-acceleration", "linear"):
        integ = MTSIntegrator(_system(**{"solver.predictor": predictor}),
                              np.zeros(0, dtype=np.int64))
        nc = len(integ.part.C)
        m, dt, DT = integ.m, integ.dt, integ.DT
        times = dt * np.arange(1, m + 1)
        assert m == 4 and DT == pytest.approx(4 * dt)
        u, v, a = _motion(nc, 1)
        if predictor == "constant-acceleration":
            c0 = State(u(0.0), v(0.0), a(0.0))

            def uq(t, c0=c0):  # noqa: ANN001, ANN202
                return c0.u + c0.v * t + 0.5 * c0.a * t * t

            def vq(t, c0=c0):  # noqa: ANN001, ANN202
                return c0.v + c0.a * t
        else:
            c0 = State(u(0.0), v(0.0), a(0.0))

            def uq(t, c0=c0):  # noqa: ANN001, ANN202
                return c0.u + c0.v * t

            def vq(t, c0=c0):  # noqa: ANN001, ANN202
                return c0.v
        got = integ._load_predicted(c0)
        rows = _direct(integ, uq, vq, times)
        np.testing.assert_allclose(got, rows, rtol=0, atol=1e-12 * np.abs(rows).max())
        assert np.abs(rows).max() > 0.0
    # the Hermite interpolation of a cubic between its two end states is the cubic
    c0, c1 = State(u(0.0), v(0.0), a(0.0)), State(u(DT), v(DT), a(DT))
    got = integ._load_hermite(c0, c1)
    rows = _direct(integ, u, v, times)
    np.testing.assert_allclose(got, rows, rtol=0, atol=1e-12 * np.abs(rows).max())


def test_the_hermite_basis() -> None:
    """The cubic Hermite basis on [0, 1]: 1, 0, 0, 0 and 0, 0, 1, 0 at the ends, slopes 0, 1,
    0, 0 and 0, 0, 0, 1 (per unit of tau); at tau = 1/2: 1/2, 1/8, 1/2, -1/8 and slopes -3/2,
    -1/4, 3/2, -1/4. Exact."""
    h, dh = _hermite(np.array([0.0, 0.5, 1.0]))
    np.testing.assert_array_equal(np.array(h).T, [[1, 0, 0, 0], [0.5, 0.125, 0.5, -0.125],
                                                  [0, 0, 1, 0]])
    np.testing.assert_array_equal(np.array(dh).T, [[0, 1, 0, 0], [-1.5, -0.25, 1.5, -0.25],
                                                   [0, 0, 0, 1]])


def _run(system, **kw):  # noqa: ANN001, ANN003, ANN202
    rec = np.arange(0, system.n, 7, dtype=np.int64)
    integ = MTSIntegrator(system, rec)
    if kw.pop("single", False):
        integ.single_windows()
    return integ, integ.run(**kw)


def test_single_windows_change_no_step(system) -> None:
    """A window a unit (``single_windows``: the observer of ``energy_drift`` sees every window)
    against the run's own grouping (staggered: a group of windows a compiled call): the same
    histories and passes to the last bit (0.45 s: 1125 windows of 4 steps); the unit then
    covers ``m`` rows, and there are as many units as windows."""
    longer = _system(**{"solver.coupling": system.case.solver.coupling,
                        "solver.transfer": system.case.solver.transfer, "solver.t_end": 0.45})
    g, ref = _run(longer)
    s, one = _run(longer, single=True)
    assert (s.group, s.n_units, s.rows_per_unit) == (1, s.n_windows, s.m)
    # 1125 windows: a group of 4 (the power of two within a 200th of the run) when staggered
    assert s.n_windows == 1125 and g.group == (4 if system.case.solver.coupling == "staggered"
                                               else 1)
    for x, y in ((ref.u, one.u), (ref.v, one.v), (ref.a, one.a), (ref.P, one.P),
                 (ref.iterations, one.iterations)):
        assert np.array_equal(x, y)


def test_a_resume_in_the_middle_of_a_block_changes_no_step(system) -> None:
    """Saved before window 150 (step 600: in the second block of the fine steps' geometry,
    which the resumed run computes again from its start), restored into a new integrator: the
    same histories, passes and counters to the last bit as the run without a stop, and the
    snapshot holds the interface loads and the unconverged count."""
    _, ref = _run(system, single=True)
    cap = _Capture(150)
    _run(system, single=True, checkpoint=cap)
    assert cap.data is not None
    snap = cap.data["integ"]
    assert {"sf", "sc", "q_start", "load_star", "iters", "unconverged", "fine",
            "coarse"} <= set(snap)
    assert snap["unconverged"] == 0 and (snap["iters"][:150] >= 1).all()
    assert not snap["iters"][150:].any()
    s = MTSIntegrator(system, np.arange(0, system.n, 7, dtype=np.int64))
    s.single_windows()
    h = s.run(resume=cap.data)
    for x, y in ((h.u, ref.u), (h.v, ref.v), (h.a, ref.a), (h.P, ref.P),
                 (h.iterations, ref.iterations)):
        assert np.array_equal(x, y)
    assert h.counters == ref.counters


def test_the_first_pass_is_checked_against_the_prediction() -> None:
    """The iterated coupling's first convergence check compares C's interface state after the
    first pass with the predictor's own end state (``u + v DT + a DT^2 / 2`` and ``v + a DT``,
    or ``u + v DT`` and ``v`` for the linear one): with ``tol = 1e-3`` the constant-acceleration
    predictor is met in one pass in most windows (measured 182 of 275), the linear one in none
    (measured 0: its end state misses ``a DT``), and at ``tol = 0.1`` the linear one too in
    most (measured 259). Bands, not the counts: a window's pass count turns on a comparison
    with the tolerance."""
    import warnings

    one = {}
    for predictor, tol in (("constant-acceleration", 1e-3), ("linear", 1e-3), ("linear", 0.1)):
        system = _system(**{"solver.coupling": "iterated", "solver.tol": tol,
                            "solver.predictor": predictor})
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            it = MTSIntegrator(system, np.zeros(0, dtype=np.int64)).run().iterations
        assert len(it) == 275 and it.max() <= 3
        one[predictor, tol] = int((it == 1).sum())
    assert one["constant-acceleration", 1e-3] >= 150
    assert one["linear", 1e-3] <= 10
    assert one["linear", 0.1] >= 200


def test_windows_that_reach_max_iter_are_committed_and_counted() -> None:
    """``tol = 1e-12``, ``max_iter = 2``: no window converges, each stops after exactly two
    passes and is committed (the run goes on to its end, every window's passes recorded); the
    warning counts them all, its message whole."""
    system = _system(**{"solver.coupling": "iterated", "solver.tol": 1e-12,
                        "solver.max_iter": 2})
    with pytest.warns(UserWarning) as rec:
        h = MTSIntegrator(system, np.zeros(0, dtype=np.int64)).run()
    assert np.array_equal(h.iterations, np.full(275, 2))
    msgs = [str(w.message) for w in rec if "did not converge" in str(w.message)]
    assert msgs == ["275 of 275 windows did not converge to solver.tol = 1e-12 in "
                    "solver.max_iter = 2 passes: raise max_iter, or lower solver.ratio"]
    # the warning names the caller's own line (here: this test's call of run)
    assert [w.filename for w in rec if "did not converge" in str(w.message)] == [__file__]
    ref = MTSIntegrator(_system(**{"solver.coupling": "iterated"}),
                        np.zeros(0, dtype=np.int64)).run()
    assert len(h.time) == len(ref.time) == 1101


def test_the_first_dofs_of_each_side_are_recorded_in_full_and_in_displacement(system) -> None:
    """Recorded: F's and C's first DOFs (local index 0 on each side) and another of each, in
    full and in displacement only (``rec_w``, the deck's twist and end rotations use it): the
    displacement-only record equals the full record's displacement at every row (C's
    interpolated inside a window the same way), each column moves, the ground (``-1``) reads
    zero, and the passes a window are integers (one each for the staggered coupling)."""
    integ = MTSIntegrator(system, np.zeros(0, dtype=np.int64))
    p = integ.part
    rec = np.array([p.F[0], p.C[0], p.F[len(p.F) // 2], p.C[len(p.C) // 2], -1],
                   dtype=np.int64)
    i = MTSIntegrator(system, rec)
    i.rec_w = rec
    h = i.run()
    assert h.w.shape == h.u.shape == (1101, 5)
    np.testing.assert_array_equal(h.w, h.u)
    assert (np.abs(h.u[1:, :4]).max(axis=0) > 0).all()
    assert not h.u[:, 4].any() and not h.v[:, 4].any() and not h.a[:, 4].any()
    assert h.iterations.dtype == np.int64
    if system.case.solver.coupling == "staggered":
        assert (h.iterations == 1).all()


def test_what_a_run_reports(system) -> None:
    """The observer sees the time at each unit's end (``DT`` a window, ``group`` windows a
    unit); the counters add F's and C's work (two factorizations; the solves F's plus C's);
    the factors are F's and C's; a run of 1101 steps (not a multiple of the ratio 4: 276
    windows) is cut to its 1102 instants; a state that is not finite stops the check with
    the message that names the ratio and the step (F's ``dt``, C's ``DT``)."""
    from ttbs.errors import SolverError

    s = _system(**{"solver.coupling": system.case.solver.coupling,
                   "solver.transfer": system.case.solver.transfer, "solver.t_end": 0.1101})
    integ = MTSIntegrator(s, np.array([0], dtype=np.int64))
    seen = []
    h = integ.run(observer=lambda t, st: seen.append(t))
    assert integ.n_windows == 276 and len(h.time) == 1102 and h.u.shape[0] == 1102
    per_unit = integ.group * integ.DT
    np.testing.assert_allclose(seen, per_unit * np.arange(1, integ.n_units + 1), rtol=1e-12)
    c = h.counters
    assert c["factorizations"] == 2
    assert c["solves"] == c["solves_fine"] + c["solves_coarse"] and c["solves_coarse"] > 0
    assert c["n_steps"] == 1101 and c["n_dof_fine"] + c["n_dof_coarse"] == s.n
    assert set(h.factors) == {"_fine", "_coarse"}
    bad = State(np.full(len(integ.part.F), np.nan), integ.sf.v, integ.sf.a)
    integ.sf = bad
    with pytest.raises(SolverError, match=r"^the solution diverged at t = 0\.125 s: reduce "
                                          r"solver\.ratio or solver\.dt \(now 0\.0001 s\) or "
                                          r"check the case for a negative or huge parameter$"):
        integ.check(0.125)
    integ.sf = State(np.zeros(len(integ.part.F)), integ.sf.v, integ.sf.a)
    integ.bufP[:] = 0.0
    integ.sc = State(np.full(len(integ.part.C), np.inf), integ.sc.v, integ.sc.a)
    with pytest.raises(SolverError, match=r"^the solution diverged at t = 0\.25 s: reduce "
                                          r"solver\.ratio or solver\.dt \(now 0\.0004 s\)"):
        integ.check(0.25)


def test_mts_refuses_a_case_without_a_coarse_side() -> None:
    """A track without a bridge, cut at the deck: nothing for the coarse subsystem, refused
    under ``bridge.model`` with the message whole (a case without a track is refused earlier,
    by the case's own check, under ``solver.method``)."""
    from ttbs.errors import CaseError

    for upd, key, msg in (
            ({"bridge": {"model": "none"}, "output.probes": [
                {"name": "r", "x": 40.0, "on": "rail"}]}, "bridge.model",
             "'mts' needs a bridge (or track layers) to put in the coarse subsystem"),
            ({"track": {"model": "none"}}, "solver.method",
             "'mts' needs a track (track.model = 'layered' or 'layered3d'): without one the "
             "wheels touch the deck and the cut would move with the train; use 'uts'")):
        with pytest.raises(CaseError) as exc:
            system = build_system(load_case("default").with_updates({
                **upd, "solver.method": "mts", "solver.ratio": 2,
                "train.vehicles": [{"type": "ice3-coach", "count": 1}]}))
            MTSIntegrator(system, np.zeros(0, dtype=np.int64))
        assert (exc.value.key, exc.value.message) == (key, msg)


def test_the_staggered_group_is_the_largest_power_of_two_within_its_bounds() -> None:
    """Windows a unit of the staggered coupling: the largest power of two within ``CHUNK //
    m`` (128 steps a compiled call), a 200th of the windows and, on the moving track window,
    ``shift / (v DT)`` (the metres a window runs; v = 300 km/h, DT = 4e-4 s: 1/30 m); one for
    the iterated coupling. By hand: 275 windows -> 1; 400 -> 2; 400 of ratio 128 -> 1 (128 //
    128); 3200 -> 16 (32 and 16); 3200 with a shift of 0.15 m -> 4 (4.5 windows a shift)."""
    from ttbs.integrate.uts import CHUNK

    assert CHUNK == 128
    for extra, windows, group in (
            ({}, 275, 1), ({"solver.t_end": 0.16}, 400, 2),
            ({"solver.t_end": 5.12, "solver.ratio": 128}, 400, 1),
            ({"solver.t_end": 1.28}, 3200, 16),
            ({"solver.t_end": 1.28, "track.window": {"ahead": 20.0, "behind": 10.0,
                                                     "shift": 0.15}}, 3200, 4),
            ({"solver.t_end": 1.28, "solver.coupling": "iterated"}, 3200, 1)):
        system = _system(**{"solver.coupling": "staggered", **extra})
        assert system.speed == pytest.approx(300 / 3.6)
        integ = MTSIntegrator(system, np.zeros(0, dtype=np.int64))
        assert (integ.n_windows, integ.group) == (windows, group), extra
        assert integ.n_units == -(-windows // group)


def _spy_coarse(integ):  # noqa: ANN001, ANN202
    """Record every coarse step of ``integ`` (its start state, its result, its load)."""
    calls = []
    step = integ.coarse.step

    def spy(sc, index, extra=None):  # noqa: ANN001, ANN202
        out = step(sc, index, extra)
        calls.append((sc, out[0], None if extra is None else extra.copy()))
        return out

    integ.coarse.step = spy
    return calls


def _check_the_passes(integ, h, calls):  # noqa: ANN001, ANN202
    """Each window stops at the first pass whose C interface state (the C DOFs that K_FC,
    C_FC reach) is within ``tol`` of the previous pass's (the first pass: of the predictor's
    end state), relative with floors 1e-9 m and 1e-9 m / DT (the module docstring), or at
    ``max_iter``. Returns the checks where the displacement half alone fails, and those where
    the velocity's floor alone meets it."""
    p, s, DT = integ.part, integ.s, integ.DT
    iface = np.flatnonzero(np.asarray(abs(p.K_FC).sum(0) + abs(p.C_FC).sum(0)).ravel())
    assert np.array_equal(p.iface_C, iface)  # the bridge cut: every deck DOF
    k, only_u, floor, ratio = 0, 0, 0, []
    for n in h.iterations:
        c0 = calls[k][0]
        a = c0.a if s.predictor == "constant-acceleration" else 0.0 * c0.a
        pu, pv = (c0.u + DT * c0.v + 0.5 * DT**2 * a)[iface], (c0.v + DT * a)[iface]
        for j in range(n):
            u, v = calls[k + j][1].u[iface], calls[k + j][1].v[iface]
            du, dv = np.abs(u - pu).max(), np.abs(v - pv).max()
            ok_u = du <= s.tol * max(np.abs(u).max(), 1e-9)
            ok_v = dv <= s.tol * max(np.abs(v).max(), 1e-9 / DT)
            assert (ok_u and ok_v) == (j == n - 1) or (j == n - 1 == s.max_iter - 1)
            only_u += ok_v and not ok_u
            floor += ok_u and ok_v and dv > s.tol * np.abs(v).max()
            if dv > 0:
                ratio.append(du / (0.5 * DT * dv))
            pu, pv = u, v
        k += n
    assert k == len(calls)
    return only_u, floor, np.array(ratio)


def test_each_window_stops_at_the_first_pass_that_meets_the_tolerance() -> None:
    """The iterated coupling's convergence test against the rule written out here, pass by
    pass (each coarse step recorded). Newmark's end states satisfy ``u1 = u0 + DT (v0 + v1) /
    2``, and so does the predictor's, so a pass changes C's interface displacement by ``DT /
    2`` times its velocity change (measured: to 6e-11): the displacement half is the stricter
    only where ``max |u| < DT max |v| / 2``, at a zero crossing of the whole interface, which
    the free vibration of the span after the train has left has at ``DT = 0.01 s`` (measured:
    4 checks of 420 at ``tol = 1e-3``, one window ending at 7 % of ``DT |v| / 2``); the
    velocity's floor decides where the span has not been reached (the coach 15 m short of it:
    measured 275 checks of 536, at 1e-20 .. 1e-11 m/s)."""
    import warnings

    for extra, key, least in (
            ({"solver.dt": 1e-3, "solver.ratio": 10, "solver.t_end": 1.0, "solver.tol": 1e-3},
             "u", 2),
            ({"track.approach": [30.0, 10.0], "train.head": 5.0}, "floor", 100)):
        system = _system(**{"solver.coupling": "iterated", **extra})
        integ = MTSIntegrator(system, np.zeros(0, dtype=np.int64))
        calls = _spy_coarse(integ)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            h = integ.run()
        only_u, floor, ratio = _check_the_passes(integ, h, calls)
        assert (only_u if key == "u" else floor) >= least, (only_u, floor)
        if key == "u":
            np.testing.assert_allclose(ratio, 1.0, rtol=1e-9)


def test_the_average_transfer_is_the_trapezoidal_impulse_of_the_interface_springs() -> None:
    """``transfer = "average"``: C's load over window ``w`` is ``2 q_mean - load_(w-1)``,
    ``q_mean`` the trapezoidal mean over the window's fine instants of ``q = -(K_CF u_F +
    C_CF v_F)`` (from F's recorded states) and ``load_(-1) = q`` at t = 0, so that Newmark's
    trapezoidal load ``(load_(w-1) + load_w) / 2`` is the mean: against the coarse steps' own
    loads (the last pass of each window), from a start whose F velocities are perturbed (the
    static start has ``C_CF v_F = 0``). Measured: 5e-16 of the load."""
    system = _system(**{"solver.coupling": "iterated", "solver.transfer": "average",
                        "solver.t_end": 0.004})
    integ = MTSIntegrator(system, np.arange(system.n, dtype=np.int64))
    p, m = integ.part, integ.m
    calls = _spy_coarse(integ)
    start, _ = integ.initial_state()
    v = start.v.copy()
    v[p.F] += 1e-3 * np.random.default_rng(3).standard_normal(len(p.F))
    assert np.abs(p.C_CF @ start.v[p.F]).max() == 0.0
    assert np.abs(p.C_CF @ v[p.F]).max() > 100.0  # N, against 4.7e5 N of K_CF u_F
    h = integ.run(initial=State(start.u, v, start.a))
    q = np.array([-(p.K_CF @ h.u[j][p.F] + p.C_CF @ h.v[j][p.F]) for j in range(len(h.u))])
    got = np.array([calls[i][2] for i in np.cumsum(h.iterations) - 1])
    assert len(got) == integ.n_windows == 10
    load = q[0]
    for w in range(integ.n_windows):
        r = q[w * m : (w + 1) * m + 1]
        load = 2.0 * (0.5 * r[0] + r[1:-1].sum(axis=0) + 0.5 * r[-1]) / m - load
        np.testing.assert_allclose(got[w], load, rtol=0, atol=1e-14 * np.abs(q).max())


def test_a_singular_contact_is_refused_in_the_compiled_window() -> None:
    """Two rigid contacts of one wheel at one point: the staggered coupling's compiled window
    (both steppers compiled) refuses the singular contact equations with the message whole,
    the numerical error not chained. Exact."""
    from dataclasses import replace

    from ttbs.errors import SolverError
    from ttbs.integrate.base import History

    system = _system(**{"solver.coupling": "staggered"})
    cs = system.contacts
    two = replace(cs, offset=np.full(2, cs.offset[0]), dof=np.full(2, cs.dof[0]),
                  k=np.full(2, np.inf), c=np.zeros(2), load=cs.load[:2], G=None,
                  line=cs.line[:2])
    integ = MTSIntegrator(replace(system, contacts=two), np.zeros(0, dtype=np.int64))
    assert integ.compiled
    hist = History.empty(integ.n_rows, integ.dt, integ.rec, 2, integ.rec_w)
    zero = np.zeros(system.n)
    integ.begin(State(zero, zero, zero), hist)
    with pytest.raises(SolverError, match=r"^the contact equations are singular: check the "
                       r"contact stiffness$") as exc:
        integ.advance(0, hist)
    assert exc.value.__cause__ is None and exc.value.__suppress_context__


@pytest.mark.parametrize("window", [None, {"ahead": 20.0, "behind": 10.0, "shift": 5.0}],
                         ids=["whole-track", "moving-window"])
def test_the_warning_of_unconverged_windows_names_the_callers_line(window) -> None:
    """Through ``ttbs.simulate``, on the whole track or the moving window (the package's
    frames between the caller and the warning differ by two): the warning names the line of
    the caller's call, in this file."""
    import ttbs

    case = load_case("default").with_updates({
        **SMALL, "solver.coupling": "iterated", "solver.tol": 1e-12, "solver.max_iter": 2,
        "solver.t_end": 0.02, "track.window": window})
    with pytest.warns(UserWarning) as rec:
        ttbs.simulate(case)
    hits = [w for w in rec if "did not converge" in str(w.message)]
    assert [w.filename for w in hits] == [__file__]
    assert str(hits[0].message).startswith("50 of 50 windows did not converge")


def test_ratio_one_with_a_damped_newmark_is_uts() -> None:
    """``beta = 0.3025, gamma = 0.6`` (Newmark with numerical damping): MTS at ratio 1,
    iterated to ``tol = 1e-12``, equals UTS with the same parameters, so both sides step with
    the case's ``beta`` and ``gamma`` (not Newmark's defaults 1/4, 1/2). Measured: 3e-16 of
    the peak displacement, 9e-12 of the peak acceleration."""
    from ttbs.integrate.base import INTEGRATORS

    upd = {"solver.ratio": 1, "solver.coupling": "iterated", "solver.tol": 1e-12,
           "solver.beta": 0.3025, "solver.gamma": 0.6, "solver.t_end": 0.05}
    system = _system(**upd)
    rec = np.arange(0, system.n, 5, dtype=np.int64)
    mts = MTSIntegrator(system, rec).run()
    uts = INTEGRATORS["uts"](_system(**upd, **{"solver.method": "uts"}), rec).run()
    assert mts.iterations.max() > 1
    for x, y in ((mts.u, uts.u), (mts.a, uts.a)):
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-10 * np.abs(y).max())


def test_a_run_shorter_than_a_step_is_one_step() -> None:
    """``t_end`` of one step and of half a step: one fine step (``ceil(t_end / dt)``, at least
    one), one window, the history its two instants."""
    for t_end in (1e-4, 0.5e-4):
        integ = MTSIntegrator(_system(**{"solver.coupling": "staggered", "solver.t_end": t_end}),
                              np.zeros(1, dtype=np.int64))
        assert (integ.n_out, integ.n_windows, integ.n_steps) == (1, 1, 4)
        h = integ.run()
        assert len(h.time) == h.u.shape[0] == 2 and h.time[-1] == pytest.approx(1e-4)


def test_aitkens_first_update_of_a_window_is_relaxed_by_the_case_relaxation() -> None:
    """``acceleration = "aitken"``, ``relaxation = 0.4``: the first update of every window is
    ``x + 0.4 (xt - x)`` (``w_1 = solver.relaxation``, ``ttbs.integrate.accel``), against the
    accelerator's own inputs, recorded. Measured: exact to round-off (1e-16 of x)."""
    system = _system(**{"solver.coupling": "iterated", "solver.acceleration": "aitken",
                        "solver.relaxation": 0.4, "solver.t_end": 0.01})
    integ = MTSIntegrator(system, np.zeros(0, dtype=np.int64))
    calls, first = [], []
    update, reset = integ.accel.update, integ.accel.reset

    def spy_update(x, xt):  # noqa: ANN001, ANN202
        out = update(x, xt)
        calls.append((x.copy(), xt.copy(), out.copy()))
        return out

    def spy_reset():  # noqa: ANN202
        first.append(len(calls))
        reset()

    integ.accel.update, integ.accel.reset = spy_update, spy_reset
    h = integ.run()
    firsts = [calls[k] for k in first if k < len(calls)]
    assert len(firsts) == integ.n_windows == 25 and (h.iterations > 2).all()
    for x, xt, out in firsts:
        np.testing.assert_allclose(out, x + 0.4 * (xt - x), rtol=0, atol=1e-14 * np.abs(x).max())


def test_the_compiled_window_run_as_python_is_the_compiled_one(monkeypatch) -> None:
    """One staggered window through ``kernels.mts_windows`` and the fused steps it calls run
    as Python (numba's ``py_func``: every index checked, which compiled code does not) and
    compiled: the same histories and states to the last bit. Catches an argument that would
    index past its array (C's recording arguments in the call are empty)."""
    from ttbs.integrate import kernels
    from ttbs.integrate.base import History

    def window(python: bool):  # noqa: ANN202
        system = _system(**{"solver.coupling": "staggered", "solver.ratio": 2,
                            "solver.t_end": 2e-4})
        integ = MTSIntegrator(system, np.arange(0, system.n, 3, dtype=np.int64))
        assert integ.compiled and integ.n_windows == 1
        start, P = integ.initial_state()
        hist = History.empty(integ.n_rows, integ.dt, integ.rec, system.contacts.n, integ.rec_w)
        hist.record(0, start, P)
        integ.begin(start, hist)
        with monkeypatch.context() as mp:
            if python:
                mp.setattr(kernels, "mts_windows", kernels.mts_windows.py_func)
                mp.setattr(kernels, "fused_steps", kernels.fused_steps.py_func)
            integ.advance(0, hist)
        return hist, integ

    (h, i), (hp, ip) = window(False), window(True)
    assert np.abs(h.u[-1]).max() > 0.0
    for x, y in ((h.u, hp.u), (h.v, hp.v), (h.a, hp.a), (h.P, hp.P), (i.sc.u, ip.sc.u),
                 (i.sf.u, ip.sf.u), (i.q_start, ip.q_start)):
        assert np.array_equal(x, y)
