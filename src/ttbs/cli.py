"""The command line (thin: parse, load, override, call the API, print)."""

from __future__ import annotations

import math
import os
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from ttbs.errors import CaseError, SolverError, interrupt_in


def _guard(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Bad input: one line on stderr, exit 2. Solver failure: exit 1. A signal (SIGINT,
    SIGTERM, SIGHUP): exit 128 + its number, nothing half-written left. No traceback."""
    import functools

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        import numpy as np

        old = _raise_on_signals()
        try:
            with np.errstate(all="ignore"):  # the checks report what the warnings would hint
                return fn(*args, **kwargs)
        except CaseError as exc:
            _fail(f"error: {exc}", 2)
        except SolverError as exc:
            _fail(f"solver failed: {exc}", 1)
        except KeyboardInterrupt as exc:
            _interrupted(exc)
        except SystemError as exc:  # a signal acted on as a compiled kernel returned
            interrupt = interrupt_in(exc)
            if interrupt is None:
                raise _internal(exc) from None
            _interrupted(interrupt)
        except BrokenPipeError:
            # the reader of stdout went away (`ttbs run ... | head -1`): results are written
            # before anything is printed, so nothing is lost
            _quiet_stdout()
            sys.exit(141)
        except _StdoutError as exc:
            _quiet_stdout()
            _fail(f"error: cannot print to standard output: {exc} (any result file is "
                  "written already)", 1)
        except MemoryError:
            _fail("solver failed: out of memory: lower the model size (elements), the run "
                  "length (solver.t_end) or the probes", 1)
        except RecursionError as exc:
            raise _internal(exc) from None
        finally:
            _restore_signals(old)

    return wrapper


def _interrupted(exc: KeyboardInterrupt) -> None:
    signum = getattr(exc, "signum", signal.SIGINT)
    name = getattr(exc, "name", "SIGINT")
    _fail(f"interrupted by {name}: stopped, no partial result file left", 128 + signum)


def _fail(message: str, code: int) -> None:
    try:
        click.echo(_shorten(message), err=True)
    except OSError:
        pass
    sys.exit(code)


def _shorten(text: str, limit: int = 600) -> str:
    text = " ".join(text.split("\n"))
    return text if len(text) <= limit else text[: limit - 40] + f" ... [{len(text)} characters]"


class _StdoutError(Exception):
    """Standard output cannot be written (a full device, a closed terminal)."""


def _say(*args: Any, **kwargs: Any) -> None:
    """``click.echo`` to stdout; a reader gone away or a full device becomes one line."""
    try:
        click.echo(*args, **kwargs)
    except BrokenPipeError:
        raise
    except OSError as exc:
        raise _StdoutError(exc.strerror or str(exc)) from None


def _quiet_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's final flush does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


def _internal(exc: BaseException) -> SystemExit:
    """An unexpected failure: one line (TTBS_TRACEBACK=1 shows the traceback)."""
    if os.environ.get("TTBS_TRACEBACK"):
        raise exc
    try:
        click.echo(_shorten(f"internal error: {type(exc).__name__}: {exc} (a bug of ttbs: "
                            "please report it with the case; TTBS_TRACEBACK=1 shows where)"),
                   err=True)
    except OSError:
        pass
    return SystemExit(1)


def _raise_on_signals() -> dict[int, Any]:
    """SIGTERM and SIGHUP raise :class:`Interrupted` like SIGINT does, so that a run ends
    through its clean-up code instead of dying in the middle of it."""
    import threading

    from ttbs.errors import Interrupted

    if threading.current_thread() is not threading.main_thread():
        return {}

    def stop(signum: int, frame: Any) -> None:
        raise Interrupted(signum)

    old = {}
    for s in (signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", None)):
        if s is not None:
            old[s] = signal.signal(s, stop)
    return old


def _restore_signals(old: dict[int, Any]) -> None:
    for s, h in old.items():
        signal.signal(s, h)


def _load(case: str | None, sets: tuple[str, ...]) -> Any:
    from ttbs.case import load_case, parse_set

    updates = dict(parse_set(s) for s in sets)  # parse all first: a bad --set fails fast
    c = load_case(case)
    return c.with_updates(updates) if updates else c


def _check_output(output: str, key: str | None = None) -> Path:
    from ttbs.results import check_target

    return check_target(output, key)


def _progress(quiet: bool) -> tuple[Any, Any]:
    if quiet or not sys.stderr.isatty():
        return None, None
    from tqdm import tqdm

    bar = tqdm(total=100, unit="%", desc="time stepping", leave=False, file=sys.stderr)

    def update(done: int, total: int) -> None:
        bar.n = int(100 * done / total)
        bar.refresh()

    return update, bar


def format_summary(summary: dict[str, Any], per_wheel: bool = False) -> str:
    """The peaks of :meth:`Result.summary` as ``ttbs run`` prints them; ``per_wheel``: the
    contact forces are a wheel's (two rails), not a wheelset's."""
    import numpy as np

    lines = []
    if summary["probes"]:
        wn = max([16] + [len(n) + 8 for n, p in summary["probes"].items()
                         if p.get("component") in ("rx", "ry")])
        lines.append(f"{'probe':<{wn}}{'min disp (mm)':>15}{'max disp (mm)':>15}"
                     f"{'max |acc| (m/s2)':>18}{'EN low-pass':>13}")
        for name, p in summary["probes"].items():
            en = p.get("acceleration_en_max_abs", float("nan"))
            if p.get("component") in ("rx", "ry"):  # a rotation: mrad in the displacement
                # columns, rad/s2
                name = f"{name} [mrad]"
            lines.append(f"{name:<{wn}}{p['displacement_min'] * 1e3:>15.4f}"
                         f"{p['displacement_max'] * 1e3:>15.4f}{p['acceleration_max_abs']:>18.4f}"
                         f"{en:>13.4f}")
    ws = summary["wheelsets"]
    if ws and not any(np.isfinite(w["contact_force_max"]) for w in ws.values()):
        a, b = summary.get("assessment", (np.nan, np.nan))
        lines.append(f"contact force: no wheelset was in the assessment window (x = {a:g} .. "
                     f"{b:g} m) during the run; a longer run (solver.t_end) or another "
                     "output.assessment")
    elif ws:
        fmin = min(w["contact_force_min"] for w in ws.values())
        fmax = max(w["contact_force_max"] for w in ws.values())
        jmin = min(ws, key=lambda k: ws[k]["contact_force_min"])
        jmax = max(ws, key=lambda k: ws[k]["contact_force_max"])
        what = "contact force of a wheel" if per_wheel else "contact force"
        lines.append(f"{what} (kN): min {fmin / 1e3:.2f} (wheelset {jmin}), "
                     f"max {fmax / 1e3:.2f} (wheelset {jmax}), over {len(ws)} wheelsets")
    vs = summary["vehicles"]
    if vs:
        j = max(vs, key=lambda k: vs[k]["body_acceleration_max_abs"])
        lines.append(f"car body acceleration (m/s2, unfiltered): max "
                     f"{vs[j]['body_acceleration_max_abs']:.4f} (vehicle {j})")
    cl = summary["contact_loss"]
    if "duration" in cl:
        lines.append(f"contact loss: {cl['duration'] * 1e3:.1f} ms ({cl['distance']:.2f} m), the "
                     "longest of a wheelset" + (f", on wheelsets {cl['wheelsets']}"
                                               if cl["instants"] else ""))
    else:
        lines.append(f"contact loss: {cl['instants']} instants"
                     + (f" on wheelsets {cl['wheelsets']}" if cl["instants"] else ""))
    if "assessment" in summary and (ws or vs) and math.isfinite(summary["assessment"][0]):
        a, b = summary["assessment"]
        lines.append(f"(wheel-rail and car body peaks while the wheelset or the car's middle "
                     f"is in x = {a:g} .. {b:g} m; histories in the file)")
    return "\n".join(lines)


class _OneLineGroup(click.Group):
    """Usage errors (an unknown option, a missing argument, a bad option value) in one line,
    exit 2, instead of click's usage block."""

    def main(self, args: Any = None, prog_name: str | None = None,
             complete_var: str | None = None, standalone_mode: bool = True,
             **extra: Any) -> Any:
        try:
            rv = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except click.UsageError as exc:
            path = exc.ctx.command_path.split()[1:] if exc.ctx is not None else []
            where = " ".join(["ttbs", *path])
            _fail(f"error: {where}: {exc.format_message()} (see {where} --help)", 2)
        except click.ClickException as exc:
            _fail(f"error: {exc.format_message()}", exc.exit_code)
        except click.Abort:
            _fail("interrupted by SIGINT: stopped, no partial result file left", 130)
        if not standalone_mode:
            return rv
        sys.exit(rv if isinstance(rv, int) else 0)


@click.group(cls=_OneLineGroup)
@click.version_option(package_name="ttbs")
def main() -> None:
    """ttbs: dynamic interaction of trains, track and bridges."""
    import warnings

    def show(message: Warning | str, category: type[Warning], *args: Any, **kw: Any) -> None:
        click.echo(f"warning: {message}", err=True)

    warnings.showwarning = show  # one line, no source excerpt


@main.command()
@click.argument("case", required=False)
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help="override a case key")
@click.option("-o", "--output", help="NetCDF result file")
@click.option("--quiet", is_flag=True, help="no progress bar")
@click.option("--checkpoint-every", "checkpoint_every", type=float, default=None,
              metavar="SECONDS", help="save the run's state to OUTPUT.ckpt this often")
@click.option("--resume", is_flag=True, help="continue from OUTPUT.ckpt")
@_guard
def run(case: str | None, sets: tuple[str, ...], output: str | None, quiet: bool,
        checkpoint_every: float | None, resume: bool) -> None:
    """Run CASE (a TOML file or an embedded case name; default: the embedded default case)."""
    import numpy as np

    from ttbs.api import simulate
    from ttbs.results import write_netcdf

    c = _load(case, sets)
    if output is not None:
        _check_output(output)
    ckpt = None
    if checkpoint_every is not None or resume:
        key = "--resume" if resume else "--checkpoint-every"
        if output is None:
            raise CaseError(key, "give -o OUTPUT: the checkpoint is OUTPUT.ckpt, next to it")
        if checkpoint_every is not None and not (math.isfinite(checkpoint_every)
                                                 and checkpoint_every > 0):
            raise CaseError("--checkpoint-every", f"must be a number of seconds > 0, got "
                            f"{checkpoint_every:g}")
        ckpt = Path(output).with_name(Path(output).name + ".ckpt")
        if resume and not ckpt.is_file():
            raise CaseError("--resume", f"no checkpoint {ckpt} (a run with --checkpoint-every "
                            "writes it)")
    update, bar = _progress(quiet)
    try:
        result = simulate(c, progress=update, output=output,
                          checkpoint=None if checkpoint_every is None or ckpt is None
                          else (ckpt, checkpoint_every),
                          resume=ckpt if resume else None)
    finally:
        if bar is not None:
            bar.close()
    ds = result.dataset
    if output is not None:  # the file first: a closed or full stdout cannot lose it
        write_netcdf(ds, output)
        if ckpt is not None:
            ckpt.unlink(missing_ok=True)  # the result is whole: its checkpoint has served
            result.release()  # and the scratch files it named
    if ds.attrs.get("auto_steps"):
        _say(f"automatic steps: {ds.attrs['auto_steps']}")
    _say(f"case {c.name!r}: {ds.attrs['method']}, {ds.attrs['n_dof']} DOFs, "
               f"{ds.attrs['n_steps']} steps of {ds.attrs['dt']:g} s, "
               f"time stepping {ds.attrs['wall_time']:.2f} s")
    if "n_dof_bridge" in ds.attrs:
        f = ", ".join(f"{v:.3g}" for v in np.atleast_1d(ds.attrs["bridge_frequencies"])[:6])
        line = (f"bridge ({ds.attrs['bridge_model']}): {ds.attrs['n_dof_bridge']} DOFs, first "
                f"frequencies {f} Hz")
        if ds.attrs["method"] == "mts":
            line += (f"; MTS: fine {ds.attrs['n_dof_fine']} DOFs, coarse "
                     f"{ds.attrs['n_dof_coarse']} DOFs")
        _say(line)
    if "window_moves" in ds.attrs:
        moves = int(ds.attrs["window_moves"])
        ahead = float(ds.attrs["window_ahead"])
        _say(f"track window: {float(ds.attrs['window_behind']):g} m behind the train to "
             f"{ahead:g}-{ahead + float(ds.attrs['window_shift']):g} m ahead, moved {moves} "
             f"time{'' if moves == 1 else 's'}, at most {ds.attrs['n_dof_window']} of the "
             f"model's {ds.attrs['n_dof']} DOFs")
    _say(format_summary(result.summary(), per_wheel="side" in ds.dims))
    from ttbs.assess import check_result, format_checks

    rows = check_result(ds)
    if rows:
        _say(format_checks(rows))
    if output is not None:
        _say(f"wrote {output}")


@main.command("compare")
@click.argument("case")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help="override a case key")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
@_guard
def compare_cmd(case: str, sets: tuple[str, ...], as_json: bool) -> None:
    """Run CASE with UTS and with MTS; print the speed-up and the relative differences."""
    import json

    from ttbs.compare import compare

    out = compare(_load(case, sets))
    if as_json:
        _say(json.dumps(out))
        return
    m = out["mts"]
    _say(f"MTS: partition {m['partition']}, coupling {m['coupling']}, dt {m['dt']:g} s, "
               f"ratio {m['ratio']}, {m['mean_iterations']:.2f} passes a window")
    _say(f"wall time: UTS {out['wall_time']['uts']:.2f} s, MTS {out['wall_time']['mts']:.2f}"
               f" s, speed-up {out['speedup']:.2f}")
    _say("largest difference / peak of UTS:")
    for name, err in out["errors"].items():
        _say(f"  {name:<20}" + ("none to compare" if err is None else f"{err:.3e}"))


@main.command("sweep")
@click.argument("case")
@click.option("--speeds-kmh", "speeds", required=True, metavar="START:STOP:STEP",
              help="speeds in km/h, STOP included")
@click.option("--over", "over", multiple=True, metavar="KEY=V1,V2,...",
              help="also sweep a case key over these values (repeat for more keys)")
@click.option("--no-refine", "no_refine", is_flag=True,
              help="run the given speeds only (no refinement around the peaks)")
@click.option("--workers", default=None, help="local Dask workers (default 2)")
@click.option("--scheduler", default=None, metavar="ADDRESS", help="an existing Dask cluster")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help="override a case key")
@click.option("-o", "--output", "out_dir", required=True,
              help="folder for the result files, peaks.csv, peaks.nc, peaks.png, checks.png")
@click.option("--fastening", type=click.Choice(["ballasted", "direct"]), default="ballasted",
              show_default=True, help="track form of the deck acceleration limit")
@click.option("--comfort", "level", type=click.Choice(["very-good", "good", "acceptable"]),
              default="very-good", show_default=True, help="comfort level asked")
@_guard
def sweep_cmd(case: str, speeds: str, over: tuple[str, ...], no_refine: bool,
              workers: str | None, scheduler: str | None, sets: tuple[str, ...],
              out_dir: str, fastening: str, level: str) -> None:
    """Run CASE at a range of speeds (and every combination of the --over values) in
    parallel on Dask, refining the speeds around the peaks of the deck acceleration; resumes
    where it stopped."""
    from ttbs.sweep import parse_over, parse_speeds, parse_workers, sweep

    speeds_kmh = parse_speeds(speeds)
    items = [parse_over(o) for o in over]
    n_workers = parse_workers(workers)
    c = _load(case, sets)
    table = sweep(c, speeds_kmh, out_dir, workers=n_workers, scheduler=scheduler, over=items,
                  refine=not no_refine, fastening=fastening, comfort=level.replace("-", " "))
    _say(format_sweep(table, [o.key for o in items]))
    _say(format_critical(Path(out_dir) / "peaks.nc"))
    names = ", ".join(str(Path(out_dir) / n) for n in ("peaks.csv", "peaks.nc", "peaks.png",
                                                       "checks.png"))
    _say(f"wrote {names}")


def format_sweep(table: list[dict[str, Any]], keys: list[str]) -> str:
    """The peaks of a sweep, a line a run (the ``--over`` values first)."""
    widths = [max([len(k.rsplit(".", 1)[-1])] + [len(str(r[k])) for r in table]) + 2
              for k in keys]
    head = "".join(f"{k.rsplit('.', 1)[-1]:<{w}}" for k, w in zip(keys, widths, strict=True))
    lines = [head + f"{'km/h':>9}{'min disp mm':>13}{'acc m/s2':>10}{'EN acc':>9}"
             f"{'P max kN':>10}{'P min kN':>10}{'body m/s2':>11}"]
    for r in table:
        lines.append("".join(f"{str(r[k]):<{w}}" for k, w in zip(keys, widths, strict=True))
                     + f"{r['speed_kmh']:>9g}{r['displacement_min_mm']:>13.4f}"
                     f"{r['acceleration_max']:>10.4f}{r['acceleration_en_max']:>9.4f}"
                     f"{r['contact_force_max_kN']:>10.1f}{r['contact_force_min_kN']:>10.1f}"
                     f"{r['body_acceleration_max']:>11.4f}")
    return "\n".join(lines)


def format_critical(peaks_path: Path) -> str:
    """The governing run of every check of a sweep, a line each."""
    import numpy as np
    import xarray as xr

    with xr.open_dataset(peaks_path, engine="netcdf4") as ds:
        lines = []
        for i, q in enumerate(ds["quantity"].values.astype(str)):
            if not q.startswith("check_"):
                continue
            val = float(ds["critical_value"].values[i])
            name = str(ds["quantity_name"].values[i])
            if not np.isfinite(val):
                lines.append(f"critical {name}: none")
                continue
            unit = str(ds["quantity_unit"].values[i])
            limit = float(ds["limit"].values[i])
            verdict = {1: "pass", 0: "FAIL"}.get(int(ds["critical_pass"].values[i]), "")
            lim = f" (limit {limit:.4g}, {verdict})" if np.isfinite(limit) else ""
            combo = str(ds["critical_combination"].values[i])
            where = str(ds["critical_where"].values[i])
            lines.append(f"critical {name}: {val:.4g}{' ' + unit if unit else ''}{lim} at "
                         f"{float(ds['critical_speed_kmh'].values[i]):g} km/h"
                         + (f", {combo}" if combo else "") + (f" ({where})" if where else ""))
        if "characteristic_value" in ds:
            lines.extend(_characteristic_lines(ds))
    return "\n".join(lines) if lines else "checks: none applies"


def _characteristic_lines(ds: Any) -> list[str]:
    """The worst characteristic value of every check of a sweep over samples (seeds)."""
    import numpy as np

    attrs = ds["characteristic_value"].attrs
    n, kn = int(attrs["samples"]), float(attrs["k_n"])
    if not np.isfinite(kn):
        return [f"characteristic values: none ({n} samples; EN 1990 D7.2 needs at least 3)"]
    lines = [f"characteristic values over {n} samples (mean + {kn:.3g} s, EN 1990 D7.2):"]
    for i, q in enumerate(ds["quantity"].values.astype(str)):
        if not q.startswith("check_"):
            continue
        val = float(ds["characteristic_value"].values[i])
        if not np.isfinite(val):
            continue
        name = str(ds["quantity_name"].values[i])
        unit = str(ds["quantity_unit"].values[i])
        mean = float(ds["characteristic_mean"].values[i])
        limit = float(ds["characteristic_limit"].values[i] if "characteristic_limit" in ds
                      else ds["limit"].values[i])
        verdict = {1: "pass", 0: "FAIL"}.get(int(ds["characteristic_pass"].values[i]), "")
        lim = f" (limit {limit:.4g}, {verdict})" if np.isfinite(limit) else ""
        combo = str(ds["characteristic_combination"].values[i])
        lines.append(f"  {name}: {val:.4g}{' ' + unit if unit else ''}{lim}, mean "
                     f"{mean:.4g}, at {float(ds['characteristic_speed_kmh'].values[i]):g} km/h"
                     + (f", {combo}" if combo else ""))
    return lines


@main.command()
@click.argument("result")
@click.option("-o", "--output", help="PNG file")
@_guard
def plot(result: str, output: str | None) -> None:
    """Plot the time histories of a RESULT file (NetCDF written by `ttbs run -o`)."""
    from ttbs.plot import plot_result
    from ttbs.results import read_netcdf, write_atomic

    ds = read_netcdf(result)
    out = Path(output) if output is not None else Path(result).with_suffix(".png")
    _check_output(str(out) if output != "" else "")
    try:
        write_atomic(out, lambda tmp: plot_result(ds, tmp))
    except (KeyError, ValueError, IndexError, TypeError) as exc:
        raise CaseError(result, f"not a ttbs result file that can be plotted ({exc})") from None
    _say(f"wrote {out}")


@main.command("check")
@click.argument("result")
@click.option("--fastening", type=click.Choice(["ballasted", "direct"]), default="ballasted",
              show_default=True, help="track form of the deck acceleration limit")
@click.option("--comfort", "level", type=click.Choice(["very-good", "good", "acceptable"]),
              default="very-good", show_default=True, help="comfort level asked")
@click.option("--line-speed-kmh", "line_speed", type=float, default=None,
              help="the line speed that chooses the twist and end rotation limits "
              "(default: the run's speed)")
@click.option("--json", "as_json", is_flag=True, help='one JSON object {"checks": [...]}')
@_guard
def check(result: str, fastening: str, level: str, line_speed: float | None,
          as_json: bool) -> None:
    """The code checks of a RESULT file: deck acceleration, dynamic factor, deflection, end
    rotations, deck twist (3D), car body acceleration, Sperling's ride index, wheel
    unloading, contact loss; each with its value, limit, clause and pass/fail. Exit 0 when
    all pass, 1 when one fails."""
    import json

    from ttbs.assess import check_result, checks_json, format_checks
    from ttbs.results import read_netcdf

    if line_speed is not None and not (math.isfinite(line_speed) and line_speed > 0):
        raise CaseError("--line-speed-kmh", f"must be a speed > 0 (km/h), got {line_speed:g}")
    ds = read_netcdf(result)
    try:
        rows = check_result(ds, fastening, level.replace("-", " "), line_speed)
    except (KeyError, ValueError, IndexError, TypeError) as exc:
        raise CaseError(result, f"not a ttbs result file that can be checked ({exc})") from None
    _say(json.dumps(checks_json(rows)) if as_json else format_checks(rows))
    if not all(r.ok for r in rows):
        sys.exit(1)


@main.command("report")
@click.argument("source", metavar="RESULT_OR_SWEEP_DIR")
@click.option("-o", "--output", default="report.html", show_default=True, help="HTML file")
@_guard
def report_cmd(source: str, output: str) -> None:
    """One self-contained HTML page of a RESULT file or a sweep's folder: the case, the
    model's frequencies, the checks, the figures (embedded), the software versions."""
    from ttbs.report import report

    _check_output(output)
    _say(f"wrote {report(source, output)}")


@main.command("export-bridge")
@click.argument("case")
@click.argument("folder")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help="override a case key")
@_guard
def export_bridge_cmd(case: str, folder: str, sets: tuple[str, ...]) -> None:
    """Write the bridge of CASE to FOLDER as Matrix Market files and a DOF table
    (K.mtx, M.mtx, C.mtx, dofs.csv) with bridge.toml, a [bridge] table that reads them back."""
    from ttbs.model.bridges import export_bridge

    c = _load(case, sets)
    out = Path(folder)
    if out.exists() and not out.is_dir():
        raise CaseError(folder, "exists and is not a folder")
    try:
        paths = export_bridge(c, out)
    except OSError as exc:
        raise CaseError(folder, f"cannot write: {exc}") from None
    for p in paths:
        _say(f"wrote {p}")


@main.command("show-model")
@click.argument("case")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help="override a case key")
@click.option("-o", "--output", default="model.png", show_default=True, help="PNG file")
@_guard
def show_model_cmd(case: str, sets: tuple[str, ...], output: str) -> None:
    """Draw the model of CASE in 3D (bridge elements, cables, track) to a PNG."""
    from ttbs.results import write_atomic
    from ttbs.show_model import show_model

    c = _load(case, sets)
    _check_output(output)
    write_atomic(output, lambda tmp: show_model(c, tmp))
    _say(f"wrote {output}")


@main.command()
def cases() -> None:
    """List the embedded cases."""
    from ttbs.case import embedded_cases

    for name, desc in embedded_cases().items():
        _say(f"{name:<24}{desc}")


@main.command("show-case")
@click.argument("name")
@_guard
def show_case(name: str) -> None:
    """Print an embedded case as TOML (a starting point for your own)."""
    from ttbs.case import embedded_case_text

    _say(embedded_case_text(name), nl=False)


if __name__ == "__main__":
    main()
