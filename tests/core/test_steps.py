"""The automatic steps and the MTS stability limits (``ttbs.integrate.steps``) against the
rules of its docstring worked out by hand (issue 13).

``dt = 1 / (10 f)`` with ``f = max(1000 Hz, 4 v / s)`` (``s`` the sleeper spacing of a layered
track); ``DT = 1 / (10 f_c)`` with ``f_c = max(30 Hz, 1.5 f1, f3)`` over the bridge's distinct
frequencies (and, on the rail partition, the sleeper's mode ``sqrt((k_1 + k_2) / m_1) / 2 pi``
when higher); ``ratio = min(floor(DT / dt), limit, 5)``. A system here is only what these
functions read: the case, the speed and the bridge's frequencies.
"""

from __future__ import annotations

import math
import warnings
from types import SimpleNamespace

import numpy as np
import pytest

from ttbs.case import load_case
from ttbs.integrate.steps import (
    auto_steps,
    check_ratio,
    distinct_frequencies,
    en_cutoff,
    sleeper_frequency,
    stable_ratio,
)

PAD_K, BALLAST_K, PAD_MASS = 1.3e8, 2.755e8, 251.0  # the schema's default layers


def _case(solver: dict, track: dict | None = None):
    return load_case({
        "train": {"speed": 80.0, "vehicles": [{"type": "moving-force", "length": 2.0,
                                               "axles": [{"offset": 0.0, "load": 1e5}]}]},
        "bridge": {"model": "beam", "spans": [20.0], "EI": 1e10, "mass": 1e4,
                   "elements_per_span": 4},
        "track": track or {"model": "none"}, "solver": solver})


def _system(case, freqs, speed: float = 80.0):
    return SimpleNamespace(case=case, speed=speed,
                           structure=SimpleNamespace(bridge_frequencies=np.asarray(freqs)))


def test_distinct_frequencies_drop_those_within_one_percent() -> None:
    """Sorted, and a frequency kept only when more than 1 % above the last kept one:
    ``[20.3, 10, 20.1, 10.05, 20, 10.2]`` gives ``[10, 10.2, 20, 20.3]`` (10.05 and 20.1 within
    1 %); 10.1 exactly 1 % above 10 is dropped (strictly more), and with ``rel = 0.001`` it
    stays; nothing gives nothing. Exact."""
    out = distinct_frequencies(np.array([20.3, 10.0, 20.1, 10.05, 20.0, 10.2]))
    assert out == [10.0, 10.2, 20.0, 20.3] and all(type(f) is float for f in out)
    assert distinct_frequencies(np.array([10.0, 10.0 * 1.01])) == [10.0]
    assert distinct_frequencies(np.array([10.0, 10.1]), rel=0.001) == [10.0, 10.1]
    assert distinct_frequencies(np.array([])) == []


@pytest.mark.parametrize(("freqs", "cut"), [
    ([], 30.0),               # no bridge frequency: the floor
    ([4.0], 30.0),            # 1.5 f1 = 6 and no f3: the floor
    ([25.0], 37.5),           # 1.5 f1
    ([25.0, 100.0], 37.5),    # two distinct only: no f3
    ([4.0, 4.02, 16.0, 36.0], 36.0),  # 4.02 repeats 4: f3 = 36
    ([25.0, 100.0, 225.0, 400.0], 225.0),  # f3, not the fourth
])
def test_en_cutoff_is_max_of_30_hz_one_and_a_half_f1_and_f3(freqs, cut) -> None:
    """``max(30 Hz, 1.5 f1, f3)`` over the distinct frequencies, by hand. Exact.

    Catches: the floor, the factor 1.5 and the index of f3 changed, a repeated frequency
    counted."""
    assert en_cutoff(_system(None, freqs)) == cut


def test_the_sleeper_mode_on_its_two_springs() -> None:
    """The default layered track: ``sqrt((k_pad + k_ballast) / m_sleeper) / 2 pi`` = 202.3 Hz,
    and the same with two layers only (pad and ballast); no layered track, or one layer
    only, none (0). Measured: exact (the same arithmetic);
    tolerance 1e-14."""
    f = math.sqrt((PAD_K + BALLAST_K) / PAD_MASS) / (2 * math.pi)
    assert f == pytest.approx(202.3, abs=0.05)
    case = _case({"dt": 1e-4}, {"model": "layered"})
    assert sleeper_frequency(case) == pytest.approx(f, rel=1e-14)
    assert sleeper_frequency(_case({"dt": 1e-4})) == 0.0
    two = _case({"dt": 1e-4}, {"model": "layered", "layers": [
        {"name": "pad", "k": 1.3e8, "c": 1.5e5, "mass": 251.0},
        {"name": "ballast", "k": 2.755e8, "c": 1.176e5}]})
    assert sleeper_frequency(two) == pytest.approx(f, rel=1e-14)
    one = _case({"dt": 1e-4}, {"model": "layered", "layers": [
        {"name": "pad", "k": 1.3e8, "c": 1.5e5}]})
    assert sleeper_frequency(one) == 0.0


def test_auto_dt_from_1000_hz_or_four_times_the_sleeper_passing() -> None:
    """``dt = 1 / (10 max(1000, 4 v / s))``: on a layered track (s = 0.6 m) at 80 m/s
    (533 Hz) ``1e-4`` s; at 200 m/s (1333 Hz) ``7.5e-5`` s; without a track 1000 Hz at any
    speed. The note says which; a given ``dt`` and ``ratio`` come back as given, with no
    note. Measured: exact to 1e-16; tolerance 1e-14."""
    track = {"model": "layered"}
    case = _case({"dt": "auto", "ratio": 3, "method": "mts"}, track)
    dt, ratio, why = auto_steps(_system(case, [4.0]))
    assert dt == pytest.approx(1e-4, rel=1e-14) and ratio == 3
    assert why == "dt = 0.0001 s (1/10 of the period at 1000 Hz)"
    dt, _, why = auto_steps(_system(case, [4.0], speed=200.0))
    assert dt == pytest.approx(0.6 / (40 * 200.0), rel=1e-14)
    assert why == "dt = 7.5e-05 s (1/10 of the period at 1333 Hz)"
    dt, _, _ = auto_steps(_system(_case({"dt": "auto"}), [4.0], speed=200.0))
    assert dt == pytest.approx(1e-4, rel=1e-14)
    assert auto_steps(_system(_case({"dt": 2e-4, "ratio": 7}), [4.0])) == (2e-4, 7, "")


@pytest.mark.parametrize(("solver", "freqs", "ratio", "why"), [
    # f_c = 30 Hz: DT = 1/300 s, 33 steps of 1e-4, capped at 5 (bridge/iterated: 5)
    ({"partition": "bridge", "coupling": "iterated"}, [4.0], 5,
     "ratio = 5 (DT = 1/10 of the period at 30.0 Hz, EN 1991-2 max(30 Hz, 1.5 f1, f3), gives "
     "33; stability limit of bridge/iterated: 5; accuracy limit 5)"),
    # f_c = f3 = 225 Hz: DT = 4.44e-4 s, 4 steps (floor), below both limits
    ({"partition": "bridge", "coupling": "conserving"}, [25.0, 100.0, 225.0], 4,
     "ratio = 4 (DT = 1/10 of the period at 225.0 Hz, EN 1991-2 max(30 Hz, 1.5 f1, f3), gives "
     "4; stability limit of bridge/conserving: 50; accuracy limit 5)"),
    # rail: the sleeper mode 202.3 Hz is above f_c = 30 Hz: 4 steps, the rail/staggered limit 2
    ({"partition": "rail", "coupling": "staggered"}, [4.0], 2,
     "ratio = 2 (DT = 1/10 of the period at 202.3 Hz, the sleeper mode, gives 4; stability "
     "limit of rail/staggered: 2; accuracy limit 5)"),
    # rail, but the bridge band higher than the sleeper mode: f_c = f3 = 400 Hz, 2 steps
    ({"partition": "rail", "coupling": "iterated"}, [100.0, 225.0, 400.0], 2,
     "ratio = 2 (DT = 1/10 of the period at 400.0 Hz, EN 1991-2 max(30 Hz, 1.5 f1, f3), gives "
     "2; stability limit of rail/iterated: 2; accuracy limit 5)"),
    # f_c = 2000 Hz: DT shorter than dt, at least 1
    ({"partition": "bridge", "coupling": "iterated"}, [1.0, 2.0, 2000.0], 1,
     "ratio = 1 (DT = 1/10 of the period at 2000.0 Hz, EN 1991-2 max(30 Hz, 1.5 f1, f3), gives "
     "1; stability limit of bridge/iterated: 5; accuracy limit 5)"),
])
def test_auto_ratio_by_hand(solver, freqs, ratio, why) -> None:
    """``ratio = min(max(1, floor(1 / (10 f_c dt))), limit, 5)`` with ``dt = 1e-4`` s and the
    note compared whole, on a layered track (the sleeper mode 202.3 Hz). Exact (integers)."""
    case = _case({"method": "mts", "dt": 1e-4, "ratio": "auto", **solver}, {"model": "layered"})
    assert auto_steps(_system(case, freqs)) == (1e-4, ratio, why)


def test_auto_ratio_where_the_quotient_rounds_below_an_integer() -> None:
    """``DT / dt`` an integer in exact arithmetic: f3 = 1000/15 Hz and ``dt = 1e-4`` s give
    ``(1 / (10 f3)) / dt`` = 14.999999999999998 in floating point, which the ``1e-9`` guard
    takes for 15; f_c = 30 Hz and ``dt = 1/1200`` s give 4 exactly, which stays 4. Exact.

    Catches: the guard dropped or turned into ``- 1e-9``."""
    lay = {"model": "layered"}
    assert 1.0 / (10 * (1000 / 15)) / 1e-4 < 15  # the rounding the guard is there for
    case = _case({"method": "mts", "dt": 1e-4, "ratio": "auto", "coupling": "conserving"}, lay)
    assert "gives 15;" in auto_steps(_system(case, [1.0, 2.0, 1000 / 15]))[2]
    case = _case({"method": "mts", "dt": 1 / 1200, "ratio": "auto", "coupling": "conserving"},
                 lay)
    assert auto_steps(_system(case, [4.0]))[1] == 4


def test_both_automatic_and_on_a_3d_model() -> None:
    """``dt`` and ``ratio`` both ``"auto"``: the two notes joined by ``"; "``, the ratio
    from the automatic ``dt`` (1e-4 s; f_c = 30 Hz: 33, capped by the accuracy limit 5). On
    the 3D model (the embedded cable-stayed case, bridge/staggered) the 3D limit, 2 (2D: 5).
    A sleeper mode exactly equal to the bridge band keeps the band as the source. Exact."""
    case = _case({"method": "mts", "dt": "auto", "ratio": "auto"}, {"model": "layered"})
    assert auto_steps(_system(case, [4.0])) == (
        1e-4, 5, "dt = 0.0001 s (1/10 of the period at 1000 Hz); ratio = 5 (DT = 1/10 of the "
        "period at 30.0 Hz, EN 1991-2 max(30 Hz, 1.5 f1, f3), gives 33; stability limit of "
        "bridge/iterated: 5; accuracy limit 5)")
    cs = load_case("cable-stayed").with_updates({"solver.ratio": "auto", "solver.dt": 1e-4})
    assert cs.is_3d and cs.solver.coupling == "staggered"
    dt, ratio, why = auto_steps(_system(cs, [4.0]))
    assert ratio == 2 and "stability limit of bridge/staggered: 2;" in why
    rail = _case({"method": "mts", "dt": 1e-4, "ratio": "auto", "partition": "rail"},
                 {"model": "layered"})
    fs = sleeper_frequency(rail)
    assert "EN 1991-2" in auto_steps(_system(rail, [1.0, 2.0, fs]))[2]


def test_stable_ratio_reads_the_2d_or_the_3d_table() -> None:
    """The limits measured in docs/mts.md: rail/staggered 2 in 2D, 1 in 3D; bridge/iterated 5
    and 10. Exact."""
    assert stable_ratio("rail", "staggered") == 2
    assert stable_ratio("rail", "staggered", three_d=True) == 1
    assert stable_ratio("bridge", "iterated", False) == 5
    assert stable_ratio("bridge", "iterated", True) == 10


def test_check_ratio_warns_past_the_limit_with_the_whole_advice() -> None:
    """At the limit nothing; one past it the warning, compared whole, for the 2D and the 3D
    table. Exact."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_ratio("bridge", "iterated", 5)
        check_ratio("bridge", "iterated", 10, three_d=True)
    with pytest.warns(UserWarning) as rec:
        check_ratio("bridge", "iterated", 6)
        check_ratio("rail", "staggered", 2, three_d=True)
    assert [str(w.message) for w in rec] == [
        "solver.ratio = 6 is beyond the measured stability limit 5 of partition 'bridge' with "
        "'iterated' coupling on a 2D model (undamped free vibrations gain energy there; "
        "damping may hide it): check against UTS with `ttbs compare`, or use ratio = 'auto'",
        "solver.ratio = 2 is beyond the measured stability limit 1 of partition 'rail' with "
        "'staggered' coupling on a 3D model (undamped free vibrations gain energy there; "
        "damping may hide it): check against UTS with `ttbs compare`, or use ratio = 'auto'"]
    # the conserving coupling gained no energy at any ratio measured: its "limit" is the
    # largest one measured, and the warning says so, not that energy is gained
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_ratio("bridge", "conserving", 50)
    with pytest.warns(UserWarning) as rec:
        check_ratio("bridge", "conserving", 60)
    assert [str(w.message) for w in rec] == [
        "solver.ratio = 60 is beyond the largest ratio measured, 50, of partition 'bridge' with "
        "'conserving' coupling on a 2D model (it kept the energy to round-off up to there; "
        "beyond is not measured): check against UTS with `ttbs compare`, or use ratio = "
        "'auto'"]
