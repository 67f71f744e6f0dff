"""Dual (Lagrange multiplier) multi-time-step couplings: ``solver.coupling = "gc"``, ``"ph"``
and ``"conserving"``.

The cut of :mod:`ttbs.integrate.mts` (``partition = "bridge"``: the springs that end on the
deck; ``"rail"``: the rail pads) is made *through* the interface: the C-side DOFs that the cut
springs reach (the deck points under the track, or the sleepers' pad seats) are duplicated.
Subsystem A (fine step ``dt``) is F with the cut springs and a massless copy ``z`` of those DOFs;
subsystem B (coarse step ``DT = m dt``) is C without the cut springs. The copies are tied to B
by Lagrange multipliers ``lam`` on the interface velocity (``docs/mts.md`` has the derivation)::

    A:  M_A a_A + C_A v_A + K_A u_A = f_A + P^T lam         (every fine step t_j)
    B:  M_B a_B + C_B v_B + K_B u_B = f_B - Q^T lam_m       (the window end T_m only)
    g_j = P v_A(t_j) - Q vhat_B(t_j) = 0,   vhat_B(t_j) = (1 - j/m) v_B(T_0) + (j/m) v_B(T_m)

``P`` selects the copies in A, ``Q`` the duplicated DOFs in B; both subsystems advance by
Newmark's rule (average acceleration by default). Each side's response to ``lam`` enters
through its condensed interface operator (velocity per unit force of one step)::

    W_A = gamma / (beta dt) P S_A^-1 P^T,   W_B = gamma / (beta DT) Q S_B^-1 Q^T

(``S = K + M / (beta h^2) + gamma C / (beta h)``, the effective matrices, factorized once; the
operators are ``n_i x n_i``, ``n_i`` the duplicated DOFs: 96 on the default case, 245 on the
cable-stayed bridge). A window: B's free step (``lam`` held at its last value ``lam_0``), then

- ``"gc"`` [1]_: fine step by fine step, A's free step (``lam_{j-1}`` held), the interface
  problem ``(W_A + (j/m) W_B) dlam_j = r_j`` (B's link response interpolated to ``t_j`` with
  the current multiplier, B's own link solved once at ``T_m`` with ``lam_m``), A's step again
  with ``lam_j``. Continuity holds at ``t_m`` with B's final motion, at ``t_j < t_m`` with B's
  provisional one: the interface dissipates (``docs/mts.md``).
- ``"ph"`` [2]_: A's free pass over the window (``lam_0`` held), then the window's interface
  system for ``lam_1..lam_m`` with continuity against B's *final* interpolated velocity at
  every fine step: ``g_free_j + sum_{k<=j} R_{j-k} dlam_k + (j/m) W_B dlam_m = r_j``, ``R_d``
  A's interface velocity ``d`` steps after a unit impulse (``R_0 = W_A``), solved by
  eliminating ``dlam_m`` (the ``n_i x n_i`` recursion matrices are computed once), then A's
  pass again with ``lam_j`` and B's step with ``lam_m``. Every fine step's copy velocity
  increment is then ``dv_B / m``, and the interface terms of the rate energy cancel: PH
  conserves ``Et`` at any ratio (not the energy ``E``, whose interface work (5) remains).

- ``"conserving"``: as PH, the window at once, with continuity of the interface displacement
  increments, ``v_z,j-1 + v_z,j = Q (v_B(T_0) + v_B(T_m))`` at every fine step (average
  acceleration: the copies follow B's interface displacement interpolated linearly), and B
  loaded at ``T_m`` by ``lamB_m = 2 lam_mean - lamB_0`` (the mean of its end loads is the
  trapezoidal mean of the window's multipliers): every term of the interface work cancels,
  so an undamped structure keeps its energy to round-off at any ratio (``docs/mts.md``,
  equations (6)-(7)).

The operators are those of the factorized matrices, without the wheels: the wheel-rail
contact changes A's response slightly (on the pad cut it sits on the interface), so after the
loaded pass the constraint residual is checked against ``solver.tol`` (relative to the largest
interface velocity, floor ``1e-9 m / DT``) and corrected by the same operators (a Newton step
with their Jacobian, one more A solve each) at most ``solver.max_iter`` times. With ``ratio =
1`` both schemes are the monolithic Newmark step: they equal UTS to the tolerance.

References
----------
.. [1] Gravouil, A., Combescure, A., "Multi-time-step explicit-implicit method for non-linear
   structural dynamics", Int. J. Numer. Meth. Eng. 50, 199-225, 2001; Combescure, A.,
   Gravouil, A., "A numerical scheme to couple subdomains with different time-steps for
   predominantly linear transient analysis", Comput. Methods Appl. Mech. Eng. 191, 2002.
.. [2] Prakash, A., Hjelmstad, K. D., "A FETI-based multi-time-step coupling method for
   Newmark schemes in structural dynamics", Int. J. Numer. Meth. Eng. 61, 2183-2204, 2004.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from numpy.typing import NDArray

from ttbs.errors import CaseError
from ttbs.integrate.accel import InterfaceAccelerator
from ttbs.integrate.base import BLOCK, History, check_finite, warn_user
from ttbs.integrate.mts import MTSIntegrator, _hermite, make_partition
from ttbs.integrate.newmark import Newmark
from ttbs.integrate.stepper import State, Stepper
from ttbs.model.system import Subsystem, System

LAGRANGE = ("gc", "ph", "conserving")
"""The dual couplings (:class:`LagrangeMTS`)."""


MAX_OPERATOR = 4e7
"""Largest ``m n_i^2`` (entries of PH's interface matrices, 320 MB) accepted."""

MAX_SETUP = 2e11
"""Largest ``m^2 n_i^3 / 2`` (operations of PH's recursion matrices, minutes) accepted."""

_CHUNK = 32  # right-hand sides solved at once when the operators are built

"""The directory of the ttbs package (with its separator): frames of files in it are ttbs's."""


def cut_springs(system: System, kind: str, C: NDArray[np.int64]) -> tuple[sp.csr_matrix, ...]:
    """The cut springs' stiffness and damping on C's DOFs (C-local, ``n_C x n_C``).

    ``bridge``: C's blocks less the bridge's own matrices (what remains are the deck springs).
    ``rail``: the difference made by doubling the pads (every matrix is linear in them).
    """
    st = system.structure
    K_CC = sp.csr_matrix(system.K[C][:, C])
    C_CC = sp.csr_matrix(system.C[C][:, C])
    if kind == "bridge":
        b = st.bridge
        assert b is not None and b.C is not None
        if not np.array_equal(C, np.arange(b.n)):
            raise AssertionError("the bridge's DOFs are not the first of the structure")
        return sp.csr_matrix(K_CC - b.K), sp.csr_matrix(C_CC - b.C)
    from ttbs.case import LayeredTrack
    from ttbs.model.structure import build_structure

    case = system.case
    track = case.track
    if isinstance(track, LayeredTrack):
        def doubled(stack):  # the first layer of a stack: the pad
            out = [lay.model_dump(exclude_none=True) for lay in stack]
            out[0] = dict(out[0], k=2 * out[0]["k"], c=2 * out[0].get("c", 0.0))
            return out

        upd = {"track.layers": doubled(track.layers),
               "track.bridge_layers": doubled(track.bridge_layers)}
    else:
        pad = track.pad  # type: ignore[union-attr]
        upd = {"track.pad.k": 2 * pad.k, "track.pad.c": 2 * pad.c,
               "track.pad.k_lateral": 2 * pad.k_lateral, "track.pad.c_lateral": 2 * pad.c_lateral}
    st2 = build_structure(case.with_updates(upd))
    return (sp.csr_matrix(st2.K[C][:, C] - K_CC), sp.csr_matrix(st2.C[C][:, C] - C_CC))


def dual_subsystems(system: System, kind: str):
    """A (F with the cut springs and massless copies of the interface DOFs) and B (C without
    the cut springs); returns ``(part, A, B, zpos, iface)``: the partition, the subsystems,
    the copies' positions in A and the duplicated DOFs' C-local indices."""
    part, _, _ = make_partition(system, kind)
    Cg = part.C
    iface = part.iface_C
    Kc, Cc = cut_springs(system, kind, Cg)
    whole = system.whole()
    dofs_a = np.sort(np.concatenate([part.F, Cg[iface]]))
    A = whole.restrict(dofs_a, keep_contacts=True)
    pos = np.full(system.n, -1, dtype=np.int64)
    pos[dofs_a] = np.arange(len(dofs_a))
    zpos = pos[Cg[iface]]
    na = len(dofs_a)
    E = sp.csr_matrix((np.ones(len(zpos)), (zpos, np.arange(len(zpos)))), shape=(na, len(zpos)))

    def on_z(X: sp.spmatrix) -> sp.csr_matrix:
        return sp.csr_matrix(E @ sp.csr_matrix(X) @ E.T)

    M_CC = system.M[Cg][:, Cg]
    K_CC = system.K[Cg][:, Cg]
    C_CC = system.C[Cg][:, Cg]
    ii = np.ix_(iface, iface)
    # the copies keep the cut springs' terms only: no deck mass, stiffness, damping or weight
    K_A = A.K - on_z(K_CC[ii] - Kc[ii])
    C_A = A.C - on_z(C_CC[ii] - Cc[ii])
    M_A = A.M - on_z(M_CC[ii])
    F_A = A.F.copy()
    F_A[zpos] = 0.0
    A = replace(A, K=sp.csr_matrix(K_A), C=sp.csr_matrix(C_A), M=sp.csr_matrix(M_A), F=F_A)
    A.K.eliminate_zeros()
    A.M.eliminate_zeros()
    # B loses the cut springs' terms on the duplicated DOFs only: a pad on a fixed rail node
    # (the rail's ends) is a spring to the ground, C's own
    nc = len(Cg)
    Ec = sp.csr_matrix((np.ones(len(iface)), (iface, np.arange(len(iface)))),
                       shape=(nc, len(iface)))
    B = whole.restrict(Cg, keep_contacts=False)
    B = replace(B, K=sp.csr_matrix(B.K - Ec @ Kc[ii] @ Ec.T),
                C=sp.csr_matrix(B.C - Ec @ Cc[ii] @ Ec.T))
    # the split must add up to the monolithic matrices (what ratio 1 relies on)
    for XA, XB, X in ((A.K, B.K, system.K), (A.C, B.C, system.C), (A.M, B.M, system.M)):
        D = _embed(XA, dofs_a, system.n) + _embed(XB, Cg, system.n) - X
        scale = abs(X).max() if X.nnz else 0.0
        if D.nnz and abs(D).max() > 1e-12 * scale:
            raise AssertionError("the dual split does not add up to the system's matrices")
    return part, A, B, zpos, iface


def _embed(X: sp.spmatrix, rows: NDArray[np.int64], n: int) -> sp.csr_matrix:
    X = sp.coo_matrix(X)
    return sp.csr_matrix((X.data, (rows[X.row], rows[X.col])), shape=(n, n))


def interface_velocity_responses(stepper: Stepper, sub: Subsystem, rows: NDArray[np.int64],
                                 steps: int) -> NDArray[np.float64]:
    """``R[d]`` (``steps, n_i, n_i``): the velocity at ``rows`` ``d`` steps after a unit force
    on each of ``rows`` during one step, from rest, by the stepper's Newmark rule without the
    contacts (its factorization). ``R[0] = gamma / (beta h) S^-1[rows, rows]``."""
    sch = stepper.scheme
    n, ni = sub.n, len(rows)
    M, C = sp.csr_matrix(sub.M), sp.csr_matrix(sub.C)  # S u_1 = f - M ap - C vp
    R = np.zeros((steps, ni, ni))
    for c0 in range(0, ni, _CHUNK):
        cols = np.arange(c0, min(ni, c0 + _CHUNK))
        f = np.zeros((n, len(cols)))
        f[rows[cols], np.arange(len(cols))] = 1.0
        u = stepper.factor.solve(f)
        v, a = sch.a1 * u, sch.a0 * u
        R[0][:, cols] = v[rows]
        for d in range(1, steps):
            vp, ap = sch.predictors(u, v, a)
            u = stepper.factor.solve(-(M @ ap) - (C @ vp))
            v, a = sch.a1 * u + vp, sch.a0 * u + ap
            R[d][:, cols] = v[rows]
    return R


class LagrangeMTS(MTSIntegrator):
    """MTS with the GC, PH or conserving coupling (module docstring); a unit is one coarse
    window."""

    qn_corrections = True
    """The conserving coupling's corrections for the wheels by IQN-ILS on top of ``G``, taken
    when a correction reduced the residual by less than a factor 10 (the pad cut, where the
    wheels sit on the interface); the plain Newton step with ``G`` otherwise."""

    def __init__(self, system: System, rec_dofs: NDArray[np.int64]) -> None:
        # not MTSIntegrator.__init__: the subsystems differ (A has the interface's copies)
        self.sys, self.rec = system, rec_dofs
        s = system.case.solver
        self.s = s
        self.scheme = s.coupling
        self.m = m = int(s.ratio)
        self.dt, self.DT = s.dt, m * s.dt
        self.part, self.asys, self.csys, self.zpos, self.iface = dual_subsystems(
            system, s.partition)
        ni = len(self.iface)
        if self.scheme in ("ph", "conserving") and (m * ni * ni > MAX_OPERATOR
                                    or 0.5 * m * m * ni**3 > MAX_SETUP):
            raise CaseError("solver.coupling", f"{self.scheme!r} needs {m} interface matrices of "
                            f"{ni} x {ni} "
                            f"here ({m * ni * ni * 8 / 1e6:.0f} MB, {0.5 * m * m * ni**3:.1e} "
                            "operations to set up): use 'gc', a smaller solver.ratio, or "
                            "partition 'bridge'")
        self.fine = Stepper(self.asys, Newmark(s.dt, s.beta, s.gamma))
        self.coarse = Stepper(self.csys, Newmark(self.DT, s.beta, s.gamma))
        n_steps = max(1, int(np.ceil(system.t_end / s.dt - 1e-9)))
        self.n_windows = self.n_units = int(np.ceil(n_steps / m))
        self.n_steps = self.n_rows = self.n_windows * m
        self.n_out = n_steps
        self.rows_per_unit = m  # a window writes m history rows (the streamed history's blocks)
        # where each global DOF lives: A-local (the copies excluded) or C-local
        n = system.n
        amap = np.full(n + 1, -1, dtype=np.int64)
        cmap = np.full(n + 1, -1, dtype=np.int64)
        amap[self.part.F] = self._a_of(self.part.F)
        cmap[self.part.C] = np.arange(len(self.part.C))
        self.rec_in_f, self.rec_in_c = amap[rec_dofs], cmap[rec_dofs]
        self._amap, self._cmap = amap, cmap
        self.fpos = amap[self.part.F]
        # the condensed interface operators
        steps_a = 1 if self.scheme == "gc" else m
        self.R = interface_velocity_responses(self.fine, self.asys, self.zpos, steps_a)
        self.W_A = self.R[0]
        self.W_B = interface_velocity_responses(self.coarse, self.csys, self.iface, 1)[0]
        self.frac = np.arange(1, m + 1) / m
        self._cj = self.frac  # GC: B's link response interpolated to t_j with lam_j
        if self.scheme == "gc":
            # (W_A + c W_B)^-1 = T diag(1 / (1 + c Lambda)) T^T with T^T W_A T = I, T^T W_B T
            # = Lambda (the generalized eigenproblem, solved once)
            lam, T = sla.eigh(_sym(self.W_B), _sym(self.W_A))
            self._T, self._lam = T, lam
        elif self.scheme == "ph":
            self._ph_setup()
        else:
            self._cons_setup()
            self._qn = InterfaceAccelerator("iqn-ils", 1.0)

    def _a_of(self, dofs: NDArray[np.int64]) -> NDArray[np.int64]:
        allg = np.sort(np.concatenate([self.part.F, self.part.C[self.iface]]))
        return np.searchsorted(allg, dofs).astype(np.int64)

    # ----------------------------------------------------------------- interface solves
    def _gc_solve(self, j: int, r: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(W_A + (j/m) W_B)^-1 r`` (``j`` from 1)."""
        T = self._T
        return T @ ((T.T @ r) / (1.0 + self._cj[j - 1] * self._lam))

    def _ph_setup(self) -> None:
        m, R, W_B = self.m, self.R, self.W_B
        ni = len(self.iface)
        self._R0 = sla.cho_factor(_sym(R[0]))
        beta = np.zeros((m, ni, ni))
        for j in range(1, m):  # dlam_j = alpha_j + beta_j dlam_m, j < m
            acc = self.frac[j - 1] * W_B
            for k in range(1, j):
                acc = acc + R[j - k] @ beta[k - 1]
            beta[j - 1] = -sla.cho_solve(self._R0, acc)
        final = R[0] + W_B
        for k in range(1, m):
            final = final + R[m - k] @ beta[k - 1]
        self._beta = beta
        self._final = sla.lu_factor(final)

    def _ph_solve(self, r: NDArray[np.float64]) -> NDArray[np.float64]:
        """The window's multiplier increments (rows ``j = 1..m``) for the residuals ``r``."""
        m, R = self.m, self.R
        alpha = np.zeros_like(r)
        for j in range(1, m):
            acc = r[j - 1].copy()
            for k in range(1, j):
                acc -= R[j - k] @ alpha[k - 1]
            alpha[j - 1] = sla.cho_solve(self._R0, acc)
        acc = r[m - 1].copy()
        for k in range(1, m):
            acc -= R[m - k] @ alpha[k - 1]
        d_m = sla.lu_solve(self._final, acc)
        out = alpha
        for j in range(1, m):
            out[j - 1] = alpha[j - 1] + self._beta[j - 1] @ d_m
        out[m - 1] = d_m
        return out

    def _cons_setup(self) -> None:
        """The conserving coupling's window system ``G x = r`` (``docs/mts.md``, (6)-(7)):
        ``G = L + (1 (x) (2/m) W_B) omega^T``, ``L`` block lower-triangular with the blocks
        ``D_{j-k}`` (``D_0 = R_0``, ``D_d = R_d + R_{d-1}``: row ``j`` is ``v_z,j-1 + v_z,j``),
        ``omega_k = 1`` (``k < m``), ``1/2`` (``k = m``): B's mean load. Eliminated once by
        ``Y = L^-1 (1 (x) I)`` and the ``n_i x n_i`` matrix ``H = I + (2/m) (sum_k omega_k Y_k)
        W_B`` (``m^2 n_i^3 / 2`` operations, as PH's recursion)."""
        m, R, W_B = self.m, self.R, self.W_B
        ni = len(self.iface)
        D = np.empty_like(R)
        D[0] = R[0]
        D[1:] = R[1:] + R[:-1]
        self._D = D
        self._R0 = sla.cho_factor(_sym(R[0]))
        self._omega = np.ones(m)
        self._omega[-1] = 0.5
        Y = self._lower_solve(np.broadcast_to(np.eye(ni), (m, ni, ni)))
        self._Y = Y
        self._Hc = (2.0 / m) * W_B
        Ysum = np.tensordot(self._omega, Y, axes=1)
        self._H = sla.lu_factor(np.eye(ni) + Ysum @ self._Hc)

    def _lower_solve(self, r: NDArray[np.float64]) -> NDArray[np.float64]:
        """``L^-1 r`` by block forward substitution (``r``: ``(m, n_i)`` or ``(m, n_i, c)``)."""
        m, D = self.m, self._D
        x = np.zeros(r.shape)
        for j in range(m):
            acc = np.array(r[j], dtype=float)
            if j:  # sum_{k<j} D_{j-k} x_k
                acc -= np.tensordot(D[j:0:-1], x[:j], axes=([0, 2], [0, 1]))
            x[j] = sla.cho_solve(self._R0, acc)
        return x

    def _cons_solve(self, r: NDArray[np.float64]) -> NDArray[np.float64]:
        """The window's multiplier increments (rows ``j = 1..m``) for the residuals ``r``."""
        z = self._lower_solve(r)
        s = sla.lu_solve(self._H, self._omega @ z)
        return z - self._Y @ (self._Hc @ s)

    def _cons_load(self, dlam: NDArray[np.float64]) -> NDArray[np.float64]:
        """B's load at the window end, ``lamB_m = 2 lam_mean - lamB_0``, ``lam_mean`` the
        trapezoidal mean of A's multipliers over the window."""
        m = self.m
        mean = self.lam0 + (dlam[:-1].sum(axis=0) + 0.5 * dlam[-1]) / m
        return 2.0 * mean - self.lamB0

    # ----------------------------------------------------------------- the protocol
    def begin(self, state: State, hist: History) -> None:
        p, m = self.part, self.m
        dofs_a = np.sort(np.concatenate([p.F, p.C[self.iface]]))
        self.sa = State(state.u[dofs_a], state.v[dofs_a], state.a[dofs_a])
        self.sc = State(state.u[p.C], state.v[p.C], state.a[p.C])
        # the multiplier of the initial state: the cut springs' force on the copies
        A = self.asys
        resid = A.F - A.K @ self.sa.u - A.C @ self.sa.v - A.M @ self.sa.a
        self.lam0 = -resid[self.zpos]
        self.lamB0 = self.lam0.copy()  # B's load at the window start (conserving: its own)
        self.iters = np.zeros(self.n_windows, dtype=np.int64)
        self.unconverged = 0
        self.fcols = np.flatnonzero(self.rec_in_f >= 0)
        self.ccols = np.flatnonzero(self.rec_in_c >= 0)
        self.fidx, self.cidx = self.rec_in_f[self.fcols], self.rec_in_c[self.ccols]
        self.tau = np.arange(1, m + 1) / m
        self.h, self.dh = _hermite(self.tau)
        self.per_block = max(1, BLOCK // m)
        nf = len(self.fcols)
        self.bufF, self.bufV, self.bufA = (np.zeros((m, nf)) for _ in range(3))
        self.bufP = np.zeros((m, self.fine.contact.nc))
        # the DOFs recorded in displacement only (History.w), as MTSIntegrator records them
        w_in_f, w_in_c = self._amap[self.rec_w], self._cmap[self.rec_w]
        self.wfcols, self.wccols = np.flatnonzero(w_in_f >= 0), np.flatnonzero(w_in_c >= 0)
        self.wfidx, self.wcidx = w_in_f[self.wfcols], w_in_c[self.wccols]
        self.bufW = np.zeros((m, len(self.wfcols)))
        self.n_a = self.asys.n
        self.n_c = self.csys.n
        self.work = 0.0
        self.rate_work = 0.0

    def _on_a(self, lam: NDArray[np.float64]) -> NDArray[np.float64]:
        out = np.zeros(self.n_a)
        out[self.zpos] = lam
        return out

    def _on_c(self, lam: NDArray[np.float64]) -> NDArray[np.float64]:
        out = np.zeros(self.n_c)
        out[self.iface] = -lam
        return out

    def _a_pass(self, sa: State, wb: int, lam0: NDArray[np.float64],
                dlam: NDArray[np.float64] | None = None
                ) -> tuple[State, NDArray[np.float64]]:
        """A's ``m`` fine steps of a window from ``sa`` with the multipliers ``lam0`` (plus
        ``dlam[k]`` at step ``k``): the last state and the copies' velocities ``(m, n_i)``."""
        m, zpos = self.m, self.zpos
        s_a = sa
        g = np.zeros((m, len(zpos)))
        for k in range(m):
            s_a = self._fine_step(s_a, wb * m + k, lam0 if dlam is None else lam0 + dlam[k], k)
            g[k] = s_a.v[zpos]
        return s_a, g

    def _fine_step(self, s_a: State, idx: int, lam: NDArray[np.float64], k: int) -> State:
        out, Pk = self.fine.step(s_a, idx, self._on_a(lam))
        self.bufF[k], self.bufV[k], self.bufA[k] = (out.u[self.fidx], out.v[self.fidx],
                                                     out.a[self.fidx])
        self.bufP[k] = Pk
        self.bufW[k] = out.u[self.wfidx]
        return out

    def advance(self, w: int, hist: History) -> tuple[float, None]:
        m, s = self.m, self.s
        sa, sc, lam0, zpos, iface = self.sa, self.sc, self.lam0, self.zpos, self.iface
        T0 = w * self.DT
        wb = w % self.per_block
        if wb == 0:
            first = w * m + 1
            self.fine.prepare(self.dt * np.arange(first, first + self.per_block * m))
        self.coarse.prepare(np.array([T0 + self.DT]))
        lamB0 = self.lamB0
        c_free, _ = self.coarse.step(sc, 0, self._on_c(lamB0))
        vB0, vBf = sc.v[iface], c_free.v[iface]
        frac = self.frac
        vhat_free = (1 - frac)[:, None] * vB0 + frac[:, None] * vBf  # (m, n_i)
        scale = max(np.abs(vhat_free).max(initial=0.0), np.abs(sa.v[zpos]).max(initial=0.0),
                    1e-9 / self.DT)
        tol = s.tol * scale
        solves = 0
        ok = True
        self._vz = np.zeros((m, len(zpos)))
        self._lams = np.zeros((m, len(zpos)))
        if self.scheme == "gc":
            s_a, lam = sa, lam0
            for k in range(m):
                j = k + 1
                idx = wb * m + k
                cj = self._cj[k]
                prov = -cj * (self.W_B @ (lam - lam0))  # B's provisional link, lam_{j-1}
                trial = self._fine_step(s_a, idx, lam, k)
                solves += 1
                r = vhat_free[k] + prov - trial.v[zpos]
                for it in range(s.max_iter):
                    d = self._gc_solve(j, r)
                    lam = lam + d
                    trial = self._fine_step(s_a, idx, lam, k)
                    solves += 1
                    r = (vhat_free[k] - cj * (self.W_B @ (lam - lam0))) - trial.v[zpos]
                    if np.abs(r).max(initial=0.0) <= tol:
                        break
                    if it == s.max_iter - 1:
                        ok = False
                s_a = trial
                self._vz[k], self._lams[k] = trial.v[zpos], lam
            lam_m = lam
            lamB_m = lam_m
            passes = solves / m
        elif self.scheme == "conserving":
            # (6)-(7): w_{j-1} + w_j = Q v_B0 + Q v_Bm, B loaded by the mean multiplier
            s_a, g = self._a_pass(sa, wb, lam0)
            passes = 1
            self._qn.reset()
            r_prev = np.inf
            w0 = sa.v[zpos]
            target_free = vB0 + vBf - 2.0 * (self.W_B @ (lam0 - lamB0))
            prev = np.vstack([w0, g[:-1]])
            dlam = self._cons_solve(target_free[None, :] - prev - g)
            for it in range(s.max_iter):
                s_a, g = self._a_pass(sa, wb, lam0, dlam)
                passes += 1
                lamB_m = self._cons_load(dlam)
                vBm = vBf - self.W_B @ (lamB_m - lamB0)
                prev = np.vstack([w0, g[:-1]])
                r = (vB0 + vBm)[None, :] - prev - g
                if np.abs(r).max(initial=0.0) <= 2.0 * tol:
                    break
                if it == s.max_iter - 1:
                    ok = False
                    break
                step = dlam + self._cons_solve(r)
                rn = np.abs(r).max(initial=0.0)
                if self.qn_corrections:  # the wheels' effect on G is of low rank
                    qn = self._qn.update(dlam.ravel(), step.ravel()).reshape(dlam.shape)
                    if rn > 0.1 * r_prev:  # only where G alone contracts slowly (the pads)
                        step = qn
                r_prev = rn
                dlam = step
            lam_m = lam0 + dlam[m - 1]
            lamB_m = self._cons_load(dlam)
            self._vz[:], self._lams[:] = g, lam0 + dlam
        else:
            s_a, g = self._a_pass(sa, wb, lam0)
            passes = 1
            dlam = self._ph_solve(vhat_free - g)
            for it in range(s.max_iter):
                s_a, g = self._a_pass(sa, wb, lam0, dlam)
                passes += 1
                vhat = vhat_free - frac[:, None] * (self.W_B @ dlam[m - 1])[None, :]
                r = vhat - g
                if np.abs(r).max(initial=0.0) <= tol:
                    break
                if it == s.max_iter - 1:
                    ok = False
                    break
                dlam = dlam + self._ph_solve(r)
            lam_m = lam0 + dlam[m - 1]
            lamB_m = lam_m
            self._vz[:], self._lams[:] = g, lam0 + dlam
        if not ok:
            self.unconverged += 1
        s_c, _ = self.coarse.step(sc, 0, self._on_c(lamB_m))
        # the work of the multipliers on both sides over the window (trapezoidal, the
        # energy identity of average-acceleration Newmark): zero would conserve energy
        vz = np.vstack([sa.v[zpos], self._vz])
        lams = np.vstack([lam0, self._lams])
        w_a = 0.25 * self.dt * float(np.sum((vz[:-1] + vz[1:]) * (lams[:-1] + lams[1:])))
        w_b = -0.25 * self.DT * float((sc.v[iface] + s_c.v[iface]) @ (lamB0 + lamB_m))
        self.work += w_a + w_b
        # the same for the rate energy (1/2 a^T M a + 1/2 v^T K v, the energy of the
        # differentiated equations, which velocity continuity conserves): the multipliers'
        # increments on the interface velocity increments (docs/mts.md, equation (8))
        p_a = float(np.sum(np.diff(vz, axis=0) * np.diff(lams, axis=0))) / self.dt
        p_b = -float((s_c.v[iface] - sc.v[iface]) @ (lamB_m - lamB0)) / self.DT
        self.rate_work += p_a + p_b
        self.iters[w] = int(round(passes))
        self._commit(w, hist, sc, s_c)
        self.sa, self.sc, self.lam0, self.lamB0 = s_a, s_c, lam_m, lamB_m
        return T0 + self.DT, None

    def _commit(self, w: int, hist: History, sc: State, s_c: State) -> None:
        m = self.m
        i0 = w * m + 1
        rows = slice(i0, i0 + m)
        fcols, ccols = self.fcols, self.ccols
        hist.u[rows, fcols], hist.v[rows, fcols], hist.a[rows, fcols] = (
            self.bufF, self.bufV, self.bufA)
        hist.P[rows] = self.bufP
        hist.w[rows, self.wfcols] = self.bufW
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

    def snapshot(self) -> dict[str, object]:
        return {"sa": self.sa, "sc": self.sc, "lam0": self.lam0, "lamB0": self.lamB0,
                "iters": self.iters.copy(),
                "work": self.work, "rate_work": self.rate_work,
                "unconverged": self.unconverged, "fine": self.fine.snapshot(),
                "coarse": self.coarse.snapshot()}

    def restore(self, data: dict[str, object], next_unit: int) -> None:
        for k in ("sa", "sc", "lam0", "iters", "unconverged", "work"):
            setattr(self, k, data[k])
        self.lamB0 = data.get("lamB0", self.lam0)  # GC, PH: B's load is A's last multiplier
        self.rate_work = data.get("rate_work", 0.0)  # checkpoints written before it was kept
        self.fine.restore(data["fine"])  # type: ignore[arg-type]
        self.coarse.restore(data["coarse"])  # type: ignore[arg-type]
        wb = next_unit % self.per_block
        if wb:
            first = (next_unit - wb) * self.m + 1
            self.fine.prepare(self.dt * np.arange(first, first + self.per_block * self.m))

    def full_state(self) -> State:
        p, n = self.part, self.sys.n
        full = [np.empty(n) for _ in range(3)]
        for arr, a_a, a_c in zip(full, (self.sa.u, self.sa.v, self.sa.a),
                                 (self.sc.u, self.sc.v, self.sc.a), strict=True):
            arr[p.F], arr[p.C] = a_a[self.fpos], a_c
        return State(*full)

    def check(self, t: float) -> None:
        check_finite(self.sa.u, self.bufP, t, self.dt, "solver.ratio or solver.dt")
        check_finite(self.sc.u, np.zeros(0), t, self.DT, "solver.ratio or solver.dt")

    def finish(self, hist: History) -> None:
        hist.iterations = self.iters
        if self.unconverged:
            warn_user(
                f"{self.unconverged} of {self.n_windows} windows: the interface velocity of "
                f"the '{self.scheme}' coupling did not reach solver.tol = {self.s.tol:g} in "
                f"solver.max_iter = {self.s.max_iter} corrections (the wheels on the "
                "interface): raise max_iter" + (", or lower solver.ratio" if self.m > 1 else
                                                 ", or a larger solver.tol (at ratio 1 what "
                                                 "is left is round-off)"))
        hist.cut(self.n_out + 1)

    def counters(self) -> dict[str, int]:
        out = super().counters()
        out["n_dof_fine"] = len(self.part.F)
        out["n_interface"] = len(self.iface)
        return out


def _sym(A: NDArray[np.float64]) -> NDArray[np.float64]:
    return 0.5 * (A + A.T)
