"""The track's masses on the deck: which bridge layer is lumped, and a massless layer's
share of the track's mass a bay, each against the numbers by hand."""

from __future__ import annotations

import numpy as np
import pytest

from ttbs.case import load_case
from ttbs.model.structure import _lumped_masses, _sleepers, track_mass_per_sleeper

PAD = {"name": "pad", "k": 1.3e8, "c": 1.5e5, "mass": 251.0}
BALLAST = {"name": "ballast", "k": 2.755e8, "c": 1.176e5, "mass": 1062.8, "lump": True}


def test_the_lumped_layer_is_the_last_of_three() -> None:
    """Three bridge layers (pad, a 50 kg mat, the lumped ballast): the mass lumped on the deck
    is the last layer's, 1062.8 kg at every sleeper between the deck's ends (the default's
    three 32 m spans from x = 30 m: the sleepers every 0.6 m from 30.0 to 126.0 m, both ends
    included, 161 of them)."""
    mat = {"name": "mat", "k": 5.0e8, "c": 1.0e5, "mass": 50.0}
    case = load_case("default").with_updates({"track.bridge_layers": [PAD, mat, BALLAST]})
    track = case.track
    assert [lay.name for lay in track.bridge_layers] == ["pad", "mat", "ballast"]
    (x, mass), = _lumped_masses(case, track, 30.0, 126.0)
    assert mass == 1062.8
    xs = _sleepers(case, track)
    assert np.array_equal(x, xs[(xs >= 30.0 - 1e-9) & (xs <= 126.0 + 1e-9)])
    assert len(x) == 161 and x[0] == pytest.approx(30.0) and x[-1] == pytest.approx(126.0)
    # a last layer not lumped: nothing on the deck
    plain = {k: v for k, v in BALLAST.items() if k not in ("lump", "mass")}
    case2 = load_case("default").with_updates({"track.bridge_layers": [PAD, mat, plain]})
    assert _lumped_masses(case2, case2.track, 30.0, 126.0) == []


def test_a_massless_bridge_layer_adds_nothing_to_the_bay() -> None:
    """The track's mass over one 0.6 m bay on the bridge: the rail's 121.28 kg/m over the bay
    plus each bridge layer's mass; a layer given without mass adds nothing (the pad alone:
    72.768 + 251 kg)."""
    ballast = {k: v for k, v in BALLAST.items() if k not in ("lump", "mass")}
    case = load_case("default").with_updates({"track.bridge_layers": [PAD, ballast]})
    assert case.track.bridge_layers[1].mass is None
    assert track_mass_per_sleeper(case.track) == pytest.approx(121.28 * 0.6 + 251.0,
                                                               rel=1e-14)
    full = load_case("default").track
    assert track_mass_per_sleeper(full) == pytest.approx(121.28 * 0.6 + 251.0 + 1062.8,
                                                         rel=1e-14)
