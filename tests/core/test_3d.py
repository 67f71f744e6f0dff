"""The 3D system: two rails on sleeper beams, a spine-beam girder, two contacts a wheelset."""

import re

import numpy as np
import pytest

import ttbs
from ttbs.errors import CaseError

E_RAIL, IY_RAIL, M_RAIL = 2.059e11, 3.217e-5, 60.64
PAD, BALLAST, SUBGRADE = (6.5e7, 7.5e4), (1.3775e8, 5.88e4, 531.4), (7.75e7, 3.115e4)
SLEEPER = 251.0
DAMP = {"alpha": 0.5, "beta": 1.2e-4}
SECTION = {"E": 3.45e10, "G": 1.44e10, "A": 8.89, "Iy": 10.95, "Iz": 95.0, "J": 24.0,
           "mass": 33900.0, "mass_polar": 4.0e5}


def _pair() -> tuple[dict, dict]:
    """One ICE3 coach over a 32 m span, in 2D and in 3D with the same track doubled."""
    common = {"train": {"speed_kmh": 300.0, "vehicles": [{"type": "ice3-coach"}]},
              "irregularity": {"model": "harmonic", "amplitude": 1e-3, "wavelength": 15.0},
              "solver": {"t_end": 0.5}, "output": {"probes": [{"name": "mid", "x": 46.0}]}}
    two = {**common, "track": {
        "model": "layered", "rail": {"EI": 2 * E_RAIL * IY_RAIL, "mass": 2 * M_RAIL},
        "approach": [30.0, 30.0],
        "layers": [{"name": "pad", "k": 2 * PAD[0], "c": 2 * PAD[1], "mass": SLEEPER},
                   {"name": "ballast", "k": 2 * BALLAST[0], "c": 2 * BALLAST[1],
                    "mass": 2 * BALLAST[2]},
                   {"name": "subgrade", "k": 2 * SUBGRADE[0], "c": 2 * SUBGRADE[1]}],
        "bridge_layers": [{"name": "pad", "k": 2 * PAD[0], "c": 2 * PAD[1], "mass": SLEEPER},
                          {"name": "ballast", "k": 2 * BALLAST[0], "c": 2 * BALLAST[1],
                           "mass": 2 * BALLAST[2], "lump": True}]},
        "bridge": {"model": "beam", "spans": [32.0], "EI": 3.45e10 * 10.95, "mass": 33900.0,
                   "damping": DAMP}}
    # sleepers 1e4 times stiffer than concrete: rigid, as the 2D model has them
    three = {**common, "track": {"model": "layered3d", "approach": [30.0, 30.0],
                                 "sleeper": {"E": 3.6e14, "G": 1.5e14}},
             "bridge": {"model": "girder3d", "spans": [32.0], "section": SECTION,
                        "damping": DAMP}}
    return two, three


@pytest.mark.parametrize("roll", ["free", "rigid"])
def test_a_centred_train_on_the_3d_model_is_the_2d_model(roll) -> None:
    """Both rails on one profile, a centred track, rigid sleepers: the 3D model's deck
    deflection, wheelset forces (left + right) and car body acceleration equal the 2D model's
    (its rail line carrying both rails, its layers doubled). Measured: 2.5e-10, 8.4e-8 and
    9.0e-7 of the peaks; the first two fall tenfold with a tenfold stiffer sleeper (the
    sleepers' residual flexibility), the third does not (its source is not the sleepers and is
    not found; it stays below the 1e-6 asked for, bound 1.5e-6)."""
    two, three = _pair()
    two, three = ttbs.simulate(two).dataset, ttbs.simulate({**three,
                                                           "contact": {"roll": roll}}).dataset
    assert three.sizes["side"] == 2 and "side" not in two.dims
    err = {}
    for v in ("displacement", "contact_force", "body_acceleration"):
        a, b = two[v].values, three[v].values
        if v == "contact_force":
            b = b.sum(axis=1)
        err[v] = np.abs(a - b).max() / np.abs(a).max()
    assert err["displacement"] < 1e-8 and err["contact_force"] < 1e-6, err
    assert err["body_acceleration"] < 1.5e-6, err
    # a centred track and equal profiles: the deck does not twist, so even a wheelset that
    # cannot roll loads both wheels alike (free roll splits equally by construction)
    if roll == "rigid":
        f = three["contact_force"].values
        np.testing.assert_allclose(f[:, 0], f[:, 1], rtol=1e-9)


def _torsion_oracle(t, L, GJ, Ip, T, v, x, modes=399):
    """Twist of a shaft with fork supports under a torque T moving at v (undamped, from rest):
    theta = sum q_j sin(j pi x / L), q_j'' + w_j^2 q_j = (2T/(Ip L)) sin(j pi v t / L),
    w_j = (j pi / L) sqrt(GJ / Ip)."""
    out = np.zeros_like(t)
    for j in range(1, modes + 1):
        w = j * np.pi / L * np.sqrt(GJ / Ip)
        W = j * np.pi * v / L
        A = 2 * T / (Ip * L)
        out += A / (w**2 - W**2) * (np.sin(W * t) - W / w * np.sin(w * t)) * np.sin(
            j * np.pi * x / L)
    return out


def test_eccentric_moving_force_twists_the_girder_as_the_torsional_series() -> None:
    """A 200 kN force running 2 m off the axis of a simply supported spine beam with fork
    supports: the midspan twist follows the modal series while the force is on the span.
    Measured history error (of the peak): 1.04 %, 0.66 %, 0.33 % at 32, 64, 128 elements, first
    order: a point torque excites modes above those a mesh resolves."""
    L, P, e, v = 32.0, 2e5, 2.0, 50.0
    case = {
        "train": {"speed": v, "vehicles": [{"type": "moving-force", "length": 1.0,
                                            "axles": [{"offset": 0.0, "load": P}]}]},
        "bridge": {"model": "girder3d", "spans": [L], "section": SECTION,
                   "elements_per_span": 64, "damping": {"alpha": 0.0, "beta": 0.0},
                   "track_offset": e},
        "output": {"probes": [{"name": "twist", "x": L / 2, "component": "rx"}]},
        "solver": {"dt": 2e-4},
    }
    ds = ttbs.simulate(case).dataset
    t = ds["time"].values
    got = ds["displacement"].sel(probe="twist").values
    # M_x = y F_z: the downward force at y = +e twists the deck negatively about +x
    ref = _torsion_oracle(t, L, SECTION["G"] * SECTION["J"], SECTION["mass_polar"], -P * e, v,
                          L / 2)
    on = t <= L / v
    assert np.abs(got[on] - ref[on]).max() < 0.01 * np.abs(ref[on]).max()
    assert got[on].min() < 0.9 * P * e * L / (4 * SECTION["G"] * SECTION["J"]) * -1


def test_constant_cross_level_keeps_the_vehicle_in_equilibrium(tmp_path) -> None:
    """Left rail 2 mm up, right rail 2 mm down, everywhere: the static forces of each
    wheelset add up to its load of the 2D vehicle exactly; a wheelset that cannot roll puts
    more on the higher rail, one free to roll (the default) puts half on each."""
    x = np.linspace(-100.0, 300.0, 401)
    for side, r in (("left", 2e-3), ("right", -2e-3)):
        np.savetxt(tmp_path / f"{side}.csv", np.column_stack([x, np.full_like(x, r)]),
                   delimiter=",")
    _, three = _pair()
    three = {**three, "irregularity": {"model": "file", "path_left": str(tmp_path / "left.csv"),
                                       "path_right": str(tmp_path / "right.csv")},
             "train": {"speed_kmh": 300.0, "head": 60.0,
                       "vehicles": [{"type": "ice3-coach"}]},
             "solver": {"t_end": 1e-3}}
    from ttbs.model.system import build_system

    flat = build_system(ttbs.load_case({**three, "irregularity": {"model": "none"}}))
    load = flat.contacts.load  # one row a wheelset (free roll)
    # a wheelset that cannot roll: the higher rail carries more
    rigid = ttbs.simulate({**three, "contact": {"roll": "rigid"}}).dataset
    f0 = rigid["contact_force"].values[:, :, 0]
    np.testing.assert_allclose(f0.sum(axis=1), load, rtol=1e-10)
    assert np.all(f0[:, 0] > f0[:, 1] + 1e3)
    # a wheelset free to roll (the default): equal wheel loads, the same sum
    free = ttbs.simulate(three).dataset["contact_force"].values[:, :, 0]
    np.testing.assert_allclose(free.sum(axis=1), load, rtol=1e-10)
    np.testing.assert_array_equal(free[:, 0], free[:, 1])


@pytest.mark.parametrize(("over", "key", "text"), [
    ({"output": {"probes": [{"name": "r", "x": 40.0, "on": "rail"}]}}, "output.probes[0].on",
     "two rails"),
    ({"track": {"model": "layered3d", "sleeper": {"length": 1.0}}}, "track.sleeper.length",
     "does not reach both rails"),
    ({"bridge": {"model": "girder3d", "spans": [32.0], "section": SECTION,
                 "bearings": [0.0]}}, "bridge.bearings", "at least two bearings"),
])
def test_bad_3d_input(over, key, text) -> None:
    _, three = _pair()
    with pytest.raises(CaseError, match=re.escape(key)) as exc:
        ttbs.simulate({**three, **over})
    assert exc.value.key == key and text in exc.value.message


def test_show_model_draws_the_cable_stayed_bridge(tmp_path) -> None:
    from click.testing import CliRunner

    from ttbs.cli import main
    from ttbs.model.system import build_system
    from ttbs.show_model import _bridge_segments

    out = tmp_path / "m.png"
    res = CliRunner().invoke(main, ["show-model", "cable-stayed", "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert out.read_bytes()[:4] == b"\x89PNG"
    segs = _bridge_segments(build_system(ttbs.load_case("cable-stayed")))
    assert len(segs["cable"]) == 2 * 2 * 20  # two towers, two planes, 20 stays each
    # every stay joins a tower top region to the deck level
    z = np.array([[a[2], b[2]] for a, b in segs["cable"]])
    assert np.all(z.max(axis=1) > 50.0) and np.all(np.abs(z.min(axis=1)) < 5.0)


def test_elastic_bearings_settle_by_the_load_over_their_stiffness() -> None:
    """A simply supported girder on two elastic bearings at each end, a static centred load P
    at midspan: the deflection there is P L^3 / (48 EI) + P / (2 * 2 k) (each end carries
    P/2 on two bearings); an eccentric load e twists the supports by (P/2) e / (2 k b^2)
    with bearings at +-b."""
    import scipy.sparse.linalg as spla

    from ttbs.case import Girder3DBridge
    from ttbs.model.bridges import girder3d_bridge

    L, P, k, b, e = 30.0, 1e6, 5e8, 2.5, 1.5
    g = Girder3DBridge(spans=(L,), section=SECTION, bearings=(-b, b), bearing_stiffness=k,
                       elements_per_span=8)
    sub = girder3d_bridge(g, 0.0)
    deck = sub.line("deck")
    out = []
    for y in (0.0, e):
        d, N = deck.weights(np.array([L / 2]), np.array([y]))
        f = np.zeros(sub.n)
        np.add.at(f, d[0][d[0] >= 0], -P * N[0][d[0] >= 0])
        out.append(spla.spsolve(sub.K.tocsc(), f))
    d, N = deck.weights(np.array([L / 2]))
    m = d[0] >= 0
    w = float(N[0][m] @ out[0][d[0][m]])
    EI = SECTION["E"] * SECTION["Iy"]
    assert w == pytest.approx(-(P * L**3 / (48 * EI) + P / (4 * k)), rel=1e-9)
    tw = sub.lines["deck"]
    d0, N0 = tw.weights(np.array([0.0]), np.array([1.0]))  # at the support: uz + 1 m * rx
    d1, N1 = tw.weights(np.array([0.0]), np.array([0.0]))
    m0, m1 = d0[0] >= 0, d1[0] >= 0
    rx = float(N0[0][m0] @ out[1][d0[0][m0]] - N1[0][m1] @ out[1][d1[0][m1]])
    assert rx == pytest.approx(-(P / 2) * e / (2 * k * b * b), rel=1e-9)


def test_a_girder_sections_polar_mass_defaults_to_its_mass_spread_as_its_area() -> None:
    """``mass_polar`` left out: ``mass (Iy + Iz) / A`` (the mass spread over the section as its
    area is), element by element from the values at its midpoint. The consistent torsional
    mass of a linear element is ``Ip h / 6 [[2, 1], [1, 2]]``, so the rx diagonal at an
    interior node is ``(Ip_left + Ip_right) h / 3``; with ``mass`` linear along the span
    (stations) each element takes ``mass`` at its midpoint. The torsional frequencies of the
    uniform girder are the discrete closed form of linear torsion elements,
    ``omega_j^2 = 6 GJ (1 - cos t) / (Ip h^2 (2 + cos t))``, ``t = j pi / n``."""
    import scipy.sparse.linalg as spla

    from ttbs.case import Girder3DBridge
    from ttbs.model.bridges import girder3d_bridge
    from ttbs.model.bridges3d import classify_modes

    sec = {k: v for k, v in SECTION.items() if k != "mass_polar"}
    ratio = (sec["Iy"] + sec["Iz"]) / sec["A"]
    L, n, m0, m1 = 30.0, 6, 30000.0, 36000.0
    g = Girder3DBridge(spans=(L,), section=sec, elements_per_span=n, stations=(
        {"x": 0.0, "mass": m0}, {"x": L, "mass": m1}))
    sub = girder3d_bridge(g, 0.0)
    h = L / n
    ip = (m0 + (m1 - m0) * (np.arange(n) + 0.5) / n) * ratio  # each element's, at its middle
    M = sub.M.tocsr()
    for i in range(1, n):  # the interior nodes, in x order
        hit = np.flatnonzero((np.array(sub.rows.kind) == "rx")
                             & np.isclose(sub.rows.xyz[:, 0], i * h) & (sub.rows.xyz[:, 1] == 0))
        assert len(hit) == 1
        assert M[hit[0], hit[0]] == pytest.approx((ip[i - 1] + ip[i]) * h / 3, rel=1e-12)

    # a section a span, one with mass_polar and one without: each span's own
    given = dict(sec, mass_polar=2.0e5)
    sub = girder3d_bridge(Girder3DBridge(spans=(L, L), section=(given, sec),
                                         elements_per_span=n), 0.0)
    M = sub.M.tocsr()
    for x, ip_span in ((2 * h, 2.0e5), (L + 2 * h, sec["mass"] * ratio)):
        hit = np.flatnonzero((np.array(sub.rows.kind) == "rx")
                             & np.isclose(sub.rows.xyz[:, 0], x) & (sub.rows.xyz[:, 1] == 0))
        assert len(hit) == 1
        assert M[hit[0], hit[0]] == pytest.approx(2 * ip_span * h / 3, rel=1e-12)

    n, h = 40, L / 40
    sub = girder3d_bridge(Girder3DBridge(spans=(L,), section=sec, elements_per_span=n), 0.0)
    w2, Phi = spla.eigsh(sub.K.tocsc(), k=12, M=sub.M.tocsc(), sigma=0.0)
    order = np.argsort(w2)
    f = np.sqrt(w2[order]) / (2 * np.pi)
    kinds = classify_modes(sub, Phi[:, order])
    torsion = f[[k == "torsion" for k in kinds]][:2]
    t = np.arange(1, 3) * np.pi / n
    Ip = sec["mass"] * ratio
    disc = np.sqrt(6 * sec["G"] * sec["J"] * (1 - np.cos(t)) / (Ip * h * h * (2 + np.cos(t))))
    np.testing.assert_allclose(torsion, disc / (2 * np.pi), rtol=1e-9)


def test_show_model_draws_a_frame_bridge_with_its_pier_link_and_supports(tmp_path) -> None:
    """A frame from tables (two 10 m deck beams, a pier beam from z = -8 m to a node under the
    deck's middle node, joined by a link): every table element and the link are drawn where
    the tables put them (shifted to the bridge start), and every support (it drew the deck
    line alone: the frame kept no tables)."""
    from ttbs.model.system import build_system
    from ttbs.show_model import _bridge_segments

    (tmp_path / "nodes.csv").write_text("id,x,y,z\n1,0,0,0\n2,10,0,0\n3,20,0,0\n4,10,0,-8\n"
                                        "5,10,0,-0.5\n")
    (tmp_path / "elements.csv").write_text("id,kind,node1,node2,section\n1,beam,1,2,d\n"
                                           "2,beam,2,3,d\n3,beam,4,5,p\n")
    sec = {"E": 3.45e10, "G": 1.44e10, "A": 8.89, "Iy": 10.95, "Iz": 95.0, "J": 24.0,
           "mass": 33900.0}
    case = ttbs.load_case({
        "train": {"speed_kmh": 100.0, "vehicles": [{"type": "moving-force", "length": 1.0,
                                                     "axles": [{"offset": 0.0, "load": 1e5}]}]},
        "track": {"model": "none"}, "irregularity": {"model": "none"},
        "bridge": {"model": "frame", "nodes": str(tmp_path / "nodes.csv"),
                   "elements": str(tmp_path / "elements.csv"),
                   "sections": [{"name": "d", **sec},
                                {"name": "p", **sec, "vecxz": [1.0, 0.0, 0.0]}],
                   "supports": [{"node": 1, "fixed": "ux uy uz rx"},
                                {"node": 3, "fixed": "uy uz rx"}, {"node": 4}],
                   "links": [{"master": 2, "slave": 5, "kinds": "uy uz"}],
                   "deck": [1, 2, 3]},
        "output": {"probes": [{"name": "m", "x": 5.0}]}})
    segs = _bridge_segments(build_system(case))
    beams = sorted((tuple(a), tuple(b)) for a, b in segs["beam"])
    assert beams == sorted([((0, 0, 0), (10, 0, 0)), ((10, 0, 0), (20, 0, 0)),
                            ((10, 0, -8), (10, 0, -0.5)), ((10, 0, 0), (10, 0, -0.5))])
    assert sorted(tuple(a) for a, _ in segs["support"]) == [(0, 0, 0), (10, 0, -8), (20, 0, 0)]
