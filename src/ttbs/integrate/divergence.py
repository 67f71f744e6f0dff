"""Divergence judged against the run's own scales, not only by inf and NaN.

A run whose displacements grow beyond :data:`GROWTH` times its static scale (the largest
displacement of the static equilibrium at t = 0, the irregularity's amplitude, at least
:data:`FLOOR_M`), or whose contact forces grow beyond :data:`GROWTH_P` times the largest static
wheel load, has blown up: linear train-track-bridge dynamics stays within a few times its
static response (end effects and cross-levels gave up to 40 x the static wheel load). The check
reads the state at the checks of the run loop and the contact forces recorded since the last
one: a few reductions over vectors every :data:`CHECK_EVERY` steps or so, nothing per step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ttbs.errors import SolverError

GROWTH = 1e3
"""Growth of the displacements over their static scale that counts as divergence."""
GROWTH_P = 1e2
"""Growth of the contact forces over the largest static wheel load that counts as divergence
(free track ends gave 28 x, independent rail profiles some 40 x: forces of a real run)."""
FLOOR_M = 1e-2
"""Smallest displacement scale (m): a train standing off the structure loads nothing."""
CHECK_EVERY = 128
"""Steps between two checks at most (a unit at least: a UTS chunk, an MTS window)."""


@dataclass
class Scales:
    """The run's static scales and where the DOFs belong (for the message)."""

    u: float
    P: float
    parts: list[tuple[str, NDArray[np.int64]]]
    row: int = 0


def static_scales(system, u0: NDArray[np.float64]) -> Scales:
    """Scales of a run from its static state ``u0`` and its system."""
    scale = max(float(np.abs(u0).max(initial=0.0)), FLOOR_M)
    st = system.structure
    try:  # the profile's amplitude over the track the train covers
        x = np.linspace(st.start - 1.0, st.end + 1.0, 2001)
        scale = max(scale, float(np.abs(system.irregularity.value(x)).max(initial=0.0)))
    except Exception:  # noqa: BLE001 - a scale only; the profile is checked elsewhere
        pass
    loads = np.abs(np.concatenate([system.contacts.load, system.force_load]))
    p = float(loads.max(initial=0.0)) or 1.0
    parts = []
    for name in ("bridge", "track"):
        d = st.dofs(name)
        if len(d):
            parts.append((name, np.asarray(d, dtype=np.int64)))
    parts.append(("vehicles", np.arange(st.n, system.n, dtype=np.int64)))
    return Scales(scale, p, parts)


def _where(scales: Scales, dof: int) -> str:
    for name, d in scales.parts:
        if len(d) and np.any(d == dof):
            return {"bridge": "the bridge", "track": "the track",
                    "vehicles": "the vehicles"}[name]
    return "the structure"


def _advice(system) -> str:
    s = system.case.solver
    tips = []
    if s.beta < s.gamma / 2:
        # unconditional stability needs beta >= gamma / 2: 0.25 is that only for gamma = 0.5
        use = "0.25" if s.gamma == 0.5 else f"beta >= gamma/2 = {s.gamma / 2:g}"
        tips.append(f"solver.beta = {s.beta:g} < gamma/2 is only conditionally stable: use "
                    f"{use} or a much smaller solver.dt")
    if s.method == "mts":
        tips.append(f"lower solver.ratio (now {s.ratio}) or solver.dt (now {s.dt:g} s)"
                    + ("" if s.coupling == "iterated" else ", or coupling = 'iterated'"))
    else:
        tips.append(f"lower solver.dt (now {s.dt:g} s)")
    tips.append("check the case for a negative, huge or tiny parameter (contact.stiffness, "
                "masses, stiffnesses)")
    return "; ".join(tips)


def check_growth(system, scales: Scales, t: float, u: NDArray[np.float64],
                 P: NDArray[np.float64]) -> None:
    """Raise :class:`SolverError` when ``u`` or the contact forces ``P`` (rows recorded
    since the last check) have grown beyond :data:`GROWTH` times their static scales."""
    if u.size:
        i = int(np.argmax(np.abs(u)))
        val = float(abs(u[i]))
        if not np.isfinite(val) or val > GROWTH * scales.u:
            raise SolverError(
                f"the solution diverged at t = {t:.4g} s: a displacement of {_where(scales, i)} "
                f"reached {val:.3g} m, {val / scales.u:.3g} x the run's static scale "
                f"({scales.u:.3g} m): {_advice(system)}")
    if P.size:
        j = int(np.argmax(np.abs(P)) % P.shape[-1])
        val = float(np.abs(P).max())
        if not np.isfinite(val) or val > GROWTH_P * scales.P:
            raise SolverError(
                f"the solution diverged at t = {t:.4g} s: a contact force (the wheel-rail "
                "contacts, "
                f"row {j}) reached {val:.3g} N, "
                f"{val / scales.P:.3g} x the largest static wheel load ({scales.P:.3g} N): "
                f"{_advice(system)}")
