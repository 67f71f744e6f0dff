"""``ttbs report``: one self-contained HTML page of a result file or of a sweep's folder.

The page holds the case (its TOML), the model's frequencies, the code checks as a table
(value, limit, clause, pass or fail), the figures (the time histories of a result, the peaks
and checks against speed with their envelopes for a sweep) embedded as base64 PNG, and the
software versions that made the results. It loads nothing from outside itself: no script, no
style sheet, no font, no image from another file. It is written whole or not at all.

Every number of a table is shown to 4 significant digits and carried at full precision in its
cell's ``data-value`` attribute (``repr`` of the float), for a reader or a test to compare.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ttbs.errors import CaseError

_CSS = """
body { font-family: sans-serif; margin: 1.5em auto; max-width: 74em; color: #222;
       line-height: 1.35; padding: 0 1em; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em;
     border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.92em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.55em; text-align: left;
         vertical-align: top; }
th { background: #f2f2f2; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
tr.fail td { background: #fde4e4; } td.verdict-fail { color: #b00; font-weight: bold; }
td.verdict-pass { color: #070; }
pre { background: #f7f7f7; border: 1px solid #ddd; padding: 0.6em; overflow-x: auto;
      font-size: 0.85em; }
img { max-width: 100%; height: auto; border: 1px solid #eee; }
p.meta { color: #555; font-size: 0.9em; }
"""


def _e(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _num(value: Any, digits: int = 4) -> str:
    """A number to ``digits`` significant digits (``-`` for NaN or none)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return _e(value)
    if not math.isfinite(v):
        return "-"
    return f"{v:.{digits}g}"


def _cell(value: Any, cls: str = "num") -> str:
    """A numeric cell: shown to 4 digits, the full value in ``data-value``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return f"<td>{_e(value)}</td>"
    return f'<td class="{cls}" data-value="{_e(repr(v))}">{_num(v)}</td>'


def _table(head: list[str], rows: list[list[str]], ident: str = "",
           row_classes: list[str] | None = None) -> str:
    """``rows`` of ready cells (``<td>...</td>``) under the column titles ``head``."""
    out = [f'<table{f" id={chr(34)}{ident}{chr(34)}" if ident else ""}>']
    if any(head):  # a table of (name, value) pairs has no titles
        out.append("<thead><tr>" + "".join(f"<th>{_e(h)}</th>" for h in head)
                   + "</tr></thead>")
    out.append("<tbody>")
    for i, r in enumerate(rows):
        cls = row_classes[i] if row_classes else ""
        out.append(f'<tr{f" class={chr(34)}{cls}{chr(34)}" if cls else ""}>' + "".join(r)
                   + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def _figure(draw: Any, alt: str, ident: str) -> str:
    """A figure drawn by ``draw(path)`` (a PNG), embedded as base64."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "figure.png"
        draw(path)
        data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (f'<figure><img id="{_e(ident)}" alt="{_e(alt)}" '
            f'src="data:image/png;base64,{data}"><figcaption>{_e(alt)}</figcaption></figure>')


def _page(title: str, body: list[str]) -> str:
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{_e(title)}</title><style>{_CSS}</style></head><body>"
            f"<h1>{_e(title)}</h1>" + "\n".join(body) + "</body></html>\n")


def _versions(attrs: dict[str, Any]) -> str:
    from ttbs.sweep import VERSION_ATTRS

    rows = [[f"<td>{_e(k)}</td>", f"<td>{_e(attrs[k])}</td>"] for k in VERSION_ATTRS
            if k in attrs]
    return "<h2>Software</h2>" + (_table(["record", "value"], rows, "versions") if rows else
                                  "<p>The file records no versions.</p>")


def _case(text: str, what: str) -> str:
    return f"<h2>Case</h2><p>{_e(what)}</p><pre id=\"case\">{_e(text)}</pre>"


def _meta(source: Path) -> str:
    from ttbs import __version__

    now = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    return (f'<p class="meta">From <code>{_e(source)}</code>; written by ttbs {_e(__version__)}'
            f" on {_e(now)}.</p>")


# --------------------------------------------------------------------------- one result


def result_report(ds: xr.Dataset, source: Path) -> str:
    """The HTML page of a result dataset (read from ``source``)."""
    from ttbs.assess import check_result
    from ttbs.plot import plot_result
    from ttbs.resonance import resonance_speeds_kmh
    from ttbs.results import summarize

    case_text = str(ds.attrs.get("case", ""))
    name = next((ln.split("=", 1)[1].strip().strip('"') for ln in case_text.splitlines()
                 if ln.startswith("name")), source.stem)
    a = ds.attrs
    body = [_meta(source)]
    run = [["method", str(a.get("method", ""))], ["speed (km/h)", _num(3.6 * float(
        a.get("speed", np.nan)))], ["time step dt (s)", _num(a.get("dt", np.nan))],
        ["steps", str(a.get("n_steps", ""))], ["DOFs", str(a.get("n_dof", ""))],
        ["assessment window x (m)", f"{_num(a.get('assessment_start', np.nan))} .. "
         f"{_num(a.get('assessment_end', np.nan))}"],
        ["time stepping (s)", _num(a.get("wall_time", np.nan))]]
    body.append("<h2>Run</h2>" + _table(["", ""], [[f"<td>{_e(k)}</td>", f"<td>{_e(v)}</td>"]
                                                    for k, v in run], "run"))
    # checks
    rows = check_result(ds)
    body.append("<h2>Checks</h2>")
    if rows:
        cells, classes = [], []
        for r in rows:
            has_limit = math.isfinite(r.limit)
            verdict = ("pass" if r.ok else "FAIL") if has_limit else "reported"
            cells.append([f"<td>{_e(r.name)}</td>", f"<td>{_e(r.where)}</td>",
                          _cell(r.value), _cell(r.limit), f"<td>{_e(r.unit)}</td>",
                          f'<td class="verdict-{verdict.lower()}">{verdict}</td>',
                          f"<td>{_e(r.clause)}</td>", f"<td>{_e(r.note)}</td>"])
            classes.append("fail" if has_limit and not r.ok else "")
        body.append(_table(["check", "where", "value", "limit", "unit", "verdict", "clause",
                            "note"], cells, "checks", classes))
        body.append("<p>Each limit's source is in its clause column; how each check is "
                    "computed, in the checks page of ttbs's documentation (checks.md, with "
                    "the source of ttbs). Wheel-rail and car body values are those of the "
                    "assessment window.</p>")
    else:
        body.append("<p>No check applies (no deck probe, no vehicle with a body, no "
                    "wheel).</p>")
    # peaks
    s = summarize(ds)
    if s["probes"]:
        prow = [[f"<td>{_e(n)}</td>", _cell(1e3 * p["displacement_min"]),
                 _cell(1e3 * p["displacement_max"]), _cell(p["acceleration_max_abs"]),
                 _cell(p.get("acceleration_en_max_abs", np.nan))]
                for n, p in s["probes"].items()]
        body.append("<h2>Peaks</h2>" + _table(
            ["probe", "min displacement (mm or mrad)", "max displacement (mm or mrad)",
             "max |acceleration| (m/s2)", "EN low-pass (m/s2)"], prow, "peaks"))
    # the model
    freqs = np.atleast_1d(np.asarray(a.get("bridge_frequencies", []), dtype=float))
    d = float(a.get("coach_length", np.nan))
    body.append("<h2>Model</h2>")
    if freqs.size:
        body.append(_table(["mode", "frequency (Hz)"], [[f"<td>{i + 1}</td>", _cell(f)]
                                                        for i, f in enumerate(freqs)],
                           "frequencies"))
        body.append(f"<p>EN 1990 A2 frequency limit of the deck acceleration: "
                    f"{_num(a.get('en_cutoff', np.nan))} Hz.</p>")
        if math.isfinite(d):
            res = resonance_speeds_kmh(float(freqs[0]), d)
            body.append(f"<p>The train's regular length d = {_num(d)} m: resonance speeds "
                        "3.6 f1 d / n = " + ", ".join(f"{_num(v)} (n = {i + 1})"
                                                      for i, v in enumerate(res[:4]))
                        + " km/h.</p>")
    else:
        body.append("<p>No bridge.</p>")
    body.append("<h2>Figures</h2>")
    body.append(_figure(lambda p: plot_result(ds, p), "time histories", "fig-histories"))
    body.append(_case(case_text, "The case as run (every default filled in):"))
    body.append(_versions(dict(a)))
    return _page(f"ttbs report: {name}", body)


# --------------------------------------------------------------------------- a sweep


def read_peaks(folder: Path) -> xr.Dataset:
    """``folder/peaks.nc`` of a sweep, loaded (a :class:`CaseError` if it is not one)."""
    path = folder / "peaks.nc"
    if not path.is_file():
        raise CaseError(str(folder), "no peaks.nc in this folder: not the folder of a ttbs "
                        "sweep (ttbs sweep ... -o FOLDER writes it)")
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            ds = ds.load()
    except (OSError, ValueError) as exc:
        raise CaseError(str(path), f"not a NetCDF file: {exc}") from None
    for var in ("run_kind", "critical_value", "quantity"):
        if var not in ds.variables:
            raise CaseError(str(path), f"not the peaks of a ttbs sweep (no variable {var!r})")
    return ds


def sweep_report(folder: Path) -> str:
    """The HTML page of a sweep's folder (its ``peaks.nc``)."""
    from ttbs.plot import plot_sweep, plot_sweep_checks
    from ttbs.sweep import peaks_table, read_over

    ds = read_peaks(folder)
    over = read_over(ds)
    keys = [k for k, _ in over]
    kind = ds["run_kind"].values
    body = [_meta(folder)]
    grid = np.atleast_1d(np.asarray(ds.attrs.get("speeds_kmh", []), dtype=float))
    tol = float(ds.attrs.get("refine_tolerance", 0.01))
    info = [["swept keys", "; ".join(f"{k} = {', '.join(v)}" for k, v in over) or "none"],
            ["speeds of the grid (km/h)", ", ".join(_num(v) for v in grid)],
            ["runs", f"{int((kind >= 0).sum())} ({int((kind == 0).sum())} on the grid, "
                     f"{int((kind == 1).sum())} refining the peaks)"],
            ["refinement", "around every local peak of the deck acceleration until it "
                           f"changes by less than {100 * tol:g} %"
             if int(ds.attrs.get("refine", 0)) else "off (--no-refine)"]]
    body.append("<h2>Sweep</h2>" + _table(["", ""], [[f"<td>{_e(k)}</td>",
                                                      f"<td>{_e(v)}</td>"] for k, v in info],
                                          "sweep"))
    # the critical run of every check, then of every peak
    q = ds["quantity"].values.astype(str)
    check_rows, check_cls, peak_rows = [], [], []
    for i, name in enumerate(q):
        val = float(ds["critical_value"].values[i])
        limit = float(ds["limit"].values[i])
        flag = int(ds["critical_pass"].values[i])
        combo = str(ds["critical_combination"].values[i]) or "-"
        speed = _cell(ds["critical_speed_kmh"].values[i])
        if name.startswith("check_"):
            verdict = {1: "pass", 0: "FAIL"}.get(flag, "reported") if math.isfinite(val) \
                else "none"
            check_rows.append([f"<td>{_e(ds['quantity_name'].values[i])}</td>",
                               _cell(val), _cell(limit),
                               f"<td>{_e(ds['quantity_unit'].values[i])}</td>",
                               f'<td class="verdict-{verdict.lower()}">{verdict}</td>',
                               f"<td>{_e(combo)}</td>", speed,
                               f"<td>{_e(ds['critical_where'].values[i])}</td>",
                               f"<td>{_e(ds['clause'].values[i])}</td>"])
            check_cls.append("fail" if flag == 0 else "")
        else:
            peak_rows.append([f"<td>{_e(ds['quantity_name'].values[i])}</td>",
                              f"<td>{_e(name)}</td>", _cell(val),
                              f"<td>{_e(ds['quantity_unit'].values[i])}</td>",
                              f"<td>{_e(combo)}</td>", speed])
    body.append("<h2>Checks: the critical run</h2>")
    body.append("<p>For every check, the governing value over all runs (the largest; the "
                "smallest for a limit that is a lower bound), with the combination and the "
                "speed where it occurs.</p>")
    body.append(_table(["check", "critical value", "limit", "unit", "verdict",
                        "combination", "speed (km/h)", "where", "clause"], check_rows,
                       "checks", check_cls) if check_rows else "<p>No check applies.</p>")
    body.append("<h2>Peaks: the critical run</h2>" + _table(
        ["peak", "column", "critical value", "unit", "combination", "speed (km/h)"],
        peak_rows, "peaks"))
    # the model: frequencies and resonance speeds of every combination
    from ttbs.plot import _combos

    mrows = []
    for idx, label in _combos(ds):
        res = np.atleast_1d(ds["resonance_speed_kmh"].values[idx])
        mrows.append([f"<td>{_e(label or '-')}</td>", _cell(ds["f1"].values[idx]),
                      _cell(ds["coach_length"].values[idx])]
                     + [_cell(v) for v in res[:4]])
    body.append("<h2>Model</h2>" + _table(
        ["combination", "f1 (Hz)", "d (m)", "v1 (km/h)", "v2", "v3", "v4"], mrows,
        "frequencies"))
    body.append("<p>Resonance speeds v_n = 3.6 f1 d / n (km/h): f1 the first bridge "
                "frequency, d the train's regular length (docs/sweeps.md of ttbs).</p>")
    body.append("<h2>Envelopes</h2>")
    body.append(_figure(lambda p: plot_sweep(ds, p), "peaks against speed, their envelope "
                        "over the swept keys and the resonance speeds", "fig-peaks"))
    body.append(_figure(lambda p: plot_sweep_checks(ds, p), "the checks against speed, "
                        "their envelope, limit and critical run", "fig-checks"))
    # every run
    table = peaks_table(ds)
    cols = keys + ["speed_kmh"] + [c for c in table[0] if c not in keys
                                   and c != "speed_kmh"] if table else []
    run_rows = [[f"<td>{_e(r[c])}</td>" if c in keys else _cell(r[c]) for c in cols]
                for r in table]
    body.append(f"<h2>Every run</h2><details><summary>{len(table)} runs (peaks.csv)"
                "</summary>" + _table(cols, run_rows, "runs") + "</details>")
    body.append(_case(str(ds.attrs.get("case", "")), "The case swept (before the --over "
                      "values and the speeds are set):"))
    body.append(_versions(dict(ds.attrs)))
    return _page(f"ttbs report: sweep of {ds.attrs.get('case_name', folder.name)}", body)


def report(source: str | Path, output: str | Path) -> Path:
    """Write the report of ``source`` (a result file or a sweep's folder) to ``output``,
    whole or not at all; returns its path."""
    from ttbs.results import check_target, read_netcdf, write_atomic

    target = check_target(output)
    src = Path(source)
    if src.is_dir():
        text = sweep_report(src)
    else:
        ds = read_netcdf(src)
        try:
            text = result_report(ds, src)
        except (KeyError, ValueError, IndexError, TypeError) as exc:
            raise CaseError(str(src), f"not a ttbs result file that can be reported "
                            f"({exc})") from None
    return write_atomic(target, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
