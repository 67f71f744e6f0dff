"""The load of a train of moving forces (``ttbs.integrate.stepper.moving_force_load``, used for
the initial state, and ``moving_force_stencils``, the steps' stencils computed ahead) against
its closed form: an axle standing on a rail node puts its whole load, downwards, on that node's
vertical DOF (the cubic Hermite shape functions are 1 and 0 at the nodes, their slopes 0), so
at instants when every axle is on a node the load vector is ``-P_k`` at the nodes ``x_k = head
- offset_k + v t`` and zero elsewhere; an axle off the structure loads nothing."""

import numpy as np
import pytest

from ttbs.case import load_case
from ttbs.fem.mesh import KIND_INDEX
from ttbs.integrate.stepper import moving_force_load, moving_force_stencils
from ttbs.model.system import build_system

OFFSETS = [0.0, 3.0, 7.5]  # multiples of the 0.3 m rail element
LOADS = [1.0e5, 2.0e5, 1.5e5]


def _system(head: float):
    case = load_case("default").with_updates({
        "train.vehicles": [{"type": "moving-force", "length": 10.0,
                            "axles": [{"offset": o, "load": p}
                                      for o, p in zip(OFFSETS, LOADS, strict=True)]}],
        "train.head": head, "irregularity.model": "none"})
    return build_system(case)


def _expected(system, positions, loads) -> np.ndarray:
    st = system.structure
    rail = np.asarray(st.groups["rail"])
    uz = rail[st.dof_kind[rail] == KIND_INDEX["uz"]]
    out = np.zeros(system.n)
    for x, p in zip(positions, loads, strict=True):
        if x <= 0.0:
            continue  # off the structure (the track starts at x = 0)
        node = uz[np.abs(st.dof_x[uz] - x) < 1e-9]
        assert len(node) == 1, x
        out[node[0]] -= p
    return out


def _from_stencils(stencils, i: int, n: int) -> np.ndarray:
    out = np.zeros(n + 1)
    for dofs, w in stencils:
        out += np.bincount(dofs[i], weights=w[i], minlength=n + 1)
    return out[:n]


@pytest.mark.parametrize("head", [21.0, 4.5])
def test_axles_on_nodes_load_their_nodes(head) -> None:
    """Head at 21 m (every axle on the track) and at 4.5 m (the last axle, 7.5 m behind the
    head, still off it at t = 0); at t = 0 and after 3 m (t = 3 / v), and 6 m of running."""
    system = _system(head)
    sub = system.whole()
    v = float(sub.speed)
    times = np.array([0.0, 3.0 / v, 6.0 / v])
    stencils = moving_force_stencils(sub, times)
    scale = max(LOADS)
    for i, t in enumerate(times):
        x = [head - o + v * t for o in OFFSETS]
        exp = _expected(system, x, LOADS)
        assert np.abs(exp).sum() > 0.0
        assert np.abs(moving_force_load(sub, t) - exp).max() <= 1e-9 * scale, (head, t)
        assert np.abs(_from_stencils(stencils, i, system.n) - exp).max() <= 1e-9 * scale
    # the resultant: every axle on the track, downwards, in full
    assert moving_force_load(sub, 0.0).sum() == pytest.approx(
        -sum(p for o, p in zip(OFFSETS, LOADS, strict=True) if head - o > 0), rel=1e-12)


def test_a_train_without_forces_loads_nothing() -> None:
    """A train of vehicles (no moving forces): no load, no stencils."""
    system = build_system(load_case("default"))
    sub = system.whole()
    assert len(sub.force_offset) == 0
    assert np.array_equal(moving_force_load(sub, 0.1), np.zeros(system.n))
    assert moving_force_stencils(sub, np.array([0.0, 0.1])) == []


def test_a_single_axle_on_the_track_at_the_start_loads_its_node() -> None:
    """One axle of 1.7e5 N standing on the rail node at 21 m at t = 0: the initial state's
    load is ``-P`` there (the moving-force tests start with their one force off the track)."""
    case = load_case("default").with_updates({
        "train.vehicles": [{"type": "moving-force", "length": 1.0,
                            "axles": [{"offset": 0.0, "load": 1.7e5}]}],
        "train.head": 21.0, "irregularity.model": "none"})
    system = build_system(case)
    exp = _expected(system, [21.0], [1.7e5])
    assert np.abs(moving_force_load(system.whole(), 0.0) - exp).max() <= 1e-9 * 1.7e5


@pytest.mark.parametrize("roll", ["free", "rigid"])
def test_on_two_rails_each_rail_takes_half_of_each_axle(roll) -> None:
    """The 3D track: a wheelset free to roll rides the mean of its rails (one contact line),
    a rigid one has a wheel on each (two lines, each force split in two): either way an axle
    on a node puts ``-P/2`` on the vertical DOF of each rail's node there."""
    section = {"E": 3.45e10, "G": 1.44e10, "A": 8.89, "Iy": 10.95, "Iz": 95.0, "J": 24.0,
               "mass": 33900.0, "mass_polar": 4.0e5}
    head = 21.0
    case = load_case({
        "train": {"speed_kmh": 300.0, "head": head, "vehicles": [
            {"type": "moving-force", "length": 10.0,
             "axles": [{"offset": o, "load": p} for o, p in zip(OFFSETS, LOADS, strict=True)]}]},
        "irregularity": {"model": "none"}, "contact": {"roll": roll},
        "track": {"model": "layered3d", "approach": [30.0, 30.0]},
        "bridge": {"model": "girder3d", "spans": [32.0], "section": section,
                   "damping": {"alpha": 0.5, "beta": 1.2e-4}}})
    system = build_system(case)
    sub = system.whole()
    assert len(sub.lines) == (1 if roll == "free" else 2)
    st = system.structure
    v = float(sub.speed)
    times = np.array([0.0, 3.0 / v])
    stencils = moving_force_stencils(sub, times)
    for i, t in enumerate(times):
        exp = np.zeros(system.n)
        for side in ("rail-left", "rail-right"):
            rail = np.asarray(st.groups[side])
            uz = rail[st.dof_kind[rail] == KIND_INDEX["uz"]]
            for o, p in zip(OFFSETS, LOADS, strict=True):
                node = uz[np.abs(st.dof_x[uz] - (head - o + v * t)) < 1e-9]
                assert len(node) == 1
                exp[node[0]] -= p / 2
        assert np.abs(moving_force_load(sub, t) - exp).max() <= 1e-9 * max(LOADS), (roll, t)
        assert np.abs(_from_stencils(stencils, i, system.n) - exp).max() <= 1e-9 * max(LOADS)


def test_an_axle_on_dof_zero_of_a_track_without_a_bridge() -> None:
    """Track alone (no bridge): DOF 0 is the rail's, the vertical DOF of the node at 0.3 m
    (the node at x = 0 is held). The first axle standing there puts its whole load on DOF 0,
    at the start and through the stencils (the others still off the track). Catches a ground
    test ``dofs <= 0`` for ``dofs < 0``, which no model with a bridge (DOF 0 the bridge's)
    can tell. Exact."""
    case = load_case("default").with_updates({
        "bridge": {"model": "none"}, "output.probes": [{"name": "r", "x": 40.0, "on": "rail"}],
        "train.vehicles": [{"type": "moving-force", "length": 10.0, "axles": [
            {"offset": o, "load": p} for o, p in zip(OFFSETS, LOADS, strict=True)]}],
        "train.head": 0.3, "irregularity.model": "none"})
    system = build_system(case)
    sub = system.whole()
    st = system.structure
    assert st.dof_kind[0] == KIND_INDEX["uz"] and abs(st.dof_x[0] - 0.3) < 1e-12
    expect = np.zeros(system.n)
    expect[0] = -LOADS[0]
    np.testing.assert_array_equal(moving_force_load(sub, 0.0), expect)
    got = _from_stencils(moving_force_stencils(sub, np.array([0.0])), 0, system.n)
    np.testing.assert_allclose(got, expect, rtol=0, atol=1e-9 * LOADS[0])
