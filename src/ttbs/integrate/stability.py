"""Stability of MTS: the energy of an undamped free vibration over many bridge periods.

A moving train does not conserve energy, so stability is measured on the structure alone (no
train on it) or with a vehicle standing on the bridge, with every damper removed, from a seeded
random displacement about the static equilibrium. Monolithic average-acceleration Newmark keeps
that energy exactly; an MTS partition and coupling is called stable at a ``ratio`` when the
energy stays within ``limit`` of its initial value.

Two energies are measured (``measure``): the energy ``1/2 v^T M v + 1/2 du^T K du``, and the
*rate energy* ``1/2 a^T M a + 1/2 v^T K v``, the same expression for the time derivative of the
equations of motion (``M a' + K v = f'``: velocity in place of displacement, acceleration in
place of velocity), which average-acceleration Newmark also keeps exactly. A coupling that ties
the interface displacements conserves the first (``"conserving"``); one that ties the interface
velocities conserves the second (PH, the converged ``"iterated"``) or dissipates it (GC):
``docs/mts.md``, "Two energies".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from ttbs.case import Case, LayeredTrack, LayeredTrack3D, MatricesBridge, load_case
from ttbs.errors import SolverError
from ttbs.integrate.mts import MTSIntegrator
from ttbs.integrate.stepper import State
from ttbs.integrate.uts import Geometry, UTSIntegrator, static_equilibrium
from ttbs.model.system import System, build_system


def free_vibration_case(base: Case | str | None, vehicle: bool, periods: float = 20.0) -> Case:
    """``base`` (default: the default case) with no dampers, no irregularity, and either no
    train on the structure or one vehicle of ``base`` standing at the bridge's middle."""
    case = load_case(base)
    track, bridge = case.track, case.bridge
    if isinstance(track, LayeredTrack):
        undamped = {
            "track.layers": [dict(lay.model_dump(exclude_none=True), c=0.0)
                             for lay in track.layers],
            "track.bridge_layers": [dict(lay.model_dump(exclude_none=True), c=0.0)
                                    for lay in track.bridge_layers]}
    elif isinstance(track, LayeredTrack3D):
        undamped = {"track.pad.c": 0.0, "track.pad.c_lateral": 0.0, "track.ballast.c": 0.0,
                    "track.subgrade.c": 0.0}
    else:
        raise ValueError("the stability check needs a layered track (2D or 3D)")
    if not case.has_bridge or isinstance(bridge, MatricesBridge) and bridge.damping_file:
        raise ValueError("the stability check needs a bridge damped by a Rayleigh rule")
    mid = case.bridge_start + case.bridge_length / 2  # any bridge (a read one has no .length)
    if vehicle:
        veh = case.train.vehicles[0].model_dump(exclude_none=True)
        for key in ("primary_damping", "secondary_damping", "damping"):
            if key in veh:
                veh[key] = 0.0
        veh["count"] = 1
        vehicles = [veh]
        head = mid + 10.0
    else:
        vehicles = [{"type": "moving-force", "axles": [{"offset": 0.0, "load": 1.0}],
                     "length": 1.0}]
        head = -1e6  # never reaches the structure
    system = build_system(case)
    f1 = float(system.structure.bridge_frequencies[0])
    return case.with_updates({
        **undamped,
        "bridge.damping": {"alpha": 0.0, "beta": 0.0},
        "irregularity.model": "none",
        "train.vehicles": vehicles, "train.head": head, "train.speed": 1e-6,
        "solver.t_end": periods / f1,
    })


@dataclass(frozen=True)
class EnergyDrift:
    """Relative energy ``E(t) / E0 - 1`` over the run: its largest magnitude, its largest
    value (growth; negative when the scheme only dissipates) and its final value."""

    max_abs: float
    final: float
    diverged: bool
    growth: float = np.inf

    @property
    def signed(self) -> float:
        """The drift of largest magnitude, with its sign."""
        return self.growth if self.growth >= self.max_abs else -self.max_abs

    def stable(self, limit: float = 0.01) -> bool:
        """No energy gained beyond ``limit`` (a scheme that only dissipates is stable)."""
        return not self.diverged and self.growth <= limit


def undamped_start(system: System, seed: int = 1, amplitude: float = 1e-4
                   ) -> tuple[NDArray[np.float64], sp.csr_matrix, State]:
    """The start of a free vibration of ``system``: its static equilibrium ``u_s``, its
    stiffness ``K_c`` with the (standing) contacts' tangent, and the state displaced from
    ``u_s`` by a seeded random ``du`` (``amplitude`` times a standard normal sample), at rest,
    with the acceleration ``M^-1 (-K_c du)`` of that displacement."""
    n = system.n
    u_s, _ = static_equilibrium(system.whole(), 0.0)
    H = Geometry(system.whole(), 0.0).H(n)
    Kc = sp.csr_matrix(system.K + H @ sp.diags(system.contacts.k) @ H.T)
    du = amplitude * np.random.default_rng(seed).standard_normal(n)
    a0 = spla.spsolve(sp.csc_matrix(system.M), -(Kc @ du))
    return u_s, Kc, State(u_s + du, np.zeros(n), np.atleast_1d(a0))


def energy_drift(
    case: Case, method: str, ratio: int = 1, partition: str = "bridge",
    coupling: str = "staggered", seed: int = 1, amplitude: float = 1e-4,
    measure: str = "energy",
) -> EnergyDrift:
    """Run the free vibration of ``case`` (from :func:`free_vibration_case`) and measure its
    energy, ``1/2 v^T M v + 1/2 du^T K_c du`` with ``K_c`` the stiffness with the (standing)
    contacts and ``du`` the displacement from the static equilibrium (``measure =
    "energy"``), or its rate energy ``1/2 a^T M a + 1/2 v^T K_c v`` (``"rate"``)."""
    if measure not in ("energy", "rate"):
        raise ValueError(f"measure must be 'energy' or 'rate', not {measure!r}")
    c = case.with_updates({"solver.method": method, "solver.ratio": ratio,
                           "solver.partition": partition, "solver.coupling": coupling})
    system = build_system(c)
    u_s, Kc, init = undamped_start(system, seed, amplitude)

    def energy(state: State) -> float:
        if measure == "rate":
            x, y = state.a, state.v
        else:
            x, y = state.v, state.u - u_s
        return 0.5 * float(x @ (system.M @ x)) + 0.5 * float(y @ (Kc @ y))

    e0 = energy(init)
    values: list[float] = []
    rec = np.zeros(0, dtype=np.int64)
    # the energy at every coarse instant: MTS a window a unit, UTS a step a unit (their units
    # are groups of windows and chunks of steps otherwise), sampled every ratio steps
    if method == "mts":
        integ = MTSIntegrator(system, rec)
        integ.single_windows()
    else:
        integ = UTSIntegrator(system, rec)
        integ.single_steps()
    every = ratio if method == "uts" else 1
    count = [0]

    def observe(t: float, state: State) -> None:
        count[0] += 1
        if count[0] % every == 0:
            values.append(energy(state) / e0 - 1.0)

    try:
        integ.run(initial=init, observer=observe)
    except SolverError:
        return EnergyDrift(np.inf, np.inf, True)
    drift = np.array(values)
    bad = not np.all(np.isfinite(drift))
    if bad:
        return EnergyDrift(np.inf, np.inf, True)
    return EnergyDrift(float(np.abs(drift).max()), float(drift[-1]), False, float(drift.max()))
