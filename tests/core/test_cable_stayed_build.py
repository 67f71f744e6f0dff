"""The cable-stayed generator's build (``ttbs.model.bridges3d.cable_stayed_bridge``) against hand
numbers, and the helpers it uses: ``_subdivide``, ``classify_modes`` and the ``_Frame`` blocks,
loads and axial forces (issue 13).

A small bridge (``SMALL``: main span 100 m, side spans 45 m, towers 30 m above the deck, two
stays a side a plane, one element between anchorages) is built in about 0.02 s. Its numbers by
hand from ``docs/bridges3d.md``: towers at x = 45 and 145 m; main-span stay spacing
``(100/2 - 20) / (2 - 0.5) = 20`` m, side-span ``(45 - 20) / (2 - 1) = 25`` m, so deck
anchorages at 65, 85 (tower 1, main), 25, 0 (back: the anchor stay at the end pier), 125, 105,
165, 190; tower anchorages (semi-fan) 2.5 m apart, the highest 2 m below the top: z = 25.5
(the stay nearest the tower) and 28; the upper crossbeam 4 m below the lowest: z = 21.5; the
lower one ``bearing_depth`` = 3 m below the deck; foundations 40 m below.

Symbols: x, y, z (m), L length (m), E, G (Pa), A (m^2), I, J (m^4), m mass per metre (kg/m),
T tension (N), g (m/s^2).
"""

from __future__ import annotations

import math
import warnings
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.sparse as sp

from ttbs.model.bridges3d import (
    _build,
    _subdivide,
    cable_stayed_bridge,
    classify_modes,
)

SMALL = dict(main_span=100.0, side_span=45.0, tower_height=30.0, stays_per_plane=4,
             elements_between_anchorages=1)
# uniform stays: their mass does not depend on the tensions, so the total mass is a hand sum
UNIFORM = {"E": 195e9, "A": 0.005, "mass": 50.0}
SIX = "ux uy uz rx ry rz"
DECK_X = [0.0, 25.0, 45.0, 65.0, 85.0, 95.0, 105.0, 125.0, 145.0, 165.0, 190.0]
# (tower, side, deck x, level k): in the generator's order (tower, main then back, k)
STAYS = [(1, "main", 65.0, 0), (1, "main", 85.0, 1), (1, "back", 25.0, 0),
         (1, "back", 0.0, 1), (2, "main", 125.0, 0), (2, "main", 105.0, 1),
         (2, "back", 165.0, 0), (2, "back", 190.0, 1)]
Z_ANCHOR = [25.5, 28.0]
LEG_Z = [-40.0, -21.5, -3.0, 21.5, 25.5, 28.0, 30.0]  # -40 to -3 (37 m) in two elements


def small(**kw):
    return cable_stayed_bridge(**{**SMALL, **kw})


def xyz_of(tables):
    return {n[0]: (n[1], n[2], n[3]) for n in tables["nodes"]}


def dof_of(sub, node: int, kind: str) -> int:
    hit = np.flatnonzero((sub.rows.node == node) & (np.array(sub.rows.kind) == kind))
    assert len(hit) == 1, (node, kind)
    return int(hit[0])


# --------------------------------------------------------------------------- _subdivide


@pytest.mark.parametrize(("keys", "n_e", "ref", "expected"), [
    # 10 m at 2 a 10 m: 2 elements; 15 m: 3
    ([0.0, 10.0, 25.0], 2, 10.0, [0.0, 5.0, 10.0, 15.0, 20.0, 25.0]),
    # unsorted, repeated, and equal to 9 decimals: one set of sorted keys
    ([25.0, 0.0, 10.0, 10.0 + 3e-10, 0.0], 2, 10.0, [0.0, 5.0, 10.0, 15.0, 20.0, 25.0]),
    # 4e-9 apart: two keys, one element between them
    ([0.0, 5.0, 5.0 + 4e-9], 1, 5.0, [0.0, 5.0, 5.0 + 4e-9]),
    # 2.6 elements round to 3, 0.4 to none: at least one
    ([0.0, 13.0, 15.0], 1, 5.0, [0.0, 13.0 / 3, 26.0 / 3, 13.0, 15.0]),
    # one key: itself
    ([7.0], 3, 1.0, [7.0]),
])
def test_subdivide_by_hand(keys, n_e, ref, expected) -> None:
    """The sorted distinct keys (rounded to 9 decimals) and ``max(1, round(n_e gap / ref))``
    equal elements in every gap, the keys themselves kept exactly."""
    pts = _subdivide(keys, n_e, ref)
    assert pts.shape == (len(expected),)
    np.testing.assert_allclose(pts, expected, rtol=0, atol=1e-12)


# --------------------------------------------------------------------------- classify_modes


def test_classify_modes_by_the_kinetic_energy_of_each_group() -> None:
    """A deck node's six DOFs and three DOFs off the deck, a diagonal mass: a mode on one DOF
    is that DOF's class (``ux`` longitudinal, ``uy``/``rz`` lateral, ``uz``/``ry`` vertical,
    ``rx`` torsion, off the deck other); a mode over several DOFs goes to the class of the
    largest sum of ``phi_i (M phi)_i``, not of the largest single DOF."""
    kinds = ["ux", "uy", "uz", "rx", "ry", "rz", "ux", "uz", "rx"]
    m = np.array([2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0])
    sub = SimpleNamespace(M=sp.diags(m).tocsr(), n=9, groups={"deck": np.arange(6)},
                          rows=SimpleNamespace(kind=tuple(kinds)))
    one = classify_modes(sub, 0.5 * np.eye(9))
    assert one == ["longitudinal", "lateral", "vertical", "torsion", "vertical", "lateral",
                   "other", "other", "other"]
    mix = np.zeros((9, 4))
    # uz 4 * 0.5^2 + ry 6 * 0.5^2 = 2.5 against rx 5 * 0.6^2 = 1.8 (more than either alone)
    mix[[2, 4, 3], 0] = [0.5, -0.5, 0.6]
    # uy 3 * 0.6^2 + rz 7 * 0.4^2 = 2.2 against uz 4 * 0.7^2 = 1.96
    mix[[1, 5, 2], 1] = [0.6, 0.4, 0.7]
    # off the deck 8 * 0.3^2 + 9 * 0.3^2 = 1.53 against ux 2 * 0.8^2 = 1.28
    mix[[6, 7, 0], 2] = [0.3, 0.3, 0.8]
    # ux 2 * 1^2 = 2 against off the deck 10 * 0.4^2 = 1.6
    mix[[0, 8], 3] = [1.0, 0.4]
    assert classify_modes(sub, mix) == ["vertical", "lateral", "other", "longitudinal"]


def test_classify_modes_of_a_bridge_built_whole() -> None:
    """On the small bridge every DOF alone (``Phi`` the identity) is classed by its kind if it
    is in the deck group, else other: the groups and row kinds of the built model."""
    sub = small()
    cls = classify_modes(sub, np.eye(sub.n))
    kinds = np.array(sub.rows.kind)
    deck = np.zeros(sub.n, bool)
    deck[sub.groups["deck"]] = True
    want = {"ux": "longitudinal", "uy": "lateral", "rz": "lateral", "uz": "vertical",
            "ry": "vertical", "rx": "torsion"}
    assert cls == [want[k] if d else "other" for k, d in zip(kinds, deck, strict=True)]
    # the deck: 11 spine nodes, 6 DOFs each but the end piers' uy uz rx
    assert deck.sum() == 11 * 6 - 2 * 3


# --------------------------------------------------------------------------- _Frame


BOX = dict(name="box", E=34e9, G=14.2e9, A=6.5, Iy=5.0, Iz=45.0, J=10.0, mass=18000.0,
           mass_polar=4.0e5)
BAR = dict(name="bar", E=2e11, A=0.01, mass=80.0)
CAB = dict(name="cab", E=1.6e11, A=0.004, mass=40.0)


def frame(supports=(), masses=()):
    """A beam 1-2 along x (10 m), a truss 2-3 and a cable 1-3 (3 at (6, 0, 8): the cable 10 m
    along (0.6, 0, 0.8)), the cable's tension 2 MN."""
    nodes = [(1, 0.0, 0.0, 0.0), (2, 10.0, 0.0, 0.0), (3, 6.0, 0.0, 8.0)]
    elements = [(1, "beam", 1, 2, "box", None), (2, "truss", 2, 3, "bar", None),
                (3, "cable", 1, 3, "cab", 2.0e6)]
    return _build(nodes, elements, [BOX, BAR, CAB], supports, (), masses, [1, 2])


def test_beam_blocks_are_the_closed_form_of_a_member_along_x() -> None:
    """A 10 m beam along x: axial ``EA/L``, torsion ``GJ/L``, vertical bending (``uz``) with
    ``Iy`` (``12 EIy/L^3``, ``4 EIy/L``), lateral (``uy``) with ``Iz``; mass ``mL/3`` axial,
    ``156 mL/420`` across, ``Ip L/3`` in torsion; the DOFs the two nodes' six."""
    fr = frame()
    K, M, dofs = fr.beam_blocks()
    assert K.shape == M.shape == (1, 12, 12) and dofs.shape == (1, 12)
    L, E, G = 10.0, BOX["E"], BOX["G"]
    k, mm = K[0], M[0]
    assert k[0, 0] == pytest.approx(E * BOX["A"] / L, rel=1e-12)
    assert k[0, 6] == pytest.approx(-E * BOX["A"] / L, rel=1e-12)
    assert k[3, 3] == pytest.approx(G * BOX["J"] / L, rel=1e-12)
    assert k[2, 2] == pytest.approx(12 * E * BOX["Iy"] / L**3, rel=1e-12)
    assert k[4, 4] == pytest.approx(4 * E * BOX["Iy"] / L, rel=1e-12)
    assert k[1, 1] == pytest.approx(12 * E * BOX["Iz"] / L**3, rel=1e-12)
    assert k[5, 5] == pytest.approx(4 * E * BOX["Iz"] / L, rel=1e-12)
    m = BOX["mass"]
    assert mm[0, 0] == pytest.approx(m * L / 3, rel=1e-12)
    assert mm[2, 2] == mm[1, 1] == pytest.approx(156 * m * L / 420, rel=1e-12)
    assert mm[3, 3] == pytest.approx(BOX["mass_polar"] * L / 3, rel=1e-12)
    t = fr.table
    want = [t.full_index[i, j] for i in (0, 1) for j in range(6)]
    assert dofs[0].tolist() == want and dofs.dtype == np.int64


def test_bar_blocks_truss_and_cable_by_hand() -> None:
    """The truss 2-3: ``EA/L e e^T`` (4, 8)/sqrt(80) and mass ``mL/6 [[2I, I], [I, 2I]]``; the
    cable 1-3 (e = (0.6, 0, 0.8), L = 10): ``EA/L e e^T + T/L (I - e e^T)`` with the table's
    tension, or the one given; Ernst's modulus ``E / (1 + (m g L_h)^2 EA / (12 T^3))``
    (``L_h`` = 6 m) with the ``g`` given (default 9.81); the DOFs ``ux uy uz`` of the two
    nodes."""
    fr = frame()
    t = fr.table
    K, M, dofs = fr.bar_blocks("truss")
    L = math.sqrt(80.0)
    e = np.array([-4.0, 0.0, 8.0]) / L
    ee = np.outer(e, e)
    k = BAR["E"] * BAR["A"] / L * np.block([[ee, -ee], [-ee, ee]])
    np.testing.assert_allclose(K[0], k, rtol=0, atol=1e-9 * abs(k).max())
    I3 = np.eye(3)
    np.testing.assert_allclose(M[0], BAR["mass"] * L / 6 * np.block([[2 * I3, I3], [I3, 2 * I3]]),
                               rtol=1e-12)
    assert dofs.tolist() == [[*t.full_index[1, :3], *t.full_index[2, :3]]]

    e = np.array([0.6, 0.0, 0.8])
    ee, P = np.outer(e, e), np.eye(3) - np.outer(e, e)

    def cable(E, T):
        return (E * CAB["A"] / 10.0 * np.block([[ee, -ee], [-ee, ee]])
                + T / 10.0 * np.block([[P, -P], [-P, P]]))

    for kw, E, T in (({}, CAB["E"], 2.0e6), ({"tension": np.array([3.0e6])}, CAB["E"], 3.0e6)):
        K, M, dofs = fr.bar_blocks("cable", **kw)
        np.testing.assert_allclose(K[0], cable(E, T), rtol=0, atol=1e-9 * CAB["E"])
        assert dofs.tolist() == [[*t.full_index[0, :3], *t.full_index[2, :3]]]
    np.testing.assert_allclose(M[0], CAB["mass"] * 10.0 / 6 * np.block([[2 * I3, I3],
                                                                         [I3, 2 * I3]]))
    for g in (9.81, 20.0, None):
        w = CAB["mass"] * (g or 9.81)  # the default g: 9.81
        E_eq = CAB["E"] / (1 + (w * 6.0) ** 2 * CAB["E"] * CAB["A"] / (12 * 2.0e6**3))
        K, _, _ = fr.bar_blocks("cable", ernst=True, **({} if g is None else {"g": g}))
        np.testing.assert_allclose(K[0], cable(E_eq, 2.0e6), rtol=1e-12)


def test_blocks_of_no_element_are_empty() -> None:
    """A frame with no truss: empty blocks of the right shapes, integer DOFs; the same for the
    beams of a frame whose beam table is emptied (a frame built from tables always has one,
    its deck's)."""
    nodes = [(1, 0.0, 0.0, 0.0), (2, 10.0, 0.0, 0.0)]
    fr = _build(nodes, [(1, "beam", 1, 2, "box", None)], [BOX], (), (), (), [1, 2])
    K, M, dofs = fr.bar_blocks("truss")
    assert K.shape == M.shape == (0, 6, 6) and dofs.shape == (0, 6)
    assert dofs.dtype == np.int64
    fr.beam = {k: v[:0] for k, v in fr.beam.items()}
    K, M, dofs = fr.beam_blocks()
    assert K.shape == M.shape == (0, 12, 12) and dofs.shape == (0, 12)
    assert dofs.dtype == np.int64


def test_point_mass_full_is_diagonal_on_the_node() -> None:
    """A point mass of 0.5 kg and inertias (0.5, 0, 3) kg m^2 at node 2: 0.5 on its ``ux uy
    uz``, 0.5 and 3 on its ``rx`` and ``rz``, nothing else."""
    fr = frame(masses=[{"node": 2, "mass": 0.5, "inertia": [0.5, 0.0, 3.0]}])
    Mp = fr.point_mass_full().toarray()
    want = np.zeros_like(Mp)
    d = fr.table.full_index[1]
    for j, v in zip(range(6), (0.5, 0.5, 0.5, 0.5, 0.0, 3.0), strict=True):
        want[d[j], d[j]] = v
    np.testing.assert_array_equal(Mp, want)


def test_gravity_full_is_the_consistent_weight() -> None:
    """``-g M r`` (``r`` a unit translation in z): on the beam ``-g mL/2`` at each end's ``uz``
    and the end moments ``g mL^2/12`` (opposite signs) on ``ry``; on the truss (3-DOF blocks)
    ``-g m L/2`` at each end; a point mass adds ``-g m`` on its ``uz``; nothing along x, y.
    A held node's share goes to the ground (left out)."""
    g = 9.0
    fr = frame(masses=[{"node": 2, "mass": 70.0}])
    Kb, Mb, db = fr.beam_blocks()
    Kt, Mt, dt = fr.bar_blocks("truss")
    f = fr.gravity_full([(db, Mb), (dt, Mt)], g)
    t = fr.table
    assert f.shape == (t.n_full,)
    m, L, mt, Lt = BOX["mass"], 10.0, BAR["mass"], math.sqrt(80.0)
    uz = t.full_index[:, 2]
    assert f[uz].tolist() == pytest.approx([-g * m * L / 2, -g * (m * L / 2 + mt * Lt / 2 + 70),
                                            -g * mt * Lt / 2], rel=1e-12)
    ry = t.full_index[:2, 4]
    assert abs(f[ry[0]]) == pytest.approx(g * m * L**2 / 12, rel=1e-12)
    assert f[ry[0]] == pytest.approx(-f[ry[1]], rel=1e-12)
    rest = np.setdiff1d(np.arange(t.n_full), np.r_[uz, ry])
    assert np.abs(f[rest]).max() < 1e-9 * g * m * L
    # node 1 held: its uz share is not written anywhere (the other DOFs keep theirs)
    fr = frame(supports=[{"node": 1, "fixed": SIX}], masses=[{"node": 2, "mass": 70.0}])
    Kb, Mb, db = fr.beam_blocks()
    Kt, Mt, dt = fr.bar_blocks("truss")
    f = fr.gravity_full([(np.zeros((0, 6), np.int64), Mt[:0]), (db, Mb), (dt, Mt)], g)
    t = fr.table
    assert f.shape == (t.n_full,) == (6 + 3,)
    assert f[t.full_index[1:, 2]].tolist() == pytest.approx(
        [-g * (m * L / 2 + mt * Lt / 2 + 70), -g * mt * Lt / 2], rel=1e-12)
    assert f.sum() == pytest.approx(-g * (m * L / 2 + mt * Lt + 70) + f[t.full_index[1, 4]],
                                    rel=1e-12)


def test_expand_and_beam_axial_through_a_rigid_link() -> None:
    """A member 1-2 along (0.6, 0, 0.8), 5 m, and a vertical one 3-4 above it (5 m) whose node
    3 is node 2's slave at the same point; 1 and 4 held. Node 2 moved 1 mm along the first
    member: ``N = EA u / L`` in it (tension), ``-0.8 EA u / L`` in the second (its axial part);
    moved across the first: none in it, ``0.6 EA u / L`` in the second; rotated: none.
    ``expand`` gives the slave its master's displacement and a trailing zero."""
    nodes = [(1, 0.0, 0.0, 0.0), (2, 3.0, 0.0, 4.0), (3, 3.0, 0.0, 4.0), (4, 3.0, 0.0, 9.0)]
    elements = [(1, "beam", 1, 2, "box", None), (2, "beam", 3, 4, "box", None)]
    fr = _build(nodes, elements, [BOX], [{"node": 1}, {"node": 4}],
                [{"master": 2, "slave": 3}], (), [1, 2])
    t = fr.table
    assert t.n == 6
    i = t.index[1]
    u = np.zeros((t.n, 3))
    u[i[[0, 2]], 0] = 1e-3 * np.array([0.6, 0.8])
    u[i[[0, 2]], 1] = 1e-3 * np.array([0.8, -0.6])
    u[i[4], 2] = 1e-3
    uf = fr.expand(u)
    assert uf.shape == (t.n_full + 1, 3) and not uf[-1].any()
    np.testing.assert_array_equal(uf[t.full_index[2]], uf[t.full_index[1]])
    EA_L = BOX["E"] * BOX["A"] / 5.0
    assert fr.beam_axial(u[:, 0]) == pytest.approx([EA_L * 1e-3, -0.8 * EA_L * 1e-3], rel=1e-12)
    N = fr.beam_axial(u[:, 1])
    assert abs(N[0]) < 1e-9 * EA_L * 1e-3
    assert N[1] == pytest.approx(0.6 * EA_L * 1e-3, rel=1e-12)
    assert np.abs(fr.beam_axial(u[:, 2])).max() < 1e-9 * EA_L * 1e-3
    # no links: u itself and the zero
    fr = frame()
    v = np.arange(fr.table.n, dtype=float)
    np.testing.assert_array_equal(fr.expand(v), np.r_[v, 0.0])


# --------------------------------------------------------------------------- the layout


def pairs(tables, kind: str, section: str | None = None) -> list:
    """Every element of ``kind`` (and ``section``, a prefix) as its two nodes' coordinates, in
    the element's direction, sorted."""
    xyz = xyz_of(tables)
    return sorted((xyz[e[2]], xyz[e[3]]) for e in tables["elements"]
                  if e[1] == kind and (section is None or e[4].startswith(section)))


def chain(x, y, z, along: str, values):
    """Consecutive points of a straight chain: a list of (p1, p2)."""
    pts = [{"x": (v, y, z), "y": (x, v, z), "z": (x, y, v)}[along] for v in values]
    return list(zip(pts[:-1], pts[1:], strict=True))


def close(a, b, tol=1e-9) -> bool:
    return len(a) == len(b) and all(np.allclose(np.ravel(p), np.ravel(q), rtol=0, atol=tol)
                                    for p, q in zip(a, b, strict=True))


def test_the_small_H_bridge_by_hand() -> None:
    """The deck spine on the anchorages, piers, towers and midspan (10 beams); two legs a tower
    at y = +-10 through the foundation (-40), the lower crossbeam (-3), the upper (21.5), the
    anchorages (25.5, 28) and the top (30), 37 m below the bearing in two elements; each
    crossbeam from +10 to -10 through a middle node; 16 stays from the deck anchorages
    (x, +-10, 0) to the legs; the supports, the bearings (``ux`` at the first tower only) and
    the rigid arms; the counts."""
    sub = small()
    t = sub.info["tables"]
    xyz = xyz_of(t)
    assert [xyz[i] for i in t["deck"]] == [(x, 0.0, 0.0) for x in DECK_X]
    assert pairs(t, "beam", "deck") == sorted(chain(0.0, 0.0, 0.0, "x", DECK_X))
    legs = [p for xt in (45.0, 145.0) for y in (10.0, -10.0) for p in chain(xt, y, 0.0, "z",
                                                                            LEG_Z)]
    assert close(pairs(t, "beam", "tower"), sorted(legs))
    cross = [p for xt in (45.0, 145.0) for z in (-3.0, 21.5)
             for p in chain(xt, 0.0, z, "y", [10.0, 0.0, -10.0])]
    assert pairs(t, "beam", "crossbeam") == sorted(cross)
    stays = [((x, y, 0.0), (45.0 + 100.0 * (tw - 1), y, Z_ANCHOR[k]))
             for tw, _s, x, k in STAYS for y in (10.0, -10.0)]
    assert pairs(t, "cable") == sorted(stays)
    assert sub.info["nodes"] == 11 + 16 + 2 * (2 * 7 + 2)
    assert sub.info["elements"] == {"beam": 10 + 4 * 6 + 4 * 2, "truss": 0, "cable": 16}
    sup = sorted((xyz[s["node"]], s["fixed"]) for s in t["supports"])
    assert sup == sorted([((0.0, 0.0, 0.0), "uy uz rx"), ((190.0, 0.0, 0.0), "uy uz rx")]
                         + [((xt, y, -40.0), SIX) for xt in (45.0, 145.0) for y in (10.0, -10.0)])
    links = sorted((xyz[lk["master"]], xyz[lk["slave"]], lk.get("kinds")) for lk in t["links"])
    arms = [((x, 0.0, 0.0), (x, y, 0.0), "ux uy uz") for _tw, _s, x, _k in STAYS
            for y in (10.0, -10.0)]
    bearings = [((45.0, 0.0, 0.0), (45.0, 0.0, -3.0), "ux uy uz rx"),
                ((145.0, 0.0, 0.0), (145.0, 0.0, -3.0), "uy uz rx")]
    assert links == sorted(arms + bearings)
    # the stays in the generator's order: tower, main then back, nearest first, plane +y first
    st = sub.info["stays"]
    assert [(s["tower"], s["side"], s["x"], s["z_tower"], s["plane_y"]) for s in st] == [
        (tw, side, x, Z_ANCHOR[k], y) for tw, side, x, k in STAYS for y in (10.0, -10.0)]
    assert sub.info["anchor_stays"] == [6, 7, 14, 15]
    assert sub.info["towers_x"] == [45.0, 145.0] and sub.info["length"] == 190.0
    assert sub.info["main_span"] == 100.0 and sub.info["side_span"] == 45.0
    assert sub.info["generator"] == "cable_stayed" and sub.info["deck_y"] == 0.0
    # the stay elements carry their tensions, in the order of the stays
    T = [e[5] for e in t["elements"] if e[1] == "cable"]
    assert [e[4] for e in t["elements"] if e[1] == "cable"] == [f"stay{i}" for i in range(16)]
    np.testing.assert_array_equal(T, sub.info["tensions"])
    assert all(e[5] is None for e in t["elements"] if e[1] == "beam")


def test_the_groups_of_the_small_H_bridge() -> None:
    """``towers``: the DOFs of the legs' nodes (28 nodes, 6 each, the 4 foundations held);
    ``crossbeams``: the middle nodes' (the two bearing nodes keep only what their link leaves:
    ``ry rz`` at the first tower, ``ux ry rz`` at the second); ``cables``: the tower
    anchorages' (the deck ends are the arms' slaves); ``deck``; the kinds of the DOFs."""
    sub = small()
    t = sub.info["tables"]
    xyz = xyz_of(t)
    node = sub.rows.node
    kinds = np.array(sub.rows.kind)

    def nodes_of(group):
        return sorted({xyz[int(n)] for n in node[sub.groups[group]]})

    legs = sorted((xt, y, z) for xt in (45.0, 145.0) for y in (10.0, -10.0) for z in LEG_Z[1:])
    assert nodes_of("towers") == legs and len(sub.groups["towers"]) == 24 * 6
    assert nodes_of("crossbeams") == sorted((xt, 0.0, z) for xt in (45.0, 145.0)
                                            for z in (-3.0, 21.5))
    cb = sub.groups["crossbeams"]
    assert sorted(kinds[cb[np.isin(node[cb], [n for n in xyz if xyz[n][2] == -3.0])]]) == sorted(
        ["ry", "rz", "ux", "ry", "rz"])
    assert nodes_of("cables") == sorted((xt, y, z) for xt in (45.0, 145.0) for y in (10.0, -10.0)
                                        for z in Z_ANCHOR)
    assert nodes_of("deck") == [(x, 0.0, 0.0) for x in DECK_X]
    assert len(sub.groups["bridge"]) == sub.n == sub.info["dofs"]
    assert sorted(set(kinds)) == sorted(SIX.split())
    # an A tower: the legs, the mast (its foot a slave: no DOF) and the lower crossbeam's middle
    sub = small(tower_shape="A")
    t = sub.info["tables"]
    xyz = xyz_of(t)
    node = sub.rows.node
    towers = {xyz[int(n)] for n in node[sub.groups["towers"]]}
    assert sorted((round(p[1], 6), p[2]) for p in towers if p[0] == 45.0) == sorted(
        [(round(s * 12.0 * (21.5 - z) / 21.5, 6), z) for s in (1, -1) for z in (-21.5, -3.0)]
        + [(0.0, z) for z in (21.5, 25.5, 28.0, 30.0)])
    assert {xyz[int(n)] for n in node[sub.groups["crossbeams"]]} == {(45.0, 0.0, -3.0),
                                                                      (145.0, 0.0, -3.0)}


def test_the_other_towers_and_arrangements_by_hand() -> None:
    """``A``: legs from feet at ``y = +-(10 + 2) (21.5 + 40) / 21.5`` to the apex at 21.5 m (4
    m below the lowest anchorage), through the bearing level -3, the right leg's apex and the
    mast's foot slaves of the left apex, a mast to the top with both planes' stays from the
    deck edges to it; ``single``: one leg on the axis, stays from the spine; ``fan``: every
    stay to the top (30 m), the upper crossbeam there, the legs then through 13.5 m (33 m in
    two elements)."""
    y_foot = 12.0 * 61.5 / 21.5
    t = small(tower_shape="A").info["tables"]
    xyz = xyz_of(t)
    legs = []
    for xt in (45.0, 145.0):
        for sgn in (1, -1):
            zs = [-40.0, -21.5, -3.0, 21.5]
            pts = [(xt, sgn * y_foot * (21.5 - z) / 61.5, z) for z in zs]
            legs += list(zip(pts[:-1], pts[1:], strict=True))
        legs += chain(xt, 0.0, 0.0, "z", [21.5, 25.5, 28.0, 30.0])
    assert close(pairs(t, "beam", "tower"), sorted(legs))
    y_b = y_foot * 24.5 / 61.5
    cross = [p for xt in (45.0, 145.0) for p in chain(xt, 0.0, -3.0, "y", [y_b, 0.0, -y_b])]
    assert close(pairs(t, "beam", "crossbeam"), sorted(cross))
    stays = sorted(((x, y, 0.0), (45.0 + 100.0 * (tw - 1), 0.0, Z_ANCHOR[k]))
                   for tw, _s, x, k in STAYS for y in (10.0, -10.0))
    assert pairs(t, "cable") == stays
    full = sorted((xyz[lk["master"]], xyz[lk["slave"]]) for lk in t["links"]
                  if "kinds" not in lk)
    assert full == sorted([((xt, 0.0, 21.5), (xt, 0.0, 21.5)) for xt in (45.0, 145.0)] * 2)
    sup = sorted(xyz[s["node"]] for s in t["supports"] if s["fixed"] == SIX)
    assert close(sup, sorted((xt, y, -40.0) for xt in (45.0, 145.0) for y in (y_foot, -y_foot)))

    t = small(tower_shape="single", deck_section={"J": 5.0}).info["tables"]
    zs = [-40.0, -21.5, -3.0, 25.5, 28.0, 30.0]
    assert pairs(t, "beam", "tower") == sorted(p for xt in (45.0, 145.0)
                                               for p in chain(xt, 0.0, 0.0, "z", zs))
    assert pairs(t, "beam", "crossbeam") == []
    assert pairs(t, "cable") == sorted(((x, 0.0, 0.0), (45.0 + 100.0 * (tw - 1), 0.0,
                                                        Z_ANCHOR[k])) for tw, _s, x, k in STAYS)
    xyz = xyz_of(t)
    assert sorted((xyz[lk["master"]], xyz[lk["slave"]], lk["kinds"]) for lk in t["links"]) == [
        ((45.0, 0.0, 0.0), (45.0, 0.0, -3.0), "ux uy uz rx"),
        ((145.0, 0.0, 0.0), (145.0, 0.0, -3.0), "uy uz rx")]

    sub = small(arrangement="fan")
    t = sub.info["tables"]
    zs = [-40.0, -21.5, -3.0, 13.5, 30.0]
    assert pairs(t, "beam", "tower") == sorted(p for xt in (45.0, 145.0) for y in (10.0, -10.0)
                                               for p in chain(xt, y, 0.0, "z", zs))
    assert pairs(t, "beam", "crossbeam") == sorted(
        p for xt in (45.0, 145.0) for z in (-3.0, 30.0)
        for p in chain(xt, 0.0, z, "y", [10.0, 0.0, -10.0]))
    assert pairs(t, "cable") == sorted(((x, y, 0.0), (45.0 + 100.0 * (tw - 1), y, 30.0))
                                       for tw, _s, x, _k in STAYS for y in (10.0, -10.0))
    assert [s["z_tower"] for s in sub.info["stays"]] == [30.0] * 16


def test_mesh_density_supports_and_the_start() -> None:
    """Two elements between anchorages (gaps of 25, 20, 10 m: 2.5 rounds to 2, 2, 1), the legs
    37 m below the bearing in 4 and 24.5 m above it in 2; four elements (crossbeams of 20 m in
    ``2 round(4 10 / 20)`` = 4); ``x_start`` = 10, auxiliary piers 10 m from the ends (held
    ``uy uz rx``) and a floating deck (the bearings ``ux uy`` at the first tower, ``uy`` at the
    second); no anchor pier: the back stays at 20 and 20 + 50/3 m from the tower."""
    t = small(elements_between_anchorages=2).info["tables"]
    xyz = xyz_of(t)
    assert [xyz[i][0] for i in t["deck"]] == pytest.approx(
        [0.0, 12.5, 25.0, 35.0, 45.0, 55.0, 65.0, 75.0, 85.0, 95.0, 105.0, 115.0, 125.0, 135.0,
         145.0, 155.0, 165.0, 177.5, 190.0], abs=1e-12)
    zs = [-40.0, -30.75, -21.5, -12.25, -3.0, 9.25, 21.5, 25.5, 28.0, 30.0]
    assert close(pairs(t, "beam", "tower"), sorted(p for xt in (45.0, 145.0) for y in (10.0, -10.0)
                                                   for p in chain(xt, y, 0.0, "z", zs)))
    t = small(elements_between_anchorages=4).info["tables"]
    assert close(pairs(t, "beam", "crossbeam"), sorted(
        p for xt in (45.0, 145.0) for z in (-3.0, 21.5)
        for p in chain(xt, 0.0, z, "y", [10.0, 5.0, 0.0, -5.0, -10.0])))
    assert sorted(xyz_of(t)[lk["slave"]] for lk in t["links"] if lk["kinds"] != "ux uy uz") == [
        (45.0, 0.0, -3.0), (145.0, 0.0, -3.0)]

    sub = small(x_start=10.0, auxiliary_piers=(10.0,), tower_bearing="lateral")
    t = sub.info["tables"]
    xyz = xyz_of(t)
    assert [xyz[i][0] for i in t["deck"]] == [10.0, 20.0, *(x + 10.0 for x in DECK_X[1:-1]),
                                              190.0, 200.0]
    assert sorted(xyz[s["node"]][0] for s in t["supports"] if s["fixed"] == "uy uz rx") == [
        10.0, 20.0, 190.0, 200.0]
    assert sorted((xyz[lk["master"]], xyz[lk["slave"]], lk["kinds"]) for lk in t["links"]
                  if lk["kinds"] != "ux uy uz") == [
        ((55.0, 0.0, 0.0), (55.0, 0.0, -3.0), "ux uy"),
        ((155.0, 0.0, 0.0), (155.0, 0.0, -3.0), "uy")]
    assert sub.info["towers_x"] == [55.0, 155.0]
    assert [s["x"] for s in sub.info["stays"]] == [x + 10.0 for _t, _s, x, _k in STAYS
                                                   for _ in (1, 2)]

    sub = small(anchor_pier=False)
    back = [s["x"] for s in sub.info["stays"] if s["side"] == "back"]
    assert back == pytest.approx([x for x in (25.0, 25.0 - 50.0 / 3, 165.0, 165.0 + 50.0 / 3)
                                  for _ in (1, 2)], abs=1e-12)
    assert sub.info["anchor_stays"] == []
    # the deck's keys are rounded to 9 decimals (8.333333333, 3.3e-10 m from the stay's x)
    assert [xyz_of(sub.info["tables"])[i][0] for i in sub.info["tables"]["deck"]][:3] == \
        pytest.approx([0.0, 25.0 - 50.0 / 3, 25.0], abs=1e-9)


# --------------------------------------------------------------------------- sections, mass


def sections_of(sub) -> dict:
    return {s["name"]: s for s in sub.info["tables"]["sections"]}


def test_the_sections_by_hand() -> None:
    """The deck: the composite defaults with ``superimposed_mass`` added to its mass and
    ``superimposed_mass deck_width^2 / 12`` to its polar mass (or ``superimposed_polar``);
    given keys replace the defaults one by one; the legs' orientation ``[1, 0, 0]`` and the
    crossbeams' ``[0, 0, 1]`` whatever is given; sized stays ``A_i = T_i / stress``, ``mass_i =
    density A_i``; uniform stays as given."""
    s = sections_of(small())
    assert s["deck"] == {"name": "deck", "E": 210e9, "G": 81e9, "A": 1.25, "Iy": 0.9, "Iz": 70.0,
                         "J": 0.03, "mass": 17500.0 + 3000.0,
                         "mass_polar": 1.0e6 + 3000.0 * 20.0**2 / 12}
    assert s["tower"] == {"name": "tower", "E": 37e9, "G": 15.4e9, "A": 16.6, "Iy": 98.0,
                          "Iz": 55.0, "J": 104.0, "mass": 41600.0, "mass_polar": 3.8e5,
                          "vecxz": [1.0, 0.0, 0.0]}
    assert s["crossbeam"] == {"name": "crossbeam", "E": 37e9, "G": 15.4e9, "A": 9.4, "Iy": 27.0,
                              "Iz": 19.0, "J": 30.0, "mass": 23500.0, "mass_polar": 1.15e5,
                              "vecxz": [0.0, 0.0, 1.0]}
    sub = small(deck_section={"Iy": 2.0, "mass": 10000.0}, superimposed_mass=500.0,
                deck_width=16.0, tower_section={"A": 10.0, "vecxz": [0.0, 1.0, 0.0]},
                crossbeam_section={"J": 3.0, "vecxz": [1.0, 0.0, 0.0]})
    s = sections_of(sub)
    assert s["deck"]["Iy"] == 2.0 and s["deck"]["Iz"] == 70.0
    assert s["deck"]["mass"] == 10500.0
    assert s["deck"]["mass_polar"] == pytest.approx(1.0e6 + 500.0 * 16.0**2 / 12, rel=1e-15)
    assert s["tower"]["A"] == 10.0 and s["tower"]["Iy"] == 98.0
    assert s["tower"]["vecxz"] == [1.0, 0.0, 0.0]
    assert s["crossbeam"]["J"] == 3.0 and s["crossbeam"]["vecxz"] == [0.0, 0.0, 1.0]
    s = sections_of(small(deck_section={"mass_polar": 2.0e5}, superimposed_polar=1234.0))
    assert s["deck"]["mass_polar"] == 2.0e5 + 1234.0 and s["deck"]["mass"] == 20500.0
    # sized stays, the defaults and given ones
    for cs, E, stress, rho in ((None, 195e9, 600e6, 9500.0),
                               ({"stress": 500e6}, 195e9, 500e6, 9500.0),
                               ({"E": 200e9, "stress": 400e6, "density": 8000.0}, 200e9, 400e6,
                                8000.0)):
        sub = small(cable_section=cs)
        T = np.asarray(sub.info["tensions"])
        np.testing.assert_allclose(sub.info["stay_areas"], T / stress, rtol=1e-15)
        np.testing.assert_allclose(sub.info["stay_mass"], rho * T / stress, rtol=1e-15)
        s = sections_of(sub)
        for i in range(16):
            assert s[f"stay{i}"]["name"] == f"stay{i}" and s[f"stay{i}"]["E"] == E
            assert s[f"stay{i}"]["A"] == pytest.approx(T[i] / stress, rel=1e-15)
            assert s[f"stay{i}"]["mass"] == pytest.approx(rho * T[i] / stress, rel=1e-15)
    sub = small(cable_section={**UNIFORM, "stress": 1.0})  # A given: uniform (stress unused)
    s = sections_of(sub)
    assert all(s[f"stay{i}"] == {"name": f"stay{i}", "E": 195e9, "A": 0.005, "mass": 50.0}
               for i in range(16))
    assert sub.info["stay_areas"].tolist() == [0.005] * 16
    assert sub.info["stay_mass"].tolist() == [50.0] * 16


def stay_lengths(shape: str = "H") -> list[float]:
    """The 16 stays by Pythagoras: along x from the tower, up to the anchorage level (and 10 m
    across for an A tower's inclined planes)."""
    across = 10.0 if shape == "A" else 0.0
    return [math.sqrt((x - 45.0 - 100.0 * (tw - 1)) ** 2 + across**2 + Z_ANCHOR[k] ** 2)
            for tw, _s, x, k in STAYS for _ in (1, 2)]


def test_the_mass_along_x_is_the_sum_of_the_members() -> None:
    """A unit translation along x of every free ``ux`` (the slaves follow): ``r^T M r`` is the
    deck (20.5 t/m over 190 m), the legs (41.6 t/m, 4 x 70 m), the crossbeams (23.5 t/m, 4 x
    20 m) and the stays (uniform: 50 kg/m times their lengths by Pythagoras; sized: their
    masses), but for the foundation elements (18.5 m), whose foot is held: across them only
    ``156 mL / 420`` of their ``mL`` moves."""
    foot = 4 * 41600.0 * 18.5 * (1 - 156 / 420)
    members = 20500.0 * 190.0 + 41600.0 * 4 * 70.0 + 23500.0 * 4 * 20.0
    for kw, stays in (({"cable_section": UNIFORM}, 50.0 * np.array(stay_lengths())),
                      ({}, None)):
        sub = small(**kw)
        if stays is None:
            stays = np.asarray(sub.info["stay_mass"]) * stay_lengths()
        r = (np.array(sub.rows.kind) == "ux").astype(float)
        assert r @ (sub.M @ r) == pytest.approx(members + stays.sum() - foot, rel=1e-12)
    # an A tower: the stays 10 m longer across; its legs inclined (the foot's share differs),
    # so only the stays' part is compared: the same bridge with massless stays
    sub = small(tower_shape="A", cable_section=UNIFORM)
    bare = small(tower_shape="A", cable_section={**UNIFORM, "mass": 0.0})
    r = (np.array(sub.rows.kind) == "ux").astype(float)
    assert r @ ((sub.M - bare.M) @ r) == pytest.approx(50.0 * sum(stay_lengths("A")), rel=1e-12)


def test_the_defaults_are_the_documented_bridge() -> None:
    """``cable_stayed_bridge()`` is the documented default (docs/bridges3d.md): 400 + 2 x 180
    m, towers 100 m above the deck on foundations 40 m below, planes 20 m apart, 20 stays a
    plane a tower with the first 20 m from the tower and 2.5 m apart on the tower, the lower
    crossbeam 3 m below the deck, two elements between anchorages (263 nodes, 182 beams, 80
    stays, 1061 DOFs), 3 t/m superimposed; and its switches as given: Ernst's modulus, the
    deck's geometric stiffness, g = 9.81 (the same K)."""
    sub = cable_stayed_bridge()
    I = sub.info
    assert (I["main_span"], I["side_span"], I["length"], I["towers_x"]) == (
        400.0, 180.0, 760.0, [180.0, 580.0])
    assert (I["nodes"], I["elements"], I["dofs"]) == (
        263, {"beam": 182, "truss": 0, "cable": 80}, 1061)
    xyz = np.array([n[1:] for n in I["tables"]["nodes"]])
    assert xyz[:, 2].max() == 100.0 and xyz[:, 2].min() == -40.0
    assert sorted(set(xyz[:, 1])) == [-10.0, 0.0, 10.0]
    st = I["stays"]
    assert sorted({s["z_tower"] for s in st}) == pytest.approx([98.0 - 2.5 * k for k in
                                                               range(9, -1, -1)], abs=1e-12)
    assert min(abs(s["x"] - 180.0) for s in st) == pytest.approx(20.0, abs=1e-9)
    xyz_of_id = xyz_of(I["tables"])
    bearings = [xyz_of_id[lk["slave"]] for lk in I["tables"]["links"]
                if lk["kinds"] != "ux uy uz"]
    assert bearings == [(180.0, 0.0, -3.0), (580.0, 0.0, -3.0)]
    assert sections_of(sub)["deck"]["mass"] == 20500.0
    assert I["deck_deflection_limit"] == 400.0 / 5000
    same = cable_stayed_bridge(ernst=True, deck_geometric=True, g=9.81, x_start=0.0)
    assert abs(sub.K - same.K).max() == 0.0


def test_the_switches_of_the_small_bridge() -> None:
    """The small bridge's defaults are its switches as given (``ernst``, ``deck_geometric``,
    ``g``, ``x_start``, ``anchor_pier``, ``tower_bearing``, semi-fan H towers); each other
    value changes K (by 2.5e-7, 3.8e-6 and 2.9e-5 of its largest entry; round-off 1e-16)."""
    sub = small()
    same = small(ernst=True, deck_geometric=True, g=9.81, x_start=0.0, anchor_pier=True,
                 tower_bearing="vertical", tower_shape="H", arrangement="semi-fan",
                 auxiliary_piers=(), superimposed_polar=3000.0 * 20.0**2 / 12)
    assert abs(sub.K - same.K).max() == 0.0 and abs(sub.M - same.M).max() == 0.0
    for kw in ({"ernst": False}, {"deck_geometric": False}, {"g": 9.0}):
        other = small(**kw)
        assert other.n == sub.n and abs(sub.K - other.K).max() > 1e-8 * abs(sub.K).max()


# --------------------------------------------------------------------------- refusals


@pytest.mark.parametrize(("kw", "message"), [
    ({"tower_shape": "B"}, "tower_shape must be 'H', 'A' or 'single', got 'B'"),
    ({"arrangement": "harp"}, "arrangement must be 'semi-fan' or 'fan', got 'harp'"),
    ({"tower_bearing": "fixed"}, "tower_bearing must be 'vertical' or 'lateral', got 'fixed'"),
    ({"stays_per_plane": 3}, "stays_per_plane must be even and >= 2 (half on each side of a "
     "tower), got 3"),
    ({"stays_per_plane": 0}, "stays_per_plane must be even and >= 2 (half on each side of a "
     "tower), got 0"),
    ({"stays_per_plane": 1}, "stays_per_plane must be even and >= 2 (half on each side of a "
     "tower), got 1"),
    ({"elements_between_anchorages": 0}, "elements_between_anchorages must be >= 1"),
    *[({k: v}, f"{k} must be > 0, got {v}") for k in (
        "main_span", "side_span", "tower_height", "deck_width", "first_stay", "anchor_spacing",
        "pier_height", "bearing_depth") for v in (0.0, -1.0, math.nan)],
    ({"first_stay": 45.0}, "first_stay must be shorter than half the main span and the side "
     "span"),
    ({"main_span": 80.0, "first_stay": 40.0}, "first_stay must be shorter than half the main "
     "span and the side span"),
    ({"tower_height": 13.4}, "the anchorage zone (stays_per_plane / 2 levels anchor_spacing "
     "apart) does not fit on the tower above the deck"),
    ({"cable_section": {"E": 195e9, "A": 0.005}}, "cable_section needs E, A, mass (uniform "
     "stays) or E, stress, density"),
    ({"cable_section": {"A": 0.005, "mass": 50.0}}, "cable_section needs E, A, mass (uniform "
     "stays) or E, stress, density"),
    ({"auxiliary_piers": (45.0,)}, "auxiliary pier at 45.0 m from the end is not in a side "
     "span"),
    ({"auxiliary_piers": (0.0,)}, "auxiliary pier at 0.0 m from the end is not in a side span"),
    ({"auxiliary_piers": (10.0, -1.0)}, "auxiliary pier at -1.0 m from the end is not in a "
     "side span"),
    ({"auxiliary_piers": (25.0 + 5e-7,)}, "an auxiliary pier at x = 25.0000005 coincides with a "
     "stay anchorage"),
    ({"auxiliary_piers": (10.0, 25.0 - 5e-7)}, "an auxiliary pier at x = 24.9999995 coincides "
     "with a stay anchorage"),
    ({"first_stay": 44.0}, "the dead-load state needs stay 2 (tower 1, main span, plane y = 10,"
     " deck x = 93.00 m) in compression (T = -8.434e+06 N): 8 stay(s) cannot hold the deck "
     "level; change the layout (first_stay, spans, supports)"),
])
def test_the_refusals_whole(kw, message) -> None:
    """Each refusal of the parameters, its message whole (the small bridge otherwise)."""
    with pytest.raises(ValueError) as exc:
        small(**kw)
    assert str(exc.value) == message


def test_the_bounds_of_the_refusals() -> None:
    """What is just inside the bounds is built: two stays a plane; the anchorage zone's lowest
    level exactly 9 m above the deck (a tower of ``13.5 - 2 - 2.5``), and below it for a fan;
    an auxiliary pier 44 m and 1 m from the ends and 2e-6 m beside an anchorage is not refused as
    coinciding (here its stays then push); lengths of 1 m."""
    assert small(stays_per_plane=2, first_stay=40.0).info["elements"]["cable"] == 8
    st = small(tower_height=13.5).info["stays"]
    assert (st[0]["z_tower"], st[2]["z_tower"]) == (9.0, 11.5)
    fan = small(tower_height=13.4, arrangement="fan")
    assert {s["z_tower"] for s in fan.info["stays"]} == {13.4}
    assert len(small(auxiliary_piers=(44.0,)).info["tables"]["supports"]) == 2 + 2 + 4
    assert len(small(auxiliary_piers=(1.0,)).info["tables"]["supports"]) == 2 + 2 + 4
    with pytest.raises(ValueError, match="in compression"):
        small(auxiliary_piers=(25.0 + 2e-6,))
    # lengths of 1 m are lengths (the bound is > 0)
    xyz = np.array([n[1:] for n in small(bearing_depth=1.0, anchor_spacing=1.0).info["tables"][
        "nodes"]])
    assert -1.0 in xyz[:, 2] and 27.0 in xyz[:, 2]


def test_a_sagging_deck_warns() -> None:
    """A deck of ``Iy`` = 0.001 m^4 sags 0.417 m between its anchorages: more than main_span /
    5000 = 0.02 m, a warning with both numbers, attributed to the line that called the
    generator (``stacklevel=2``: this file); the default deck does not warn. Under mutmut the
    generator is called through its trampoline, one frame more, so the frame is not checked
    there (the two ``stacklevel`` mutants were checked by hand against this test)."""
    import ttbs.model.bridges3d as b3

    with pytest.warns(UserWarning) as rec:
        sub = cable_stayed_bridge(**SMALL, deck_section={"Iy": 0.001})
    if not hasattr(b3, "x_cable_stayed_bridge__mutmut_orig"):  # not under mutmut
        assert [w.filename for w in rec] == [__file__]
    assert [str(w.message) for w in rec] == [
        "cable-stayed bridge: the dead-load deck deflection 0.417 m exceeds main_span / 5000 = "
        "0.02 m (refine the mesh or stiffen the deck)"]
    assert sub.info["deck_deflection"] == pytest.approx(0.417, abs=5e-4)
    assert sub.info["deck_deflection_limit"] == 0.02
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        small()


# --------------------------------------------------------------------------- the dead-load state


def dead_load_check(sub, g: float = 9.81, ernst: bool = True, deck_geometric: bool = True):
    """Rebuild the model from its tables without the stays, load it with its weight (the
    frames' consistent weight, ``_Frame.gravity_full``) and with the stays' forces ``T_i``
    along their chords and half their weight at each end, solve: returns the deck anchorages'
    ``uz``, the anchor stays' tower ``ux``, the displacements (full numbering, with the frame)
    and the axial forces; and the dynamic K rebuilt from the pieces."""
    t, I = sub.info["tables"], sub.info
    secs = [s for s in t["sections"] if not s["name"].startswith("stay")]
    beams = [e for e in t["elements"] if e[1] == "beam"]
    fr = _build(t["nodes"], beams, secs, t["supports"], t["links"], (), t["deck"])
    tab = fr.table
    at = {int(n): i for i, n in enumerate(fr.ids)}
    Kb, Mb, db = fr.beam_blocks()
    K0 = tab.reduce(fr.full([(db, Kb)]))
    f = fr.gravity_full([(db, Mb)], g)
    T, mass = np.asarray(I["tensions"]), np.asarray(I["stay_mass"])
    ends = []
    for i, e in enumerate(e for e in t["elements"] if e[1] == "cable"):
        a, b = at[e[2]], at[e[3]]
        d = fr.xyz[b] - fr.xyz[a]
        L = np.linalg.norm(d)
        for node, sign in ((a, 1.0), (b, -1.0)):
            for c in range(3):
                j = tab.full_index[node, c]
                if j >= 0:
                    f[j] += sign * T[i] * d[c] / L - (g * mass[i] * L / 2 if c == 2 else 0.0)
        ends.append((a, b))
    u = sp.linalg.spsolve(sp.csc_matrix(K0), tab.reduce_vector(f))
    uf = fr.expand(u)
    anchor = set(I["anchor_stays"])
    uz = np.array([uf[tab.full_index[a, 2]] for i, (a, _b) in enumerate(ends) if i not in anchor])
    ux = np.array([uf[tab.full_index[b, 0]] for i, (_a, b) in enumerate(ends) if i in anchor])
    N = fr.beam_axial(u)
    # the dynamic stiffness from the tables with the stays: elastic + stays + frames' K_g(N)
    full = _build(t["nodes"], t["elements"], t["sections"], t["supports"], t["links"], (),
                  t["deck"])
    Kb2, _, db2 = full.beam_blocks()
    Kc, _, dc = full.bar_blocks("cable", ernst=ernst, g=g)
    on_deck = np.isin(full.beam["n"], full.deck).all(axis=1)
    Kg = full.beam_geometric(np.where(on_deck & (not deck_geometric), 0.0, N))
    K = full.table.reduce(full.full([(db2, Kb2), (dc, Kc), (db2, Kg)]))
    K = 0.5 * (K + K.T)
    return SimpleNamespace(uz=uz, ux=ux, uf=uf, fr=fr, N=N, K=K, on_deck=on_deck)


@pytest.mark.parametrize("kw", [
    {}, {"cable_section": UNIFORM}, {"tower_shape": "A"}, {"arrangement": "fan"},
    {"tower_shape": "single", "deck_section": {"J": 5.0}},
    {"tower_bearing": "lateral", "auxiliary_piers": (10.0,), "x_start": 10.0},
    {"anchor_pier": False}, {"stays_per_plane": 2, "first_stay": 40.0},
    {"g": 9.0, "ernst": False, "deck_geometric": False}, {"g": 9.0},
])
def test_the_tensions_hold_the_deck_level(kw) -> None:
    """The stays' tensions, rebuilt into loads on the stay-less model with its weight, leave
    every deck anchorage where it was (``|uz|`` below 2e-11 of the largest displacement: the
    zero-displacement method's conditions; measured up to 3.8e-12) and the anchor stays' tower
    anchorages too along x (2e-12; measured 3.2e-13); ``info``'s deflection, tower-top ``ux``
    and most compressive axial forces are those of this solution (to 1e-11; measured 5e-13);
    K is the tables' elastic stiffness plus the stays' (with Ernst's modulus, ``g``) plus the
    frames' geometric stiffness of these axial forces (to 1e-16 of its largest entry; measured
    9e-18)."""
    sub = small(**kw)
    g = kw.get("g", 9.81)
    c = dead_load_check(sub, g=g, ernst=kw.get("ernst", True),
                        deck_geometric=kw.get("deck_geometric", True))
    scale = np.abs(c.uf).max()
    assert scale > 1e-3
    assert np.abs(c.uz).max() < 2e-11 * scale
    I = sub.info
    # the anchor stays: the back stays at the end piers, one a plane a tower
    ends = (kw.get("x_start", 0.0), kw.get("x_start", 0.0) + 190.0)
    want = [i for i, s in enumerate(I["stays"]) if s["side"] == "back" and s["x"] in ends]
    if kw.get("anchor_pier", True) is False or kw.get("stays_per_plane") == 2:
        assert I["anchor_stays"] == [] and want == []  # none: and no stay at the end piers
    else:
        assert I["anchor_stays"] == want
        assert len(want) == (2 if kw.get("tower_shape") == "single" else 4)
    assert len(c.ux) == len(I["anchor_stays"])
    if len(c.ux):
        assert np.abs(c.ux).max() < 2e-12 * scale
    tab = c.fr.table
    assert I["deck_deflection"] == pytest.approx(np.abs(c.uf[tab.full_index[c.fr.deck, 2]]).max(),
                                                 rel=1e-11)
    assert I["anchorage_residual"] < 2e-11 * scale
    top = np.flatnonzero(np.isclose(c.fr.xyz[:, 2], 30.0))
    assert I["tower_top_ux"] == pytest.approx(np.abs(c.uf[tab.full_index[top, 0]]).max(),
                                              rel=1e-11, abs=2e-12 * scale)
    assert I["tower_axial_min"] == pytest.approx(c.N[~c.on_deck].min(), rel=1e-11)
    assert I["deck_axial_min"] == pytest.approx(c.N[c.on_deck].min(), rel=1e-11)
    assert abs(sub.K - c.K).max() < 1e-16 * abs(c.K).max()


@pytest.mark.parametrize("shape", ["H", "A", "single"])
def test_levels_of_many_decimals(shape) -> None:
    """Levels that are not round numbers (anchorages 7/3 m apart, the bearing 10/3 m below
    the deck, foundations 121/3 m below): the anchorages at ``28 - 7/3`` and 28 m, the upper
    crossbeam or apex 4 m below the lowest, the foundations held, the bearing node under each
    tower; the element ids 1, 2, ... in the tables' order."""
    kw = {"deck_section": {"J": 5.0}} if shape == "single" else {}
    sub = small(tower_shape=shape, anchor_spacing=7 / 3, bearing_depth=10 / 3,
                pier_height=121 / 3, **kw)
    t = sub.info["tables"]
    xyz = xyz_of(t)
    planes = 1 if shape == "single" else 2
    assert [s["z_tower"] for s in sub.info["stays"]] == pytest.approx(
        [[28 - 7 / 3, 28.0][k] for _t, _s, _x, k in STAYS for _ in range(planes)], abs=1e-9)
    found = [xyz[s["node"]] for s in t["supports"] if s["fixed"] == SIX]
    assert len(found) == (2 if shape == "single" else 4)
    assert all(p[2] == pytest.approx(-121 / 3, abs=1e-9) for p in found)
    bearing = [xyz[lk["slave"]] for lk in t["links"] if lk.get("kinds") not in (None, "ux uy uz")]
    assert close(bearing, [(45.0, 0.0, -10 / 3), (145.0, 0.0, -10 / 3)])
    z = {round(p[2], 6) for p in xyz.values()}
    assert (shape == "single") != (round(28 - 7 / 3 - 4, 6) in z)
    assert [e[0] for e in t["elements"]] == list(range(1, len(t["elements"]) + 1))
    assert [n[0] for n in t["nodes"]] == list(range(1, len(t["nodes"]) + 1))


@pytest.mark.parametrize("kw", [{}, {"cable_section": UNIFORM}], ids=["sized", "uniform"])
def test_tensions_that_do_not_hold_the_deck_are_refused(kw, monkeypatch) -> None:
    """The checks after the tensions' solve, on tensions made wrong on purpose (the solve of
    the stays' conditions wrapped so that it returns its ``T`` scaled or one entry replaced):
    the conditions' residual is then ``delta max|b|`` exactly (``b`` the right-hand side the
    solve was given: the conditions are linear in ``T``, with the sized stays' mass ``rho
    T / sigma`` too). A residual of 3e-6 of the dead-load state's largest displacement
    (``dead_load_check``'s, 0.05 to 0.3 m here, so the bound's 1e-3 m floor is not what
    decides) is refused, message whole; 0.3e-6 is accepted, ``anchorage_residual`` that value
    (measured to 1e-6 of it). A tension of exactly 0 is refused as compression (the stay's
    name and place whole); one of 0.5 N passes that check (a tension) and is refused as not
    holding the deck. No layout was found whose conditions conflict by themselves (the A
    tower's shared anchorage gives two equal, consistent rows), so the refusals are reached
    this way. It would catch the bound's factor, its scale or floor, ``T <= 0`` as ``< 0`` or
    ``<= 1``, and either message."""
    import re

    sub = small(**kw)
    scale = float(np.abs(dead_load_check(sub).uf).max())
    assert 1e-3 < scale < 0.3
    lstsq = np.linalg.lstsq
    seen: dict[str, float] = {}

    def wrong(delta: float, entry: tuple[int, float] | None = None):
        def solve(A, b, rcond=None):  # noqa: ANN001, ANN202
            T, *rest = lstsq(A, b, rcond=rcond)
            seen["b"] = float(np.abs(b).max())
            T = T * (1.0 + delta)
            if entry is not None:
                T[entry[0]] = entry[1]
            return (T, *rest)
        return solve

    monkeypatch.setattr(np.linalg, "lstsq", wrong(0.0))
    assert small(**kw).info["anchorage_residual"] < 1e-11 * scale
    bmax = seen["b"]
    monkeypatch.setattr(np.linalg, "lstsq", wrong(3e-6 * scale / bmax))
    with pytest.raises(ValueError, match="^the dead-load conditions cannot all hold") as err:
        small(**kw)
    m = re.fullmatch(r"the dead-load conditions cannot all hold \(residual (\S+) m\): two stays "
                     r"share one condition; change the layout", str(err.value))
    assert m is not None, str(err.value)
    assert float(m.group(1)) == pytest.approx(3e-6 * scale, rel=5e-3)  # 3 digits printed
    monkeypatch.setattr(np.linalg, "lstsq", wrong(0.3e-6 * scale / bmax))
    assert small(**kw).info["anchorage_residual"] == pytest.approx(0.3e-6 * scale, rel=1e-4)
    monkeypatch.setattr(np.linalg, "lstsq", wrong(0.0, (2, 0.0)))
    with pytest.raises(ValueError, match="^the dead-load state needs stay 2 ") as err:
        small(**kw)
    assert {k: sub.info["stays"][2][k] for k in ("tower", "side", "plane_y", "x")} == {
        "tower": 1, "side": "main", "plane_y": 10.0, "x": 85.0}
    assert str(err.value) == (
        "the dead-load state needs stay 2 (tower 1, main span, plane y = 10, deck x = 85.00 m) "
        "in compression (T = 0 N): 1 stay(s) cannot hold the deck level; change the layout "
        "(first_stay, spans, supports)")
    monkeypatch.setattr(np.linalg, "lstsq", wrong(0.0, (2, 0.5)))
    with pytest.raises(ValueError, match=r"^the dead-load conditions cannot all hold"):
        small(**kw)
