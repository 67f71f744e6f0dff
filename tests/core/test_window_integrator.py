"""The integrator on the moving track window (``ttbs.integrate.window``), its bookkeeping on a
small case: the couplings it refuses (the message whole), what a run records at the ground
and at a track DOF the window has left (exactly zero off the bridge), and its counters.

The physics of the window (peaks against the whole track, MTS on it, the resume) is in
``tests/test_window.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

from ttbs.case import load_case
from ttbs.errors import CaseError
from ttbs.fem.mesh import KIND_INDEX
from ttbs.integrate.base import make_integrator
from ttbs.model.system import build_system

WINDOW = {"ahead": 20.0, "behind": 10.0, "shift": 5.0}


def _case(**extra):  # noqa: ANN003, ANN202
    return load_case("default").with_updates({
        "bridge.elements_per_span": 8, "train.vehicles": [{"type": "ice3-coach", "count": 1}],
        "solver.dt": 5e-4, "solver.t_end": 0.6, "track.window": WINDOW, **extra})


@pytest.mark.parametrize("coupling", ["gc", "ph", "conserving"])
def test_the_window_refuses_the_dual_couplings(coupling) -> None:
    """MTS with a dual coupling on the window: a case error under ``track.window``, the
    message whole; UTS with the same ``solver.coupling`` (which UTS does not read) runs."""
    system = build_system(_case(**{"solver.method": "mts", "solver.ratio": 2,
                                   "solver.coupling": coupling}))
    with pytest.raises(CaseError) as exc:
        make_integrator(system, np.zeros(0, dtype=np.int64))
    assert (exc.value.key, exc.value.message) == (
        "track.window", "the moving window runs with UTS and with MTS's staggered and "
        f"iterated couplings, not yet with {coupling!r}")
    uts = build_system(_case(**{"solver.coupling": coupling}))
    assert make_integrator(uts, np.zeros(0, dtype=np.int64)).name == "window"


@pytest.mark.parametrize("method", ["uts", "mts"])
def test_the_ground_and_a_track_dof_left_behind_record_zero(method) -> None:
    """Recorded: the ground (-1), the first track DOF (the rail's vertical DOF at 0.3 m, on
    the approach: 30 m before the bridge) and a rail DOF over the first span. The ground reads
    0 at every instant; the approach's DOF moves while the window holds it (the train starts
    with its front at 0 m) and reads exactly 0 once the window has left it (it is slaved to
    the ground there); the DOF over the span reads the deck's motion, not zero. UTS records no
    kept factorization; the window moves nine times in 0.6 s (83 m/s, shift 5 m)."""
    extra = {} if method == "uts" else {"solver.method": "mts", "solver.ratio": 2,
                                        "solver.coupling": "staggered"}
    system = build_system(_case(**extra))
    st = system.structure
    rail = np.asarray(st.groups["rail"])
    nb = int(rail.min())
    assert abs(st.dof_x[nb] - 0.3) < 1e-12
    uz = rail[st.dof_kind[rail] == KIND_INDEX["uz"]]
    over = int(uz[np.argmin(np.abs(st.dof_x[uz] - 40.2))])
    rec = np.array([-1, nb, over], dtype=np.int64)
    integ = make_integrator(system, rec)
    hist = integ.run()
    # the deck DOFs recorded for the slaved track are dropped at the end
    assert hist.u.shape[1] == hist.v.shape[1] == hist.a.shape[1] == 3
    assert np.array_equal(hist.rec_dofs, rec)
    assert np.all(hist.u[:, 0] == 0.0) and np.all(hist.a[:, 0] == 0.0)
    t = hist.time
    # the window's lower end passes x = 0.3 m once the last wheel is 10 m beyond it
    left = integ.win.bounds(t[-1])[0]
    assert left > 0.3
    assert np.abs(hist.u[t < 0.05, 1]).max() > 1e-5  # held and loaded by the first wheels
    assert np.all(hist.u[t > 0.5, 1] == 0.0) and np.all(hist.v[t > 0.5, 1] == 0.0)
    assert np.abs(hist.u[:, 2]).max() > 1e-5
    c = hist.counters
    assert c["window_moves"] == 9
    if method == "uts":
        assert c["window_kept"] == 0
    assert 0 <= c["window_kept"] <= c["window_moves"]
    assert c["n_dof_window"] < system.n


@pytest.mark.parametrize("coupling", [None, "staggered", "iterated"])
def test_the_work_of_every_window_is_counted(coupling) -> None:
    """The counters add the work of every window's steppers (each move drops them and builds
    new ones), as the steps require: a factorization a window built (UTS: one a window; MTS:
    F's and C's, none kept on this track, whose windows straddle the approach and the deck),
    two solves a step plus one a Green column, a contact solve a step (MTS: a fine step of a
    pass), C one solve a pass; the passes a window recorded for every window of the run
    (iterated: their sum is C's solves). Exact counts."""
    extra = {} if coupling is None else {"solver.method": "mts", "solver.ratio": 2,
                                         "solver.coupling": coupling}
    hist = make_integrator(build_system(_case(**extra)), np.zeros(0, dtype=np.int64)).run()
    c = hist.counters
    windows = c["window_moves"] + 1
    assert c["window_moves"] == 9 and c["window_kept"] == 0 and c["n_steps"] == 1200
    if coupling is None:
        assert c["factorizations"] == windows
        assert c["contact_solves"] == 1200
        assert c["solves"] == 2 * c["contact_solves"] + c["green_columns"]
        assert hist.iterations is None
        return
    passes = hist.iterations
    assert len(passes) == 600 and passes.min() == 1
    assert c["factorizations"] == 2 * windows
    assert c["solves_coarse"] == passes.sum()
    assert c["contact_solves"] == 2 * passes.sum()  # ratio 2: two fine steps a pass
    assert c["solves_fine"] == 2 * c["contact_solves"] + c["green_columns"]
    assert c["solves"] == c["solves_fine"] + c["solves_coarse"]
    if coupling == "staggered":
        assert passes.max() == 1
    else:
        assert passes.max() > 1
    assert set(hist.factors) == {"_fine", "_coarse"}


def test_a_window_over_uniform_track_keeps_fs_factorization() -> None:
    """MTS (staggered) on six spans with the coach on the deck from the start, the window
    shifted by 6 m (ten bays): every move finds F's matrices the same (uniform track on the
    deck) and keeps its factorization (8 of 8), so F is factorized once and C once a window:
    ``1 + 9`` factorizations; the work of the kept F is counted once (two solves a fine step
    plus its Green columns), not once a window that shared it. Exact counts."""
    case = _case(**{"bridge.spans": [32.0] * 6, "train.head": 80.0, "solver.method": "mts",
                    "solver.ratio": 2, "solver.coupling": "staggered",
                    "track.window": {**WINDOW, "shift": 6.0}})
    c = make_integrator(build_system(case), np.zeros(0, dtype=np.int64)).run().counters
    assert c["window_moves"] == 8 and c["window_kept"] == 8
    assert c["factorizations"] == 1 + (c["window_moves"] + 1)
    assert c["contact_solves"] == 1200 and c["solves_coarse"] == 600
    assert c["solves_fine"] == 2 * c["contact_solves"] + c["green_columns"]


def test_the_window_moves_when_and_only_when_it_must() -> None:
    """Before each unit the window is moved if, at the unit's end, it would no longer hold
    ``ahead`` metres in front of the first axle: after every unit it holds them, and every
    move was needed (the window before it would not have held them at that unit's end). A
    window longer than the track never moves, and its one factorization is counted once."""
    from ttbs.integrate.uts import UTSIntegrator
    from ttbs.integrate.window import WindowIntegrator

    system = build_system(_case())

    class Watched(WindowIntegrator):
        moved: list[tuple[int, float]] = []
        held: list[float] = []

        def _move(self, k, hist) -> None:  # noqa: ANN001
            self.moved.append((k, self.current.hi))
            super()._move(k, hist)

        def advance(self, k, hist):  # noqa: ANN001, ANN201
            out = super().advance(k, hist)
            t = (k + 1) * self.unit
            if self.current.hi < self.win.full.structure.end - 1e-9:
                self.held.append(self.current.hi - (self.win.head_x(t) + WINDOW["ahead"]))
            return out

    w = Watched(system, np.zeros(0, dtype=np.int64), UTSIntegrator)
    w.run()
    assert len(w.moved) == 9 and min(w.held) >= -1e-9
    for k, hi_before in w.moved:
        assert w.win.head_x((k + 1) * w.unit) + WINDOW["ahead"] > hi_before
    whole = _case(**{"track.window": {"ahead": 400.0, "behind": 400.0}})
    c = make_integrator(build_system(whole), np.zeros(0, dtype=np.int64)).run().counters
    assert c["window_moves"] == 0 and c["factorizations"] == 1


def test_the_window_hands_its_check_the_time() -> None:
    """``check(t)`` is the inner integrator's, with the same ``t`` (its divergence message
    names the time), and ``factor_info`` is the inner one's."""
    integ = make_integrator(build_system(_case()), np.zeros(0, dtype=np.int64))
    seen = []
    integ.inner.check = seen.append
    integ.check(0.25)
    assert seen == [0.25]
    assert integ.factor_info() == integ.inner.factor_info() and "" in integ.factor_info()


def test_the_first_track_dof_over_the_deck_reads_the_deck_once_left() -> None:
    """No approach: the first track DOF (the rail's at 0.3 m) is over the deck. Once the
    window has left it, it reads the deck under it: its slaving row of ``T`` times the deck's
    recorded DOFs, to round-off, and not zero (the span still moves). MTS's passes a window
    are recorded as integers."""
    case = _case(**{"track.approach": [0.0, 30.0], "train.head": 0.0})
    system = build_system(case)
    rail = np.asarray(system.structure.groups["rail"])
    nb = int(rail.min())
    probe = make_integrator(system, np.zeros(0, dtype=np.int64))
    row = probe.win.T.tocsr()[nb - probe.win.nb]
    deck = row.indices.astype(np.int64)
    assert abs(system.structure.dof_x[nb] - 0.3) < 1e-12 and len(deck) > 0
    hist = make_integrator(system, np.concatenate([[nb], deck])).run()
    late = hist.time > 0.5
    slaved = hist.u[late][:, 1:] @ row.data
    assert np.abs(slaved).max() > 1e-6
    np.testing.assert_allclose(hist.u[late, 0], slaved, rtol=0, atol=1e-12 * np.abs(slaved).max())
    mts = _case(**{"solver.method": "mts", "solver.ratio": 2, "solver.coupling": "staggered"})
    it = make_integrator(build_system(mts), np.zeros(0, dtype=np.int64)).run().iterations
    assert it.dtype == np.int64
