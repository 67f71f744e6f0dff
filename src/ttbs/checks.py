"""Checks of a built system before its run: suspicious input (warnings with the reason) and
the resources the run will need (refused with the estimate when they do not fit).

The resource estimate counts what the run holds at its peak: the recorded histories at full
resolution (every fine step of every recorded DOF: ``u, v, a`` and the contact forces), the
post-processing of :func:`ttbs.results.build_dataset` (probe histories, the EN low-pass,
contact forces and losses, the thinned dataset), and the factorization of the effective
matrix (banded after reverse Cuthill-McKee, or a sparse direct factor); and, for a result
file, its size on disk.
"""

from __future__ import annotations

import math
import os
import shutil
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ttbs.errors import CaseError

ORDERS = 1e6
"""Neighbouring masses or stiffnesses further apart than this ratio get a warning."""
MEMORY_SHARE = 0.9
"""Share of the available memory a run may plan to use."""
STIFF_OVER_INERTIA = 1e12
"""A DOF's stiffness over its Newmark inertia, ``(K_ii + a1 C_ii) / (a0 M_ii)``, beyond which the
step's effective matrix gets a warning (``docs/method.md``, "Rounding in the residual")."""


# --------------------------------------------------------------------------- warnings


def _warn(message: str) -> None:
    warnings.warn(message, stacklevel=3)


def suspicious_input(system: Any) -> list[str]:
    """Warn about input that parses but is probably not what was meant; returns the
    messages. Nothing here stops the run."""
    case = system.case
    out: list[str] = []
    out += _step_warnings(system)
    out += _conditioning_warnings(system)
    out += _train_warnings(case)
    out += _probe_warnings(system)
    out += _order_warnings(case)
    out += _track_mass_warnings(case)
    out += _window_warnings(system)
    out += _solver_option_warnings(case)
    for m in out:
        _warn(m)
    return out


def _step_warnings(system: Any) -> list[str]:
    from ttbs.case import LayeredTrack, LayeredTrack3D
    from ttbs.integrate.steps import en_cutoff

    case = system.case
    s = case.solver
    out = []
    dt = float(s.dt)
    f_bridge = en_cutoff(system) if system.structure.bridge_frequencies.size else 0.0
    f, why = f_bridge, "the bridge band max(30 Hz, 1.5 f1, f3) of EN 1991-2"
    if isinstance(case.track, LayeredTrack | LayeredTrack3D):
        f_sleeper = 4 * system.speed / case.track.sleeper_spacing
        if f_sleeper > f:
            f, why = f_sleeper, "four times the sleeper-passing frequency v / sleeper_spacing"
    if f > 0 and dt > 1.001 / (10 * f):  # the automatic step is exactly a tenth
        out.append(f"solver.dt = {dt:g} s is longer than a tenth of the shortest period of "
                   f"interest ({1 / f:.3g} s at {f:.4g} Hz, {why}): the response there is not "
                   "resolved; lower solver.dt (or 'auto')")
    if s.method == "mts" and f_bridge > 0:
        DT = dt * int(s.ratio)
        if DT > 1.001 / (10 * f_bridge):
            out.append(f"the coarse step solver.ratio x solver.dt = {DT:g} s is longer than a "
                       f"tenth of the period at {f_bridge:.4g} Hz (the bridge band of EN "
                       "1991-2): lower solver.ratio (or 'auto')")
    if s.method == "mts" and s.partition == "rail":  # the sleepers are on the coarse side
        from ttbs.integrate.steps import sleeper_frequency

        f_s = sleeper_frequency(case)
        DT = dt * int(s.ratio)
        if f_s > f_bridge and DT > 1.001 / (10 * f_s):
            out.append(f"the coarse step solver.ratio x solver.dt = {DT:g} s is longer than a "
                       f"tenth of the period at {f_s:.4g} Hz (the sleeper mode, on the coarse "
                       "side of the rail cut): lower solver.ratio (or 'auto')")
    n_steps = system.t_end / dt
    if case.output.every >= n_steps:
        out.append(f"output.every = {case.output.every} is not less than the run's "
                   f"{n_steps:.0f} steps: the time histories keep only t = 0 (the peaks are "
                   "still taken at every step)")
    return out


def _conditioning_warnings(system: Any) -> list[str]:
    """The largest ratio of a DOF's stiffness to its inertia in the step's effective matrix
    ``K + a0 M + a1 C``: ``(K_ii + a1 C_ii) / (a0 M_ii)`` over the DOFs with mass, ``a0 = 1 /
    (beta dt^2)``, ``a1 = gamma / (beta dt)`` (unchanged by the DOF's unit; 2.5 times the
    condition number of ``K + a0 M`` on the beam below), with MTS's coarse step ``ratio x dt``
    (an upper bound for the fine DOFs, which step at ``dt``). Each solve's rounding grows with
    it, and accumulates over the run: on a 20 m beam under 1e-4 s without damping, 7.3e11 at
    2 mm elements (1.7e-3 of the peak off the modal series) and 1.2e13 at 1 mm (7e-2); with
    stiffness-proportional damping the ratio is larger (``1 + gamma beta_R / (beta dt)``
    times), and so is the error. Engineering models stay far below (the embedded cases: 2.5
    to 1,150, MTS's at the coarse step)."""
    import scipy.sparse as sp

    s = system.case.solver
    mts = s.method == "mts"
    step = float(s.dt) * (int(s.ratio) if mts else 1)
    beta, gamma = float(s.beta), float(s.gamma)
    k = sp.csr_matrix(system.K).diagonal()
    c = sp.csr_matrix(system.C).diagonal()
    m = sp.csr_matrix(system.M).diagonal()
    has = m > 0
    if not has.any():
        return []
    worst = float(np.max((k[has] * (beta * step * step) + c[has] * (gamma * step)) / m[has]))
    if worst <= STIFF_OVER_INERTIA:
        return []
    lower = "solver.dt or solver.ratio" if mts else "solver.dt"
    return [f"the step's effective matrix is ill-conditioned: a DOF's stiffness is {worst:.1e} "
            f"times its inertia M / (beta dt^2) at the step of {step:g} s (at most "
            f"{STIFF_OVER_INERTIA:.0e}: elements of millimetres?); each solve's rounding grows "
            "with that ratio and accumulates over the run (a 20 m beam of 1 mm elements under "
            f"1e-4 s: 7 % of the peak); coarsen the mesh or lower {lower}"]


def _train_warnings(case: Any) -> list[str]:
    out = []
    if case.has_track:
        first = case.track.approach[0]
        rear = case.train.head - case.train_length()
        window = case.output.assessment
        # the default assessment window keeps the track's ends out of the wheel-rail peaks
        if (rear < 0 and case.train_length() > first and window is not None
                and window[0] < 5.0):
            out.append(f"the train ({case.train_length():.4g} m) is longer than "
                       f"track.approach[0] ({first:g} m): its rear starts off the track, on "
                       "rigid ground, and rolls over the track end (end effects in the "
                       "contact forces), inside output.assessment; a longer approach, a train "
                       "behind the track (train.head) or a window starting later")
    return out


def _solver_option_warnings(case: Any) -> list[str]:
    """An MTS option set away from its default where the coupling does not use it: it does
    nothing, which the user probably did not mean (``docs/cases.md``, ``[solver]``)."""
    s = case.solver
    if s.method != "mts":
        return []
    out = []
    if s.acceleration != "none" and s.coupling != "iterated":
        out.append(f"solver.acceleration = {s.acceleration!r} applies to coupling = 'iterated' "
                   f"only: it does nothing with {s.coupling!r}")
    if s.relaxation != 1.0 and (s.acceleration == "none" or s.coupling != "iterated"):
        out.append(f"solver.relaxation = {s.relaxation:g} applies to the iterated coupling "
                   "with an acceleration (solver.acceleration) only: it does nothing here")
    if s.coupling in ("gc", "ph", "conserving"):
        for key, default in (("predictor", "constant-acceleration"), ("transfer", "end")):
            if getattr(s, key) != default:
                out.append(f"solver.{key} = {getattr(s, key)!r} does not apply to coupling = "
                           f"{s.coupling!r} (its interface is tied, not predicted): it does "
                           "nothing")
    return out


def _window_warnings(system: Any) -> list[str]:
    """A track window that holds the whole track once the train is on (its reach, ``behind``
    + the train's axles + ``ahead`` + ``shift``, as ``ttbs.model.window`` places it, at
    least the track's length): it saves little, and each of its moves rebuilds and
    refactorizes the system. A train whose axles alone span the track gets a message of its
    own (no shorter window helps)."""
    window = getattr(system.case.track, "window", None)  # none without a track model
    if window is None:
        return []
    track = float(system.structure.end - system.structure.start)  # (a track starts at 0)
    axles = float(system.axle_offset.max(initial=0.0))
    if axles >= track:
        return [f"track.window: the train's axles span {axles:.4g} m, the track {track:.4g} m, "
                "so once the train is on the window holds the whole track: it saves little "
                "and each of its moves rebuilds the system; leave track.window out"]
    span = window.behind + axles + window.ahead + window.shift
    if span < track:
        return []
    return [f"track.window is as long as the track: behind + the train's axles + ahead + shift "
            f"= {span:.4g} m against the track's {track:.4g} m, so once the train is on it "
            "holds the whole track: it saves little and each of its moves rebuilds the "
            "system; leave track.window out, or make it shorter"]


def _track_mass_warnings(case: Any) -> list[str]:
    """A track with mass on a bridge whose ``mass_includes_track`` is not given: the ballast
    and the track may be counted twice (a deck mass with its secondary dead load, then the
    track's masses on top)."""
    from ttbs.case import LayeredTrack, LayeredTrack3D

    track = case.track if case.has_track else None
    if (not case.has_bridge or case.bridge.mass_includes_track is not None
            or not isinstance(track, LayeredTrack | LayeredTrack3D)):
        return []
    from ttbs.model.structure import track_mass_per_sleeper

    per_m = track_mass_per_sleeper(track) / track.sleeper_spacing
    return [f"bridge.mass_includes_track is not given: the track on the bridge adds "
            f"{per_m:,.0f} kg/m (rails, sleepers, ballast) to the bridge's own mass; if "
            "the bridge's mass already holds them (a deck mass with its secondary dead load), "
            "they count twice. Say which: mass_includes_track = false (the track comes on top, "
            "as now) or true (ttbs takes the track's mass off the deck)"]


def _probe_warnings(system: Any) -> list[str]:
    from ttbs.case import BeamBridge, Girder3DBridge
    from ttbs.fem.lines import line_segments

    case = system.case
    out = []
    b = case.bridge
    supports: list[float] = []
    if isinstance(b, BeamBridge | Girder3DBridge):
        x = case.bridge_start
        supports.append(x)
        for span in b.spans:
            x += span
            supports.append(x)
    segments = []
    if "bridge" in system.structure.lines:
        try:
            segments = list(line_segments(system.structure.lines["bridge"]))
        except Exception:  # noqa: BLE001 - a warning only
            segments = []
    for i, p in enumerate(case.output.probes):
        if p.on != "bridge":
            continue
        tol = 1e-6 * max(case.bridge_length, 1.0)
        if any(abs(p.x - s) <= tol for s in supports) and p.component == "uz":
            out.append(f"output.probes[{i}].x: {p.x:g} m is at a support of the bridge: its "
                       "vertical displacement is held at zero there")
        elif segments and not any(a - tol <= p.x <= e + tol for a, e in segments):
            out.append(f"output.probes[{i}].x: {p.x:g} m is in a gap between the deck's "
                       "segments: it reads the ground (zero)")
    return out


def _order_warnings(case: Any) -> list[str]:
    from ttbs.case import BeamBridge, LayeredTrack, TenDof

    groups: list[list[tuple[str, float]]] = []
    tr = case.track
    if isinstance(tr, LayeredTrack):
        for stack in ("layers", "bridge_layers"):
            layers = getattr(tr, stack)
            groups.append([(f"track.{stack}[{i}].k", lay.k) for i, lay in enumerate(layers)])
            groups.append([(f"track.{stack}[{i}].mass", lay.mass)
                           for i, lay in enumerate(layers) if lay.mass is not None])
    b = case.bridge
    if isinstance(b, BeamBridge):
        for key in ("EI", "mass"):
            vals = b.per_span(key)
            groups.append([(f"bridge.{key}[{i}]" if isinstance(getattr(b, key), tuple)
                            else f"bridge.{key}", v) for i, v in enumerate(vals)])
    for i, v in enumerate(case.train.vehicles):
        if isinstance(v, TenDof):
            groups.append([(f"train.vehicles[{i}].{k}", getattr(v, k)) for k in
                           ("body_mass", "bogie_mass", "wheelset_mass")])
            groups.append([(f"train.vehicles[{i}].{k}", getattr(v, k)) for k in
                           ("primary_stiffness", "secondary_stiffness")])
    out = []
    for group in groups:
        vals = [(k, float(v)) for k, v in group if v is not None and v > 0]
        if len(vals) < 2:
            continue
        logs = np.log10([v for _, v in vals])
        if 10 ** (logs.max() - logs.min()) <= ORDERS:
            continue
        centre = float(np.median(logs))
        key, val = max(vals, key=lambda kv: abs(math.log10(kv[1]) - centre))
        out.append(f"{key}: {val:g} is more than {ORDERS:.0e} times away from its neighbours "
                   f"({', '.join(f'{k.rsplit(chr(46), 1)[-1]} {v:g}' for k, v in vals)}): a "
                   "typing error or a unit (kN for N, t for kg)?")
    return out


# --------------------------------------------------------------------------- resources


@dataclass
class Estimate:
    """Bytes a run will need, and its size. The histories are streamed (:mod:`ttbs.recorder`):
    ``history`` is one block of them; ``stored`` the rows the result keeps (every
    ``output.every``-th); ``full_acc`` the probes' and car bodies' accelerations at full
    resolution (for the low-passes). The two are in memory up to
    :data:`~ttbs.recorder.SCRATCH_BYTES` together, else in scratch files on disk (the result
    file is then written from them a chunk at a time)."""

    steps: int
    rows: int
    recorded: int
    contacts: int
    history: int
    post: int
    factor: int
    disk: int
    stored: int = 0
    kept: int = 0
    full_acc: int = 0

    @property
    def memory(self) -> int:
        return self.history + self.post + self.factor


def _gb(n: float) -> str:
    return f"{n / 1e9:.3g} GB" if n >= 1e8 else f"{n / 1e6:.3g} MB"


def available_memory() -> int | None:
    """Bytes of memory a new allocation can get: MemAvailable, capped by a cgroup limit."""
    out = None
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    out = int(line.split()[1]) * 1024
    except (OSError, ValueError):
        pass
    for path in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            text = Path(path).read_text().strip()
        except OSError:
            continue
        if text.isdigit():
            try:
                used = int(Path(path).with_name("memory.current").read_text().strip())
            except (OSError, ValueError):
                used = 0
            limit = max(int(text) - used, 0)
            out = limit if out is None else min(out, limit)
    return out


def factor_bytes(system: Any) -> int:
    """Bytes of the factorization of the whole effective matrix (MTS: about the same for its
    two sides together): banded after reverse Cuthill-McKee, or, when that band is too wide,
    a sparse factor guessed at 30 x the matrix's entries."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    K = sp.csr_matrix(system.K + system.M)
    n = K.shape[0]
    if n == 0:
        return 0
    perm = reverse_cuthill_mckee(K, symmetric_mode=True)
    P = K[perm][:, perm].tocoo()
    bw = int(np.abs(P.row - P.col).max(initial=0))
    band = (bw + 1) * n * 8
    sparse = 30 * K.nnz * 12
    return int(min(band, sparse))


def estimate(system: Any, n_recorded: int, n_probe: int, n_disp: int = 0,
             to_file: bool = False) -> Estimate:
    """What the run of ``system`` will need (module docstring); ``n_disp`` DOFs are recorded
    in displacement only (the deck's twist and end rotations); ``to_file``: the run has a
    result file (its recorder may keep the histories on disk, next to it)."""
    s = system.case.solver
    dt = float(s.dt)
    steps = max(1, math.ceil(system.t_end / dt - 1e-9))
    if s.method == "mts":
        m = int(s.ratio)
        steps = math.ceil(steps / m) * m
    rows = steps + 1
    nc = system.contacts.n
    n_axle = len(system.axle_order) * system.sides
    nv = len(system.body_dof) if (np.asarray(system.body_dof) >= 0).any() else 0
    from ttbs.recorder import BLOCK_ROWS, SCRATCH_BYTES

    history = min(rows, BLOCK_ROWS + 1 + int(s.ratio if s.method == "mts" else 1)) * (
        3 * n_recorded + n_disp + nc) * 8
    every = system.case.output.every
    kept = math.ceil(rows / every)
    stored = kept * (3 * n_probe * 8 + n_axle * 9 + 3 * nv * 8)
    full_acc = rows * (n_probe + nv) * 8  # the probes' and car bodies' accelerations
    # the recorder's rule (ttbs.recorder.Recorder): with a result file, on disk beyond
    # SCRATCH_BYTES together; without one, the stored rows in memory, the accelerations on
    # disk beyond SCRATCH_BYTES alone
    if to_file and stored + full_acc > SCRATCH_BYTES:
        from ttbs.results import LAZY_ROWS  # the file is written a chunk of instants a time

        chunk = stored * min(LAZY_ROWS, kept) // max(kept, 1)
        post, scratch = 2 * chunk, stored + full_acc
    else:  # the dataset made of the stored rows (copies of a part)
        in_memory = full_acc if full_acc <= SCRATCH_BYTES else 0
        post, scratch = 2 * stored + in_memory, full_acc - in_memory
    post += 4 * rows * 8  # one probe's EN low-pass
    return Estimate(steps=steps, rows=rows, recorded=n_recorded, contacts=nc, history=history,
                    post=post, factor=factor_bytes(system),
                    disk=stored + 200_000 + scratch, stored=stored, kept=kept,
                    full_acc=full_acc)


def check_resources(system: Any, n_recorded: int, n_probe: int,
                    output: str | Path | None = None, n_disp: int = 0) -> Estimate:
    """Refuse a run whose memory or result file cannot fit (:class:`CaseError` with the
    estimate and what to change); returns the estimate."""
    e = estimate(system, n_recorded, n_probe, n_disp, to_file=output is not None)
    avail = available_memory()
    if avail is not None and e.memory > MEMORY_SHARE * avail:
        raise CaseError("memory", f"the run needs about {_gb(e.memory)} (results "
                        f"{_gb(e.stored)}: {e.kept:,} stored instants of {e.rows:,}; with "
                        f"the full-resolution accelerations and the dataset {_gb(e.post)}; "
                        f"histories {_gb(e.history)} a block; factorization "
                        f"{_gb(e.factor)}) and {_gb(avail)} are available: fewer probes "
                        "(output.probes), a larger output.every, a shorter run "
                        "(solver.t_end) or a larger solver.dt")
    if output is not None:
        folder = Path(output).parent
        try:
            free = shutil.disk_usage(folder if str(folder) else Path(".")).free
        except OSError:
            free = None
        old = 0
        try:
            old = os.lstat(output).st_size  # replaced, so its space comes back
        except OSError:
            pass
        if free is not None and e.disk > free + old:
            raise CaseError(str(output), f"the result file needs about {_gb(e.disk)} and "
                            f"{_gb(free)} are free on its disk: a larger output.every, fewer "
                            "probes or another disk")
    return e
