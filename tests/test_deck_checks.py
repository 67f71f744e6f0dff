"""The deck checks against hand results: the twist over 3 m of a 3D girder under an eccentric
force (St Venant torsion of a beam with fork supports), none under a centred one; the end
rotations of simply supported spans and the angle at their joint (beam theory); the limits
by speed class and span of made-up results; ``ttbs check --json``."""

import json

import numpy as np
import pytest
import xarray as xr

import ttbs
from tests.cli_small import run_cli
from ttbs.assess import check_result, deck_twist, deflection, end_rotation

L, G, J, P, GAUGE = 30.0, 1.44e10, 24.0, 1.0e5, 1.435
SECTION = {"E": 3.45e10, "G": G, "A": 8.89, "Iy": 10.95, "Iz": 95.0, "J": J,
           "mass": 33900.0, "mass_polar": 4.0e5}


def _girder(offset: float, **extra) -> dict:
    """One 30 m span of ten 3 m elements (fork supports), a force P crawling over it at
    10 m/s on a track ``offset`` m off the deck axis (no track model: the wheels on the deck
    at offset +- gauge / 2)."""
    case = {"train": {"speed": 10.0, "head": 0.0, "vehicles": [
                {"type": "moving-force", "axles": [{"offset": 0.0, "load": P}],
                 "length": 1.0}]},
            "bridge": {"model": "girder3d", "spans": [L], "track_offset": offset,
                       "section": SECTION, "elements_per_span": 10},
            "solver": {"dt": 1e-3}}
    for k, v in extra.items():
        case.setdefault(k, {}).update(v)
    return case


def _twist_by_hand(x: np.ndarray, e: float) -> np.ndarray:
    """Largest twist over [x, x + 3] as the torque T = P e crosses the span: the rotation
    under a torque at a is T (L - a) x / (GJ L) before a and T a (L - x) / (GJ L) after it
    (fork supports), linear in a inside the base, so the largest change over 3 m is
    3 T max(L - x - 3, x) / (GJ L) times the gauge; nothing over a base off the span."""
    T = P * e
    out = 3 * GAUGE * T * np.maximum(L - x - 3, x) / (G * J * L)
    return np.where((x >= 0) & (x <= L - 3), out, 0.0)


def test_twist_of_an_eccentric_force_against_st_venant_torsion() -> None:
    """Static run (the force standing at every position of the run): the closed form at
    every base, to 1e-9 (measured 4.7e-16: the frame element's linear torsion is exact for
    torques at its nodes, and the force passes every node). The run itself at 10 m/s (speed
    parameter of the first torsion mode v / (2 f L) = 0.011) is 1.05 % above it (measured),
    within a band of 0.2 to 3 %. The check reports it in mm against 1.5 mm (36 km/h: the
    class v <= 120 km/h has 4.5 mm)."""
    e = 2.0
    ds = ttbs.simulate(_girder(e)).dataset
    x = ds["twist_x"].values
    np.testing.assert_allclose(x, np.arange(-3.0, L + 1, 3.0))
    want = _twist_by_hand(x, e)
    np.testing.assert_allclose(ds["deck_twist_static_peak"].values, want, rtol=1e-9,
                               atol=1e-9 * want.max())
    ratio = ds["deck_twist_peak"].values.max() / want.max()
    assert 1.002 < ratio < 1.03
    (tw, total) = deck_twist(ds)
    assert (tw.key, tw.unit, tw.limit, tw.where) == ("deck_twist", "mm", 4.5, "x 0 to 3 m")
    assert tw.value == pytest.approx(1e3 * ds["deck_twist_peak"].values.max(), rel=1e-12)
    assert (total.key, total.value, total.limit) == ("deck_twist_total", tw.value, 7.5)


def test_a_centred_force_twists_nothing() -> None:
    """On the deck axis the force makes no torque: the twist is zero (exactly, measured: the
    girder's bending and torsion are uncoupled) in the run and the static run."""
    ds = ttbs.simulate(_girder(0.0)).dataset
    assert np.abs(ds["deck_twist_peak"].values).max() < 1e-15
    assert np.abs(ds["deck_twist_static_peak"].values).max() < 1e-15
    assert float(ds["displacement_min"][0]) < -1e-4  # it does bend the girder


@pytest.mark.parametrize("method", ["uts", "mts"])
def test_twist_of_the_run_equals_the_rotation_probes(method) -> None:
    """The twist recorded in displacement only (UTS; MTS with a 3D track, the bridge on the
    coarse side, interpolated in its windows) equals the gauge times the difference of two
    ``rx`` probes 3 m apart, recorded as probes at every step (``output.every = 1``), to
    round-off."""
    extra = {"output": {"every": 1, "probes": [
        {"name": "a", "x": 6.0, "component": "rx"}, {"name": "b", "x": 9.0,
                                                     "component": "rx"}]}}
    case = _girder(2.0, **extra)
    if method == "mts":
        case["solver"].update({"method": "mts", "ratio": 2, "partition": "bridge"})
        case["track"] = {"model": "layered3d", "offset": 2.0, "approach": [6.0, 6.0]}
        del case["bridge"]["track_offset"]
        for p in case["output"]["probes"]:
            p["x"] += 6.0
    ds = ttbs.simulate(case).dataset
    d = ds["displacement"].values
    want = GAUGE * np.abs(d[1] - d[0]).max()
    j = int(np.flatnonzero(np.isclose(ds["twist_x"].values, ds["probe_x"].values[0]))[0])
    assert float(ds["deck_twist_peak"][j]) == pytest.approx(want, rel=1e-9)


def _beam(spans: list[float], axles: list[float]) -> dict:
    EI = 3.777e11
    return {"train": {"speed": 5.0, "head": 0.0, "vehicles": [
                {"type": "moving-force", "axles": [{"offset": a, "load": P} for a in axles],
                 "length": max(axles) + 1.0}]},
            "bridge": {"model": "beam", "spans": spans, "EI": EI, "mass": 3e4,
                       "elements_per_span": 20},
            "solver": {"dt": 2e-3}}


@pytest.mark.filterwarnings("ignore:solver.dt")  # a static-like run: the bridge band unresolved
def test_end_rotations_and_the_joint_of_two_spans_against_beam_theory() -> None:
    """Two simply supported 20 m spans, two forces P 20 m apart. A span's end under P at a
    from its left end turns by P a b (L + b) / (6 EI L) (left) and P a b (L + a) / (6 EI L)
    (right), b = L - a: at the abutments the largest is P L^2 / (9 sqrt(3) EI) (at
    a = L (1 - 1/sqrt 3)); at the joint both spans are loaded at the same a and the angle
    between them is P a b / (2 EI), largest P L^2 / (8 EI) at midspan. The static run, to
    1e-6 (measured 3.6e-7: the positions are sampled every 1 cm); the run at 5 m/s (speed
    parameter 0.02) within 0.1 to 5 % above it (measured 0.24 to 0.40 %); the abutment's
    rotation of the run equals an ``ry`` probe at the deck's start."""
    EI, Ls = 3.777e11, 20.0
    case = _beam([Ls, Ls], [0.0, Ls])
    case["output"] = {"every": 1, "probes": [{"name": "start", "x": 0.0, "component": "ry"}]}
    ds = ttbs.simulate(case).dataset
    assert ds["deck_end_kind"].values.tolist() == ["abutment", "joint", "abutment"]
    np.testing.assert_allclose(ds["deck_end_x"].values, [0.0, Ls, 2 * Ls])
    abut = P * Ls**2 / (9 * np.sqrt(3) * EI)
    joint = P * Ls**2 / (8 * EI)
    np.testing.assert_allclose(ds["end_rotation_static_peak"].values, [abut, joint, abut],
                               rtol=1e-6)
    ratio = ds["end_rotation_peak"].values / np.array([abut, joint, abut])
    assert np.all((ratio > 1.001) & (ratio < 1.05)), ratio
    assert float(ds["end_rotation_peak"][0]) == pytest.approx(
        np.abs(ds["displacement"].values[0]).max(), rel=1e-12)
    rows = end_rotation(ds)
    assert [(r.limit, r.ok) for r in rows] == [(6.5e-3, True), (10e-3, True), (6.5e-3, True)]


def _made_up(v_kmh: float) -> xr.Dataset:
    """A result by hand: probes at 10 m (span 0-20 m, 40 mm down) and 30 m (span 20-50 m,
    10 mm down), a twist of 2.0 mm over 3 m with 0.4 mm of the rails' own, an abutment
    rotation of 5e-3 rad and a joint angle of 6e-3 rad."""
    n = 3
    return xr.Dataset(
        {"displacement_min": ("probe", [-0.04, -0.01]),
         "deck_twist_peak": ("twist", [1.0e-3, 2.0e-3]),
         "deck_twist_static_peak": ("twist", [0.9e-3, 1.8e-3]),
         "end_rotation_peak": ("deck_end", [5e-3, 6e-3]),
         "displacement": (("probe", "time"), np.zeros((2, n))),
         "acceleration": (("probe", "time"), np.zeros((2, n))),
         "contact_force": (("wheelset", "time"), np.ones((1, n))),
         "contact_force_min": ("wheelset", [1.0]),
         "contact_loss_count": ("wheelset", [0])},
        coords={"probe": ["a", "b"], "probe_x": ("probe", [10.0, 30.0]),
                "probe_on": ("probe", ["bridge", "bridge"]),
                "probe_component": ("probe", ["uz", "uz"]), "time": np.arange(n) * 1e-3,
                "twist_x": ("twist", [4.0, 7.5]), "deck_end_x": ("deck_end", [0.0, 20.0]),
                "deck_end_kind": ("deck_end", ["abutment", "joint"]),
                "wheelset": [0], "wheelset_kind": ("wheelset", ["force"])},
        attrs={"speed": v_kmh / 3.6, "deck_segments": [0.0, 20.0, 20.0, 50.0],
               "track_twist_peak": 0.4e-3, "twist_base": 3.0, "ttbs_version": "test"})


@pytest.mark.parametrize(("v", "twist_limit", "twist_ok", "rot_limits", "rot_ok"), [
    (100.0, 4.5, True, (6.5e-3, 10e-3), (True, True)),
    (150.0, 3.0, True, (6.5e-3, 10e-3), (True, True)),
    (200.0, 3.0, True, (3.5e-3, 5e-3), (False, False)),
    (250.0, 1.5, False, (3.5e-3, 5e-3), (False, False))])
def test_limits_by_speed_class(v, twist_limit, twist_ok, rot_limits, rot_ok) -> None:
    """Twist: 4.5 mm up to 120 km/h, 3.0 up to 200, 1.5 above; end rotations: 6.5e-3 and
    10e-3 rad up to 160 km/h, 3.5e-3 and 5e-3 above. The total twist is 2.0 + 0.4 mm
    against 7.5."""
    ds = _made_up(v)
    tw, total = deck_twist(ds)
    assert (tw.value, tw.limit, tw.ok, tw.where) == (pytest.approx(2.0), twist_limit,
                                                     twist_ok, "x 7.5 to 10.5 m")
    assert (total.value, total.limit, total.ok) == (pytest.approx(2.4), 7.5, True)
    rows = end_rotation(ds)
    assert tuple(r.limit for r in rows) == rot_limits
    assert tuple(r.ok for r in rows) == rot_ok
    # the line speed chooses the class when given
    assert deck_twist(ds, speed_kmh=100.0)[0].limit == 4.5


def test_deflection_against_l_over_600_of_its_span() -> None:
    """40 mm on a 20 m span (limit 33.3 mm) fails, 10 mm on a 30 m span (50 mm) passes."""
    a, b = deflection(_made_up(100.0))
    assert (a.where, a.value, a.limit, a.ok) == ("a", pytest.approx(40.0),
                                                 pytest.approx(20e3 / 600), False)
    assert (b.where, b.value, b.limit, b.ok) == ("b", pytest.approx(10.0),
                                                 pytest.approx(50.0), True)
    assert a.note == "L/500; span 20 m"


def test_check_json_has_the_contract_names(tmp_path) -> None:
    from ttbs.results import write_netcdf

    f = tmp_path / "r.nc"
    write_netcdf(_made_up(250.0), f)
    code, text = run_cli(["check", str(f), "--json"])
    assert code == 1  # the twist and the end rotations fail at 250 km/h
    rows = json.loads(text)["checks"]
    names = [r["name"] for r in rows]
    assert names == ["deflection", "deflection", "end_rotation", "end_rotation",
                     "deck_twist", "deck_twist_total"]
    assert rows[0]["probe"] == "a" and rows[0]["pass"] is False
    assert rows[3]["x"] == 20.0 and rows[4]["x"] == [7.5, 10.5]
    code, text = run_cli(["check", str(f), "--line-speed-kmh", "100"])
    assert code == 1 and "deck twist over 3 m" in text  # the 20 m span's deflection fails
    code, text = run_cli(["check", str(f), "--line-speed-kmh", "-5"])
    assert code == 2 and "--line-speed-kmh: must be a speed > 0" in text
    assert check_result(_made_up(100.0))[0].name == "vertical deflection"


@pytest.mark.parametrize("support", [
    {"piers": {"height": 8.0, "E": 3.3e10, "A": 4.0, "mass": 1e4}},
    {"bearing_stiffness": 5e9},
])
def test_the_deflection_span_is_the_bridges_own_on_piers_and_elastic_bearings(support) -> None:
    """A continuous two-span beam whose middle support is a pier (or whose supports are
    elastic bearings) holds no deck DOF rigidly there, so the deck's held nodes split it
    nowhere; the span of the L / 600 check is still each 20 m span (it was one 40 m
    'span', the limit doubled)."""
    case = {"train": {"speed_kmh": 200.0, "vehicles": [
                {"type": "moving-force", "length": 1.0, "axles": [{"offset": 0.0,
                                                                    "load": 1e5}]}]},
            "track": {"model": "none"}, "irregularity": {"model": "none"},
            "bridge": {"model": "beam", "spans": [20.0, 20.0], "continuous": True,
                       "EI": 1e10, "mass": 1e4, **support},
            "solver": {"t_end": 0.8}}
    ds = ttbs.simulate(case).dataset
    assert ds.attrs["deck_segments"].tolist() == [0.0, 20.0, 20.0, 40.0]
    rows = deflection(ds)
    assert [(r.where, r.limit) for r in rows] == [("span1-mid", pytest.approx(1e3 * 20 / 600)),
                                                  ("span2-mid", pytest.approx(1e3 * 20 / 600))]
