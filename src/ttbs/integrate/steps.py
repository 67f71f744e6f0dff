"""Automatic step choice (``dt = "auto"``, ``ratio = "auto"``) and the MTS stability limits.

Rule [seed, after Clough and Penzien]: a step of at most a tenth of the period of the highest
frequency of interest.

- ``dt``: the train-track subsystem's band, at least 1000 Hz (the seed's order of the track's
  dominant frequencies; it gives the seed's 1e-4 s), and four times the sleeper-passing
  frequency ``v / s``.
- ``DT``: partition ``"bridge"``: the bridge's band of EN 1991-2 6.4.6.5,
  ``max(30 Hz, 1.5 f1, f3)``; partition ``"rail"``: also the sleepers' mode on their springs.
- ``ratio = floor(DT / dt)``, capped by :data:`STABLE_RATIO`.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ttbs.case import Case, LayeredTrack
from ttbs.model.system import System

STABLE_RATIO: dict[tuple[str, str], int] = {
    ("bridge", "staggered"): 5,
    ("bridge", "iterated"): 5,
    ("rail", "staggered"): 2,
    ("rail", "iterated"): 2,
    ("bridge", "gc"): 5,
    ("bridge", "ph"): 5,
    ("rail", "gc"): 5,
    ("rail", "ph"): 2,
    ("bridge", "conserving"): 50,
    ("rail", "conserving"): 20,
}
"""Largest ratio whose undamped free vibration (structure alone and with a standing vehicle)
gained less than 1 % energy over 10 first-bending periods, measured by
``benchmarks/stability.py`` (docs/mts.md has the table): 2D models. The dual couplings (GC,
PH): the bridge cut gains +1.8e-3 (structure) and +1.3e-2 (standing car) at m = 10, +0.55 at
m = 20; on the pad cut GC dissipates to m = 5 (-4.7e-3, with the car -3.4e-3) and gains 1.8 %
at 10; PH gains 1.4 % at 5. The conserving coupling keeps that energy to round-off at every
ratio measured (bridge 1 to 50, pads 1 to 20; 3e-12 at most, a few 1e-9 with the car, UTS's
own): its limits are the largest ratios measured (a stable ratio need not be accurate:
docs/mts.md, "The choice")."""

STABLE_RATIO_3D: dict[tuple[str, str], int] = {
    ("bridge", "staggered"): 2,
    ("bridge", "iterated"): 10,
    ("rail", "staggered"): 1,
    ("rail", "iterated"): 10,
    ("bridge", "gc"): 2,
    ("bridge", "ph"): 2,
    ("rail", "gc"): 2,
    ("rail", "ph"): 2,
    ("bridge", "conserving"): 20,
    ("rail", "conserving"): 2,
}
"""The same on the 3D model (two rails on sleeper beams over a 32 m spine girder,
``benchmarks/stability.py`` on it, docs/mts.md): the staggered coupling gains energy at lower
ratios than in 2D (bridge: m = 2 dissipates 2.6e-3, m = 5 gains a factor 39; rail: +5.1e-2
already at m = 1, diverged from m = 2), the iterated one holds to m = 10 (+3.6e-4 bridge,
+1.7e-3 rail); m = 20 was not measured. The conserving coupling keeps the energy to
round-off on the bridge cut to m = 20 (the largest measured; with the car within UTS's
-4.0e-10), on the pad cut too without a train (with the car not measured: 2). GC and PH were
not measured in 3D: 2, the lowest
3D limit measured, so that ``ratio = "auto"`` picks no unmeasured ratio."""


def stable_ratio(partition: str, coupling: str, three_d: bool = False) -> int:
    """The measured stability limit of a partition and coupling, 2D or 3D."""
    return (STABLE_RATIO_3D if three_d else STABLE_RATIO)[(partition, coupling)]


def distinct_frequencies(freqs: np.ndarray, rel: float = 0.01) -> list[float]:
    """Frequencies more than ``rel`` apart (repeated spans repeat their frequencies)."""
    out: list[float] = []
    for f in np.sort(freqs):
        if not out or f > (1 + rel) * out[-1]:
            out.append(float(f))
    return out


def en_cutoff(system: System) -> float:
    """Upper frequency of interest for deck accelerations (Hz): ``max(30, 1.5 f1, f3)``."""
    d = distinct_frequencies(system.structure.bridge_frequencies)
    if not d:
        return 30.0
    f3 = d[2] if len(d) > 2 else 0.0
    return max(30.0, 1.5 * d[0], f3)


def sleeper_frequency(case: Case) -> float:
    """The sleeper's mode on the springs above and below it with the rail held (Hz)."""
    track = case.track
    if not isinstance(track, LayeredTrack) or len(track.layers) < 2:
        return 0.0
    top, below = track.layers[0], track.layers[1]
    return math.sqrt((top.k + below.k) / float(top.mass)) / (2 * math.pi)


ACCURATE_RATIO = 5
"""The largest ratio ``ratio = "auto"`` picks, whatever the stability limit: every coupling
has the same errors against UTS at a given ratio (they are the coarse step's), measured on the
default case (docs/mts.md) as 3.2e-2 of the EN deck acceleration peak at 5 and 0.52 at 20;
the conserving coupling, stable to 50, would otherwise be given 22 there."""


def auto_steps(system: System) -> tuple[float, int, str]:
    """``(dt, ratio, why)`` for the case's ``"auto"`` entries (the given values otherwise)."""
    case = system.case
    s = case.solver
    notes = []
    if s.dt == "auto":
        f_fine = 1000.0
        if isinstance(case.track, LayeredTrack):
            f_fine = max(f_fine, 4 * system.speed / case.track.sleeper_spacing)
        dt = 1.0 / (10 * f_fine)
        notes.append(f"dt = {dt:.3g} s (1/10 of the period at {f_fine:.0f} Hz)")
    else:
        dt = float(s.dt)
    if s.ratio == "auto":
        f_c = en_cutoff(system)
        src = "EN 1991-2 max(30 Hz, 1.5 f1, f3)"
        if s.partition == "rail":
            fs = sleeper_frequency(case)
            if fs > f_c:
                f_c, src = fs, "the sleeper mode"
        ratio_f = max(1, int(math.floor(1.0 / (10 * f_c) / dt + 1e-9)))
        cap = stable_ratio(s.partition, s.coupling, case.is_3d)
        ratio = min(ratio_f, cap, ACCURATE_RATIO)
        notes.append(
            f"ratio = {ratio} (DT = 1/10 of the period at {f_c:.1f} Hz, {src}, gives "
            f"{ratio_f}; stability limit of {s.partition}/{s.coupling}: {cap}; accuracy "
            f"limit {ACCURATE_RATIO})"
        )
    else:
        ratio = int(s.ratio)
    return dt, ratio, "; ".join(notes)


def check_ratio(partition: str, coupling: str, ratio: int, three_d: bool = False) -> None:
    """Warn when ``ratio`` is beyond the measured stability limit (2D or 3D model)."""
    cap = stable_ratio(partition, coupling, three_d)
    if ratio > cap and coupling == "conserving":  # no limit found: the largest ratio measured
        model = "3D" if three_d else "2D"
        warnings.warn(
            f"solver.ratio = {ratio} is beyond the largest ratio measured, {cap}, of partition "
            f"'{partition}' with 'conserving' coupling on a {model} model (it kept the energy "
            "to round-off up to there; beyond is not measured): check against UTS with "
            "`ttbs compare`, or use ratio = 'auto'",
            stacklevel=3,
        )
    elif ratio > cap:
        model = "3D" if three_d else "2D"
        warnings.warn(
            f"solver.ratio = {ratio} is beyond the measured stability limit {cap} of "
            f"partition '{partition}' with '{coupling}' coupling on a {model} model (undamped "
            "free vibrations gain "
            "energy there; damping may hide it): check against UTS with `ttbs compare`, or "
            "use ratio = 'auto'",
            stacklevel=3,
        )
