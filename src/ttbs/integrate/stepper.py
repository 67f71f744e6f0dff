"""One Newmark step of a (sub)system with its moving contacts, around one factorization.

The stepper is the shared engine of UTS (the whole system) and MTS (the train-track subsystem
F with the fine step, the bridge subsystem C with the coarse one). It sees only a
:class:`~ttbs.model.system.Subsystem` (local DOFs, its own lines and contacts). It follows the
*predict -> solve -> commit* protocol: :meth:`Stepper.step` returns a new :class:`State` and
never changes the one it was given, so a caller reverts by keeping the old state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from ttbs.errors import SolverError
from ttbs.fem.factor import SPDFactor
from ttbs.integrate import kernels
from ttbs.integrate.contact import MovingContact
from ttbs.integrate.newmark import Newmark
from ttbs.model.system import Subsystem


@dataclass(frozen=True)
class State:
    """Displacement, velocity, acceleration (SI) of a (sub)system at one instant."""

    u: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]


def moving_force_load(sub: Subsystem, t: float) -> NDArray[np.float64]:
    """Load vector (N) of the moving forces at time ``t``: ``-P N^T`` where on the structure
    (forces run on the first contact line)."""
    n = sub.n
    if not sub.lines or len(sub.force_offset) == 0:
        return np.zeros(n)
    x = sub.head - sub.force_offset + sub.speed * t
    out = np.zeros(n + 1)
    for i, cl in enumerate(sub.lines):
        sel = np.flatnonzero(sub.force_line == i) if len(sub.lines) > 1 else slice(None)
        dofs, N, _ = cl.line.shape_at(x[sel])
        dofs = np.where(dofs < 0, n, dofs)
        out += np.bincount(dofs.ravel(), weights=(N * -sub.force_load[sel, None]).ravel(),
                           minlength=n + 1)
        if len(sub.lines) == 1:
            break
    return out[:n]


def moving_force_stencils(
    sub: Subsystem, times: NDArray[np.float64]
) -> list[tuple[NDArray[np.int64], NDArray[np.float64]]]:
    """The loads of :func:`moving_force_load` at every one of ``times``, as stencils computed
    in one vectorized call a contact line: for each line with forces, DOFs (the ground: ``n``)
    and weights (N), both ``(len(times), k)``. The load at ``times[i]`` is the sum over the
    lines of ``np.bincount(dofs[i], weights[i], minlength=n + 1)[:n]``, the same sums in the
    same order as :func:`moving_force_load`."""
    n = sub.n
    nt = len(times)
    x = sub.head - sub.force_offset[None, :] + sub.speed * np.asarray(times)[:, None]
    out = []
    for i, cl in enumerate(sub.lines):
        sel = np.flatnonzero(sub.force_line == i) if len(sub.lines) > 1 else slice(None)
        xs = x[:, sel]
        if xs.shape[1] > 0:
            dofs, N, _ = cl.line.shape_at(xs.ravel())
            w = N * -np.broadcast_to(sub.force_load[sel], xs.shape).reshape(-1, 1)
            out.append((np.where(dofs < 0, n, dofs).reshape(nt, -1), w.reshape(nt, -1)))
        if len(sub.lines) == 1:
            break
    return out


_EMPTY2 = np.zeros((1, 0))
_EMPTY3 = np.zeros((1, 0, 0))
_EMPTY3I = np.zeros((1, 0, 0), dtype=np.int64)
_NO_LOADS = np.zeros((0, 0))
_NO_FORCES = (np.zeros((1, 0), dtype=np.int64), np.zeros((1, 0)))


@dataclass
class Rows:
    """Where :meth:`Stepper.run_steps` writes what it records of each new state: row
    ``row0 + k`` of ``U, V, A`` (the displacement, velocity and acceleration at the DOFs
    ``rec``; ``-1`` records zero), of ``W`` (the displacement at ``wrec``) and of ``P`` (the
    contact forces)."""

    U: NDArray[np.float64]
    V: NDArray[np.float64]
    A: NDArray[np.float64]
    W: NDArray[np.float64]
    P: NDArray[np.float64]
    row0: int
    rec: NDArray[np.int64]
    wrec: NDArray[np.int64]

    @classmethod
    def none(cls, count: int, nc: int) -> Rows:
        """Nothing recorded but the contact forces of ``count`` steps."""
        z = np.zeros((count, 0))
        e = np.zeros(0, dtype=np.int64)
        return cls(z, z, z, z, np.zeros((count, nc)), 0, e, e)

    def write(self, row: int, state: State, P: NDArray[np.float64]) -> None:
        """Row ``row`` from ``state`` and ``P`` (the Python path of the same recording)."""
        for X, x in ((self.U, state.u), (self.V, state.v), (self.A, state.a)):
            X[row] = _at(x, self.rec)
        self.W[row] = _at(state.u, self.wrec)
        self.P[row] = P


def _at(x: NDArray[np.float64], dofs: NDArray[np.int64]) -> NDArray[np.float64]:
    """``x`` at ``dofs``, zero where a DOF is -1 (the ground; ``x`` may be empty: a system
    with no degree of freedom records zeros)."""
    out = np.zeros(len(dofs))
    on = dofs >= 0
    out[on] = x[dofs[on]]
    return out


@dataclass
class Interface:
    """The load ``-(K u + C v)`` of MTS's interface springs on the other side, summed into
    ``q`` over the first ``n_acc`` steps of :meth:`Stepper.run_steps` (CSR ``K``, ``C``)."""

    K: sp.csr_matrix
    C: sp.csr_matrix
    q: NDArray[np.float64]
    n_acc: int

    @classmethod
    def none(cls) -> Interface:
        return _NO_INTERFACE


_NO_INTERFACE = Interface(sp.csr_matrix((0, 0)), sp.csr_matrix((0, 0)), np.zeros(0), 0)


class Stepper:
    """Newmark steps of a :class:`Subsystem` (its ``M, C, K, F``, contacts, moving forces)."""

    def __init__(self, sub: Subsystem, scheme: Newmark) -> None:
        self.sys = sub
        self.scheme = scheme
        self.n = sub.n
        S0 = scheme.effective(sub.M, sub.C, sub.K)
        self.factor = SPDFactor(S0, order=sub.order(), compiled=True)
        self.contact = MovingContact(sub, self.factor, scheme.a1, S0)
        self.has_forces = len(sub.force_offset) > 0 and len(sub.lines) > 0
        self._times: NDArray[np.float64] = np.zeros(0)
        b, g, dt = scheme.beta, scheme.gamma, scheme.dt
        # the coefficients of the incremental predictors (kernels.newmark_residual)
        self._c = np.array([b * dt, 0.5 / b - 1.0, g / b - 1.0, dt * (0.5 * g / b - 1.0)])
        self._K = sp.csr_matrix(sub.K)
        self._M = sp.csr_matrix(sub.M)
        self._C = sp.csr_matrix(sub.C)
        self._R = kernels.residual_operator(self._K, self._M, self._C, self._c)
        # the DOF at each position of the sparse factor's order (the compiled step's passes)
        cmp = self.factor.compiled
        self._iperm = np.zeros(0, dtype=np.int64)
        if cmp is not None and cmp[0] == 0:
            self._iperm = np.argsort(cmp[1]).astype(np.int64)
        self._F = np.asarray(sub.F, dtype=float)

    def same_matrices(self, sub: Subsystem, rtol: float = 1e-12) -> bool:
        """Whether ``sub`` has this stepper's ``M, C, K`` (the same sparsity, the values to
        ``rtol``: a uniform track after a move of its window by whole bays, whose element
        lengths differ in the last bits)."""
        if sub.n != self.n:
            return False
        for mine, A in ((self._M, sub.M), (self._C, sub.C), (self._K, sub.K)):
            B = sp.csr_matrix(A)
            if not (np.array_equal(mine.indptr, B.indptr)
                    and np.array_equal(mine.indices, B.indices)
                    and np.allclose(mine.data, B.data, rtol=rtol, atol=0.0)):
                return False
        return True

    def rebind(self, sub: Subsystem) -> None:
        """Take ``sub`` (:meth:`same_matrices`) as the subsystem stepped: its lines, contacts and
        moving forces; the factorization and the Green cache stay (their entries are of the
        same matrix)."""
        self.sys = sub
        self.contact.sys = sub
        self.contact.lines = sub.lines
        self._F = np.asarray(sub.F, dtype=float)

    def prepare(self, times: NDArray[np.float64]) -> None:
        """Compute the contact geometry for the steps ending at ``times`` (vectorized)."""
        self._times = np.asarray(times, dtype=float)
        self._fd, self._fw = _NO_FORCES
        if self.has_forces:
            self._forces = moving_force_stencils(self.sys, self._times)
            if self._forces:
                self._fd = np.ascontiguousarray(np.hstack([d for d, _ in self._forces]))
                self._fw = np.ascontiguousarray(np.hstack([w for _, w in self._forces]))
        if self.contact.nc:
            self.contact.prepare(self._times)

    def run_steps(self, state: State, j0: int, count: int,
                  loads: NDArray[np.float64] | None = None, rows: Rows | None = None,
                  iface: Interface | None = None) -> tuple[State, NDArray[np.float64]]:
        """``count`` steps from ``state``, to the prepared times ``j0 .. j0 + count - 1``:
        :meth:`step` repeated, with ``loads[k]`` the extra load of step ``k``, each new state
        recorded in ``rows`` (row ``rows.row0 + k``) and, for the first ``iface.n_acc``
        steps, the interface load ``-(K u + C v)`` added to ``iface.q``. With linear contacts
        and a compiled factor the steps run in one compiled call
        (:func:`kernels.fused_steps`), the same arithmetic as :meth:`step`'s.

        Returns the last state and its contact forces.
        """
        if not self._fusable:
            return self._python_steps(state, j0, count, loads, rows, iface)
        ct = self.contact
        rows = rows if rows is not None else Rows.none(count, ct.nc)
        if iface is None:
            iface = Interface.none()
        K, C = iface.K, iface.C
        cache = ct.cache
        u, v, a = state.u, state.v, state.a
        P = np.zeros(ct.nc)
        done = 0
        while done < count:
            ld = _NO_LOADS if loads is None else loads[done:count]
            A, B, C2 = self.kernel_parts()
            try:
                u, v, a, P, k, status, clock = kernels.fused_steps(
                    j0 + done, count - done, *A, u, v, a, self._c, ld, *B, cache.clock, *C2,
                    rows.rec, rows.U, rows.V, rows.A, rows.wrec, rows.W, rows.P,
                    rows.row0 + done, K.indptr, K.indices, K.data, C.indptr, C.indices, C.data,
                    iface.q, max(iface.n_acc - done, 0))
            except np.linalg.LinAlgError:
                raise SolverError("the contact equations are singular: check the contact "
                                  "stiffness") from None
            self.count_steps(k, clock)
            done += k
            if status:  # a stencil DOF without a Green cache slot: add it (a solve each)
                ct.select(j0 + done)
                cache.slots(ct.D[:, : ct.w].ravel())
        if count:
            self.end_geometry(j0 + count - 1)
        return State(u, v, a), P

    def kernel_parts(self) -> tuple[tuple, tuple, tuple]:
        """The arguments of :func:`kernels.fused_steps` that are the stepper's, in three
        groups around the state and the loads: ``(F, Rp, Ri, X3, sym, iperm)``, then from the moving
        forces' stencils to the Green cache's stamps, then from the cached blocks to ``a1``
        (the cache's clock goes between the last two). Built again for every call: the Green
        cache's arrays grow, and ``prepare`` replaces the geometry."""
        ct, sch = self.contact, self.scheme
        if ct.nc:
            geo = (ct._D, ct._N, ct._dN if ct._dN is not None else _EMPTY3, ct._r,
                   ct._dr if ct._dr is not None else _EMPTY2)
        else:
            geo = (_EMPTY3I, _EMPTY3, _EMPTY3, _EMPTY2, _EMPTY2)
        cache = ct.cache
        assert self.factor.compiled is not None
        return ((self._F, *self._R, self._iperm),
                (self._fd, self._fw, *self.factor.compiled, *geo, ct.D, ct.Hw, ct.Pw,
                 float(self.sys.speed), ct.c_over, ct.k_over, ct.inv_kappa, ct.has_damper,
                 cache.G, cache.slot_of, cache.stamp),
                (ct._Gs, ct._D_last, ct.A_vehicle, sch.a0, sch.a1))

    def count_steps(self, k: int, clock: int) -> None:
        """Book ``k`` steps taken by a compiled call that left the Green cache's clock at
        ``clock``: the solves (two a step with contacts) and the contact solves."""
        ct = self.contact
        ct.cache.clock = clock
        if ct.nc:
            ct.n_solves += k
            self.factor.n_solves += 2 * k
        else:
            self.factor.n_solves += k

    def end_geometry(self, j: int) -> None:
        """The contacts' selected geometry of prepared instant ``j``, as ``select`` leaves it
        (a compiled call wrote the stencils and the shapes in place)."""
        ct = self.contact
        if ct.nc:
            ct.r = ct._r[j]
            if ct._dr is not None:
                ct.dr = ct._dr[j]

    def _python_steps(self, state: State, j0: int, count: int,
                      loads: NDArray[np.float64] | None, rows: Rows | None,
                      iface: Interface | None) -> tuple[State, NDArray[np.float64]]:
        """:meth:`run_steps` a step at a time (the nonlinear contact, other factors)."""
        P = np.zeros(self.contact.nc)
        for k in range(count):
            state, P = self.step(state, j0 + k, None if loads is None else loads[k])
            if rows is not None:
                rows.write(rows.row0 + k, state, P)
            if iface is not None and k < iface.n_acc:
                K, C = iface.K, iface.C
                iface.q[:] = kernels.add_pair_products(
                    iface.q, -1.0, K.indptr, K.indices, K.data, C.indptr, C.indices, C.data,
                    state.u, state.v)
        return state, P

    def step(
        self, state: State, index: int, extra: NDArray[np.float64] | None = None
    ) -> tuple[State, NDArray[np.float64]]:
        """Step from ``state`` to the ``index``-th prepared time; ``extra`` adds a load (N).

        Returns the new state and the contact forces (N, compression positive).
        """
        if self._fusable:
            return self._fused(state, index, extra)
        sch = self.scheme
        # incremental form: S0 du = b (a new array: the additions below change no caller's)
        b, pv, pa = kernels.newmark_residual(self._F, *self._R, state.u, state.v, state.a,
                                             self._c)
        if extra is not None:
            b += extra
        if self.has_forces and self._forces:
            b += self._force_load(index)
        if self.contact.nc:
            self.contact.select(index)
        du, P = self.contact.solve(b, state.u, pv)
        return State(state.u + du, pv + sch.a1 * du, pa + sch.a0 * du), P

    def _force_load(self, index: int) -> NDArray[np.float64]:
        """The moving forces' load at the ``index``-th prepared time (its stencils summed as
        :func:`moving_force_load` sums them)."""
        n = self.n
        load = None
        for dofs, w in self._forces:
            part = np.bincount(dofs[index], weights=w[index], minlength=n + 1)
            load = part if load is None else load + part
        assert load is not None
        return load[:n]

    @property
    def _fusable(self) -> bool:
        """Whether a step runs as one compiled call (:func:`kernels.fused_steps`): linear
        contacts (or none) and a factor with compiled solves (the band, the sparse
        ``L D L^T``)."""
        return self.factor.compiled is not None and not self.contact.nonlinear

    def _fused(self, state: State, index: int, extra: NDArray[np.float64] | None
               ) -> tuple[State, NDArray[np.float64]]:
        """The step of :meth:`step` in one compiled call (:meth:`run_steps` of one step: the
        same arithmetic)."""
        loads = None if extra is None else np.asarray(extra, dtype=float)[None, :]
        return self.run_steps(state, index, 1, loads)

    def snapshot(self) -> dict[str, object]:
        """The stepper's changing state (its contacts) and its work counters."""
        return {"contact": self.contact.snapshot(), "solves": self.factor.n_solves}

    def restore(self, data: dict[str, object]) -> None:
        self.contact.restore(data["contact"])  # type: ignore[arg-type]
        self.factor.n_solves = int(data["solves"])  # type: ignore[call-overload]

    def counters(self) -> dict[str, int]:
        """Work done so far: factorizations, solves (right-hand sides), contact solves (the
        capacitance systems), Green columns (solves that filled the contact cache)."""
        return {"factorizations": getattr(self.factor, "n_factorizations", 1),
                "solves": self.factor.n_solves, "contact_solves": self.contact.n_solves,
                "green_columns": self.contact.cache.n_columns}

    def factor_info(self) -> dict[str, object]:
        """What the factorization is: its kind (``band``, a sparse direct solver), its fill
        (entries of the factor) and, when banded, the half bandwidth."""
        f = self.factor
        return {"kind": getattr(f, "kind", "band" if f.bandwidth >= 0 else "superlu"),
                "fill": int(getattr(f, "fill", (f.bandwidth + 1) * f.n if f.bandwidth >= 0
                                    else -1)),
                "bandwidth": int(f.bandwidth), "n": int(f.n)}
