"""The Green cache's size on real models (``MovingContact._capacity``), from the mesh by hand,
and a light contact dashpot kept.

The cache holds a column of the inverse for every rail DOF between the first and the last
wheel and 10 m more, so that a column solved for the leading wheel serves each wheel that
follows over the same node; too small a cache re-solves columns (the run's ``green_columns``
counter grows, the results do not change), too large a cache wastes ``slots^2`` doubles. The
unit test with a toy line is ``test_contact_solve.py::test_the_green_cache_capacity``.
"""

from __future__ import annotations

import math

import numpy as np

from ttbs.case import load_case
from ttbs.integrate.uts import UTSIntegrator
from ttbs.model.system import build_system

SECTION = {"E": 3.45e10, "G": 1.44e10, "A": 8.89, "Iy": 10.95, "Iz": 95.0, "J": 24.0,
           "mass": 33900.0, "mass_polar": 4.0e5}
# one ICE3 coach: its wheelsets at 0, 2.5, 17.375 and 19.875 m behind its front
TRAIN = {"speed_kmh": 300.0, "vehicles": [{"type": "ice3-coach"}]}
SPREAD = 19.875


def _contact(case):  # noqa: ANN001, ANN202
    system = build_system(case)
    return system, UTSIntegrator(system, np.zeros(0, dtype=np.int64)).stepper.contact


def test_the_cache_of_the_2d_track_holds_the_rail_under_the_train() -> None:
    """The 2D default model in small (52 m of rail, 0.3 m elements, ``uz`` and ``ry`` at each
    of its 173 nodes: 346 DOFs, 6.654 a metre), one coach: ``ceil(6.654 (19.875 + 10)) = 199``
    rail DOFs, plus the least ``(w + 2) n_c + 8 = 6 x 4 + 8 = 32`` (a wheel's stencil of
    ``w = 4`` DOFs): 231. Exact."""
    case = load_case("default").with_updates({
        "bridge.spans": [32.0], "track.approach": [10.0, 10.0], "train.vehicles": [
            {"type": "ice3-coach", "count": 1}], "solver.t_end": 0.01})
    system, mc = _contact(case)
    rail = system.structure.dofs("rail")
    assert len(rail) == 346 and (mc.w, mc.nc) == (4, 4)
    assert np.allclose(system.contacts.offset, [0.0, 2.5, 17.375, SPREAD])
    per_m = len(rail) / 52.0
    assert mc.cache.capacity == math.ceil(per_m * (SPREAD + 10.0)) + 6 * 4 + 8 == 231


def test_the_cache_of_two_rails_counts_each_rail_line() -> None:
    """The 3D track with rigid wheelsets: a line a rail, four wheels on each, each line
    reaching its rail's ``uz`` and ``ry`` (346 DOFs over 52 m, as the 2D rail): 199 a line,
    both lines summed (398), plus ``(w + 2) n_c + 8 = 6 x 8 + 8 = 56``: 454. With wheelsets
    free to roll, one mean line reaching both rails (twice the DOFs a metre): 398 again, plus
    ``(8 + 2) 4 + 8 = 48``: 446. Exact."""
    base = {"train": TRAIN, "irregularity": {"model": "none"}, "solver": {"t_end": 0.01},
            "track": {"model": "layered3d", "approach": [10.0, 10.0]},
            "bridge": {"model": "girder3d", "spans": [32.0], "section": SECTION}}
    _, mc = _contact(load_case({**base, "contact": {"roll": "rigid"}}))
    assert [cl.name for cl in mc.lines] == ["rail-left", "rail-right"]
    assert [len(s) for s in mc.by_line] == [4, 4] and (mc.w, mc.nc) == (4, 8)
    one = math.ceil(346 / 52.0 * (SPREAD + 10.0))
    assert mc.cache.capacity == 2 * one + 6 * 8 + 8 == 454
    _, free = _contact(load_case(base))
    assert len(free.lines) == 1 and (free.w, free.nc) == (8, 4)
    assert free.cache.capacity == math.ceil(2 * 346 / 52.0 * (SPREAD + 10.0)) + 10 * 4 + 8


def test_a_light_dashpot_is_a_dashpot() -> None:
    """Contacts whose dashpots are all under 1 N s/m (0.5 and 0.25) still have them: the
    step's forces obey ``P = k delta + c rate`` with those ``c`` (the toy system of
    ``test_contact_solve.py``; the dashpot's part is about a third of ``P`` here, the law
    holds to 1e-12). Catches a damper test ``c > 1`` for ``c > 0``."""
    from dataclasses import replace

    from tests.core.test_contact_solve import A1, HEAD, KB, OFF, V, _laws, _state, _step_system
    from ttbs.fem.factor import SPDFactor
    from ttbs.integrate.contact import MovingContact

    sub, S0 = _step_system()
    c = np.array([0.5, 0.25])
    sub = replace(sub, contacts=replace(sub.contacts, c=c))
    mc = MovingContact(sub, SPDFactor(S0), A1, S0)
    assert mc.has_damper
    t = 0.1
    mc.prepare(np.array([t]))
    mc.select(0)
    u0, pv, b = _state()
    du, P = mc.solve(b, u0, pv)
    u1, v1 = u0 + du, pv + A1 * du
    x = HEAD - np.array([OFF, 0.0]) + V * t
    delta, rate, _ = _laws(sub, x, u1, v1)
    k = np.array([KB, 7.0])
    np.testing.assert_allclose(P, k * delta + c * rate, rtol=1e-12)
    assert np.abs(c * rate).max() > 0.1 * np.abs(P).max()
