"""Checkpoint and resume: a run killed at a random moment and resumed from its last checkpoint
gives the results of the run that was never interrupted."""

import os
import random
import signal
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest

import ttbs
from tests.cli_small import run_cli
from ttbs.results import read_netcdf

VARIABLES = ("displacement", "velocity", "acceleration", "contact_force", "body_acceleration")


def _case(method: str) -> ttbs.Case:
    # 40,000 steps: about 2 s of stepping, so that the kill (within 0.5 s after the first
    # checkpoint, which comes 0.25 s into the stepping) lands inside the run
    return ttbs.load_case("default").with_updates({"solver.t_end": 2.0, "solver.dt": 5e-5,
                                                   "solver.method": method})


@pytest.mark.parametrize("method", ["uts", "mts"])
def test_sigkill_then_resume_gives_the_uninterrupted_run(tmp_path, method) -> None:
    """``ttbs run --checkpoint-every 0.25`` killed by SIGKILL at a random moment after its first
    checkpoint, then ``ttbs run --resume``: every history equals the uninterrupted run's to
    1e-12 of its peak (measured: identical, the state and the contacts' Green cache are
    restored whole)."""
    case_file = tmp_path / "case.toml"
    case_file.write_text(_case(method).to_toml())
    out = tmp_path / "out.nc"
    ckpt = tmp_path / "out.nc.ckpt"
    cmd = [sys.executable, "-m", "ttbs.cli", "run", str(case_file), "-o", str(out), "--quiet"]
    proc = subprocess.Popen([*cmd, "--checkpoint-every", "0.25"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, env={**os.environ, "PYTHONHASHSEED": "0"})
    seed = random.randrange(10**6)
    try:
        t0 = time.monotonic()
        while not ckpt.exists():
            assert proc.poll() is None, "the run ended before its first checkpoint"
            assert time.monotonic() - t0 < 120
            time.sleep(0.05)
        time.sleep(random.Random(seed).uniform(0.0, 0.5))
        assert proc.poll() is None, f"the run ended before the kill (seed {seed})"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert ckpt.exists() and not out.exists()
    done = subprocess.run([*cmd, "--resume"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert out.exists() and not ckpt.exists()  # the checkpoint is removed once the file is
    got = read_netcdf(out)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = ttbs.simulate(_case(method)).dataset
    for var in VARIABLES:
        a, b = ref[var].values, got[var].values
        assert np.abs(a - b).max() <= 1e-12 * np.abs(a).max(), (var, seed)


def test_resume_refuses_another_case(tmp_path) -> None:
    """A checkpoint of one case cannot continue another: exit 2 and one line."""
    from ttbs.integrate.base import Checkpoint

    out = tmp_path / "o.nc"
    Checkpoint(tmp_path / "o.nc.ckpt", 1.0, "another case").save({"next_unit": 1})
    code, text = run_cli(["run", "default", "--set", "solver.t_end=0.01", "-o", str(out),
                          "--resume"])
    assert code == 2
    assert text.strip().endswith("is the checkpoint of another case (or of other settings, "
                                 "or of another version of ttbs): run without --resume")


def test_resume_without_a_checkpoint(tmp_path) -> None:
    code, text = run_cli(["run", "default", "-o", str(tmp_path / "o.nc"), "--resume"])
    assert code == 2 and f"--resume: no checkpoint {tmp_path / 'o.nc.ckpt'}" in text
    code, text = run_cli(["run", "default", "--checkpoint-every", "1"])
    assert code == 2 and "--checkpoint-every: give -o OUTPUT" in text


def test_a_checkpoint_of_another_format_is_refused(tmp_path) -> None:
    """A checkpoint whose tag is the case alone (the format before the pickled recorder held
    the car bodies' rows) is refused like one of another case, naming the version, instead of
    an AttributeError inside the resumed run (a review found a sweep stuck on it)."""
    import pickle

    import ttbs
    from ttbs.errors import CaseError

    case = ttbs.load_case("default").with_updates({"solver.t_end": 0.01})
    path = tmp_path / "old.ckpt"
    with open(path, "wb") as f:
        pickle.dump({"next_unit": 1, "tag": case.to_toml()}, f)
    with pytest.raises(CaseError, match=r"--resume: .*old\.ckpt is the checkpoint of another "
                                        r"case \(or of other settings, or of another version "
                                        r"of ttbs\)"):
        ttbs.simulate(case, resume=path)


@pytest.mark.parametrize("content", [b"garbage\n", b"", b"\x80\x04K", b"\x80\x04\x95\x10"])
def test_a_damaged_checkpoint_is_one_line(tmp_path, content) -> None:
    """Bytes that are not a checkpoint (text, empty, a cut pickle) are refused as such, the
    key and the file named, exit 2: text made ``pickle`` raise a ValueError that passed as a
    traceback."""
    out = tmp_path / "g.nc"
    (tmp_path / "g.nc.ckpt").write_bytes(content)
    code, text = run_cli(["run", "default", "-o", str(out), "--resume", "--set",
                          "solver.t_end=0.01"])
    assert code == 2
    assert text.startswith(f"error: --resume: {tmp_path / 'g.nc.ckpt'}: not a readable "
                           "checkpoint (") and text.count("\n") == 1


def test_interrupt_in_finds_the_signal_behind_numbas_system_errors() -> None:
    """The chain numba's dispatcher leaves when a signal's handler raises as a kernel returns:
    ``SystemError`` caused by ``SystemError``... caused by the interrupt; a chain without one
    (or a loop of contexts) gives ``None``."""
    from ttbs.errors import Interrupted, interrupt_in

    stop = Interrupted(15)
    inner = SystemError("returned a result with an exception set")
    inner.__cause__ = stop
    outer = SystemError("returned a result with an exception set")
    outer.__cause__ = inner
    assert interrupt_in(outer) is stop
    plain = SystemError("other")
    plain.__context__ = ValueError("x")
    assert interrupt_in(plain) is None
    a, b = SystemError("a"), SystemError("b")
    a.__context__, b.__context__ = b, a
    assert interrupt_in(a) is None
