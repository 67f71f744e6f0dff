"""One factorization of a constant symmetric positive definite matrix, reused for a whole run.

The matrix is reordered by reverse Cuthill-McKee, or by a given ordering (the DOFs sorted along
the track) when that gives a smaller band; when its bandwidth is small it may be factorized by
banded Cholesky (LAPACK ``dpbtrf``, each solve one ``dpbtrs`` call). From
:data:`SPARSE_TRIAL_N` DOFs on it is also factorized the sparse way, and the factor whose
solve reads fewer entries is kept: a track on sleepers is nearly a tree, and its sparse factor
holds a fraction of the band (the 2D default case: 5,781 entries in ``L`` against 34,650 in
the band). Wide bands (3D bridges, stays joining far nodes, imported matrices) always take a
sparse direct factorization with a fill-reducing ordering, the first available of (measured
in ``benchmarks/solvers.py``, fastest solves first):

``"cholmod"``
    CHOLMOD through scikit-sparse (``import sksparse.cholmod``): optional, it needs SuiteSparse
    installed on the system (Debian: ``libsuitesparse-dev``; scikit-sparse 0.4.x for
    SuiteSparse 5, 0.5 for SuiteSparse 7). Its ``L D L^T`` is taken out once and solved with
    the compiled substitutions, as SuperLU's (below), so that a time step stays one compiled
    call.
``"cholespy"``
    CHOLMOD bundled in the ``cholespy`` wheel (optional, ``pip install cholespy``).
``"superlu"``
    SciPy's SuperLU, always there, in symmetric mode: one symmetric fill-reducing ordering
    (``MMD_AT_PLUS_A``) and the diagonal pivots (``diag_pivot_thresh=0``). Partial pivoting,
    SciPy's default, is never needed for an SPD matrix and destroys the sparsity (a 2e4-DOF
    cable-stayed matrix: 120 times the fill and 1000 times the time). Its vector solves are
    compiled (:func:`ttbs.fem.ldl.ldl_solve`: ``L`` and the pivots alone, ``U = D L^T``),
    blocks of right-hand sides a column at a time by the same substitutions.

Positive definiteness is checked on every path, and a matrix that is not raises
:class:`ttbs.errors.SolverError`: ``dpbtrf`` and CHOLMOD's supernodal ``LL^T`` stop at a
non-positive pivot; CHOLMOD's simplicial ``LDL^T`` and SuperLU (``A = P^T L U P`` with ``U =
D L^T`` when no row was interchanged) give the pivots ``D``, and by Sylvester's law of inertia
``A`` is positive definite exactly when they are all positive (a row interchange of SuperLU
means a zero pivot: not positive definite either). The checks see the matrix as factorized in
floating point: a matrix whose smallest eigenvalue is within rounding (about ``1e-16`` times
the largest) of zero can pass or fail. Symmetry is not checked: the banded and CHOLMOD paths
read the lower triangle only, SuperLU the whole matrix.
"""

from __future__ import annotations

import importlib

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray
from scipy.linalg import lapack
from scipy.sparse.csgraph import reverse_cuthill_mckee

from ttbs.errors import SolverError
from ttbs.fem.ldl import ldl_solve, ldl_solve_block

#: Sparse backends of the wide-band case, in order of preference (measured).
BACKENDS = ("cholmod", "cholespy", "superlu")

_NOT_PD = (
    "the effective matrix is not positive definite (a mechanism or a negative stiffness or "
    "mass?): check supports and layer properties"
)


#: The sparse backends whose factor the compiled solves (:mod:`ttbs.fem.ldl`) take.
COMPILED_BACKENDS = ("cholmod", "superlu")


def _sparse_candidates(compiled: bool) -> list[str]:
    """The sparse backends a factorization without a given backend tries: the first available,
    or (``compiled``) every available one with compiled solves, SuperLU always among them."""
    names = available_backends()
    return [b for b in names if b in COMPILED_BACKENDS] if compiled else names[:1]


def available_backends() -> list[str]:
    """The sparse backends that can be imported here, in order of preference."""
    out = []
    for name, module in (("cholmod", "sksparse.cholmod"), ("cholespy", "cholespy")):
        try:
            importlib.import_module(module)
        except ImportError:
            continue
        out.append(name)
    return [*out, "superlu"]


SPARSE_TRIAL_N = 64
"""From this order on, a matrix with a narrow band is factorized the sparse way too, and the
factor whose solve reads fewer entries is kept. Measured (one vector solve, this machine):
the default case (1575 DOFs, band 21: 34,650 entries) 71.5 us banded, 21.8 us by the sparse
LDL^T (L: 5,781 entries); the 10-span viaduct (3666, band 21) 163 us and 56 us; a 3D girder's
track and deck (6287 DOFs) 389 us with SuperLU's own solve and 68 us compiled."""


class SPDFactor:
    """Factorization of a symmetric positive definite sparse matrix ``A``.

    Parameters
    ----------
    A
        The matrix (sparse or dense), symmetric positive definite.
    max_band
        Largest half bandwidth (after reordering) factorized as a band.
    order
        A candidate ordering of the DOFs (e.g. sorted along the track), used for the band when
        it gives a smaller band than reverse Cuthill-McKee.
    backend
        Sparse backend of the wide-band case: ``None`` (the first of :data:`BACKENDS` that is
        installed) or one of them, which must be installed (``ImportError`` otherwise).
    compiled
        Only the backends whose factor the compiled solves take (:data:`COMPILED_BACKENDS`:
        CHOLMOD where installed, SuperLU), for a time stepper, whose whole step is one
        compiled call: cholespy's factor cannot be read (with cholespy installed the default
        case's stepper kept the band, 2.2 times SuperLU's step: ``benchmarks/step_backends.py``).
        The sparse trial then factorizes with each of them and keeps the one whose solve reads
        fewest entries (the default case: CHOLMOD's 12,403 against SuperLU's 13,137; its step
        1.03 times SuperLU's).

    Attributes
    ----------
    n : int
        Order of ``A``.
    kind : str
        ``"band"``, ``"cholmod"``, ``"cholespy"``, ``"superlu"`` (or ``"empty"`` when ``n = 0``).
    bandwidth : int
        Half bandwidth after reordering (``-1`` when a sparse backend is used).
    fill : int
        Stored entries of the factor: ``(bandwidth + 1) n`` for the band; ``nnz(L)`` for
        CHOLMOD; ``nnz(L) + nnz(U)`` for SuperLU; ``-1`` for cholespy (it does not tell).
    n_factorizations : int
        Work counter: numeric factorizations done (1).
    n_solves : int
        Work counter: number of right-hand sides solved.

    Raises
    ------
    SolverError
        ``A`` is not positive definite (see the module docstring for what is checked), or has
        non-finite entries.
    """

    def __init__(
        self,
        A: sp.spmatrix,
        max_band: int = 400,
        order: NDArray[np.int64] | None = None,
        *,
        backend: str | None = None,
        compiled: bool = False,
    ) -> None:
        if backend is not None and backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS} or None, not {backend!r}")
        A = sp.csr_matrix(A)
        self.n = A.shape[0]
        self.n_solves = 0
        self.n_factorizations = 0
        self.solve_entries = -1  # entries a vector solve reads (-1: not known)
        self.compiled: tuple | None = None
        """The factor as the arrays of :func:`ttbs.fem.ldl.factor_solve` (the band and the
        sparse LDL^T; None for the other backends): what a compiled step solves with."""
        if self.n == 0:
            self.bandwidth = 0
            self.fill = 0
            self.kind = "empty"
            return
        if not np.all(np.isfinite(A.data)):
            raise SolverError(
                "the effective matrix has non-finite entries (NaN or inf): check the material "
                "and section properties and the time step"
            )
        # reverse Cuthill-McKee, or a given ordering (DOFs sorted along x) if its band is smaller
        candidates = [reverse_cuthill_mckee(A, symmetric_mode=True).astype(np.int64)]
        if order is not None:
            candidates.append(np.asarray(order, dtype=np.int64))
        best = None
        for perm in candidates:
            Ap = A[perm][:, perm].tocoo()
            band = int(np.max(np.abs(Ap.row - Ap.col))) if Ap.nnz else 0
            if best is None or band < best[0]:
                best = (band, perm, Ap)
        assert best is not None
        band, perm, Ap = best
        self.perm = perm
        self.iperm = np.empty_like(perm)
        self.iperm[perm] = np.arange(self.n)
        use_band = band <= max_band and backend is None
        if use_band and self.n >= SPARSE_TRIAL_N:
            # a band holds the zeros inside it too: a track on sleepers is nearly a tree,
            # whose sparse factor is far smaller. Factorize the sparse way too and keep it when
            # its solve reads fewer entries (its L twice and the pivots) than the band stores,
            # (band + 1) n: a stored band entry costs about 2.1 ns a solve (dpbtrs-like
            # substitutions read it twice, in contiguous columns) and a sparse read 1.7 ns
            # (measured on the default case: 71.5 us for 34,650 band entries, 21.8 us for
            # 13,137 sparse reads), so the break-even is at 1.24 times the band's entries and
            # this rule errs a little toward the band
            trials = [SPDFactor(A, max_band=-1, backend=name)
                      for name in _sparse_candidates(compiled)]
            trials = [t for t in trials if t.solve_entries > 0]  # cholespy does not tell
            if trials:
                trial = min(trials, key=lambda t: t.solve_entries)
                if trial.solve_entries < (band + 1) * self.n:
                    self.__dict__.update(trial.__dict__)
                    return
        if use_band:
            ab = np.zeros((band + 1, self.n))
            low = Ap.row >= Ap.col
            # np.add.at: a matrix may store an entry as several (``+=`` would keep one)
            np.add.at(ab, (Ap.row[low] - Ap.col[low], Ap.col[low]), Ap.data[low])
            c, info = lapack.dpbtrf(ab, lower=1)
            if info != 0:
                raise SolverError(_NOT_PD)
            self._cb = c
            e, z = np.zeros(0, dtype=np.int64), np.zeros(0)
            # the compiled substitutions multiply by the pivots' inverses (ldl.band_solve)
            self.compiled = (1, self.perm, e, e, z, 1.0 / c[0], np.ascontiguousarray(c.T))
            self.bandwidth = band
            self.fill = (band + 1) * self.n
            self.kind = "band"
        else:
            self.bandwidth = -1
            name = backend or _sparse_candidates(compiled)[0]
            getattr(self, f"_factor_{name}")(A)
            self.kind = name
        self.n_factorizations = 1

    # -- sparse backends -----------------------------------------------------------------------

    def _factor_cholmod(self, A: sp.csr_matrix) -> None:
        from sksparse.cholmod import CholmodNotPositiveDefiniteError, cholesky

        try:
            f = cholesky(sp.csc_matrix(A), mode="auto")
        except CholmodNotPositiveDefiniteError as e:
            raise SolverError(_NOT_PD) from e
        # simplicial mode is LDL^T, which does not stop at a negative pivot: check D
        d = f.D()
        if not np.all(d > 0.0):
            raise SolverError(_NOT_PD)
        # the solves compiled as SuperLU's: CHOLMOD's L D L^T of A[P][:, P], so that a time
        # step runs in one compiled call with CHOLMOD's ordering too (CHOLMOD's own solve
        # cannot be called from it)
        L, D = f.L_D()
        P = np.asarray(f.P(), dtype=np.int64)
        order = np.empty_like(P)
        order[P] = np.arange(self.n)  # (P b)[order[i]] = b[i]
        self.fill = self._use_ldl(order, L, np.asarray(D.diagonal())) + self.n  # with diagonal

    def _factor_cholespy(self, A: sp.csr_matrix) -> None:
        from cholespy import CholeskySolverD, MatrixType

        C = sp.csc_matrix(A)
        C.sort_indices()
        try:
            self._cs = CholeskySolverD(
                self.n, C.indptr.astype(np.int32), C.indices.astype(np.int32),
                np.ascontiguousarray(C.data, dtype=np.float64), MatrixType.CSC,
            )
        except ValueError as e:  # "Matrix is not positive definite!"
            raise SolverError(_NOT_PD) from e
        self.fill = -1

    def _factor_superlu(self, A: sp.csr_matrix) -> None:
        try:
            lu = spla.splu(
                sp.csc_matrix(A), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                options={"SymmetricMode": True},
            )
        except RuntimeError as e:  # "Factor is exactly singular"
            raise SolverError(_NOT_PD) from e
        # no row interchange and positive pivots <=> positive definite (Sylvester)
        d = lu.U.diagonal()
        if not (np.array_equal(lu.perm_r, lu.perm_c) and np.all(d > 0.0)):
            raise SolverError(_NOT_PD)
        self.fill = int(lu.L.nnz + lu.U.nnz)  # SuperLU's L and U go: the solves need L alone
        self._use_ldl(np.asarray(lu.perm_r, dtype=np.int64), lu.L, d)

    def _use_ldl(self, order: NDArray[np.int64], L: sp.spmatrix, d: NDArray[np.float64]) -> int:
        """The compiled solves (:mod:`ttbs.fem.ldl`) of ``P A P^T = L D L^T`` (``order``: the
        row order of ``P``, ``(P b)[order[i]] = b[i]``): ``L``'s strictly lower entries (CSC)
        and the inverse pivots ``1 / d``, read twice and once a solve. Returns the count of
        those entries of ``L``."""
        L = sp.csc_matrix(sp.tril(L, -1))
        L.sort_indices()
        self._ldl = (order, L.indptr.astype(np.int64), L.indices.astype(np.int64),
                     np.ascontiguousarray(L.data), 1.0 / d)
        self.compiled = (0, *self._ldl, np.zeros((0, 1)))
        self.solve_entries = 2 * L.nnz + self.n
        return int(L.nnz)

    # -- solves --------------------------------------------------------------------------------

    def solve(self, b: NDArray[np.float64]) -> NDArray[np.float64]:
        """Solve ``A x = b`` for a vector or a ``(n, k)`` block of right-hand sides."""
        self.n_solves += 1 if b.ndim == 1 else b.shape[1]
        kind = self.kind
        if kind == "band":
            x, info = lapack.dpbtrs(self._cb, b[self.perm], lower=1)
            return x[self.iperm]
        if kind in ("superlu", "cholmod"):
            if b.ndim == 1:
                return ldl_solve(*self._ldl, np.ascontiguousarray(b, dtype=np.float64))
            # a block a column at a time by the compiled LDL^T, however many: SuperLU's own
            # block solve cost 6.1 ms a column for 32 columns of an 84,892-DOF structure
            # against 0.84 ms (the static run of a large bridge, results.static_history: 52 s
            # of a 70 s run), 0.5-1 ms a call on small ones (a 3939-DOF column 560 us against
            # 40 us), and was not measured faster than the columns by more than its call
            # C order, the one layout the kernel is compiled for (another would compile anew)
            return ldl_solve_block(*self._ldl, np.ascontiguousarray(b, dtype=np.float64))
        if kind == "cholespy":
            bc = np.ascontiguousarray(b, dtype=np.float64)
            x = np.empty_like(bc)
            self._cs.solve(bc, x)
            return x
        return np.zeros_like(b)
