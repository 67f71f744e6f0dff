"""Vertical track irregularity profiles ``r(x)``.

A profile gives the vertical irregularity ``r`` (m, upward positive, docs/method.md) of the
running surface at the track coordinate ``x`` (m), with its slope ``dr/dx`` (-) and its
curvature ``d2r/dx2`` (1/m); all three are vectorized over numpy arrays of ``x``. Every
wheelset sees the profile at its own ``x`` (docs/method.md).

Kinds (``[irregularity] model`` of a case file, docs/cases.md):

- ``"none"``: :class:`NoIrregularity`;
- ``"harmonic"``: :class:`Harmonic`, ``r = A cos(2 pi x / wavelength + phase)``;
- ``"psd"``: :class:`SpectralSample`, a sample of a spectrum of :mod:`ttbs.excitation.spectra`
  by the spectral representation;
- ``"file"``: :class:`FileProfile`, (x, r) read from a text file.

:func:`make_irregularity` builds one from the validated ``[irregularity]`` table.
"""

from __future__ import annotations

import math
import pathlib
import warnings
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from numba import njit
from scipy.fft import next_fast_len
from scipy.interpolate import CubicSpline

from ttbs.errors import CaseError
from ttbs.excitation.spectra import SPECTRA, Spectrum

__all__ = [
    "FileProfile",
    "Harmonic",
    "Irregularity",
    "NoIrregularity",
    "SpectralSample",
    "Sum",
    "make_irregularity",
]

FloatArray = npt.NDArray[np.float64]


class Irregularity(ABC):
    """A vertical profile ``r(x)`` of the running surface.

    A new kind implements :meth:`value`, :meth:`slope` and :meth:`curvature`, each taking an
    array of ``x`` (m, any shape) and returning a float array of the same shape. The three
    must be consistent (slope the derivative of value, curvature that of slope) to the
    accuracy the kind documents.
    """

    @abstractmethod
    def value(self, x: npt.ArrayLike) -> FloatArray:
        """Irregularity ``r(x)`` (m, upward positive) at ``x`` (m)."""

    @abstractmethod
    def slope(self, x: npt.ArrayLike) -> FloatArray:
        """Slope ``dr/dx`` (-) at ``x`` (m)."""

    @abstractmethod
    def curvature(self, x: npt.ArrayLike) -> FloatArray:
        """Curvature ``d2r/dx2`` (1/m) at ``x`` (m)."""


@dataclass(frozen=True)
class NoIrregularity(Irregularity):
    """A perfectly smooth track: ``r = 0`` everywhere."""

    def value(self, x: npt.ArrayLike) -> FloatArray:
        return np.zeros_like(np.asarray(x, dtype=float))

    def slope(self, x: npt.ArrayLike) -> FloatArray:
        return np.zeros_like(np.asarray(x, dtype=float))

    def curvature(self, x: npt.ArrayLike) -> FloatArray:
        return np.zeros_like(np.asarray(x, dtype=float))


@dataclass(frozen=True)
class Harmonic(Irregularity):
    """A harmonic profile ``r(x) = amplitude * cos(2 pi x / wavelength + phase)``.

    Parameters
    ----------
    amplitude
        Amplitude ``A`` (m).
    wavelength
        Wavelength (m), > 0.
    phase
        Phase (rad) at ``x = 0``.
    """

    amplitude: float
    wavelength: float
    phase: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.wavelength) and self.wavelength > 0.0):
            raise ValueError(f"wavelength must be a finite number > 0 m, got {self.wavelength}")

    @property
    def wavenumber(self) -> float:
        """Angular wavenumber ``2 pi / wavelength`` (rad/m)."""
        return 2.0 * math.pi / self.wavelength

    def _angle(self, x: npt.ArrayLike) -> FloatArray:
        return self.wavenumber * np.asarray(x, dtype=float) + self.phase

    def value(self, x: npt.ArrayLike) -> FloatArray:
        return self.amplitude * np.cos(self._angle(x))

    def slope(self, x: npt.ArrayLike) -> FloatArray:
        return -self.amplitude * self.wavenumber * np.sin(self._angle(x))

    def curvature(self, x: npt.ArrayLike) -> FloatArray:
        return -self.amplitude * self.wavenumber**2 * np.cos(self._angle(x))


class SpectralSample(Irregularity):
    """A sample of a one-sided PSD by the spectral representation.

    ``r(x) = sum_k a_k cos(W_k x + phi_k)`` with ``a_k = sqrt(2 S(W_k) dW)``, the phases
    ``phi_k`` uniform in ``[0, 2 pi)`` drawn in increasing ``k`` from
    ``numpy.random.default_rng(seed)``, and the wavenumbers on the uniform grid
    ``W_k = k dW``, ``dW = 2 pi / period``, so that the profile has exactly the period
    ``period``. Its variance over one period is exactly ``sum_k S(W_k) dW``
    (:attr:`variance`), which tends to the integral of S over the band as the period grows.

    Choice of the grid [design]: the period is ``(m + 1/2) lambda_max`` with the smallest
    integer ``m >= 1`` that makes it at least ``length``. Then the cells
    ``[W_k - dW/2, W_k + dW/2]`` of the terms start exactly at ``W_min = 2 pi / lambda_max``
    and the sum is the midpoint rule of the band integral at the low-wavenumber end, where
    the spectra are largest. Terms are kept for ``W_min < W_k <= W_max = 2 pi / lambda_min``.

    Evaluation [design]: r, dr/dx and d2r/dx2 are computed exactly (to rounding) on a uniform
    grid of one period, of at least ``points_per_wavelength`` points per shortest wavelength,
    by inverse real FFTs (the ``W_k`` are harmonics of the period), and each is interpolated
    by its own periodic cubic spline (C2) at ``x mod period``. The interpolation error of a
    term of wavenumber ``W`` is about ``(5/384) (W h)^4`` of its amplitude (grid step ``h``),
    ``1.2e-6`` at the shortest wavelength with the default 64 points: far below the
    statistical scatter of a sample. :meth:`direct_value`, :meth:`direct_slope` and
    :meth:`direct_curvature` give the direct sums, to check it. Memory: about 100 bytes per
    grid point (``points_per_wavelength * period / lambda_min`` points).

    Parameters
    ----------
    spectrum
        One-sided PSD ``S(W)`` (m^2/(rad/m) of W in rad/m), or a name of ``SPECTRA``.
    lambda_min, lambda_max
        Wavelength band (m), ``0 < lambda_min < lambda_max``.
    length
        Length (m) of track the train covers; the period is at least this long, so no
        wheelset sees the profile repeat.
    seed
        Seed of ``numpy.random.default_rng`` for the phases, >= 0.
    points_per_wavelength
        Grid points per shortest wavelength ``lambda_min`` for the splines, >= 8.

    References
    ----------
    .. [1] M. Shinozuka, G. Deodatis, "Simulation of stochastic processes by spectral
       representation", Applied Mechanics Reviews 44 (1991) 191-204.
    """

    def __init__(
        self,
        spectrum: Spectrum | str,
        lambda_min: float,
        lambda_max: float,
        length: float,
        seed: int,
        *,
        points_per_wavelength: int = 64,
    ) -> None:
        if isinstance(spectrum, str):
            if spectrum not in SPECTRA:
                raise ValueError(unknown_spectrum(spectrum))
            spectrum = SPECTRA[spectrum]
        if not (0.0 < lambda_min < lambda_max < math.inf):
            raise ValueError(
                f"wavelengths must be 0 < lambda_min < lambda_max, got {lambda_min}, {lambda_max}"
            )
        if not (0.0 <= length < math.inf):
            raise ValueError(f"length must be a finite number >= 0 m, got {length}")
        if points_per_wavelength < 8:
            raise ValueError(f"points_per_wavelength must be >= 8, got {points_per_wavelength}")
        self.lambda_min = float(lambda_min)
        self.lambda_max = float(lambda_max)
        self.seed = seed
        m = max(1, math.ceil(length / lambda_max - 0.5))
        self.period = (m + 0.5) * self.lambda_max
        """Period of the profile (m), >= ``length``."""
        self.dW = 2.0 * math.pi / self.period
        """Wavenumber step (rad/m)."""
        k = np.arange(m + 1, math.floor(self.period / self.lambda_min) + 1)
        if k.size == 0:
            raise ValueError("the wavelength band holds no wavenumber of the grid")
        self.wavenumbers: FloatArray = k * self.dW
        """Wavenumbers ``W_k`` (rad/m), increasing."""
        self.psd: FloatArray = np.asarray(spectrum(self.wavenumbers), dtype=float)
        """``S(W_k)`` (m^2/(rad/m))."""
        self.amplitudes: FloatArray = np.sqrt(2.0 * self.psd * self.dW)
        """Amplitudes ``a_k = sqrt(2 S(W_k) dW)`` (m)."""
        self.phases: FloatArray = np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi, k.size)
        """Phases ``phi_k`` (rad) in ``[0, 2 pi)``."""

        n = next_fast_len(
            max(
                math.ceil(points_per_wavelength * self.period / self.lambda_min), 2 * int(k[-1]) + 2
            ),
            real=True,
        )
        # irfft(c, n)[j] = (1/n) (c_0 + 2 Re sum_k c_k e^{2 pi i k j / n}) for 0 < k < n/2,
        # so c_k = (n/2) a_k e^{i phi_k} gives r(x_j) at x_j = j period / n.
        c = np.zeros(n // 2 + 1, dtype=complex)
        c[k] = 0.5 * n * self.amplitudes * np.exp(1j * self.phases)
        grid = np.linspace(0.0, self.period, n + 1)
        self._splines = tuple(
            _periodic_spline(grid, np.fft.irfft(c * factor, n))
            for factor in (1.0, 1j * _harmonics(n) * self.dW, -((_harmonics(n) * self.dW) ** 2))
        )
        # the coefficients an interval contiguous, for _uniform_cubic (one cache line a point)
        self._coefs = tuple(np.ascontiguousarray(sp.c.T) for sp in self._splines)

    @property
    def variance(self) -> float:
        """Variance of the sample over one period, ``sum_k S(W_k) dW`` (m^2)."""
        return float(np.sum(self.psd) * self.dW)

    def value(self, x: npt.ArrayLike) -> FloatArray:
        return self._evaluate(0, x)

    def slope(self, x: npt.ArrayLike) -> FloatArray:
        return self._evaluate(1, x)

    def curvature(self, x: npt.ArrayLike) -> FloatArray:
        return self._evaluate(2, x)

    def _evaluate(self, which: int, x: npt.ArrayLike) -> FloatArray:
        xs = np.asarray(x, dtype=float)
        spline = self._splines[which]
        if xs.ndim == 1 and len(xs) >= COMPILED_FROM:
            out = np.empty(len(xs))
            _uniform_cubic(self._coefs[which], spline.x, self.period, xs, out)
            return out
        return np.asarray(spline(np.mod(xs, self.period)), dtype=float)

    def direct_value(self, x: npt.ArrayLike, *, chunk: int = 4096) -> FloatArray:
        """``r(x)`` (m) by the direct sum over the terms (slow; for checks)."""
        return self._direct(x, chunk, lambda a: np.cos(a), 0)

    def direct_slope(self, x: npt.ArrayLike, *, chunk: int = 4096) -> FloatArray:
        """``dr/dx`` (-) by the direct sum over the terms (slow; for checks)."""
        return self._direct(x, chunk, lambda a: -np.sin(a), 1)

    def direct_curvature(self, x: npt.ArrayLike, *, chunk: int = 4096) -> FloatArray:
        """``d2r/dx2`` (1/m) by the direct sum over the terms (slow; for checks)."""
        return self._direct(x, chunk, lambda a: -np.cos(a), 2)

    def _direct(
        self, x: npt.ArrayLike, chunk: int, trig: Callable[[FloatArray], FloatArray], order: int
    ) -> FloatArray:
        xs = np.asarray(x, dtype=float)
        flat = xs.ravel()
        weights = self.amplitudes * self.wavenumbers**order
        out = np.empty_like(flat)
        for start in range(0, flat.size, chunk):
            part = flat[start : start + chunk]
            # reduce x mod the period first: the angle W_k x stays small, as on the grid
            angle = np.outer(np.mod(part, self.period), self.wavenumbers) + self.phases
            out[start : start + chunk] = trig(angle) @ weights
        return out.reshape(xs.shape)


def _harmonics(n: int) -> FloatArray:
    """Harmonic numbers ``0 .. n/2`` of an ``n``-point real FFT."""
    return np.arange(n // 2 + 1, dtype=float)


COMPILED_FROM = 64
"""Points from which the periodic sample's spline is evaluated by :func:`_uniform_cubic` (the
contact geometry of a block of steps: 15,360 points in 0.05 ms against 0.57 ms through
``CubicSpline``, whose interval search is the cost; measured on the default case)."""


@njit(cache=True, nogil=True)
def _uniform_cubic(c, knots, period, x, out):  # noqa: ANN001, ANN202  # pragma: no cover
    """``out[p] = s(x[p] mod period)`` for a cubic spline in ``scipy``'s ``PPoly`` coefficients,
    transposed (``c[i, 0..3]`` the coefficients of ``(x - knots[i])^3 .. ^0`` on interval
    ``i``) on the uniform ``knots`` of ``[0, period]``: the interval found by a product (the
    knots are ``linspace``'s, so a point within rounding of a knot may take the interval on
    its other side, where the C2 spline has the same value to rounding)."""
    n = c.shape[0]
    per_h = n / period
    far = 1e4 * period
    for p in range(x.shape[0]):
        xp = x[p]
        if -far <= xp <= far:  # the remainder by a product: to ulp(x), within [0, period]
            xp = xp - period * np.floor(xp / period)
        else:  # far away (or not finite): exact, as np.mod (numba's float %), slower
            xp = xp % period
            if xp != xp:  # NaN, inf
                out[p] = np.nan
                continue
        i = min(max(int(xp * per_h), 0), n - 1)
        t = xp - knots[i]
        out[p] = ((c[i, 0] * t + c[i, 1]) * t + c[i, 2]) * t + c[i, 3]


def _periodic_spline(grid: FloatArray, samples: FloatArray) -> CubicSpline:
    """Periodic C2 cubic spline through ``samples`` at ``grid[:-1]``, closing at ``grid[-1]``."""
    return CubicSpline(
        grid, np.append(samples, samples[0]), bc_type="periodic", extrapolate="periodic"
    )


@dataclass(frozen=True)
class Sum(Irregularity):
    """``a(x) + weight * b(x)``: a rail of a track given by its mean profile ``a`` and the
    height difference ``b`` of its rails (``weight = +-1/2``)."""

    a: Irregularity
    b: Irregularity
    weight: float

    def value(self, x: npt.ArrayLike) -> FloatArray:
        return self.a.value(x) + self.weight * self.b.value(x)

    def slope(self, x: npt.ArrayLike) -> FloatArray:
        return self.a.slope(x) + self.weight * self.b.slope(x)

    def curvature(self, x: npt.ArrayLike) -> FloatArray:
        return self.a.curvature(x) + self.weight * self.b.curvature(x)


class FileProfile(Irregularity):
    """A measured or given profile read from a text file.

    The file holds two columns, ``x`` (m, strictly increasing) and ``r`` (m), separated by a
    comma or white space; the first line may be a header (any line that is not two
    numbers), blank lines are skipped. At least 4 points. Between them the profile is the
    C2 cubic spline (``scipy.interpolate.CubicSpline``, not-a-knot ends); outside
    ``[x_first, x_last]`` r, slope and curvature are 0 and one warning is issued, the first
    time a point outside is requested.

    Parameters
    ----------
    path
        The file.

    Raises
    ------
    ttbs.errors.CaseError
        With key ``"irregularity.path"``: missing file, a line that is not two finite
        numbers (its line number named), fewer than 4 points, ``x`` not increasing.
    """

    def __init__(self, path: str | pathlib.Path) -> None:
        self.path = pathlib.Path(path).resolve()
        x, r = _read_profile(self.path)
        self.x_range = (float(x[0]), float(x[-1]))
        """First and last x of the file (m)."""
        spline = CubicSpline(x, r, bc_type="not-a-knot", extrapolate=False)
        self._splines = (spline, spline.derivative(1), spline.derivative(2))
        self._warned = False

    def value(self, x: npt.ArrayLike) -> FloatArray:
        return self._evaluate(0, x)

    def slope(self, x: npt.ArrayLike) -> FloatArray:
        return self._evaluate(1, x)

    def curvature(self, x: npt.ArrayLike) -> FloatArray:
        return self._evaluate(2, x)

    def _evaluate(self, which: int, x: npt.ArrayLike) -> FloatArray:
        xs = np.asarray(x, dtype=float)
        out = np.asarray(self._splines[which](xs), dtype=float)
        outside = (xs < self.x_range[0]) | (xs > self.x_range[1])
        if np.any(outside):
            if not self._warned:
                self._warned = True
                warnings.warn(
                    f"irregularity profile {self.path} covers x = {self.x_range[0]:g} .. "
                    f"{self.x_range[1]:g} m; r = 0 is used outside it",
                    UserWarning,
                    stacklevel=3,
                )
            out = np.where(outside, 0.0, out)
        return out


_PATH_KEY = "irregularity.path"


def _read_profile(path: pathlib.Path) -> tuple[FloatArray, FloatArray]:
    """Read the two columns x, r (m) of a profile file; raise CaseError on bad content."""
    if not path.is_file():
        raise CaseError(_PATH_KEY, f"file not found: {path}")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError(_PATH_KEY, f"cannot read {path}: {exc}") from exc
    rows: list[tuple[int, float, float]] = []
    first_content = True
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        fields = stripped.replace(",", " ").split()
        try:
            if len(fields) != 2:
                raise ValueError
            xv, rv = float(fields[0]), float(fields[1])
        except ValueError:
            if first_content:  # the header line
                first_content = False
                continue
            raise CaseError(
                _PATH_KEY, f"{path} line {number}: expected two numbers x, r, got {stripped!r}"
            ) from None
        first_content = False
        if not (math.isfinite(xv) and math.isfinite(rv)):
            raise CaseError(_PATH_KEY, f"{path} line {number}: x and r must be finite")
        if rows and xv <= rows[-1][1]:
            raise CaseError(
                _PATH_KEY,
                f"{path} line {number}: x = {xv:g} m does not increase "
                f"(previous x = {rows[-1][1]:g} m)",
            )
        rows.append((number, xv, rv))
    if len(rows) < 4:
        raise CaseError(_PATH_KEY, f"{path}: {len(rows)} points, at least 4 needed")
    data = np.array([(xv, rv) for _, xv, rv in rows])
    return data[:, 0], data[:, 1]


def unknown_spectrum(name: object) -> str:
    """The message for a spectrum name that is not one of :data:`SPECTRA`."""
    return f"unknown spectrum {name!r}; choose one of {', '.join(SPECTRA)}"


# --- the factory -------------------------------------------------------------------------


def _number(cfg: Mapping[str, Any], key: str, default: float | None = None) -> float:
    """A finite real of ``cfg[key]`` (bool excluded), or CaseError naming the key."""
    if key not in cfg:
        if default is not None:
            return default
        raise CaseError(f"irregularity.{key}", "missing")
    value = cfg[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise CaseError(f"irregularity.{key}", f"must be a finite number, got {value!r}")
    return float(value)


def _build_none(
    cfg: Mapping[str, Any], base_dir: pathlib.Path | None, length: float
) -> Irregularity:
    return NoIrregularity()


def _build_harmonic(
    cfg: Mapping[str, Any], base_dir: pathlib.Path | None, length: float
) -> Irregularity:
    amplitude = _number(cfg, "amplitude")
    wavelength = _number(cfg, "wavelength")
    phase = _number(cfg, "phase", default=0.0)
    if wavelength <= 0.0:
        raise CaseError("irregularity.wavelength", f"must be > 0 m, got {wavelength:g}")
    return Harmonic(amplitude=amplitude, wavelength=wavelength, phase=phase)


def _build_psd(
    cfg: Mapping[str, Any], base_dir: pathlib.Path | None, length: float
) -> Irregularity:
    name = cfg.get("spectrum")
    if name is None:
        raise CaseError("irregularity.spectrum", "missing")
    if not isinstance(name, str) or name not in SPECTRA:
        raise CaseError("irregularity.spectrum", unknown_spectrum(name))
    band = cfg.get("wavelengths")
    if band is None:
        raise CaseError("irregularity.wavelengths", "missing")
    if (
        not isinstance(band, list | tuple)
        or len(band) != 2
        or any(isinstance(v, bool) or not isinstance(v, int | float) for v in band)
    ):
        raise CaseError(
            "irregularity.wavelengths", f"must be two numbers [min, max] (m), got {band!r}"
        )
    lambda_min, lambda_max = float(band[0]), float(band[1])
    if not (0.0 < lambda_min < lambda_max < math.inf):
        raise CaseError(
            "irregularity.wavelengths",
            f"must satisfy 0 < min < max, got [{lambda_min:g}, {lambda_max:g}]",
        )
    seed = cfg.get("seed")
    if seed is None:
        raise CaseError("irregularity.seed", "missing")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise CaseError("irregularity.seed", f"must be an integer >= 0, got {seed!r}")
    try:
        return SpectralSample(SPECTRA[name], lambda_min, lambda_max, length, seed)
    except ValueError as exc:  # a band narrower than the grid's spacing of wavenumbers
        raise CaseError("irregularity.wavelengths", f"[{lambda_min:g}, {lambda_max:g}] m: "
                        f"{exc} (spacing 2 pi / period over {length:.4g} m of track): a wider "
                        "band") from None


def _build_file(
    cfg: Mapping[str, Any], base_dir: pathlib.Path | None, length: float
) -> Irregularity:
    raw = cfg.get("path")
    if raw is None:
        raise CaseError(_PATH_KEY, "missing")
    if not isinstance(raw, str | pathlib.Path) or not str(raw):
        raise CaseError(_PATH_KEY, f"must be a file name, got {raw!r}")
    path = pathlib.Path(raw)
    if not path.is_absolute() and base_dir is not None:
        path = pathlib.Path(base_dir) / path
    return FileProfile(path)


_Builder = Callable[[Mapping[str, Any], pathlib.Path | None, float], Irregularity]

_MODELS: dict[str, tuple[frozenset[str], _Builder]] = {
    "none": (frozenset(), _build_none),
    "harmonic": (frozenset({"amplitude", "wavelength", "phase"}), _build_harmonic),
    "psd": (frozenset({"spectrum", "wavelengths", "seed"}), _build_psd),
    "file": (frozenset({"path"}), _build_file),
}


def make_irregularity(
    cfg: Mapping[str, Any], base_dir: pathlib.Path | None, length: float
) -> Irregularity:
    """Build the profile of an ``[irregularity]`` table (docs/cases.md).

    Parameters
    ----------
    cfg
        The table as a plain dict: ``model`` in ``"none"`` (the default when absent),
        ``"harmonic"`` (``amplitude`` m, ``wavelength`` m, ``phase`` rad, default 0.0),
        ``"psd"`` (``spectrum`` a name of ``SPECTRA``, ``wavelengths = [min, max]`` m,
        ``seed`` an integer >= 0) or ``"file"`` (``path``).
    base_dir
        Directory a relative ``path`` is taken from (the case file's); ``None``: the current
        directory.
    length
        Length (m) of track the train covers; a ``"psd"`` sample does not repeat over it.

    Returns
    -------
    Irregularity
        The profile.

    Raises
    ------
    ttbs.errors.CaseError
        Naming the key (``"irregularity.spectrum"``, ...): an unknown model or spectrum, a
        key of another model, a missing or bad value, a missing or bad profile file.
    """
    model = cfg.get("model", "none")
    if not isinstance(model, str) or model not in _MODELS:
        raise CaseError(
            "irregularity.model", f"unknown model {model!r}; choose one of {', '.join(_MODELS)}"
        )
    keys, build = _MODELS[model]
    for key in cfg:
        if key != "model" and key not in keys:
            raise CaseError(f"irregularity.{key}", f"not a key of model {model!r}")
    return build(cfg, base_dir, length)
