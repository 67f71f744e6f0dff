"""The assessment window: wheel-rail and car-body peaks where the train is on or near the
bridge, not where a wheel runs off the track's end onto rigid ground."""

import numpy as np
import pytest

import ttbs
from ttbs.errors import CaseError


@pytest.fixture(scope="module")
def default_run():
    return ttbs.simulate(ttbs.load_case("default").with_updates({"output.every": 1})).dataset


def test_the_default_case_has_no_contact_loss_on_the_bridge(default_run) -> None:
    """The default case (eight coaches over three 32 m spans, 30 m approaches) runs until the
    last wheelset has left the track: in the file's histories the wheels lose contact where
    they run off its far end (x > 156 m), but within the window (the bridge and 10 m around
    it, x = 20 .. 136 m) none does, and every wheelset's force extremes lie there (the head
    starts at x = 0: a wheelset is at ``v t - offset``)."""
    ds = default_run
    assert (ds.attrs["assessment_start"], ds.attrs["assessment_end"]) == (20.0, 136.0)
    assert int(ds["contact_loss_count"].sum()) == 0
    assert float(ds["contact_loss_duration"].max()) == 0.0
    # the histories keep the artefact: contact lost somewhere, always beyond the window
    x = -ds["wheelset_offset"].values[:, None] + ds.attrs["speed"] * ds["time"].values[None, :]
    lost = ds["contact_loss"].values
    assert lost.any() and np.all(x[lost] > 136.0)
    # the windowed extremes are those of the histories restricted to the window, by hand
    f = np.where((x >= 20.0) & (x <= 136.0), ds["contact_force"].values, np.nan)
    np.testing.assert_array_equal(ds["contact_force_min"].values, np.nanmin(f, axis=1))
    np.testing.assert_array_equal(ds["contact_force_max"].values, np.nanmax(f, axis=1))
    assert ds["contact_force"].min() < 0  # outside the window the far end kicks the wheels


def test_a_window_given_by_the_case() -> None:
    """``output.assessment = [x0, x1]``: one wheelset's peaks count only the instants it is in
    [x0, x1]; a car's body peak while its middle is."""
    case = ttbs.load_case("default").with_updates({
        "train.vehicles": [{"type": "ice3-coach", "count": 1}], "solver.t_end": 1.6,
        "output.assessment": [50.0, 80.0], "output.every": 1})
    ds = ttbs.simulate(case).dataset
    t = ds["time"].values
    x = -ds["wheelset_offset"].values[:, None] + ds.attrs["speed"] * t[None, :]
    inside = (x >= 50.0) & (x <= 80.0)
    f = ds["contact_force"].values
    np.testing.assert_array_equal(ds["contact_force_max"].values,
                                  [f[i, inside[i]].max() for i in range(len(f))])
    mid = 0.5 * (ds["wheelset_offset"].values.min() + ds["wheelset_offset"].values.max())
    xm = -mid + ds.attrs["speed"] * t
    a = np.abs(ds["body_acceleration"].values[0])
    assert float(ds["body_acceleration_peak"][0]) == a[(xm >= 50.0) & (xm <= 80.0)].max()
    assert float(ds["body_acceleration_peak"][0]) < a.max()  # the window leaves some out
    # the comfort check's peak: the whole record through a 4th-order zero-phase Butterworth
    # with its corner at 20 Hz (scipy's, built here), then the same window
    from scipy.signal import butter, sosfiltfilt

    dt = float(t[1] - t[0])
    sos = butter(4, 20.0 / (0.5 / dt), output="sos")
    af = np.abs(sosfiltfilt(sos, ds["body_acceleration"].values[0]))
    got = float(ds["body_acceleration_filtered_peak"][0])
    assert got == pytest.approx(af[(xm >= 50.0) & (xm <= 80.0)].max(), rel=1e-12)
    from ttbs.assess import comfort

    (row,) = comfort(ds)
    assert row.value == got and "low-passed at 20 Hz" in row.note


def test_body_lowpass_of_a_sine() -> None:
    """The car body filter (corner 20 Hz, order 4, forwards and backwards): gain
    ``1 / (1 + (f / 20)^8)``, 0.99996 at 5 Hz, 1/2 at 20 Hz, 0.0039 at 40 Hz."""
    from ttbs.recorder import BODY_CUTOFF, BODY_ORDER
    from ttbs.results import lowpass

    dt = 1e-4
    t = np.arange(200_000) * dt
    for f, gain in ((5.0, 1 / (1 + 0.25**8)), (20.0, 0.5), (40.0, 1 / (1 + 2.0**8))):
        y = lowpass(np.sin(2 * np.pi * f * t), dt, BODY_CUTOFF, order=BODY_ORDER)
        mid = slice(50_000, 150_000)  # away from the ends' transients
        assert np.abs(y[mid]).max() == pytest.approx(gain, abs=2e-4), f


def test_bad_window() -> None:
    with pytest.raises(CaseError, match=r"output\.assessment: must be \[x_start, x_end\] with "
                                        r"x_start < x_end \(got \[80.0, 50.0\]\)"):
        ttbs.load_case("default").with_updates({"output.assessment": [80.0, 50.0]})


def test_the_plot_marks_the_bridge_and_leaves_moving_forces_out(tmp_path) -> None:
    """The plot's dashed lines are where the first wheelset reaches the bridge start and the
    last one leaves its end, ``(x_bridge - head + offset) / v``; a train of moving forces gets
    no contact-force panel (its "force" is the axle load)."""
    from ttbs.plot import _bridge_marks, _panels, plot_result

    case = ttbs.load_case("hslm-a1-girders").with_updates({"solver.t_end": 1.5})
    ds = ttbs.simulate(case).dataset
    v, head = ds.attrs["speed"], ds.attrs["head"]
    last = float(ds["wheelset_offset"].max())
    marks = _bridge_marks(ds)
    want = [(ds.attrs["bridge_start"] - head) / v, (ds.attrs["bridge_end"] - head + last) / v]
    assert [m[0] for m in marks] == [w for w in want if w <= ds["time"].values[-1]]
    assert marks[0][0] == pytest.approx((case.bridge_start - case.train.head) / case.train.v)
    assert set(ds["wheelset_kind"].values) == {"force"}
    assert [p[0] for p in _panels(ds)] == ["displacement", "acceleration"]
    out = plot_result(ds, tmp_path / "f.png")
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_the_plot_greys_the_contact_forces_outside_the_assessment_window(tmp_path) -> None:
    """A wheel running off the track's end onto rigid ground is kicked; the peaks leave those
    instants out (``output.assessment``), and so does the plot's range: its contact-force
    axis spans the recorded peaks in the window (``contact_force_min`` to ``_max``) and a tenth
    of their spread each side, not the kicks. A 3D girder under a centred coach does not
    twist: that panel is drawn as zero, not as its 1e-17 mrad of round-off; the title names
    MTS's partition, coupling and ratio and the track window."""
    from ttbs.plot import result_figure

    case = ttbs.load_case({
        "train": {"speed_kmh": 300.0, "vehicles": [{"type": "ice3-coach"}]},
        "track": {"model": "layered3d", "approach": [30.0, 30.0], "window": {}},
        "bridge": {"model": "girder3d", "spans": [32.0], "mass_includes_track": False,
                   "section": {"E": 3.45e10, "G": 1.44e10, "A": 8.89, "Iy": 10.95,
                               "Iz": 95.0, "J": 24.0, "mass": 33900.0}},
        "solver": {"t_end": 1.3, "method": "mts", "ratio": 2, "coupling": "staggered"}})
    with pytest.warns(UserWarning, match="track.window is as long as the track"):
        ds = ttbs.simulate(case).dataset
    P = ds["contact_force"]
    assert float(P.max()) > 1.2 * float(ds["contact_force_max"].max())  # the kicks are there
    fig = result_figure(ds)
    axes = {ax.get_ylabel(): ax for ax in fig.axes}
    x = (ds.attrs["head"] - ds["wheelset_offset"].values[:, None]
         + ds.attrs["speed"] * ds["time"].values[None, :])
    inside = (x >= ds.attrs["assessment_start"]) & (x <= ds.attrs["assessment_end"])
    lows, highs = [], []
    for side in ("left", "right"):
        y = P.sel(side=side).transpose("wheelset", "time").values[inside] * 1e-3
        lo, hi = float(y.min()), float(y.max())
        lows.append(lo)
        highs.append(hi)
        pad = 0.1 * (hi - lo)
        assert axes[f"contact force, {side} rail (kN)"].get_ylim() == pytest.approx(
            (lo - pad, hi + pad), rel=1e-9)
    # the instants the plot keeps are those of the peaks
    assert min(lows) == pytest.approx(float(ds["contact_force_min"].min()) * 1e-3, rel=1e-12)
    assert max(highs) == pytest.approx(float(ds["contact_force_max"].max()) * 1e-3, rel=1e-12)
    twist = axes["deck twist rx, rotation ry (mrad)"]
    assert float(np.abs(ds["displacement"].sel(probe="span1-mid-twist")).max()) * 1e3 < 1e-6
    assert twist.get_ylim() == (-1e-3, 1e-3)  # a thousandth of EN's twist limit, ~1 mrad
    assert fig._suptitle.get_text().startswith(
        "ttbs: case  (mts bridge/staggered, ratio 2, track window 50 m behind / 50 m "
        "ahead, dt = 0.0001 s, v = 300.0 km/h)")
