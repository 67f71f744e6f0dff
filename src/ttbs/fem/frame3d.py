"""3D element library: Euler-Bernoulli frame, truss and cable elements, vectorized over elements.

Conventions
-----------
SI units. Global axes: ``x`` along the track, ``y`` lateral to the left, ``z`` up; rotations are
right-handed rotation vectors. Node DOF order: ``ux uy uz rx ry rz``. A frame element has 12 DOFs
(``node 1`` then ``node 2``), a truss or cable element 6 (``ux uy uz`` of each node).

Every function takes ``ne`` elements at once: points are ``(ne, 3)`` arrays (or ``(3,)``, which
broadcast), section and material properties are scalars or ``(ne,)`` arrays. Element matrices
are returned in GLOBAL coordinates as arrays ``(ne, k, k)``.

Local axes (OpenSees ``geomTransf`` convention): ``x'`` runs from end 1 to end 2,
``y' = vecxz x x'`` (normalized) and ``z' = x' x y'``; ``vecxz`` is any vector lying in the local
``x'-z'`` plane. An element along ``+x`` with ``vecxz = (0, 0, 1)`` has ``y' = +y``, ``z' = +z``.

Symbols: ``L`` element length (m), ``E`` Young's modulus (Pa), ``G`` shear modulus (Pa), ``A``
area (m^2), ``Iy`` second moment about local ``y'`` (bending in the local ``x'-z'`` plane; with the
default orientation the vertical bending, deflection ``uz``), ``Iz`` second moment about local
``z'`` (bending in the ``x'-y'`` plane, lateral), ``J`` torsion constant (m^4), ``mass`` mass per
metre (kg/m), ``mass_polar`` polar mass moment of inertia per metre (kg m^2/m), ``N`` axial force
(N, tension positive), ``T`` / ``tension`` cable tension (N), ``xi = s / L`` in [0, 1].

Kinematics of bending in local coordinates: in the ``x'-z'`` plane ``ry' = -dw'/dx'``, in the
``x'-y'`` plane ``rz' = +dv'/dx'`` (both follow from right-handed rotations).

Rigid end offsets: ``offset1``, ``offset2`` are global vectors ``r`` from a node to the element
end it carries. The element end moves rigidly with the node, ``u_end = u_node + theta x r``,
``theta_end = theta_node``, i.e. ``[u; theta]_end = [[I, -skew(r)], [0, I]] [u; theta]_node``.
Length and local axes are those of the chord between the two element ends.

References
----------
.. [1] Przemieniecki, J. S., *Theory of Matrix Structural Analysis*, McGraw-Hill, 1968
       (ch. 5 frame stiffness, ch. 11 consistent mass).
.. [2] McGuire, W., Gallagher, R. H. and Ziemian, R. D., *Matrix Structural Analysis*, 2nd ed.,
       Wiley, 2000 (ch. 4-5 frame element and transformation, ch. 9 geometric stiffness).
.. [3] Ernst, H. J., "Der E-Modul von Seilen unter Berücksichtigung des Durchhanges",
       *Der Bauingenieur* 40 (1965) 52-55 (equivalent modulus of a sagging cable).
.. [4] OpenSees documentation, "Linear Transformation" / ``geomTransf`` command: the ``vecxz``
       vector defining the local x-z plane.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Cable",
    "Frame3D",
    "Truss",
    "cable_matrices",
    "default_mass_polar",
    "ernst_modulus",
    "frame_interpolation",
    "frame_matrices",
    "frame_transformation",
    "geometric_stiffness_frame",
    "local_axes",
    "shape_functions",
    "skew",
    "truss_matrices",
]

_FArr = NDArray[np.float64]

# Local DOF indices of the two bending planes of a frame element, in the order
# [w1, theta1, w2, theta2] of a plane Hermite beam with theta = dw/dx, and the sign that maps the
# frame rotation onto that theta: x'-y' plane theta = +rz', x'-z' plane theta = -ry'.
_XY = np.array([1, 5, 7, 11])
_XZ = np.array([2, 4, 8, 10])
_S_XY = np.array([1.0, 1.0, 1.0, 1.0])
_S_XZ = np.array([1.0, -1.0, 1.0, -1.0])


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------


def default_mass_polar(mass: Any, Iy: Any, Iz: Any, A: Any) -> Any:
    """The polar mass moment per metre of a section whose mass is spread as its area is:
    ``mass (Iy + Iz) / A`` (kg m^2/m; scalars or arrays): the default of every frame, girder
    and pier section that gives none."""
    return mass * (Iy + Iz) / A


def skew(r: ArrayLike) -> _FArr:
    """Skew matrices ``(..., 3, 3)`` with ``skew(r) @ v == cross(r, v)``."""
    r = np.asarray(r, dtype=float)
    s = np.zeros((*r.shape[:-1], 3, 3))
    s[..., 0, 1], s[..., 0, 2] = -r[..., 2], r[..., 1]
    s[..., 1, 0], s[..., 1, 2] = r[..., 2], -r[..., 0]
    s[..., 2, 0], s[..., 2, 1] = -r[..., 1], r[..., 0]
    return s


def _points(*pts: ArrayLike | None) -> tuple[_FArr, ...]:
    """Broadcast points (``(3,)`` or ``(ne, 3)``; ``None`` is zero) to a common ``(ne, 3)``."""
    arrs = [
        np.zeros((1, 3)) if p is None else np.atleast_2d(np.asarray(p, dtype=float)) for p in pts
    ]
    for a in arrs:
        if a.ndim != 2 or a.shape[-1] != 3:
            raise ValueError(f"points must have shape (3,) or (ne, 3), got {a.shape}")
    return tuple(np.array(a) for a in np.broadcast_arrays(*arrs))


def _prop(x: ArrayLike, ne: int, name: str) -> _FArr:
    """A property as an ``(ne,)`` array (scalar or ``(ne,)`` input)."""
    a = np.asarray(x, dtype=float)
    try:
        return np.array(np.broadcast_to(a.reshape(-1) if a.ndim else a, (ne,)))
    except ValueError:
        raise ValueError(f"{name} must be a scalar or have shape ({ne},), got {a.shape}") from None


def _chord(p1: _FArr, p2: _FArr) -> tuple[_FArr, _FArr]:
    """Length ``(ne,)`` and unit direction ``(ne, 3)`` of the chord; zero length is an error."""
    d = p2 - p1
    L = np.linalg.norm(d, axis=-1)
    scale = np.linalg.norm(p1, axis=-1) + np.linalg.norm(p2, axis=-1)
    bad = L <= 1e-12 * scale
    if np.any(bad):
        raise ValueError(f"element(s) {np.flatnonzero(bad).tolist()} have zero length")
    return L, d / L[:, None]


def _pair(B: _FArr) -> _FArr:
    """``[[B, -B], [-B, B]]`` for a batch of ``(ne, 3, 3)`` blocks -> ``(ne, 6, 6)``."""
    return np.einsum("ab,nij->naibj", np.array([[1.0, -1.0], [-1.0, 1.0]]), B).reshape(-1, 6, 6)


def _rotate(T: _FArr, k: _FArr) -> _FArr:
    """``T^T k T`` for batches."""
    return np.einsum("nji,njk,nkl->nil", T, k, T)


def _add_plane(k: _FArr, idx: NDArray[np.int64], sign: _FArr, block: _FArr) -> None:
    """Scatter a plane beam block ``(ne, 4, 4)`` into local 12x12 matrices with DOF signs."""
    k[:, idx[:, None], idx[None, :]] += block * np.outer(sign, sign)


def _add_pair(k: _FArr, i: int, j: int, c: _FArr, a: float, b: float) -> None:
    """Add ``c [[a, b], [b, a]]`` on the local DOFs ``i, j``."""
    k[:, i, i] += a * c
    k[:, j, j] += a * c
    k[:, i, j] += b * c
    k[:, j, i] += b * c


def _hermite_stiffness(L: _FArr, EI: _FArr) -> _FArr:
    c = (EI / L**3)[:, None, None]
    L = L[:, None, None]
    one = np.ones_like(L)
    return c * np.block(
        [
            [12 * one, 6 * L, -12 * one, 6 * L],
            [6 * L, 4 * L * L, -6 * L, 2 * L * L],
            [-12 * one, -6 * L, 12 * one, -6 * L],
            [6 * L, 2 * L * L, -6 * L, 4 * L * L],
        ]
    )


def _hermite_mass(L: _FArr, m: _FArr) -> _FArr:
    c = (m * L / 420.0)[:, None, None]
    L = L[:, None, None]
    one = np.ones_like(L)
    return c * np.block(
        [
            [156 * one, 22 * L, 54 * one, -13 * L],
            [22 * L, 4 * L * L, 13 * L, -3 * L * L],
            [54 * one, 13 * L, 156 * one, -22 * L],
            [-13 * L, -3 * L * L, -22 * L, 4 * L * L],
        ]
    )


def _hermite_geometric(L: _FArr, N: _FArr) -> _FArr:
    c = (N / (30.0 * L))[:, None, None]
    L = L[:, None, None]
    one = np.ones_like(L)
    return c * np.block(
        [
            [36 * one, 3 * L, -36 * one, 3 * L],
            [3 * L, 4 * L * L, -3 * L, -L * L],
            [-36 * one, -3 * L, 36 * one, -3 * L],
            [3 * L, -L * L, -3 * L, 4 * L * L],
        ]
    )


# --------------------------------------------------------------------------------------------
# geometry
# --------------------------------------------------------------------------------------------


def local_axes(p1: ArrayLike, p2: ArrayLike, vecxz: ArrayLike) -> _FArr:
    """Rotation matrices ``R`` ``(ne, 3, 3)``: rows are ``x', y', z'`` in global coordinates.

    ``x'`` from ``p1`` to ``p2``, ``y' = vecxz x x'`` normalized, ``z' = x' x y'`` (OpenSees).
    A local vector is ``R @ v_global``. Raises ``ValueError`` if an element has zero length or
    ``vecxz`` is (nearly) parallel to its axis.
    """
    p1, p2, v = _points(p1, p2, vecxz)
    _, ex = _chord(p1, p2)
    y = np.cross(v, ex)
    ny = np.linalg.norm(y, axis=-1)
    bad = ny <= 1e-9 * np.linalg.norm(v, axis=-1)
    if np.any(bad):
        raise ValueError(
            f"vecxz is parallel to the axis of element(s) {np.flatnonzero(bad).tolist()} "
            "(or zero): it must lie in the local x-z plane but not along x'"
        )
    ey = y / ny[:, None]
    ez = np.cross(ex, ey)
    return np.stack([ex, ey, ez], axis=1)


def _frame_geometry(
    p1: ArrayLike,
    p2: ArrayLike,
    vecxz: ArrayLike,
    offset1: ArrayLike | None,
    offset2: ArrayLike | None,
) -> tuple[_FArr, _FArr]:
    """Length ``(ne,)`` between the element ends and transformation ``T`` ``(ne, 12, 12)``."""
    p1, p2, v, o1, o2 = _points(p1, p2, vecxz, offset1, offset2)
    e1, e2 = p1 + o1, p2 + o2
    R = local_axes(e1, e2, v)
    L, _ = _chord(e1, e2)
    ne = R.shape[0]
    T = np.zeros((ne, 12, 12))
    for b in range(4):
        T[:, 3 * b : 3 * b + 3, 3 * b : 3 * b + 3] = R
    # u_end = u_node - skew(r) theta_node, then rotate to local
    T[:, 0:3, 3:6] = -R @ skew(o1)
    T[:, 6:9, 9:12] = -R @ skew(o2)
    return L, T


def frame_transformation(
    p1: ArrayLike,
    p2: ArrayLike,
    vecxz: ArrayLike,
    offset1: ArrayLike | None = None,
    offset2: ArrayLike | None = None,
) -> _FArr:
    """Transformation ``T`` ``(ne, 12, 12)`` with ``u_local = T @ u_global_nodes``.

    ``T = diag(R, R, R, R) @ diag(A1, A2)``, ``Ai = [[I, -skew(ri)], [0, I]]`` for the rigid end
    offsets ``ri`` (global, node to element end; ``None`` is no offset).
    """
    return _frame_geometry(p1, p2, vecxz, offset1, offset2)[1]


# --------------------------------------------------------------------------------------------
# frame element
# --------------------------------------------------------------------------------------------


def frame_matrices(
    p1: ArrayLike,
    p2: ArrayLike,
    vecxz: ArrayLike,
    E: ArrayLike,
    G: ArrayLike,
    A: ArrayLike,
    Iy: ArrayLike,
    Iz: ArrayLike,
    J: ArrayLike,
    mass: ArrayLike,
    mass_polar: ArrayLike,
    offset1: ArrayLike | None = None,
    offset2: ArrayLike | None = None,
) -> tuple[_FArr, _FArr]:
    """Stiffness and consistent mass ``(K, M)``, each ``(ne, 12, 12)``, of 3D Euler-Bernoulli
    frame elements in global coordinates.

    Local stiffness: axial ``EA/L``, torsion ``GJ/L``, cubic Hermite bending with ``E Iy`` in the
    ``x'-z'`` plane and ``E Iz`` in the ``x'-y'`` plane [1, 2]. Consistent mass: ``mass`` in all
    three translations (linear shape ``mL/6 [[2, 1], [1, 2]]`` axially, cubic Hermite
    ``mL/420 [...]`` in both bending planes, no rotary inertia of bending) and ``mass_polar`` on
    the torsional rotation (``mass_polar L/6 [[2, 1], [1, 2]]``). Both are transformed as
    ``T^T k T`` with :func:`frame_transformation` (rigid offsets included).
    """
    L, T = _frame_geometry(p1, p2, vecxz, offset1, offset2)
    ne = L.shape[0]
    E, G, A, Iy, Iz, J, m, mp = (
        _prop(x, ne, n)
        for x, n in zip(
            (E, G, A, Iy, Iz, J, mass, mass_polar),
            ("E", "G", "A", "Iy", "Iz", "J", "mass", "mass_polar"),
            strict=True,
        )
    )
    k = np.zeros((ne, 12, 12))
    _add_pair(k, 0, 6, E * A / L, 1.0, -1.0)
    _add_pair(k, 3, 9, G * J / L, 1.0, -1.0)
    _add_plane(k, _XY, _S_XY, _hermite_stiffness(L, E * Iz))
    _add_plane(k, _XZ, _S_XZ, _hermite_stiffness(L, E * Iy))

    mm = np.zeros((ne, 12, 12))
    _add_pair(mm, 0, 6, m * L / 6.0, 2.0, 1.0)
    _add_pair(mm, 3, 9, mp * L / 6.0, 2.0, 1.0)
    hm = _hermite_mass(L, m)
    _add_plane(mm, _XY, _S_XY, hm)
    _add_plane(mm, _XZ, _S_XZ, hm)
    return _rotate(T, k), _rotate(T, mm)


def geometric_stiffness_frame(
    p1: ArrayLike,
    p2: ArrayLike,
    vecxz: ArrayLike,
    N: ArrayLike,
    offset1: ArrayLike | None = None,
    offset2: ArrayLike | None = None,
) -> _FArr:
    """Geometric stiffness ``(ne, 12, 12)`` of frame elements under axial force ``N`` (tension
    positive), global coordinates.

    Consistent cubic form in both bending planes [1, 2]:
    ``N/(30 L) [[36, 3L, -36, 3L], [3L, 4L^2, -3L, -L^2], ...]`` (i.e. ``6/(5L)``, ``1/10``,
    ``2L/15``, ``-L/30`` times ``N``), with the rotation signs of :func:`frame_matrices`. The axial
    ``N/L`` term and the Wagner torsion term are left out (the usual form for flexural buckling
    and second-order effects of towers and piers); ``K_t = K + K_g``.
    """
    L, T = _frame_geometry(p1, p2, vecxz, offset1, offset2)
    ne = L.shape[0]
    kg = np.zeros((ne, 12, 12))
    g = _hermite_geometric(L, _prop(N, ne, "N"))
    _add_plane(kg, _XY, _S_XY, g)
    _add_plane(kg, _XZ, _S_XZ, g)
    return _rotate(T, kg)


def shape_functions(xi: ArrayLike, L: ArrayLike) -> tuple[_FArr, _FArr]:
    """Plane shape functions at ``xi``: ``(hermite, linear)``, shapes ``(..., 4)`` and ``(..., 2)``.

    ``hermite`` acts on ``[w1, theta1, w2, theta2]`` with ``theta = dw/dx``; ``linear`` on
    ``[u1, u2]``.
    """
    xi, L = np.broadcast_arrays(np.asarray(xi, dtype=float), np.asarray(L, dtype=float))
    x2 = xi * xi
    x3 = x2 * xi
    h = np.stack(
        [1 - 3 * x2 + 2 * x3, L * (xi - 2 * x2 + x3), 3 * x2 - 2 * x3, L * (x3 - x2)], axis=-1
    )
    return h, np.stack([1 - xi, xi], axis=-1)


def _hermite_dx(xi: _FArr, L: _FArr) -> _FArr:
    x2 = xi * xi
    return np.stack(
        [(-6 * xi + 6 * x2) / L, 1 - 4 * xi + 3 * x2, (6 * xi - 6 * x2) / L, 3 * x2 - 2 * xi],
        axis=-1,
    )


_COMPONENTS = ("ux", "uy", "uz", "rx", "ry", "rz")


def frame_interpolation(xi: ArrayLike, L: ArrayLike, component: str) -> _FArr:
    """Weights ``(ne, 12)`` on LOCAL element DOFs: ``component(xi) = weights @ u_local_e``.

    ``component`` is the local ``"ux"``, ``"uy"``, ``"uz"``, ``"rx"`` (also ``"ry"``, ``"rz"``,
    the bending rotations ``-dw'/dx'`` and ``dv'/dx'``). Hermite cubic for ``uy``/``uz``
    (``rz' = dv'/dx'``, ``ry' = -dw'/dx'``), linear for ``ux`` and ``rx``. ``xi`` in [0, 1] and
    ``L`` broadcast to ``(ne,)``. In global DOFs use ``weights @ T`` with
    :func:`frame_transformation`.
    """
    if component not in _COMPONENTS:
        raise ValueError(f"component must be one of {_COMPONENTS}, got {component!r}")
    xi, L = np.broadcast_arrays(
        np.atleast_1d(np.asarray(xi, dtype=float)), np.atleast_1d(np.asarray(L, dtype=float))
    )
    xi, L = xi.reshape(-1), L.reshape(-1)
    w = np.zeros((xi.shape[0], 12))
    h, lin = shape_functions(xi, L)
    if component == "ux":
        w[:, [0, 6]] = lin
    elif component == "rx":
        w[:, [3, 9]] = lin
    elif component == "uy":
        w[:, _XY] = h * _S_XY
    elif component == "uz":
        w[:, _XZ] = h * _S_XZ
    elif component == "rz":
        w[:, _XY] = _hermite_dx(xi, L) * _S_XY
    else:  # "ry" = -dw/dx
        w[:, _XZ] = -_hermite_dx(xi, L) * _S_XZ
    return w


# --------------------------------------------------------------------------------------------
# truss and cable
# --------------------------------------------------------------------------------------------


def truss_matrices(
    p1: ArrayLike, p2: ArrayLike, E: ArrayLike, A: ArrayLike, mass: ArrayLike
) -> tuple[_FArr, _FArr]:
    """Stiffness and consistent mass ``(K, M)``, each ``(ne, 6, 6)`` on ``ux uy uz`` of both nodes.

    ``K = EA/L [[e e^T, -e e^T], [-e e^T, e e^T]]`` (``e`` the unit chord),
    ``M = mass L/6 [[2I, I], [I, 2I]]``.
    """
    p1, p2 = _points(p1, p2)
    L, e = _chord(p1, p2)
    ne = L.shape[0]
    E, A, m = _prop(E, ne, "E"), _prop(A, ne, "A"), _prop(mass, ne, "mass")
    ee = np.einsum("ni,nj->nij", e, e)
    K = (E * A / L)[:, None, None] * _pair(ee)
    return K, _truss_mass(L, m)


def _truss_mass(L: _FArr, m: _FArr) -> _FArr:
    base = np.kron(np.array([[2.0, 1.0], [1.0, 2.0]]), np.eye(3))
    return (m * L / 6.0)[:, None, None] * base


def ernst_modulus(
    E: ArrayLike,
    A: ArrayLike,
    mass: ArrayLike,
    tension: ArrayLike,
    L_h: ArrayLike,
    g: float = 9.81,
) -> _FArr:
    """Ernst's equivalent modulus ``E / (1 + (w L_h)^2 A E / (12 T^3))``, ``w = mass g`` [3]."""
    E, A, mass, tension, L_h = (np.asarray(x, dtype=float) for x in (E, A, mass, tension, L_h))
    w = mass * g
    return E / (1.0 + (w * L_h) ** 2 * A * E / (12.0 * tension**3))


def cable_matrices(
    p1: ArrayLike,
    p2: ArrayLike,
    E: ArrayLike,
    A: ArrayLike,
    mass: ArrayLike,
    tension: ArrayLike,
    ernst: bool = False,
    g: float = 9.81,
) -> tuple[_FArr, _FArr]:
    """Stiffness and consistent mass ``(K, M)``, each ``(ne, 6, 6)``, of taut cable elements.

    A truss (axial ``E A / L``) plus the geometric stiffness of the initial ``tension`` ``T``:
    ``K_g = (T/L) [[P, -P], [-P, P]]``, ``P = I - e e^T``. With ``ernst=True`` the axial modulus
    is Ernst's equivalent modulus (:func:`ernst_modulus`) with ``L_h`` the horizontal projection
    of the chord. ``M = mass L/6 [[2I, I], [I, 2I]]``. A tension ``<= 0`` is a ``ValueError``.
    """
    p1, p2 = _points(p1, p2)
    L, e = _chord(p1, p2)
    ne = L.shape[0]
    E, A, m = _prop(E, ne, "E"), _prop(A, ne, "A"), _prop(mass, ne, "mass")
    T = _prop(tension, ne, "tension")
    bad = ~(T > 0)
    if np.any(bad):
        raise ValueError(
            f"cable element(s) {np.flatnonzero(bad).tolist()} have tension <= 0: "
            "a cable in compression is an error of the model"
        )
    if ernst:
        L_h = np.hypot(p2[:, 0] - p1[:, 0], p2[:, 1] - p1[:, 1])
        E = ernst_modulus(E, A, m, T, L_h, g)
    ee = np.einsum("ni,nj->nij", e, e)
    P = np.eye(3) - ee
    K = (E * A / L)[:, None, None] * _pair(ee) + (T / L)[:, None, None] * _pair(P)
    return K, _truss_mass(L, m)


# --------------------------------------------------------------------------------------------
# element classes for the contract of :mod:`ttbs.fem.elements` (thin aliases of the functions)
# --------------------------------------------------------------------------------------------


def _truss_interpolation(xi: ArrayLike, L: ArrayLike, component: str) -> _FArr:
    """Weights ``(ne, 6)`` of the GLOBAL ``ux``/``uy``/``uz`` at ``xi`` (linear) on a truss or
    cable element's DOFs ``[ux1 uy1 uz1 ux2 uy2 uz2]``; ``L`` only sets ``ne`` by broadcasting."""
    comps = ("ux", "uy", "uz")
    if component not in comps:
        raise ValueError(f"component must be one of {comps}, got {component!r}")
    xi = np.broadcast_arrays(
        np.atleast_1d(np.asarray(xi, dtype=float)), np.atleast_1d(np.asarray(L, dtype=float))
    )[0].reshape(-1)
    i = comps.index(component)
    w = np.zeros((xi.shape[0], 6))
    w[:, i], w[:, 3 + i] = 1.0 - xi, xi
    return w


class Frame3D:
    """12-DOF frame element: :func:`frame_matrices`, :func:`frame_interpolation` (local DOFs)."""

    node_kinds = "ux uy uz rx ry rz"
    n_nodes = 2
    matrices = staticmethod(frame_matrices)
    interpolate = staticmethod(frame_interpolation)
    transformation = staticmethod(frame_transformation)
    geometric_stiffness = staticmethod(geometric_stiffness_frame)


class Truss:
    """6-DOF truss element: :func:`truss_matrices`; linear interpolation of global ``ux uy uz``."""

    node_kinds = "ux uy uz"
    n_nodes = 2
    matrices = staticmethod(truss_matrices)
    interpolate = staticmethod(_truss_interpolation)


class Cable:
    """6-DOF taut cable element: :func:`cable_matrices`; interpolation as :class:`Truss`."""

    node_kinds = "ux uy uz"
    n_nodes = 2
    matrices = staticmethod(cable_matrices)
    interpolate = staticmethod(_truss_interpolation)
