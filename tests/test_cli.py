"""The command line: exit codes and one-line messages for bad input; run, plot, cases."""

import subprocess
import sys

import pytest

from tests.cli_small import SMALL as _SMALL
from tests.cli_small import run_cli

SMALL = _SMALL


_run = run_cli


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (("EI = 1e10", "EJ = 1e10"),
         "error: bridge.EJ: unknown key of bridge model 'beam' (did you mean 'EI'?)"),
        (("load = 1e5", "load = -1e5"),
         "error: train.vehicles[0].axles[0].load: input should be greater than 0 "
         "(got -100000.0)"),
        (("dt = 1e-3", "dt = 1e-3\n[output]\nprobes = [{name = 'p', x = 12.0}]"),
         "error: output.probes[0].x: 12.0 m is off the bridge (0 .. 10 m)"),
    ],
)
def test_bad_case_exits_2_with_one_line(tmp_path, edit, message) -> None:
    p = tmp_path / "bad.toml"
    p.write_text(SMALL.replace(*edit))
    code, out = _run(["run", str(p), "--quiet"])
    assert code == 2
    assert out.strip() == message


def test_toml_syntax_error(tmp_path) -> None:
    p = tmp_path / "broken.toml"
    p.write_text(SMALL.replace("spans = [10.0]", "spans = [10.0"))
    code, out = _run(["run", str(p)])
    assert code == 2
    assert out.startswith(f"error: {p}: TOML syntax error:") and out.count("\n") == 1


def test_missing_case_file(tmp_path) -> None:
    code, out = _run(["run", str(tmp_path / "nope.toml")])
    assert (code, out.strip()) == (2, f"error: {tmp_path / 'nope.toml'}: case file not found")


def test_malformed_set(case_file) -> None:
    code, out = _run(["run", str(case_file), "--set", "train.speed_kmh"])
    assert code == 2
    assert out.strip() == ("error: --set: 'train.speed_kmh': expected KEY=VALUE, for example "
                           "train.speed_kmh=250")
    code, out = _run(["run", str(case_file), "--set", "train.sped=3"])
    assert (code, out.strip()) == (2, "error: train.sped: unknown key (did you mean 'speed'?)")


def test_no_traceback_from_a_real_process(tmp_path) -> None:
    p = tmp_path / "bad.toml"
    p.write_text(SMALL.replace("mass = 1e4", "mass = -1e4"))
    r = subprocess.run([sys.executable, "-m", "ttbs.cli", "run", str(p)], capture_output=True,
                       text=True)
    assert r.returncode == 2
    assert r.stderr == "error: bridge.mass: input should be greater than 0 (got -10000.0)\n"
    assert "Traceback" not in r.stdout + r.stderr


def test_run_writes_netcdf_and_plot(case_file, tmp_path) -> None:
    out = tmp_path / "r.nc"
    code, text = _run(["run", str(case_file), "--set", "train.speed_kmh=100", "-o", str(out),
                       "--quiet"])
    assert code == 0, text
    import xarray as xr

    with xr.open_dataset(out) as ds:
        assert ds.attrs["speed"] == pytest.approx(100 / 3.6)
        assert "speed_kmh = 100" in ds.attrs["case"]
        peak = float(ds["displacement_min"].values[0])
    assert f"{peak * 1e3:.4f}" in text  # the printed table shows the same peak
    png = tmp_path / "r.png"
    code, text = _run(["plot", str(out), "-o", str(png)])
    assert code == 0 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cases_and_show_case() -> None:
    code, out = _run(["cases"])
    names = [line.split()[0] for line in out.splitlines()]
    assert code == 0 and names == sorted(names)
    assert {"default", "hslm-a1-girders", "viaduct-10x32", "cable-stayed"} <= set(names)
    code, out = _run(["show-case", "default"])
    assert code == 0 and 'name = "default"' in out
    code, out = _run(["show-case", "nope"])
    assert code == 2 and out.startswith("error: case: no embedded case 'nope'")


def test_plot_of_a_file_that_is_not_a_result(tmp_path) -> None:
    bad = tmp_path / "bad.nc"
    bad.write_text("not netcdf")
    code, out = _run(["plot", str(bad)])
    assert code == 2 and out.startswith(f"error: {bad}: not a NetCDF file")


def test_unwritable_output_is_refused_before_the_run(case_file) -> None:
    code, out = _run(["run", str(case_file), "-o", "/proc/x.nc", "--quiet"])
    assert (code, out) == (2, "error: /proc/x.nc: is in the system folder /proc: not a place for "
                           "a result file\n")
    assert "min disp" not in out  # refused before the run, not after it


@pytest.mark.parametrize(("setting", "message"), [
    ("bridge.EI=inf", "error: bridge.EI: input should be a finite number (got inf)"),
    ("train.head=1e4", "error: train.head: the train starts past the end of the structure "
                       "(x = 10 m): nothing to simulate"),
    ("irregularity.model=[1]", "error: irregularity.model: unknown model [1]; choose one of "
                               "file, harmonic, none, psd"),
])
def test_more_bad_values(case_file, setting, message) -> None:
    code, out = _run(["run", str(case_file), "--set", setting, "--quiet"])
    assert (code, out.strip()) == (2, message)


def test_run_says_what_the_track_window_did_and_whose_contact_force_it_prints(tmp_path) -> None:
    """A 3D run: the contact forces are a wheel's; the window's line gives its moves and its
    largest system, the result's attributes ``window_moves`` and ``n_dof_window``."""
    import xarray as xr

    p = tmp_path / "w.toml"
    p.write_text("""
[train]
speed_kmh = 300.0
vehicles = [{ type = "ice3-coach" }]
[track]
model = "layered3d"
approach = [60.0, 60.0]
window = { ahead = 15.0, behind = 5.0, shift = 10.0 }
[bridge]
model = "girder3d"
spans = [32.0]
mass_includes_track = false
section = { E = 3.45e10, G = 1.44e10, A = 8.89, Iy = 10.95, Iz = 95.0, J = 24.0, mass = 33900.0 }
[solver]
t_end = 0.9
""")
    out_nc = tmp_path / "w.nc"
    code, out = _run(["run", str(p), "-o", str(out_nc)])
    assert code == 0, out
    with xr.open_dataset(out_nc) as ds:
        moves, n_win, n = (int(ds.attrs[k]) for k in ("window_moves", "n_dof_window", "n_dof"))
    assert moves > 1 and n_win < n
    assert (f"track window: 5 m behind the train to 15-25 m ahead, moved {moves} times, at most "
            f"{n_win} of the model's {n} DOFs") in out.splitlines()
    assert any(ln.startswith("contact force of a wheel (kN): min ") and
               ln.endswith(", over 4 wheelsets") for ln in out.splitlines())


def test_run_says_so_when_no_wheelset_reached_the_assessment_window() -> None:
    """A run too short for the train to reach the bridge: no 'min nan ... max nan' line."""
    code, out = _run(["run", "default", "--set", "solver.t_end=0.05"])
    assert code == 0, out
    assert ("contact force: no wheelset was in the assessment window (x = 20 .. 136 m) during "
            "the run; a longer run (solver.t_end) or another output.assessment"
            ) in out.splitlines()
    assert "nan" not in out.split("check ")[0]
