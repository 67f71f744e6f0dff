"""Mutation testing of the Newmark module (slow, outside CI: ``pytest -m slow``).

Runs ``benchmarks/mutation.py`` on ``ttbs.integrate.newmark`` with its targeted test selection
(mutmut must be installed: ``python -m pip install mutmut``; one core, about two minutes) and
checks the result recorded in ``docs/verification.md``: every mutant killed but the ones
explained there as equivalent.
"""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
# equivalent mutants of newmark.py (docs/verification.md): integrate_linear's n = M.shape[1]
# (M is square), and the sparse solve of the initial acceleration taken for n = 1 too; the
# predictors' shortcuts for a coefficient of exactly 1 or 0 (``c == 2.0``, ``c != 1.0``: the
# general ``out -= c * x`` then does the same)
EQUIVALENT = ({f"ttbs.integrate.newmark.x_integrate_linear__mutmut_{i}" for i in (5, 20, 29)}
              | {f"ttbs.integrate.newmark.xǁNewmarkǁpredictors__mutmut_{i}" for i in (25, 29)})


@pytest.mark.slow
def test_newmark_mutants_are_killed(tmp_path) -> None:
    if shutil.which("mutmut") is None:
        pytest.skip("mutmut is not installed")
    out = tmp_path / "results"
    subprocess.run([sys.executable, str(ROOT / "benchmarks" / "mutation.py"), "--modules",
                    "newmark", "--out", str(out), "--work", str(tmp_path / "work")],
                   check=True, cwd=tmp_path)
    status = dict(re.findall(r"^\s*(\S+): (.+)$", (out / "newmark.txt").read_text(), re.M))
    assert len(status) > 100
    survived = {k for k, v in status.items() if v not in ("killed", "timeout")}
    assert survived <= EQUIVALENT, sorted(survived - EQUIVALENT)
