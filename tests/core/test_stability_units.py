"""The stability check's parts, each against an answer computed here: the free-vibration case
(what it removes, keeps and adds, and what it refuses), the start of the free vibration
(equilibrium, contact tangent, seeded displacement, acceleration) and ``energy_drift``'s
arithmetic (the two energies, the sampling, the summary, the divergence) on prescribed states
from a stand-in integrator, so that no integrator's error enters.

The integrators' energy behaviour itself is tested in ``tests/test_stability.py`` and
``tests/test_gc_ph.py``.
"""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
import scipy.sparse as sp

import ttbs
from ttbs.case import load_case
from ttbs.errors import SolverError
from ttbs.integrate import stability as S
from ttbs.integrate.stability import EnergyDrift, energy_drift, free_vibration_case
from ttbs.integrate.stepper import State
from ttbs.model.system import build_system

# one 32 m span with 10 m approaches: the default model in small
SMALL = {"bridge.spans": [32.0], "track.approach": [10.0, 10.0]}


def _f1(spans_mass_per_m: float, L: float = 32.0, EI: float = 3.777e11) -> float:
    """First bending frequency of a simply supported span, Hz."""
    return np.pi / (2.0 * L * L) * np.sqrt(EI / spans_mass_per_m)


# ------------------------------------------------------------------ the free-vibration case


def test_the_free_vibration_case_of_the_default_case_with_a_car() -> None:
    """Every damper gone (each track layer's and each bridge layer's ``c``, the Rayleigh
    coefficients, the car's two dampers), everything else kept (the layers' ``k``, ``mass``,
    ``lump``; the car's other parameters), no irregularity, one car of the case's first type
    standing (1e-6 m/s) with its front 10 m past the middle of the bridge (30 m approach + 48
    m), and 10 periods of the first bending mode: ``t_end = 10 / f1`` with ``f1`` the simply
    supported span carrying the lumped ballast (1062.8 kg a 0.6 m bay on 33,900 kg/m:
    4.9915 Hz; the FE's 16 elements and the rail's stiffness move it by 2e-6)."""
    base = load_case(None)
    fv = free_vibration_case(None, vehicle=True, periods=10)
    for new, old in ((fv.track.layers, base.track.layers),
                     (fv.track.bridge_layers, base.track.bridge_layers)):
        assert len(new) == len(old)
        for a, b in zip(new, old, strict=True):
            assert a.c == 0.0
            assert (a.name, a.k, a.mass, a.lump) == (b.name, b.k, b.mass, b.lump)
    assert (fv.bridge.damping.alpha, fv.bridge.damping.beta) == (0.0, 0.0)
    assert fv.bridge.damping.ratio is None
    assert fv.irregularity.model == "none"
    assert len(fv.train.vehicles) == 1
    car, first = fv.train.vehicles[0], base.train.vehicles[0]
    assert car.type == first.type == "ice3-coach"
    assert car.count == 1 and first.count == 3
    assert car.primary_damping == 0.0 and car.secondary_damping == 0.0
    kept = ("body_mass", "body_pitch_inertia", "bogie_mass", "wheelset_mass",
            "primary_stiffness", "secondary_stiffness", "bogie_half_spacing", "half_wheelbase",
            "length")
    assert all(getattr(car, k) == getattr(first, k) for k in kept)
    assert fv.bridge_start == 30.0
    assert fv.train.head == 30.0 + 3 * 32.0 / 2 + 10.0
    assert fv.train.speed == 1e-6
    f1 = _f1(33900.0 + 1062.8 / 0.6)
    assert fv.solver.t_end * f1 == pytest.approx(10.0, rel=1e-5)
    # the base case is not changed
    assert base.irregularity.model == "psd" and base.track.layers[0].c == 1.5e5


def test_the_free_vibration_case_without_a_train_and_its_periods() -> None:
    """``vehicle = False``: one unit moving force that never reaches the structure (its head
    a million metres back), so the structure vibrates alone; ``periods`` sets ``t_end``
    (20 periods by default)."""
    default = free_vibration_case(None, vehicle=False)
    assert default.solver.t_end * _f1(33900.0 + 1062.8 / 0.6) == pytest.approx(20.0, rel=1e-5)
    fv = free_vibration_case(load_case("default").with_updates(SMALL), vehicle=False,
                             periods=3)
    (mf,) = fv.train.vehicles
    assert mf.type == "moving-force" and mf.count == 1 and mf.length == 1.0
    assert [(a.offset, a.load) for a in mf.axles] == [(0.0, 1.0)]
    assert fv.train.head == -1e6 and fv.train.speed == 1e-6
    assert fv.solver.t_end * _f1(33900.0 + 1062.8 / 0.6) == pytest.approx(3.0, rel=1e-5)
    assert fv.track.approach == (10.0, 10.0) and fv.bridge.spans == (32.0,)


def test_a_sprung_mass_loses_its_damper() -> None:
    """A sprung-mass vehicle's one dashpot (``damping``) is removed too; its mass, stiffness
    and wheel mass kept."""
    base = load_case("default").with_updates({**SMALL, "train.vehicles": [
        {"type": "sprung-mass", "mass": 1.0e4, "stiffness": 1.0e6, "damping": 2.0e4,
         "wheel_mass": 500.0, "length": 5.0, "count": 2}]})
    (car,) = free_vibration_case(base, vehicle=True).train.vehicles
    assert (car.damping, car.count) == (0.0, 1)
    assert (car.mass, car.stiffness, car.wheel_mass, car.length) == (1.0e4, 1.0e6, 500.0, 5.0)


def test_the_3d_track_loses_its_four_dampers() -> None:
    """On the 3D track the pads' vertical and lateral dashpots, the ballast's and the
    subgrade's are set to zero; the stiffnesses stay."""
    section = {"E": 3.45e10, "G": 1.44e10, "A": 8.89, "Iy": 10.95, "Iz": 95.0, "J": 24.0,
               "mass": 33900.0, "mass_polar": 4.0e5}
    base = load_case({"train": {"speed_kmh": 300.0, "vehicles": [{"type": "ice3-coach"}]},
                      "track": {"model": "layered3d", "approach": [10.0, 10.0]},
                      "bridge": {"model": "girder3d", "spans": [32.0], "section": section}})
    t0 = base.track
    assert min(t0.pad.c, t0.pad.c_lateral, t0.ballast.c, t0.subgrade.c) > 0.0
    t = free_vibration_case(base, vehicle=False).track
    assert (t.pad.c, t.pad.c_lateral, t.ballast.c, t.subgrade.c) == (0.0, 0.0, 0.0, 0.0)
    assert (t.pad.k, t.ballast.k, t.subgrade.k) == (t0.pad.k, t0.ballast.k, t0.subgrade.k)


def test_what_the_stability_check_refuses(tmp_path) -> None:
    """No layered track, no bridge, or a bridge whose damping is a given matrix (not a rule
    that can be set to zero): refused, the messages whole. A matrices bridge damped by a rule
    is accepted (its Rayleigh coefficients set to zero)."""
    from ttbs.model.bridges import export_bridge

    with pytest.raises(ValueError, match=r"^the stability check needs a layered track "
                                         r"\(2D or 3D\)$"):
        free_vibration_case(load_case("default").with_updates({"track": {"model": "none"}}),
                            vehicle=False)
    bridge_msg = r"^the stability check needs a bridge damped by a Rayleigh rule$"
    with pytest.raises(ValueError, match=bridge_msg):
        free_vibration_case(load_case("default").with_updates({
            "bridge": {"model": "none"},
            "output.probes": [{"name": "r", "x": 40.0, "on": "rail"}]}),
                            vehicle=False)
    small = load_case("default").with_updates(SMALL)
    export_bridge(small, tmp_path)
    table = tomllib.loads((tmp_path / "bridge.toml").read_text())["bridge"]
    assert isinstance(table["damping"], str)  # the exported C.mtx
    raw = {**small.raw, "bridge": table}
    with pytest.raises(ValueError, match=bridge_msg):
        free_vibration_case(ttbs.Case(raw, tmp_path), vehicle=False)
    ruled = ttbs.Case({**raw, "bridge": {**table, "damping": {"ratio": 0.02,
                                                                "frequencies": [0.0, 0.0]}}},
                      tmp_path)
    fv = free_vibration_case(ruled, vehicle=False, periods=1)
    assert (fv.bridge.damping.alpha, fv.bridge.damping.beta) == (0.0, 0.0)
    assert fv.solver.t_end * _f1(33900.0 + 1062.8 / 0.6) == pytest.approx(1.0, rel=1e-5)


# ------------------------------------------------------------------ the start


def test_the_undamped_start_with_a_standing_car() -> None:
    """``u_s`` is the static equilibrium (``K_c u_s = F``), ``K_c - K`` is the
    contacts' tangent (symmetric, rank 4: the car's four wheelsets), the displacement from
    ``u_s`` is ``amplitude`` times the seeded normal sample, the start at rest, and
    ``M a0 = -K_c du`` to round-off."""
    fv = free_vibration_case(load_case("default").with_updates(SMALL), vehicle=True)
    system = build_system(fv)
    n = system.n
    u_s, Kc, init = S.undamped_start(system, seed=7, amplitude=2e-5)
    du = init.u - u_s
    assert np.array_equal(du + u_s, init.u)
    expect = 2e-5 * np.random.default_rng(7).standard_normal(n)
    assert np.allclose(du, expect, rtol=1e-12, atol=1e-18)
    assert np.array_equal(init.v, np.zeros(n))
    r = system.M @ init.a + Kc @ du
    assert np.abs(r).max() <= 1e-10 * np.abs(Kc @ du).max()
    D = (Kc - sp.csr_matrix(system.K)).toarray()
    assert np.abs(D - D.T).max() <= 1e-12 * np.abs(D).max()
    s = np.linalg.svd(D, compute_uv=False)
    assert (s > 1e-9 * s[0]).sum() == 4
    # the equilibrium with the contacts' tangent (no irregularity: ``K_c u_s = F``, measured
    # 3.8e-13 of ``F``), ``F`` the car's weight alone (the structure's is not in the model's
    # displacements, measured from its own sag)
    assert np.abs(Kc @ u_s - system.F).max() <= 1e-11 * np.abs(system.F).max()
    assert system.F.sum() == pytest.approx(-9.81 * (47800.0 + 2 * 3500.0 + 4 * 1800.0),
                                           rel=1e-12)
    # another seed, another sample
    _, _, other = S.undamped_start(system, seed=8, amplitude=2e-5)
    assert not np.allclose(other.u, init.u)


# ------------------------------------------------------------------ energy_drift's arithmetic


class _Prescribed:
    """A stand-in integrator: ``run`` calls the observer with ``u_s + lam du`` (the start's
    velocity and acceleration scaled by ``lam`` too) for each ``lam`` of ``LAMS``, and records
    how it was set up."""

    LAMS: list[float] = []
    RAISE: bool = False
    made: list = []

    def __init__(self, system, rec) -> None:  # noqa: ANN001
        self.system, self.rec, self.unit = system, rec, None
        type(self).made.append(self)

    def single_steps(self) -> None:
        self.unit = "step"

    def single_windows(self) -> None:
        self.unit = "window"

    def run(self, initial, observer) -> None:  # noqa: ANN001
        u_s, _, _ = S.undamped_start(self.system)
        self.initial = initial
        for k, lam in enumerate(self.LAMS):
            with np.errstate(invalid="ignore"):  # inf times the start's zero velocity
                state = State(u_s + lam * (initial.u - u_s), lam * initial.v, lam * initial.a)
            observer(float(k), state)
        if self.RAISE:
            raise SolverError("diverged")


@pytest.fixture
def prescribed(monkeypatch):
    class UTS(_Prescribed):
        made = []

    class MTS(_Prescribed):
        made = []

    monkeypatch.setattr(S, "UTSIntegrator", UTS)
    monkeypatch.setattr(S, "MTSIntegrator", MTS)
    return UTS, MTS


@pytest.fixture(scope="module")
def bare():
    return free_vibration_case(load_case("default").with_updates(SMALL), vehicle=False,
                               periods=1)


def test_the_drift_is_the_energy_over_its_start(prescribed, bare) -> None:
    """The start at rest, displaced by ``du``: its energy is ``1/2 du K du``, so a state
    displaced by ``lam du`` has drift ``lam^2 - 1``; every sample (UTS at ratio 1: every step)
    is seen; ``max_abs``, ``growth`` (the largest value) and ``final`` (the last) follow."""
    UTS, MTS = prescribed
    lams = [1.0, 1.1, 0.5, 1.2, 0.9]
    UTS.LAMS = lams
    d = energy_drift(bare, "uts")
    expect = np.square(lams) - 1.0
    assert d.diverged is False
    assert d.max_abs == pytest.approx(0.75, rel=1e-12)    # lam = 0.5
    assert d.growth == pytest.approx(0.44, rel=1e-12)     # lam = 1.2
    assert d.final == pytest.approx(expect[-1], rel=1e-12)
    assert d.signed == pytest.approx(-0.75, rel=1e-12)
    (u,) = UTS.made
    assert u.unit == "step" and u.rec.dtype == np.int64 and u.rec.size == 0
    assert not MTS.made
    # the start handed to the run: the seeded sample of the given amplitude about u_s
    energy_drift(bare, "uts", seed=5, amplitude=3e-6)
    u_s, _, _ = S.undamped_start(UTS.made[-1].system)
    expect = 3e-6 * np.random.default_rng(5).standard_normal(u_s.size)
    assert np.allclose(UTS.made[-1].initial.u - u_s, expect, rtol=1e-12, atol=1e-20)


def test_uts_samples_every_ratio_steps_and_mts_every_window(prescribed, bare) -> None:
    """UTS at ``ratio`` 2 is read at the 2nd, 4th, ... step (the coarse instants), MTS at
    every window: the same prescribed states give the drift of the even ones (UTS) or of all
    (MTS)."""
    UTS, MTS = prescribed
    lams = [0.1, 1.3, 0.2, 1.1, 0.3, 1.05]  # odd calls low, even calls high
    UTS.LAMS = MTS.LAMS = lams
    d = energy_drift(bare, "uts", ratio=2)
    assert d.max_abs == pytest.approx(1.3**2 - 1, rel=1e-12)
    assert d.final == pytest.approx(1.05**2 - 1, rel=1e-12)
    m = energy_drift(bare, "mts", ratio=2)
    assert m.max_abs == pytest.approx(1 - 0.1**2, rel=1e-12)
    assert m.growth == pytest.approx(1.3**2 - 1, rel=1e-12)
    assert MTS.made[0].unit == "window"
    sys_m = MTS.made[0].system
    assert sys_m.n == UTS.made[0].system.n


def test_the_rate_energy_reads_the_acceleration_and_the_velocity(prescribed, bare) -> None:
    """``measure = "rate"``: at rest, the rate energy is ``1/2 a0 M a0``; scaled states give
    ``lam^2 - 1`` again, now through the acceleration (the start's displacement term is not in
    it: a state with the displacement scaled but the acceleration kept has no rate drift)."""
    UTS, _ = prescribed
    UTS.LAMS = [1.0, 2.0]
    d = energy_drift(bare, "uts", measure="rate")
    assert d.final == pytest.approx(3.0, rel=1e-12)

    class DisplacedOnly(UTS):
        def run(self, initial, observer) -> None:  # noqa: ANN001
            u_s, _, _ = S.undamped_start(self.system)
            observer(0.0, State(u_s + 3.0 * (initial.u - u_s), initial.v, initial.a))

    S.UTSIntegrator = DisplacedOnly  # restored by monkeypatch's undo of the attribute
    assert energy_drift(bare, "uts", measure="rate").max_abs == pytest.approx(0.0, abs=1e-12)
    assert energy_drift(bare, "uts").final == pytest.approx(8.0, rel=1e-12)


def test_the_velocity_term_of_the_energy(prescribed, bare) -> None:
    """A state at ``u_s`` moving with ``v``: the energy is ``1/2 v M v`` alone; the rate
    energy ``1/2 v K_c v`` (with its acceleration zero). Each compared with the start's
    energy computed here from the system's matrices."""
    UTS, _ = prescribed
    system = build_system(bare.with_updates({"solver.method": "uts"}))
    u_s, Kc, init = S.undamped_start(system)
    du = init.u - u_s
    e0 = 0.5 * du @ (Kc @ du)
    r0 = 0.5 * init.a @ (system.M @ init.a)
    w = np.random.default_rng(3).standard_normal(system.n) * 1e-3
    ev = 0.5 * w @ (system.M @ w)
    rv = 0.5 * w @ (Kc @ w)

    class Moving(UTS):
        def run(self, initial, observer) -> None:  # noqa: ANN001
            observer(0.0, State(u_s.copy(), w, np.zeros_like(w)))

    S.UTSIntegrator = Moving
    assert energy_drift(bare, "uts").final == pytest.approx(ev / e0 - 1.0, rel=1e-10)
    assert energy_drift(bare, "uts", measure="rate").final == pytest.approx(rv / r0 - 1.0,
                                                                           rel=1e-10)


def test_a_diverging_or_not_finite_run_is_reported_as_diverged(prescribed, bare) -> None:
    """A ``SolverError`` from the run, or a state that is not finite: ``diverged``, its
    drifts infinite, and not stable at any limit."""
    UTS, _ = prescribed
    UTS.LAMS, UTS.RAISE = [1.0, 1.01], True
    d = energy_drift(bare, "uts")
    assert d.diverged and d.max_abs == np.inf and d.final == np.inf and not d.stable(1e9)
    UTS.LAMS, UTS.RAISE = [1.0, np.nan, 1.0], False
    d = energy_drift(bare, "uts")
    assert d.diverged and d.max_abs == np.inf and d.final == np.inf
    UTS.LAMS = [1.0, np.inf]
    assert energy_drift(bare, "uts").diverged


def test_the_summary_of_a_drift() -> None:
    """``signed``: the growth when it is at least the largest magnitude, else minus the
    magnitude; ``stable``: not diverged and a growth at most ``limit`` (default 1 %): a scheme
    that only dissipates is stable."""
    assert EnergyDrift(0.3, -0.3, False, 0.3).signed == 0.3
    assert EnergyDrift(0.3, -0.3, False, 0.1).signed == -0.3
    assert EnergyDrift(0.3, -0.3, False, -0.01).signed == -0.3
    assert EnergyDrift(0.5, -0.5, False, -0.2).stable()
    assert EnergyDrift(0.01, 0.01, False, 0.01).stable()
    assert not EnergyDrift(0.0101, 0.0101, False, 0.0101).stable()
    assert EnergyDrift(0.05, 0.05, False, 0.05).stable(0.05)
    assert not EnergyDrift(0.0, 0.0, True, 0.0).stable()
    assert EnergyDrift(0.1, 0.1, False).growth == np.inf
