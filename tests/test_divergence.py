"""Divergence judged by growth against the run's own scales; suspicious input warned with the
reason; resources estimated before the run and refused with the estimate."""

import warnings

import pytest
from click.testing import CliRunner

import ttbs
from ttbs.case import load_case
from ttbs.cli import main
from ttbs.errors import CaseError, SolverError

SMALL = {
    "name": "small",
    "train": {"speed_kmh": 250.0, "vehicles": [
        {"type": "moving-force", "axles": [{"offset": 0.0, "load": 1e5}], "length": 1.0}]},
    "bridge": {"model": "beam", "spans": [10.0], "EI": 1e10, "mass": 1e4,
               "elements_per_span": 4},
    "solver": {"dt": 1e-3},
}


def _quiet(case):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ttbs.simulate(case)


def test_diverged_run_beta_1e_9_exits_0() -> None:
    """A conditionally stable Newmark step far beyond its limit: stopped with the time, the
    subsystem and what to change, long before inf (the issue's run reached 1e195 m)."""
    case = load_case(SMALL).with_updates({"solver.beta": 1e-9})
    with pytest.raises(SolverError) as info:
        _quiet(case)
    msg = str(info.value)
    assert msg.startswith("the solution diverged at t = ")
    assert "a displacement of the bridge reached " in msg
    assert "x the run's static scale (0.01 m): solver.beta = 1e-09 < gamma/2 is only " \
           "conditionally stable: use 0.25 or a much smaller solver.dt" in msg
    t = float(msg.split("t = ")[1].split(" s")[0])
    assert 0 < t < 0.05


def test_diverged_run_mts_rail_staggered_ratio_50_exits_0() -> None:
    case = load_case("viaduct-10x32").with_updates(
        {"solver.ratio": 50, "solver.partition": "rail", "solver.coupling": "staggered",
         "solver.t_end": 0.4})
    with pytest.raises(SolverError) as info:
        _quiet(case)
    msg = str(info.value)
    assert msg.startswith("the solution diverged at t = ")
    assert "x the largest static wheel load" in msg or "x the run's static scale" in msg
    assert "lower solver.ratio (now 50) or solver.dt (now 0.0001 s), or coupling = 'iterated'" \
        in msg


def test_diverged_run_exit_status_is_1_and_one_line(tmp_path) -> None:
    out = tmp_path / "r.nc"
    r = CliRunner().invoke(main, ["run", "--quiet", "-o", str(out), "--set", "solver.beta=1e-9",
                                  "--set", "name='x'", "--set", "train.preset='hslm-a1'",
                                  "--set", "bridge={model='beam', spans=[10.0], EI=1e10, "
                                           "mass=1e4, elements_per_span=4}",
                                  "--set", "track={model='none'}", "--set", "solver.dt=1e-3",
                                  "--set", "irregularity={model='none'}",
                                  "--set", "solver.t_end=0.2"])
    assert r.exit_code == 1
    lines = [ln for ln in r.output.splitlines() if not ln.startswith("warning: ")]
    assert len(lines) == 1 and lines[0].startswith("solver failed: the solution diverged at t")
    assert not out.exists()  # nothing written for a diverged run


def test_diverged_run_contact_stiffness_1e30_is_refused() -> None:
    raw = load_case(SMALL).raw
    raw["train"]["vehicles"] = [{"type": "sprung-mass", "mass": 1e4, "stiffness": 1e6,
                                 "wheel_mass": 500.0, "length": 5.0}]
    raw["contact"] = {"stiffness": 1e30}
    with pytest.raises(CaseError, match=r"^contact\.stiffness: 1e\+30 is beyond the range of "
                                        r"ttbs \(magnitudes up to 1e\+15\)$"):
        load_case(raw)


def test_a_healthy_run_is_not_judged_diverged() -> None:
    result = _quiet(SMALL)
    assert result.dataset.attrs["n_steps"] == 144


# ------------------------------------------------------------------ suspicious input


def _warnings_of(case) -> list[str]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ttbs.simulate(case)
    return [str(w.message) for w in caught]


def test_warning_for_a_step_longer_than_a_tenth_of_the_shortest_period() -> None:
    msgs = _warnings_of(SMALL)
    assert ("solver.dt = 0.001 s is longer than a tenth of the shortest period of interest "
            "(0.00695 s at 144 Hz, the bridge band max(30 Hz, 1.5 f1, f3) of EN 1991-2): the "
            "response there is not resolved; lower solver.dt (or 'auto')") in msgs
    assert not [m for m in _warnings_of(load_case(SMALL).with_updates({"solver.dt": 5e-4}))
                if "shortest period" in m]


def test_warning_for_an_ill_conditioned_step() -> None:
    """A 20 m beam of 2,000 elements (1 cm): its rotations' stiffness over their inertia,
    ``(8 EI / h) beta dt^2 / (8 m h^3 / 420)`` = 1.17e17 dt^2 (the Hermite element's diagonal
    entries), is 1.2e13 at dt = 1e-2 (a warning) and 1.2e11 at 1e-3 (none). The warning
    alone is asked for: the system is built, not run (``checks.suspicious_input``). It would
    catch the ratio inverted, ``dt`` not squared, the bound's comparison reversed."""
    from ttbs.checks import _conditioning_warnings
    from ttbs.model.system import build_system

    def msgs(dt: float) -> list[str]:
        case = load_case({
            "train": {"speed": 80.0, "head": 0.0, "vehicles": [
                {"type": "moving-force", "axles": [{"offset": 0.0, "load": 1e5}],
                 "length": 1.0}]},
            "bridge": {"model": "beam", "spans": [20.0], "EI": 3.777e11, "mass": 33900.0,
                       "elements_per_span": 2000},
            "solver": {"method": "uts", "dt": dt, "t_end": 0.3}})
        return _conditioning_warnings(build_system(case))

    assert msgs(1e-2) == [
        "the step's effective matrix is ill-conditioned: a DOF's stiffness is 1.2e+13 times "
        "its inertia M / (beta dt^2) at the step of 0.01 s (at most 1e+12: elements of "
        "millimetres?); each solve's rounding grows with that ratio and accumulates over the "
        "run (a 20 m beam of 1 mm elements under 1e-4 s: 7 % of the peak); coarsen the mesh "
        "or lower solver.dt"]
    assert msgs(1e-3) == []


def test_the_conditioning_warning_at_its_edges() -> None:
    """The bound itself (a ratio of exactly 1e12: no warning; the next float above: one), a DOF
    without mass (its stiffness over no inertia is not counted: no warning for a massless
    DOF), MTS's coarse step (``ratio x dt``: the same matrices warn under MTS at ratio 10 and
    not under UTS, and the message names ``solver.ratio``) and the damping's share ``a1 C_ii``
    (``gamma dt C_ii / M_ii``). A stand-in system of three DOFs (``beta dt^2 = 1``); it would
    catch ``<`` for ``<=``, the massless DOFs counted, the coarse step not taken, the damping
    left out or weighted wrong."""
    from types import SimpleNamespace

    import numpy as np
    import scipy.sparse as sp

    from ttbs.checks import _conditioning_warnings

    def system(k0: float, method: str = "uts", ratio: int = 1, dt: float = 2.0,
               c0: float = 0.0) -> object:
        solver = SimpleNamespace(dt=dt, beta=0.25, gamma=0.5, method=method, ratio=ratio)
        K = sp.diags([k0, 5.0, 1e30])  # the last DOF has no mass
        C = sp.diags([c0, 0.0, 1e30])
        M = sp.diags([1.0, 1.0, 0.0])
        return SimpleNamespace(case=SimpleNamespace(solver=solver), K=K, C=C, M=M)

    assert _conditioning_warnings(system(1e12)) == []
    assert len(_conditioning_warnings(system(float(np.nextafter(1e12, 2e12))))) == 1
    assert _conditioning_warnings(system(1e13, dt=0.2)) == []  # beta dt^2 = 0.01: 1e11
    mts = _conditioning_warnings(system(1e13, "mts", 10, dt=0.2))  # 1e13
    assert len(mts) == 1 and mts[0].endswith("coarsen the mesh or lower solver.dt or "
                                             "solver.ratio")
    # the damping's share: gamma dt C_ii / M_ii = 0.5 * 2 * c0 (with K's 1e11 below the bound)
    assert _conditioning_warnings(system(1e11, c0=0.9e12)) == []
    assert len(_conditioning_warnings(system(1e11, c0=1.0e12))) == 1


def test_warning_for_a_probe_at_a_support_and_every_beyond_the_run() -> None:
    case = load_case(SMALL).with_updates({
        "solver.dt": 5e-4, "output.every": 1000,
        "output.probes": [{"name": "a", "x": 10.0}, {"name": "b", "x": 5.0}]})
    msgs = _warnings_of(case)
    assert msgs == [
        "output.every = 1000 is not less than the run's 288 steps: the time histories keep "
        "only t = 0 (the peaks are still taken at every step)",
        "output.probes[0].x: 10 m is at a support of the bridge: its vertical displacement is "
        "held at zero there"]


def test_warning_for_a_train_longer_than_the_approach_and_a_stiffness_orders_away() -> None:
    raw = load_case(SMALL).raw
    raw["train"]["vehicles"][0]["length"] = 8.0
    raw["track"] = {"model": "layered", "approach": [3.0, 3.0], "layers": [
        {"name": "pad", "k": 1.3e8, "c": 1.5e5, "mass": 251.0},
        {"name": "ballast", "k": 2.755e14, "c": 1.176e5, "mass": 1062.8},
        {"name": "subgrade", "k": 1.55e8, "c": 6.23e4}]}
    raw["solver"] = {"dt": 1e-4}
    raw.setdefault("output", {})["assessment"] = [0.0, 10.0]  # the window reaches the track end
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        from ttbs.checks import suspicious_input
        from ttbs.model.system import build_system

        msgs = suspicious_input(build_system(load_case(raw)))
    assert caught
    assert ("the train (8 m) is longer than track.approach[0] (3 m): its rear starts off the "
            "track, on rigid ground, and rolls over the track end (end effects in the contact "
            "forces), inside output.assessment; a longer approach, a train behind the track "
            "(train.head) or a window starting later") in msgs
    # with the default window (the track's ends kept out of the peaks) no such warning
    del raw["output"]["assessment"]
    from ttbs.checks import suspicious_input as check
    assert not any("longer than track.approach" in m
                   for m in check(build_system(load_case(raw))))
    assert ("track.layers[1].k: 2.755e+14 is more than 1e+06 times away from its neighbours (k "
            "1.3e+08, k 2.755e+14, k 1.55e+08): a typing error or a unit (kN for N, t for kg)?"
            ) in msgs


def test_warning_for_a_track_window_that_holds_the_whole_track() -> None:
    """The window's reach, behind + the train's axles + ahead + shift, against the track's
    length (approaches and bridge): 70 m of track, two axles 10 m apart, 30 + 10 + 20 + 10 m:
    the warning from that length on, none below it; axles spanning the track: its own
    message."""
    from ttbs.checks import _window_warnings, suspicious_input
    from ttbs.model.system import build_system

    raw = load_case(SMALL).raw
    raw["train"]["vehicles"] = [{"type": "moving-force", "length": 12.0, "axles": [
        {"offset": 1.0, "load": 1e5}, {"offset": 11.0, "load": 1e5}]}]
    raw["track"] = {"model": "layered", "approach": [30.0, 30.0],
                    "window": {"ahead": 20.0, "behind": 30.0, "shift": 10.0}}
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        msgs = suspicious_input(build_system(load_case(raw)))
    assert ("track.window is as long as the track: behind + the train's axles + ahead + shift "
            "= 70 m against the track's 70 m, so once the train is on it holds the whole "
            "track: it saves little and each of its moves rebuilds the system; leave "
            "track.window out, or make it shorter") in msgs
    raw["track"]["window"]["shift"] = 9.99
    assert _window_warnings(build_system(load_case(raw))) == []
    raw["train"]["vehicles"][0]["axles"][1]["offset"] = 71.0  # 70 m between the axles
    raw["train"]["vehicles"][0]["length"] = 72.0
    assert _window_warnings(build_system(load_case(raw))) == [
        "track.window: the train's axles span 70 m, the track 70 m, so once the train is on "
        "the window holds the whole track: it saves little and each of its moves rebuilds the "
        "system; leave track.window out"]
    del raw["track"]["window"]
    assert _window_warnings(build_system(load_case(raw))) == []
    raw["track"] = {"model": "none"}
    assert _window_warnings(build_system(load_case(raw))) == []
    # one axle: its span is 0 (30 + 0 + 30 + 9.5 m stays short of the 70 m, 10 m reaches it)
    raw = load_case(SMALL).raw
    raw["track"] = {"model": "layered", "approach": [30.0, 30.0],
                    "window": {"ahead": 30.0, "behind": 30.0, "shift": 9.5}}
    assert _window_warnings(build_system(load_case(raw))) == []
    raw["track"]["window"]["shift"] = 10.0
    assert len(_window_warnings(build_system(load_case(raw)))) == 1


def test_warning_for_a_coarse_step_past_the_sleeper_mode_on_the_rail_cut() -> None:
    """On the rail cut the sleepers are on the coarse side: their mode on the pad and ballast
    springs, sqrt((k_pad + k_ballast) / m_sleeper) / 2 pi = 202.3 Hz on the default track,
    bounds the coarse step as the bridge band does: DT = 5e-4 s is past 1 / (10 x 202.3 Hz)
    = 4.94e-4 s, 4e-4 s is not; the bridge cut has the sleepers on the fine side."""
    import math

    from ttbs.checks import _step_warnings
    from ttbs.model.system import build_system

    def msgs(ratio, partition="rail"):
        c = load_case("default").with_updates({"solver.method": "mts", "solver.ratio": ratio,
                                               "solver.partition": partition})
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return _step_warnings(build_system(c))

    t = load_case("default").track
    f = math.sqrt((t.layers[0].k + t.layers[1].k) / t.layers[0].mass) / (2 * math.pi)
    assert f"{f:.4g}" == "202.3"
    assert msgs(5) == [
        "the coarse step solver.ratio x solver.dt = 0.0005 s is longer than a tenth of the "
        "period at 202.3 Hz (the sleeper mode, on the coarse side of the rail cut): lower "
        "solver.ratio (or 'auto')"]
    assert msgs(4) == []
    assert msgs(5, "bridge") == []


def test_warnings_for_mts_options_the_coupling_does_not_use() -> None:
    """An option away from its default where the coupling ignores it is named; at their
    defaults, or where they apply, nothing (the show-case output gives every key)."""
    from ttbs.checks import _solver_option_warnings

    def case(**solver):
        raw = load_case(SMALL).raw
        raw["track"] = {"model": "layered", "approach": [5.0, 5.0]}  # MTS needs a track
        raw["solver"] = {**raw.get("solver", {}), "method": "mts", **solver}
        return load_case(raw)

    def msgs(**solver):
        return _solver_option_warnings(case(**solver))

    assert msgs(coupling="staggered", acceleration="aitken") == [
        "solver.acceleration = 'aitken' applies to coupling = 'iterated' only: it does nothing "
        "with 'staggered'"]
    assert msgs(coupling="iterated", acceleration="none", relaxation=0.5) == [
        "solver.relaxation = 0.5 applies to the iterated coupling with an acceleration "
        "(solver.acceleration) only: it does nothing here"]
    assert msgs(coupling="gc", predictor="linear", transfer="average") == [
        "solver.predictor = 'linear' does not apply to coupling = 'gc' (its interface is tied, "
        "not predicted): it does nothing",
        "solver.transfer = 'average' does not apply to coupling = 'gc' (its interface is tied, "
        "not predicted): it does nothing"]
    assert msgs(coupling="iterated", acceleration="iqn-ils", relaxation=0.5) == []
    assert msgs(coupling="staggered", predictor="linear", transfer="average") == []
    assert msgs(coupling="conserving") == []
    assert _solver_option_warnings(case(method="uts", coupling="staggered",
                                        acceleration="aitken")) == []  # ignored under UTS


# ------------------------------------------------------------------ resources


def test_no_warning_for_1e8_steps_reaching_10_gb(tmp_path) -> None:
    """A run whose histories need more memory than any machine has is refused before it
    starts, with the estimate in the message (200 probes over 1e8 steps: terabytes)."""
    probes = [{"name": f"p{i}", "x": 0.05 * (i + 1)} for i in range(199)]
    case = load_case(SMALL).with_updates({"solver.t_end": 1e5, "output.probes": probes})
    r = CliRunner().invoke(main, ["run", "--quiet", "--set", "solver.t_end=1e5", "--set",
                                  "output.probes=[" + ", ".join(
                                      f"{{name='{p['name']}', x={p['x']}}}" for p in probes)
                                  + "]", "--set", "name='x'"] + _small_sets())
    assert r.exit_code == 2
    line = [ln for ln in r.output.splitlines() if not ln.startswith("warning: ")]
    assert len(line) == 1
    assert line[0].startswith("error: memory: the run needs about ")
    # streamed: 1e7 rows kept (output.every = 10) of 199 probes x 3 histories x 8 bytes and
    # the 50 axles of HSLM-A1 x 9 bytes (force and contact loss): 5226 bytes a row
    assert "(results 52.3 GB: 10,000,001 stored instants of 100,000,001;" in line[0]
    assert line[0].endswith("fewer probes (output.probes), a larger output.every, a shorter "
                            "run (solver.t_end) or a larger solver.dt")
    assert case.solver.t_end == 1e5


def _small_sets() -> list[str]:
    return ["--set", "train.preset='hslm-a1'", "--set", "bridge={model='beam', spans=[10.0], "
            "EI=1e10, mass=1e4, elements_per_span=4}", "--set", "track={model='none'}",
            "--set", "irregularity={model='none'}", "--set", "solver.dt=1e-3",
            "--set", "solver.method='uts'"]


def test_memory_refusal_comes_before_the_factorization(monkeypatch) -> None:
    import ttbs.api
    import ttbs.checks

    monkeypatch.setattr(ttbs.checks, "available_memory", lambda: 1_000_000)

    def never(*a, **k):
        raise AssertionError("the run started")

    monkeypatch.setattr(ttbs.api, "make_integrator", never)
    with pytest.raises(CaseError, match=r"^memory: the run needs about .* and 1 MB are "
                                        r"available: fewer probes"):
        _quiet(load_case(SMALL).with_updates({"solver.t_end": 100.0}))


def test_disk_refusal_for_a_result_that_cannot_fit(monkeypatch, tmp_path) -> None:
    import shutil

    import ttbs.checks

    real = shutil.disk_usage
    monkeypatch.setattr(ttbs.checks.shutil, "disk_usage",
                        lambda p: real(p)._replace(free=1000))
    out = tmp_path / "r.nc"
    with pytest.raises(CaseError, match=r"r\.nc: the result file needs about .* MB and "
                                        r"0\.001 MB are free on its disk: a larger output\.every"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ttbs.simulate(SMALL, output=out)
