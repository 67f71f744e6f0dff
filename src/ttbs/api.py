"""The entry point: ``simulate(case)`` builds the system, integrates it and packs the result."""

from __future__ import annotations

import logging
import pickle
from dataclasses import replace
from pathlib import Path
from typing import Any

import ttbs.integrate.mts  # noqa: F401 - registers the integrators
import ttbs.integrate.uts  # noqa: F401
from ttbs import __version__
from ttbs.case import Case, load_case
from ttbs.checks import check_resources, suspicious_input
from ttbs.errors import CaseError
from ttbs.integrate.base import Checkpoint, Progress, load_checkpoint, make_integrator
from ttbs.integrate.steps import auto_steps, check_ratio, en_cutoff
from ttbs.model.system import build_system
from ttbs.resonance import regular_length
from ttbs.results import Result, build_dataset, record_plan

log = logging.getLogger(__name__)


def versions() -> dict[str, str]:
    """What made a result, for reproducibility: the versions of ttbs, Python, NumPy, SciPy,
    xarray, netCDF4, the sparse solver libraries found, the BLAS/LAPACK NumPy uses, and the
    machine."""
    import os
    import platform
    from importlib import metadata

    import numpy as np
    import scipy

    from ttbs.fem.factor import available_backends

    def version(dist: str) -> str:
        try:
            return metadata.version(dist)
        except metadata.PackageNotFoundError:
            return "none"

    solvers = []
    for name, dist in (("cholmod", "scikit-sparse"), ("cholespy", "cholespy")):
        if name in available_backends():
            solvers.append(f"{name} {version(dist)}")
    solvers.append(f"superlu (scipy {scipy.__version__})")
    try:
        blas = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
        blas_text = f"{blas.get('name', '?')} {blas.get('version', '')}".strip()
    except Exception:  # noqa: BLE001 - a record only
        blas_text = "unknown"
    return {
        "python_version": platform.python_version(),
        "numpy_version": np.__version__,
        "scipy_version": scipy.__version__,
        "xarray_version": version("xarray"),
        "netcdf4_version": version("netCDF4"),
        "solver_libraries": ", ".join(solvers),
        "blas": blas_text,
        "machine": f"{platform.system()} {platform.release()} {platform.machine()}, "
                   f"{os.cpu_count()} CPUs",
        "hostname": platform.node(),
    }


def preflight(case: Case) -> None:
    """The checks of a case before anything is built: raises :class:`CaseError` for a run
    that cannot be done (too many steps, a model too large)."""
    case.check_size()


CHECKPOINT_FORMAT = "ttbs checkpoint format 4"  # 4: MTS staggered units: groups of windows
"""Written into every checkpoint's tag with the case: a checkpoint of another format (another
version of ttbs, whose pickled state differs) is refused like one of another case, and a sweep
runs that speed again from its start. Raise it whenever the pickled state changes."""


def checkpoint_tag(case: Case) -> str:
    """What a checkpoint of ``case`` records to be resumed only by the same case and format."""
    return f"{CHECKPOINT_FORMAT}\n{case.to_toml()}"


def simulate(
    case: Case | str | Path | dict[str, Any] | None = None, progress: Progress | None = None,
    *, output: str | Path | None = None, checkpoint: tuple[str | Path, float] | None = None,
    resume: str | Path | None = None,
) -> Result:
    """Run a case and return its :class:`~ttbs.results.Result`.

    Parameters
    ----------
    case
        A :class:`Case`, a TOML path, a dict, or the name of an embedded case (``None``: the
        default case).
    progress
        Optional callback ``progress(done_steps, total_steps)`` (the command line's progress bar).
    output
        The result file the caller will write, if any: the disk space it needs is checked
        before the run (the memory always is, :mod:`ttbs.checks`).
    checkpoint
        ``(path, seconds)``: save the state of the run to ``path`` every ``seconds`` of wall
        time (atomically: a run killed while it writes leaves the last checkpoint whole).
    resume
        A checkpoint of this same case (after its automatic steps) to continue from; the
        results equal those of an uninterrupted run.
    """
    case = load_case(case)
    preflight(case)
    case_input = case.to_toml()
    system = build_system(case)
    auto_note = ""
    if case.solver.dt == "auto" or case.solver.ratio == "auto":
        dt, ratio, auto_note = auto_steps(system)
        case = case.with_updates({"solver.dt": dt, "solver.ratio": ratio})
        system = replace(system, case=case)  # the steps change no matrix: built once
        log.info("automatic steps: %s", auto_note)
    plan = record_plan(system)
    suspicious_input(system)
    check_resources(system, len(plan.dofs), plan.n_probe, output, len(plan.disp_dofs))
    s = case.solver
    mts = s.method == "mts"
    if mts:
        check_ratio(s.partition, s.coupling, int(s.ratio), case.is_3d)
    integ = make_integrator(system, plan.dofs, plan.disp_dofs)
    tag = checkpoint_tag(case)
    ck = None if checkpoint is None else Checkpoint(Path(checkpoint[0]), float(checkpoint[1]),
                                                    tag)
    res = None
    if resume is not None:
        try:
            res = load_checkpoint(Path(resume))
        except (OSError, EOFError, pickle.UnpicklingError, AttributeError, ValueError, TypeError,
                IndexError, KeyError, ImportError, UnicodeDecodeError) as exc:
            # what unpickling bytes that are not a checkpoint can raise
            raise CaseError("--resume", f"{resume}: not a readable checkpoint ({exc})") from None
        if res.get("tag") != tag:
            raise CaseError("--resume", f"{resume} is the checkpoint of another case (or of "
                            "other settings, or of another version of ttbs): run without "
                            "--resume")
    from ttbs.recorder import Recorder
    from ttbs.results import assessment_window

    # the results are made as the run goes: the history holds one block of rows at a time
    # (a resumed run goes on with the checkpoint's recorder and its scratch files)
    stream = None if res is not None else Recorder(
        system, plan, integ.n_out + 1, integ.dt, assessment_window(system),
        scratch_dir=Path(output).resolve().parent if output else None)
    try:
        hist = integ.run(progress, checkpoint=ck, resume=res, stream=stream)
    except BaseException:
        # the recorder's scratch files go unless a checkpoint names them: this run's saved
        # one, or the one it resumed from (its recorder's files)
        if stream is not None and (ck is None or not ck.saved):
            stream.close()
        raise
    attrs = {
        "ttbs_version": __version__,
        "case": case.to_toml(),
        "case_input": case_input,
        "method": s.method,
        "dt": s.dt,
        "ratio": s.ratio if mts else 1,
        "partition": s.partition if mts else "none",
        "coupling": s.coupling if mts else "none",
        "speed": system.speed,
        "wall_time": hist.wall_time,
        "n_dof": system.n,
        "n_dof_fine": hist.counters.get("n_dof_fine", system.n),
        "n_dof_coarse": hist.counters.get("n_dof_coarse", 0),
        "n_steps": hist.counters["n_steps"],
        "factorizations": hist.counters["factorizations"],
        "solves": hist.counters["solves"],
        "contact_solves": hist.counters["contact_solves"],
        "bridge_frequencies": system.structure.bridge_frequencies[:6],
        "en_cutoff": en_cutoff(system) if system.structure.bridge_frequencies.size else 0.0,
        "auto_steps": auto_note,
        "rayleigh_alpha": system.structure.rayleigh[0],
        "rayleigh_beta": system.structure.rayleigh[1],
        "coach_length": regular_length(case.train),
    }
    if "window_moves" in hist.counters:  # the moving track window (docs/performance.md)
        w = case.track.window  # type: ignore[union-attr]
        attrs.update({"window_ahead": w.ahead, "window_behind": w.behind,
                      "window_shift": w.shift, "window_moves": hist.counters["window_moves"],
                      "n_dof_window": hist.counters["n_dof_window"],
                      "window_kept": hist.counters.get("window_kept", 0)})
    for suffix, info in hist.factors.items():
        attrs[f"factorization{suffix}"] = str(info["kind"])
        attrs[f"factor_fill{suffix}"] = int(info["fill"])  # type: ignore[call-overload]
        attrs[f"factor_bandwidth{suffix}"] = int(info["bandwidth"])  # type: ignore[call-overload]
    attrs.update(versions())
    bridge = system.structure.bridge
    if bridge is not None:
        attrs["bridge_model"] = bridge.kind
        attrs["n_dof_bridge"] = bridge.n
    # with a checkpoint (saved or resumed from) its scratch files stay until the result is
    # written: the checkpoint names them (Result.release removes them)
    ds = build_dataset(system, hist, plan, attrs, keep_files=ck is not None or res is not None)
    if hist.iterations is not None:
        ds["mts_iterations"] = ("window", hist.iterations)
    return Result(ds)
