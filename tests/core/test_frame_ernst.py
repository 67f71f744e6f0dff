"""A frame bridge's ``ernst`` key reaches its cables (``bridge_substructure``): the frame
example with one inclined cable added, built with and without Ernst's modulus, against the
closed form of the cable's axial stiffness."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from ttbs.case import Case, load_case
from ttbs.model.bridges import bridge_substructure

ROOT = Path(__file__).resolve().parents[2]
E, A, MASS, T = 1.95e11, 5.0e-3, 40.0, 2.0e5  # a 50 cm2 strand, 40 kg/m, under 200 kN


def test_a_frame_bridge_passes_ernst_to_its_cables(tmp_path) -> None:
    """A cable from deck node 13 (x = 50 m) to an anchor held at (30, 0, 20) m: horizontal
    projection 20 m, chord 28.28 m along ``e = (-1, 0, 1)/sqrt(2)``. The two models' stiffness
    differs only in the deck node's translations, by ``(E_eq - E) A / L e e^T`` with
    ``E_eq = E / (1 + (w L_h)^2 A E / (12 T^3))`` (``w = 40 g``: 0.59 of ``E``). To 1e-9."""
    src = ROOT / "examples/frame_bridge"
    for name in ("nodes.csv", "elements.csv"):
        shutil.copy(src / name, tmp_path / name)
    with open(tmp_path / "nodes.csv", "a") as f:
        f.write("100,30.0,0.0,20.0\n")
    with open(tmp_path / "elements.csv", "a") as f:
        f.write(f"100,cable,13,100,strand,{T}\n")
    base = load_case(str(src / "case.toml"))
    raw = dict(base.raw)
    b = dict(raw["bridge"])
    b["sections"] = [*b["sections"], {"name": "strand", "E": E, "A": A, "mass": MASS}]
    b["supports"] = [*b["supports"], {"node": 100, "fixed": "ux uy uz"}]
    K = {}
    for ernst in (False, True):
        case = Case({**raw, "bridge": {**b, "ernst": ernst}}, tmp_path)
        assert case.bridge.ernst is ernst
        sub = bridge_substructure(case.bridge, 0.0, tmp_path, [], bare=True)
        K[ernst] = sub.K.toarray()
        rows = sub.rows
    D = K[True] - K[False]
    at = {k: i for i, (n, k) in enumerate(zip(rows.node, rows.kind, strict=True)) if n == 13}
    idx = [at["ux"], at["uy"], at["uz"]]
    L_h, L = 20.0, float(np.hypot(20.0, 20.0))
    w = MASS * 9.81
    E_eq = E / (1.0 + (w * L_h) ** 2 * A * E / (12.0 * T**3))
    assert 0.5 < E_eq / E < 0.7
    e = np.array([-1.0, 0.0, 1.0]) / np.sqrt(2.0)
    expect = (E_eq - E) * A / L * np.outer(e, e)
    np.testing.assert_allclose(D[np.ix_(idx, idx)], expect, rtol=1e-9, atol=1e-9 * abs(
        expect).max())
    D[np.ix_(idx, idx)] = 0.0
    assert np.abs(D).max() <= 1e-9 * abs(expect).max()
