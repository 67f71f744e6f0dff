"""The run loop every integrator shares (``ttbs.integrate.base``), driven by a stand-in
integrator whose every row is known in closed form: the history's rows and times, the
progress and observer calls, the cadence of the finite checks, checkpoints and a resume to
the same history, the streamed blocks (a recorder stand-in) against the history held whole,
and the refusals of the loop's helpers, each message whole.

The stand-in's row ``r`` is ``u = u0 + r d``, ``v = r d``, ``a = -r d`` (``d`` 1e-9 m on every
DOF) and contact forces ``r`` N, so that a wrong row, a shifted block or a lost unit shows as
a wrong number, and the divergence checks (static scales of millimetres and 1e5 N) never fire.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from ttbs.case import load_case
from ttbs.errors import SolverError
from ttbs.integrate import base as B
from ttbs.integrate.base import Checkpoint, History, Integrator, RowBlock
from ttbs.integrate.stepper import State
from ttbs.model.system import build_system

REC = np.array([0, 5, -1], dtype=np.int64)


@pytest.fixture(scope="module")
def system():
    return build_system(load_case("default").with_updates({
        "bridge.spans": [32.0], "track.approach": [10.0, 10.0], "solver.t_end": 0.01,
        "train.vehicles": [{"type": "ice3-coach", "count": 1}], "train.head": 40.0}))


class Known(Integrator):
    """``n_units`` units of ``rows_per_unit`` rows (the last one fewer, to ``n_rows``), each
    row written from the closed form of the module docstring."""

    name = "known"

    def __init__(self, system, rec, n_units=7, rpu=3, n_rows=20, dt=0.01) -> None:  # noqa: ANN001
        super().__init__(system, rec)
        self.n_units, self.rows_per_unit, self.n_rows, self.n_out = n_units, rpu, n_rows, n_rows
        self.dt = dt
        self.calls: list[tuple] = []
        self.d = np.full(system.n, 1e-9)
        self.row = 0

    def state(self, r: int) -> State:
        return State(self.u0 + r * self.d, r * self.d, -r * self.d)

    def begin(self, state, hist) -> None:  # noqa: ANN001
        self.u0 = state.u.copy()
        self.calls.append(("begin", state.u[0]))

    def advance(self, k, hist):  # noqa: ANN001, ANN201
        self.calls.append(("advance", k))
        nc = self.sys.contacts.n
        last = min((k + 1) * self.rows_per_unit, self.n_rows)
        for r in range(k * self.rows_per_unit + 1, last + 1):
            hist.record(r, self.state(r), np.full(nc, float(r)))
        self.row = last
        return last * self.dt, None

    def full_state(self) -> State:
        return self.state(self.row)

    def check(self, t) -> None:  # noqa: ANN001
        self.calls.append(("check", round(t / self.dt)))

    def counters(self) -> dict[str, int]:
        return {"n_steps": self.n_rows, "solves": 2 * self.row}

    def factor_info(self):  # noqa: ANN201
        return {"": {"fill": 42}}

    def snapshot(self):  # noqa: ANN201
        return {"row": self.row, "u0": self.u0.copy()}

    def restore(self, data, next_unit) -> None:  # noqa: ANN001
        self.calls.append(("restore", data["row"], next_unit))
        self.row, self.u0 = data["row"], data["u0"]


def _expected(integ: Known, u0: np.ndarray, n_rows: int) -> np.ndarray:
    """The recorded displacement of every row: row 0 the initial state, row r the form."""
    rows = np.arange(n_rows + 1)[:, None]
    at = np.where(REC >= 0, u0[np.maximum(REC, 0)], 0.0)[None, :]
    d = np.where(REC >= 0, 1e-9, 0.0)[None, :]
    out = at + rows * d
    return out


def test_the_history_of_a_run(system) -> None:
    """Rows and times: row 0 the initial state (the static equilibrium, or ``initial`` when
    given), row ``r`` the stand-in's; a ground DOF (-1) reads 0; the contact forces; the
    counters and factors handed on; each unit advanced once, in order, after ``begin``."""
    import time

    integ = Known(system, REC)
    prog: list[tuple[int, int]] = []
    t0 = time.perf_counter()
    hist = integ.run(progress=lambda i, n: prog.append((i, n)))
    elapsed = time.perf_counter() - t0
    assert 0.0 < hist.wall_time <= elapsed  # the loop's own time, within the call's
    # 7 units (report every unit): the steps done, three rows a unit, to n_out
    assert prog == [(3, 20), (6, 20), (9, 20), (12, 20), (15, 20), (18, 20), (20, 20)]
    assert np.array_equal(hist.time, np.arange(21) * 0.01)
    u0 = integ.u0
    assert np.allclose(hist.u, _expected(integ, u0, 20), rtol=0, atol=1e-18)
    r = np.arange(21)[:, None]
    vcol = np.where(REC >= 0, 1e-9, 0.0)[None, :]
    assert np.allclose(hist.v[1:], (r * vcol)[1:], rtol=0, atol=1e-20)
    assert np.allclose(hist.a[1:], (-r * vcol)[1:], rtol=0, atol=1e-20)
    assert np.all(hist.u[:, 2] == 0.0)
    nc = system.contacts.n
    assert hist.P.shape == (21, nc) and np.array_equal(hist.P[1:], np.repeat(r[1:], nc, 1) * 1.0)
    assert hist.P[0].min() > 1e4  # the static wheel loads (a quarter of the car's weight)
    assert hist.counters == {"n_steps": 20, "solves": 40}
    assert hist.factors == {"": {"fill": 42}}
    steps = [c for c in integ.calls if c[0] in ("begin", "advance")]
    assert steps == [("begin", u0[0])] + [("advance", k) for k in range(7)]
    assert hist.wall_time > 0.0
    # a given initial state replaces the static one (row 0 and the stand-in's u0)
    mine = State(np.full(system.n, 1e-4), np.zeros(system.n), np.zeros(system.n))
    integ2 = Known(system, REC)
    h2 = integ2.run(initial=mine)
    assert np.array_equal(integ2.u0, mine.u)
    assert np.allclose(h2.u[0], [1e-4, 1e-4, 0.0], rtol=0, atol=0)


def test_progress_observer_and_checks(system, monkeypatch) -> None:
    """601 units of one row: progress every ``nu // 200 = 3`` units and at the last (601 is
    not a multiple of 3), in steps out of ``n_out``; the observer after every unit with its
    end time and state; the finite check every 3 units (the progress cadence, under
    ``CHECK_EVERY``) and at the last. With units of 100 rows, a check a unit (``CHECK_EVERY //
    100 = 1``); with units of 50 rows and 601 units, every ``128 // 50 = 2`` units. Streamed,
    also before every block is handed on."""
    integ = Known(system, REC, n_units=601, rpu=1, n_rows=601)
    prog: list[tuple[int, int]] = []
    seen: list[tuple[float, float]] = []
    integ.run(progress=lambda i, n: prog.append((i, n)),
              observer=lambda t, s: seen.append((t, s.v[0])))
    every3 = [k + 1 for k in range(601) if (k + 1) % 3 == 0] + [601]
    assert prog == [(i, 601) for i in every3]
    assert len(seen) == 601
    assert seen[10] == pytest.approx((0.11, 11e-9), rel=1e-12)
    assert seen[-1] == pytest.approx((6.01, 601e-9), rel=1e-12)
    checks = [c[1] for c in integ.calls if c[0] == "check"]
    assert checks == every3
    assert B.CHECK_EVERY == 128
    big = Known(system, REC, n_units=5, rpu=100, n_rows=450, dt=1e-3)
    big.run()
    assert [c[1] for c in big.calls if c[0] == "check"] == [100, 200, 300, 400, 450]
    half = Known(system, REC, n_units=601, rpu=50, n_rows=30050, dt=1e-4)
    half.run()
    assert [c[1] for c in half.calls if c[0] == "check"] == [
        50 * (k + 1) for k in range(601) if (k + 1) % 2 == 0] + [30050]
    # streamed in blocks of 5 rows: a check at every third unit and before every block is
    # handed on (so that the rows handed on have been checked)
    import ttbs.recorder

    monkeypatch.setattr(ttbs.recorder, "BLOCK_ROWS", 4)
    tape = Tape()
    streamed = Known(system, REC, n_units=601, rpu=1, n_rows=601)
    streamed.run(stream=tape)
    checks = {c[1] for c in streamed.calls if c[0] == "check"}
    flushed = {b[0] + len(b[1]) - 1 for b in tape.blocks}  # the last row of each block
    assert len(tape.blocks) == 121 and flushed <= checks and set(every3) <= checks
    assert checks == flushed | set(every3)


def test_the_check_stops_a_run_that_grew(system) -> None:
    """The loop's growth check on the recorded contact forces: a stand-in whose forces jump to
    1e12 N at row 4 stops at the first check after it with the divergence message."""

    class Jumps(Known):
        def advance(self, k, hist):  # noqa: ANN001, ANN201
            t, x = super().advance(k, hist)
            if k == 1:
                hist.P[4] = 1e12
            return t, x

    with pytest.raises(SolverError, match=r"^the solution diverged at t = 0\.06 s: a contact "
                                          r"force \(the wheel-rail contacts, row 0\) reached "
                                          r"1e\+12 N"):
        Jumps(system, REC).run()


class Grab(Checkpoint):
    def save(self, payload) -> None:  # noqa: ANN001
        self.got.append(pickle.loads(pickle.dumps(payload)))


def test_checkpoints_and_a_resume(system) -> None:
    """``every = 0``: a checkpoint after every unit but the last, each naming the next unit,
    with the stand-in's snapshot, its state, the history so far and the wall time; resumed
    from the one after unit 3, the loop restores (``restore(snapshot, 4)``), runs units 4 to 6
    only, and ends with the uninterrupted history, bit for bit. A long interval saves none."""
    ref = Known(system, REC).run()
    grab = Grab(path=None, every=0.0, tag="t")  # type: ignore[arg-type]
    grab.got = []
    Known(system, REC).run(checkpoint=grab)
    assert [p["next_unit"] for p in grab.got] == [1, 2, 3, 4, 5, 6]
    p = grab.got[3]
    assert p["integ"]["row"] == 12
    assert np.allclose(p["state"].v, 12e-9, rtol=1e-15, atol=0)
    assert np.array_equal(p["hist"].u[:13], ref.u[:13]) and not p["hist"].u[13:].any()
    assert 0.0 <= p["wall"] <= grab.got[-1]["wall"] < 60.0 and p["scales"].row == 13
    again = Known(system, REC)
    got = again.run(resume=grab.got[3])
    assert [c for c in again.calls if c[0] != "check"] == [
        ("begin", grab.got[3]["state"].u[0]), ("restore", 12, 4),
        ("advance", 4), ("advance", 5), ("advance", 6)]
    for name in ("u", "v", "a", "P", "time"):
        assert np.array_equal(getattr(ref, name), getattr(got, name)), name
    assert got.wall_time >= p["wall"]
    none = Grab(path=None, every=3600.0, tag="t")  # type: ignore[arg-type]
    none.got = []
    Known(system, REC).run(checkpoint=none)
    assert none.got == []


class Tape:
    """A recorder stand-in: the blocks it is handed, in order."""

    def __init__(self) -> None:
        self.blocks: list[tuple[int, np.ndarray, np.ndarray]] = []

    def consume(self, row0, u, v, a, P, w=None) -> None:  # noqa: ANN001
        self.blocks.append((row0, u.copy(), P.copy()))


@pytest.mark.parametrize(("n_rows", "rows", "starts"), [
    (20, 4, [0, 4, 7, 10, 13, 16, 19]), (19, 4, [0, 4, 7, 10, 13, 16, 19]),
    (20, 7, [0, 7, 13, 19])])
def test_a_streamed_run_hands_every_row_once_in_order(system, monkeypatch, n_rows, rows,
                                                      starts) -> None:
    """Streamed with blocks of ``4 // 3 * 3 + 1 = 4`` rows (``BLOCK_ROWS`` set to 4): the
    first block is rows 0 to 3 (the initial state and unit 0), then a unit's three rows a
    block (each flushed when the next unit would overflow it), the last rows at the end (two
    of 21 rows, or one alone of 20); with ``BLOCK_ROWS`` 7, blocks of two units. They join
    without gap or overlap, and equal the history held whole."""
    import ttbs.recorder

    ref = Known(system, REC, n_rows=n_rows).run()
    monkeypatch.setattr(ttbs.recorder, "BLOCK_ROWS", rows)
    tape = Tape()
    integ = Known(system, REC, n_rows=n_rows)
    hist = integ.run(stream=tape)
    assert hist.streaming and len(hist.u.buf) == rows // 3 * 3 + 1
    assert [b[0] for b in tape.blocks] == starts
    # a check before every block is handed on (its rows checked), and at every unit here
    checks = [c[1] for c in integ.calls if c[0] == "check"]
    assert set(starts[1:]) - {1} <= {c + 1 for c in checks}
    ends = [b[0] + len(b[1]) for b in tape.blocks]
    assert ends[:-1] == starts[1:] and ends[-1] == n_rows + 1
    assert np.array_equal(np.concatenate([b[1] for b in tape.blocks]), ref.u)
    assert np.array_equal(np.concatenate([b[2] for b in tape.blocks]), ref.P)


# ------------------------------------------------------------------ the helpers


def test_a_row_block_addresses_global_rows() -> None:
    """A block of rows ``[base, base + n)``: rows and slices by their global numbers, rows
    outside refused with the block's range in the message."""
    b = RowBlock(4, 2)
    b.base = 10
    b[10] = [5.0, 6.0]
    assert np.array_equal(b[10], [5.0, 6.0])
    b[10] = 0.0
    b[11] = [1.0, 2.0]
    b[12:14, 1] = 7.0
    assert np.array_equal(b.buf, [[0, 0], [1, 2], [0, 7], [0, 7]])
    assert np.array_equal(b[11], [1.0, 2.0]) and np.array_equal(b[:, 0], [0, 1, 0, 0])
    assert np.array_equal(b[12:], [[0, 7], [0, 7]]) and b[10:10].shape == (0, 2)
    assert np.array_equal(b[10:14:2], [[0, 0], [0, 7]])
    with pytest.raises(IndexError, match=r"^row 14 is not in the block \[10, 14\)$"):
        b[14]
    with pytest.raises(IndexError, match=r"^row 9 is not in the block \[10, 14\)$"):
        b[9] = 1.0
    with pytest.raises(IndexError, match=r"^rows 12:15 are not in the block \[10, 14\)$"):
        b[12:15]
    with pytest.raises(IndexError, match=r"^rows 9:12 are not in the block \[10, 14\)$"):
        b[9:12]
    with pytest.raises(IndexError, match=r"^rows 13:12 are not in the block \[10, 14\)$"):
        b[13:12]


def test_a_history_held_whole_and_streamed() -> None:
    """``empty``: ``n + 1`` rows of the recorded DOFs and contacts, times ``k dt``; ``cut``
    keeps the first rows; streamed, a block of ``min(block, n + 1)`` rows, ``fits`` up to
    its end, ``flush`` hands the rows done and moves the block on (zeroed)."""
    h = History.empty(5, 0.5, REC, 2, rec_w=np.array([3]))
    assert h.u.shape == h.v.shape == h.a.shape == (6, 3) and h.P.shape == (6, 2)
    assert h.w.shape == (6, 1) and np.array_equal(h.time, [0, 0.5, 1, 1.5, 2, 2.5])
    assert np.array_equal(h.rec_w, [3]) and h.rec_w.dtype == np.int64
    assert not h.streaming and h.fits(10 ** 9)
    h.u[:] = np.arange(6)[:, None]
    h.cut(3)
    assert len(h.time) == 3 and np.array_equal(h.u[:, 0], [0, 1, 2]) and h.P.shape == (3, 2)
    assert h.w.shape == (3, 1)
    tape = Tape()
    s = History.empty(9, 0.1, REC, 2, stream=tape, block=4)
    assert s.streaming and len(s.u.buf) == 4 and s.P.buf.shape == (4, 2)
    assert s.w.buf.shape == (4, 0) and s.rec_w.dtype == np.int64 and s.rec_w.size == 0
    assert s.fits(4) and not s.fits(5)
    s.u[2] = 5.0
    s.flush(3)
    assert [(b[0], len(b[1])) for b in tape.blocks] == [(0, 3)]
    assert tape.blocks[0][1][2, 0] == 5.0
    assert s.u.base == 3 and not s.u.buf.any() and s.fits(7) and not s.fits(8)
    assert s.rows(4, 3).row0 == 1  # rows 4-6: from the block's second row
    with pytest.raises(IndexError, match=r"^rows 5:8 are not in the block \[3, 7\)$"):
        s.rows(5, 3)
    s.flush(3)  # nothing done since: nothing handed
    assert len(tape.blocks) == 1
    small = History.empty(2, 0.1, REC, 1, stream=tape, block=100)
    assert len(small.u.buf) == 3
    s.cut(2)
    assert len(s.time) == 2


def test_the_loop_helpers_refuse_with_their_messages(system, tmp_path) -> None:
    """``check_finite``, ``make_integrator`` of an unknown method, a file that is not a
    checkpoint, and the default ``snapshot``/``restore`` of an integrator without them."""
    with pytest.raises(SolverError, match=r"^the solution diverged at t = 0\.125 s: reduce "
                                          r"solver\.dt \(now 0\.0001 s\) or check the case for "
                                          r"a negative or huge parameter$"):
        B.check_finite(np.array([0.0, np.nan]), np.zeros(1), 0.125, 1e-4)
    with pytest.raises(SolverError, match=r"reduce solver\.ratio \(now 5 s\)"):
        B.check_finite(np.zeros(2), np.array([np.inf]), 0.1, 5, what="solver.ratio")
    B.check_finite(np.zeros(2), np.zeros(1), 0.1, 1e-4)  # finite: no error
    odd = system.case.with_updates({"solver.method": "uts"})
    object.__setattr__(odd.solver, "method", "leapfrog")
    sys2 = build_system(odd)
    with pytest.raises(SolverError, match=r"^no integrator 'leapfrog' \((mts, uts|uts, mts)\)$"):
        B.make_integrator(sys2, REC)
    p = tmp_path / "x.ckpt"
    p.write_bytes(pickle.dumps({"a": 1}))
    with pytest.raises(SolverError, match=rf"^{p}: not a ttbs checkpoint$"):
        B.load_checkpoint(p)
    p.write_bytes(pickle.dumps([1, 2]))
    with pytest.raises(SolverError, match=r"not a ttbs checkpoint$"):
        B.load_checkpoint(p)
    integ = Known(system, REC)
    with pytest.raises(SolverError, match=r"^the integrator 'known' cannot be checkpointed$"):
        Integrator.snapshot(integ)
    with pytest.raises(SolverError, match=r"^the integrator 'known' cannot be resumed$"):
        Integrator.restore(integ, {}, 0)


def test_a_checkpoint_file_is_written_whole(tmp_path) -> None:
    """``save`` writes the payload with its tag through a scratch file renamed over the
    checkpoint (no scratch file left), marks the checkpoint saved, and ``load_checkpoint``
    reads it back."""
    p = tmp_path / "run.ckpt"
    c = Checkpoint(path=p, every=1.0, tag="case-A")
    assert c.saved is False
    c.save({"next_unit": 3, "x": np.arange(3)})
    assert c.saved is True and sorted(q.name for q in tmp_path.iterdir()) == ["run.ckpt"]
    data = B.load_checkpoint(p)
    assert data["tag"] == "case-A" and data["next_unit"] == 3
    assert np.array_equal(data["x"], [0, 1, 2])
    c.save({"next_unit": 4})
    assert B.load_checkpoint(p) == {"next_unit": 4, "tag": "case-A"}


def test_make_integrator_picks_by_name_and_wraps_the_window(system) -> None:
    """``solver.method`` names the class; a case with ``track.window`` gets the window
    integrator around it; ``rec_w`` is kept as int64; ``register`` adds a class by name."""
    from ttbs.integrate.mts import MTSIntegrator
    from ttbs.integrate.uts import UTSIntegrator
    from ttbs.integrate.window import WindowIntegrator

    u = B.make_integrator(system, REC, rec_w=[1.0, 2.0])
    assert type(u) is UTSIntegrator and u.rec_w.dtype == np.int64
    assert np.array_equal(u.rec_w, [1, 2])
    assert type(B.make_integrator(system, REC)).rec_w.size == 0
    mts = build_system(system.case.with_updates({"solver.method": "mts", "solver.ratio": 2}))
    assert type(B.make_integrator(mts, REC)) is MTSIntegrator
    win = build_system(system.case.with_updates(
        {"track.window": {"ahead": 20.0, "behind": 10.0}}))
    w = B.make_integrator(win, REC)
    assert type(w) is WindowIntegrator and w.inner_cls is UTSIntegrator
    assert B.INTEGRATORS["uts"] is UTSIntegrator and B.INTEGRATORS["mts"] is MTSIntegrator
    bare = build_system(system.case.with_updates({
        "track": {"model": "none"}, "train.vehicles": [{"type": "moving-force", "length": 1.0,
                                                          "axles": [{"offset": 0.0,
                                                                     "load": 1e5}]}]}))
    assert type(B.make_integrator(bare, REC[:1])) is UTSIntegrator  # no track: no window
    try:
        assert B.register(Known) is Known and B.INTEGRATORS["known"] is Known
    finally:
        B.INTEGRATORS.pop("known", None)
