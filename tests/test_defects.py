"""Every defect of issue 12's list, each in a test named after it, and then its class: a case
that does not validate exits 2 with one line naming the key and the rule, never a traceback.
"""

import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

import ttbs
from tests.cli_small import SMALL as _SMALL
from tests.cli_small import run_cli
from ttbs.case import Case, load_case
from ttbs.errors import CaseError

SMALL = _SMALL


_run = run_cli


def _refused(case_file, sets: list[str], message: str) -> None:
    args = ["run", str(case_file), "--quiet"]
    for s in sets:
        args += ["--set", s]
    code, out = _run(args)
    assert (code, out) == (2, f"error: {message}\n")


TOO_LONG = ("the run lasts {}: {} steps of solver.dt = 0.001 s, at most 1e+08; a shorter run "
            "(solver.t_end, train.head, solver.after) or a larger solver.dt")

# ------------------------------------------------------------------ tracebacks


@pytest.mark.parametrize(("setting", "message"), [
    ("solver.t_end=1e30", "solver.t_end: 1e+30 is beyond the range of ttbs (magnitudes up to "
                          "1e+15)"),
    ("solver.t_end=1e12", "solver.t_end: " + TOO_LONG.format("1e+12 s", "1e+15")),
    ("train.speed_kmh=1e-30", "train.speed_kmh: " + TOO_LONG.format("3.96e+31 s", "3.96e+34")),
    ("train.head=-1e9", "train.head: " + TOO_LONG.format("1.44e+07 s", "1.44e+10")),
    ("bridge.spans=[1e12]", "train.speed_kmh: " + TOO_LONG.format("1.44e+10 s", "1.44e+13")),
    ("bridge.elements_per_span=1e12", "bridge.elements_per_span: input should be an integer "
                                      "(got 1000000000000.0)"),
    ("bridge.elements_per_span=1000000000000", "bridge.elements_per_span: input should be less "
                                               "than or equal to 100000 (got 1000000000000)"),
    ("bridge.EI=1e308", "bridge.EI: 1e+308 is beyond the range of ttbs (magnitudes up to "
                        "1e+15)"),
])
def test_traceback_for_huge_or_tiny_numbers(case_file, setting, message) -> None:
    _refused(case_file, [setting], message)


def test_traceback_for_huge_elements_per_bay(case_file) -> None:
    _refused(case_file, ["track={model = 'layered', elements_per_bay = 1e12}"],
             "track.elements_per_bay: input should be an integer (got 1000000000000.0)")
    _refused(case_file, ["track={model = 'layered', sleeper_spacing = 1e-6}"],
             "track.sleeper_spacing: the model would have about 4.9e+08 DOFs, at most 5e+06: "
             "fewer elements (or shorter approaches)")


def test_traceback_for_a_psd_band_holding_no_wavenumber(case_file) -> None:
    _refused(case_file, ["irregularity={model='psd', spectrum='german-low', "
                         "wavelengths=[1.0, 1.0001]}"],
             "irregularity.wavelengths: [1, 1.0001] m: the wavelength band holds no wavenumber "
             "of the grid (spacing 2 pi / period over 20 m of track): a wider band")


def test_hang_for_a_psd_band_of_micrometres(case_file) -> None:
    _refused(case_file, ["irregularity={model='psd', spectrum='german-low', "
                         "wavelengths=[1e-6, 2e-6]}"],
             "irregularity.wavelengths: the shortest wavelength 1e-06 m is shorter than two "
             "steps of the train (2 v dt = 0.139 m): the wheels would sample it below its "
             "Nyquist rate; a longer one or a smaller solver.dt")


@pytest.mark.parametrize("speeds", ["nan:nan:1", "100:inf:10"])
def test_traceback_for_sweep_speeds_nan_or_inf(case_file, tmp_path, speeds) -> None:
    code, out = _run(["sweep", str(case_file), "--speeds-kmh", speeds, "-o", str(tmp_path)])
    assert (code, out) == (2, f"error: --speeds-kmh: '{speeds}': START, STOP and STEP must be "
                              "finite numbers\n")


def test_traceback_for_a_bad_scheduler(case_file, tmp_path) -> None:
    code, out = _run(["sweep", str(case_file), "--speeds-kmh", "100:100:1", "--scheduler",
                      "nonsense", "-o", str(tmp_path / "sw")])
    assert (code, out) == (2, "error: --scheduler: cannot connect to 'nonsense': missing port "
                              "number in address 'nonsense' (an address like "
                              "tcp://10.0.0.5:8786)\n")


def test_traceback_for_ttbs_plot_on_a_foreign_netcdf_file(tmp_path) -> None:
    foreign = tmp_path / "foreign.nc"
    xr.Dataset({"displacement": (("station", "time"), np.zeros((2, 3))),
                "contact_force": (("axle", "time"), np.zeros((1, 3)))},
               coords={"time": [0.0, 1.0, 2.0]}).to_netcdf(foreign)
    code, out = _run(["plot", str(foreign)])
    assert (code, out) == (2, f"error: {foreign}: not a ttbs result file (variable "
                              "'displacement' has the dimensions ('station', 'time'), not "
                              "('probe', 'time'))\n")


# ------------------------------------------------------------------ no limits


def test_no_limit_on_vehicle_count(case_file) -> None:
    _refused(case_file, ["train.vehicles[0].count=9223372036854775807"],
             "train.vehicles[0].count: 9.22e+18 is beyond the range of ttbs (magnitudes up to "
             "1e+15)")
    _refused(case_file, ["train.vehicles[0].count=1001"],
             "train.vehicles[0].count: input should be less than or equal to 1000 (got 1001)")


def test_no_limit_on_steps(case_file) -> None:
    _refused(case_file, ["solver.t_end=2e5"], "solver.t_end: " + TOO_LONG.format("2e+05 s",
                                                                                  "2e+08"))


def test_tiny_tol_with_huge_max_iter_hangs(case_file) -> None:
    _refused(case_file, ["solver.tol=1e-300"], "solver.tol: 1e-300 is below 1e-14, where the "
             "relative change of the interface motion is lost in double-precision round-off")
    _refused(case_file, ["solver.max_iter=1000000000"], "solver.max_iter: input should be less "
             "than or equal to 1000 (got 1000000000)")


# ------------------------------------------------------------------ meaningless runs


def test_meaningless_run_speed_1e5_gives_one_step(case_file) -> None:
    _refused(case_file, ["train.speed_kmh=1e5"],
             "train.speed_kmh: the run lasts 0.000396 s, 0.396 steps of solver.dt = 0.001 s, "
             "fewer than 10: the train passes within a few steps; lower solver.dt (or the "
             "speed)")


def test_meaningless_run_dt_longer_than_t_end(case_file) -> None:
    _refused(case_file, ["solver.dt=10", "solver.t_end=0.01"],
             "solver.dt: 10 s is longer than the run (solver.t_end = 0.01 s)")


def test_meaningless_run_harmonic_wavelength_1e_30(case_file) -> None:
    _refused(case_file, ["irregularity={model='harmonic', amplitude=1e-3, wavelength=1e-30}"],
             "irregularity.wavelength: 1e-30 m is shorter than two steps of the train (2 v dt "
             "= 0.139 m): the wheels would sample it below its Nyquist rate; a longer "
             "wavelength or a smaller solver.dt")


# ------------------------------------------------------------------ wrong types


@pytest.mark.parametrize(("setting", "message"), [
    ("train.speed_kmh=true", "train.speed_kmh: input should be a number (got True)"),
    ("solver.dt=true", "solver.dt: input should be a number or 'auto' (got True)"),
    ('solver.dt="1e-3"', "solver.dt: input should be a number or 'auto' (got '1e-3')"),
    ('bridge.EI="1e10"', "bridge.EI: input should be a number or an array (got '1e10')"),
    ('bridge.continuous="yes"', "bridge.continuous: input should be true or false (got 'yes')"),
    ("bridge.continuous=1", "bridge.continuous: input should be true or false (got 1)"),
    ("name=3", "name: input should be a string (got 3)"),
    ("name=[1]", "name: input should be a string (got [1])"),
    ("bridge.spans=[10.0, true]", "bridge.spans[1]: input should be a number (got True)"),
    ("train.vehicles[0].count=2.0", "train.vehicles[0].count: input should be an integer "
                                    "(got 2.0)"),
])
def test_wrong_types_accepted(case_file, setting, message) -> None:
    _refused(case_file, [setting], message)


def _float_fields(model: type) -> list[str]:
    out = []
    for name, f in model.model_fields.items():
        ann = f.annotation
        if ann is float or str(ann) in ("float | None", "typing.Optional[float]"):
            out.append(name)
    return out


def test_wrong_types_accepted_class_every_number_key() -> None:
    """The class: `true` and a quoted number are refused by every number key of the small
    case's tables, with the same rule."""
    case = load_case(tomllib_loads(SMALL))
    tables = {"train": case.train, "bridge": case.bridge, "solver": case.solver,
              "contact": case.contact}
    checked = 0
    for table, model in tables.items():
        for key in _float_fields(type(model)):
            for bad, shown in ((True, "True"), ("1e-3", "'1e-3'")):
                with pytest.raises(CaseError) as info:
                    case.with_updates({f"{table}.{key}": bad})
                assert str(info.value) == f"{table}.{key}: input should be a number (got {shown})"
                checked += 1
    assert checked >= 20


def tomllib_loads(text: str) -> dict:
    import tomllib

    return tomllib.loads(text)


# ------------------------------------------------------------------ smaller


def test_error_line_echoes_a_2_mb_value_whole(case_file) -> None:
    code, out = _run(["run", str(case_file), "--quiet", "--set",
                      "bridge.spans=['" + "x" * 2_000_000 + "']"])
    assert code == 2 and out.count("\n") == 1 and len(out) < 200
    assert out.startswith("error: bridge.spans[0]: input should be a number (got 'xxx")
    assert out.endswith("... (2000002 characters))\n")


def test_workers_0_silently_means_2(case_file, tmp_path) -> None:
    code, out = _run(["sweep", str(case_file), "--speeds-kmh", "100:100:1", "--workers", "0",
                      "-o", str(tmp_path)])
    assert code == 2 and out.startswith("error: --workers: 0: need 1 <= N <= ")


def test_compare_json_drops_an_error_key_when_a_uts_peak_is_zero() -> None:
    from ttbs.compare import relative_errors

    t = np.arange(4) * 1e-3
    ref = xr.Dataset({"displacement": (("probe", "time"), np.zeros((1, 4))),
                      "acceleration": (("probe", "time"), np.ones((1, 4))),
                      "contact_force": (("wheelset", "time"), np.ones((1, 4)))},
                     coords={"time": t})
    other = ref.copy(deep=True)
    other["displacement"][:] = 1e-3
    err = relative_errors(ref, other)
    assert err == {"displacement": None, "acceleration": 0.0, "contact_force": 0.0,
                   "body_acceleration": None, "acceleration_en": None}
    assert relative_errors(ref, ref)["displacement"] == 0.0


def test_numpy_overflow_warnings_before_an_error(case_file) -> None:
    r = subprocess.run([sys.executable, "-m", "ttbs.cli", "run", str(case_file), "--quiet",
                        "--set", "bridge.EI=1e15", "--set", "bridge.spans=[1e-3]",
                        "--set", "solver.t_end=0.05"], capture_output=True, text=True,
                       timeout=120)
    numpy_lines = [ln for ln in r.stderr.splitlines()
                   if "overflow" in ln or "invalid value" in ln or "RuntimeWarning" in ln]
    assert numpy_lines == [] and "Traceback" not in r.stderr
    assert r.returncode in (0, 1, 2)


def test_case_api_refuses_the_same(case_file) -> None:
    """The API gives the same errors as the command line (``ttbs.simulate``)."""
    case = Case(tomllib_loads(SMALL))
    with pytest.raises(CaseError, match=r"^train\.speed_kmh: the run lasts 0\.000396 s"):
        ttbs.simulate(case.with_updates({"train.speed_kmh": 1e5}))
