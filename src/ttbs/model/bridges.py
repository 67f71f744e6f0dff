"""Bridge generators and the bridge substructure of a case.

:func:`bridge_substructure` turns the ``[bridge]`` table into a
:class:`~ttbs.model.substructure.Substructure`: generated (``beam``), or read (``matrices``);
then the track's lumped masses are put on its deck, its damping is set (Rayleigh from the first
distinct frequencies of the loaded bare bridge, given coefficients, or a damping matrix), and,
with ``modes`` or ``f_max``, it is reduced to its first modes.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from ttbs.case import (
    BeamBridge,
    CableStayedBridge,
    Damping,
    FrameBridge,
    Girder3DBridge,
    MatricesBridge,
)
from ttbs.errors import CaseError
from ttbs.fem.assembly import Assembler
from ttbs.fem.elements import Beam2D, point_mass, spring_blocks
from ttbs.fem.lines import Line
from ttbs.fem.mesh import DofTable, Mesh
from ttbs.model.substructure import DofRows, Substructure, modal, read_matrices

FloatArray = NDArray[np.float64]


def assemble_beam_line(
    asm_k: Assembler, asm_m: Assembler, dofs: NDArray[np.int64], lengths: FloatArray,
    EI: float, m: float,
) -> None:
    """Scatter 2D beam elements (one block per distinct length: a mesh has few)."""
    for L in np.unique(np.round(lengths, 12)):
        sel = np.isclose(lengths, L, rtol=0, atol=1e-12)
        asm_k.add(dofs[sel], Beam2D.stiffness(float(L), EI))
        asm_m.add(dofs[sel], Beam2D.mass(float(L), m))


def span_chains(
    b: BeamBridge | Girder3DBridge, x_start: float, mesh: Mesh, kinds: str, held: str,
    first_held: str = "",
) -> list[tuple[NDArray[np.int64], FloatArray]]:
    """Nodes of the spans of a beam-like bridge along its axis (groups ``bridge``, ``deck``):
    ``elements_per_span`` elements a span, simply supported spans with their own end nodes, or
    one continuous chain. ``held`` kinds are fixed at every support, ``first_held`` at the
    first support of each span (continuous: of the bridge). Returns ``(nodes, x)`` per chain."""
    ne = b.elements_per_span
    edges = x_start + np.concatenate([[0.0], np.cumsum(b.spans)])
    if b.continuous:
        xs_all = [np.concatenate(
            [np.linspace(edges[i], edges[i + 1], ne + 1)[:-1] for i in range(len(b.spans))]
            + [[edges[-1]]])]
    else:
        xs_all = [np.linspace(edges[i], edges[i + 1], ne + 1) for i in range(len(b.spans))]
    chains = []
    for xs in xs_all:
        nodes = mesh.add_nodes(np.column_stack([xs, 0 * xs, 0 * xs]), kinds,
                               groups=("bridge", "deck"))
        sup = nodes[np.arange(0, len(xs), ne)]
        mesh.fix(sup, held)
        if first_held:
            mesh.fix(sup[0], first_held)
        chains.append((nodes, xs))
    return chains


def beam_mesh(b: BeamBridge, x_start: float, mesh: Mesh | None = None) -> tuple[Mesh, list]:
    """Nodes of a 2D beam bridge (``uz ry``, supports fixed in ``uz``)."""
    mesh = mesh or Mesh()
    return mesh, span_chains(b, x_start, mesh, "uz ry", "uz")


RIGID_LINK = 1e4
"""A rigid bearing on a pier is a spring this many times the pier's axial stiffness ``E A / h``
(a penalty: the support's flexibility is off by about 1e-4 of the pier's)."""


def support_nodes(b: BeamBridge | Girder3DBridge, chains: list) -> list[list[int]]:
    """The deck nodes at each support, in order along the bridge (abutments first and last):
    simply supported spans have two at an interior support (the end of one span, the start of
    the next), a continuous beam one."""
    ne, n = b.elements_per_span, len(b.spans)
    if b.continuous:
        nodes = chains[0][0]
        return [[int(nodes[k * ne])] for k in range(n + 1)]
    out = [[int(chains[0][0][0])]]
    for k in range(1, n):
        out.append([int(chains[k - 1][0][-1]), int(chains[k][0][0])])
    out.append([int(chains[-1][0][-1])])
    return out


def _pier_columns(b: BeamBridge | Girder3DBridge, sups: list[list[int]], mesh: Mesh,
                  kinds: str) -> list[tuple[NDArray[np.int64], float]]:
    """The pier of every interior support (``(nodes foot to top, height)``, foot fixed), or
    ``[]`` without piers; the top is at the deck axis."""
    if b.piers is None:
        return []
    xyz = mesh.xyz
    out = []
    for k, h in enumerate(b.piers.heights(len(sups) - 2), start=1):
        x = float(xyz[sups[k][0], 0])
        z = np.linspace(-h, 0.0, b.piers.elements + 1)
        nodes = mesh.add_nodes(np.column_stack([np.full_like(z, x), 0 * z, z]), kinds,
                               groups=("bridge", "piers"))
        mesh.fix(nodes[0], kinds)
        out.append((nodes, float(h)))
    return out


def _element_values(b: BeamBridge | Girder3DBridge, x_mid: FloatArray, span: NDArray[np.int64],
                    keys: tuple[str, ...], base: list[dict[str, float]], x_start: float
                    ) -> dict[str, FloatArray]:
    """Section values of every element: its span's, overridden by the stations at its
    midpoint."""
    from ttbs.case import station_values

    out = {}
    for key in keys:
        v = np.array([base[int(i)][key] for i in span], dtype=float)
        st = station_values(b.stations, key, x_mid - x_start)
        out[key] = v if st is None else st
    return out


def _line_of(table: DofTable, chains: list, kinds: str, basis: str) -> Line:
    x0s, lens, dofs = [], [], []
    for nodes, xs in chains:
        dofs.append(table.element_dofs(np.column_stack([nodes[:-1], nodes[1:]]), kinds))
        x0s.append(xs[:-1].copy())
        lens.append(np.diff(xs))
    return Line(np.concatenate(x0s), np.concatenate(lens), np.vstack(dofs), basis)


def _element_spans(b: BeamBridge | Girder3DBridge, chains: list) -> NDArray[np.int64]:
    ne = b.elements_per_span
    if b.continuous:
        return np.arange(len(chains[0][1]) - 1) // ne
    return np.concatenate([np.full(len(xs) - 1, i) for i, (_, xs) in enumerate(chains)])


def beam_bridge(
    b: BeamBridge, x_start: float, lumped: list[tuple[FloatArray, float]] = ()  # type: ignore[assignment]
) -> Substructure:
    """The 2D beam bridge (``docs/method.md``): Hermite elements along x, ``elements_per_span``
    a span; simply supported spans have their own end nodes at the piers. ``lumped``: point
    masses ``(x, mass)`` on the deck, assembled with the elements (consistent ``m N^T N``).

    Sections: one ``EI`` and ``mass`` for all, one a span, or varying along the bridge
    (``stations``: the value at each element's midpoint, linear between stations). Supports:
    rigid, or on bearings of ``bearing_stiffness``; interior supports on ``piers`` (axial bars
    from the ground; rigid bearings there are springs of :data:`RIGID_LINK` times the pier's
    ``E A / h``).
    """
    elastic = b.bearing_stiffness is not None
    mesh = Mesh()
    chains = span_chains(b, x_start, mesh, "uz ry", "")
    sups = support_nodes(b, chains)
    piers = _pier_columns(b, sups, mesh, "uz")
    on_pier = {k + 1: p for k, p in enumerate(piers)}
    for k, nodes in enumerate(sups):
        if not elastic and k not in on_pier:
            mesh.fix(nodes, "uz")
    table = mesh.number()
    line = _line_of(table, chains, "uz ry", "hermite-z")
    n = table.n
    bk, bm = Assembler(n), Assembler(n)
    if b.stations:
        span = _element_spans(b, chains)
        base = [{"EI": e, "mass": m} for e, m in zip(b.per_span("EI"), b.per_span("mass"),
                                                     strict=True)]
        v = _element_values(b, line.x0 + 0.5 * line.length, span, ("EI", "mass"), base,
                            x_start)
        K, M = Beam2D.matrices(line.x0, line.x0 + line.length, v["EI"], v["mass"])
        bk.add(line.dofs, K)
        bm.add(line.dofs, M)
    elif isinstance(b.EI, tuple) or isinstance(b.mass, tuple):  # a section a span
        span = np.repeat(np.arange(len(b.spans)), b.elements_per_span)
        for i, (EI, m) in enumerate(zip(b.per_span("EI"), b.per_span("mass"), strict=True)):
            sel = span == i
            assemble_beam_line(bk, bm, line.dofs[sel], line.length[sel], EI, m)
    else:
        assemble_beam_line(bk, bm, line.dofs, line.length, b.EI, b.mass)
    for nodes, h in piers:
        p = b.piers
        assert p is not None
        L = h / p.elements
        ed = table.element_dofs(np.column_stack([nodes[:-1], nodes[1:]]), "uz")
        bk.add(ed, np.broadcast_to(p.E * p.A / L * np.array([[1.0, -1.0], [-1.0, 1.0]]),
                                   (len(ed), 2, 2)))
        bm.add(ed, np.broadcast_to(p.mass * L / 6 * np.array([[2.0, 1.0], [1.0, 2.0]]),
                                   (len(ed), 2, 2)))
    for k, nodes in enumerate(sups):
        if k in on_pier:
            top, h = on_pier[k][0][-1], on_pier[k][1]
            p = b.piers
            assert p is not None
            kb = b.bearing_stiffness if elastic else RIGID_LINK * p.E * p.A / h
            for d in nodes:
                st = table.element_dofs(np.array([[d, top]]), "uz")
                bk.add(st, spring_blocks(kb, np.ones((1, 1)), np.ones((1, 1))))
        elif elastic:
            st = table.element_dofs(np.array(nodes)[:, None], "uz")
            bk.add(st, spring_blocks(b.bearing_stiffness, np.ones((len(nodes), 1)),
                                     np.zeros((len(nodes), 0))))
    for x, mass in lumped:
        d, N = line.weights(x)
        bm.add(d, point_mass(mass, N))
    rows = DofRows(table.dof_node, table.dof_xyz(), tuple(table.kind_names()))
    groups = {"bridge": np.arange(n, dtype=np.int64), "deck": table.dofs("deck")}
    if piers:
        groups["piers"] = table.dofs("piers")
    return Substructure(
        kind="fe", K=bk.tocsr(), M=bm.tocsr(), rows=rows, lines={"deck": line},
        groups=groups,
        info={"generator": "beam", "spans": list(b.spans),
              "deck_nodes": [int(v) for v in np.concatenate([c[0] for c in chains])],
              "piers": [[float(table.xyz[nodes[-1], 0]), h] for nodes, h in piers]},
    )


def girder3d_bridge(b: Girder3DBridge, x_start: float) -> Substructure:
    """A spine beam of 3D frame elements along the deck axis (y = 0), ``elements_per_span``
    a span, simply supported spans with their own end nodes, or continuous.

    Supports at the span ends: with two or more bearings the section's vertical displacement
    and its twist are held there (bearings at different lateral positions: a fork support),
    its lateral displacement too, and its longitudinal one at the first support of each span
    (continuous: of the bridge). Elastic bearings (``bearing_stiffness``): a vertical spring
    under each bearing, ``uz + y rx`` of the section. Piers (``piers``): frame columns from
    the ground to the deck axis under the interior supports; the bearings (elastic, or rigid:
    springs of :data:`RIGID_LINK` times the pier's ``E A / h``) join the section to the pier
    top in ``uz + y rx`` at each bearing, and rigid links of the same stiffness in ``uy`` (and
    ``ux`` at the fixed bearing). The deck line gives the vertical displacement of a point at
    lateral ``y``: ``uz + y rx`` (``hermite-z-twist``). Sections vary per span or along the
    bridge (``stations``).
    """
    from ttbs.case import Section3D
    from ttbs.fem.frame3d import default_mass_polar, frame_matrices

    elastic = b.bearing_stiffness is not None
    if len(b.bearings) < 2:
        raise CaseError("bridge.bearings", "give at least two bearings (their lateral "
                        "positions): one bearing leaves the twist of the deck free")
    mesh = Mesh()
    six = "ux uy uz rx ry rz"
    chains = span_chains(b, x_start, mesh, six, "")
    sups = support_nodes(b, chains)
    piers = _pier_columns(b, sups, mesh, six)
    on_pier = {k + 1: p for k, p in enumerate(piers)}
    # the fixed (longitudinal) bearing: the first support of each span, or of the bridge
    firsts = {0} if b.continuous else set(range(len(b.spans)))
    fixed_x = {k: [sups[k][-1]] for k in firsts}  # the node that starts span k
    for k, nodes in enumerate(sups):
        if k in on_pier:
            continue
        mesh.fix(nodes, "uy" if elastic else "uy uz rx")
        if k in fixed_x:
            mesh.fix(fixed_x[k], "ux")
    table = mesh.number()
    n = table.n
    bk, bm = Assembler(n), Assembler(n)
    secs = [s.model_dump() for s in b.sections()]
    pairs = np.vstack([np.column_stack([c[0][:-1], c[0][1:]]) for c in chains])
    x1, x2 = table.xyz[pairs[:, 0]], table.xyz[pairs[:, 1]]
    span = _element_spans(b, chains)
    v = _element_values(b, 0.5 * (x1[:, 0] + x2[:, 0]), span, tuple(Section3D.model_fields),
                        secs, x_start)
    ed = table.element_dofs(pairs, six)
    # mass_polar given nowhere (a section's None is NaN here): mass (Iy + Iz) / A of each
    # element's own values, as for piers and frame sections
    v["mass_polar"] = np.where(np.isnan(v["mass_polar"]), default_mass_polar(
        v["mass"], v["Iy"], v["Iz"], v["A"]), v["mass_polar"])
    for sec in secs:
        if sec["mass_polar"] is None:
            sec["mass_polar"] = default_mass_polar(sec["mass"], sec["Iy"], sec["Iz"], sec["A"])
    if b.stations:
        K, M = frame_matrices(x1, x2, [0.0, 0.0, 1.0], v["E"], v["G"], v["A"], v["Iy"],
                              v["Iz"], v["J"], v["mass"], v["mass_polar"])
        bk.add(ed, K)
        bm.add(ed, M)
    else:  # a section a span: one call a span (the results of a uniform girder stay bitwise)
        for i in np.unique(span):
            sel = span == i
            sec = secs[int(i)]
            K, M = frame_matrices(x1[sel], x2[sel], [0.0, 0.0, 1.0], sec["E"], sec["G"],
                                  sec["A"], sec["Iy"], sec["Iz"], sec["J"], sec["mass"],
                                  sec["mass_polar"])
            bk.add(ed[sel], K)
            bm.add(ed[sel], M)
    for nodes, _h in piers:
        p = b.piers
        assert p is not None
        pe = np.column_stack([nodes[:-1], nodes[1:]])
        mp = p.mass_polar if p.mass_polar is not None else default_mass_polar(p.mass, p.Iy,
                                                                              p.Iz, p.A)
        K, M = frame_matrices(table.xyz[pe[:, 0]], table.xyz[pe[:, 1]], [1.0, 0.0, 0.0], p.E,
                              p.G, p.A, p.Iy, p.Iz, p.J, p.mass, mp)
        pd = table.element_dofs(pe, six)
        bk.add(pd, K)
        bm.add(pd, M)
    for k, nodes in enumerate(sups):
        if k in on_pier:
            top, h = int(on_pier[k][0][-1]), on_pier[k][1]
            p = b.piers
            assert p is not None
            rigid = RIGID_LINK * p.E * p.A / h
            kb = b.bearing_stiffness if elastic else rigid
            for d in nodes:
                st = table.element_dofs(np.array([[d, top]]), "uz rx")
                for y in b.bearings:
                    w = np.array([[1.0, y]])
                    bk.add(st, spring_blocks(kb, w, w))
                links = ["uy"] + (["ux"] if d in fixed_x.get(k, []) else [])
                for kind in links:
                    bk.add(table.element_dofs(np.array([[d, top]]), kind),
                           spring_blocks(rigid, np.ones((1, 1)), np.ones((1, 1))))
        elif elastic:  # a vertical spring under every bearing: uz + y rx of the section
            st_sup = table.element_dofs(np.array(nodes)[:, None], "uz rx")
            for y in b.bearings:
                w = np.tile([1.0, y], (len(nodes), 1))
                bk.add(st_sup, spring_blocks(b.bearing_stiffness, w,
                                             np.zeros((len(nodes), 0))))
    line = _line_of(table, chains, "uz ry rx", "hermite-z-twist")
    lat = _line_of(table, chains, "uy rz", "hermite-y")
    rows = DofRows(table.dof_node, table.dof_xyz(), tuple(table.kind_names()))
    groups = {"bridge": np.arange(n, dtype=np.int64), "deck": table.dofs("deck")}
    if piers:
        groups["piers"] = table.dofs("piers")
    return Substructure(
        kind="fe", K=bk.tocsr(), M=bm.tocsr(), rows=rows,
        lines={"deck": line, "deck-lateral": lat,
               "deck-twist": _line_of(table, chains, "rx", "linear-z"),
               "deck-axial": _line_of(table, chains, "ux", "linear-z")},
        groups=groups,
        info={"generator": "girder3d", "spans": list(b.spans),
              "deck_nodes": [int(v) for v in np.concatenate([c[0] for c in chains])],
              "piers": [[float(table.xyz[nodes[-1], 0]), h] for nodes, h in piers]},
    )


def distinct(freqs: FloatArray, rel: float = 0.01) -> list[float]:
    """Frequencies more than ``rel`` apart (repeated spans repeat their frequencies)."""
    out: list[float] = []
    for f in np.sort(freqs):
        if not out or f > (1 + rel) * out[-1]:
            out.append(float(f))
    return out


def rayleigh(d: Damping, freqs: FloatArray) -> tuple[float, float]:
    """``(alpha, beta)`` of ``C = alpha M + beta K`` from the case's damping rule."""
    if d.alpha is not None or d.beta is not None:
        return float(d.alpha or 0.0), float(d.beta or 0.0)
    ratio = 0.01 if d.ratio is None else d.ratio
    f_given = d.frequencies or (0.0, 0.0)
    dist = [freqs[0]] if len(freqs) else []
    for f in freqs[1:]:
        if f > 1.01 * dist[-1]:
            dist.append(f)
        if len(dist) == 2:
            break
    if len(dist) < 2:
        dist = [freqs[0], 2 * freqs[0]] if len(freqs) else [1.0, 2.0]
    f1 = f_given[0] if f_given[0] > 0 else dist[0]
    f2 = f_given[1] if f_given[1] > 0 else dist[1]
    w1, w2 = 2 * np.pi * f1, 2 * np.pi * f2
    if np.isclose(w1, w2):
        return ratio * w1, ratio / w1  # the limit of the formula below: the ratio at w1
    return 2 * ratio * w1 * w2 / (w1 + w2), 2 * ratio / (w1 + w2)


def first_modes(K: sp.spmatrix, M: sp.spmatrix, count: int | None = None,
                f_max: float | None = None) -> tuple[FloatArray, FloatArray]:
    """The lowest modes ``(freqs_hz, Phi)`` (mass-normalised), never by a dense solve of a
    large matrix (:func:`ttbs.fem.eigen.lowest_modes`)."""
    from ttbs.fem.eigen import lowest_modes

    return lowest_modes(sp.csr_matrix(K), sp.csr_matrix(M), n_modes=count, f_max=f_max)


def component_frequencies(K: sp.spmatrix, M: sp.spmatrix, per_part: int) -> FloatArray:
    """The lowest ``per_part`` frequencies (Hz) of every independent part of a bridge (simply
    supported spans share no DOF: each is its own eigen-problem), all of them sorted. The cost
    grows with the number of spans, never with the square of the model."""
    from scipy.sparse.csgraph import connected_components

    A = sp.csr_matrix(abs(sp.csr_matrix(K)) + abs(sp.csr_matrix(M)))
    n_parts, label = connected_components(A, directed=False)
    out = []
    if n_parts == 1:
        return first_modes(K, M, count=min(per_part, K.shape[0]))[0]
    K, M = sp.csr_matrix(K), sp.csr_matrix(M)
    order = np.argsort(label, kind="stable")
    bounds = np.searchsorted(label[order], np.arange(n_parts + 1))
    for i in range(n_parts):
        d = np.sort(order[bounds[i]:bounds[i + 1]])
        f, _ = first_modes(K[d][:, d], M[d][:, d], count=min(per_part, len(d)))
        out.append(f)
    return np.sort(np.concatenate(out))


def bridge_substructure(
    b: BeamBridge | MatricesBridge | Girder3DBridge | FrameBridge | CableStayedBridge,
    x_start: float, base_dir: Path | None, lumped: list[tuple], bare: bool = False,
) -> Substructure:
    """The bridge of a case, loaded with the track's lumped masses (``(x, mass)`` or
    ``(x, y, mass)``), damped, maybe modal; ``bare``: as generated or read, nothing else."""
    if isinstance(b, BeamBridge):
        sub = beam_bridge(b, x_start)
        per_part = 3  # f1..f3 of every independent span
    elif isinstance(b, Girder3DBridge):
        sub = girder3d_bridge(b, x_start)
        per_part = 6  # vertical, lateral, torsional modes of every independent span
    elif isinstance(b, FrameBridge):
        from ttbs.model.bridges3d import frame_bridge, read_frame_tables

        def path(p: str) -> Path:
            q = Path(p)
            return q if q.is_absolute() or base_dir is None else base_dir / q

        nodes, elements = read_frame_tables(path(b.nodes), path(b.elements),
                                            [str(s.get("name")) for s in b.sections])
        sub = frame_bridge(nodes, elements, b.sections, b.supports, b.links, b.masses,
                           list(b.deck), ernst=b.ernst)
        sub = _shift_x(sub, x_start)
        per_part = 12
    elif isinstance(b, CableStayedBridge):
        from ttbs.model.bridges3d import cable_stayed_bridge

        try:
            sub = cable_stayed_bridge(x_start=x_start, **b.generator_keys())
        except ValueError as exc:
            raise CaseError("bridge", str(exc)) from None
        per_part = 12
    else:
        assert isinstance(b, MatricesBridge)
        sub = read_matrices(base_dir, b.stiffness, b.mass, b.dofs, list(b.deck), b.damping_file)
        sub = _shift_x(sub, x_start)
        per_part = 12
    if bare:
        return sub
    # the track's lumped masses go on the deck after its elements, the same way for every
    # kind of bridge (so that a bridge exported and read back is the same to the last bit)
    off = sum(len(e[0]) * -e[-1] for e in lumped if e[-1] < 0)  # kg the track takes off
    if off > 0:  # bridge.mass_includes_track: the bridge's mass must hold the track's
        uz = np.array([k == "uz" for k in sub.rows.kind], dtype=float)
        own = float(uz @ (sub.M @ uz))  # the bridge's mass in a rigid vertical motion
        if own <= off:
            raise CaseError("bridge.mass_includes_track", f"the track on the deck "
                            f"({off / 1e3:,.1f} t) weighs more than the whole bridge "
                            f"({own / 1e3:,.1f} t): with mass_includes_track = true the "
                            "bridge's mass must hold the track's and more")
    for entry in lumped:
        if len(entry) == 2:
            sub = sub.add_line_masses(entry[0], entry[1])
        else:
            sub = sub.add_line_masses(entry[0], entry[2], y=entry[1])
    if off > 0 and (sub.M.diagonal() <= 0).any():
        raise CaseError("bridge.mass_includes_track", "taking the track's mass off the deck "
                        "leaves a DOF of the deck without mass: the track's mass comes off "
                        "through the deck's shape functions, rotations included, and this mass "
                        "matrix has too little there (a lumped mass matrix without rotary "
                        "inertia?); take the track off the bridge's mass by hand and give "
                        "mass_includes_track = false")
    if b.modes is not None and b.modes > sub.n:
        raise CaseError("bridge.modes", f"{b.modes} modes asked of a bridge with {sub.n} DOFs")
    freqs_d = component_frequencies(sub.K, sub.M, per_part)
    if len(freqs_d) and freqs_d[0] < 1e-3:  # a mechanism must not feed the damping rule
        raise CaseError("bridge", f"the bridge has a mode at {freqs_d[0]:.3g} Hz: it is a "
                        "mechanism; check its supports (and links)")
    freqs = Phi = None
    if b.modes is not None or b.f_max is not None:
        try:
            freqs, Phi = first_modes(sub.K, sub.M, count=b.modes, f_max=b.f_max)
        except ValueError as exc:
            raise CaseError("bridge.modes" if b.modes is not None else "bridge.f_max",
                            str(exc)) from None
    if sub.C is not None:
        alpha, beta = 0.0, 0.0
        C = sub.C
    else:
        rule = b.damping_rule if isinstance(b, MatricesBridge) else b.damping
        alpha, beta = rayleigh(rule, freqs_d)
        C = sp.csr_matrix(alpha * sub.M + beta * sub.K)
    sub = replace(sub, C=C, frequencies=np.asarray(freqs_d), rayleigh=(alpha, beta))
    if freqs is not None and Phi is not None:
        count = b.modes if b.modes is not None else len(freqs)
        if b.modes is not None and b.modes > sub.n:
            raise CaseError("bridge.modes", f"{b.modes} modes asked of a bridge with {sub.n} "
                            "DOFs")
        if count == 0:
            raise CaseError("bridge.f_max", f"no mode below {b.f_max} Hz")
        sub = modal(sub, Phi[:, :count], freqs[:count])
        sub = replace(sub, frequencies=np.asarray(freqs_d))
    return sub


def _shift_x(sub: Substructure, x_start: float) -> Substructure:
    """A read model whose deck starts at x = 0 of its own axes is placed at ``x_start``."""
    line = sub.lines["deck"]
    assert isinstance(line, Line)
    dx = x_start - line.start
    if dx == 0.0:
        return sub
    xyz = sub.rows.xyz.copy()
    xyz[:, 0] += dx
    rows = DofRows(sub.rows.node, xyz, sub.rows.kind)
    new = Line(line.x0 + dx, line.length, line.dofs, line.basis)
    return replace(sub, rows=rows, lines={**sub.lines, "deck": new})


def export_bridge(case, folder: Path) -> list[Path]:
    """Write the bridge of ``case`` in the ``matrices`` format (``ttbs export-bridge``).

    ``K.mtx`` and ``M.mtx`` are the bare bridge (without the track's lumped masses: a case that
    reads them back with the same track lumps them again), ``C.mtx`` the damping matrix the run
    uses (Rayleigh of the loaded bridge, or the given one), ``dofs.csv`` the DOF table and
    ``bridge.toml`` a ``[bridge]`` table that reads them back (paste it into a case).
    A modal bridge is exported as its physical model (its ``modes`` / ``f_max`` go with the
    case).
    """
    from ttbs.model.structure import build_structure
    from ttbs.model.substructure import write_matrices

    b = case.bridge
    if not case.has_bridge:
        raise CaseError("bridge.model", "the case has no bridge to export")
    full = build_structure(case.with_updates({"bridge.modes": None, "bridge.f_max": None})
                           if (b.modes or b.f_max) else case).bridge
    assert full is not None
    if isinstance(b, MatricesBridge):
        bare = _shift_x(read_matrices(case.base_dir, b.stiffness, b.mass, b.dofs, list(b.deck),
                                      b.damping_file), case.bridge_start)
        deck = list(b.deck)
    else:
        bare = bridge_substructure(b, case.bridge_start, case.base_dir, [], bare=True)
        deck = [int(v) for v in bare.info["deck_nodes"]]  # type: ignore[union-attr]
    # the bare mass is the bridge's as given: whether it holds the track goes with it
    extra = ({} if b.mass_includes_track is None
             else {"mass_includes_track": bool(b.mass_includes_track)})
    return write_matrices(replace(bare, C=full.C), Path(folder), deck=deck,  # type: ignore[arg-type]
                          extra=extra)
