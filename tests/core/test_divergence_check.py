"""The divergence check (``ttbs.integrate.divergence``) against its rule worked out by hand
(issue 13): the static scales of a run (the largest static displacement, the irregularity's
amplitude, at least :data:`FLOOR_M`; the largest static wheel load), the growth beyond
:data:`GROWTH` and :data:`GROWTH_P` times them that counts as divergence, and the messages,
compared whole.

The systems are small ones built from cases (a 10 m beam of 4 elements; with a track, a
sprung mass), whose DOF groups and loads are counted by hand.
"""

from __future__ import annotations

import numpy as np
import pytest

from ttbs.case import load_case
from ttbs.errors import SolverError
from ttbs.integrate.divergence import (
    FLOOR_M,
    GROWTH,
    GROWTH_P,
    Scales,
    _where,
    check_growth,
    static_scales,
)
from ttbs.model.system import build_system

BEAM = {"model": "beam", "spans": [10.0], "EI": 1e10, "mass": 1e4, "elements_per_span": 4}
FORCE = {"type": "moving-force", "axles": [{"offset": 0.0, "load": 1e5},
                                           {"offset": 1.0, "load": 2.5e5}], "length": 1.0}
SPRUNG = {"type": "sprung-mass", "mass": 1e4, "stiffness": 1e6, "wheel_mass": 500.0,
          "length": 5.0}
UTS_ADVICE = ("lower solver.dt (now 0.001 s); check the case for a negative, huge or tiny "
              "parameter (contact.stiffness, masses, stiffnesses)")


def _system(**over):
    case = {"train": {"speed": 50.0, "vehicles": [FORCE]}, "bridge": BEAM,
            "solver": {"dt": 1e-3}}
    case.update(over)
    return build_system(load_case(case))


def test_scales_of_a_bridge_under_moving_forces() -> None:
    """No irregularity, moving forces of 100 and 250 kN: the displacement scale is the
    largest static displacement, or the 1 cm floor when that is smaller; the force scale the
    largest axle load; the DOFs of the beam (6 free: 4 elements, the two end displacements
    held) are the bridge's, none the vehicles'. Exact."""
    sys_ = _system()
    n = sys_.n
    assert n == 8 and sys_.structure.n == 8
    sc = static_scales(sys_, np.zeros(n))
    assert sc.u == FLOOR_M == 0.01 and sc.P == 2.5e5 and sc.row == 0
    u0 = np.zeros(n)
    u0[3] = -0.037
    assert static_scales(sys_, u0).u == 0.037
    names = [name for name, _ in sc.parts]
    assert names == ["bridge", "vehicles"]
    np.testing.assert_array_equal(sc.parts[0][1], np.arange(8))
    assert sc.parts[0][1].dtype == np.int64 and sc.parts[1][1].size == 0


def test_scales_of_a_vehicle_on_a_track_with_an_irregularity() -> None:
    """A sprung mass (its wheel and body the vehicles' two DOFs, after the structure's) on a
    layered track over the beam, a 15 mm harmonic profile: the displacement scale is the
    profile's amplitude over the structure (above the floor and the static state passed), the
    force scale the wheel's static load ``(M + m_w) g``; the groups are the bridge's, the
    track's and the vehicles'. Measured: the amplitude to 4e-6 (the 2001 points sample the
    crest); tolerance 1e-5."""
    sys_ = _system(train={"speed": 50.0, "vehicles": [SPRUNG]},
                   track={"model": "layered", "approach": [5.0, 5.0]},
                   irregularity={"model": "harmonic", "amplitude": 0.015, "wavelength": 3.0})
    st = sys_.structure
    sc = static_scales(sys_, np.full(sys_.n, 1e-3))
    assert sc.u == pytest.approx(0.015, rel=1e-5)
    assert sc.P == pytest.approx((1e4 + 500.0) * 9.81, rel=1e-12)
    names = [name for name, _ in sc.parts]
    assert names == ["bridge", "track", "vehicles"]
    np.testing.assert_array_equal(sc.parts[0][1], st.dofs("bridge"))
    np.testing.assert_array_equal(sc.parts[1][1], st.dofs("track"))
    np.testing.assert_array_equal(sc.parts[2][1], [st.n, st.n + 1])
    assert _where(sc, int(st.dofs("bridge")[0])) == "the bridge"
    assert _where(sc, int(st.dofs("track")[-1])) == "the track"
    assert _where(sc, st.n + 1) == "the vehicles"
    assert _where(sc, 10**6) == "the structure"


def test_scales_without_loads_and_with_a_profile_that_fails() -> None:
    """With no load at all the force scale is 1 N (every case has an axle load: the moving
    forces' loads emptied by hand here); a profile that raises on evaluation leaves the
    displacement scale to the static state (0.2 m). Exact."""
    sys_ = _system()

    class Broken:
        def value(self, x):
            raise RuntimeError("no profile here")

    sys_.irregularity = Broken()
    sys_.force_load = np.zeros(0)
    u0 = np.zeros(sys_.n)
    u0[1] = 0.2
    sc = static_scales(sys_, u0)
    assert sc.u == 0.2 and sc.P == 1.0


def _scales(sys_) -> Scales:
    return Scales(0.02, 1e5, [("bridge", np.arange(sys_.structure.n, dtype=np.int64)),
                              ("vehicles", np.zeros(0, dtype=np.int64))])


def test_a_displacement_growing_past_a_thousand_times_the_scale() -> None:
    """At ``GROWTH`` = 1000 times the scale (20 m for a 2 cm scale) the run is healthy; just
    above it, or NaN, it has diverged, and the message names the time, the part, the value,
    the ratio, the scale and the advice (whole). Exact."""
    sys_ = _system()
    sc = _scales(sys_)
    u = np.zeros(sys_.n)
    u[5] = -GROWTH * sc.u
    check_growth(sys_, sc, 0.5, u, np.zeros((3, 0)))
    u[5] = -20.5
    with pytest.raises(SolverError) as info:
        check_growth(sys_, sc, 0.123456, u, np.zeros((3, 0)))
    assert str(info.value) == (
        "the solution diverged at t = 0.1235 s: a displacement of the bridge reached 20.5 m, "
        "1.02e+03 x the run's static scale (0.02 m): " + UTS_ADVICE)
    u[2] = np.nan
    with pytest.raises(SolverError, match=r"^the solution diverged at t = 0\.5 s: a "
                       r"displacement of the bridge reached nan m, nan x the run's static "
                       r"scale \(0\.02 m\): lower solver\.dt"):
        check_growth(sys_, sc, 0.5, u, np.zeros((3, 0)))


def test_a_contact_force_growing_past_a_hundred_times_the_largest_load() -> None:
    """Contact forces recorded over 3 rows and 4 contacts: at ``GROWTH_P`` = 100 times the
    largest static load healthy; above it diverged, the message giving the contact (the
    column of the largest force, here 2, in row 1) and the value, whole; an infinite force
    too. Exact."""
    sys_ = _system()
    sc = _scales(sys_)
    u = np.zeros(sys_.n)
    P = np.zeros((3, 4))
    P[1, 2] = -GROWTH_P * sc.P
    P[2, 0] = 5e5
    check_growth(sys_, sc, 0.5, u, P)
    P[1, 2] = -1.5e7
    with pytest.raises(SolverError) as info:
        check_growth(sys_, sc, 0.25, u, P)
    assert str(info.value) == (
        "the solution diverged at t = 0.25 s: a contact force (the wheel-rail contacts, row 2) "
        "reached 1.5e+07 N, 150 x the largest static wheel load (1e+05 N): " + UTS_ADVICE)
    P[0, 3] = np.inf
    with pytest.raises(SolverError, match=r"^the solution diverged at t = 0\.25 s: a contact "
                       r"force \(the wheel-rail contacts, row 3\) reached inf N"):
        check_growth(sys_, sc, 0.25, u, P)


def test_the_advice_for_a_conditional_newmark_and_for_mts() -> None:
    """The advice in the message: ``beta < gamma / 2`` names it; an MTS run names its ratio
    and its step; the last advice always. Compared whole. Exact."""
    sc = Scales(0.01, 1.0, [])
    u = np.array([11.0])
    sys_ = _system(solver={"dt": 1e-3, "beta": 0.2, "gamma": 0.6})
    with pytest.raises(SolverError) as info:
        check_growth(sys_, sc, 1.0, u, np.zeros((1, 0)))
    assert str(info.value).endswith(
        "(0.01 m): solver.beta = 0.2 < gamma/2 is only conditionally stable: use beta >= "
        "gamma/2 = 0.3 or a much smaller solver.dt; " + UTS_ADVICE)
    sys_ = _system(solver={"dt": 1e-3, "beta": 0.25, "gamma": 0.6})  # 0.25 is not the cure
    with pytest.raises(SolverError) as info:
        check_growth(sys_, sc, 1.0, u, np.zeros((1, 0)))
    assert "use beta >= gamma/2 = 0.3 or a much smaller solver.dt; " in str(info.value)
    sys_ = _system(solver={"dt": 1e-3, "beta": 0.2, "gamma": 0.5})
    with pytest.raises(SolverError) as info:
        check_growth(sys_, sc, 1.0, u, np.zeros((1, 0)))
    assert "is only conditionally stable: use 0.25 or a much smaller solver.dt; " in str(
        info.value)
    sys_ = _system(solver={"dt": 1e-3, "beta": 0.3, "gamma": 0.6})
    with pytest.raises(SolverError) as info:
        check_growth(sys_, sc, 1.0, u, np.zeros((1, 0)))
    assert str(info.value).endswith("(0.01 m): " + UTS_ADVICE)
    sys_ = _system(train={"speed": 50.0, "vehicles": [SPRUNG]},
                   track={"model": "layered", "approach": [5.0, 5.0]},
                   solver={"dt": 2e-4, "method": "mts", "ratio": 4})
    with pytest.raises(SolverError) as info:
        check_growth(sys_, sc, 1.0, np.full(sys_.n, 11.0), np.zeros((1, 0)))
    # the coupling is 'iterated' (the default) already: not advised again
    assert str(info.value).endswith(
        "(0.01 m): lower solver.ratio (now 4) or solver.dt (now 0.0002 s); check the case for "
        "a negative, huge or tiny parameter (contact.stiffness, masses, stiffnesses)")
    assert "of the structure reached" in str(info.value)  # no parts given: not located
    sys_ = _system(train={"speed": 50.0, "vehicles": [SPRUNG]},
                   track={"model": "layered", "approach": [5.0, 5.0]},
                   solver={"dt": 2e-4, "method": "mts", "ratio": 4, "coupling": "staggered"})
    with pytest.raises(SolverError) as info:
        check_growth(sys_, sc, 1.0, np.full(sys_.n, 11.0), np.zeros((1, 0)))
    assert ("lower solver.ratio (now 4) or solver.dt (now 0.0002 s), or coupling = 'iterated'; "
            "check the case") in str(info.value)


def test_scales_of_an_empty_system_and_of_a_light_load() -> None:
    """A train of moving forces on no structure (no degree of freedom: the displacement scale
    is the floor) and axle loads of 0.5 N and 0.25 N (the force scale is the largest, 0.5 N,
    not the 1 N that stands in for no load at all). Exact."""
    light = {"type": "moving-force", "length": 1.0,
             "axles": [{"offset": 0.0, "load": 0.5}, {"offset": 1.0, "load": 0.25}]}
    sys_ = _system(train={"speed": 50.0, "vehicles": [light]}, bridge={"model": "none"},
                   solver={"dt": 1e-3, "t_end": 0.1})
    assert sys_.n == 0
    sc = static_scales(sys_, np.zeros(0))
    assert sc.u == FLOOR_M and sc.P == 0.5
    assert [name for name, _ in sc.parts] == ["vehicles"]


def test_the_profile_is_read_from_a_metre_before_to_a_metre_after_the_structure() -> None:
    """A profile of 10 cm steps 0.1 m wide, hand-made, at 0.6 m before the beam's start
    (x = -0.6 m), and at 0.6 m past its end (x = 10.6 m): each sets the displacement scale
    (read on 2001 points from 1 m before to 1 m after: 6 mm apart), the beam without them
    the floor; a step 1.5 m before the start or after the end is not read. Exact.

    Catches: the range begun at ``start + 1`` or ``start - 2``, ended at ``end - 1`` or
    ``end + 2``, from the wrong ends, or sampled on 50 points (0.245 m apart: both steps
    missed)."""
    sys_ = _system()

    class Step:
        def __init__(self, at):
            self.at = at

        def value(self, x):
            return np.where(np.abs(np.asarray(x) - self.at) < 0.05, 0.1, 0.0)

    assert (sys_.structure.start, sys_.structure.end) == (0.0, 10.0)
    for at in (-0.6, 10.6):
        sys_.irregularity = Step(at)
        assert static_scales(sys_, np.zeros(sys_.n)).u == 0.1
    for at in (-1.5, 11.5):
        sys_.irregularity = Step(at)
        assert static_scales(sys_, np.zeros(sys_.n)).u == FLOOR_M
