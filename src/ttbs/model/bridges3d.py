"""3D frame bridges: a user's own model from tables, and a cable-stayed bridge generator.

:func:`frame_bridge` assembles a bridge given as tables (nodes, elements, sections, supports,
rigid links, point masses, deck axis; :func:`read_frame_tables` reads the node and element
tables from CSV files). :func:`cable_stayed_bridge` generates a three-span cable-stayed bridge
from a handful of parameters, finds its dead-load state (stay tensions that keep the deck level
at every anchorage) and returns the matrices linearised about that state. Both return a
:class:`~ttbs.model.substructure.Substructure` of kind ``"fe"`` with a ``deck`` line of basis
``"hermite-z-twist"`` (``uz + y rx`` at a point ``y`` from the deck axis). Formats, parameters
and the method: ``docs/bridges3d.md``.

Elements (:mod:`ttbs.fem.frame3d`): ``beam`` a 12-DOF Euler-Bernoulli frame element, ``truss``
a 6-DOF bar, ``cable`` a taut cable (a bar plus the geometric stiffness of its tension, with
Ernst's equivalent modulus if asked). A node with a beam carries ``ux uy uz rx ry rz``, a node
with only trusses and cables ``ux uy uz``.

SI units throughout: m, kg, N, Pa, s.
"""

from __future__ import annotations

import csv
import math
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from ttbs.errors import CaseError
from ttbs.fem import frame3d
from ttbs.fem.assembly import Assembler
from ttbs.fem.lines import Line
from ttbs.fem.mesh import KIND_INDEX, KINDS, DofTable, Mesh, parse_kinds
from ttbs.model.substructure import DofRows, Substructure

__all__ = [
    "ELEMENT_KINDS",
    "cable_stayed_bridge",
    "classify_modes",
    "frame_bridge",
    "read_frame_tables",
]

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]

ELEMENT_KINDS = ("beam", "truss", "cable")
SIX = "ux uy uz rx ry rz"
THREE = "ux uy uz"
_BEAM_KEYS = ("E", "G", "A", "Iy", "Iz", "J", "mass")
_BAR_KEYS = ("E", "A", "mass")
_SECTION_KEYS = {"name", "E", "G", "A", "Iy", "Iz", "J", "mass", "mass_polar", "vecxz"}
_VERTICAL_VECXZ = np.array([1.0, 0.0, 0.0])

NodeRow = tuple[int, float, float, float]
ElementRow = tuple[int, str, int, int, str, float | None]


# =========================================================================== tables


def _where(file: str | None, row: int, rid: object = None) -> str:
    """``"nodes.csv row 3 (id 7): "``: where a bad row is (rows count from 1, header left out)."""
    head = f"{file} row {row}" if file else f"row {row}"
    return head + (f" (id {rid}): " if rid is not None else ": ")


def _check_nodes(nodes: Iterable[Sequence[Any]], key: str = "bridge.nodes",
                 file: str | None = None) -> list[NodeRow]:
    out: list[NodeRow] = []
    seen: dict[int, int] = {}
    for r, row in enumerate(nodes, start=1):
        row = list(row)
        if len(row) != 4:
            raise CaseError(key, _where(file, r) + f"expected 4 columns id,x,y,z, got {len(row)}")
        try:
            nid = _int(row[0])
        except ValueError:
            raise CaseError(key, _where(file, r) + f"id must be an integer, got {row[0]!r}"
                            ) from None
        try:
            x, y, z = (float(v) for v in row[1:])
        except (TypeError, ValueError):
            raise CaseError(key, _where(file, r, nid) + "x, y, z must be numbers") from None
        if not all(math.isfinite(v) for v in (x, y, z)):
            raise CaseError(key, _where(file, r, nid) + "coordinates must be finite")
        if nid < 0:
            raise CaseError(key, _where(file, r, nid) + "node ids must be >= 0")
        if nid in seen:
            raise CaseError(key, _where(file, r, nid) + f"duplicate id (row {seen[nid]} has it)")
        seen[nid] = r
        out.append((nid, x, y, z))
    if not out:
        raise CaseError(key, f"{file or 'the node table'} has no rows")
    return out


def _int(v: Any) -> int:
    if isinstance(v, bool):
        raise ValueError(v)
    if isinstance(v, int | np.integer):
        return int(v)
    if isinstance(v, float | np.floating):
        if float(v).is_integer():
            return int(v)
        raise ValueError(v)
    s = str(v).strip()
    return int(s)


def _tension(v: Any) -> float | None:
    if v is None:
        return None
    if isinstance(v, str):
        if not v.strip():
            return None
        return float(v)
    f = float(v)
    return None if math.isnan(f) else f


def _check_elements(
    elements: Iterable[Sequence[Any]], nodes: list[NodeRow], sections: Iterable[str] | None,
    key: str = "bridge.elements", file: str | None = None,
) -> list[ElementRow]:
    xyz = {n[0]: np.array(n[1:]) for n in nodes}
    names = None if sections is None else set(sections)
    out: list[ElementRow] = []
    seen: dict[int, int] = {}
    for r, row in enumerate(elements, start=1):
        row = list(row)
        if len(row) not in (5, 6):
            raise CaseError(key, _where(file, r) + "expected 5 or 6 columns "
                            f"id,kind,node1,node2,section[,tension], got {len(row)}")
        try:
            eid = _int(row[0])
        except ValueError:
            raise CaseError(key, _where(file, r) + f"id must be an integer, got {row[0]!r}"
                            ) from None
        w = _where(file, r, eid)
        if eid in seen:
            raise CaseError(key, w + f"duplicate id (row {seen[eid]} has it)")
        seen[eid] = r
        kind = str(row[1]).strip().lower()
        if kind not in ELEMENT_KINDS:
            raise CaseError(key, w + f"unknown kind {row[1]!r} (the kinds are "
                            f"{', '.join(ELEMENT_KINDS)})")
        try:
            n1, n2 = _int(row[2]), _int(row[3])
        except ValueError:
            raise CaseError(key, w + "node1 and node2 must be integer node ids") from None
        for n in (n1, n2):
            if n not in xyz:
                raise CaseError(key, w + f"unknown node {n}")
        sec = str(row[4]).strip()
        if names is not None and sec not in names:
            raise CaseError(key, w + f"unknown section {sec!r} (the sections are "
                            f"{', '.join(sorted(names)) or 'none'})")
        try:
            t = _tension(row[5]) if len(row) == 6 else None
        except (TypeError, ValueError):
            raise CaseError(key, w + f"tension must be a number, got {row[5]!r}") from None
        if kind == "cable":
            if t is None:
                raise CaseError(key, w + "a cable needs its tension (N, > 0) in column 6")
            if not (t > 0 and math.isfinite(t)):
                raise CaseError(key, w + f"cable tension must be > 0 (got {t}): a cable in "
                                "compression is an error of the model")
        elif t not in (None, 0.0):
            raise CaseError(key, w + f"a tension is for cables only (a {kind} got {t})")
        p1, p2 = xyz[n1], xyz[n2]
        L = float(np.linalg.norm(p2 - p1))
        if n1 == n2 or L <= 1e-9 * max(1.0, float(np.abs(p1).max() + np.abs(p2).max())):
            raise CaseError(key, w + f"zero length (nodes {n1} and {n2} coincide)")
        out.append((eid, kind, n1, n2, sec, t if kind == "cable" else None))
    if not out:
        raise CaseError(key, f"{file or 'the element table'} has no rows")
    return out


def _read_csv(path: Path, key: str, header: list[str], optional: list[str]) -> list[list[str]]:
    path = Path(path)
    if not path.is_file():
        raise CaseError(key, f"file not found: {path}")
    try:
        with path.open(newline="") as fh:
            rows = [r for r in csv.reader(fh)]
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError(key, f"cannot read {path.name}: {exc}") from None
    rows = [[c.strip() for c in r] for r in rows]
    rows = [r for r in rows if any(r) and not r[0].startswith("#")]
    if not rows:
        raise CaseError(key, f"{path.name} is empty")
    got = [h.lower() for h in rows[0]]
    want = ",".join(header) + "".join(f"[,{o}]" for o in optional)
    if got != header and got != header + optional:
        raise CaseError(key, f"{path.name}: the header must be {want} (got {','.join(rows[0])})")
    width = len(got)
    body = rows[1:]
    for i, r in enumerate(body, start=1):
        if len(r) < width:  # a missing trailing (optional) cell is an empty one
            body[i - 1] = r + [""] * (width - len(r))
        elif len(r) > width:
            raise CaseError(key, f"{path.name} row {i}: {len(r)} columns, the header has {width}")
    return body


def read_frame_tables(
    nodes_csv: str | Path, elements_csv: str | Path, sections: Iterable[str] | None = None,
) -> tuple[list[NodeRow], list[ElementRow]]:
    """Read the node and element tables of a frame bridge from CSV files.

    ``nodes_csv`` has the header ``id,x,y,z`` (m); ``elements_csv`` the header
    ``id,kind,node1,node2,section`` with an optional ``tension`` column (N, cables only).
    Blank lines and lines starting with ``#`` are skipped. With ``sections`` (the section
    names), an element naming another section is an error too.

    Returns ``(nodes, elements)``: rows ``(id, x, y, z)`` and ``(id, kind, node1, node2,
    section, tension or None)``, ready for :func:`frame_bridge`. Every bad row raises
    :class:`~ttbs.errors.CaseError` with the key ``bridge.nodes`` or ``bridge.elements`` and its
    row number (data rows, counted from 1 after the header): a bad number, a duplicate id, an
    unknown node or section, a bad kind, a cable without a positive tension, a tension on
    another kind, a zero-length element.
    """
    nodes_csv, elements_csv = Path(nodes_csv), Path(elements_csv)
    nrows = _read_csv(nodes_csv, "bridge.nodes", ["id", "x", "y", "z"], [])
    nodes = _check_nodes(nrows, "bridge.nodes", nodes_csv.name)
    erows = _read_csv(elements_csv, "bridge.elements",
                      ["id", "kind", "node1", "node2", "section"], ["tension"])
    elements = _check_elements(erows, nodes, sections, "bridge.elements", elements_csv.name)
    return nodes, elements


def _check_sections(sections: Iterable[Mapping[str, Any]],
                    key: str = "bridge.sections") -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for i, s in enumerate(sections):
        k = f"{key}[{i}]"
        if not isinstance(s, Mapping):
            raise CaseError(k, "a section is a table of name, E, G, A, Iy, Iz, J, mass, ...")
        extra = set(s) - _SECTION_KEYS
        if extra:
            raise CaseError(k, f"unknown key(s) {', '.join(sorted(extra))} (the keys are "
                            f"{', '.join(sorted(_SECTION_KEYS))})")
        if "name" not in s:
            raise CaseError(k, "a section needs a name")
        name = str(s["name"])
        if name in out:
            raise CaseError(k, f"duplicate section name {name!r}")
        sec: dict[str, Any] = {"name": name}
        for p in ("E", "G", "A", "Iy", "Iz", "J", "mass", "mass_polar"):
            if p in s and s[p] is not None:
                try:
                    v = float(s[p])
                except (TypeError, ValueError):
                    raise CaseError(f"{k}.{p}", f"must be a number, got {s[p]!r}") from None
                is_mass = p.startswith("mass")
                if not math.isfinite(v) or v < 0 or (v == 0 and not is_mass):
                    raise CaseError(f"{k}.{p}", f"must be {'>= 0' if is_mass else '> 0'} "
                                    f"(got {v})")
                sec[p] = v
        if s.get("vecxz") is not None:
            vec = np.asarray(s["vecxz"], dtype=float).ravel()
            if vec.shape != (3,) or not np.all(np.isfinite(vec)) or np.linalg.norm(vec) == 0:
                raise CaseError(f"{k}.vecxz", "must be a non-zero vector of 3 numbers")
            sec["vecxz"] = vec
        out[name] = sec
    return out


# =========================================================================== the model


@dataclass
class _Frame:
    """A frame model numbered once: nodes (user ids), elements by kind, point masses.

    ``beam``, ``truss``, ``cable`` hold arrays: ``n`` (ne, 2) mesh node indices, ``id`` the
    element ids and the section properties (ne,) (``vecxz`` (ne, 3) for beams).
    """

    mesh: Mesh
    table: DofTable
    ids: IntArray
    xyz: FloatArray
    beam: dict[str, Any]
    truss: dict[str, Any]
    cable: dict[str, Any]
    masses: list[tuple[int, float, FloatArray]]
    deck: IntArray
    groups: dict[str, IntArray] = field(default_factory=dict)

    # ------------------------------------------------------------------ blocks
    def beam_blocks(self) -> tuple[FloatArray, FloatArray, IntArray]:
        b = self.beam
        if len(b["n"]) == 0:
            return np.zeros((0, 12, 12)), np.zeros((0, 12, 12)), np.zeros((0, 12), np.int64)
        p1, p2 = self.xyz[b["n"][:, 0]], self.xyz[b["n"][:, 1]]
        K, M = frame3d.frame_matrices(p1, p2, b["vecxz"], b["E"], b["G"], b["A"], b["Iy"],
                                      b["Iz"], b["J"], b["mass"], b["mass_polar"])
        return K, M, self.table.element_dofs(b["n"], SIX)

    def beam_geometric(self, N: FloatArray) -> FloatArray:
        b = self.beam
        p1, p2 = self.xyz[b["n"][:, 0]], self.xyz[b["n"][:, 1]]
        return frame3d.geometric_stiffness_frame(p1, p2, b["vecxz"], N)

    def bar_blocks(self, which: str, tension: FloatArray | None = None, ernst: bool = False,
                   g: float = 9.81) -> tuple[FloatArray, FloatArray, IntArray]:
        """Truss blocks, or cable blocks with ``tension`` (default: the table's)."""
        b = self.truss if which == "truss" else self.cable
        if len(b["n"]) == 0:
            return np.zeros((0, 6, 6)), np.zeros((0, 6, 6)), np.zeros((0, 6), np.int64)
        p1, p2 = self.xyz[b["n"][:, 0]], self.xyz[b["n"][:, 1]]
        if which == "truss":
            K, M = frame3d.truss_matrices(p1, p2, b["E"], b["A"], b["mass"])
        else:
            T = b["T"] if tension is None else tension
            K, M = frame3d.cable_matrices(p1, p2, b["E"], b["A"], b["mass"], T, ernst=ernst, g=g)
        return K, M, self.table.element_dofs(b["n"], THREE)

    # ------------------------------------------------------------------ assembly
    def full(self, parts: Iterable[tuple[IntArray, FloatArray]]) -> sp.csr_matrix:
        asm = Assembler(self.table.n_full)
        for dofs, blocks in parts:
            if len(dofs):
                asm.add(dofs, blocks)
        return asm.tocsr()

    def point_mass_full(self) -> sp.csr_matrix:
        asm = Assembler(self.table.n_full)
        for node, m, inertia in self.masses:
            d = self.table.full_index[node]
            for k in range(3):
                if m > 0:
                    asm.add([d[k]], [[m]])
                if inertia[k] > 0:
                    asm.add([d[3 + k]], [[inertia[k]]])
        return asm.tocsr()

    def gravity_full(self, blocks: Iterable[tuple[IntArray, FloatArray]], g: float
                     ) -> FloatArray:
        """``-g M_e r_e`` scattered on the full numbering (``r_e``: a unit rigid translation in
        z): the consistent load of the elements' weight; point masses add ``-g m`` on uz."""
        f = np.zeros(self.table.n_full + 1)
        for dofs, M in blocks:
            if len(dofs) == 0:
                continue
            k = M.shape[1]
            r = np.zeros(k)
            r[2::6 if k == 12 else 3] = 1.0  # uz of each end
            np.add.at(f, dofs.ravel(), (-g * (M @ r)).ravel())
        for node, m, _ in self.masses:
            f[self.table.full_index[node, KIND_INDEX["uz"]]] += -g * m
        f[-1] = 0.0  # the slot of GROUND (-1)
        return f[:-1]

    def expand(self, u: FloatArray) -> FloatArray:
        """Free DOFs -> full numbering (slaves included), with a trailing 0 for GROUND."""
        uf = u if self.table.T is None else self.table.T @ u
        return np.concatenate([uf, np.zeros((1,) + uf.shape[1:])])

    def beam_axial(self, u: FloatArray) -> FloatArray:
        """Axial force (N, tension positive) of every beam under the displacement ``u``."""
        b = self.beam
        ue = self.expand(u)[self.table.element_dofs(b["n"], SIX)]
        p1, p2 = self.xyz[b["n"][:, 0]], self.xyz[b["n"][:, 1]]
        T = frame3d.frame_transformation(p1, p2, b["vecxz"])
        ul = np.einsum("nij,nj->ni", T, ue)
        L = np.linalg.norm(p2 - p1, axis=1)
        return b["E"] * b["A"] / L * (ul[:, 6] - ul[:, 0])

    # ------------------------------------------------------------------ result
    def deck_line(self) -> Line:
        t = self.table
        d = self.deck
        x = self.xyz[d, 0]
        keep = np.flatnonzero(np.diff(x) > 1e-9)
        a, b = d[keep], d[keep + 1]
        cols = [KIND_INDEX[k] for k in ("uz", "ry", "rx")]
        dofs = np.hstack([t.index[a][:, cols], t.index[b][:, cols]])
        return Line(x[keep], x[keep + 1] - x[keep], dofs.astype(np.int64), "hermite-z-twist")

    def substructure(self, K_full: sp.csr_matrix, M_full: sp.csr_matrix,
                     info: dict[str, object]) -> Substructure:
        t = self.table
        K, M = t.reduce(K_full), t.reduce(M_full)
        K = sp.csr_matrix(0.5 * (K + K.T))
        M = sp.csr_matrix(0.5 * (M + M.T))
        rows = DofRows(self.ids[t.dof_node], t.dof_xyz(), tuple(t.kind_names()))
        groups = {"bridge": np.arange(t.n, dtype=np.int64)}
        for name in t.node_groups:
            groups[name] = t.dofs(name)
        counts = {"nodes": int(len(self.ids)), "dofs": int(t.n),
                  "elements": {"beam": int(len(self.beam["n"])),
                               "truss": int(len(self.truss["n"])),
                               "cable": int(len(self.cable["n"]))}}
        return Substructure(kind="fe", K=K, M=M, rows=rows, lines={"deck": self.deck_line()},
                            groups=groups, info={**info, **counts,
                                                 "deck_nodes": [int(v) for v in
                                                                self.ids[self.deck]]})


def _build(
    nodes: Iterable[Sequence[Any]],
    elements: Iterable[Sequence[Any]],
    sections: Iterable[Mapping[str, Any]],
    supports: Iterable[Mapping[str, Any]],
    links: Iterable[Mapping[str, Any]],
    masses: Iterable[Mapping[str, Any]],
    deck: Sequence[int],
    node_groups: Mapping[str, Iterable[int]] | None = None,
) -> _Frame:
    """Validate the tables, make and number the mesh (:func:`frame_bridge`)."""
    secs = _check_sections(sections)
    nrows = _check_nodes(nodes)
    erows = _check_elements(elements, nrows, secs.keys())
    ids = np.array([n[0] for n in nrows], dtype=np.int64)
    xyz = np.array([n[1:] for n in nrows], dtype=float)
    at = {int(n): i for i, n in enumerate(ids)}

    # what every element needs of its section, and the node kinds
    has_beam = np.zeros(len(ids), bool)
    has_any = np.zeros(len(ids), bool)
    by_kind: dict[str, list[tuple[int, int, int, dict[str, Any], float | None, int]]] = {
        k: [] for k in ELEMENT_KINDS}
    for r, (eid, kind, n1, n2, sname, t) in enumerate(erows, start=1):
        sec = secs[sname]
        need = _BEAM_KEYS if kind == "beam" else _BAR_KEYS
        miss = [p for p in need if p not in sec]
        if miss:
            raise CaseError("bridge.elements", _where(None, r, eid) + f"section {sname!r} "
                            f"lacks {', '.join(miss)} (a {kind} needs {', '.join(need)})")
        i1, i2 = at[n1], at[n2]
        has_any[[i1, i2]] = True
        if kind == "beam":
            has_beam[[i1, i2]] = True
        by_kind[kind].append((eid, i1, i2, sec, t, r))

    # links: checked, and the kinds of nodes with no element
    link_list = []
    slave_of: dict[int, int] = {}
    for i, lk in enumerate(links):
        k = f"bridge.links[{i}]"
        try:
            mid, sid = _int(lk["master"]), _int(lk["slave"])
        except (KeyError, TypeError, ValueError):
            raise CaseError(k, "a link is {master = node id, slave = node id[, kinds]}") from None
        for nid in (mid, sid):
            if nid not in at:
                raise CaseError(k, f"unknown node {nid}")
        if mid == sid:
            raise CaseError(k, "master and slave are the same node")
        if sid in slave_of:
            raise CaseError(k, f"node {sid} is already the slave of link {slave_of[sid]}")
        slave_of[sid] = i
        kinds = lk.get("kinds")
        try:
            kl = None if kinds is None else [KINDS[j] for j in parse_kinds(kinds)]
        except ValueError as exc:
            raise CaseError(f"{k}.kinds", str(exc)) from None
        link_list.append((i, at[mid], at[sid], kl))
    carry = np.where(has_beam, 6, 3)
    for _i, im, is_, kl in link_list:  # a node with no element takes its kinds from its link
        if not has_any[is_]:
            rot = kl is not None and any(k.startswith("r") for k in kl)
            carry[is_] = 6 if (rot or (kl is None and has_beam[im])) else 3
            has_any[is_] = True
    for j in np.flatnonzero(~has_any):
        raise CaseError("bridge.nodes", f"node {ids[j]} is on no element and is no link slave "
                        "(it would have no stiffness)")

    mesh = Mesh()
    for jn in range(len(ids)):
        mesh.add_nodes(xyz[jn], SIX if carry[jn] == 6 else THREE)
    for i, im, is_, kl in link_list:
        k = f"bridge.links[{i}]"
        skinds = list(KINDS[: carry[is_]]) if kl is None else kl
        bad = [q for q in skinds if KIND_INDEX[q] >= carry[is_]]
        if bad:
            raise CaseError(k, f"the slave {ids[is_]} carries no {' '.join(bad)} (only "
                            f"{' '.join(KINDS[: carry[is_]])})")
        r = xyz[is_] - xyz[im]
        if carry[im] == 3 and (np.linalg.norm(r) > 0 or any(q.startswith("r") for q in skinds)):
            raise CaseError(k, f"the master {ids[im]} carries no rotations (no beam): it can "
                            "only hold the translations of a slave at the same point")
        mesh.rigid_link(int(im), int(is_), " ".join(skinds))
    for i, sup in enumerate(supports):
        k = f"bridge.supports[{i}]"
        try:
            nid = _int(sup["node"])
        except (KeyError, TypeError, ValueError):
            raise CaseError(k, "a support is {node = id, fixed = \"ux uy uz ...\"}") from None
        if nid not in at:
            raise CaseError(k, f"unknown node {nid}")
        try:
            fixed = parse_kinds(sup.get("fixed", SIX))
        except ValueError as exc:
            raise CaseError(f"{k}.fixed", str(exc)) from None
        mesh.fix(at[nid], [KINDS[q] for q in fixed])
    mass_list: list[tuple[int, float, FloatArray]] = []
    for i, pm in enumerate(masses):
        k = f"bridge.masses[{i}]"
        try:
            nid = _int(pm["node"])
            m = float(pm.get("mass", 0.0))
            inertia = np.asarray(pm.get("inertia", (0.0, 0.0, 0.0)), dtype=float).ravel()
        except (KeyError, TypeError, ValueError):
            raise CaseError(k, "a mass is {node = id, mass = kg[, inertia = [Ix, Iy, Iz]]}"
                            ) from None
        if nid not in at:
            raise CaseError(k, f"unknown node {nid}")
        if inertia.shape != (3,) or not np.all(np.isfinite(inertia)) or np.any(inertia < 0):
            raise CaseError(f"{k}.inertia", "must be 3 numbers >= 0 (kg m^2)")
        if not (math.isfinite(m) and m >= 0):
            raise CaseError(f"{k}.mass", f"must be >= 0 (got {m})")
        if np.any(inertia > 0) and carry[at[nid]] == 3:
            raise CaseError(f"{k}.inertia", f"node {nid} carries no rotations (no beam)")
        mass_list.append((at[nid], m, inertia))

    # the deck
    dk = []
    for jd, raw in enumerate(deck):
        k = f"bridge.deck[{jd}]"
        try:
            nid = _int(raw)
        except (TypeError, ValueError):
            raise CaseError(k, f"a deck node is a node id, got {raw!r}") from None
        if nid not in at:
            raise CaseError(k, f"unknown node {nid}")
        if not has_beam[at[nid]]:
            raise CaseError(k, f"node {nid} carries no beam: every deck node must")
        if nid in slave_of:
            raise CaseError(k, f"node {nid} is the slave of link {slave_of[nid]}: a deck node "
                            "must be the master")
        dk.append(at[nid])
    if len(dk) < 2:
        raise CaseError("bridge.deck", "the deck needs at least two nodes")
    dk_arr = np.array(dk, dtype=np.int64)
    x = xyz[dk_arr, 0]
    if np.any(np.diff(x) < -1e-9):
        raise CaseError("bridge.deck", "deck nodes must be in order along x")
    y = xyz[dk_arr, 1]
    if np.ptp(y) > 1e-9 * max(1.0, float(np.abs(x).max())):
        raise CaseError("bridge.deck", "the deck axis must be straight along x (all its nodes at "
                        "one y)")
    joined = {(int(e[1]), int(e[2])) for e in by_kind["beam"]}
    for jd in range(len(dk) - 1):
        if x[jd + 1] - x[jd] > 1e-9 and (dk[jd], dk[jd + 1]) not in joined and (
                dk[jd + 1], dk[jd]) not in joined:
            raise CaseError(f"bridge.deck[{jd + 1}]", f"no beam joins deck nodes {ids[dk[jd]]} "
                            f"and {ids[dk[jd + 1]]}")

    # groups (of nodes; the substructure gives their DOFs)
    mesh.add_to_group("bridge", np.arange(len(ids)))
    mesh.add_to_group("deck", dk_arr)
    for kind, name in (("beam", "beams"), ("truss", "trusses"), ("cable", "cables")):
        nodes_k = sorted({i for e in by_kind[kind] for i in (e[1], e[2])})
        if nodes_k:
            mesh.add_to_group(name, np.array(nodes_k))
    for name, members in (node_groups or {}).items():
        mesh.add_to_group(name, np.array([at[int(n)] for n in members], dtype=np.int64))
    try:
        table = mesh.number()
    except ValueError as exc:
        raise CaseError("bridge.links", str(exc)) from None

    def arrays(kind: str) -> dict[str, Any]:
        es = by_kind[kind]
        d: dict[str, Any] = {"id": np.array([e[0] for e in es], dtype=np.int64),
                             "n": np.array([[e[1], e[2]] for e in es], dtype=np.int64
                                           ).reshape(-1, 2)}
        keys = _BEAM_KEYS if kind == "beam" else _BAR_KEYS
        for p in keys:
            d[p] = np.array([e[3][p] for e in es], dtype=float)
        if kind == "beam":
            d["mass_polar"] = np.array([e[3].get("mass_polar", frame3d.default_mass_polar(
                e[3]["mass"], e[3]["Iy"], e[3]["Iz"], e[3]["A"])) for e in es], dtype=float)
            v = np.zeros((len(es), 3))
            for j, e in enumerate(es):
                ex = xyz[e[2]] - xyz[e[1]]
                ex = ex / np.linalg.norm(ex)
                given = e[3].get("vecxz")
                vv = np.array([0.0, 0.0, 1.0]) if given is None else given
                if np.linalg.norm(np.cross(vv / np.linalg.norm(vv), ex)) < 1e-6:
                    if given is not None:
                        raise CaseError("bridge.elements", _where(None, e[5], e[0]) +
                                        f"vecxz of section {e[3]['name']!r} is parallel to the "
                                        "element")
                    vv = _VERTICAL_VECXZ  # a vertical member: local z' along +x
                v[j] = vv
            d["vecxz"] = v
        if kind == "cable":
            d["T"] = np.array([e[4] for e in es], dtype=float)
        return d

    return _Frame(mesh=mesh, table=table, ids=ids, xyz=xyz, beam=arrays("beam"),
                  truss=arrays("truss"), cable=arrays("cable"), masses=mass_list,
                  deck=dk_arr)


# =========================================================================== frame bridge


def frame_bridge(
    nodes: Iterable[Sequence[Any]],
    elements: Iterable[Sequence[Any]],
    sections: Iterable[Mapping[str, Any]],
    supports: Iterable[Mapping[str, Any]] = (),
    links: Iterable[Mapping[str, Any]] = (),
    masses: Iterable[Mapping[str, Any]] = (),
    deck: Sequence[int] = (),
    ernst: bool = False,
    g: float = 9.81,
) -> Substructure:
    """A bridge given as tables: the user's own 3D frame model (``docs/bridges3d.md``).

    Parameters
    ----------
    nodes
        Rows ``(id, x, y, z)``: integer id >= 0, coordinates (m).
    elements
        Rows ``(id, kind, node1, node2, section[, tension])``: ``kind`` one of ``beam``,
        ``truss``, ``cable``; ``tension`` (N, > 0) for cables only, whose stiffness includes its
        geometric stiffness.
    sections
        Dicts ``{name, E, G, A, Iy, Iz, J, mass, mass_polar, vecxz}`` (Pa, m^2, m^4, kg/m,
        kg m^2/m); trusses and cables need ``E, A, mass`` only. ``Iy`` is about the local
        ``y'`` (with the default ``vecxz = [0, 0, 1]`` of a member along x: vertical bending),
        ``Iz`` about ``z'`` (lateral). ``mass_polar`` defaults to ``mass (Iy + Iz) / A`` (a
        homogeneous section). Without ``vecxz`` a vertical member takes ``[1, 0, 0]`` (its
        ``Iy`` bends it in the x-z plane).
    supports
        ``[{node, fixed: "ux uy uz rx"}]``: the DOFs held at zero (default all six).
    links
        ``[{master, slave[, kinds]}]``: rigid links ``u_s = u_m + theta_m x r``
        (:meth:`~ttbs.fem.mesh.Mesh.rigid_link`); ``kinds`` (default: every DOF the slave
        carries) makes a partial link (a bearing: ``"uy uz"``).
    masses
        ``[{node, mass[, inertia: [Ix, Iy, Iz]]}]``: point masses (kg) and rotary inertias
        (kg m^2, on ``rx ry rz``).
    deck
        Node ids of the deck axis in order along x, each on a beam, at one y; consecutive ones
        joined by a beam (two at the same x start a new segment of the line).
    ernst
        Cables with Ernst's equivalent modulus (sag) instead of ``E``.

    Returns
    -------
    Substructure
        ``kind="fe"``, ``K`` (elastic plus the cables' geometric stiffness), ``M`` (consistent),
        ``C=None``; ``rows.node`` are the user's ids; line ``deck`` (``hermite-z-twist``:
        ``uz + y rx`` with ``y`` measured from the deck axis, at ``info["deck_y"]``); groups
        ``bridge``, ``deck``, ``beams``, ``trusses``, ``cables`` (DOFs of the nodes of each kind
        of element; a group is absent when there is no such element).
    """
    nodes, elements = list(nodes), list(elements)  # read twice: the model and its tables
    supports, links = list(supports), list(links)
    fr = _build(nodes, elements, sections, supports, links, masses, deck)
    Kb, Mb, db = fr.beam_blocks()
    Kt, Mt, dt = fr.bar_blocks("truss")
    Kc, Mc, dc = fr.bar_blocks("cable", ernst=ernst, g=g)
    K = fr.full([(db, Kb), (dt, Kt), (dc, Kc)])
    M = fr.full([(db, Mb), (dt, Mt), (dc, Mc)]) + fr.point_mass_full()
    info: dict[str, object] = {"generator": "frame",
                               "deck_y": float(fr.xyz[fr.deck[0], 1]),
                               "cable_tensions": fr.cable["T"].copy(),
                               # what ttbs show-model draws (as the generator's are kept)
                               "tables": {"nodes": [tuple(r) for r in nodes],
                                          "elements": [tuple(e) for e in elements],
                                          "supports": [dict(sp) for sp in supports],
                                          "links": [dict(lk) for lk in links],
                                          "deck": list(deck)}}
    return fr.substructure(K, M, info)


# =========================================================================== modes


def _lowest_modes(K: sp.spmatrix, M: sp.spmatrix, count: int) -> tuple[FloatArray, FloatArray]:
    """The lowest ``count`` modes ``(f_hz, Phi)``, mass-normalised; sparse (shift-invert)."""
    try:
        from ttbs.fem.eigen import lowest_modes
    except ImportError:  # until ttbs.fem.eigen is everywhere
        pass
    else:
        return lowest_modes(sp.csr_matrix(K), sp.csr_matrix(M), n_modes=count)
    w2, Phi = spla.eigsh(sp.csc_matrix(K), k=count, M=sp.csc_matrix(M), sigma=0.0, which="LM")
    order = np.argsort(w2)
    w2, Phi = w2[order], Phi[:, order]
    return np.sqrt(np.abs(w2)) / (2 * np.pi), Phi


def classify_modes(sub: Substructure, Phi: FloatArray) -> list[str]:
    """What each mode (a column of ``Phi``) mostly is, by where its kinetic energy lies:
    ``"vertical"`` (deck ``uz``, ``ry``), ``"lateral"`` (deck ``uy``, ``rz``), ``"torsion"``
    (deck ``rx``), ``"longitudinal"`` (deck ``ux``) or ``"other"`` (towers, cables, piers)."""
    MP = sub.M @ Phi
    e = Phi * MP  # energy share of every DOF (they sum to phi^T M phi)
    deck = np.zeros(sub.n, bool)
    deck[sub.groups["deck"]] = True
    kind = np.array(sub.rows.kind)
    cats = {"vertical": ("uz", "ry"), "lateral": ("uy", "rz"), "torsion": ("rx",),
            "longitudinal": ("ux",)}
    shares = [e[deck & np.isin(kind, ks)].sum(axis=0) for ks in cats.values()]
    shares.append(e[~deck].sum(axis=0))
    names = [*cats, "other"]
    S = np.vstack(shares)
    return [names[int(i)] for i in np.argmax(S, axis=0)]


# =========================================================================== cable-stayed

DECK_COMPOSITE: dict[str, Any] = {
    "E": 210e9, "G": 81e9, "A": 1.25, "Iy": 0.9, "Iz": 70.0, "J": 0.03,
    "mass": 17500.0, "mass_polar": 1.0e6,
}
"""Composite twin-girder deck, steel-equivalent (module docstring of
:func:`cable_stayed_bridge`)."""

TOWER_CONCRETE: dict[str, Any] = {
    "E": 37e9, "G": 15.4e9, "A": 16.6, "Iy": 98.0, "Iz": 55.0, "J": 104.0,
    "mass": 41600.0, "mass_polar": 3.8e5,
}
"""Hollow concrete tower leg 7 m (along x) x 5 m, walls 0.8 m, C50/60."""

CROSSBEAM_CONCRETE: dict[str, Any] = {
    "E": 37e9, "G": 15.4e9, "A": 9.4, "Iy": 27.0, "Iz": 19.0, "J": 30.0,
    "mass": 23500.0, "mass_polar": 1.15e5,
}
"""Hollow concrete crossbeam 5 m deep x 4 m wide, walls 0.6 m."""

STAY_STRAND: dict[str, Any] = {"E": 195e9, "stress": 600e6, "density": 9500.0}
"""Parallel-strand stays sized to a dead-load stress, effective density with sheathing."""


def _merge(default: Mapping[str, Any], given: Mapping[str, Any] | None) -> dict[str, Any]:
    out = dict(default)
    out.update(dict(given or {}))
    return out


def _subdivide(keys: Sequence[float], n_e: int, ref: float) -> FloatArray:
    """Points: the sorted ``keys`` and ``max(1, round(n_e * gap / ref))`` equal elements in
    every gap between them."""
    k = np.unique(np.round(np.asarray(keys, dtype=float), 9))
    pts = [k[:1]]
    for a, b in zip(k[:-1], k[1:], strict=True):
        n = max(1, int(round(n_e * (b - a) / ref)))
        pts.append(np.linspace(a, b, n + 1)[1:])
    return np.concatenate(pts)


def cable_stayed_bridge(
    main_span: float = 400.0,
    side_span: float = 180.0,
    tower_height: float = 100.0,
    tower_shape: str = "H",
    stays_per_plane: int = 20,
    arrangement: str = "semi-fan",
    deck_section: Mapping[str, Any] | None = None,
    cable_section: Mapping[str, Any] | None = None,
    tower_section: Mapping[str, Any] | None = None,
    crossbeam_section: Mapping[str, Any] | None = None,
    deck_width: float = 20.0,
    superimposed_mass: float = 3000.0,
    superimposed_polar: float | None = None,
    first_stay: float = 20.0,
    anchor_spacing: float = 2.5,
    pier_height: float = 40.0,
    bearing_depth: float = 3.0,
    tower_bearing: str = "vertical",
    auxiliary_piers: Sequence[float] = (),
    anchor_pier: bool = True,
    elements_between_anchorages: int = 2,
    ernst: bool = True,
    deck_geometric: bool = True,
    x_start: float = 0.0,
    g: float = 9.81,
) -> Substructure:
    """A three-span cable-stayed bridge in its dead-load state (``docs/bridges3d.md``).

    Layout: the deck is a spine of frame elements along ``y = 0`` (at ``z = 0``, from
    ``x_start`` to ``x_start + 2 side_span + main_span``), with rigid arms to the stay
    anchorages at ``y = +-deck_width/2`` (one cable plane each side; ``tower_shape="single"``:
    one central plane, anchorages on the spine). Two towers of frame elements stand on
    foundations ``pier_height`` below the deck (fixed) and rise ``tower_height`` above it:

    - ``"H"``: two vertical legs in the cable planes, a lower crossbeam ``bearing_depth``
      below the deck (the deck bears on it) and an upper crossbeam 4 m below the lowest stay
      anchorage (at the top for a fan);
    - ``"A"``: legs inclined in the y-z plane from feet wide enough to clear the deck edges by
      2 m, joining 4 m below the lowest anchorage, and one mast above them carrying the
      anchorages of both planes (the planes are inclined); a lower crossbeam as for ``"H"``;
    - ``"single"``: one vertical leg on the axis, a central plane of stays anchored on the
      spine (give a torsionally stiff deck section: the stays hold no torsion).

    Each tower carries ``stays_per_plane`` stays in each plane, half on each side. On the deck
    the first anchorage is ``first_stay`` from the tower and the rest are evenly spaced: in the
    main span up to half a spacing from midspan; in a side span up to the end pier, where the
    outermost stay (the anchor stay) is anchored (``anchor_pier=True``; ``False``: half a
    spacing from the pier, and the towers are left unbalanced). On the tower (semi-fan) the
    anchorages are ``anchor_spacing`` apart, the highest 2 m below the top, the longest stay
    highest; a fan takes every stay to the top node. The deck bears on the end piers (``uy uz
    rx`` held), on the ``auxiliary_piers`` (distances from each end, in both side spans) and
    on the towers: ``tower_bearing="vertical"`` links its ``uy uz rx`` to the crossbeam (and
    ``ux`` at the first tower: the fixed point), ``"lateral"`` only ``uy`` (and ``ux`` at the
    first tower): a floating deck. Between consecutive anchorages (and supports) the deck has
    ``elements_between_anchorages`` elements; tower segments get as many per the deck's stay
    spacing; each stay is one cable element.

    Dead-load state (the zero-displacement method): the weight of the deck (section mass plus
    ``superimposed_mass``), towers, crossbeams and stays (half of each stay's weight at each of
    its ends), ``g`` = 9.81 m/s^2, acts on the structure without its stays, the stays being
    unknown pairs of forces ``T_i`` along their chords. One condition per stay: the deck does
    not move vertically at its anchorage. The influence matrix (anchorage deflections of unit
    stay forces) comes from one factorization of the stay-less stiffness and one block solve;
    sized stays (``cable_section`` with ``stress``) weigh ``density T_i / stress`` a metre,
    which keeps the system linear in ``T``. The anchor stays (``anchor_pier``: the outermost
    back stays, anchored at the end piers where the deck cannot move) keep their tower
    anchorages from moving along x instead. A stay in compression is a ``ValueError``. Then every
    frame element's axial force follows from the same displacements.

    Dynamic matrices: ``K`` = the elastic stiffness (stays with Ernst's modulus if ``ernst``)
    + the stays' geometric stiffness from ``T_i`` + the towers' and crossbeams' (and, with
    ``deck_geometric``, the deck's) geometric stiffness from their dead-load axial forces
    (:func:`~ttbs.fem.frame3d.geometric_stiffness_frame`). ``M`` consistent. ``C`` is None.

    Parameters (defaults: a 400 m composite cable-stayed bridge)
    ------------------------------------------------------------
    main_span, side_span, tower_height, pier_height, first_stay, anchor_spacing, deck_width,
    bearing_depth: m. ``tower_height / main_span = 0.25`` and ``side_span / main_span = 0.45``
    lie in the usual ranges (tower height above deck about 0.2 to 0.25 of the main span, side
    spans about 0.4 to 0.45 of it: Gimsing and Georgakis, *Cable Supported Bridges: Concept
    and Design*, 3rd ed., Wiley 2012, ch. 4; Walther et al., *Cable Stayed Bridges*, 2nd ed.,
    Thomas Telford 1999, ch. 2). Ten stays a side at about 17-19 m on the deck: the spacing of
    stays on composite and steel decks (Walther et al., ch. 2; Gimsing and Georgakis, ch. 4).

    deck_section: dict of :func:`frame_bridge`'s section keys; the default
    :data:`DECK_COMPOSITE` is an estimate for a composite twin-girder deck (two 2.5 m steel
    plate girders at the cable planes, a 0.25 m concrete slab 22 m wide, E_c = 35 GPa,
    n = 6): ``A`` 1.25 m^2, ``Iy`` 0.9 m^4, ``Iz`` 70 m^4 (steel-equivalent), ``J`` 0.03 m^4
    (an open section: the two cable planes carry the torsion), mass 17.5 t/m (slab 13.75 t/m,
    steel 3.8 t/m), ``mass_polar`` 1.0e6 kg m^2/m. Given keys replace the defaults one by one.

    cable_section: ``{E, A, mass}`` (uniform stays) or ``{E, stress, density}``: stays sized to
    the dead-load stress ``stress`` (Pa), ``A_i = T_i / stress``, ``mass_i = density A_i``.
    Default :data:`STAY_STRAND`: ``E`` = 195 GPa (seven-wire strand, EN 10138-3), 600 MPa
    (about 0.32 f_u of 1860 MPa strand, leaving room for live load under the usual service
    limit of 0.45 f_u: fib Bulletin 30, *Acceptance of stay cable systems using prestressing
    steels*, 2005; PTI DC45.1), effective density 9500 kg/m^3 (steel 7850 times about 1.2
    for wax, sheaths and the outer pipe: an assumption).

    tower_section, crossbeam_section: :data:`TOWER_CONCRETE` (hollow leg 7 m x 5 m, walls
    0.8 m, C50/60 with E_cm = 37 GPa from EN 1992-1-1 Table 3.1, G = E / 2.4) and
    :data:`CROSSBEAM_CONCRETE`. For the legs ``Iy`` is the longitudinal bending (x-z plane),
    ``Iz`` the lateral.

    superimposed_mass: kg/m on the deck (surfacing, parapets, ducts; leave out what the track
    model adds), with ``superimposed_polar`` (kg m^2/m, default ``superimposed_mass
    deck_width^2 / 12``).

    Returns
    -------
    Substructure
        As :func:`frame_bridge`, with groups ``towers``, ``crossbeams``, ``cables`` (the DOFs of
        the stays' tower anchorages) and ``info``: ``tensions`` (N, one a stay), ``stays``
        (tower, side, plane, deck x, tower z of each), ``stay_areas`` (m^2),
        ``deck_deflection`` (max ``|uz|`` of the deck in the dead-load state, m) and its limit
        ``main_span / 5000``, ``anchorage_residual`` (max ``|uz|`` at the anchorages),
        ``tower_top_ux`` (m), ``tower_axial_min``, ``deck_axial_min`` (most compressive N),
        ``nodes``, ``elements``, ``dofs``, ``tables`` (the frame tables of the model).
    """
    if tower_shape not in ("H", "A", "single"):
        raise ValueError(f"tower_shape must be 'H', 'A' or 'single', got {tower_shape!r}")
    if arrangement not in ("semi-fan", "fan"):
        raise ValueError(f"arrangement must be 'semi-fan' or 'fan', got {arrangement!r}")
    if tower_bearing not in ("vertical", "lateral"):
        raise ValueError(f"tower_bearing must be 'vertical' or 'lateral', got {tower_bearing!r}")
    if stays_per_plane < 2 or stays_per_plane % 2:
        raise ValueError(f"stays_per_plane must be even and >= 2 (half on each side of a "
                         f"tower), got {stays_per_plane}")
    if elements_between_anchorages < 1:
        raise ValueError("elements_between_anchorages must be >= 1")
    for name, v in (("main_span", main_span), ("side_span", side_span),
                    ("tower_height", tower_height), ("deck_width", deck_width),
                    ("first_stay", first_stay), ("anchor_spacing", anchor_spacing),
                    ("pier_height", pier_height), ("bearing_depth", bearing_depth)):
        if not v > 0:
            raise ValueError(f"{name} must be > 0, got {v}")
    ns = stays_per_plane // 2
    if first_stay >= min(main_span / 2, side_span):
        raise ValueError("first_stay must be shorter than half the main span and the side span")
    s_main = (main_span / 2 - first_stay) / (ns - 0.5)
    s_side = ((side_span - first_stay) / (ns - 1) if anchor_pier and ns > 1
              else (side_span - first_stay) / (ns - 0.5))
    z_low = tower_height - 2.0 - (ns - 1) * anchor_spacing
    if arrangement == "semi-fan" and z_low < 5.0 + 4.0:
        raise ValueError("the anchorage zone (stays_per_plane / 2 levels anchor_spacing apart) "
                         "does not fit on the tower above the deck")

    deck_sec = _merge(DECK_COMPOSITE, deck_section)
    deck_sec["mass"] = deck_sec["mass"] + superimposed_mass
    sdl_polar = (superimposed_mass * deck_width**2 / 12 if superimposed_polar is None
                 else superimposed_polar)
    deck_sec["mass_polar"] = deck_sec.get("mass_polar", DECK_COMPOSITE["mass_polar"]) + sdl_polar
    cab = _merge(STAY_STRAND, cable_section) if cable_section is None or (
        "A" not in cable_section) else dict(cable_section)
    sized = "A" not in cab
    if sized and not {"E", "stress", "density"} <= set(cab):
        raise ValueError("cable_section needs E, A, mass (uniform stays) or E, stress, density")
    if not sized and not {"E", "A", "mass"} <= set(cab):
        raise ValueError("cable_section needs E, A, mass (uniform stays) or E, stress, density")
    tower_sec = _merge(TOWER_CONCRETE, tower_section)
    tower_sec["vecxz"] = [1.0, 0.0, 0.0]
    cb_sec = _merge(CROSSBEAM_CONCRETE, crossbeam_section)
    cb_sec["vecxz"] = [0.0, 0.0, 1.0]

    total = 2 * side_span + main_span
    x_t = [x_start + side_span, x_start + side_span + main_span]
    half = deck_width / 2
    planes = [0.0] if tower_shape == "single" else [half, -half]

    # ----------------------------------------------------------- deck anchorages and keys
    stays = []  # (tower, side, plane y, x deck, level index)
    for t, xt in enumerate(x_t):
        for side, s, sgn in (("main", s_main, +1 if t == 0 else -1),
                             ("back", s_side, -1 if t == 0 else +1)):
            for k in range(ns):
                for py in planes:
                    stays.append((t, side, py, xt + sgn * (first_stay + k * s), k))
    piers = [x_start, x_start + total]
    for a in auxiliary_piers:
        if not 0 < a < side_span:
            raise ValueError(f"auxiliary pier at {a} m from the end is not in a side span")
        piers += [x_start + a, x_start + total - a]
    anchor_stay = [anchor_pier and side == "back" and k == ns - 1 and ns > 1
                   for (_t, side, _py, _xa, k) in stays]
    xs_anchor = sorted({round(s[3], 9) for s in stays})
    for p in piers[2:]:
        if any(abs(p - xa) < 1e-6 for xa in xs_anchor):
            raise ValueError(f"an auxiliary pier at x = {p} coincides with a stay anchorage")
    keys = [*xs_anchor, *piers, *x_t, x_start + side_span + main_span / 2]
    n_e = elements_between_anchorages
    xd = _subdivide(keys, n_e, s_main)

    nodes: list[tuple[int, float, float, float]] = []
    elements: list[tuple[int, str, int, int, str, float | None]] = []
    supports: list[dict[str, Any]] = []
    links: list[dict[str, Any]] = []
    groups: dict[str, list[int]] = {"towers": [], "crossbeams": []}

    def node(x: float, y: float, z: float) -> int:
        nodes.append((len(nodes) + 1, float(x), float(y), float(z)))
        return len(nodes)

    def beam(a: int, b: int, sec: str) -> None:
        elements.append((len(elements) + 1, "beam", a, b, sec, None))

    deck_ids = [node(x, 0.0, 0.0) for x in xd]
    for a, b in zip(deck_ids[:-1], deck_ids[1:], strict=True):
        beam(a, b, "deck")
    deck_at = {round(x, 6): i for x, i in zip(xd, deck_ids, strict=True)}

    def deck_node(x: float) -> int:
        return deck_at[round(x, 6)]

    for p in piers:
        supports.append({"node": deck_node(p), "fixed": "uy uz rx"})

    # ----------------------------------------------------------- towers
    z_base = -pier_height
    z_anchor = ([tower_height] * ns if arrangement == "fan" else
                [z_low + k * anchor_spacing for k in range(ns)])  # stay k (k = 0 nearest)
    z_cb_up = tower_height if arrangement == "fan" else z_low - 4.0
    tower_anchor: dict[tuple[int, float, int], int] = {}  # (tower, plane y, k) -> node

    def column(xt: float, y0: float, y1: float, zs: Sequence[float], t: int) -> dict[float, int]:
        """Nodes of a leg from (y0, zs[0]) to (y1, zs[-1]) through the key levels ``zs``,
        subdivided; returns level -> node."""
        zz = _subdivide(zs, n_e, s_main)
        z0, z1 = zz[0], zz[-1]
        ids = []
        for z in zz:
            y = y0 + (y1 - y0) * (z - z0) / (z1 - z0)
            ids.append(node(xt, y, z))
        for a, b in zip(ids[:-1], ids[1:], strict=True):
            beam(a, b, "tower")
        groups["towers"].extend(ids)
        return {round(z, 6): i for z, i in zip(zz, ids, strict=True)}

    def crossbeam(a: int, b: int, mid_xyz: tuple[float, float, float]) -> int:
        """A crossbeam from node a to node b through a middle node; returns the middle."""
        pa, pb = nodes[a - 1][1:], nodes[b - 1][1:]
        width = abs(pb[1] - pa[1])
        n = max(2, 2 * int(round(n_e * width / 2 / s_main)))
        ids = [a]
        for j in range(1, n):
            f = j / n
            ids.append(node(*(pa[i] + f * (pb[i] - pa[i]) for i in range(3))))
        ids.append(b)
        for u, v in zip(ids[:-1], ids[1:], strict=True):
            beam(u, v, "crossbeam")
        groups["crossbeams"].extend(ids[1:-1])
        mid = ids[n // 2]
        assert np.allclose(nodes[mid - 1][1:], mid_xyz)
        return mid

    levels = sorted({*z_anchor, tower_height})
    bearing_nodes = []
    for t, xt in enumerate(x_t):
        zb = -bearing_depth
        if tower_shape == "H":
            legs = {}
            for py in planes:
                lv = column(xt, py, py, [z_base, zb, z_cb_up, *levels], t)
                legs[py] = lv
                supports.append({"node": lv[round(z_base, 6)], "fixed": SIX})
                for k in range(ns):
                    tower_anchor[(t, py, k)] = lv[round(z_anchor[k], 6)]
            a, b = legs[half][round(zb, 6)], legs[-half][round(zb, 6)]
            bearing_nodes.append(crossbeam(a, b, (xt, 0.0, zb)))
            a, b = legs[half][round(z_cb_up, 6)], legs[-half][round(z_cb_up, 6)]
            crossbeam(a, b, (xt, 0.0, z_cb_up))
        elif tower_shape == "A":
            z_apex = z_cb_up
            clear = half + 2.0
            y_foot = clear * (z_apex - z_base) / z_apex
            y_b = y_foot * (z_apex - zb) / (z_apex - z_base)
            legs = {}
            for sgn in (+1, -1):
                lv = column(xt, sgn * y_foot, 0.0, [z_base, zb, z_apex], t)
                legs[sgn] = lv
                supports.append({"node": lv[round(z_base, 6)], "fixed": SIX})
            apex_l, apex_r = legs[+1][round(z_apex, 6)], legs[-1][round(z_apex, 6)]
            # the two legs meet at one apex node: the right leg's apex follows the left's
            links.append({"master": apex_l, "slave": apex_r})
            mast = column(xt, 0.0, 0.0, [z_apex, *levels], t)
            links.append({"master": apex_l, "slave": mast[round(z_apex, 6)]})
            for py in planes:
                for k in range(ns):
                    tower_anchor[(t, py, k)] = mast[round(z_anchor[k], 6)]
            a, b = legs[+1][round(zb, 6)], legs[-1][round(zb, 6)]
            assert abs(nodes[a - 1][2] - y_b) < 1e-6
            bearing_nodes.append(crossbeam(a, b, (xt, 0.0, zb)))
        else:  # single
            lv = column(xt, 0.0, 0.0, [z_base, zb, *levels], t)
            supports.append({"node": lv[round(z_base, 6)], "fixed": SIX})
            for k in range(ns):
                tower_anchor[(t, 0.0, k)] = lv[round(z_anchor[k], 6)]
            bearing_nodes.append(lv[round(zb, 6)])
    for t, (xt, bn) in enumerate(zip(x_t, bearing_nodes, strict=True)):
        kinds = "uy uz rx" if tower_bearing == "vertical" else "uy"
        links.append({"master": deck_node(xt), "slave": bn,
                      "kinds": ("ux " + kinds) if t == 0 else kinds})

    # ----------------------------------------------------------- stays
    stay_rows = []
    for i, (t, _side, py, xa, k) in enumerate(stays):
        dn = deck_node(xa)
        if py == 0.0:
            an = dn
        else:
            an = node(xa, py, 0.0)
            links.append({"master": dn, "slave": an, "kinds": THREE})
        tn = tower_anchor[(t, py, k)]
        elements.append((len(elements) + 1, "cable", an, tn, f"stay{i}", 1.0))
        stay_rows.append((an, tn))
    deck_list = list(deck_ids)
    sections: list[dict[str, Any]] = [
        {"name": "deck", **deck_sec}, {"name": "tower", **tower_sec},
        {"name": "crossbeam", **cb_sec},
        *({"name": f"stay{i}", "E": cab["E"], "A": 1.0, "mass": 1.0} for i in range(len(stays))),
    ]
    fr = _build(nodes, elements, sections, supports, links, (), deck_list,
                node_groups={"towers": groups["towers"], "crossbeams": groups["crossbeams"]})

    # ----------------------------------------------------------- dead load
    tab = fr.table
    at = {int(n): i for i, n in enumerate(fr.ids)}
    an_idx = np.array([at[a] for a, _ in stay_rows])
    tn_idx = np.array([at[b] for _, b in stay_rows])
    pa, pb = fr.xyz[an_idx], fr.xyz[tn_idx]
    L = np.linalg.norm(pb - pa, axis=1)
    e = (pb - pa) / L[:, None]
    Kb, Mb, db = fr.beam_blocks()
    K0 = tab.reduce(fr.full([(db, Kb)]))
    f0 = tab.reduce_vector(fr.gravity_full([(db, Mb)], g))
    n_st = len(stays)
    F = np.zeros((tab.n_full, n_st))  # unit stay forces
    G = np.zeros((tab.n_full, n_st))  # the weight of a stay of 1 kg/m, half at each end
    cols = np.arange(n_st)
    # a force on a held DOF (GROUND = -1) goes into the support: these plain arrays have no
    # extended slot, so those entries are left out rather than written into the last DOF
    for c in range(3):
        ia, ib = tab.full_index[an_idx, c], tab.full_index[tn_idx, c]
        ka, kb = ia >= 0, ib >= 0
        F[ia[ka], cols[ka]] += e[ka, c]
        F[ib[kb], cols[kb]] -= e[kb, c]
    ia, ib = tab.full_index[an_idx, 2], tab.full_index[tn_idx, 2]
    ka, kb = ia >= 0, ib >= 0
    G[ia[ka], cols[ka]] += (-g * L / 2)[ka] if np.ndim(L) else -g * L / 2
    G[ib[kb], cols[kb]] += (-g * L / 2)[kb] if np.ndim(L) else -g * L / 2
    rhs = np.column_stack([f0, tab.reduce_vector(F), tab.reduce_vector(G)])
    lu = spla.splu(sp.csc_matrix(K0))
    U = lu.solve(rhs)
    Uf = fr.expand(U)
    # one condition a stay: its deck anchorage does not move vertically; an anchor stay (at
    # an end pier, where the deck cannot move) keeps its tower anchorage from moving along x
    cond = np.where(anchor_stay, tab.full_index[tn_idx, 0], tab.full_index[an_idx, 2])
    uc = Uf[cond]  # (n_st, 1 + 2 n_st)
    a0, A, B = uc[:, 0], uc[:, 1:1 + n_st], uc[:, 1 + n_st:]
    # least squares: the anchor stays of the two planes of an A tower share a tower node (two
    # equal rows); the minimum-norm solution shares the force equally between them. Sized
    # stays weigh density T / stress a metre, which keeps the system linear in T.
    if sized:
        T = np.linalg.lstsq(A + B * (cab["density"] / cab["stress"]), -a0, rcond=1e-12)[0]
        mass = cab["density"] * T / cab["stress"]
    else:
        mass = np.full(n_st, float(cab["mass"]))
        T = np.linalg.lstsq(A, -(a0 + B @ mass), rcond=1e-12)[0]
    bad = np.flatnonzero(T <= 0)
    if len(bad):
        i = int(bad[0])
        t, side, py, xa, k = stays[i]
        raise ValueError(
            f"the dead-load state needs stay {i} (tower {t + 1}, {side} span, plane y = {py:g},"
            f" deck x = {xa:.2f} m) in compression (T = {T[i]:.4g} N): {len(bad)} stay(s) "
            "cannot hold the deck level; change the layout (first_stay, spans, supports)")
    area = T / cab["stress"] if sized else np.full(n_st, float(cab["A"]))
    u = U[:, 0] + U[:, 1:1 + n_st] @ T + U[:, 1 + n_st:] @ mass
    uf = fr.expand(u)
    residual = float(np.abs(uf[cond]).max())
    if residual > 1e-6 * max(float(np.abs(uf).max()), 1e-3):
        raise ValueError(f"the dead-load conditions cannot all hold (residual {residual:.3g} m):"
                         " two stays share one condition; change the layout")
    deck_uz = uf[tab.full_index[fr.deck, 2]]
    deflection = float(np.abs(deck_uz).max())
    limit = main_span / 5000
    if deflection > limit:
        warnings.warn(f"cable-stayed bridge: the dead-load deck deflection {deflection:.4g} m "
                      f"exceeds main_span / 5000 = {limit:.4g} m (refine the mesh or stiffen the"
                      " deck)", stacklevel=2)
    N = fr.beam_axial(u)
    is_deck = np.isin(fr.beam["n"][:, 0], fr.deck) & np.isin(fr.beam["n"][:, 1], fr.deck)
    top = [i for i in range(len(fr.ids)) if abs(fr.xyz[i, 2] - tower_height) < 1e-9]
    tower_top_ux = float(np.max(np.abs(uf[tab.full_index[top, 0]])))

    # ----------------------------------------------------------- dynamic matrices
    fr.cable["A"] = area
    fr.cable["mass"] = mass
    fr.cable["T"] = T
    Kc, Mc, dc = fr.bar_blocks("cable", T, ernst=ernst, g=g)
    Ng = np.where(is_deck & (not deck_geometric), 0.0, N)
    Kg = fr.beam_geometric(Ng)
    K = fr.full([(db, Kb), (dc, Kc), (db, Kg)])
    M = fr.full([(db, Mb), (dc, Mc)])
    sections_out = sections[:3] + [
        {"name": f"stay{i}", "E": cab["E"], "A": float(area[i]), "mass": float(mass[i])}
        for i in range(n_st)]
    elements_out = [r if r[1] != "cable" else (*r[:5], float(T[int(r[4][4:])]))
                    for r in elements]
    info: dict[str, object] = {
        "generator": "cable_stayed", "deck_y": 0.0,
        "tensions": T, "stay_areas": area, "stay_mass": mass,
        "stays": [{"tower": t + 1, "side": side, "plane_y": py, "x": xa,
                   "z_tower": float(fr.xyz[tn_idx[i], 2])}
                  for i, (t, side, py, xa, _k) in enumerate(stays)],
        "deck_deflection": deflection, "deck_deflection_limit": limit,
        "anchorage_residual": residual,
        "anchor_stays": [int(i) for i in np.flatnonzero(anchor_stay)],
        "tower_top_ux": tower_top_ux,
        "tower_axial_min": float(N[~is_deck].min()),
        "deck_axial_min": float(N[is_deck].min()),
        "main_span": main_span, "side_span": side_span, "length": total,
        "towers_x": x_t,
        "tables": {"nodes": nodes, "elements": elements_out, "sections": sections_out,
                   "supports": supports, "links": links, "deck": deck_list},
    }
    return fr.substructure(K, M, info)
