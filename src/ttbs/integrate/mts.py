"""MTS: a fine step for the train-track subsystem F, a coarse step for the bridge subsystem C.

The structure's DOFs are cut at one layer of support springs (``docs/method.md``):

- ``partition = "bridge"``: at the springs that end on the deck. F = vehicles, rail, sleepers
  and ground ballast; C = the bridge (with the lumped ballast bed).
- ``partition = "rail"``: at the rail pads. F = vehicles and rail; C = sleepers, ballast, bridge.

Each side keeps the diagonal blocks of the monolithic matrices (``M_FF, C_FF, K_FF`` and
``M_CC, C_CC, K_CC``: every interface spring's own diagonal terms stay on its side, form (b) of
``docs/method.md``); the off-diagonal blocks ``K_FC, C_FC`` carry the interaction. F is loaded
by ``-(K_FC u_C(t) + C_FC v_C(t))`` with C's motion predicted over the window, C by
``-(K_CF u_F + C_CF v_F)`` at the window end. Each side's effective matrix is factorized once.

One coarse window ``[T_n, T_n + DT]``, ``DT = ratio * dt``:

1. predict C's motion: ``u + v tau + a tau^2 / 2`` (constant acceleration, the default) or
   ``u + v tau`` (``predictor = "linear"``);
2. sub-cycle F: ``ratio`` fine steps from its saved state (:class:`~ttbs.integrate.stepper.State`
   is immutable: *revert* is keeping the saved one);
3. advance C by one coarse step;
4. ``coupling = "iterated"``: replace the prediction by the cubic Hermite interpolation between
   C's old and new states (Newmark's own trajectory for beta = 1/4, gamma = 1/2) and redo 2-3
   until C's interface motion changes by less than ``tol`` (relative, floor 1e-9 m and
   1e-9 m / DT), at most ``max_iter`` passes; ``"staggered"``: one pass.

With ``ratio = 1`` and iterated coupling the converged window is the monolithic Newmark step:
MTS equals UTS to the tolerance.

References
----------
.. [1] Zhu, Z. et al., "An efficient multi-time-step method for train-track-bridge
   interaction", Computers & Structures 196, 2018.
.. [2] Gravouil, A., Combescure, A., "Multi-time-step explicit-implicit method for non-linear
   structural dynamics", Int. J. Numer. Meth. Eng. 50, 2001.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from ttbs.errors import CaseError
from ttbs.integrate import kernels
from ttbs.integrate.base import BLOCK, History, Integrator, check_finite, register, warn_user
from ttbs.integrate.newmark import Newmark
from ttbs.integrate.stepper import Interface, Rows, State, Stepper
from ttbs.model.system import System


@dataclass
class Partition:
    """The cut: global DOF indices of F and C, and the coupling blocks."""

    kind: str
    F: NDArray[np.int64]
    C: NDArray[np.int64]
    K_FC: sp.csr_matrix
    C_FC: sp.csr_matrix
    K_CF: sp.csr_matrix
    C_CF: sp.csr_matrix
    iface_C: NDArray[np.int64]  # C-local DOFs that F's equations see


PARTITIONS = {
    "bridge": "C = the structure's group 'bridge' (the cut at the springs that end on the deck)",
    "rail": "C = every structure DOF outside the group 'rail' (the cut at the rail pads)",
}
"""The partition types by name, and the named groups they are made of."""


def partition_dofs(system: System, kind: str) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Global DOFs of F and C for ``partition = kind``, from the structure's named groups."""
    st = system.structure
    n_s = st.n
    if len(st.dofs("rail")) == 0:
        raise CaseError(
            "solver.method",
            "'mts' needs a track (track.model = 'layered'): without one the wheels touch the "
            "deck and the cut would move with the train; use 'uts'",
        )
    if kind == "bridge":
        coarse = st.dofs("bridge")
    else:
        mask = np.ones(n_s, dtype=bool)
        mask[st.dofs("rail")] = False
        coarse = np.flatnonzero(mask)
    if len(coarse) == 0:
        raise CaseError("bridge.model", "'mts' needs a bridge (or track layers) to put in the "
                        "coarse subsystem")
    fine_mask = np.ones(system.n, dtype=bool)
    fine_mask[coarse] = False
    return np.flatnonzero(fine_mask), np.asarray(np.sort(coarse), dtype=np.int64)


def make_partition(system: System, kind: str):
    """Split ``system`` into the fine subsystem F and the coarse subsystem C (each a
    :class:`~ttbs.model.system.Subsystem` with its own local DOFs)."""
    F, C = partition_dofs(system, kind)
    K, Cm, M = system.K, system.C, system.M

    def block(A: sp.csr_matrix, rows: NDArray, cols: NDArray) -> sp.csr_matrix:
        return sp.csr_matrix(A[rows][:, cols])

    coupling = block(K, F, C)
    damping = block(Cm, F, C)
    if abs(block(M, F, C)).sum() != 0.0:
        raise AssertionError("mass coupling across the cut")  # interface springs are massless
    iface = np.unique(np.concatenate([coupling.indices, damping.indices]))
    part = Partition(kind, F, C, coupling, damping, block(K, C, F), block(Cm, C, F), iface)
    whole = system.whole()
    return part, whole.restrict(F, keep_contacts=True), whole.restrict(C, keep_contacts=False)


def _hermite(tau: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """Cubic Hermite basis on [0, 1] and its derivative (per unit of tau)."""
    t2, t3 = tau * tau, tau * tau * tau
    h = (2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + tau, -2 * t3 + 3 * t2, t3 - t2)
    dh = (6 * t2 - 6 * tau, 3 * t2 - 4 * tau + 1, -6 * t2 + 6 * tau, 3 * t2 - 2 * tau)
    return h, dh


@register
class MTSIntegrator(Integrator):
    """Multi-time-step integration (module docstring); a unit is one coarse window, or with
    the staggered coupling a group of windows (:meth:`_group`) run in one compiled call
    (:func:`kernels.mts_windows`) where both steppers are compiled."""

    name = "mts"

    def __new__(cls, system: System, rec_dofs: NDArray[np.int64],
                reuse: MTSIntegrator | None = None) -> MTSIntegrator:
        # the dual couplings (GC, PH, conserving) are their own integrator (ttbs.integrate.gc)
        if cls is MTSIntegrator and system.case.solver.coupling in ("gc", "ph", "conserving"):
            from ttbs.integrate.gc import LagrangeMTS

            cls = LagrangeMTS
        return super().__new__(cls)

    def __init__(self, system: System, rec_dofs: NDArray[np.int64],
                 reuse: MTSIntegrator | None = None) -> None:
        super().__init__(system, rec_dofs)
        s = system.case.solver
        self.s = s
        self.m = int(s.ratio)
        self.dt = s.dt
        self.DT = self.m * s.dt
        self.part, self.fsys, self.csys = make_partition(system, s.partition)
        if reuse is not None and reuse.fine.same_matrices(self.fsys):
            # the moving track window, moved along uniform track: F is the same matrix
            self.fine = reuse.fine
            self.fine.rebind(self.fsys)
            self.reused = True
        else:
            self.fine = Stepper(self.fsys, Newmark(s.dt, s.beta, s.gamma))
            self.reused = False
        self.coarse = Stepper(self.csys, Newmark(self.DT, s.beta, s.gamma))
        n_steps = max(1, int(np.ceil(system.t_end / s.dt - 1e-9)))
        self.n_windows = self.n_units = int(np.ceil(n_steps / self.m))
        self.n_steps = self.n_rows = self.n_windows * self.m
        self.n_out = n_steps  # the histories stop where UTS's would: the last window is cut
        self.rows_per_unit = self.m
        n = system.n
        # where each recorded DOF lives: F-local, C-local or ground
        fmap = np.full(n + 1, -1, dtype=np.int64)
        cmap = np.full(n + 1, -1, dtype=np.int64)
        fmap[self.part.F] = np.arange(len(self.part.F))
        cmap[self.part.C] = np.arange(len(self.part.C))
        self.rec_in_f = fmap[rec_dofs]
        self.rec_in_c = cmap[rec_dofs]
        self._fmap, self._cmap = fmap, cmap
        p = self.part
        self._iface_rows = np.flatnonzero(np.diff(p.K_FC.indptr) + np.diff(p.C_FC.indptr))
        self._K_FC_i = sp.csr_matrix(p.K_FC[self._iface_rows])
        self._C_FC_i = sp.csr_matrix(p.C_FC[self._iface_rows])
        self._setup_compiled()
        self.group = self._group(system)
        self.n_units = -(-self.n_windows // self.group)
        self.rows_per_unit = self.group * self.m
        self.accel = None
        if s.coupling == "iterated" and s.acceleration != "none":
            from ttbs.integrate.accel import InterfaceAccelerator

            self.accel = InterfaceAccelerator(s.acceleration, s.relaxation)

    def single_windows(self) -> None:
        """One window a unit (before the run): for an observer that must see every window's
        state (``ttbs.integrate.stability.energy_drift``)."""
        self.group = 1
        self.n_units = self.n_windows
        self.rows_per_unit = self.m

    def _group(self, system: System) -> int:
        """Windows a unit: one for the iterated coupling (its passes are Python's); for the
        staggered one as many as make :data:`~ttbs.integrate.uts.CHUNK` steps, at most a 200th
        of the run (the run loop's progress and checks come between units) and on the moving
        track window as many as keep the train's run in a unit within its ``shift``; the
        largest power of two within those."""
        from ttbs.integrate.uts import CHUNK

        if self.s.coupling != "staggered":
            return 1
        fit = min(max(1, CHUNK // self.m), max(1, self.n_windows // 200))
        win = getattr(system.case.track, "window", None)
        run = abs(float(system.speed)) * self.DT  # metres a window
        if win is not None and run > 0:
            fit = min(fit, int(win.shift / run))
        g = 1
        while 2 * g <= fit:
            g *= 2
        return g

    def _setup_compiled(self) -> None:
        """Whether a window runs as one compiled call (:func:`kernels.mts_windows`): the
        staggered coupling, both steppers compiled, and C without contacts or moving forces
        (the bridge cut and the pad cut alike). Its constant arguments."""
        fine, coarse, s = self.fine, self.coarse, self.s
        self.compiled = (s.coupling == "staggered" and fine._fusable and coarse._fusable
                         and coarse.contact.nc == 0 and not coarse.has_forces)
        if not self.compiled:
            return
        p, m = self.part, self.m

        def csr(A: sp.csr_matrix) -> tuple:
            A = sp.csr_matrix(A)
            return (A.indptr.astype(np.int64), A.indices.astype(np.int64),
                    np.asarray(A.data, dtype=float))

        tau = self.dt * np.arange(1, m + 1)
        one, zero = np.ones_like(tau), np.zeros_like(tau)
        self._c_args = (
            kernels.interface_pattern(p.K_FC, p.C_FC), kernels.interface_pattern(p.K_CF, p.C_CF),
            csr(p.K_CF), csr(p.C_CF), np.column_stack([one, tau, 0.5 * tau * tau]),
            np.column_stack([zero, one, tau]), s.predictor == "constant-acceleration")
        self._c_loads = np.zeros((m, len(p.F)))  # F's extra loads: zero off the interface
        e = np.zeros(0, dtype=np.int64)
        z = np.zeros((1, 0))
        self._no_rows = (e, z, z, z, e, z, z, 0)
        empty = Interface.none()
        self._no_iface = (empty.K.indptr.astype(np.int64), empty.K.indices.astype(np.int64),
                          empty.K.data, empty.C.indptr.astype(np.int64),
                          empty.C.indices.astype(np.int64), empty.C.data, empty.q, 0)
        coarse.prepare(np.array([self.DT]))  # C's steps need no geometry: once

    def _advance_compiled(self, w: int, count: int, hist: History) -> int:
        """Windows ``w .. w + count - 1`` (of one prepared block) in one compiled call
        (:func:`kernels.mts_windows`); returns the windows done: fewer than ``count`` when a
        fine step met a DOF without a Green cache slot (that window is not committed)."""
        m, fine, coarse = self.m, self.fine, self.coarse
        sf, sc = self.sf, self.sc
        i0 = w * m + 1
        R = hist.rows(i0, count * m)
        rows_f = (self.rec_in_f, R.U, R.V, R.A, self._w_in_f, R.W, R.P, R.row0)
        fA, fB, fC = fine.kernel_parts()
        cA, cB, cC = coarse.kernel_parts()
        try:
            (uF, vF, aF, P, uC, vC, aC, q_end, load_c, clock, done,
             status) = kernels.mts_windows(
                count, (w % self.per_block) * m, m, fA, fine._c, fB, fine.contact.cache.clock,
                fC, sf.u, sf.v, sf.a, rows_f, cA, coarse._c, cB, cC, sc.u, sc.v, sc.a,
                self._no_rows, self._no_iface, *self._c_args, self._c_loads,
                self.s.transfer == "average", self.q_start, self.load_star, self._H, self._dH,
                self.tau, self.DT, self.ccols, self.cidx, self.wccols, self.wcidx, R.U, R.V,
                R.A, R.W, R.row0)
        except np.linalg.LinAlgError:
            from ttbs.errors import SolverError

            raise SolverError("the contact equations are singular: check the contact "
                              "stiffness") from None
        fine.contact.cache.clock = clock
        if done:
            fine.count_steps(m * done, clock)
            fine.end_geometry((w + done - 1) % self.per_block * m + m - 1)
            coarse.count_steps(done, coarse.contact.cache.clock)
            r = R.row0 + (done - 1) * m
            self.bufP[:] = R.P[r : r + m]
            self.iters[w : w + done] = 1
            self.sf, self.sc = State(uF, vF, aF), State(uC, vC, aC)
            self.q_start, self.load_star = q_end, load_c
        return int(done)

    # ----------------------------------------------------------------- interface loads
    def _add_interface(self, q: NDArray[np.float64], f: State) -> NDArray[np.float64]:
        """``q - (K_CF u_F + C_CF v_F)``: the load of F's interface springs on C, added."""
        K, C = self.part.K_CF, self.part.C_CF
        return kernels.add_pair_products(q, -1.0, K.indptr, K.indices, K.data, C.indptr,
                                         C.indices, C.data, f.u, f.v)

    def _load_predicted(self, c: State) -> NDArray[np.float64]:
        """F's load (rows: the m fine steps) from C's predicted motion: ``u + v tau + a tau^2/2``
        (``predictor = "constant-acceleration"``) or ``u + v tau`` (``"linear"``)."""
        a = c.a if self.s.predictor == "constant-acceleration" else np.zeros_like(c.a)
        X = np.column_stack([c.u, c.v, a])
        tau = self.dt * np.arange(1, self.m + 1)
        one, zero = np.ones_like(tau), np.zeros_like(tau)
        coef_k = np.column_stack([one, tau, 0.5 * tau * tau])
        coef_c = np.column_stack([zero, one, tau])
        return self._on_interface(coef_k, coef_c, X)

    def _on_interface(self, coef_k: NDArray[np.float64], coef_c: NDArray[np.float64],
                      X: NDArray[np.float64]) -> NDArray[np.float64]:
        """``-(coef_k (K_FC X)^T + coef_c (C_FC X)^T)`` (m, n_F), computed on the rows of F
        that the coupling reaches only (the rest of F's load is zero)."""
        rows, K, C = self._iface_rows, self._K_FC_i, self._C_FC_i
        out = np.zeros((len(coef_k), len(self.part.F)))
        out[:, rows] = -(coef_k @ (K @ X).T + coef_c @ (C @ X).T)
        return out

    def _load_hermite(self, c0: State, c1: State) -> NDArray[np.float64]:
        """F's load (rows: the m fine steps) from the cubic Hermite between C's states."""
        DT = self.DT
        X = np.column_stack([c0.u, DT * c0.v, c1.u, DT * c1.v])
        h, dh = _hermite(np.arange(1, self.m + 1) / self.m)
        coef_k, coef_c = np.column_stack(h), np.column_stack(dh) / DT
        return self._on_interface(coef_k, coef_c, X)

    # ----------------------------------------------------------------- the protocol
    def begin(self, state: State, hist: History) -> None:
        p, m = self.part, self.m
        u = state.u
        self.sf = State(u[p.F], state.v[p.F], state.a[p.F])
        self.sc = State(u[p.C], state.v[p.C], state.a[p.C])
        self.iters = np.zeros(self.n_windows, dtype=np.int64)
        self.unconverged = 0
        self.q_start = -(p.K_CF @ self.sf.u + p.C_CF @ self.sf.v)
        self.load_star = self.q_start
        self.fcols = np.flatnonzero(self.rec_in_f >= 0)
        self.ccols = np.flatnonzero(self.rec_in_c >= 0)
        self.fidx, self.cidx = self.rec_in_f[self.fcols], self.rec_in_c[self.ccols]
        self.tau = np.arange(1, m + 1) / m
        self.h, self.dh = _hermite(self.tau)
        # windows of prepared geometry: whole groups, so that no unit straddles two blocks
        self.per_block = self.group * max(1, BLOCK // (m * self.group))
        # one window's F-side records, overwritten by every pass, copied out on commit
        nf = len(self.fcols)
        self.bufF, self.bufV, self.bufA = (np.zeros((m, nf)) for _ in range(3))
        self.bufP = np.zeros((m, self.fine.contact.nc))
        # the DOFs recorded in displacement only (History.w), the same way
        w_in_f, w_in_c = self._fmap[self.rec_w], self._cmap[self.rec_w]
        self.wfcols, self.wccols = np.flatnonzero(w_in_f >= 0), np.flatnonzero(w_in_c >= 0)
        self.wfidx, self.wcidx = w_in_f[self.wfcols], w_in_c[self.wccols]
        self.bufW = np.zeros((m, len(self.wfcols)))
        self._w_in_f = w_in_f
        self._H, self._dH = np.array(self.h), np.array(self.dh)

    def advance(self, k: int, hist: History) -> tuple[float, None]:
        """Unit ``k``: windows ``k group ..`` (a group of the staggered coupling's windows, in
        one compiled call where it can; one window otherwise)."""
        G, m = self.group, self.m
        w0 = k * G
        w1 = min(w0 + G, self.n_windows)
        if w0 % self.per_block == 0:  # the fine steps' geometry, computed ahead for a block
            first = w0 * m + 1
            self.fine.prepare(self.dt * np.arange(first, first + self.per_block * m))
        w = w0
        while w < w1:
            if self.compiled:
                w += self._advance_compiled(w, w1 - w, hist)
                if w == w1:
                    break
            self._window(w, hist)  # a Green cache miss in the compiled call, or not compiled
            w += 1
        return w1 * self.DT, None

    def _window(self, w: int, hist: History) -> None:
        """Window ``w`` in Python (the iterated coupling's passes, the module docstring)."""
        p, m, s = self.part, self.m, self.s
        iterated = s.coupling == "iterated"
        average = s.transfer == "average"
        tol = s.tol
        sf, sc = self.sf, self.sc
        bufF, bufV, bufA, bufP, bufW = self.bufF, self.bufV, self.bufA, self.bufP, self.bufW
        fidx, wfidx = self.fidx, self.wfidx
        T0 = w * self.DT
        wb = w % self.per_block
        self.coarse.prepare(np.array([T0 + self.DT]))
        loads = self._load_predicted(sc)
        # the prediction at the window end, for the first convergence check
        ca = sc.a if s.predictor == "constant-acceleration" else 0.0 * sc.a
        prev_u = (sc.u + self.DT * sc.v + 0.5 * self.DT**2 * ca)[p.iface_C]
        prev_v = (sc.v + self.DT * ca)[p.iface_C]
        passes = 0
        if self.accel is not None:
            self.accel.reset()
        while True:
            passes += 1
            # the m fine steps in one call, recorded into the window's buffers; with the
            # average transfer the interface load of the first m - 1 steps summed into q_sum
            q_sum = 0.5 * self.q_start if average else np.zeros(0)
            s_f, _ = self.fine.run_steps(
                sf, wb * m, m, loads, Rows(bufF, bufV, bufA, bufW, bufP, 0, fidx, wfidx),
                Interface(p.K_CF, p.C_CF, q_sum, m - 1 if average else 0))
            q_end = self._add_interface(np.zeros(len(p.C)), s_f)
            if average:
                # the impulse F's springs gave C over the window (trapezoidal over the fine
                # steps), imposed through Newmark's trapezoidal load (F*_n + F*_n+1) / 2
                q_mean = (q_sum + 0.5 * q_end) / m
                load_c = 2.0 * q_mean - self.load_star
            else:
                load_c = q_end
            s_c, _ = self.coarse.step(sc, 0, load_c)
            if not iterated:
                break
            du = np.abs(s_c.u[p.iface_C] - prev_u).max(initial=0.0)
            dv = np.abs(s_c.v[p.iface_C] - prev_v).max(initial=0.0)
            scale_u = max(np.abs(s_c.u[p.iface_C]).max(initial=0.0), 1e-9)
            scale_v = max(np.abs(s_c.v[p.iface_C]).max(initial=0.0), 1e-9 / self.DT)
            if du <= tol * scale_u and dv <= tol * scale_v:
                break
            if passes >= s.max_iter:
                self.unconverged += 1
                break
            if self.accel is None:
                prev_u, prev_v = s_c.u[p.iface_C], s_c.v[p.iface_C]
                loads = self._load_hermite(sc, s_c)
            else:  # the accelerated update of C's interface motion (ttbs.integrate.accel)
                x = self.accel.update(np.concatenate([prev_u, self.DT * prev_v]),
                                      np.concatenate([s_c.u[p.iface_C],
                                                      self.DT * s_c.v[p.iface_C]]))
                ni = len(p.iface_C)
                prev_u, prev_v = x[:ni], x[ni:] / self.DT
                u1, v1 = s_c.u.copy(), s_c.v.copy()
                u1[p.iface_C], v1[p.iface_C] = prev_u, prev_v
                loads = self._load_hermite(sc, State(u1, v1, s_c.a))
        self.iters[w] = passes
        # commit, and record the window (C interpolated: Hermite for u, v; linear for a)
        i0 = w * m + 1
        rows = slice(i0, i0 + m)
        fcols, ccols = self.fcols, self.ccols
        hist.u[rows, fcols], hist.v[rows, fcols], hist.a[rows, fcols] = bufF, bufV, bufA
        hist.P[rows] = bufP
        hist.w[rows, self.wfcols] = bufW
        if len(self.wccols):
            h, DT, wc = self.h, self.DT, self.wcidx
            hist.w[rows, self.wccols] = (h[0][:, None] * sc.u[wc] + h[1][:, None] * DT * sc.v[wc]
                                         + h[2][:, None] * s_c.u[wc]
                                         + h[3][:, None] * DT * s_c.v[wc])
        if len(ccols):
            h, dh, tau, DT, cidx = self.h, self.dh, self.tau, self.DT, self.cidx
            u0, v0, a0 = sc.u[cidx], sc.v[cidx], sc.a[cidx]
            u1, v1, a1 = s_c.u[cidx], s_c.v[cidx], s_c.a[cidx]
            hist.u[rows, ccols] = (h[0][:, None] * u0 + h[1][:, None] * DT * v0
                                   + h[2][:, None] * u1 + h[3][:, None] * DT * v1)
            hist.v[rows, ccols] = (dh[0][:, None] * u0 / DT + dh[1][:, None] * v0
                                   + dh[2][:, None] * u1 / DT + dh[3][:, None] * v1)
            hist.a[rows, ccols] = (1 - tau)[:, None] * a0 + tau[:, None] * a1
        self.sf, self.sc = s_f, s_c
        self.q_start, self.load_star = q_end, load_c

    def snapshot(self) -> dict[str, object]:
        return {"sf": self.sf, "sc": self.sc, "q_start": self.q_start,
                "load_star": self.load_star, "iters": self.iters.copy(),
                "unconverged": self.unconverged, "fine": self.fine.snapshot(),
                "coarse": self.coarse.snapshot()}

    def restore(self, data: dict[str, object], next_unit: int) -> None:
        for k in ("sf", "sc", "q_start", "load_star", "iters", "unconverged"):
            setattr(self, k, data[k])
        self.fine.restore(data["fine"])  # type: ignore[arg-type]
        self.coarse.restore(data["coarse"])  # type: ignore[arg-type]
        self.seek(next_unit)

    def seek(self, next_unit: int) -> None:
        """Get ready to run from unit ``next_unit`` on (the fine steps' geometry of its
        block of windows)."""
        w = next_unit * self.group
        wb = w % self.per_block
        if wb:
            first = (w - wb) * self.m + 1
            self.fine.prepare(self.dt * np.arange(first, first + self.per_block * self.m))

    def full_state(self) -> State:
        p, n = self.part, self.sys.n
        full = [np.empty(n) for _ in range(3)]
        for arr, a_f, a_c in zip(full, (self.sf.u, self.sf.v, self.sf.a),
                                 (self.sc.u, self.sc.v, self.sc.a), strict=True):
            arr[p.F], arr[p.C] = a_f, a_c
        return State(*full)

    def check(self, t: float) -> None:
        check_finite(self.sf.u, self.bufP, t, self.dt, "solver.ratio or solver.dt")
        check_finite(self.sc.u, np.zeros(0), t, self.DT, "solver.ratio or solver.dt")

    def finish(self, hist: History) -> None:
        hist.iterations = self.iters
        if self.unconverged:
            warn_user(
                f"{self.unconverged} of {self.n_windows} windows did not converge to solver.tol "
                f"= {self.s.tol:g} in solver.max_iter = {self.s.max_iter} passes: raise "
                "max_iter, or lower solver.ratio")
        hist.cut(self.n_out + 1)

    def factor_info(self) -> dict[str, dict[str, object]]:
        return {"_fine": self.fine.factor_info(), "_coarse": self.coarse.factor_info()}

    def counters(self) -> dict[str, int]:
        f, c = self.fine.counters(), self.coarse.counters()
        out = {k: f[k] + c[k] for k in f}
        out.update({"n_steps": self.n_out, "n_dof_fine": len(self.part.F),
                    "n_dof_coarse": len(self.part.C), "solves_fine": f["solves"],
                    "solves_coarse": c["solves"]})
        return out
