"""Figures of a result (matplotlib, imported lazily, Agg backend: no screen needed)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr


def plot_result(ds: xr.Dataset, path: str | Path, max_lines: int = 8) -> Path:
    """Time histories of a result: deck/rail displacement and acceleration at the probes,
    contact forces, car body accelerations. Writes a PNG to ``path``."""
    fig = result_figure(ds, max_lines)
    path = Path(path)
    fig.savefig(path, dpi=110, format="png")
    return path


def result_figure(ds: xr.Dataset, max_lines: int = 8) -> Any:
    """The figure of :func:`plot_result` (a matplotlib ``Figure``, a panel an axis). The
    contact forces outside the assessment window (``output.assessment``: a wheel past the
    track's ends, kicked on rigid ground) are grey and left out of the axis' range; a twist
    panel whose lines stay below :data:`TWIST_ROUND_OFF` is drawn as zero. A figure of its own
    (``matplotlib.figure.Figure``, not pyplot's: the caller's backend and figures are left
    alone; display it in a notebook as it is, or save it with ``fig.savefig``)."""
    from matplotlib.figure import Figure

    panels = _panels(ds)
    fig = Figure(figsize=(10, 2.6 * len(panels)))
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)
    t = ds["time"].values
    labels = {
        "displacement": ("displacement (mm)", 1e3, "probe"),
        "acceleration": ("acceleration (m/s$^2$)", 1.0, "probe"),
        "twist": ("deck twist rx, rotation ry (mrad)", 1e3, "probe"),
        "contact_force": ("contact force (kN)", 1e-3, "wheelset"),
        "body_acceleration": ("car body acceleration (m/s$^2$)", 1.0, "vehicle"),
    }
    for ax, (name, sel) in zip(axes[:, 0], panels, strict=True):
        ylabel, scale, dim = labels[name]
        da = ds["displacement" if name == "twist" else name]
        if name == "contact_force" and sel is not None:
            da = da.sel(side=str(sel[0]))
            ylabel = f"contact force, {sel[0]} rail (kN)"
        idx = np.arange(ds.sizes[dim]) if dim != "probe" or sel is None else sel
        n = len(idx)
        pick = idx[np.unique(np.linspace(0, n - 1, min(n, max_lines)).astype(int))]
        inside = _assessed(ds, t) if name == "contact_force" else None
        seen: list[np.ndarray] = []
        for i in pick:
            lab = str(ds[dim].values[i])
            if dim == "wheelset":
                lab = f"wheelset {lab}"
            elif dim == "vehicle":
                lab = f"vehicle {lab}"
            y = da.isel({dim: i}).values * scale
            if inside is None:
                ax.plot(t, y, lw=0.8, label=lab)
                continue
            # outside output.assessment (a wheel on rigid ground past the track's ends is
            # kicked): in grey, and left out of the axis' range
            ax.plot(t, np.where(inside[i], np.nan, y), lw=0.6, color="0.75", zorder=1)
            ax.plot(t, np.where(inside[i], y, np.nan), lw=0.8, label=lab, zorder=2)
            seen.append(y[inside[i]])
        if name == "twist":
            vals = np.abs(da.isel({dim: pick}).values) * scale
            if np.isfinite(vals).any() and np.nanmax(vals) < TWIST_ROUND_OFF:
                ax.set_ylim(-TWIST_ZERO_RANGE, TWIST_ZERO_RANGE)  # not the 1e-17 of noise
                ax.set_title(f"below {TWIST_ROUND_OFF:g} mrad: zero to round-off (a centred "
                             "load does not twist the deck)", fontsize=8, loc="right")
        if inside is not None:
            _focus(ax, np.concatenate(seen) if seen else np.zeros(0))
            if (~inside[pick]).any():
                ax.set_title("grey: outside output.assessment (not in the peaks)", fontsize=8,
                             loc="right")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        if len(pick) > 1 or dim == "probe":
            ax.legend(fontsize=7, ncol=4, loc="upper right")
        if n > len(pick):
            ax.set_title(f"{len(pick)} of {n} {dim}s", fontsize=8, loc="left")
    marks = _bridge_marks(ds)
    for ax in axes[:, 0]:
        for tm, _what in marks:
            ax.axvline(tm, color="0.35", lw=0.8, ls="--")
    for k, (tm, what) in enumerate(marks):  # at the foot of the first panel, clear of legends
        axes[0, 0].annotate(what, (tm, 0.0), xycoords=("data", "axes fraction"),
                            xytext=(3 if k == 0 else -3, 3), textcoords="offset points",
                            fontsize=7, va="bottom", ha="left" if k == 0 else "right",
                            color="0.25")
    axes[-1, 0].set_xlabel("time (s)")
    title = ds.attrs.get("case", "").splitlines()
    name = next((ln.split("=", 1)[1].strip().strip('"') for ln in title
                 if ln.startswith("name")), "")
    how = str(ds.attrs.get("method", ""))
    if how == "mts":
        how += (f" {ds.attrs.get('partition', '')}/{ds.attrs.get('coupling', '')}, ratio "
                f"{ds.attrs.get('ratio', '')}")
    if "window_moves" in ds.attrs:
        how += (f", track window {float(ds.attrs['window_behind']):g} m behind / "
                f"{float(ds.attrs['window_ahead']):g} m ahead")
    fig.suptitle(f"ttbs: {name}  ({how}, dt = {ds.attrs.get('dt', '')} s,"
                 f" v = {float(ds.attrs.get('speed', 0)) * 3.6:.1f} km/h)", fontsize=10)
    fig.tight_layout()
    return fig


TWIST_ROUND_OFF = 1e-6
"""mrad: a twist or rotation panel whose lines all stay below it is drawn as zero, on an
axis of +- :data:`TWIST_ZERO_RANGE`."""
TWIST_ZERO_RANGE = 1e-3
"""mrad: the axis of a twist panel drawn as zero; a thousandth of EN 1990's deck twist limit
(1.5 mm over the 1.435 m gauge: about 1 mrad), so that any twist worth reading would show."""


def _assessed(ds: xr.Dataset, t: np.ndarray) -> np.ndarray | None:
    """``(wheelset, time)``: each wheelset inside the assessment window (the result's
    ``assessment_start``, ``assessment_end``) at each instant, as the peaks count it; ``None``
    when the result does not say."""
    if not {"assessment_start", "assessment_end", "speed"} <= set(ds.attrs) or (
            "wheelset_offset" not in ds.coords):
        return None
    x = (float(ds.attrs.get("head", 0.0)) - ds["wheelset_offset"].values[:, None]
         + float(ds.attrs["speed"]) * t[None, :])
    return (x >= float(ds.attrs["assessment_start"])) & (x <= float(ds.attrs["assessment_end"]))


def _focus(ax: Any, y: np.ndarray) -> None:
    """The axis' range on ``y`` (finite values) with a margin of a tenth of their spread."""
    y = y[np.isfinite(y)]
    if y.size == 0:
        return
    lo, hi = float(y.min()), float(y.max())
    pad = 0.1 * (hi - lo) if hi > lo else max(abs(hi), 1.0) * 0.1
    ax.set_ylim(lo - pad, hi + pad)


def _bridge_marks(ds: xr.Dataset) -> list[tuple[float, str]]:
    """When the first wheelset enters the bridge and the last one leaves it (s), within the
    run: ``[(t, label), ...]`` (none without a bridge or a speed)."""
    v = float(ds.attrs.get("speed", 0.0))
    if "bridge_start" not in ds.attrs or v <= 0 or "wheelset_offset" not in ds.coords:
        return []
    head = float(ds.attrs.get("head", 0.0))
    last = float(ds["wheelset_offset"].values.max(initial=0.0))
    t = ds["time"].values
    out = [((float(ds.attrs["bridge_start"]) - head) / v, "train enters the bridge"),
           ((float(ds.attrs["bridge_end"]) - head + last) / v, "train has left the bridge")]
    return [(tm, what) for tm, what in out if t[0] <= tm <= t[-1]]


def _panels(ds: xr.Dataset) -> list[tuple[str, np.ndarray | None]]:
    """The panels of :func:`plot_result`: ``(variable, selection)`` in order; moving forces
    alone get no contact-force panel (their force is the axle load)."""
    comp = (ds["probe_component"].values.astype(str) if "probe_component" in ds.coords
            else np.array(["uz"] * ds.sizes.get("probe", 0)))
    twist = np.flatnonzero(np.isin(comp, ["rx", "ry"]))
    moves = np.flatnonzero(~np.isin(comp, ["rx", "ry"]))
    panels: list[tuple[str, np.ndarray | None]] = []
    if len(moves):
        panels += [("displacement", moves), ("acceleration", moves)]
    if len(twist):
        panels.append(("twist", twist))
    sides = ds["side"].values.astype(str) if "side" in ds.dims else [None]
    kinds = (ds["wheelset_kind"].values.astype(str) if "wheelset_kind" in ds.coords
             else np.array(["contact"]))
    if (kinds == "contact").any():  # moving forces alone: their "contact force" is the load
        for side in sides:
            panels.append(("contact_force", None if side is None else np.array([side])))
    if "body_acceleration" in ds and np.isfinite(ds["body_acceleration"].values).any():
        panels.append(("body_acceleration", None))
    return panels


# --------------------------------------------------------------------------- sweeps


def _combos(peaks: xr.Dataset) -> list[tuple[tuple[int, ...], str]]:
    """``(index, label)`` of every combination of a ``peaks.nc`` (``((), "")`` without
    ``--over``)."""
    import itertools

    from ttbs.sweep import read_over

    over = read_over(peaks)
    out = []
    for idx in itertools.product(*[range(len(v)) for _, v in over]):
        if len(over) == 1:
            label = over[0][1][idx[0]]
        else:
            label = ", ".join(f"{k}={v[i]}" for (k, v), i in zip(over, idx, strict=True))
        out.append((tuple(idx), label))
    return out


def _sweep_axes_common(peaks: xr.Dataset, axes: list, colors: list, vmin: float,
                       vmax: float, label_axis: Any = None) -> None:
    """The resonance speeds ``3.6 f1 d / n`` of every combination inside the speed range as
    dotted vertical lines in its colour; ``label_axis`` gets their ``n`` at its top."""
    if "resonance_speed_kmh" not in peaks:
        return
    pad = _resonance_pad(vmin, vmax)
    labelled: list[float] = []
    for (idx, _), color in zip(_combos(peaks), colors, strict=True):
        res = np.atleast_1d(peaks["resonance_speed_kmh"].values[idx])
        for n, vr in enumerate(res, start=1):
            if not (np.isfinite(vr) and vmin - pad <= vr <= vmax + pad):
                continue
            for ax in axes:
                ax.axvline(vr, color=color, lw=0.9, ls=":", alpha=0.9)
            if label_axis is not None and all(abs(vr - u) > pad for u in labelled):
                labelled.append(float(vr))  # above the panel, once a place
                label_axis.annotate(str(n), (vr, 1.0), xycoords=("data", "axes fraction"),
                                    xytext=(0, 1.5), textcoords="offset points", fontsize=7,
                                    color=color, ha="center", va="bottom",
                                    annotation_clip=False)


def plot_sweep(peaks: xr.Dataset, path: str | Path) -> Path:
    """Peaks against speed of a sweep (``peaks.nc``): deck displacement and acceleration,
    contact forces, car body acceleration; a line a combination of the swept keys, their
    envelope, the limits, and the resonance speeds ``f1 d / n`` as dotted lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    combos = _combos(peaks)
    v = peaks["speed_kmh"].values
    kind = peaks["run_kind"].values
    colors = _colors(len(combos))
    acc = ("acceleration_en_max" if np.isfinite(peaks["acceleration_en_max"].values).any()
           else "acceleration_max")
    fig, axes = plt.subplots(2, 2, figsize=(11.5 if len(combos) > 1 else 10, 6.8),
                             sharex=True)
    panels = [
        (axes[0, 0], ["displacement_min_mm"], "least deck displacement (mm)"),
        (axes[0, 1], [acc], "max |deck acc|" + (", EN low-pass" if acc.endswith("en_max")
                                                else "") + " (m/s$^2$)"),
        (axes[1, 0], ["contact_force_max_kN", "contact_force_min_kN"],
         "contact force max / min (kN)"),
        (axes[1, 1], ["body_acceleration_max"], "max |car body acc| (m/s$^2$)"),
    ]
    for ax, keys, ylabel in panels:
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        if all(not np.isfinite(peaks[k].values).any() for k in keys):
            ax.text(0.5, 0.5, "no car bodies (moving forces)" if "body" in keys[0]
                    else "none", ha="center", transform=ax.transAxes)
            continue
        if keys[0] == "contact_force_max_kN" and np.array_equal(
                peaks[keys[0]].values, peaks[keys[1]].values, equal_nan=True):
            ax.text(0.5, 0.5, "moving forces: the contact force is the axle load",
                    ha="center", transform=ax.transAxes)
            continue
        for (idx, label), color in zip(combos, colors, strict=True):
            ran = kind[idx] >= 0
            for j, k in enumerate(keys):
                ax.plot(v[ran], peaks[k].values[idx][ran], ".-" if j == 0 else ".--", ms=4,
                        lw=1.0, color=color, label=label if (j == 0 and label) else None)
        if len(combos) > 1:
            for j, k in enumerate(keys):
                ax.plot(v, peaks[f"{k}_envelope"].values, color="k", lw=2.2, alpha=0.35,
                        label="envelope" if j == 0 else None)
    lim = _limit(peaks, "check_deck_acceleration", 3.5)
    axes[0, 1].axhline(lim, color="r", lw=0.8, ls="--")
    axes[0, 1].annotate(f"limit {lim:g}", (0.0, lim), xycoords=("axes fraction", "data"),
                        xytext=(3, 2), textcoords="offset points", fontsize=7, color="r")
    if np.isfinite(peaks["body_acceleration_max"].values).any():
        blim = _limit(peaks, "check_car_body_acceleration", 1.0)
        axes[1, 1].axhline(blim, color="r", lw=0.8, ls="--")
    vmin, vmax = float(np.nanmin(v)), float(np.nanmax(v))
    _sweep_axes_common(peaks, list(axes.ravel()), colors, vmin, vmax, axes[0, 1])
    for ax in axes[1]:
        ax.set_xlabel("speed (km/h)")
    _sweep_legend(fig, axes, peaks, len(combos))
    fig.suptitle(_sweep_title(peaks), fontsize=10)
    if len(combos) > 1:
        fig.tight_layout(rect=(0, 0, 0.84, 1))
    else:
        fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)
    return path


def plot_sweep_checks(peaks: xr.Dataset, path: str | Path) -> Path:
    """Every code check of a sweep against speed (``peaks.nc``): a line a combination, the
    envelope, the limit (dashed), the critical run (a star) and the resonance speeds."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ttbs.sweep import check_columns

    names = check_columns(peaks)
    combos = _combos(peaks)
    colors = _colors(len(combos))
    v = peaks["speed_kmh"].values
    kind = peaks["run_kind"].values
    ncol = 2 if len(names) > 1 else 1
    nrow = max(1, -(-len(names) // ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(11.5 if len(combos) > 1 else 10,
                                                  2.7 * nrow + 0.8), sharex=True,
                             squeeze=False)
    for ax, name in zip(axes.ravel(), names, strict=False):
        da = peaks[name]
        for (idx, label), color in zip(combos, colors, strict=True):
            ran = kind[idx] >= 0
            ax.plot(v[ran], da.values[idx][ran], ".-", ms=4, lw=1.0, color=color,
                    label=label or None)
        if len(combos) > 1:
            ax.plot(v, peaks[f"{name}_envelope"].values, color="k", lw=2.2, alpha=0.35,
                    label="envelope")
        char = peaks.get(f"{name}_characteristic")
        if char is not None and char.dims == ("speed_kmh",):  # a sweep over seeds alone
            ok = np.isfinite(char.values)
            ax.plot(v[ok], char.values[ok], color="k", lw=1.4, ls="--",
                    label="characteristic (m + k_n s)")
            ax.plot(v[ok], peaks[f"{name}_mean"].values[ok], color="k", lw=1.0, ls=":",
                    label="mean")
        limit = float(da.attrs.get("limit", np.nan))
        if np.isfinite(limit):
            ax.axhline(limit, color="r", lw=0.8, ls="--")
        q = list(peaks["quantity"].values).index(name)
        cv, cs = float(peaks["critical_value"].values[q]), float(
            peaks["critical_speed_kmh"].values[q])
        if np.isfinite(cv):
            ax.plot([cs], [cv], marker="*", ms=11, color="k", ls="none")
            combo = str(peaks["critical_combination"].values[q])
            if len(combos) == 1 or "," in combo:
                combo = combo if len(combos) > 1 else ""
            else:
                combo = combo.split("=", 1)[-1]
            right = cs > 0.5 * (float(np.nanmin(v)) + float(np.nanmax(v)))
            ax.annotate(f"{cv:.3g} at {cs:g} km/h" + (f" ({combo})" if combo else ""),
                        (cs, cv), xytext=(-8 if right else 8, 4), textcoords="offset points",
                        fontsize=7, ha="right" if right else "left")
        vals = da.values[np.isfinite(da.values)]
        if vals.size and not np.abs(vals).max() and not (np.isfinite(limit) and limit):
            ax.set_ylim(-0.05, 1.0)  # all zero (no contact loss): a plain axis, no 1e-17 offset
        unit = str(da.attrs.get("units", ""))
        ax.set_title(str(da.attrs.get("long_name", name)) + (f" ({unit})" if unit else ""),
                     fontsize=9, loc="left")
        ax.grid(True, alpha=0.3)
        _sweep_axes_common(peaks, [ax], colors, float(np.nanmin(v)), float(np.nanmax(v)))
    for ax in axes.ravel()[len(names):]:
        ax.set_visible(False)
    if not names:
        axes[0, 0].set_visible(True)
        axes[0, 0].text(0.5, 0.5, "no check applies", ha="center",
                        transform=axes[0, 0].transAxes)
    for ax in axes[-1]:
        ax.set_xlabel("speed (km/h)")
    _sweep_legend(fig, axes, peaks, len(combos))
    fig.suptitle(_sweep_title(peaks) + ": checks", fontsize=10)
    if len(combos) > 1:
        fig.tight_layout(rect=(0, 0, 0.84, 1))
    else:
        fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)
    return path


def _colors(n: int) -> list:
    import matplotlib

    cmap = matplotlib.colormaps["tab10" if n <= 10 else "tab20"]
    return [cmap(i % cmap.N) for i in range(n)]


def _limit(peaks: xr.Dataset, name: str, default: float) -> float:
    if name in peaks and np.isfinite(float(peaks[name].attrs.get("limit", np.nan))):
        return float(peaks[name].attrs["limit"])
    return default


def _sweep_title(peaks: xr.Dataset) -> str:
    from ttbs.sweep import read_over

    keys = ", ".join(k for k, _ in read_over(peaks))
    name = str(peaks.attrs.get("case_name", ""))
    title = f"ttbs sweep: {name}" + (f" over {keys}" if keys else "")
    if _resonances_in_range(peaks):
        title += "  (dotted: resonance speeds f1 d / n, their n above the deck acceleration)"
    return title


def _resonance_pad(vmin: float, vmax: float) -> float:
    """km/h beyond the swept speeds within which a resonance speed is still drawn."""
    return 0.015 * (vmax - vmin if vmax > vmin else 1.0)


def _resonances_in_range(peaks: xr.Dataset) -> bool:
    """Whether a resonance speed of the sweep (``3.6 f1 d / n``) falls within its speeds, as
    :func:`_sweep_axes_common` draws them (a margin of 1.5 % of the range)."""
    if "resonance_speed_kmh" not in peaks or "speed_kmh" not in peaks.coords:
        return False
    v = peaks["speed_kmh"].values
    vmin, vmax = float(np.nanmin(v)), float(np.nanmax(v))
    pad = _resonance_pad(vmin, vmax)
    res = np.asarray(peaks["resonance_speed_kmh"].values, dtype=float)
    return bool(np.any(np.isfinite(res) & (res >= vmin - pad) & (res <= vmax + pad)))


def _sweep_legend(fig: object, axes: np.ndarray, peaks: xr.Dataset, n: int) -> None:
    """One legend for the figure, right of the panels (a combination a line)."""
    if n <= 1:
        return
    from ttbs.sweep import read_over

    over = read_over(peaks)
    handles, labels = axes.ravel()[0].get_legend_handles_labels()
    if not handles:
        for ax in axes.ravel():
            handles, labels = ax.get_legend_handles_labels()
            if handles:
                break
    title = over[0][0] if len(over) == 1 else None
    fig.legend(handles, labels, loc="center right", fontsize=8, title=title,  # type: ignore[attr-defined]
               title_fontsize=8, frameon=False)
