"""Sweeps over any case key (``--over``): validation, envelopes, the critical run of each check,
the resonance speeds ``f1 d / n`` and the refinement of the speed grid around the peaks.

The end-to-end case: a regular train of 20 equal moving forces ``d = 20 m`` apart over one
simply supported span ``L = 20 m`` (``EI = 1e10 N m2``, ``m = 1e4 kg/m``): ``f1 = pi / (2 L^2)
sqrt(EI / m) = 3.92699 Hz``, first resonance ``v1 = 3.6 f1 d = 282.75 km/h``. A 20 km/h grid
250..310 misses it (its best point, 10.69 m/s2 at 290 km/h, is 29 % below the peak of a
1 km/h scan, 15.10 m/s2 at 282 km/h: measured).
"""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
import xarray as xr

from tests.cli_small import SMALL, run_cli
from ttbs.errors import CaseError
from ttbs.sweep import (
    COLUMNS,
    REFINE_ROUNDS,
    REFINE_TOLERANCE,
    Over,
    _refine,
    apex_excess,
    local_peaks,
    parse_over,
    peaks_dataset,
    worst_checks,
)

REGULAR = """
name = "regular"
[train]
speed_kmh = 250.0
[[train.vehicles]]
type = "moving-force"
count = 20
length = 20.0
axles = [{offset = 10.0, load = 1e5}]
[bridge]
model = "beam"
spans = [20.0]
EI = 1e10
mass = 1e4
elements_per_span = 8
[solver]
dt = 2e-3
"""
LOAD = "train.vehicles[0].axles[0].load"


def test_parse_over_reads_toml_values_and_bare_words() -> None:
    o = parse_over("train.preset=hslm-a1, hslm-a2")
    assert (o.key, o.values, o.texts) == ("train.preset", ("hslm-a1", "hslm-a2"),
                                          ("hslm-a1", "hslm-a2"))
    o = parse_over("bridge.spans=[10.0, 12.0],[20.0]")  # commas inside an array stay
    assert o.values == ([10.0, 12.0], [20.0])
    assert parse_over("bridge.EI=1e10,2e10").values == (1e10, 2e10)
    with pytest.raises(CaseError, match=r"^--over bridge.EI: the value '1.0e10' is given "
                       r"twice$"):
        parse_over("bridge.EI=1e10,1.0e10")


@pytest.mark.parametrize(("over", "message"), [
    ("bridge.foo=1,2", "error: --over bridge.foo: unknown key of bridge model 'beam'"),
    ("brige.EI=1e10", "error: --over brige.EI: brige: unknown key (did you mean 'bridge'?) "
                     "(top-level tables are "),
    ("bridge.EI=1e10,x", "error: --over bridge.EI: input should be a number or an array (got 'x')"),
    ("train.preset=hslm-a1,hslm-a11", "error: --over train.preset: unknown preset "
     "'hslm-a11'"),
    ("train.vehicles[3].count=1,2", "error: --over train.vehicles[3].count: index 3 is out "
     "of range"),
    ("train.speed_kmh=100,200", "error: --over: train.speed_kmh: the speed is swept by "
     "--speeds-kmh, not --over"),
    ("bridge.EI=1e10,,2e10", "error: --over bridge.EI: 'bridge.EI=1e10,,2e10': an empty "
     "value"),
    ("bridge.EI", "error: --over: 'bridge.EI': expected KEY=V1,V2,..."),
])
def test_bad_over_exits_2_naming_the_key(tmp_path, over, message) -> None:
    case = tmp_path / "small.toml"
    case.write_text(SMALL)
    out = tmp_path / "sweep"
    code, text = run_cli(["sweep", str(case), "--speeds-kmh", "200:300:50", "--over", over,
                          "-o", str(out)])
    assert code == 2
    assert text.startswith(message) and text.count("\n") == 1
    assert not out.exists()  # refused before anything is made


def test_a_key_given_twice_and_a_bad_combination_are_refused(tmp_path) -> None:
    case = tmp_path / "small.toml"
    case.write_text(SMALL)
    code, text = run_cli(["sweep", str(case), "--speeds-kmh", "200:200:1", "--over",
                          "bridge.EI=1e10", "--over", "bridge.EI=2e10", "-o",
                          str(tmp_path / "s")])
    assert (code, text) == (2, "error: --over bridge.EI: the key is given twice (one --over "
                            "a key, its values separated by commas)\n")
    code, text = run_cli(["sweep", str(case), "--speeds-kmh", "200:200:1", "--over",
                          "bridge.EI=1e10,2e10", "--over", "bridge.mass=1e4,-1", "-o",
                          str(tmp_path / "s")])
    assert (code, text) == (2, "error: --over bridge.mass: input should be greater than 0 "
                            "(got -1.0)\n")


def test_local_peaks() -> None:
    assert local_peaks([1.0, 3.0, 2.0, 2.0, 5.0, 4.0]) == [1, 4]
    assert local_peaks([1.0, 2.0, 3.0]) == [2]  # the end above its neighbour
    assert local_peaks([3.0, 2.0, 1.0]) == [0]
    assert local_peaks([1.0, 1.0, 1.0]) == []  # flat: no peak
    assert local_peaks([1.0, 2.0, 2.0, 1.0]) == [1, 2]  # a plateau: both sides refined
    assert local_peaks([4.0]) == []


def _record(acc: float) -> dict:
    return {"peaks": {"acceleration_en_max": acc, "acceleration_max": acc}}


class _FakeRunner:
    """Deck acceleration ``1 / (1 + ((v - v0) / w)^2)`` at each speed, every run counted."""

    def __init__(self, v0: float, w: float) -> None:
        self.v0, self.w, self.ran = v0, w, []

    def run(self, todo):
        self.ran.append(list(todo))
        return {(ci, v): _record(1.0 / (1.0 + ((v - self.v0) / self.w) ** 2))
                for ci, v in todo}


def test_refinement_finds_a_peak_between_grid_speeds() -> None:
    """A peak at 283.3 km/h, 3 km/h wide (half width at half height), on a 20 km/h grid: the
    grid's best point is 0.13 of the peak; the refinement climbs to it and stops once a round
    changes it by less than 1 % and the parabola through it and its neighbours rises less than
    1 % above it."""
    fake = _FakeRunner(283.3, 3.0)
    grid = [250.0, 270.0, 290.0, 310.0]
    runs = fake.run([(0, v) for v in grid])
    kinds = {k: 0 for k in runs}
    assert max(r["peaks"]["acceleration_en_max"] for r in runs.values()) < 0.17
    assert _refine(fake, runs, kinds, 1) == 1  # one peak (at 290 km/h) refined
    acc = {v: r["peaks"]["acceleration_en_max"] for (_, v), r in runs.items()}
    best = max(acc, key=acc.get)
    assert acc[best] > 0.99  # the true peak is 1.0 (measured 0.9979, after 6 rounds)
    assert abs(best - 283.3) < 3.0 * math.sqrt(1 / 0.99 - 1)  # |v - v0| < 0.3 km/h
    # the stopping rule held at the end, and not one round earlier
    rounds = fake.ran[1:]
    assert 1 < len(rounds) < REFINE_ROUNDS
    before = {v: a for v, a in acc.items() if v not in {v for _, v in rounds[-1]}}
    p0 = max(before.values())
    assert acc[best] - p0 < REFINE_TOLERANCE * p0
    vs = sorted(acc)
    i = vs.index(best)
    assert apex_excess(vs[i - 1 : i + 2], [acc[v] for v in vs[i - 1 : i + 2]]) \
        < REFINE_TOLERANCE
    assert all(kinds[k] == 1 for r in rounds for k in r)
    assert all(250 < v < 310 and v not in grid for r in rounds for _, v in r)


def test_refinement_goes_on_while_the_parabola_rises_above_the_peak() -> None:
    """Midpoints both below the grid's peak do not end the refinement when the parabola
    through the three says the peak lies between them (the HSLM-A1 case of the docs: 2.498,
    3.239, 3.069 m/s2 at 325, 330, 335 km/h, a parabola 1.4 % above 3.239)."""
    assert apex_excess([325.0, 330.0, 335.0], [2.4976, 3.2385, 3.0688]) == pytest.approx(
        0.0138, abs=1e-4)
    assert apex_excess([-1.0, 0.0, 1.0], [0.0, 1.0, 0.0]) == 0.0  # symmetric: at the middle
    # (0, 1), (1, 2), (3, 2): y = 1 + 4x/3 - x^2/3, apex 7/3 at x = 2: 1/6 above 2
    assert apex_excess([0.0, 1.0, 3.0], [1.0, 2.0, 2.0]) == pytest.approx(1 / 6)
    fake = _FakeRunner(332.0, 4.0)  # grid 320, 330, 340; midpoints 325, 335 below 330
    runs = fake.run([(0, v) for v in (320.0, 330.0, 340.0)])
    _refine(fake, runs, {k: 0 for k in runs}, 1)
    assert len(fake.ran) > 2  # a second round ran
    best = max(runs, key=lambda k: runs[k]["peaks"]["acceleration_en_max"])[1]
    assert abs(best - 332.0) < 4.0 * math.sqrt(1 / 0.99 - 1)


def test_refinement_of_a_flat_line_runs_nothing() -> None:
    fake = _FakeRunner(1e9, 1e9)  # 1.0 everywhere, to round-off
    runs = {(0, v): _record(1.0) for v in (100.0, 110.0, 120.0)}
    assert _refine(fake, runs, {}, 1) == 0
    assert fake.ran == []


class _Row:
    def __init__(self, name, where, value, limit, ok):
        self.d = {"name": name, "where": where, "value": value, "limit": limit, "unit": "u",
                  "clause": "c", "ok": ok, "note": ""}

    def as_dict(self):
        return dict(self.d)


def test_worst_checks_by_the_sense_of_the_limit() -> None:
    """The largest value governs an upper limit; the smallest a lower one (a row that
    passes above its limit says which sense it has)."""
    rows = [_Row("deck acceleration", "a", 1.0, 3.5, True),
            _Row("deck acceleration", "b", 2.0, 3.5, True),
            _Row("margin", "p", 5.0, 3.0, True), _Row("margin", "q", 4.0, 3.0, True)]
    w = worst_checks(rows)
    assert (w["check_deck_acceleration"]["where"], w["check_margin"]["where"]) == ("b", "q")
    assert w["check_margin"]["lower"] and not w["check_deck_acceleration"]["lower"]


def test_envelope_interpolates_each_combination_between_its_own_speeds() -> None:
    """Two combinations run at different speeds (one refined at 105 km/h): the envelope at
    105 km/h is the larger of the one run there and the other's line between 100 and 110; the
    critical run of each quantity is named, the smallest for a lower limit."""
    from ttbs.case import load_case

    case = load_case(dict(__import__("tomllib").loads(SMALL)))
    over = [Over("bridge.EI", (1e10, 2e10), ("1e10", "2e10"))]
    from ttbs.sweep import combinations

    combos = combinations(case, over)
    acc = {(0, 100.0): 1.0, (0, 110.0): 3.0, (1, 100.0): 2.5, (1, 105.0): 1.5,
           (1, 110.0): 2.0}
    runs = {}
    for k, a in acc.items():
        runs[k] = {
            "peaks": {c: (a if c.startswith("acc") else -a) for c in COLUMNS[1:]},
            "checks": worst_checks([_Row("deck acceleration", "span1-mid", a, 2.8, a <= 2.8),
                                    _Row("margin", "p", 10 - a, 3.0, True)]),
            "frequencies": [5.0 * (1 + k[0])], "coach_length": 10.0, "versions": {}}
    kinds = {k: (1 if k == (1, 105.0) else 0) for k in runs}
    ds = peaks_dataset(case, over, combos, runs, kinds, [100.0, 110.0], True,
                       {k: f"f{k[0]}-{k[1]}" for k in runs})
    env = ds["acceleration_en_max_envelope"].values
    assert list(ds["speed_kmh"].values) == [100.0, 105.0, 110.0]
    assert env == pytest.approx([2.5, max(1.5, 2.0), 3.0])  # 2.0: combination 0 at 105
    assert ds["displacement_min_mm_envelope"].values == pytest.approx([-2.5, -2.0, -3.0])
    q = list(ds["quantity"].values)
    i = q.index("check_deck_acceleration")
    assert (float(ds["critical_value"][i]), float(ds["critical_speed_kmh"][i]),
            str(ds["critical_combination"].values[i]), int(ds["critical_pass"][i])) == (
        3.0, 110.0, "bridge.EI=1e10", 0)
    j = q.index("check_margin")  # 10 - a, a lower limit: the least is at a = 3.0
    assert float(ds["critical_value"][j]) == 7.0
    assert str(ds["critical_bridge.EI"].values[j]) == "1e10"
    assert int(ds["run_kind"].sel({"bridge.EI": 1e10, "speed_kmh": 105.0})) == -1
    assert ds["resonance_speed_kmh"].values[1, :2] == pytest.approx(
        [3.6 * 10.0 * 10.0, 3.6 * 10.0 * 10.0 / 2])
    # the figures' title names the dotted resonance speeds only when one is drawn: here
    # 3.6 f1 d / n is 360 / n or 180 / n km/h, none within 100-110 km/h and its 1.5 % margin
    from ttbs.plot import _sweep_title

    assert _sweep_title(ds) == "ttbs sweep: small over bridge.EI"
    ds["resonance_speed_kmh"][0, 2] = 110.0 + 0.015 * 10.0  # n = 3 at the margin's edge
    assert _sweep_title(ds).endswith("  (dotted: resonance speeds f1 d / n, their n above the "
                                     "deck acceleration)")


def test_sweep_over_two_loads(tmp_path) -> None:
    """``--over`` two axle loads of the regular train: the model is linear, so every peak of
    the 2e5 N runs is twice the 1e5 N one and the envelope is the 2e5 N curve; the critical
    deck acceleration is named at 2e5 N and at the refined peak next to ``v1 = f1 d``; the
    resonance speeds are ``3.6 f1 d / n``; a second sweep reads everything back."""
    case = tmp_path / "regular.toml"
    case.write_text(REGULAR)
    out = tmp_path / "sweep"
    args = ["sweep", str(case), "--speeds-kmh", "250:310:20", "--over", f"{LOAD}=1e5,2e5",
            "--workers", "1", "-o", str(out)]
    code, text = run_cli(args)
    assert code == 0, text
    with open(out / "peaks.csv") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
    assert reader.fieldnames[:len(COLUMNS) + 1] == [LOAD, *COLUMNS]
    assert "check_deck_acceleration" in reader.fieldnames
    one = [r for r in rows if r[LOAD] == "1e5"]
    two = [r for r in rows if r[LOAD] == "2e5"]
    assert [r["speed_kmh"] for r in one] == [r["speed_kmh"] for r in two]
    for a, b in zip(one, two, strict=True):  # linear: twice (measured: exactly)
        for c in ("displacement_min_mm", "acceleration_en_max", "check_deck_acceleration"):
            assert float(b[c]) == pytest.approx(2 * float(a[c]), rel=1e-9)
    ds = xr.open_dataset(out / "peaks.nc").load()
    assert ds["acceleration_en_max_envelope"].values == pytest.approx(
        ds["acceleration_en_max"].sel({LOAD: 2e5}).values, rel=1e-12)
    assert ds["displacement_min_mm_envelope"].values == pytest.approx(
        ds["displacement_min_mm"].sel({LOAD: 2e5}).values, rel=1e-12)
    # resonance speeds against f1 d / n by hand (the FE f1 is 1.6e-5 above the closed form)
    f1 = math.pi / (2 * 20.0**2) * math.sqrt(1e10 / 1e4)
    res = ds["resonance_speed_kmh"].sel({LOAD: 1e5}).values
    assert res == pytest.approx([3.6 * f1 * 20.0 / n for n in range(1, 7)], rel=1e-4)
    assert float(ds["coach_length"].sel({LOAD: 1e5})) == 20.0
    # the refinement: a peak between the grid speeds, next to v1, well above the grid's best
    q = list(ds["quantity"].values).index("check_deck_acceleration")
    v_crit = float(ds["critical_speed_kmh"][q])
    grid_best = float(ds["acceleration_en_max"].sel({LOAD: 2e5, "speed_kmh": [250.0, 270.0,
                                                                              290.0, 310.0]}).max())
    assert str(ds["critical_combination"].values[q]) == f"{LOAD}=2e5"
    assert v_crit not in (250.0, 270.0, 290.0, 310.0) and abs(v_crit - res[0]) < 2.5
    assert float(ds["critical_value"][q]) > 1.35 * grid_best  # measured 1.388
    kinds = ds["run_kind"].sel({LOAD: 1e5}).values
    assert set(ds["speed_kmh"].values[kinds == 1]) >= {v_crit}
    assert f"critical deck acceleration: {float(ds['critical_value'][q]):.4g} m/s2 (limit " \
           f"3.5, FAIL) at {v_crit:g} km/h, {LOAD}=2e5 (span1-mid)" in text
    for name in ("peaks.png", "checks.png"):
        assert (out / name).read_bytes()[:4] == b"\x89PNG"
    # resumes: a second sweep runs nothing again
    files = sorted(out.glob("*/speed-*.nc"))
    assert len(files) == len(rows)
    stamps = [f.stat().st_mtime_ns for f in files]
    code, text2 = run_cli(args)
    assert code == 0 and [f.stat().st_mtime_ns for f in files] == stamps
    with open(out / "peaks.csv") as f:
        assert list(csv.DictReader(f)) == rows


def test_sweep_over_two_presets_and_three_speeds_equals_six_single_runs(tmp_path) -> None:
    """Every row of ``peaks.csv`` of a sweep over two HSLM trains and three speeds
    (``--no-refine``: those six runs only) equals the peaks of the single run of that train
    and speed (the same code: to round-off; the csv keeps every digit)."""
    import ttbs
    from ttbs.sweep import case_at

    case, _, rows, _ = _sweep(tmp_path, SMALL.replace("[solver]\ndt = 1e-3",
                                                    "[solver]\ndt = 4e-3"),
                              ["300:400:50", "--over", "train.preset=hslm-a1,hslm-a2"])
    out = tmp_path / "sweep"
    assert [(r["train.preset"], float(r["speed_kmh"])) for r in rows] == [
        (p, v) for p in ("hslm-a1", "hslm-a2") for v in (300.0, 350.0, 400.0)]
    base = ttbs.load_case(case)
    for r in rows:
        ds = ttbs.simulate(case_at(base.with_updates({"train.preset": r["train.preset"]}),
                                   float(r["speed_kmh"]))).dataset
        assert float(r["displacement_min_mm"]) == pytest.approx(
            1e3 * float(ds["displacement_min"].min()), rel=1e-12)
        assert float(r["acceleration_en_max"]) == pytest.approx(
            float(ds["acceleration_en_peak"].max()), rel=1e-12)
        assert float(r["check_dynamic_factor_phi_dyn"]) == pytest.approx(
            float(ds["dynamic_factor"].max()), rel=1e-12)
    peaks = xr.open_dataset(out / "peaks.nc").load()
    assert list(peaks["coach_length"].values) == [18.0, 19.0]  # EN 1991-2 Table E.1: D
    assert np.all(peaks["run_kind"].values == 0)  # --no-refine: the grid only


def _sweep(tmp_path, case_text: str, args: list[str]) -> tuple:
    """``ttbs sweep`` of ``case_text`` at ``--speeds-kmh ARGS...`` without refinement, one
    worker, into ``tmp_path/sweep``: the case file, the output, the rows of ``peaks.csv`` and
    its columns."""
    case = tmp_path / "case.toml"
    case.write_text(case_text)
    out = tmp_path / "sweep"
    code, text = run_cli(["sweep", str(case), "--speeds-kmh", *args, "--no-refine",
                          "--workers", "1", "-o", str(out)])
    assert code == 0, text
    with open(out / "peaks.csv") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
    return case, text, rows, reader.fieldnames


SEEDS = SMALL.replace("""[[train.vehicles]]
type = "moving-force"
axles = [{offset = 0.0, load = 1e5}]
length = 1.0""", """[[train.vehicles]]
type = "sprung-mass"
mass = 5000.0
stiffness = 1e6
damping = 1e4
wheel_mass = 500.0
length = 1.0
[irregularity]
model = "psd"
spectrum = "german-low"
wavelengths = [0.5, 20.0]""")


def test_a_sweep_over_seeds_reports_the_mean_and_the_characteristic_value(tmp_path) -> None:
    """Over the samples of ``irregularity.seed`` (one sample is one realisation of the
    profile), ``peaks.nc`` holds the mean and the characteristic value ``m + k_n s`` of every
    peak and check at every speed, with ``k_n`` of EN 1990 Table D1 (V_X unknown: 3.37 for
    n = 3, 2.33 for 5, 1.92 for 10, 1.64 for infinitely many, none below 3), computed here
    from the rows of ``peaks.csv``; ``peaks.csv`` names the governing place of each check."""
    from ttbs.sweep import characteristic_factor

    for n, k in ((3, 3.37), (5, 2.33), (10, 1.92), (30, 1.73), (10**6, 1.64)):
        assert characteristic_factor(n) == pytest.approx(k, abs=0.006), n
    assert math.isnan(characteristic_factor(2))
    _, text, rows, fields = _sweep(tmp_path, SEEDS, ["150:250:100", "--over",
                                                     "irregularity.seed=1,2,3,4"])
    out = tmp_path / "sweep"
    assert "check_car_body_acceleration_where" in fields
    assert {r["check_car_body_acceleration_where"] for r in rows} == {"vehicle 0"}
    assert {r["check_wheel_unloading_rate_dp_p_where"] for r in rows} == {"wheelset 0"}
    assert {r["check_deck_acceleration_where"] for r in rows} == {"span1-mid"}
    ds = xr.open_dataset(out / "peaks.nc").load()
    kn = float(ds["characteristic_value"].attrs["k_n"])
    assert kn == pytest.approx(2.63, abs=0.006)  # Table D1, n = 4
    for v in (150.0, 250.0):
        for col, lower in (("body_acceleration_max", False), ("contact_force_min_kN", True),
                           ("check_car_body_acceleration", False)):
            x = np.array([float(r[col]) for r in rows if float(r["speed_kmh"]) == v])
            assert len(x) == 4 and x.std() > 0  # the seeds give different peaks
            m, sd = x.mean(), x.std(ddof=1)
            assert float(ds[f"{col}_mean"].sel(speed_kmh=v)) == pytest.approx(m, rel=1e-12)
            assert float(ds[f"{col}_characteristic"].sel(speed_kmh=v)) == pytest.approx(
                m - kn * sd if lower else m + kn * sd, rel=1e-12)
    q = list(ds["quantity"].values).index("check_car_body_acceleration")
    worst = max(float(ds["check_car_body_acceleration_characteristic"].sel(speed_kmh=v))
                for v in (150.0, 250.0))
    assert float(ds["characteristic_value"][q]) == worst
    assert "characteristic values over 4 samples (mean + 2.63 s, EN 1990 D7.2):" in text


def test_sweep_checks_with_the_options_of_ttbs_check(tmp_path) -> None:
    """``--fastening direct`` and ``--comfort good`` set the limits of the sweep's checks as
    they do ``ttbs check``'s (5 m/s2, EN 1990 A2.4.4.2.1(4)P; 1.3 m/s2, Table A2.9); a second
    sweep with the defaults reads the same runs back (not run again) and judges them at
    3.5 and 1.0 m/s2."""
    case = tmp_path / "seeds.toml"
    case.write_text(SEEDS)
    out = tmp_path / "sweep"
    args = ["sweep", str(case), "--speeds-kmh", "200:200:10", "--no-refine", "--workers", "1",
            "-o", str(out)]
    code, text = run_cli([*args, "--fastening", "direct", "--comfort", "good"])
    assert code == 0, text
    ds = xr.open_dataset(out / "peaks.nc").load()
    assert ds["check_deck_acceleration"].attrs["limit"] == 5.0
    assert ds["check_car_body_acceleration"].attrs["limit"] == 1.3
    assert (ds.attrs["check_fastening"], ds.attrs["check_comfort"]) == ("direct", "good")
    (run,) = out.glob("speed-*.nc")
    stamp = run.stat().st_mtime_ns
    code, text = run_cli(args)
    assert code == 0, text
    assert run.stat().st_mtime_ns == stamp
    ds = xr.open_dataset(out / "peaks.nc").load()
    assert ds["check_deck_acceleration"].attrs["limit"] == 3.5
    assert ds["check_car_body_acceleration"].attrs["limit"] == 1.0


def test_the_characteristic_value_is_judged_by_the_limit_of_its_own_speed() -> None:
    """The end rotation's limit falls from 6.5e-3 rad (up to 160 km/h) to 3.5e-3 above:
    three seeds at 100 and 300 km/h, the characteristic value at 300 km/h (mean 4e-3, s 5e-4:
    4e-3 + 3.37 x 5e-4 = 5.68e-3) fails its own 3.5e-3, though it would pass the 6.5e-3 of
    the first run (a review found it judged by the first run's limit)."""
    from ttbs.sweep import _sample_statistics, characteristic_factor

    over = [Over("irregularity.seed", (1, 2, 3), ("1", "2", "3"))]
    dims = ("irregularity.seed", "speed_kmh")
    vals = np.array([[1e-3, 3.5e-3], [1e-3, 4.0e-3], [1e-3, 4.5e-3]])
    data = {"check_end_rotation": (dims, vals, {"long_name": "end rotation", "units": "rad",
                                               "limit": 6.5e-3, "clause": "x"})}
    limits = {"check_end_rotation": np.array([[6.5e-3, 3.5e-3]] * 3)}
    _sample_statistics(data, over, dims, np.array([100.0, 300.0]),
                       {"check_end_rotation": False}, limits)
    want = 4.0e-3 + characteristic_factor(3) * 5e-4
    assert data["characteristic_value"][1][0] == pytest.approx(want, rel=1e-12)
    assert data["characteristic_speed_kmh"][1][0] == 300.0
    assert data["characteristic_limit"][1][0] == 3.5e-3
    assert data["characteristic_pass"][1][0] == 0
