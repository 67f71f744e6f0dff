"""Track irregularity: spectra (convention, band RMS), samples, harmonic and file profiles.

Convention under test (``ttbs.excitation.spectra``): one-sided ``S(W)`` in m^2/(rad/m) of the
angular wavenumber ``W`` (rad/m); the variance over a band is ``integral S(W) dW`` from
``2 pi / lambda_max`` to ``2 pi / lambda_min``.
"""

from __future__ import annotations

import math
import pathlib
import re
import warnings
from collections.abc import Callable

import numpy as np
import pytest
from scipy.integrate import quad

from ttbs.errors import CaseError
from ttbs.excitation.irregularity import (
    FileProfile,
    Harmonic,
    NoIrregularity,
    SpectralSample,
    make_irregularity,
)
from ttbs.excitation.spectra import (
    CHINA_HS_BREAKPOINTS,
    SPECTRA,
    china_hs_vertical,
    fra_vertical,
    german_vertical,
)

TWO_PI = 2.0 * math.pi

# usual band (m) of each spectrum
BANDS = {
    **{f"fra-{c}": (1.524, 304.8) for c in range(1, 7)},
    "german-low": (1.0, 80.0),
    "german-high": (1.0, 80.0),
    "china-hs": (2.0, 200.0),
    "german-low-cross-level": (1.0, 80.0),
    "german-high-cross-level": (1.0, 80.0),
}


def band_variance(name: str, lambda_min: float, lambda_max: float) -> float:
    """Integral of S over the band (m^2), by quad (split at the Chinese breakpoints)."""
    points = [TWO_PI * f for f in CHINA_HS_BREAKPOINTS] if name == "china-hs" else None
    value, _ = quad(
        SPECTRA[name],
        TWO_PI / lambda_max,
        TWO_PI / lambda_min,
        points=points,
        limit=500,
        epsabs=0.0,
        epsrel=1e-12,
    )
    return value


# --- spectra: registry, units, DATA.md RMS ------------------------------------------------


def test_registry_names() -> None:
    assert set(SPECTRA) == {f"fra-{c}" for c in range(1, 7)} | {
        "german-low",
        "german-high",
        "china-hs",
        "german-low-cross-level",
        "german-high-cross-level",
    }


def test_fra_units_cm2_to_m2() -> None:
    # class 1 at W = W_c: S = k A_v W_c^2 / (W_c^2 * 2 W_c^2) = k A_v / (2 W_c^2) cm^2/(rad/m)
    expected_cm2 = 0.25 * 1.2107 / (2.0 * 0.8245**2)
    assert SPECTRA["fra-1"](0.8245) == pytest.approx(expected_cm2 * 1e-4, rel=1e-14)
    assert fra_vertical(0.8245, 1) == pytest.approx(expected_cm2 * 1e-4, rel=1e-14)


def test_german_value_in_m2() -> None:
    w = 0.5
    expected = 1.080e-6 * 0.8246**2 / ((w**2 + 0.0206**2) * (w**2 + 0.8246**2))
    assert SPECTRA["german-high"](w) == pytest.approx(expected, rel=1e-14)
    assert german_vertical(w, "low") == pytest.approx(expected * 4.032e-7 / 1.080e-6, rel=1e-14)


def test_china_conversion_keeps_the_variance() -> None:
    # integral of S_W dW (m^2) over 2-200 m == integral of S_f df (mm^2) over 0.005-0.5 1/m
    def s_f_mm2(f: float) -> float:
        a = (1.0544e-5, 3.5588e-3, 1.9784e-2, 3.9488e-4)
        n = (3.3891, 1.9271, 1.3643, 3.4516)
        i = sum(f >= b for b in CHINA_HS_BREAKPOINTS)
        return a[i] / f ** n[i]

    in_f, _ = quad(s_f_mm2, 1 / 200, 1 / 2, points=CHINA_HS_BREAKPOINTS, epsabs=0, epsrel=1e-12)
    assert band_variance("china-hs", 2.0, 200.0) == pytest.approx(in_f * 1e-6, rel=1e-9)
    # one point of each segment, by the formula
    for f, a, n in [(0.01, 1.0544e-5, 3.3891), (0.03, 3.5588e-3, 1.9271), (0.3, 3.9488e-4, 3.4516)]:
        assert china_hs_vertical(TWO_PI * f) == pytest.approx(a / f**n / TWO_PI * 1e-6, rel=1e-13)


@pytest.mark.parametrize("spectrum", [fra_vertical, german_vertical])
def test_spectra_reject_bad_options(spectrum: Callable[..., object]) -> None:
    with pytest.raises(ValueError, match="must be one of 1..6, got 7" if spectrum is fra_vertical
                       else "interference must be 'low' or 'high', got 'medium'"):
        spectrum(1.0, 7 if spectrum is fra_vertical else "medium")


def test_spectra_reject_zero_wavenumber() -> None:
    for name in SPECTRA:
        with pytest.raises(ValueError, match="wavenumber must be > 0"):
            SPECTRA[name](np.array([0.0, 1.0]))


@pytest.mark.parametrize(
    ("name", "lambda_min", "lambda_max", "rms_mm"),
    [
        ("german-low", 1.0, 80.0, 2.07),
        ("german-high", 1.0, 80.0, 3.39),
        ("china-hs", 2.0, 200.0, 1.22),
        ("fra-6", 1.524, 304.8, 6.29),
    ],
)
def test_band_rms_of_data_md(
    name: str, lambda_min: float, lambda_max: float, rms_mm: float
) -> None:
    # DATA.md 6 quotes these to 3 digits; the stated convention reproduces them with no factor
    # of 2 or 2 pi (measured: 2.0740, 3.3943, 1.2203, 6.2866 mm).
    rms = math.sqrt(band_variance(name, lambda_min, lambda_max)) * 1e3
    assert abs(rms - rms_mm) < 0.005


# --- spectral samples -----------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(SPECTRA))
def test_sample_grid_and_variance_over_one_period(name: str) -> None:
    lambda_min, lambda_max = BANDS[name]
    length = 700.0
    sample = SpectralSample(name, lambda_min, lambda_max, length, seed=3)
    period = sample.period
    assert period >= length
    w = sample.wavenumbers
    # a uniform grid of harmonics of the period, inside the band
    assert sample.dW == pytest.approx(TWO_PI / period, rel=1e-15)
    np.testing.assert_allclose(w / sample.dW, np.round(w / sample.dW), rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.diff(w), sample.dW, rtol=1e-9)
    assert w[0] > TWO_PI / lambda_max and w[-1] <= TWO_PI / lambda_min * (1 + 1e-14)
    discrete_sum = float(np.sum(SPECTRA[name](w)) * TWO_PI / period)
    assert sample.variance == pytest.approx(discrete_sum, rel=1e-13)
    # the sample's variance over exactly one period, on a fine grid (discrete orthogonality)
    x = np.arange(8 * w.size + 64) * (period / (8 * w.size + 64))
    r = sample.direct_value(x)
    assert abs(np.mean(r)) < 1e-12 * math.sqrt(discrete_sum)
    assert np.mean(r**2) == pytest.approx(discrete_sum, rel=1e-10)
    # and the interpolated profile has the same variance on the same grid
    assert np.mean(sample.value(x) ** 2) == pytest.approx(discrete_sum, rel=1e-7)


@pytest.mark.parametrize("name", ["fra-6", "german-high", "china-hs"])
def test_discrete_sum_tends_to_band_integral(name: str) -> None:
    lambda_min, lambda_max = BANDS[name]
    integral = band_variance(name, lambda_min, lambda_max)
    errors = []
    for length in (1_000.0, 4_000.0, 16_000.0):
        sample = SpectralSample(
            name, lambda_min, lambda_max, length, seed=1, points_per_wavelength=8
        )
        errors.append(abs(sample.variance / integral - 1.0))
    # midpoint rule at the band's low end: the error falls like dW^2 (16 per factor 4)
    assert errors[1] < errors[0] / 8 and errors[2] < errors[1] / 8
    assert errors[0] < 0.02
    assert errors[2] < 1e-3


def test_same_seed_same_sample_other_seed_other_sample() -> None:
    x = np.linspace(-50.0, 900.0, 3001)
    a = SpectralSample("german-low", 1.0, 80.0, 800.0, seed=7)
    b = SpectralSample("german-low", 1.0, 80.0, 800.0, seed=7)
    c = SpectralSample("german-low", 1.0, 80.0, 800.0, seed=8)
    np.testing.assert_array_equal(a.phases, b.phases)
    np.testing.assert_array_equal(a.value(x), b.value(x))
    np.testing.assert_array_equal(a.curvature(x), b.curvature(x))
    assert a.variance == c.variance  # same spectrum, same grid
    assert np.max(np.abs(a.value(x) - c.value(x))) > 0.5 * math.sqrt(a.variance)


@pytest.mark.parametrize("name", ["fra-1", "german-high", "china-hs"])
def test_interpolated_sample_matches_direct_sum(name: str) -> None:
    lambda_min, lambda_max = BANDS[name]
    sample = SpectralSample(name, lambda_min, lambda_max, 1_200.0, seed=11)
    x = np.random.default_rng(0).uniform(-300.0, 2.5 * sample.period, size=4000)
    for fast, direct in [
        (sample.value, sample.direct_value),
        (sample.slope, sample.direct_slope),
        (sample.curvature, sample.direct_curvature),
    ]:
        exact = direct(x)
        scale = math.sqrt(np.mean(exact**2))
        assert np.max(np.abs(fast(x) - exact)) < 1e-5 * scale
    # periodic, of the stated period; shapes kept
    np.testing.assert_allclose(
        sample.value(x + sample.period),
        sample.value(x),
        rtol=0,
        atol=1e-12 * math.sqrt(sample.variance),
    )
    assert sample.value(x.reshape(40, 100)).shape == (40, 100)
    assert np.ndim(sample.value(3.0)) == 0


def test_sample_slope_is_derivative_of_value() -> None:
    sample = SpectralSample("fra-4", 1.524, 304.8, 500.0, seed=2)
    x = np.linspace(10.0, 400.0, 2001)
    h = 1e-4
    numeric = (sample.direct_value(x + h) - sample.direct_value(x - h)) / (2 * h)
    exact = sample.direct_slope(x)
    assert np.max(np.abs(numeric - exact)) < 1e-6 * np.max(np.abs(exact))
    numeric2 = (sample.direct_slope(x + h) - sample.direct_slope(x - h)) / (2 * h)
    assert np.max(np.abs(numeric2 - sample.direct_curvature(x))) < 1e-5 * np.max(np.abs(numeric2))


# --- harmonic and none --------------------------------------------------------------------


def test_harmonic_closed_forms() -> None:
    amplitude, wavelength, phase = 2e-3, 20.0, 0.3
    profile = Harmonic(amplitude, wavelength, phase)
    x = np.array([-7.0, 0.0, 3.1, 12.5, 41.0])
    w = TWO_PI / wavelength
    np.testing.assert_allclose(profile.value(x), amplitude * np.cos(w * x + phase), rtol=1e-14)
    np.testing.assert_allclose(
        profile.slope(x), -amplitude * w * np.sin(w * x + phase), rtol=1e-13, atol=1e-18
    )
    np.testing.assert_allclose(
        profile.curvature(x), -amplitude * w**2 * np.cos(w * x + phase), rtol=1e-13
    )
    assert profile.value(-phase / w) == pytest.approx(amplitude, rel=1e-14)
    built = make_irregularity(
        {"model": "harmonic", "amplitude": amplitude, "wavelength": wavelength, "phase": phase},
        None,
        100.0,
    )
    assert built == profile


def test_none_is_zero() -> None:
    profile = make_irregularity({"model": "none"}, None, 100.0)
    assert isinstance(profile, NoIrregularity)
    x = np.linspace(0, 10, 12).reshape(3, 4)
    for f in (profile.value, profile.slope, profile.curvature):
        out = f(x)
        assert out.shape == (3, 4) and not np.any(out)


def test_factory_builds_psd_sample() -> None:
    profile = make_irregularity(
        {"model": "psd", "spectrum": "china-hs", "wavelengths": [2.0, 200.0], "seed": 5},
        None,
        1500.0,
    )
    assert isinstance(profile, SpectralSample)
    assert profile.period >= 1500.0
    again = SpectralSample("china-hs", 2.0, 200.0, 1500.0, seed=5)
    x = np.linspace(0, 1500, 101)
    np.testing.assert_array_equal(profile.value(x), again.value(x))


# --- file profiles ------------------------------------------------------------------------


def write_sine(path: pathlib.Path, sep: str = ",", header: bool = True) -> tuple[float, float]:
    amplitude, wavelength = 1e-3, 5.0
    x = np.arange(0.0, 20.0 + 1e-9, 0.05)
    lines = ["x_m, r_m"] if header else []
    lines += [f"{xi:.17g}{sep}{amplitude * math.sin(TWO_PI * xi / wavelength):.17g}" for xi in x]
    path.write_text("\n".join(lines) + "\n")
    return amplitude, wavelength


@pytest.mark.parametrize(
    ("sep", "header"), [(",", True), ("  ", False), ("\t", True), (", ", False)]
)
def test_file_profile_reproduces_a_sine(tmp_path: pathlib.Path, sep: str, header: bool) -> None:
    file = tmp_path / "profile.csv"
    amplitude, wavelength = write_sine(file, sep, header)
    profile = make_irregularity({"model": "file", "path": "profile.csv"}, tmp_path, 100.0)
    assert isinstance(profile, FileProfile)
    assert profile.x_range == (0.0, pytest.approx(20.0))
    w = TWO_PI / wavelength
    x = np.linspace(0.5, 19.5, 997)  # off the grid, away from the not-a-knot ends
    np.testing.assert_allclose(profile.value(x), amplitude * np.sin(w * x), rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        profile.slope(x), amplitude * w * np.cos(w * x), rtol=0, atol=1e-5 * amplitude * w
    )
    np.testing.assert_allclose(
        profile.curvature(x),
        -amplitude * w**2 * np.sin(w * x),
        rtol=0,
        atol=1e-3 * amplitude * w**2,
    )
    xe = np.linspace(0.0, 20.0, 401)  # the whole range, ends included
    np.testing.assert_allclose(profile.value(xe), amplitude * np.sin(w * xe), rtol=0, atol=1e-7)


def test_file_profile_warns_once_outside(tmp_path: pathlib.Path) -> None:
    file = tmp_path / "p.txt"
    write_sine(file)
    profile = FileProfile(file)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        inside = profile.value(np.array([1.0, 2.0]))
        assert not caught
        x = np.array([-1.0, 1.0, 25.0])
        values = profile.value(x)
        slopes = profile.slope(x)
        curvatures = profile.curvature(x)
        profile.value(30.0)
    assert len(caught) == 1
    assert "r = 0 is used outside it" in str(caught[0].message)
    assert np.all(inside != 0.0)
    for out in (values, slopes, curvatures):
        assert out[0] == 0.0 and out[2] == 0.0 and out[1] != 0.0


def test_file_path_absolute_and_relative_to_cwd(
    tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """An absolute path, and a relative one read from the working directory when the case has
    no folder: both read the file's profile (the sine written, to the spline's 1e-9 m)."""
    file = tmp_path / "p.csv"
    amplitude, wavelength = write_sine(file)
    x = np.linspace(1.0, 19.0, 37)
    sine = amplitude * np.sin(TWO_PI * x / wavelength)
    absolute = make_irregularity({"model": "file", "path": str(file)}, None, 1.0)
    assert isinstance(absolute, FileProfile)
    np.testing.assert_allclose(absolute.value(x), sine, rtol=0, atol=1e-9)
    monkeypatch.chdir(tmp_path)
    relative = make_irregularity({"model": "file", "path": "p.csv"}, None, 1.0)
    np.testing.assert_allclose(relative.value(x), sine, rtol=0, atol=1e-9)
    # not the working directory's file when the case has a folder: that folder's
    other = tmp_path / "other"
    other.mkdir()
    (other / "p.csv").write_text("x_m, r_m\n0, 0.002\n5, 0.002\n10, 0.002\n20, 0.002\n")
    from_folder = make_irregularity({"model": "file", "path": "p.csv"}, other, 1.0)
    assert abs(float(from_folder.value(np.array([10.0]))[0]) - 0.002) < 1e-12


# --- bad input ------------------------------------------------------------------------------


def raises_case_error(cfg: dict, base_dir: pathlib.Path | None = None) -> CaseError:
    with pytest.raises(CaseError, match=r"^irregularity\.") as info:
        make_irregularity(cfg, base_dir, 500.0)
    error = info.value
    assert str(error) == f"{error.key}: {error.message}"
    return error


def test_missing_file(tmp_path: pathlib.Path) -> None:
    error = raises_case_error({"model": "file", "path": "nothere.csv"}, tmp_path)
    assert error.key == "irregularity.path"
    assert error.message == f"file not found: {(tmp_path / 'nothere.csv').resolve()}"


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("x,r\n0,0\n1,0\n2,0\n", "{path}: 3 points, at least 4 needed"),
        ("", "{path}: 0 points, at least 4 needed"),
        ("x r\n0 0\n1 abc\n2 0\n3 0\n", "{path} line 3: expected two numbers x, r, got '1 abc'"),
        ("0 0\n1 0\n2 0 5\n3 0\n", "{path} line 3: expected two numbers x, r, got '2 0 5'"),
        ("x,r\nx,r\n0,0\n", "{path} line 2: expected two numbers x, r, got 'x,r'"),
        (
            "x,r\n0,0\n2,0\n1,0\n3,0\n",
            "{path} line 4: x = 1 m does not increase (previous x = 2 m)",
        ),
        ("0,0\n1,0\n1,0\n3,0\n", "{path} line 3: x = 1 m does not increase (previous x = 1 m)"),
        ("0,0\n1,0\n3,0\n2,0\n5,0\n",
         "{path} line 4: x = 2 m does not increase (previous x = 3 m)"),
        ("0,0\n1,nan\n2,0\n3,0\n", "{path} line 2: x and r must be finite"),
    ],
)
def test_bad_profile_file(tmp_path: pathlib.Path, content: str, message: str) -> None:
    file = tmp_path / "bad.csv"
    file.write_text(content)
    error = raises_case_error({"model": "file", "path": "bad.csv"}, tmp_path)
    assert error.key == "irregularity.path"
    assert error.message == message.format(path=file.resolve())


@pytest.mark.parametrize(
    ("cfg", "key", "message"),
    [
        (
            {"model": "psd", "spectrum": "xyz", "wavelengths": [2.0, 200.0], "seed": 1},
            "irregularity.spectrum",
            "unknown spectrum 'xyz'; choose one of fra-1, fra-2, fra-3, fra-4, fra-5, fra-6, "
            "german-low, german-high, china-hs, german-low-cross-level, german-high-cross-level",
        ),
        (
            {"model": "psd", "spectrum": "fra-3", "wavelengths": [200.0, 2.0], "seed": 1},
            "irregularity.wavelengths",
            "must satisfy 0 < min < max, got [200, 2]",
        ),
        (
            {"model": "psd", "spectrum": "fra-3", "wavelengths": [0.0, 2.0], "seed": 1},
            "irregularity.wavelengths",
            "must satisfy 0 < min < max, got [0, 2]",
        ),
        (
            {"model": "psd", "spectrum": "fra-3", "wavelengths": [5.0, 5.0], "seed": 1},
            "irregularity.wavelengths",
            "must satisfy 0 < min < max, got [5, 5]",
        ),
        (
            {"model": "psd", "spectrum": "fra-3", "wavelengths": [5.0], "seed": 1},
            "irregularity.wavelengths",
            "must be two numbers [min, max] (m), got [5.0]",
        ),
        (
            {"model": "psd", "spectrum": "fra-3", "wavelengths": [2.0, 200.0], "seed": -1},
            "irregularity.seed",
            "must be an integer >= 0, got -1",
        ),
        (
            {"model": "psd", "spectrum": "fra-3", "wavelengths": [2.0, 200.0]},
            "irregularity.seed",
            "missing",
        ),
        (
            {"model": "harmonic", "amplitude": 1e-3, "wavelength": 0.0},
            "irregularity.wavelength",
            "must be > 0 m, got 0",
        ),
        (
            {"model": "harmonic", "amplitude": "1mm", "wavelength": 20.0},
            "irregularity.amplitude",
            "must be a finite number, got '1mm'",
        ),
        (
            {"model": "harmonic", "amplitude": 1e-3, "wavelength": 20.0, "seed": 1},
            "irregularity.seed",
            "not a key of model 'harmonic'",
        ),
        (
            {"model": "wavy"},
            "irregularity.model",
            "unknown model 'wavy'; choose one of none, harmonic, psd, file",
        ),
        ({"model": "file"}, "irregularity.path", "missing"),
        # the factory's own checks (the case schema fills or refuses these first; the
        # factory is public): every message whole
        ({"model": "harmonic", "wavelength": 20.0}, "irregularity.amplitude", "missing"),
        ({"model": "psd", "wavelengths": [2.0, 200.0], "seed": 1}, "irregularity.spectrum",
         "missing"),
        ({"model": "psd", "spectrum": "fra-3", "seed": 1}, "irregularity.wavelengths",
         "missing"),
        ({"model": "psd", "spectrum": "fra-3", "wavelengths": ["1", 80.0], "seed": 1},
         "irregularity.wavelengths", "must be two numbers [min, max] (m), got ['1', 80.0]"),
        ({"model": "psd", "spectrum": "fra-3", "wavelengths": [2.0, math.inf], "seed": 1},
         "irregularity.wavelengths", "must satisfy 0 < min < max, got [2, inf]"),
        ({"model": "psd", "spectrum": "fra-3", "wavelengths": [2.0, 200.0], "seed": True},
         "irregularity.seed", "must be an integer >= 0, got True"),
        ({"model": "psd", "spectrum": "fra-3", "wavelengths": [2.0, 200.0], "seed": 1.5},
         "irregularity.seed", "must be an integer >= 0, got 1.5"),
        ({"model": "psd", "spectrum": "german-low", "wavelengths": [79.9, 80.0], "seed": 1},
         "irregularity.wavelengths", "[79.9, 80] m: the wavelength band holds no wavenumber of "
         "the grid (spacing 2 pi / period over 500 m of track): a wider band"),
        ({"model": "file", "path": 5}, "irregularity.path", "must be a file name, got 5"),
        ({"model": "file", "path": ""}, "irregularity.path", "must be a file name, got ''"),
    ],
)
def test_bad_config(cfg: dict, key: str, message: str) -> None:
    error = raises_case_error(cfg)
    assert error.key == key
    assert error.message == message


def test_german_cross_level_is_the_angle_spectrum_times_the_rolling_circle_distance() -> None:
    """The source gives the cross-level angle's PSD with b = 0.75 m (half the distance of the
    rolling circles), ``A_v b^-2 W_c^2 W^2 / ((W^2+W_r^2)(W^2+W_c^2)(W^2+W_s^2))``; the height
    difference of the rails is ``2 b theta``. Hand values at two wavenumbers; its RMS over
    1-80 m by quadrature (1.759 mm low, 2.879 mm high)."""
    from scipy.integrate import quad

    b, wc, wr, ws = 0.75, 0.8246, 0.0206, 0.4380
    for name, av in (("german-low-cross-level", 4.032e-7), ("german-high-cross-level", 1.080e-6)):
        for w in (0.05, 1.3):
            theta = av / b**2 * wc**2 * w**2 / ((w**2 + wr**2) * (w**2 + wc**2) * (w**2 + ws**2))
            assert SPECTRA[name](np.array([w]))[0] == pytest.approx((2 * b) ** 2 * theta,
                                                                     rel=1e-13)
    rms = {n: np.sqrt(quad(SPECTRA[n], 2 * np.pi / 80, 2 * np.pi, limit=200)[0])
           for n in ("german-low-cross-level", "german-high-cross-level")}
    assert rms["german-low-cross-level"] == pytest.approx(1.759e-3, rel=1e-3)
    assert rms["german-high-cross-level"] == pytest.approx(2.879e-3, rel=1e-3)


def test_rails_with_a_cross_level_spectrum() -> None:
    """``rails = "cross-level"``: the mean of the two rails is the vertical sample of the seed
    (as with ``rails = "same"``), their difference a sample of the cross-level spectrum with
    the next seed, whose variance over a period is ``sum S_c(W_k) dW``."""
    import ttbs
    from ttbs.excitation.irregularity import SpectralSample
    from ttbs.model.system import rail_profiles

    base = {"train": {"speed_kmh": 300.0, "vehicles": [{"type": "ice3-coach"}]},
            "track": {"model": "layered3d"},
            "bridge": {"model": "girder3d", "spans": [32.0], "section": {
                "E": 3.45e10, "G": 1.44e10, "A": 8.89, "Iy": 10.95, "Iz": 95.0, "J": 24.0,
                "mass": 33900.0, "mass_polar": 4.0e5}}}
    irr = {"model": "psd", "spectrum": "german-low", "wavelengths": [1.0, 80.0], "seed": 7}
    case = ttbs.load_case({**base, "irregularity": {**irr, "rails": "cross-level"}})
    same = ttbs.load_case({**base, "irregularity": {**irr, "rails": "same"}})
    left, right = rail_profiles(case, 400.0)
    mean = rail_profiles(same, 400.0)[0]
    x = np.linspace(0.0, 400.0, 4001)
    np.testing.assert_allclose(0.5 * (left.value(x) + right.value(x)), mean.value(x),
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(0.5 * (left.curvature(x) + right.curvature(x)),
                               mean.curvature(x), rtol=0, atol=1e-12)
    c = SpectralSample("german-low-cross-level", 1.0, 80.0, 400.0, 8)
    xs = np.linspace(0.0, c.period, 200001)[:-1]
    diff = left.value(xs) - right.value(xs)
    np.testing.assert_allclose(diff, c.value(xs), rtol=0, atol=1e-15)
    # slope and curvature are those of the same sum (what the contacts' dashpots and the
    # smoothness checks read)
    np.testing.assert_allclose(left.slope(x) - right.slope(x), c.slope(x), rtol=0, atol=1e-15)
    np.testing.assert_allclose(left.curvature(x) - right.curvature(x), c.curvature(x),
                               rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(0.5 * (left.slope(x) + right.slope(x)), mean.slope(x),
                               rtol=0, atol=1e-15)
    assert np.mean(diff**2) == pytest.approx(np.sum(c.psd) * c.dW, rel=1e-6)


@pytest.mark.parametrize(("irr", "text"), [
    ({"rails": "cross-level", "spectrum": "fra-6"}, "no cross-level spectrum goes with 'fra-6'"),
    ({"rails": "same", "cross_level": "german-low-cross-level"},
     'only with rails = "cross-level"'),
    ({"rails": "cross-level", "cross_level": "german-lo"}, "unknown spectrum 'german-lo'"),
])
def test_bad_cross_level(irr, text) -> None:
    import ttbs
    from ttbs.errors import CaseError

    cfg = {"model": "psd", "spectrum": "german-low", "wavelengths": [1.0, 80.0], **irr}
    with pytest.raises(CaseError, match="cross") as exc:
        ttbs.load_case({"train": {"speed_kmh": 300.0, "vehicles": [{"type": "ice3-coach"}]},
                        "irregularity": cfg})
    assert text in exc.value.message and exc.value.key.startswith("irregularity")


@pytest.mark.parametrize("rails", ["independent", "cross-level"])
def test_a_misspelt_spectrum_is_named_when_the_case_loads(rails) -> None:
    """The spectrum is checked before the cross-level spectrum that goes with it (a misspelt
    spectrum with ``rails = "cross-level"`` was reported as ``irregularity.cross_level``)."""
    import ttbs
    from ttbs.errors import CaseError

    cfg = {"model": "psd", "spectrum": "german-lo", "rails": rails}
    with pytest.raises(CaseError) as exc:
        ttbs.load_case({"train": {"speed_kmh": 300.0, "vehicles": [{"type": "ice3-coach"}]},
                        "irregularity": cfg})
    assert exc.value.key == "irregularity.spectrum"
    assert exc.value.message.startswith("unknown spectrum 'german-lo'; choose one of fra-1, ")


# --- the factory's defaults and boundaries, found by mutation testing ----------------------


def test_factory_defaults_no_model_and_phase_zero() -> None:
    """No ``model``: no irregularity. A harmonic without ``phase`` starts at its crest,
    ``r(0) = A``, and a wavelength below 1 m is as good as any: ``r(lambda / 4) = 0``."""
    assert isinstance(make_irregularity({}, None, 10.0), NoIrregularity)
    h = make_irregularity({"model": "harmonic", "amplitude": 2e-3, "wavelength": 0.5}, None,
                          10.0)
    assert float(h.value(0.0)) == 2e-3
    assert abs(float(h.value(0.125))) < 1e-18
    assert float(h.slope(0.0)) == 0.0


def test_seed_zero_is_a_seed() -> None:
    """``seed = 0`` is valid (>= 0) and is numpy's seed 0."""
    cfg = {"model": "psd", "spectrum": "german-low", "wavelengths": [1.0, 80.0], "seed": 0}
    p = make_irregularity(cfg, None, 200.0)
    x = np.linspace(0.0, 200.0, 11)
    np.testing.assert_array_equal(p.value(x),
                                  SpectralSample("german-low", 1.0, 80.0, 200.0, 0).value(x))


@pytest.mark.parametrize("wavelength", [0.0, -2.0, math.inf, math.nan])
def test_harmonic_refuses_a_wavelength_that_is_not_positive_and_finite(wavelength) -> None:
    with pytest.raises(ValueError, match=r"^wavelength must be a finite number > 0 m, got "):
        Harmonic(1e-3, wavelength)
    assert Harmonic(1e-3, 0.5).wavenumber == pytest.approx(4 * math.pi, rel=1e-15)


def test_profiles_return_floats_for_integer_positions() -> None:
    """Every profile returns floats of the positions' shape, integer positions too."""
    x = np.arange(6).reshape(2, 3)
    for p in (NoIrregularity(), Harmonic(1e-3, 4.0)):
        for f in (p.value, p.slope, p.curvature):
            out = f(x)
            assert out.dtype == np.float64 and out.shape == (2, 3)


def test_file_profile_ends_inside_mixed_points_and_a_blank_line(tmp_path: pathlib.Path
                                                                 ) -> None:
    """The file's first and last points are inside (their r, no warning); a blank line in
    the middle is skipped, not the end of the data; of points inside and outside together,
    those inside keep their values; the warning names the range in order."""
    file = tmp_path / "p.csv"
    file.write_text("x, r\n0, 1e-3\n1, 2e-3\n\n2, 3e-3\n3, 2e-3\n4, 1e-3\n")
    p = FileProfile(file)
    assert p.x_range == (0.0, 4.0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        np.testing.assert_allclose(p.value(np.array([0.0, 2.0, 4.0])), [1e-3, 3e-3, 1e-3],
                                   rtol=1e-12)
        assert not caught
        out = p.value(np.array([-1.0, 2.0, 5.0]))
    np.testing.assert_allclose(out, [0.0, 3e-3, 0.0], rtol=1e-12)
    (w,) = caught
    assert str(w.message) == (f"irregularity profile {file.resolve()} covers x = 0 .. 4 m; "
                              "r = 0 is used outside it")
    assert w.category is UserWarning


def test_file_that_is_not_text(tmp_path: pathlib.Path) -> None:
    file = tmp_path / "p.bin"
    file.write_bytes(b"\xff\xfe\x00x,r\n")
    error = raises_case_error({"model": "file", "path": "p.bin"}, tmp_path)
    assert error.key == "irregularity.path"
    assert error.message.startswith(f"cannot read {file.resolve()}: ")
    assert "codec can't decode" in error.message


def test_sample_is_the_documented_sum_term_by_term() -> None:
    """The sample is ``sum_k a_k cos(W_k x + phi_k)`` with ``W_k = k dW``, ``dW = 2 pi /
    period``, ``k`` from ``m + 1`` to ``floor(period / lambda_min)``, ``a_k = sqrt(2 S dW)``
    and the phases ``numpy.random.default_rng(seed).uniform(0, 2 pi, K)``: rebuilt here from
    that recipe, it equals the sample to the spline's accuracy (5e-9 of the RMS measured);
    the seed is kept."""
    s = SpectralSample("german-low", 1.0, 80.0, 200.0, 3)
    assert s.period == 200.0 and s.seed == 3
    k = np.arange(3, math.floor(200.0 / 1.0) + 1)
    np.testing.assert_allclose(s.wavenumbers, k * TWO_PI / 200.0, rtol=1e-15)
    phases = np.random.default_rng(3).uniform(0.0, TWO_PI, k.size)
    np.testing.assert_array_equal(s.phases, phases)
    a = np.sqrt(2 * SPECTRA["german-low"](s.wavenumbers) * TWO_PI / 200.0)
    x = np.linspace(0.0, 200.0, 3001)
    r = np.cos(np.outer(x, s.wavenumbers) + phases) @ a
    assert np.abs(s.value(x) - r).max() < 2e-8 * math.sqrt(s.variance)


@pytest.mark.parametrize(("length", "period"), [(0.0, 120.0), (10.0, 120.0), (120.0, 120.0),
                                                 (121.0, 200.0), (200.0, 200.0)])
def test_period_is_the_least_half_odd_multiple_of_lambda_max(length, period) -> None:
    """``period = (m + 1/2) lambda_max`` with the least integer ``m >= 1`` that makes it at
    least ``length``."""
    assert SpectralSample("german-low", 1.0, 80.0, length, 1).period == period


def test_a_band_of_one_wavenumber_is_a_sample() -> None:
    """Over 10 m the period is 120 m; between 50 and 80 m lies one harmonic of it, 60 m: a
    sample of one cosine, its variance ``S(W) dW``."""
    s = SpectralSample("german-low", 50.0, 80.0, 10.0, 1)
    np.testing.assert_allclose(s.wavenumbers, [TWO_PI / 60.0], rtol=1e-15)
    assert s.variance == pytest.approx(float(SPECTRA["german-low"](s.wavenumbers)[0])
                                       * TWO_PI / 120.0, rel=1e-15)


@pytest.mark.parametrize(("args", "message"), [
    (("german-lo", 1.0, 80.0, 10.0), "unknown spectrum 'german-lo'; choose one of fra-1"),
    (("german-low", 0.0, 80.0, 10.0), "wavelengths must be 0 < lambda_min < lambda_max, got "
     "0.0, 80.0"),
    (("german-low", 80.0, 80.0, 10.0), "wavelengths must be 0 < lambda_min < lambda_max, got "
     "80.0, 80.0"),
    (("german-low", 1.0, math.inf, 10.0), "wavelengths must be 0 < lambda_min < lambda_max, "
     "got 1.0, inf"),
    (("german-low", 1.0, 80.0, -1.0), "length must be a finite number >= 0 m, got -1.0"),
    (("german-low", 1.0, 80.0, math.inf), "length must be a finite number >= 0 m, got inf"),
    (("german-low", 79.9, 80.0, 10.0), "the wavelength band holds no wavenumber of the grid"),
])
def test_sample_refuses_bad_arguments(args, message) -> None:
    with pytest.raises(ValueError, match="^" + re.escape(message)):
        SpectralSample(*args, seed=1)
    with pytest.raises(ValueError, match=r"^points_per_wavelength must be >= 8, got 7$"):
        SpectralSample("german-low", 1.0, 80.0, 10.0, 1, points_per_wavelength=7)
    SpectralSample("german-low", 1.0, 80.0, 0.5, 1, points_per_wavelength=8)  # all allowed


def test_sample_accuracy_at_short_wavelengths_and_across_its_period() -> None:
    """The splines' grid counts ``points_per_wavelength`` points per shortest wavelength
    (0.25 m here: the interpolated sample equals the direct sum to 1.6e-9 of its RMS,
    measured); the splines are periodic, so the curvature stays as accurate at the ends of
    the period (5.5e-8 of its largest value measured, 5.4e-7 with not-a-knot ends); the
    direct sums keep the positions' shape."""
    s = SpectralSample("german-low", 0.25, 20.0, 50.0, 3)
    x = np.linspace(0.0, s.period, 4001)
    assert np.abs(s.value(x) - s.direct_value(x)).max() < 1e-8 * math.sqrt(s.variance)
    s = SpectralSample("german-low", 1.0, 80.0, 200.0, 3)
    xe = np.concatenate([np.linspace(0.0, 0.5, 201), np.linspace(s.period - 0.5, s.period,
                                                                 201)])
    big = np.abs(s.direct_curvature(np.linspace(0.0, s.period, 4001))).max()
    assert np.abs(s.curvature(xe) - s.direct_curvature(xe)).max() < 2e-7 * big
    grid = np.arange(6.0).reshape(2, 3)
    for f in (s.direct_value, s.direct_slope, s.direct_curvature):
        assert f(grid).shape == (2, 3)


def test_the_compiled_evaluation_is_the_spline_and_the_sum() -> None:
    """Arrays of 64 points or more are evaluated by the compiled kernel
    (``_uniform_cubic``, the interval found by a product on the uniform grid), shorter ones
    through ``CubicSpline``: both the same spline, at random points, on the knots (where a
    rounding may pick the neighbouring interval), at negative and multi-period abscissae, far
    away (1e20 m: the remainder exact there, where a product loses it) and not finite;
    and both the direct sum of the terms to the spline's interpolation error. Measured:
    2e-16 of the largest value between the two evaluations (bound 1e-13); 1.0e-9 against
    the direct sum (bound 1e-8, the spline's own interpolation error). Catches
    an interval off by one, the coefficients read in the wrong order, the periodic wrap."""
    from ttbs.excitation import irregularity as irr_mod

    s = SpectralSample("german-low", 1.0, 80.0, 300.0, seed=5)
    knots = s._splines[0].x
    rng = np.random.default_rng(2)
    x = np.concatenate([rng.uniform(-2 * s.period, 3 * s.period, 4000), knots[:300],
                        -knots[1:300], [0.0, s.period, 2 * s.period],
                        [1e20, -1e20, 1e16, -3e15, 1e4 * s.period, -1.0001e4 * s.period]])
    assert len(x) >= irr_mod.COMPILED_FROM
    for which, f in enumerate((s.value, s.slope, s.curvature)):
        ref = s._splines[which](np.mod(x, s.period))
        got = f(x)
        scale = np.abs(ref).max()
        assert np.abs(got - ref).max() <= 1e-13 * scale, which
        short = np.array([f(x[i : i + 1])[0] for i in range(0, 200, 7)])  # CubicSpline's path
        np.testing.assert_allclose(short, got[0:200:7], rtol=0, atol=1e-13 * scale)
    bad = np.concatenate([[np.nan, np.inf, -np.inf], np.zeros(100)])
    assert np.isnan(s.value(bad)[:3]).all()  # not a position: NaN, as CubicSpline's
    xs = rng.uniform(0.0, 300.0, 200)
    direct = s.direct_value(xs)
    assert np.abs(s.value(xs) - direct).max() <= 1e-8 * np.abs(direct).max()
