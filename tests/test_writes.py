"""Writes that cannot destroy: what is at the output path, the order of file and peaks,
signals, stale temporary files, and a sweep that reuses only runs of its own case."""

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.cli_small import SMALL as _SMALL
from tests.cli_small import run_cli
from ttbs.errors import CaseError
from ttbs.results import TMP_SUFFIX, check_target, read_netcdf, remove_stale_temporaries

SMALL = _SMALL.replace("dt = 1e-3", "dt = 5e-4")


@pytest.fixture
def case_file(tmp_path: Path) -> Path:
    p = tmp_path / "small.toml"
    p.write_text(SMALL)
    return p


_run = run_cli


def _refused(case_file: Path, target: str, message: str) -> None:
    code, out = _run(["run", str(case_file), "-o", target, "--quiet"])
    assert (code, out) == (2, f"error: {message}\n")  # one line, and before the run


def test_result_write_refuses_a_fifo(case_file, tmp_path) -> None:
    fifo = tmp_path / "out.nc"
    os.mkfifo(fifo)
    _refused(case_file, str(fifo), f"{fifo}: exists and is a FIFO: only a regular file is "
             "replaced by a result; remove it or choose another name")
    assert Path(fifo).is_fifo()


def test_result_write_refuses_a_symlink(case_file, tmp_path) -> None:
    elsewhere = tmp_path / "kept.nc"
    elsewhere.write_bytes(b"keep me")
    link = tmp_path / "out.nc"
    link.symlink_to(elsewhere)
    _refused(case_file, str(link), f"{link}: exists and is a symbolic link: only a regular "
             "file is replaced by a result; remove it or choose another name")
    assert link.is_symlink() and elsewhere.read_bytes() == b"keep me"


def test_result_write_refuses_a_folder_and_a_read_only_file(case_file, tmp_path) -> None:
    folder = tmp_path / "out.nc"
    folder.mkdir()
    _refused(case_file, str(folder), f"{folder}: exists and is a folder: only a regular file "
             "is replaced by a result; remove it or choose another name")
    ro = tmp_path / "ro.nc"
    ro.write_bytes(b"old")
    ro.chmod(0o444)
    _refused(case_file, str(ro), f"{ro}: exists and is read-only: refusing to replace it; make "
             "it writable or choose another name")
    assert ro.read_bytes() == b"old"


def test_result_write_refuses_dev_null_and_devices() -> None:
    with pytest.raises(CaseError, match=r"^/dev/null: is in the system folder /dev"):
        check_target("/dev/null")
    with pytest.raises(CaseError, match=r"^/dev/full: is in the system folder /dev"):
        check_target("/dev/full")


def test_empty_output_path_is_refused(case_file) -> None:
    _refused(case_file, "", "-o: empty output path: give a file name, for example -o result.nc")


def test_bad_paths_give_one_line_not_a_usage_block(case_file, tmp_path) -> None:
    code, out = _run(["plot", str(tmp_path)])
    assert (code, out) == (2, f"error: {tmp_path}: is a folder, not a result file\n")
    code, out = _run(["run", str(case_file), "--bogus"])
    assert (code, out) == (2, "error: ttbs run: No such option '--bogus'. (see ttbs run --help)\n")


def _cli(*args: str, **kw):
    return subprocess.Popen([sys.executable, "-m", "ttbs.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def test_peaks_are_printed_after_the_file_is_whole(case_file, tmp_path) -> None:
    """``ttbs run ... | head -1``: the reader goes away after one line; the file is there."""
    out = tmp_path / "r.nc"
    p = _cli("run", str(case_file), "-o", str(out), "--quiet")
    first = p.stdout.readline()
    p.stdout.close()  # as `head -1` does
    err = p.stderr.read()
    code = p.wait(timeout=60)
    assert first.startswith("case 'small': uts")
    assert code in (0, 141) and "Traceback" not in err
    assert float(read_netcdf(out)["displacement_min"].values[0]) < 0


def test_full_stdout_is_one_line_and_keeps_the_file(case_file, tmp_path) -> None:
    out = tmp_path / "r.nc"
    with open("/dev/full", "w") as full:
        r = subprocess.run([sys.executable, "-m", "ttbs.cli", "run", str(case_file), "-o",
                            str(out), "--quiet"], stdout=full, stderr=subprocess.PIPE,
                           text=True, timeout=60)
    assert r.returncode == 1
    assert r.stderr == ("error: cannot print to standard output: No space left on device (any "
                        "result file is written already)\n")
    assert read_netcdf(out).attrs["method"] == "uts"


HOOK = """
import pathlib, sys, time
marker, stage = pathlib.Path(sys.argv[1]), sys.argv[2]
import xarray as xr
import ttbs.integrate.base as base

def wait():
    marker.write_text("ready")
    t0 = time.monotonic()
    while marker.exists() and time.monotonic() - t0 < 60:
        time.sleep(0.02)

if stage == "stepping":  # the marker once the compiled steps are under way; no wait
    import ttbs.integrate.stepper as stepper
    orig_steps = stepper.Stepper.run_steps
    def run_steps(self, *a, **k):
        if not marker.exists():
            marker.write_text("stepping")
        return orig_steps(self, *a, **k)
    stepper.Stepper.run_steps = run_steps
elif stage == "write":
    orig = xr.Dataset.to_netcdf
    def to_netcdf(self, path, *a, **k):
        orig(self, path, *a, **k)
        wait()
    xr.Dataset.to_netcdf = to_netcdf
else:
    orig_run = base.run
    def run(*a, **k):
        wait()
        return orig_run(*a, **k)
    base.run = run
from ttbs.cli import main
sys.argv = ["ttbs", *sys.argv[3:]]
main()
"""


def _hooked(tmp_path: Path, stage: str, *args: str) -> tuple[subprocess.Popen, Path]:
    marker = tmp_path / "marker"
    p = subprocess.Popen([sys.executable, "-c", HOOK, str(marker), stage, *args],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while not marker.exists():
        assert p.poll() is None, p.stderr.read()
        assert time.monotonic() - t0 < 60
        time.sleep(0.02)
    return p, marker


def _temporaries(folder: Path) -> list[str]:
    return [q.name for q in folder.iterdir() if q.name.endswith(TMP_SUFFIX)]


@pytest.mark.parametrize(("sig", "code", "name"), [(signal.SIGINT, 130, "SIGINT"),
                                                   (signal.SIGTERM, 143, "SIGTERM")])
def test_signal_during_the_run_ends_it_cleanly(case_file, tmp_path, sig, code, name) -> None:
    out = tmp_path / "r.nc"
    p, marker = _hooked(tmp_path, "run", "run", str(case_file), "-o", str(out), "--quiet")
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert (p.returncode, err) == (code, f"interrupted by {name}: stopped, no partial result "
                                         "file left\n")
    assert not out.exists() and _temporaries(tmp_path) == []


@pytest.mark.parametrize(("sig", "code", "name"), [(signal.SIGINT, 130, "SIGINT"),
                                                   (signal.SIGTERM, 143, "SIGTERM")])
def test_signal_during_the_compiled_steps_ends_the_run_cleanly(tmp_path, sig, code,
                                                               name) -> None:
    """A signal that arrives while a compiled kernel runs is acted on as it returns, inside
    numba's dispatcher, which reported it as a ``SystemError`` (a traceback and exit 1, the
    signal its cause): the same one line and exit code as anywhere else. The run spends most
    of its time in compiled steps (the default case: 50 us a step, 64 steps a call), so a
    signal 0.3 s into them lands there (before the fix, four of five such signals by hand gave
    the traceback, and 4 of the 6 cases of this test, run three times, failed)."""
    out = tmp_path / "r.nc"
    p, marker = _hooked(tmp_path, "stepping", "run", "default", "-o", str(out), "--quiet")
    time.sleep(0.3)
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert (p.returncode, err) == (code, f"interrupted by {name}: stopped, no partial result "
                                         "file left\n")
    assert not out.exists() and _temporaries(tmp_path) == []


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130)])
def test_signal_during_the_write_leaves_the_old_file_and_no_temporary(case_file, tmp_path, sig,
                                                                      code) -> None:
    out = tmp_path / "r.nc"
    out.write_bytes(b"old result")
    p, marker = _hooked(tmp_path, "write", "run", str(case_file), "-o", str(out), "--quiet")
    assert len(_temporaries(tmp_path)) == 1  # the write is under way
    p.send_signal(sig)
    time.sleep(0.2)
    marker.unlink()  # let the write finish: the signal is acted on after it
    _, err = p.communicate(timeout=60)
    assert p.returncode == code, err
    assert out.read_bytes() == b"old result"
    assert _temporaries(tmp_path) == []


def test_sigkill_during_the_write_keeps_the_old_file_and_the_next_run_cleans(case_file,
                                                                            tmp_path) -> None:
    out = tmp_path / "r.nc"
    out.write_bytes(b"old result")
    p, marker = _hooked(tmp_path, "write", "run", str(case_file), "-o", str(out), "--quiet")
    p.kill()
    p.communicate(timeout=60)
    assert out.read_bytes() == b"old result"  # no partial file under the final name
    stale = _temporaries(tmp_path)
    assert len(stale) == 1 and stale[0].startswith(f".r.nc.{p.pid}@")
    code, text = _run(["run", str(case_file), "-o", str(out), "--quiet"])
    assert code == 0, text
    assert _temporaries(tmp_path) == []  # the dead run's temporary is gone
    assert read_netcdf(out).attrs["method"] == "uts"


def test_stale_temporaries_of_live_runs_and_other_hosts_are_kept(tmp_path) -> None:
    host = socket.gethostname().replace("/", "_").replace(".", "_")
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    try:
        names = {
            "live": f".r.nc.{live.pid}@{host}.aa{TMP_SUFFIX}",
            "dead": f".r.nc.{dead.pid}@{host}.bb{TMP_SUFFIX}",
            "other-host": f".r.nc.{dead.pid}@elsewhere.cc{TMP_SUFFIX}",
            "other-target": f".s.nc.{dead.pid}@{host}.dd{TMP_SUFFIX}",
        }
        for n in names.values():
            (tmp_path / n).write_bytes(b"x")
        removed = remove_stale_temporaries(tmp_path / "r.nc")
    finally:
        live.kill()
        live.wait()
    assert [q.name for q in removed] == [names["dead"]]
    assert sorted(_temporaries(tmp_path)) == sorted(
        names[k] for k in ("live", "other-host", "other-target"))


def test_sweep_reuses_stale_results_only_of_the_same_case(tmp_path, case_file) -> None:
    """A stored run of another bridge.EI is run again, not read back; one of the same case
    is read back (the sweep then starts no cluster at all)."""
    import warnings

    import ttbs
    from ttbs.sweep import case_at, sweep

    out = tmp_path / "sweep"
    out.mkdir()
    f = out / "speed-100kmh.nc"
    old = ttbs.load_case(case_file)
    ttbs.simulate(case_at(old, 100.0)).to_netcdf(f)
    first = float(read_netcdf(f)["displacement_min"][0])
    stiffer = old.with_updates({"bridge.EI": 2e10})
    with pytest.warns(UserWarning, match=r"speed-100kmh.nc: made by another case \(or "
                      r"unreadable\): run again$"):
        rows = sweep(stiffer, [100.0], out, workers=1)
    second = read_netcdf(f)
    assert "EI = 20000000000.0" in second.attrs["case"]
    assert float(second["displacement_min"][0]) / first == pytest.approx(0.5, rel=0.05)
    assert rows[0]["displacement_min_mm"] == pytest.approx(
        1e3 * float(second["displacement_min"][0]), rel=1e-12)
    mtime = f.stat().st_mtime_ns
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the same case: read back, no warning
        again = sweep(stiffer, [100.0], out, workers=1)
    assert f.stat().st_mtime_ns == mtime
    nums = {k for k, v in rows[0].items() if isinstance(v, float)}
    assert {k: again[0][k] for k in nums} == pytest.approx({k: rows[0][k] for k in nums},
                                                           rel=1e-12, nan_ok=True)
    assert {k: v for k, v in again[0].items() if k not in nums} == {
        k: v for k, v in rows[0].items() if k not in nums}


def test_speeds_closer_than_6_digits_get_their_own_files() -> None:
    from ttbs.sweep import parse_speeds, result_name

    speeds = parse_speeds("100:100.0000002:0.0000001")
    assert speeds == [100.0, 100.0000001, 100.0000002]
    names = [result_name(v) for v in speeds]
    assert names == ["speed-100kmh.nc", "speed-100.0000001kmh.nc", "speed-100.0000002kmh.nc"]
    assert result_name(250.5) == "speed-250.5kmh.nc"  # as before for ordinary speeds


def test_error_inside_a_dask_worker_is_one_line(tmp_path, case_file) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(SMALL + "[irregularity]\nmodel = 'file'\npath = 'missing.csv'\n")
    r = subprocess.run([sys.executable, "-m", "ttbs.cli", "sweep", str(bad), "--speeds-kmh",
                        "100:100:1", "--workers", "1", "-o", str(tmp_path / "sw")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("error: irregularity.path: ")
    assert r.stderr.endswith("(at 100 km/h)\n")
