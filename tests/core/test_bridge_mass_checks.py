"""A read bridge with a massless DOF, or with no vertical mass, and no track mass taken off
(``mass_includes_track`` not set): not refused by the track-mass checks (whose messages would
blame the track), but by the eigen-solve, whose message names the mass matrix."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io as sio
import scipy.sparse as sp

from ttbs.case import MatricesBridge
from ttbs.errors import SolverError
from ttbs.model.bridges import bridge_substructure


def _files(folder, masses, kinds) -> None:  # noqa: ANN001
    n = len(masses)
    K = sp.diags([-np.ones(n - 1), 2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1]) * 1e6
    sio.mmwrite(folder / "K.mtx", sp.coo_matrix(K))
    sio.mmwrite(folder / "M.mtx", sp.coo_matrix(sp.diags(np.asarray(masses, dtype=float))))
    (folder / "dofs.csv").write_text("index,node,x,y,z,kind\n" + "".join(
        f"{i},{i},{float(i)},0,0,{k}\n" for i, k in enumerate(kinds)))


@pytest.mark.parametrize(("masses", "kinds"), [
    ([1.0, 1.0, 1.0, 0.0, 1.0, 1.0], ["uz"] * 6),      # one massless vertical DOF
    ([0.0, 0.0, 0.0, 0.0, 0.0, 1.0], ["uz"] * 5 + ["ux"]),  # no vertical mass at all
], ids=["massless-dof", "no-vertical-mass"])
def test_a_bridge_without_mass_somewhere_is_refused_by_the_eigen_solve(tmp_path, masses,
                                                                       kinds) -> None:
    """Nothing taken off (no lumped track, ``mass_includes_track`` false): the two track-mass
    checks (the bridge lighter than the track; a DOF left massless by taking the track off)
    do not apply, and the eigen-solve refuses the singular mass matrix with its message.
    Catches the checks run with nothing taken off (``off >= 0``)."""
    _files(tmp_path, masses, kinds)
    b = MatricesBridge(stiffness="K.mtx", mass="M.mtx", dofs="dofs.csv", deck=(0, 1))
    with pytest.raises(SolverError, match=r"^dense eigh failed \(.*\): is M positive "
                                          r"definite\?$"):
        bridge_substructure(b, 0.0, tmp_path, [])


def test_an_f_max_above_the_eigen_solvers_reach_is_a_case_error(tmp_path, monkeypatch) -> None:
    """A chain of 30 unit masses on 1e6 N/m springs (its highest mode under 320 Hz) with
    ``f_max = 1e4`` Hz, the dense fall-back limited to 20 DOFs (as it is to 2000 for real, so
    that a 30-DOF problem stands for a large one): the sparse solver's tries reach ``n - 2``
    modes without passing ``f_max``, and the refusal comes under ``bridge.f_max``, its
    message whole (the one of ``modes`` is tested in ``test_bridge_builders.py``)."""
    import ttbs.fem.eigen as eigen
    from ttbs.errors import CaseError

    monkeypatch.setattr(eigen, "DENSE_MAX", 10)
    monkeypatch.setattr(eigen, "DENSE_FALLBACK_MAX", 20)
    _files(tmp_path, [1.0] * 30, ["uz"] * 30)
    b = MatricesBridge(stiffness="K.mtx", mass="M.mtx", dofs="dofs.csv", deck=(0, 1),
                       f_max=1e4)
    with pytest.raises(CaseError) as exc:
        bridge_substructure(b, 0.0, tmp_path, [])
    assert (exc.value.key, exc.value.message) == (
        "bridge.f_max", "f_max = 10000 Hz is above the 28 lowest of 30 modes: lower it")
