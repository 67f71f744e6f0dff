"""A moving force on a simply supported beam against the modal series (METHOD.md 6, item 3).

L span (m), EI (N m^2), m (kg/m), P downward force (N), v speed (m/s), f1 the first frequency,
alpha = v / (2 f1 L) the speed parameter. The oracle (tests/analytical/oracles.py) solves each
mode in closed form, with the free vibration after the force has left.
"""

import numpy as np
import pytest

import ttbs
from tests.analytical.oracles import moving_force_modal

L, EI, m, P = 25.0, 2.87e9 * 2.9, 2303.0, 1e5
f1 = np.pi / (2 * L**2) * np.sqrt(EI / m)


def _case(v: float, dt: float, after: float, zeta: float = 0.0) -> dict:
    damping = {"alpha": 0.0, "beta": 0.0} if zeta == 0 else {"ratio": zeta,
                                                             "frequencies": [f1, f1 * 1.0001]}
    return {
        "train": {"speed": v, "vehicles": [
            {"type": "moving-force", "axles": [{"offset": 0.0, "load": P}], "length": 1.0}]},
        "bridge": {"model": "beam", "spans": [L], "EI": EI, "mass": m, "elements_per_span": 16,
                   "damping": damping},
        "solver": {"dt": dt, "after": after},
    }


@pytest.mark.parametrize("alpha", [0.05, 0.1, 0.25, 0.5, 0.615, 1.0])
def test_peak_and_free_vibration_against_modal_series(alpha: float) -> None:
    """16 elements, 400 steps a first period, 60 modes in the series. Measured over the six
    speeds: the peak within -1.4e-4 .. +2.3e-4 of the series' (largest at alpha = 1), the free
    vibration within 3.1e-4 .. 9.4e-4 of the peak (largest at alpha = 0.5); tolerances 7e-4
    and 3e-3, about three times those."""
    v = alpha * 2 * f1 * L
    T1 = 1 / f1
    ds = ttbs.simulate(_case(v, T1 / 400, after=2 * T1)).dataset
    t = ds["time"].values
    w = ds["displacement"].sel(probe="span1-mid").values
    exact = moving_force_modal(L / 2, t, L, EI, m, P, v)
    assert w.min() == pytest.approx(exact.min(), rel=7e-4)
    # the peak is the dynamic amplification times the static deflection: check the sign too
    assert w.min() < -P * L**3 / (48 * EI)
    free = t > L / v
    assert np.max(np.abs(w[free] - exact[free])) < 3e-3 * np.abs(exact).max()
    # summary() reports the same peak at full resolution
    assert ttbs.Result(ds).summary()["probes"]["span1-mid"]["displacement_min"] == w.min()


def test_cancellation_speed_leaves_no_free_vibration() -> None:
    """At alpha = 1/3 (i = 2 of alpha = 1/(2i - 1)) the force leaves the beam at rest.
    Measured: the free vibration is 3.2e-4 of the peak (tolerance 1e-3); at 0.8 of that speed
    it is 0.40 of the peak (asserted above 0.3)."""
    v = 2 * f1 * L / 3
    ds = ttbs.simulate(_case(v, 1 / f1 / 400, after=2 / f1)).dataset
    t = ds["time"].values
    w = ds["displacement"].sel(probe="span1-mid").values
    free = t > L / v + 1e-3
    assert np.max(np.abs(w[free])) < 1e-3 * np.abs(w).max()
    # a speed away from it leaves a free vibration of several per cent
    ds2 = ttbs.simulate(_case(v * 0.8, 1 / f1 / 400, after=2 / f1)).dataset
    w2 = ds2["displacement"].sel(probe="span1-mid").values
    free2 = ds2["time"].values > L / (0.8 * v) + 1e-3
    assert np.max(np.abs(w2[free2])) > 0.3 * np.abs(w2).max()


def test_damped_response_against_modal_series() -> None:
    """2 % Rayleigh damping on mode 1 (alpha, beta from the ratio at f1 and just above it).
    Measured: after exit within 7.7e-4 of the one-mode series' peak (the higher modes, damped
    far more by the Rayleigh rule, are gone; and the time step); tolerance 2.5e-3."""
    zeta, alpha = 0.02, 0.25
    v = alpha * 2 * f1 * L
    ds = ttbs.simulate(_case(v, 1 / f1 / 400, after=3 / f1, zeta=zeta)).dataset
    t = ds["time"].values
    w = ds["displacement"].sel(probe="span1-mid").values
    exact1 = moving_force_modal(L / 2, t, L, EI, m, P, v, zeta=zeta, n_modes=1)
    free = t > L / v
    # after exit the first mode dominates; its decay follows zeta
    assert np.max(np.abs(w[free] - exact1[free])) < 2.5e-3 * np.abs(exact1).max()


@pytest.mark.parametrize(("n_el", "tol"), [(5000, 1e-3), (10000, 3e-3)])
def test_a_fine_mesh_keeps_its_accuracy(n_el: int, tol: float) -> None:
    """A moving force on a 20 m beam of 5,000 and 10,000 elements (4 and 2 mm: the effective
    matrix ``K + a0 M`` has a condition number of 1.8e10 and 3.0e11) against the modal series,
    3,000 steps. Measured: 3.7e-4 and 1.3e-3 of the peak (1.4e-4 at 1,000 elements).

    - The step in its incremental form: the total form (``S0 u1 = F - M ap``, a right-hand
      side dominated by ``a0 M u0``) was 3.0e-2 off at 5,000 elements (measured).
    - The residual with the stiffness's products summed apart (``docs/method.md``, "Rounding
      in the residual"): summed with the inertia terms, they put a coherent load on the beam
      and the 10,000 elements' error was 0.26 of the peak (measured, on the AMD machine of
      ``docs/performance.md``; it was 3.1e-3 on another).
    - 3e-3 at 10,000 elements, where 1e-3 would be below what exact sums give: with the
      residual in extended precision (and SuperLU's factor) Newmark's solution is 9.9e-4 off
      the series over 4,000 steps (the force crosses four elements a step), and the factor's
      own rounding (measured 1e-6 of a solve, the band against SuperLU) moves it by 5e-4,
      which differs between machines (OpenBLAS's kernels); 3e-3 keeps room for that. The
      sharp guard of the residual's rounding is ``core/test_kernels.py``'s exact-integer
      test; this one checks what users see."""
    L, EI, m, P, v, dt, n = 20.0, 3.777e11, 33900.0, 170e3, 300 / 3.6, 1e-4, 3000
    case = {"train": {"speed": v, "head": 0.0, "vehicles": [
                {"type": "moving-force", "axles": [{"offset": 0.0, "load": P}], "length": 1.0}]},
            "bridge": {"model": "beam", "spans": [L], "EI": EI, "mass": m,
                       "elements_per_span": n_el, "damping": {"alpha": 0.0, "beta": 0.0}},
            "solver": {"dt": dt, "t_end": n * dt},
            "output": {"probes": [{"name": "mid", "x": L / 2}]}}
    w = ttbs.simulate(case).dataset["displacement"].sel(probe="mid").values
    ref = moving_force_modal(L / 2, dt * np.arange(n + 1), L, EI, m, P, v, n_modes=60)
    assert np.abs(w - ref).max() / np.abs(ref).max() < tol
