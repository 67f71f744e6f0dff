"""Mutation testing of the physics modules with mutmut (outside CI: slow).

Each module in ``MODULES`` is mutated alone, in a scratch copy of the project, and every mutant
is run against that module's targeted test selection (mutmut runs, of the selection, only the
tests that call the mutated function, and stops at the first failure). One worker process
(``--max-children 1``) and one BLAS thread: the run uses one CPU core. Prints the kill rate per
module and writes, per module, ``<out>/<module>.txt`` (the status of every mutant) and
``<out>/<module>-survived.diff`` (the diff of every surviving mutant); ``docs/verification.md``
holds the results and the reasons of the survivors.

Usage (mutmut and the test dependencies installed, ttbs itself need not be)::

    python benchmarks/mutation.py [--modules newmark,contact] [--source DIR] [--out DIR]
                                  [--before] [--functions PATTERNS] [--tests PATHS]

``--fresh`` re-runs the survivors of a finished run (or the mutants ``--functions`` names) in
its ``--work`` directory, each in a fresh process (``rerun_fresh``: for what the forked workers
cannot run). ``--source`` is the project to mutate (default: this checkout); ``--before`` uses
the test selection of the suite before issue 13 (``BEFORE``), for the kill rate before its
tests.
``tests/test_mutation.py`` (marked ``slow``) runs the Newmark module this way and checks its
result.
"""

from __future__ import annotations

import argparse
import fnmatch
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# module name: (file under src/, test selection after issue 13)
MODULES: dict[str, tuple[str, list[str]]] = {
    "newmark": ("src/ttbs/integrate/newmark.py", [
        "tests/analytical/test_newmark.py", "tests/analytical/test_moving_force.py",
        "tests/analytical/test_sprung_mass.py", "tests/core/test_integrators.py"]),
    "contact": ("src/ttbs/integrate/contact.py", [
        "tests/analytical/test_sprung_mass.py", "tests/core/test_integrators.py",
        "tests/test_hertz.py"]),
    "elements": ("src/ttbs/fem/elements.py", [
        "tests/analytical/test_beam.py", "tests/analytical/test_moving_force.py",
        "tests/analytical/test_track_deck.py", "tests/core/test_mesh.py"]),
    "beam": ("src/ttbs/fem/beam.py", [
        "tests/analytical/test_beam.py", "tests/analytical/test_moving_force.py",
        "tests/analytical/test_track_deck.py", "tests/core/test_mesh.py"]),
    "vehicles": ("src/ttbs/model/vehicles.py", [
        "tests/core/test_vehicles.py", "tests/analytical/test_vehicle10.py",
        "tests/analytical/test_sprung_mass.py", "tests/test_library_freight.py"]),
    "structure": ("src/ttbs/model/structure.py", [
        "tests/analytical/test_track_deck.py", "tests/analytical/test_winkler.py",
        "tests/test_track_bridge.py", "tests/analytical/test_track_ends.py",
        "tests/core/test_track_mesh.py"]),
    "irregularity": ("src/ttbs/excitation/irregularity.py", [
        "tests/test_irregularity.py", "tests/analytical/test_vehicle10.py"]),
    "checks": ("src/ttbs/checks.py", ["tests/test_divergence.py", "tests/test_checks.py"]),
    "spectra": ("src/ttbs/excitation/spectra.py", [
        "tests/test_irregularity.py", "tests/test_spectra.py"]),
    "lines": ("src/ttbs/fem/lines.py", [
        "tests/analytical/test_beam.py", "tests/analytical/test_moving_force.py",
        "tests/analytical/test_winkler.py", "tests/analytical/test_track_ends.py",
        "tests/core/test_supports.py",
        "tests/core/test_bridges3d.py::test_the_deck_line_interpolates_uz_plus_y_rx",
        "tests/core/test_bridges3d.py::test_an_eccentric_load_twists_the_girder_by_PeL_over_4GJ",
        "tests/core/test_3d.py::test_eccentric_moving_force_twists_the_girder_as_the_torsional_"
        "series",
        "tests/core/test_3d.py::test_elastic_bearings_settle_by_the_load_over_their_stiffness",
        "tests/core/test_substructures.py::test_twist_probe_on_a_modal_3d_bridge",
        "tests/core/test_substructures.py::test_a_section_a_span",
        "tests/core/test_lines.py"]),
    "mesh": ("src/ttbs/fem/mesh.py", [
        "tests/core/test_mesh.py", "tests/core/test_track_mesh.py",
        "tests/analytical/test_beam.py", "tests/analytical/test_track_ends.py",
        "tests/core/test_supports.py",
        "tests/core/test_bridges3d.py::test_example_girder_midspan_deflection_is_the_three_"
        "moment_closed_form",
        "tests/core/test_bridges3d.py::test_an_eccentric_load_twists_the_girder_by_PeL_over_4GJ",
        "tests/core/test_dof_table.py"]),
    "assembly": ("src/ttbs/fem/assembly.py", [
        "tests/core/test_mesh.py", "tests/analytical/test_beam.py",
        "tests/core/test_track_mesh.py", "tests/core/test_supports.py",
        "tests/core/test_assembly.py"]),
    "track3d": ("src/ttbs/model/track3d.py", [
        "tests/core/test_3d.py::test_constant_cross_level_keeps_the_vehicle_in_equilibrium",
        "tests/core/test_3d.py::test_eccentric_moving_force_twists_the_girder_as_the_torsional_"
        "series",
        "tests/core/test_substructures.py::test_twist_probe_on_a_modal_3d_bridge",
        "tests/core/test_track3d.py"]),
    "frame3d": ("src/ttbs/fem/frame3d.py", [
        "tests/analytical/test_frame3d.py", "tests/core/test_mesh.py",
        "tests/analytical/test_frame3d_forms.py"]),
    "initial": ("src/ttbs/integrate/initial.py", [
        "tests/analytical/test_initial.py", "tests/analytical/test_track_deck.py",
        "tests/analytical/test_sprung_mass.py::test_wheel_mass_rigid_and_stiff_hertz_agree_"
        "with_oracle",
        "tests/analytical/test_sprung_mass.py::test_damped_suspension_against_modal_oracle",
        "tests/test_hertz.py", "tests/core/test_integrators.py"]),
    "eigen": ("src/ttbs/fem/eigen.py", [
        "tests/test_solvers.py", "tests/analytical/test_beam.py",
        "tests/core/test_substructures.py::test_f_max_keeps_the_modes_below_it",
        "tests/core/test_eigen.py"]),
    "steps": ("src/ttbs/integrate/steps.py", [
        "tests/test_gc_ph.py::test_auto_ratio_is_capped_by_the_measured_limit",
        "tests/test_track_bridge.py::test_en_cutoff_of_a_long_viaduct",
        "tests/test_mts.py::test_embedded_mts_settings_are_within_the_stability_limit",
        "tests/test_mts.py::test_automatic_steps_are_chosen_and_stored",
        "tests/test_mts.py::test_ratio_beyond_the_stability_limit_warns",
        "tests/core/test_integrators.py::test_system_is_built_once_with_automatic_steps",
        "tests/core/test_steps.py"]),
    "divergence": ("src/ttbs/integrate/divergence.py", [
        "tests/test_divergence.py", "tests/core/test_divergence_check.py"]),
    "factor": ("src/ttbs/fem/factor.py", [
        "tests/test_solvers.py", "tests/core/test_factor.py"]),
    "system": ("src/ttbs/model/system.py", [
        "tests/analytical/test_initial.py", "tests/test_hertz.py",
        "tests/core/test_integrators.py::test_a_wheelset_on_two_contacts_is_the_wheelset_on_one",
        "tests/core/test_integrators.py::test_uts_counters_count_the_work",
        "tests/core/test_integrators.py::test_mts_counters_count_the_work",
        "tests/core/test_3d.py::test_a_centred_train_on_the_3d_model_is_the_2d_model",
        "tests/core/test_3d.py::test_constant_cross_level_keeps_the_vehicle_in_equilibrium",
        "tests/core/test_3d.py::test_eccentric_moving_force_twists_the_girder_as_the_torsional_"
        "series",
        "tests/test_irregularity.py::test_rails_with_a_cross_level_spectrum",
        "tests/test_irregularity.py::test_bad_cross_level",
        "tests/core/test_system.py"]),
    # the rest of contact.py (matrices: "contact" above)
    "contact2": ("src/ttbs/integrate/contact.py", [
        "tests/analytical/test_sprung_mass.py", "tests/core/test_integrators.py",
        "tests/test_hertz.py", "tests/core/test_fused_step.py",
        "tests/core/test_contact_solve.py", "tests/core/test_green_capacity.py"]),
    "window": ("src/ttbs/model/window.py", [
        "tests/test_window.py::test_windowed_matrices_are_the_galerkin_projection",
        "tests/test_window.py::test_window_over_the_whole_track_equals_the_full_track",
        "tests/test_window.py::test_mts_on_the_window",
        "tests/test_window.py::test_a_window_run_resumes_from_a_checkpoint_to_the_same_results",
        "tests/test_window.py::test_window_cost_does_not_grow_with_the_track",
        "tests/core/test_window_slaving.py"]),
    "substructure": ("src/ttbs/model/substructure.py", [
        "tests/core/test_substructures.py", "tests/core/test_substructure_files.py"]),
    "accel": ("src/ttbs/integrate/accel.py", [
        "tests/test_gc_ph.py::test_accelerated_iterated_coupling_converges_in_fewer_passes",
        "tests/core/test_accel.py"]),
    "uts": ("src/ttbs/integrate/uts.py", [
        "tests/analytical/test_moving_force.py", "tests/core/test_integrators.py",
        "tests/core/test_uts_units.py", "tests/test_divergence.py"]),
    "stability": ("src/ttbs/integrate/stability.py", [
        "tests/test_stability.py", "tests/core/test_stability_units.py"]),
    # the run loop, the history, checkpoints (not tests/test_stream.py: under mutmut's forked
    # workers its runs hang at no CPU, equivalent mutants too; test_run_loop streams without it)
    "base": ("src/ttbs/integrate/base.py", [
        "tests/core/test_integrators.py", "tests/core/test_uts_units.py",
        "tests/core/test_run_loop.py"]),
    # the seed's MTS (partitions, interface loads, windows in Python and compiled)
    "mts": ("src/ttbs/integrate/mts.py", [
        "tests/test_mts.py", "tests/core/test_fused_step.py", "tests/core/test_integrators.py",
        "tests/test_window.py::test_mts_on_the_window", "tests/core/test_mts_units.py",
        "tests/test_gc_ph.py::test_accelerated_iterated_coupling_converges_in_fewer_passes",
        "tests/core/test_window_integrator.py::test_a_window_over_uniform_track_keeps_fs_"
        "factorization",
        "tests/core/test_window_integrator.py::test_the_work_of_every_window_is_counted"]),
    # the dual couplings (GC, PH, conserving)
    "gc": ("src/ttbs/integrate/gc.py", [
        "tests/test_gc_ph.py", "tests/core/test_integrators.py", "tests/core/test_gc_units.py"]),
    # the compiled kernels, mutated as Python (COMPILED: their @njit lines removed in the
    # scratch copy, numba's JIT off for the whole run). The tests run at Python speed, so the
    # selection is test_kernels.py alone (small arrays and a 12 m model, 27 s uncompiled);
    # before issue 13 the kernels' tests were test_fused_step.py and test_contact_solve.py
    # (their 60 m model takes over 10 minutes a run uncompiled)
    "kernels": ("src/ttbs/integrate/kernels.py", ["tests/core/test_kernels.py"]),
    "ldl": ("src/ttbs/fem/ldl.py", ["tests/core/test_factor.py", "tests/test_solvers.py"]),
    # the integrator on the moving track window (the window itself: "window")
    "iwindow": ("src/ttbs/integrate/window.py", [
        "tests/test_window.py", "tests/core/test_window_integrator.py"]),
    "stepper": ("src/ttbs/integrate/stepper.py", [
        "tests/core/test_fused_step.py", "tests/core/test_integrators.py", "tests/test_hertz.py",
        "tests/analytical/test_sprung_mass.py", "tests/core/test_contact_solve.py",
        "tests/core/test_uts_units.py",
        "tests/test_window.py::test_a_window_run_resumes_from_a_checkpoint_to_the_same_results",
        "tests/test_window.py::test_window_over_the_whole_track_equals_the_full_track",
        "tests/core/test_stepper_units.py", "tests/analytical/test_moving_force.py",
        "tests/core/test_moving_force_loads.py"]),
    "bridges": ("src/ttbs/model/bridges.py", [
        "tests/core/test_supports.py", "tests/core/test_bridges3d.py",
        "tests/test_track_bridge.py", "tests/test_track_mass.py",
        "tests/core/test_substructures.py::test_a_section_a_span",
        "tests/core/test_substructures.py::test_f_max_keeps_the_modes_below_it",
        "tests/core/test_substructures.py::test_a_mechanism_is_a_case_error",
        "tests/core/test_substructures.py::test_bad_matrices_input",
        "tests/core/test_3d.py::test_elastic_bearings_settle_by_the_load_over_their_stiffness",
        "tests/core/test_3d.py::test_eccentric_moving_force_twists_the_girder_as_the_torsional_"
        "series",
        "tests/core/test_bridge_builders.py", "tests/core/test_frame_ernst.py",
        "tests/core/test_bridge_mass_checks.py"]),
    # the rest of structure.py (layered_track: "structure" above)
    "structure2": ("src/ttbs/model/structure.py", [
        "tests/analytical/test_track_deck.py", "tests/analytical/test_winkler.py",
        "tests/test_track_bridge.py", "tests/analytical/test_track_ends.py",
        "tests/core/test_track_mesh.py", "tests/test_track_mass.py",
        "tests/core/test_3d.py::test_eccentric_moving_force_twists_the_girder_as_the_torsional_"
        "series",
        "tests/core/test_3d.py::test_constant_cross_level_keeps_the_vehicle_in_equilibrium",
        "tests/core/test_substructures.py::test_twist_probe_on_a_modal_3d_bridge",
        "tests/core/test_structure_build.py", "tests/core/test_track_lumps.py"]),
    "bridges3d": ("src/ttbs/model/bridges3d.py", [
        "tests/core/test_bridges3d.py",
        "tests/core/test_substructures.py::test_twist_probe_on_a_modal_3d_bridge",
        "tests/core/test_substructures.py::test_a_mechanism_is_a_case_error",
        "tests/core/test_frame_tables.py", "tests/core/test_cable_stayed_build.py",
        "tests/core/test_frame_edges.py"]),
}
# modules whose functions are numba-compiled: mutmut skips decorated functions, so the scratch
# copy drops their ``@njit(...)`` lines and the run sets NUMBA_DISABLE_JIT=1 (every other
# compiled function is then Python too, and may call them)
COMPILED = {"kernels", "ldl"}
# the functions mutated, where not the whole file (mutmut's mutant-name patterns): the budget
# of one core and about an hour for all modules, before and after
FUNCTIONS: dict[str, list[str]] = {
    "contact": [f"ttbs.integrate.contact.xǁMovingContactǁ{f}__mutmut_*"
                for f in ("matrices", "rho", "solve")],
    "structure": ["ttbs.model.structure.x_layered_track__mutmut_*"],
    "structure2": [f"ttbs.model.structure.{f}__mutmut_*" for f in (
        "xǁStructureǁ*", "x__sleepers", "x_rail_nodes_x", "x__lumped_masses",
        "x_track_mass_per_sleeper", "x_track_mass_off", "x__pad", "x_build_structure")],
    "contact2": ["ttbs.integrate.contact.xǁGreenCacheǁ*__mutmut_*"]
    + [f"ttbs.integrate.contact.xǁMovingContactǁ{f}__mutmut_*"
       for f in ("rho", "solve", "prepare", "select", "__init__", "_capacity", "_hertz",
                 "snapshot", "restore")],
}
# the selections of the suite before issue 13 (its new test files removed)
NEW_IN_13 = ("test_track_deck", "core/test_vehicles", "test_track_ends", "core/test_track_mesh",
             "test_spectra", "core/test_lines", "core/test_dof_table", "core/test_assembly",
             "core/test_track3d", "core/test_eigen",
             "core/test_steps", "core/test_divergence_check",
             "core/test_factor", "core/test_system", "core/test_contact_solve",
             "core/test_window_slaving", "core/test_substructure_files", "core/test_accel",
             "core/test_uts_units", "core/test_bridge_builders", "core/test_frame_tables",
             "core/test_structure_build", "core/test_stability_units",
             "core/test_run_loop", "core/test_green_capacity", "core/test_track_lumps",
             "core/test_frame_ernst", "core/test_bridge_mass_checks",
             "core/test_window_integrator", "core/test_mts_units", "core/test_stepper_units",
             "core/test_cable_stayed_build", "core/test_frame_edges", "core/test_gc_units",
             "core/test_kernels")
BEFORE = {name: [t for t in tests if not any(n in t for n in NEW_IN_13)]
          for name, (_, tests) in MODULES.items()}
# slow tests left out of every selection (each over 5 s; the modules' fast tests cover them)
DESELECT = [
    "tests/core/test_integrators.py::test_mts_counters_count_the_work[staggered]",
    "tests/core/test_substructures.py::test_modal_bridge_converges_to_the_full_bridge",
    "tests/test_track_bridge.py::test_default_bridge_deflection_vehicles_against_moving_forces",
    "tests/test_hertz.py::test_small_amplitude_nonlinear_tends_to_its_tangent",
]


def _toml_list(items: list[str]) -> str:
    return "[" + ", ".join(f'"{i}"' for i in items) + "]"


def prepare(source: Path, work: Path, module: str, before: bool,
            tests_override: list[str] | None = None) -> None:
    """A scratch copy of ``source`` (src, tests, examples, pyproject) set up to mutate ``module``
    (``tests_override``: another test selection)."""
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    for part in ("src", "tests", "examples"):  # examples: the cases some tests load
        shutil.copytree(source / part, work / part,
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    path, tests = MODULES[module]
    if before:
        tests = BEFORE[module]
    if tests_override:
        tests = tests_override
    tests = [t for t in tests if (work / t.split("::")[0]).exists()]
    cfg = (source / "pyproject.toml").read_text()
    cfg = cfg.replace("addopts = \"-m 'not slow'\"",
                      "addopts = \"-m 'not slow' -p no:cacheprovider\"")
    args = [a for d in DESELECT for a in ("--deselect", d)]
    cfg += (
        "\n[tool.mutmut]\n"
        f'source_paths = ["src"]\n'
        f'also_copy = ["examples"]\n'
        f"only_mutate = {_toml_list([path])}\n"
        f"pytest_add_cli_args_test_selection = {_toml_list(tests)}\n"
        f"pytest_add_cli_args = {_toml_list(args)}\n"
    )
    (work / "pyproject.toml").write_text(cfg)
    if module in COMPILED:
        target = work / path
        target.write_text(re.sub(r"(?m)^[ \t]*@njit\b.*\n", "", target.read_text()))


def run(work: Path, log: Path, names: list[str], compiled: bool = False) -> float:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg", "PYTHONDONTWRITEBYTECODE": "1"}
    if compiled:
        env["NUMBA_DISABLE_JIT"] = "1"
    env.pop("PYTHONPATH", None)
    t0 = time.perf_counter()
    with log.open("w") as f:
        subprocess.run(["mutmut", "run", "--max-children", "1", *names], cwd=work, env=env,
                       stdout=f, stderr=subprocess.STDOUT, check=False)
    return time.perf_counter() - t0


def collect(work: Path, module: str, out: Path, names: list[str]) -> dict[str, int]:
    res = subprocess.run(["mutmut", "results", "--all", "true"], cwd=work, capture_output=True,
                         text=True, check=False).stdout
    (out / f"{module}.txt").write_text(res)
    counts: dict[str, int] = {}
    survived = []
    for line in res.splitlines():
        m = re.match(r"\s*(\S+): (.+)$", line)
        if not m or (names and not any(fnmatch.fnmatch(m.group(1), n) for n in names)):
            continue
        counts[m.group(2)] = counts.get(m.group(2), 0) + 1
        if m.group(2) == "survived":
            survived.append(m.group(1))
    diffs = []
    for name in survived:
        diffs.append(subprocess.run(["mutmut", "show", name], cwd=work, capture_output=True,
                                    text=True, check=False).stdout)
    (out / f"{module}-survived.diff").write_text("\n".join(diffs))
    return counts


def rerun_fresh(work: Path, module: str, out: Path, names: list[str],
                tests: list[str] | None) -> dict[str, int]:
    """The mutants of a finished run in ``work`` whose names match ``names`` (its survivors
    when none is given), each run again in a fresh process (``MUTANT_UNDER_TEST`` set, the
    scratch copy's tests as they are now: copy new tests into ``work/mutants/tests`` first),
    against ``tests`` (default: the module's selection). For what mutmut's forked workers
    cannot run: they hung at no CPU with CHOLMOD loaded, and a warning's frame is one deeper
    under their trampolines. Writes ``<out>/<module>-fresh.txt``."""
    mdir = work / "mutants"
    if not names:
        names = [m.group(1) for m in re.finditer(r"(?m)^\s*(\S+): survived$", subprocess.run(
            ["mutmut", "results"], cwd=work, capture_output=True, text=True,
            check=False).stdout)]
    src = (mdir / MODULES[module][0]).read_text()
    dotted = MODULES[module][0].removeprefix("src/").removesuffix(".py").replace("/", ".")
    found = [f"{dotted}.{m.group(1)}" for m in re.finditer(
        r"(?m)^def ((?:x_\w+|xǁ\w+ǁ\w+)__mutmut_\d+)\(", src)]
    todo = [n for n in found if any(fnmatch.fnmatch(n, p) for p in names)]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "MPLBACKEND": "Agg", "PYTHONPATH": f"{mdir / 'src'}{os.pathsep}{mdir}"}
    if module in COMPILED:
        env["NUMBA_DISABLE_JIT"] = "1"
    sel = [t for t in (tests or MODULES[module][1])]
    counts: dict[str, int] = {}
    lines = []
    for name in todo:
        try:
            r = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p",
                                "no:cacheprovider", *sel], cwd=mdir,
                               env={**env, "MUTANT_UNDER_TEST": name}, capture_output=True,
                               text=True, timeout=600, check=False)
            status = {0: "survived", 5: "no tests"}.get(r.returncode, "killed")
        except subprocess.TimeoutExpired:
            status = "timeout"
        counts[status] = counts.get(status, 0) + 1
        lines.append(f"{name}: {status}")
    (out / f"{module}-fresh.txt").write_text("\n".join(lines) + "\n")
    return counts


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--modules", default=",".join(m for m in MODULES if m != "irregularity"))
    ap.add_argument("--source", type=Path, default=ROOT)
    ap.add_argument("--out", type=Path, default=Path("mutation-results"))
    ap.add_argument("--work", type=Path, default=Path("/tmp/ttbs-mutation"))
    ap.add_argument("--before", action="store_true")
    ap.add_argument("--functions", default=None,
                    help="mutant-name patterns (comma-separated) instead of FUNCTIONS")
    ap.add_argument("--tests", default=None,
                    help="test selection (comma-separated paths) instead of the module's")
    ap.add_argument("--fresh", action="store_true",
                    help="re-run the survivors (or --functions) of the finished run in --work, "
                         "each in a fresh process (rerun_fresh)")
    args = ap.parse_args()
    if shutil.which("mutmut") is None:
        sys.exit("mutmut is not installed: python -m pip install mutmut")
    args.out.mkdir(parents=True, exist_ok=True)
    print(f"{'module':<14}{'mutants':>8}{'killed':>8}{'timeout':>8}{'survived':>9}"
          f"{'no tests':>9}{'kill rate':>10}{'wall (s)':>10}")
    for module in args.modules.split(","):
        work = args.work / module
        if args.fresh:
            c = rerun_fresh(work, module, args.out, args.functions.split(",") if args.functions
                            else [], args.tests.split(",") if args.tests else None)
            print(f"{module:<14}{sum(c.values()):>8}{c.get('killed', 0):>8}"
                  f"{c.get('timeout', 0):>8}{c.get('survived', 0):>9}{c.get('no tests', 0):>9}"
                  f"{'':>10}{'':>10}  (fresh processes)", flush=True)
            continue
        prepare(args.source.resolve(), work, module, args.before,
                args.tests.split(",") if args.tests else None)
        names = (args.functions.split(",") if args.functions else FUNCTIONS.get(module, []))
        wall = run(work, args.out / f"{module}.log", names, module in COMPILED)
        c = collect(work, module, args.out, names)
        total = sum(c.values())
        killed = c.get("killed", 0) + c.get("timeout", 0)
        rate = killed / total if total else float("nan")
        print(f"{module:<14}{total:>8}{c.get('killed', 0):>8}{c.get('timeout', 0):>8}"
              f"{c.get('survived', 0):>9}{c.get('no tests', 0):>9}{rate:>10.1%}{wall:>10.0f}",
              flush=True)


if __name__ == "__main__":
    main()
