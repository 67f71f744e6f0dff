"""Integrators behind one protocol, and the one run loop they share.

An integrator (:class:`Integrator`) advances the system in *units* (UTS: a chunk of
steps; MTS: one coarse window of ``ratio`` fine steps, or a group of windows with the
staggered coupling) and writes the recorded DOFs of the
instants a unit covers into a :class:`History`. :func:`run` does the rest for all of them:
the initial state, the loop, progress, the finite checks, the wall time and the work
counters. A new integrator subclasses :class:`Integrator`, sets ``name`` and is added to
:data:`INTEGRATORS` with :func:`register`; ``solver.method`` selects it by that name.
"""

from __future__ import annotations

import os
import pickle
import sys
import time as _time
import warnings
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from ttbs.errors import SolverError, interrupt_in
from ttbs.integrate.divergence import CHECK_EVERY, check_growth, static_scales
from ttbs.integrate.initial import initial_state
from ttbs.integrate.stepper import Rows, State
from ttbs.model.system import System

_PACKAGE = Path(__file__).resolve().parents[1]  # src/ttbs


def warn_user(message: str) -> None:
    """``warnings.warn(message)`` naming the caller of the outermost frame of the ttbs package
    on the stack: the user's own call into it (``ttbs.simulate``, an integrator's ``run``,
    through the moving window or not), however many frames come between. A fixed
    ``stacklevel`` names a frame of ttbs on some path, and the first frame outside the package
    can be a wrapper between two of its frames (mutmut's trampolines are)."""
    frame, level, outermost = sys._getframe(0), 1, 1  # level 1: this frame
    while frame is not None:
        if Path(frame.f_code.co_filename).resolve().is_relative_to(_PACKAGE):
            outermost = level
        frame, level = frame.f_back, level + 1
    warnings.warn(message, stacklevel=outermost + 1)

Progress = Callable[[int, int], None]
Observer = Callable[[float, State], None]
BLOCK = 512
"""Steps whose contact geometry is computed ahead in one vectorized call."""


class RowBlock:
    """Rows ``[base, base + len(buf))`` of a ``(rows, cols)`` history, addressed by their
    global row numbers (an integer or a slice of rows, then columns as NumPy takes them)."""

    def __init__(self, rows: int, cols: int) -> None:
        self.buf = np.zeros((rows, cols))
        self.base = 0

    def _rows(self, r: int | slice) -> int | slice:
        n = len(self.buf)
        if isinstance(r, slice):
            start = (r.start if r.start is not None else self.base) - self.base
            stop = (r.stop if r.stop is not None else self.base + n) - self.base
            if not 0 <= start <= stop <= n:
                raise IndexError(f"rows {r.start}:{r.stop} are not in the block "
                                 f"[{self.base}, {self.base + n})")
            return slice(start, stop, r.step)
        i = int(r) - self.base
        if not 0 <= i < n:
            raise IndexError(f"row {r} is not in the block [{self.base}, {self.base + n})")
        return i

    def _key(self, key: Any) -> Any:
        if isinstance(key, tuple):
            return (self._rows(key[0]), *key[1:])
        return self._rows(key)

    def __getitem__(self, key: Any) -> NDArray[np.float64]:
        return self.buf[self._key(key)]

    def __setitem__(self, key: Any, value: Any) -> None:
        self.buf[self._key(key)] = value


@dataclass
class History:
    """Time histories at full resolution, gathered at the recorded DOFs: held whole, or
    (``stream``, a :class:`~ttbs.recorder.Recorder`) one block of rows at a time (``u, v, a,
    P`` are then :class:`RowBlock` objects addressed by global row numbers, and
    :meth:`flush` hands the rows done to the recorder)."""

    time: NDArray[np.float64]
    u: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]
    P: NDArray[np.float64]
    rec_dofs: NDArray[np.int64]
    wall_time: float = 0.0
    counters: dict[str, int] = field(default_factory=dict)
    iterations: NDArray[np.int64] | None = None
    factors: dict[str, dict[str, object]] = field(default_factory=dict)
    stream: Any = None
    w: Any = field(default_factory=lambda: np.zeros((0, 0)))
    """Displacements only of the DOFs ``rec_w`` (the deck's twist and end rotations)."""
    rec_w: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    @classmethod
    def empty(cls, n_steps: int, dt: float, rec: NDArray[np.int64], nc: int,
              rec_w: NDArray[np.int64] | None = None, stream: Any = None,
              block: int = 0) -> History:
        """Rows for ``n_steps`` steps and the initial state (``rec_w``: DOFs recorded in
        displacement only); with ``stream``, a block of ``block`` rows at a time."""
        time = np.arange(n_steps + 1) * dt
        rw = np.zeros(0, dtype=np.int64) if rec_w is None else np.asarray(rec_w, np.int64)
        if stream is not None:
            rows = min(block, n_steps + 1)
            u, v, a, w = (RowBlock(rows, k) for k in (len(rec), len(rec), len(rec), len(rw)))
            return cls(time=time, u=u, v=v, a=a, P=RowBlock(rows, nc),  # type: ignore[arg-type]
                       rec_dofs=rec, stream=stream, w=w, rec_w=rw)
        z = np.zeros((n_steps + 1, len(rec)))
        return cls(time=time, u=z, v=z.copy(), a=z.copy(), P=np.zeros((n_steps + 1, nc)),
                   rec_dofs=rec, w=np.zeros((n_steps + 1, len(rw))), rec_w=rw)

    @property
    def streaming(self) -> bool:
        return self.stream is not None

    def fits(self, end_row: int) -> bool:
        """Whether rows up to ``end_row`` (excluded) fit in the block held (always, whole)."""
        if not self.streaming:
            return True
        blk = self.u
        return end_row <= blk.base + len(blk.buf)  # type: ignore[union-attr]

    def flush(self, end_row: int) -> None:
        """Hand rows ``[base, end_row)`` to the recorder and start the next block there."""
        if not self.streaming:
            return
        blocks = (self.u, self.v, self.a, self.P, self.w)
        base = self.u.base  # type: ignore[union-attr]
        n = end_row - base
        if n > 0:
            self.stream.consume(base, *(b.buf[:n] for b in blocks))  # type: ignore[union-attr]
        for b in blocks:
            b.buf[:] = 0.0  # type: ignore[union-attr]
            b.base = end_row  # type: ignore[union-attr]

    def record(self, row: int, state: State, P: NDArray[np.float64]) -> None:
        """Row ``row`` from a full state (a recorded DOF of -1, the ground, reads 0): what
        :meth:`Stepper.run_steps <ttbs.integrate.stepper.Stepper.run_steps>` records, the
        Python way (:meth:`Rows.write <ttbs.integrate.stepper.Rows.write>`)."""
        target = self.rows(row, 1)
        target.write(target.row0, state, P)

    def rows(self, row: int, count: int) -> Rows:
        """Where rows ``[row, row + count)`` go, for :meth:`Stepper.run_steps
        <ttbs.integrate.stepper.Stepper.run_steps>` (streamed: the rows of the block held,
        which must hold them)."""
        if self.streaming:
            i = self.u._rows(slice(row, row + count)).start  # type: ignore[union-attr]
            U, V, A, W, PP = (b.buf for b in (self.u, self.v, self.a, self.w, self.P))
        else:
            i, U, V, A, W, PP = row, self.u, self.v, self.a, self.w, self.P
        return Rows(U, V, A, W, PP, i, self.rec_dofs, self.rec_w)  # type: ignore[arg-type]

    def cut(self, rows: int) -> None:
        """Keep the first ``rows`` instants (streamed: the recorder takes no more)."""
        if self.streaming:
            self.time = self.time[:rows]
            return
        self.time, self.u, self.v, self.a, self.P, self.w = (
            self.time[:rows], self.u[:rows], self.v[:rows], self.a[:rows], self.P[:rows],
            self.w[:rows])


def check_finite(u: NDArray[np.float64], P: NDArray[np.float64], t: float, dt: float,
                 what: str = "solver.dt") -> None:
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(P))):
        raise SolverError(
            f"the solution diverged at t = {t:.4g} s: reduce {what} (now {dt:g} s) or check the "
            "case for a negative or huge parameter"
        )


class Integrator(ABC):
    """One time-integration method (module docstring).

    The system is built once and handed over; ``rec`` are the global DOFs to record
    (-1: the ground), ``rec_w`` those recorded in displacement only (:attr:`History.w`;
    set by :func:`make_integrator`). Subclasses set ``n_units`` (units to run), ``n_out``
    (recorded steps, the rows of the history less one) and ``dt`` (the recorded instants'
    step) in ``__init__``.
    """

    name: ClassVar[str] = ""
    n_units: int
    n_out: int
    n_rows: int
    dt: float

    rec_w: NDArray[np.int64] = np.zeros(0, dtype=np.int64)

    def __init__(self, system: System, rec: NDArray[np.int64]) -> None:
        self.sys = system
        self.rec = rec

    @abstractmethod
    def begin(self, state: State, hist: History) -> None:
        """Take the initial state (full vector)."""

    @abstractmethod
    def advance(self, k: int, hist: History) -> tuple[float, State | None]:
        """Run unit ``k``, record its instants; returns the time at its end and, if asked
        by :meth:`full_state`, nothing else (``None``)."""

    @abstractmethod
    def full_state(self) -> State:
        """The full state at the end of the last unit (for observers)."""

    @abstractmethod
    def check(self, t: float) -> None:
        """Raise :class:`~ttbs.errors.SolverError` if the state is not finite."""

    @abstractmethod
    def counters(self) -> dict[str, int]:
        """Work counters: ``factorizations``, ``solves``, ``contact_solves``,
        ``green_columns``, ``n_steps``, and the method's own."""

    def factor_info(self) -> dict[str, dict[str, object]]:
        """The factorizations, by attribute suffix (``""`` for one, ``"_fine"``...)."""
        return {}

    def initial_state(self) -> tuple[State, NDArray[np.float64]]:
        """The state at t = 0 (full vector of :attr:`sys`) and the contact forces: the static
        equilibrium, moving (:func:`~ttbs.integrate.initial.initial_state`)."""
        return initial_state(self.sys.whole(), self.dt)

    def seek(self, next_unit: int) -> None:  # noqa: B027 - optional hook
        """Get ready to run from unit ``next_unit`` on, after :meth:`begin` (geometry computed
        ahead in blocks)."""

    def finish(self, hist: History) -> None:  # noqa: B027 - optional hook
        """After the loop (MTS cuts its last window here)."""

    def snapshot(self) -> dict[str, object]:
        """The integrator's changing state after a unit, for a checkpoint (:func:`run`)."""
        raise SolverError(f"the integrator {self.name!r} cannot be checkpointed")

    def restore(self, data: dict[str, object], next_unit: int) -> None:
        """Take back a :meth:`snapshot`; the next unit to run is ``next_unit``."""
        raise SolverError(f"the integrator {self.name!r} cannot be resumed")

    rows_per_unit: int = 1
    """History rows a unit writes (UTS :data:`~ttbs.integrate.uts.CHUNK` steps, the last unit
    fewer; MTS its ratio)."""

    def run(self, progress: Progress | None = None, initial: State | None = None,
            observer: Observer | None = None, checkpoint: Checkpoint | None = None,
            resume: dict[str, object] | None = None, stream: Any = None) -> History:
        try:
            return run(self, progress, initial, observer, checkpoint, resume, stream)
        except SystemError as exc:  # a signal acted on as a compiled kernel returned
            interrupt = interrupt_in(exc)
            if interrupt is None:
                raise
            raise interrupt from None


INTEGRATORS: dict[str, type[Integrator]] = {}
"""The registered methods, by ``solver.method`` name."""


def register(cls: type[Integrator]) -> type[Integrator]:
    """Class decorator: make ``cls`` selectable as ``solver.method = cls.name``."""
    INTEGRATORS[cls.name] = cls
    return cls


def make_integrator(system: System, rec: NDArray[np.int64],
                    rec_w: NDArray[np.int64] | None = None) -> Integrator:
    """The integrator of ``solver.method``, recording ``rec`` (and ``rec_w`` in displacement
    only)."""
    method = system.case.solver.method
    if method not in INTEGRATORS:
        raise SolverError(f"no integrator {method!r} ({', '.join(INTEGRATORS)})")
    track = system.case.track
    if getattr(track, "window", None) is not None:
        from ttbs.integrate.window import WindowIntegrator

        integ: Integrator = WindowIntegrator(system, rec, INTEGRATORS[method])
    else:
        integ = INTEGRATORS[method](system, rec)
    if rec_w is not None:
        integ.rec_w = np.asarray(rec_w, dtype=np.int64)
    return integ


@dataclass
class Checkpoint:
    """Save the run's state to ``path`` every ``every`` seconds of wall time (atomically: a
    run killed while it writes leaves the previous checkpoint whole); ``tag`` (the resolved
    case) goes with it, so that a resume can check it continues the same run."""

    path: Path
    every: float
    tag: str
    saved: bool = False
    """Whether this run has saved a checkpoint (its scratch files are then named in it)."""

    def save(self, payload: dict[str, object]) -> None:
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.part")
        with open(tmp, "wb") as f:
            pickle.dump({**payload, "tag": self.tag}, f, protocol=pickle.HIGHEST_PROTOCOL)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.path)
        self.saved = True


def load_checkpoint(path: Path) -> dict[str, object]:
    """The payload of a checkpoint file (see :class:`Checkpoint`)."""
    with open(path, "rb") as f:
        data = pickle.load(f)
    if not isinstance(data, dict) or "next_unit" not in data:
        raise SolverError(f"{path}: not a ttbs checkpoint")
    return data


def run(integ: Integrator, progress: Progress | None = None, initial: State | None = None,
        observer: Observer | None = None, checkpoint: Checkpoint | None = None,
        resume: dict[str, object] | None = None, stream: Any = None) -> History:
    """The shared loop: initial state (default: static equilibrium, moving), the units,
    progress, finite checks, wall time and counters; ``observer`` sees the full state after
    every unit. ``checkpoint`` saves the state every so many seconds; ``resume`` (a loaded
    checkpoint) continues from it, to the same results as an uninterrupted run. ``stream`` (a
    :class:`~ttbs.recorder.Recorder`) takes the history a block of rows at a time (the
    history then holds one block: :data:`~ttbs.recorder.BLOCK_ROWS` rows)."""
    sys_ = integ.sys
    k0, wall0 = 0, 0.0
    if resume is not None:
        hist = resume["hist"]  # type: ignore[assignment]
        assert isinstance(hist, History)
        state = resume["state"]  # type: ignore[assignment]
        integ.begin(state, hist)  # type: ignore[arg-type]
        k0 = int(resume["next_unit"])  # type: ignore[call-overload]
        integ.restore(resume["integ"], k0)  # type: ignore[arg-type]
        scales = resume["scales"]
        wall0 = float(resume["wall"])  # type: ignore[arg-type]
    else:
        state, P = integ.initial_state()
        if initial is not None:
            state = initial
        from ttbs.recorder import BLOCK_ROWS

        rpu = integ.rows_per_unit
        hist = History.empty(integ.n_rows, integ.dt, integ.rec, sys_.contacts.n, integ.rec_w,
                             stream, block=max(BLOCK_ROWS // rpu, 1) * rpu + 1)
        hist.record(0, state, P)
        integ.begin(state, hist)
        scales = static_scales(sys_, state.u)
    nu = integ.n_units
    report = max(1, nu // 200)
    # divergence: a few reductions every so many units (CHECK_EVERY steps at most)
    every = max(1, min(report, CHECK_EVERY // integ.rows_per_unit))
    t0 = _time.perf_counter()
    last_save = t0
    rpu = integ.rows_per_unit
    last_row = integ.n_rows  # the history's last row
    for k in range(k0, nu):
        t, _ = integ.advance(k, hist)
        if observer is not None:
            observer(t, integ.full_state())
        end_row = min((k + 1) * rpu, last_row) + 1  # rows written: [0, end_row)
        flush = hist.streaming and (k == nu - 1 or not hist.fits(end_row + rpu))
        if (k + 1) % every == 0 or k == nu - 1 or flush:
            integ.check(t)
            row = min(int(round(t / integ.dt)), last_row)
            check_growth(sys_, scales, t, integ.full_state().u, hist.P[scales.row : row + 1])
            scales.row = row + 1
        if flush:
            hist.flush(end_row)
        if progress is not None and ((k + 1) % report == 0 or k == nu - 1):
            progress(min((k + 1) * rpu, integ.n_out), integ.n_out)  # steps, as documented
        if checkpoint is not None and k < nu - 1:
            now = _time.perf_counter()
            if now - last_save >= checkpoint.every:
                checkpoint.save({"next_unit": k + 1, "hist": hist, "integ": integ.snapshot(),
                                 "state": integ.full_state(), "scales": scales,
                                 "wall": wall0 + now - t0})
                last_save = _time.perf_counter()
    hist.wall_time = wall0 + _time.perf_counter() - t0
    integ.finish(hist)
    hist.counters = integ.counters()
    hist.factors = integ.factor_info()
    return hist
