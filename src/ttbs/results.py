"""Results: the ``xarray.Dataset`` of ``docs/cases.md``, its peaks, and the NetCDF file.

Peaks are taken from the full-resolution histories before ``output.every`` thins them, and are
stored in the dataset too (``*_min``, ``*_max``, ``*_peak`` variables), so a file read back gives
the same :meth:`Result.summary`.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import signal
import socket
import stat
import tempfile
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp
import xarray as xr
from numba import njit
from numpy.typing import NDArray

from ttbs.case import BeamBridge, Girder3DBridge
from ttbs.errors import CaseError, Interrupted, SolverError
from ttbs.fem.lines import line_segments
from ttbs.fem.mesh import pad_stencils
from ttbs.integrate.base import History
from ttbs.model.system import System

TWIST_BASE = 3.0
"""m: the length over which the deck twist is measured (EN 1990 A2.4.4.2.2)."""


@dataclass(frozen=True)
class DeckRecords:
    """What the deck checks read, recorded in displacement only (:attr:`History.w`).

    ``dofs``: the recorded DOFs (the deck's ``rx`` at its nodes in 3D, its ``ry`` at its
    ends; modal coordinates for a modal bridge). ``twist_op`` ``(n_twist, len(dofs))`` gives
    the twist over :data:`TWIST_BASE` m starting at ``twist_x``: the change of the cross-level
    ``w_left - w_right`` of the deck at the rails (``gauge`` apart) from ``x`` to ``x + 3``.
    ``end_op`` ``(n_end, len(dofs))`` gives the rotation at each deck end at ``end_x``: ``ry``
    of the deck next to an abutment (``end_kind = "abutment"``), the angle between the two
    decks at a joint (``"joint"``: ``ry`` of the next deck's start less ``ry`` of the
    previous deck's end)."""

    dofs: NDArray[np.int64]
    twist_x: NDArray[np.float64]
    twist_op: sp.csr_matrix
    gauge: float
    end_x: NDArray[np.float64]
    end_kind: list[str]
    end_op: sp.csr_matrix
    segments: list[tuple[float, float]]


@dataclass(frozen=True)
class RecordPlan:
    """Which DOFs to record, and how probes interpolate them."""

    dofs: NDArray[np.int64]
    probe_weights: NDArray[np.float64]  # (n_probe, w): the stencil of each probe
    n_probe: int
    n_vehicle: int
    deck: DeckRecords | None = None

    @property
    def disp_dofs(self) -> NDArray[np.int64]:
        """The DOFs recorded in displacement only."""
        return self.deck.dofs if self.deck is not None else np.zeros(0, dtype=np.int64)


def probe_table(system: System) -> list[tuple[str, float, str, float, str]]:
    """The probes ``(name, x, on, y, component)`` of the case, or one at the middle of every
    span (a segment of the deck line for a bridge read from matrices) when none are given;
    a 3D bridge also gets the twist there (``span1-mid-twist``, component ``rx``)."""
    case = system.case
    if case.output.probes:
        return [(p.name, p.x, p.on, p.y, p.component) for p in case.output.probes]
    out: list[tuple[str, float, str, float, str]] = []
    own = own_spans(case)
    if own is not None:
        mids = [x0 + span / 2 for x0, span in own]
    else:
        mids = [0.5 * (a + e) for a, e in line_segments(system.structure.lines["bridge"])]
    for i, x in enumerate(mids):
        out.append((f"span{i + 1}-mid", x, "bridge", 0.0, "uz"))
    if "bridge-twist" in system.structure.lines:
        for i, x in enumerate(mids):
            out.append((f"span{i + 1}-mid-twist", x, "bridge", 0.0, "rx"))
    return out


_COMPONENT_LINE = {"uz": "", "uy": "-lateral", "ux": "-axial", "rx": "-twist",
                   "ry": "-rotation"}


def record_plan(system: System) -> RecordPlan:
    probes = probe_table(system) if system.structure.contact_line is not None else []
    dofs, weights = [], []
    lines = system.structure.lines
    for i, (_, x, on, y, comp) in enumerate(probes):
        name = on + _COMPONENT_LINE[comp] if on == "bridge" else on
        if name not in lines or (comp != "uz" and on != "bridge"):
            raise CaseError(f"output.probes[{i}].component",
                            f"{comp!r} is not available on {on!r} of this model")
        d, N = lines[name].weights(np.array([x]), np.array([y]) if comp == "uz" else None)
        dofs.append(d[0])
        weights.append(N[0])
    pd, pw = pad_stencils(dofs, weights)
    return RecordPlan(
        dofs=np.concatenate([pd.ravel(), system.body_dof, system.pitch_dof]).astype(np.int64),
        probe_weights=pw,
        n_probe=len(probes),
        n_vehicle=len(system.body_dof),
        deck=deck_records(system),
    )


def rail_positions(case: Any) -> tuple[float, float]:
    """Lateral positions ``(y_left, y_right)`` of the two rails on a 3D deck: the 3D track's
    (``track.offset +- gauge / 2``), else the deck's track (``bridge.track_offset``,
    ``bridge.gauge``; the standard gauge on the deck axis for a deck without those keys)."""
    from ttbs.case import LayeredTrack3D

    tr = case.track if case.has_track else None
    if isinstance(tr, LayeredTrack3D):
        e, g = float(tr.offset), float(tr.gauge)
    else:
        e = float(getattr(case.bridge, "track_offset", 0.0))
        g = float(getattr(case.bridge, "gauge", 1.435))
    return e + g / 2, e - g / 2


def _sub_line(line: Any, i: int) -> Any:
    """Element ``i`` of ``line`` (a :class:`~ttbs.fem.lines.Line` or a modal line over one)
    as a line of its own."""
    from ttbs.fem.lines import Line, ModalLine

    base = line.base if isinstance(line, ModalLine) else line
    sub = Line(base.x0[[i]], base.length[[i]], base.dofs[[i]], base.basis)
    return ModalLine(sub, line.Phi, line.first) if isinstance(line, ModalLine) else sub


def _rows(n_cols_of: dict[int, int], stencils: list[list[tuple[NDArray[np.int64],
          NDArray[np.float64]]]]) -> sp.csr_matrix:
    """A CSR matrix with one row a list of ``(dofs, weights)`` (ground entries dropped),
    its columns the positions of the DOFs in ``n_cols_of``."""
    rows, cols, vals = [], [], []
    for r, parts in enumerate(stencils):
        for d, N in parts:
            keep = d >= 0
            rows += [r] * int(keep.sum())
            cols += [n_cols_of[int(k)] for k in d[keep]]
            vals += list(N[keep])
    return sp.csr_matrix((vals, (rows, cols)), shape=(len(stencils), len(n_cols_of)))


def deck_records(system: System) -> DeckRecords | None:
    """The deck's twist bases (3D decks) and ends (every deck with a rotation line), or
    ``None`` without a deck.

    The twist ``g (rx(x + 3) - rx(x))`` is linear in ``x`` between the points where ``x`` or
    ``x + 3`` is a node of the deck (``rx`` is linear between nodes): its largest value lies
    at one of them, so those are the bases (``x + 3`` from the deck's start to ``x`` at its
    end; a point off the deck is on the ground)."""
    from ttbs.fem.lines import Line, ModalLine

    st = system.structure
    lines = st.lines
    if "bridge" not in lines or system.structure.contact_line is None:
        return None
    deck = lines["bridge"]
    base = deck.base if isinstance(deck, ModalLine) else deck
    if not isinstance(base, Line):
        return None
    parts_tw: list[list[tuple[NDArray[np.int64], NDArray[np.float64]]]] = []
    twist_x = np.zeros(0)
    g = 0.0
    if "bridge-twist" in lines:
        yl, yr = rail_positions(system.case)
        g = yl - yr
        nodes = np.unique(np.concatenate([base.x0, base.x0 + base.length]))
        s = np.unique(np.round(np.concatenate([nodes, nodes - TWIST_BASE]), 9))
        twist_x = s[(s + TWIST_BASE >= base.start - 1e-9) & (s <= base.end + 1e-9)]
        tw = lines["bridge-twist"]
        d1, N1 = tw.weights(twist_x + TWIST_BASE)
        d0, N0 = tw.weights(twist_x)
        parts_tw = [[(d1[i], g * N1[i]), (d0[i], -g * N0[i])] for i in range(len(twist_x))]
    parts_end: list[list[tuple[NDArray[np.int64], NDArray[np.float64]]]] = []
    end_x, end_kind = [], []
    if "bridge-rotation" in lines:
        rot = lines["bridge-rotation"]
        d, w = base.dofs, base.width // 2
        ne = len(base.x0)
        starts = [i for i in range(ne) if i == 0 or not np.array_equal(d[i - 1, w:], d[i, :w])]
        ends = [i - 1 for i in starts[1:]] + [ne - 1]

        def at(i: int, x: float) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
            dd, NN = _sub_line(rot, i).weights(np.array([x]))
            return dd[0], NN[0]

        for k, (i0, i1) in enumerate(zip(starts, ends, strict=True)):
            x_start = float(base.x0[i0])
            x_end = float(base.x0[i1] + base.length[i1])
            prev_end = (float(base.x0[starts[k] - 1] + base.length[starts[k] - 1])
                        if k > 0 else -np.inf)
            if k > 0 and abs(prev_end - x_start) <= 1e-6 * max(1.0, abs(x_start)):
                dp, Np = at(ends[k - 1], prev_end)
                ds_, Ns = at(i0, x_start)
                parts_end.append([(ds_, Ns), (dp, -Np)])
                end_kind.append("joint")
                end_x.append(x_start)
            else:
                if k > 0:  # the previous deck's end, next to the ground
                    parts_end.append([at(ends[k - 1], prev_end)])
                    end_kind.append("abutment")
                    end_x.append(prev_end)
                parts_end.append([at(i0, x_start)])
                end_kind.append("abutment")
                end_x.append(x_start)
            if k == len(starts) - 1:
                parts_end.append([at(i1, x_end)])
                end_kind.append("abutment")
                end_x.append(x_end)
    used = sorted({int(k) for parts in parts_tw + parts_end for dd, _ in parts for k in dd
                   if k >= 0})
    col = {k: j for j, k in enumerate(used)}
    return DeckRecords(dofs=np.array(used, dtype=np.int64), twist_x=twist_x,
                       twist_op=_rows(col, parts_tw), gauge=g,
                       end_x=np.array(end_x, dtype=float), end_kind=end_kind,
                       end_op=_rows(col, parts_end), segments=_spans(system, deck))


def own_spans(case: Any) -> list[tuple[float, float]] | None:
    """``(x_start, length)`` of each span of a ``beam`` or ``girder3d`` bridge, from the bridge
    start (its supports are where they end, held rigidly, on elastic bearings or on piers);
    ``None`` for other bridges, whose spans only their deck line tells."""
    b = case.bridge
    if not isinstance(b, BeamBridge | Girder3DBridge):
        return None
    x0, out = case.bridge_start, []
    for span in b.spans:
        out.append((x0, span))
        x0 += span
    return out


def _spans(system: System, deck: Any) -> list[tuple[float, float]]:
    """The deck's spans ``(x_start, x_end)``, which the deflection check's ``L`` is: a
    ``beam`` or ``girder3d`` bridge's own (:func:`own_spans`); any other deck's segments
    between the nodes held vertically (:func:`ttbs.fem.lines.line_segments`)."""
    own = own_spans(system.case)
    if own is None:
        return line_segments(deck)
    return [(float(x0), float(x0 + span)) for x0, span in own]


def lowpass(x: NDArray[np.float64], dt: float, cutoff: float, order: int = 4
            ) -> NDArray[np.float64]:
    """Zero-phase Butterworth low-pass of ``order`` along the last axis (``cutoff``: its corner,
    Hz). Run forwards and backwards (``sosfiltfilt``), its amplitude gain is
    ``1 / (1 + (f / cutoff)^(2 order))``: one half at the corner. A record too short for the
    filter's padding, or a corner at or above the Nyquist frequency, is returned unfiltered."""
    from scipy.signal import butter, sosfiltfilt

    nyquist = 0.5 / dt
    if cutoff >= nyquist:
        return x
    sos = butter(order, cutoff / nyquist, output="sos")
    if x.shape[-1] <= 3 * (2 * len(sos) + 1):  # sosfiltfilt's default padding
        return x
    return sosfiltfilt(sos, x, axis=-1)


EN_ORDER = 8
EN_CORNER = 4.0 / 3.0
"""The EN low-pass (:func:`en_lowpass`): a zero-phase Butterworth of order 8 with its corner at
``4/3`` of the frequency limit ``f_max``."""


def en_lowpass(x: NDArray[np.float64], dt: float, f_max: float) -> NDArray[np.float64]:
    """The deck acceleration as EN 1990 A2.4.4.2.1 counts it: frequencies up to
    ``f_max = max(30 Hz, 1.5 f1, f3)`` (the result attribute ``en_cutoff``) pass, higher ones
    are removed.

    A filter with its corner at ``f_max`` would halve ``f_max`` itself (``f3`` on most spans,
    the mode the limit is there to keep). The corner sits at ``4/3 f_max`` and the order is 8
    (16 forwards and backwards): amplitude gain 0.990 at ``f_max``, 0.9997 at ``0.8 f_max``,
    0.5 at ``4/3 f_max``, 0.13 at ``1.5 f_max``, 0.0015 at ``2 f_max``. Measured on a moving
    force over a simply supported beam (``tests/analytical/test_en_acceleration.py``): the
    filtered peak equals the peak of the modal series of the modes up to ``f_max`` to
    0.2-0.6 %, where the corner at ``f_max`` gave 10-13 % less.
    """
    return lowpass(x, dt, EN_CORNER * f_max, order=EN_ORDER)


ASSESSMENT_MARGIN = 10.0
"""m around the bridge that the default assessment window takes in."""
END_MARGIN = 5.0
"""m inside the track's ends where the default assessment window stops at the latest."""


def assessment_window(system: System) -> tuple[float, float]:
    """``(x_start, x_end)`` (m) of the wheel-rail and car-body peaks: ``output.assessment``, or
    the bridge and :data:`ASSESSMENT_MARGIN` around it, kept :data:`END_MARGIN` inside the
    modelled track's ends (where a wheel runs off the track onto rigid ground and is kicked);
    without a bridge the track less those margins; with neither the whole line."""
    case = system.case
    if case.output.assessment is not None:
        return float(case.output.assessment[0]), float(case.output.assessment[1])
    st = system.structure
    if not case.has_track and not case.has_bridge:
        return -np.inf, np.inf
    lo, hi = st.start + END_MARGIN, st.end - END_MARGIN
    if case.has_bridge and case.has_track:
        b0 = case.bridge_start
        lo = max(lo, b0 - ASSESSMENT_MARGIN)
        hi = min(hi, b0 + case.bridge_length + ASSESSMENT_MARGIN)
    if not lo < hi:  # a track too short for the margins: the whole structure
        lo, hi = st.start, st.end
    return float(lo), float(hi)


def _inside(system: System, offsets: NDArray[np.float64], time: NDArray[np.float64],
            window: tuple[float, float]) -> NDArray[np.bool_]:
    """``(len(offsets), len(time))``: the points ``offsets`` behind the head inside the
    assessment window at each instant."""
    x = system.head - np.asarray(offsets)[:, None] + system.speed * np.asarray(time)[None, :]
    return (x >= window[0]) & (x <= window[1])


def build_dataset(
    system: System, hist: History, plan: RecordPlan, attrs: dict[str, Any],
    keep_files: bool = False,
) -> xr.Dataset:
    """The result dataset; ``attrs`` adds the solver's attributes. The quantities come from
    the history's recorder when it was streamed, else from a recorder that takes the history
    (held whole) in blocks: the same code either way (:mod:`ttbs.recorder`). The recorder's
    scratch files are removed at the end unless ``keep_files`` (a run with a checkpoint: the
    checkpoint names them, and stays resumable until the result is written; the caller
    removes them with it, :meth:`Result.release`); their paths are the dataset's
    ``ds.encoding["ttbs_scratch"]``."""
    from ttbs.recorder import BLOCK_ROWS, Recorder

    window = assessment_window(system)
    dt_full = float(hist.time[1] - hist.time[0]) if len(hist.time) > 1 else 0.0
    rec = hist.stream
    if rec is None:
        rec = Recorder(system, plan, len(hist.time), dt_full, window)
        for r0 in range(0, len(hist.time), BLOCK_ROWS):
            r1 = min(r0 + BLOCK_ROWS, len(hist.time))
            rec.consume(r0, hist.u[r0:r1], hist.v[r0:r1], hist.a[r0:r1], hist.P[r0:r1],
                        hist.w[r0:r1] if hist.w.shape[0] else None)
    try:
        ds = _dataset(system, hist, plan, attrs, rec, window, dt_full)
        ds.encoding["ttbs_scratch"] = list(rec.scratch_paths.values()) if keep_files else []
        return ds
    finally:
        rec.close(unlink=not keep_files)


LAZY_ROWS = 16384
"""Instants a chunk of a history read from the recorder's scratch files (:func:`_lazy`)."""


def _lazy(x: Any) -> Any:
    """``x`` as the dataset holds it: a history the recorder kept on disk
    (:class:`~ttbs.recorder.DiskRows`, or a list of them) as a dask array read in chunks of
    :data:`LAZY_ROWS` instants, so that writing the result file streams it (``to_netcdf``
    computes a chunk at a time) instead of holding it whole; an array in memory as it is."""
    if isinstance(x, list):
        return [_lazy(y) for y in x]
    lazy = getattr(x, "lazy", None)
    return x if lazy is None else lazy(LAZY_ROWS)


def _dataset(system: System, hist: History, plan: RecordPlan, attrs: dict[str, Any],
             rec: Any, window: tuple[float, float], dt_full: float) -> xr.Dataset:
    case = system.case
    every = case.output.every
    keep = slice(None, None, every)
    npb, nv = plan.n_probe, plan.n_vehicle
    fc = float(attrs.get("en_cutoff", 0.0))
    two = system.sides == 2
    force3, loss3 = _lazy(rec.force), _lazy(rec.loss)
    force, loss = (force3, loss3) if two else (force3[:, 0], loss3[:, 0])
    wdims = ("wheelset", "side", "time") if two else ("wheelset", "time")
    probes = probe_table(system) if npb else []
    coords: dict[str, Any] = {
        "time": ("time", hist.time[keep], {"units": "s"}),
        "probe": ("probe", [p[0] for p in probes]),
        "probe_x": ("probe", np.array([p[1] for p in probes], dtype=float), {"units": "m"}),
        "probe_on": ("probe", [p[2] for p in probes]),
        "probe_y": ("probe", np.array([p[3] for p in probes], dtype=float), {"units": "m"}),
        "probe_component": ("probe", [p[4] for p in probes]),
        "wheelset": ("wheelset", np.arange(len(system.axle_order))),
        "wheelset_offset": ("wheelset", system.axle_offset - system.axle_offset.min(),
                            {"units": "m", "long_name": "distance behind the head"}),
        "wheelset_kind": ("wheelset", ["contact" if k == "c" else "force"
                                       for k, _ in system.axle_order]),
        "vehicle": ("vehicle", np.arange(nv)),
        "vehicle_middle": ("vehicle", _vehicle_middles(system) - system.axle_offset.min()
                           if nv else np.zeros(0),
                           {"units": "m", "long_name": "distance of the vehicle's middle "
                            "behind the head"}),
    }

    def wheel_peak(f: Any, x: NDArray[np.float64]) -> NDArray[np.float64]:
        return _nanpeak(f, x, 1) if x.size else np.full(len(x), np.nan)

    data: dict[str, Any] = {
        "displacement": (("probe", "time"), _lazy(rec.disp), {"units": "m"}),
        "velocity": (("probe", "time"), _lazy(rec.vel), {"units": "m/s"}),
        "acceleration": (("probe", "time"), _lazy(rec.acc), {"units": "m/s2"}),
        "contact_force": (wdims, force, {"units": "N", "long_name": "compression positive"}),
        "contact_loss": (wdims, loss),
        "displacement_min": ("probe", rec.dmin, {"units": "m"}),
        "displacement_max": ("probe", rec.dmax, {"units": "m"}),
        "acceleration_peak": ("probe", rec.amax, {"units": "m/s2"}),
        "acceleration_en_peak": ("probe", rec.en_peaks(fc), {
            "units": "m/s2", "long_name": "peak after the EN 1990 A2 low-pass passing up to "
            "en_cutoff (Hz)"}),
        "contact_force_min": ("wheelset", wheel_peak(np.nanmin, rec.fmin), {
            "units": "N", "long_name": "in the assessment window"}),
        "contact_force_max": ("wheelset", wheel_peak(np.nanmax, rec.fmax), {
            "units": "N", "long_name": "in the assessment window"}),
        "contact_loss_count": ("wheelset", rec.loss_n, {
            "long_name": "instants of contact loss (a side each) in the assessment window"}),
        "contact_loss_duration": ("wheelset", rec.loss_rows * dt_full, {
            "units": "s", "long_name": "time without contact (either side) in the assessment "
            "window"}),
    }
    if two:
        coords["side"] = ("side", ["left", "right"])
        data["contact_force_side_min"] = (("wheelset", "side"), rec.fmin, {"units": "N"})
        data["contact_force_side_max"] = (("wheelset", "side"), rec.fmax, {"units": "N"})
    deck = plan.deck
    if deck is not None and rec.deck is None:
        deck = None  # a history recorded without the deck's DOFs (an integrator run by hand)
    if npb or deck is not None:
        ts = hist.time[keep]
        if len(ts) > STATIC_SAMPLES:  # the static response is smooth in the train's position
            ts = np.linspace(ts[0], ts[-1], STATIC_SAMPLES)
        ys, ws = static_history(system, plan, ts)
    if deck is not None:
        data.update(_deck_variables(system, deck, rec.deck, ws, coords))
    if npb:
        comp = np.array([p[4] for p in probes])
        with np.errstate(divide="ignore", invalid="ignore"):
            smin = ys.min(axis=1, initial=np.inf)
            dyn = np.where((comp == "uz") & (smin < 0), rec.dmin / smin - 1.0, np.nan)
        data["static_displacement_min"] = ("probe", smin, {
            "units": "m", "long_name": "least displacement under the train standing at each "
            "position (static)"})
        data["dynamic_factor"] = ("probe", dyn, {
            "long_name": "phi'dyn = max dynamic / max static downward displacement - 1"})
    has_body = system.body_dof >= 0
    if has_body.any():
        nan = np.where(has_body, 1.0, np.nan)[:, None]
        body = _lazy(rec.body)
        data["body_displacement"] = (("vehicle", "time"), body[0] * nan, {"units": "m"})
        data["body_acceleration"] = (("vehicle", "time"), body[1] * nan, {"units": "m/s2"})
        data["body_pitch"] = (("vehicle", "time"), body[2] * nan, {"units": "rad"})
        data["body_acceleration_peak"] = ("vehicle", rec.bmax * nan[:, 0], {
            "units": "m/s2", "long_name": "while the vehicle's middle is in the assessment "
            "window"})
        from ttbs.recorder import BODY_CUTOFF

        data["body_acceleration_filtered_peak"] = ("vehicle", rec.body_peaks(BODY_CUTOFF), {
            "units": "m/s2", "cutoff": BODY_CUTOFF, "long_name": "after a low-pass with its "
            "corner at cutoff (Hz), while the vehicle's middle is in the assessment window"})
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(attrs)
    ds.attrs["assessment_start"] = window[0]
    ds.attrs["assessment_end"] = window[1]
    ds.attrs["head"] = float(system.head)
    if case.has_bridge:
        ds.attrs["bridge_start"] = float(case.bridge_start)
        ds.attrs["bridge_end"] = float(case.bridge_start + case.bridge_length)
    if plan.deck is not None:
        ds.attrs["deck_segments"] = np.array(plan.deck.segments, dtype=float).ravel()
        if len(plan.deck.twist_x):
            ds.attrs["twist_gauge"] = plan.deck.gauge
            ds.attrs["twist_base"] = TWIST_BASE
            ds.attrs["track_twist_peak"] = track_twist_peak(system)
    return ds


def _abs_peaks(op: sp.csr_matrix, W: NDArray[np.float64]) -> NDArray[np.float64]:
    """``max_t |op @ W[t]|`` of every row of ``op`` (:func:`_abs_peaks_kernel`: an instant's
    row of ``W`` at a time, no product held; scipy's ``op @ W.T`` copied the transpose of a
    block of ``W`` first, 1.5 s of a large bridge's results)."""
    op = sp.csr_matrix(op)
    out = np.zeros(op.shape[0])
    if op.shape[0] == 0 or len(W) == 0:
        return out
    _abs_peaks_kernel(op.indptr.astype(np.int64), op.indices.astype(np.int64),
                      np.asarray(op.data, dtype=float),
                      np.ascontiguousarray(W, dtype=float), out)
    return out


@njit(cache=True, nogil=True)
def _abs_peaks_kernel(indptr, indices, data, W, out):  # noqa: ANN001, ANN202  # pragma: no cover
    """``out[r] = max(out[r], max_t |sum_q data[q] W[t, indices[q]]|)`` over the CSR rows
    ``r``, each row's sum in CSR order (scipy's)."""
    for t in range(W.shape[0]):
        for r in range(out.shape[0]):
            acc = 0.0
            for q in range(indptr[r], indptr[r + 1]):
                acc += data[q] * W[t, indices[q]]
            acc = abs(acc)
            if acc > out[r]:
                out[r] = acc


def _deck_variables(system: System, deck: DeckRecords,
                    run: tuple[NDArray[np.float64], NDArray[np.float64]],
                    W_static: NDArray[np.float64], coords: dict[str, Any]) -> dict[str, Any]:
    """The deck twist and end rotation peaks of the run (``run``: the recorder's, twist and
    end rotations) and of the static run (the train standing at each position); adds their
    coordinates to ``coords``."""
    data: dict[str, Any] = {}
    if len(deck.twist_x):
        coords["twist_x"] = ("twist", deck.twist_x, {
            "units": "m", "long_name": f"start of the {TWIST_BASE:g} m base of the twist"})
        what = (f"change of the deck's cross-level at the rails ({deck.gauge:g} m apart) over "
                f"{TWIST_BASE:g} m")
        data["deck_twist_peak"] = ("twist", run[0], {
            "units": "m", "long_name": f"largest {what}"})
        data["deck_twist_static_peak"] = ("twist", _abs_peaks(deck.twist_op, W_static), {
            "units": "m", "long_name": f"largest {what}, the train standing (static)"})
    if len(deck.end_x):
        coords["deck_end_x"] = ("deck_end", deck.end_x, {"units": "m"})
        coords["deck_end_kind"] = ("deck_end", deck.end_kind)
        what = ("rotation of the deck's end next to an abutment, or the angle between two "
                "decks at a joint")
        data["end_rotation_peak"] = ("deck_end", run[1], {
            "units": "rad", "long_name": f"largest {what}"})
        data["end_rotation_static_peak"] = ("deck_end", _abs_peaks(deck.end_op, W_static), {
            "units": "rad", "long_name": f"largest {what}, the train standing (static)"})
    return data


def track_twist_peak(system: System, step: float = TWIST_BASE / 60) -> float:
    """The largest twist of the rails' own profiles (the change over :data:`TWIST_BASE` m of
    the cross-level of the left and the right rail's irregularity) over the deck and
    :data:`TWIST_BASE` m before it, sampled every ``step`` m; 0 with one profile for both
    rails."""
    from ttbs.model.system import MeanProfile

    lines = system.lines
    if len(lines) == 2:
        left, right = lines[0].irregularity, lines[1].irregularity
    elif len(lines) == 1 and isinstance(lines[0].irregularity, MeanProfile):
        left, right = lines[0].irregularity.left, lines[0].irregularity.right
    else:
        return 0.0
    if left is right:
        return 0.0
    deck = system.structure.lines["bridge"]
    n3 = int(round(TWIST_BASE / step))
    x = deck.start - TWIST_BASE + step * np.arange(
        int(np.ceil((deck.end - deck.start + TWIST_BASE) / step)) + 1)
    xe = np.append(x, x[-1] + step * np.arange(1, n3 + 1))
    c = np.asarray(left.value(xe) - right.value(xe), dtype=float)
    return float(np.abs(c[n3:] - c[:-n3]).max(initial=0.0))


STATIC_SAMPLES = 5000
"""Most positions of the train at which the static run is solved (evenly in time)."""


def static_probe_history(system: System, plan: RecordPlan, times: NDArray[np.float64]
                         ) -> NDArray[np.float64]:
    """``(probe, time)``: the probes' part of :func:`static_history`."""
    return static_history(system, plan, times)[0]


def static_history(system: System, plan: RecordPlan, times: NDArray[np.float64],
                   by_instant: bool | None = None
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The probes' displacement under the train standing still at its
    position of each time: every wheel's static load (and every moving force) on the
    structure alone, ``K_s u = F(t)``. The static counterpart of the run for the dynamic
    factor ``phi'dyn = max y_dyn / max y_stat - 1``. Returns the probes ``(probe, time)`` and
    the DOFs recorded in displacement only ``(time, len(plan.disp_dofs))``.

    Computed by influence lines (Maxwell-Betti): with ``z_p = K_s^-1 w_p`` for a probe's
    stencil ``w_p`` (a unit vector for a DOF recorded in displacement only),
    ``y_p(t) = w_p^T K_s^-1 F(t) = z_p^T F(t)``, a sum over the wheels of their loads times
    ``z_p`` at their stencils: one solve a probe (in blocks of :data:`PROBE_BLOCK`), however
    many instants. When there are fewer instants than probes and DOFs (a fine deck whose every
    node is recorded for the twist check: 10,000 DOFs against 3,000 instants), the other way,
    ``u(t) = K_s^-1 F(t)`` one solve an instant, read at the stencils (``by_instant``: None
    chooses so; True, False force one way, the same numbers to round-off)."""
    from ttbs.fem.factor import SPDFactor

    st = system.structure
    ns, npb = st.n, plan.n_probe
    wd = plan.disp_dofs
    if ns == 0 or (npb == 0 and len(wd) == 0):
        return np.zeros((npb, len(times))), np.zeros((len(times), len(wd)))
    order = np.argsort(st.dof_x, kind="stable") if len(st.dof_x) == ns else None
    try:
        factor = SPDFactor(sp.csr_matrix(st.K), order=order)
    except SolverError:
        # a model whose stiffness alone holds not every DOF (a 3D track's rails along x,
        # held by their mass only): a mass-proportional shift a millionth of the first
        # bridge mode's, which moves the static deflections by about 1e-6 of themselves
        f1 = float(st.bridge_frequencies[0]) if st.bridge_frequencies.size else 1.0
        factor = SPDFactor(sp.csr_matrix(st.K + 1e-6 * (2 * np.pi * f1) ** 2 * st.M),
                           order=order)
    cs = system.contacts
    width = plan.probe_weights.shape[1]
    pd = plan.dofs[: width * npb].reshape(npb, width)
    loads = []  # (line, offsets, loads)
    for i, cl in enumerate(system.lines):
        sel = np.flatnonzero(cs.line == i) if cs.line is not None else np.arange(cs.n)
        if len(sel):
            loads.append((cl.line, cs.offset[sel], cs.load[sel]))
        fsel = (np.flatnonzero(system.force_line == i) if len(system.lines) > 1
                else np.arange(len(system.force_offset)))
        if len(fsel):
            loads.append((cl.line, system.force_offset[fsel], system.force_load[fsel]))
    # the wheels' stencils at every instant: (nt * k, w) per line
    stencils = []
    for line, off, P in loads:
        x = system.head - off[None, :] + system.speed * np.asarray(times)[:, None]  # (nt, k)
        dofs, N, _ = line.shape_at(x.ravel())
        w = -N * np.tile(P, len(times))[:, None]  # the load F(t) = -P N^T on the stencil
        stencils.append((np.where(dofs < 0, ns, dofs), w.reshape(len(times), -1, N.shape[1])))
    # the probes, then the DOFs recorded in displacement only, as stencils of weights
    width = max(pd.shape[1] if npb else 1, 1)
    sd = np.full((npb + len(wd), width), -1, dtype=np.int64)
    sw = np.zeros((npb + len(wd), width))
    if npb:
        sd[:npb, : pd.shape[1]], sw[:npb, : pd.shape[1]] = pd, plan.probe_weights
    sd[npb:, 0], sw[npb:, 0] = wd, 1.0
    allp = np.zeros((npb + len(wd), len(times)))
    if by_instant is None:
        by_instant = len(times) < len(sd)
    if by_instant:
        sdx = np.where(sd < 0, ns, sd)
        for t0 in range(0, len(times), PROBE_BLOCK):
            cols = np.arange(t0, min(len(times), t0 + PROBE_BLOCK))
            Fb = np.zeros((ns + 1, len(cols)))
            for dofs, w in stencils:
                d = dofs.reshape(len(times), -1)
                ww = w.reshape(len(times), -1)
                for j, t in enumerate(cols):
                    np.add.at(Fb[:, j], d[t], ww[t])
            U = np.vstack([factor.solve(Fb[:ns]), np.zeros((1, len(cols)))])  # (ns + 1, t)
            allp[:, cols] = np.einsum("pa,pat->pt", sw, U[sdx])
        return allp[:npb], allp[npb:].T
    for p0 in range(0, len(sd), PROBE_BLOCK):
        rows = np.arange(p0, min(len(sd), p0 + PROBE_BLOCK))
        E = np.zeros((ns + 1, len(rows)))
        for j, p in enumerate(rows):
            np.add.at(E[:, j], np.where(sd[p] < 0, ns, sd[p]), sw[p])
        Z = np.vstack([factor.solve(E[:ns]), np.zeros((1, len(rows)))])  # (ns + 1, probes)
        for dofs, w in stencils:
            d = dofs.reshape(len(times), -1, dofs.shape[1])
            for t0 in range(0, len(times), 256):  # (256, k, w, probes) at a time
                g = Z[d[t0 : t0 + 256]]
                allp[rows, t0 : t0 + 256] += np.einsum("tkw,tkwp->pt", w[t0 : t0 + 256], g)
    return allp[:npb], allp[npb:].T


PROBE_BLOCK = 32
"""Probes whose influence lines :func:`static_probe_history` holds at once (each a vector of
the structure's size)."""


def _nanpeak(f: Any, x: NDArray[np.float64], axis: Any) -> NDArray[np.float64]:
    """``f`` (nanmin / nanmax) over ``axis``; NaN where nothing is in the window."""
    import warnings

    if x.size == 0:
        axes = (axis,) if isinstance(axis, int) else tuple(axis)
        return np.full([n for i, n in enumerate(x.shape) if i not in axes], np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN: never in the window
        return f(x, axis=axis)


def _vehicle_middles(system: System) -> NDArray[np.float64]:
    """Distance behind the head of the middle of each vehicle (between its first and last
    wheelset)."""
    out, i = [], 0
    for b in system.vehicles:
        k = len(b.contacts)
        offs = system.axle_offset[i : i + k]
        out.append(0.5 * (offs.min() + offs.max()))
        i += k
    return np.array(out)


class Result:
    """Outcome of :func:`ttbs.simulate`: ``dataset`` (xarray) and :meth:`summary`."""

    def __init__(self, dataset: xr.Dataset) -> None:
        self.dataset = dataset

    def summary(self) -> dict[str, Any]:
        """Peaks at full resolution.

        ``{"probes": {name: {"displacement_min", "displacement_max", "acceleration_max_abs"}},
        "wheelsets": {i: {"contact_force_min", "contact_force_max"}},
        "vehicles": {i: {"body_acceleration_max_abs", "body_acceleration_filtered_max_abs"}},
        "contact_loss": {"instants": n, "wheelsets": [i, ...]}}`` (SI units; the filtered car
        body peak is the comfort check's, low-passed at 20 Hz).
        """
        return summarize(self.dataset)

    def to_netcdf(self, path: str | Path) -> Path:
        return write_netcdf(self.dataset, path)

    def release(self) -> None:
        """Remove the scratch files a run with a checkpoint left for its resume
        (:func:`build_dataset`), once the result is written and the checkpoint removed. The
        histories read from them stay readable while the dataset holds them (an unlinked file
        lives on while it is open)."""
        for path in self.dataset.encoding.pop("ttbs_scratch", []):
            try:
                os.unlink(path)
            except OSError:
                pass


def summarize(ds: xr.Dataset) -> dict[str, Any]:
    out: dict[str, Any] = {"probes": {}, "wheelsets": {}, "vehicles": {}}
    for i, name in enumerate(ds["probe"].values.tolist()):
        out["probes"][str(name)] = {
            "displacement_min": float(ds["displacement_min"].values[i]),
            "displacement_max": float(ds["displacement_max"].values[i]),
            "acceleration_max_abs": float(ds["acceleration_peak"].values[i]),
        }
        if "acceleration_en_peak" in ds:
            out["probes"][str(name)]["acceleration_en_max_abs"] = float(
                ds["acceleration_en_peak"].values[i])
        if "probe_component" in ds.coords and str(ds["probe_component"].values[i]) != "uz":
            out["probes"][str(name)]["component"] = str(ds["probe_component"].values[i])
    for i in range(ds.sizes["wheelset"]):
        out["wheelsets"][i] = {
            "contact_force_min": float(ds["contact_force_min"].values[i]),
            "contact_force_max": float(ds["contact_force_max"].values[i]),
        }
    if "body_acceleration_peak" in ds:
        for i in range(ds.sizes["vehicle"]):
            val = float(ds["body_acceleration_peak"].values[i])
            if np.isfinite(val):
                out["vehicles"][i] = {"body_acceleration_max_abs": val}
                if "body_acceleration_filtered_peak" in ds:
                    out["vehicles"][i]["body_acceleration_filtered_max_abs"] = float(
                        ds["body_acceleration_filtered_peak"].values[i])
    counts = ds["contact_loss_count"].values
    out["contact_loss"] = {
        "instants": int(counts.sum()),
        "wheelsets": [int(i) for i in np.flatnonzero(counts)],
    }
    if "contact_loss_duration" in ds:
        dur = ds["contact_loss_duration"].values
        out["contact_loss"]["duration"] = float(dur.max(initial=0.0))
        out["contact_loss"]["distance"] = float(dur.max(initial=0.0)
                                                * float(ds.attrs.get("speed", 0.0)))
    if "assessment_start" in ds.attrs:
        out["assessment"] = [float(ds.attrs["assessment_start"]),
                             float(ds.attrs["assessment_end"])]
    return out


TMP_SUFFIX = ".ttbs-tmp"
"""Temporary result files are ``.<name>.<pid>@<host>.<random>.ttbs-tmp`` in the target's
folder: the pid and host say whether the run that made one is still alive."""


def _describe(mode: int) -> str:
    if stat.S_ISLNK(mode):
        return "a symbolic link"
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def check_target(path: str | Path, key: str | None = None) -> Path:
    """Refuse, before a run, an output path that :func:`write_netcdf` would refuse.

    The target must be nothing yet or a regular, writable file (not a symbolic link, a FIFO,
    a device such as ``/dev/null``, a folder), in an existing folder where a file can be
    created. Stale temporary files of dead runs for this target are removed. Returns the path.
    """
    text = str(path)
    key = key or text
    if not text.strip():
        raise CaseError("-o", "empty output path: give a file name, for example -o result.nc")
    if "\0" in text:
        raise CaseError("-o", "the output path holds a NUL character")
    p = Path(text)
    if p.name in ("", ".", "..") or text.endswith(("/", os.sep)):
        raise CaseError(key, "not a file name (it names a folder)")
    folder = p.parent
    real = os.path.realpath(folder)
    if real in ("/dev", "/proc", "/sys") or real.startswith(("/dev/", "/proc/", "/sys/")):
        raise CaseError(key, f"is in the system folder {real}: not a place for a result file")
    try:
        if not folder.is_dir():
            raise CaseError(key, f"output folder does not exist: {folder}")
        st = os.lstat(p)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise CaseError(key, f"cannot use this output path: {exc.strerror or exc}") from None
    if st is not None:
        if not stat.S_ISREG(st.st_mode):
            raise CaseError(key, f"exists and is {_describe(st.st_mode)}: only a regular file "
                            "is replaced by a result; remove it or choose another name")
        if not st.st_mode & 0o222 or not os.access(p, os.W_OK):
            raise CaseError(key, "exists and is read-only: refusing to replace it; make it "
                            "writable or choose another name")
    remove_stale_temporaries(p)
    try:  # before the run, so that a long run is not lost for want of a writable folder
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise CaseError(key, f"cannot write in the output folder {folder}: "
                        f"{exc.strerror or exc}") from None
    return p


def _temp_name(target: Path) -> Path:
    host = socket.gethostname().replace("/", "_").replace(".", "_") or "host"
    return target.parent / (f".{target.name}.{os.getpid()}@{host}.{secrets.token_hex(4)}"
                            f"{TMP_SUFFIX}")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return True
    return True


def remove_stale_temporaries(target: str | Path) -> list[Path]:
    """Remove the temporary files of ``target`` left by runs of this host that are dead
    (killed while writing: SIGKILL, a power cut); returns the removed paths."""
    target = Path(target)
    host = socket.gethostname().replace("/", "_").replace(".", "_") or "host"
    prefix = f".{target.name}."
    removed = []
    try:
        entries = list(os.scandir(target.parent))
    except OSError:
        return removed
    for e in entries:
        if not (e.name.startswith(prefix) and e.name.endswith(TMP_SUFFIX)):
            continue
        middle = e.name[len(prefix):-len(TMP_SUFFIX)]
        owner, _, _rand = middle.rpartition(".")
        pid_text, _, who = owner.partition("@")
        if who != host or not pid_text.isdigit():
            continue
        pid = int(pid_text)
        if pid == os.getpid() or _alive(pid):
            continue
        try:
            if e.is_file(follow_symlinks=False):
                os.unlink(e.path)
                removed.append(Path(e.path))
        except OSError:
            pass
    return removed


@contextlib.contextmanager
def deferred_signals() -> Iterator[list[int]]:
    """Hold SIGINT, SIGTERM and SIGHUP while the block runs (a NetCDF write interrupted
    inside the library can hang on its lock); yields the list of the signals received."""
    got: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield got
        return

    def note(signum: int, frame: Any) -> None:
        got.append(signum)

    old = {}
    for s in (signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", None)):
        if s is not None:
            old[s] = signal.signal(s, note)
    try:
        yield got
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def write_atomic(path: str | Path, write: Any) -> Path:
    """Write a file whole or not at all: ``write(tmp)`` fills a temporary file in the target's
    folder, which is then renamed over the target; the target must be nothing or a regular
    file (:func:`check_target`). A signal during the write removes the temporary and raises
    :class:`ttbs.errors.Interrupted` once the write has stopped (a NetCDF write interrupted
    inside the library can hang on its lock)."""
    path = check_target(path)
    tmp = _temp_name(path)
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # umask applies
    except OSError as exc:
        raise CaseError(str(path), f"cannot write in the output folder: "
                        f"{exc.strerror or exc}") from None
    os.close(fd)
    try:
        with deferred_signals() as got:
            try:
                write(tmp)
                with open(tmp, "rb+") as f:
                    os.fsync(f.fileno())
            except OSError as exc:
                raise CaseError(str(path), f"cannot write the file: {exc.strerror or exc}; "
                                "an existing file there is unchanged") from None
            if not got:
                st = None
                with contextlib.suppress(FileNotFoundError):
                    st = os.lstat(path)
                if st is not None and not stat.S_ISREG(st.st_mode):  # appeared meanwhile
                    raise CaseError(str(path), f"exists and is {_describe(st.st_mode)}: only "
                                    "a regular file is replaced by a result")
                os.replace(tmp, path)
        if got:
            raise Interrupted(got[0])
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def write_netcdf(ds: xr.Dataset, path: str | Path) -> Path:
    """Write ``ds`` to ``path`` whole or not at all (:func:`write_atomic`). Histories read
    lazily from the recorder's scratch files (:func:`_lazy`) are computed here, a chunk at a
    time, by dask's local synchronous scheduler: inside a sweep's worker dask would send the
    reads to the cluster, whose other processes cannot open those files."""
    if not any(v.chunks for v in ds.variables.values()):
        return write_atomic(path, lambda tmp: ds.to_netcdf(tmp, engine="netcdf4"))
    import dask

    with dask.config.set(scheduler="synchronous"):
        return write_atomic(path, lambda tmp: ds.to_netcdf(tmp, engine="netcdf4"))


def read_netcdf(path: str | Path) -> xr.Dataset:
    """Read a result file written by ttbs (loaded into memory, file closed)."""
    path = Path(path)
    if path.is_dir():
        raise CaseError(str(path), "is a folder, not a result file")
    if not path.is_file():
        raise CaseError(str(path), "result file not found")
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            ds = ds.load()
    except (OSError, ValueError) as exc:
        raise CaseError(str(path), f"not a NetCDF file: {exc}") from None
    check_result(ds, str(path))
    return ds


_RESULT_DIMS = {
    "displacement": (("probe", "time"),),
    "acceleration": (("probe", "time"),),
    "contact_force": (("wheelset", "time"), ("wheelset", "side", "time")),
    "displacement_min": (("probe",),),
    "contact_force_min": (("wheelset",),),
    "contact_loss_count": (("wheelset",),),
}


def check_result(ds: xr.Dataset, name: str) -> None:
    """Raise :class:`CaseError` unless ``ds`` has the variables and dimensions of a ttbs
    result (section 2 of ``docs/cases.md``) that the summary and the plot read."""
    if "time" not in ds.variables:
        raise CaseError(name, "not a ttbs result file (no variable 'time')")
    for var, dims in _RESULT_DIMS.items():
        if var not in ds.variables:
            raise CaseError(name, f"not a ttbs result file (no variable {var!r})")
        if ds[var].dims not in dims:
            raise CaseError(name, f"not a ttbs result file (variable {var!r} has the "
                            f"dimensions {ds[var].dims}, not {dims[0]})")
    if "ttbs_version" not in ds.attrs:
        raise CaseError(name, "not a ttbs result file (no attribute 'ttbs_version')")
