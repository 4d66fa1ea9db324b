"""Pop-in detection, elastic window, contact estimate and drift correction.

Checked on synthetic curves with known answers and on the 14 real tungsten tests.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nanoindent_ase.io import (
    MeasuredCurve,
    correct_thermal_drift,
    elastic_window,
    estimate_contact_point,
    find_pop_in,
    read_curves,
)

TUNGSTEN = Path(__file__).resolve().parents[1] / "data" / "tungsten" / "Tungsten_TipRadius.xlsx"
FIXTURES = Path(__file__).resolve().parent / "fixtures"

# Measured on this data with the defaults (see the module report in the commit log):
# every test but Test 10 pops in at 0.81-1.12 mN, 29-39 nm below the estimated contact,
# with a 41-52 nm burst. Test 10 stays smooth up to 3 mN (largest depth step 0.2 nm).
NO_POP_IN = {"Test 10"}


@pytest.fixture(scope="module")
def tungsten():
    return {curve.name: curve for curve in read_curves(TUNGSTEN)}


def hertz_curve(*, n=400, h0=0.0, jump_at=None, jump_nm=0.0, noise_nm=0.0, seed=0, pre=0):
    """Load-controlled Hertz loading (P = 0.5 mN at 40 nm) with an optional burst."""
    rng = np.random.default_rng(seed)
    load = np.linspace(0, 1.5, n)
    depth = 40 * (load / 0.5) ** (2 / 3)
    if jump_at is not None:
        depth[jump_at:] += jump_nm
    depth = depth + rng.normal(0, noise_nm, n) + h0
    if pre:  # approach rows before contact: depth grows, load stays at zero
        depth = np.concatenate([np.linspace(h0 - 20, h0, pre, endpoint=False), depth])
        load = np.concatenate([np.zeros(pre), load])
    return MeasuredCurve(depth_nm=depth, load_mN=load, time_s=np.arange(depth.size) * 0.1)


# ---------------------------------------------------------------------- pop-in
def test_pop_in_found_at_the_injected_burst():
    curve = hertz_curve(jump_at=200, jump_nm=30, noise_nm=0.05)
    pop_in = find_pop_in(curve)
    assert pop_in is not None
    assert pop_in.index == 199
    assert pop_in.load_mN == pytest.approx(curve.load_mN[199])
    assert pop_in.jump_nm == pytest.approx(30, abs=1)


def test_no_pop_in_on_a_smooth_curve():
    assert find_pop_in(hertz_curve(noise_nm=0.1)) is None


def test_min_load_skips_early_bursts():
    curve = hertz_curve(jump_at=20, jump_nm=10, noise_nm=0.02)
    assert find_pop_in(curve).index == 19
    assert find_pop_in(curve, min_load_mN=0.5) is None


@settings(max_examples=25, deadline=None)
@given(
    jump_at=st.integers(min_value=60, max_value=380),
    # >= 10 nm: the criterion is 20x the local step, which is ~0.3 nm early on this curve
    jump_nm=st.floats(min_value=10.0, max_value=60.0),
    seed=st.integers(min_value=0, max_value=10_000),
)
def test_pop_in_property(jump_at, jump_nm, seed):
    curve = hertz_curve(jump_at=jump_at, jump_nm=jump_nm, noise_nm=0.1, seed=seed)
    pop_in = find_pop_in(curve)
    assert pop_in is not None and pop_in.index == jump_at - 1
    assert find_pop_in(hertz_curve(noise_nm=0.1, seed=seed)) is None


@pytest.mark.parametrize("number", range(1, 15))
def test_tungsten_pop_in(tungsten, number):
    curve = tungsten[f"Test {number}"]
    pop_in = find_pop_in(curve)
    if curve.name in NO_POP_IN:
        assert pop_in is None
        return
    assert pop_in is not None
    h0 = estimate_contact_point(curve)
    assert 0.8 <= pop_in.load_mN <= 1.12
    if curve.name == "Test 11":
        # The load leaves the noise at 31-33 nm but grows nearly linearly to ~60 nm before
        # the Hertz-like rise (a soft start, flagged "not hertzian" by the fit).
        assert 25.0 <= h0 <= 34.0
    else:
        assert 28.0 <= pop_in.depth_nm - h0 <= 40.0
    assert 35.0 <= pop_in.jump_nm <= 55.0
    assert pop_in.index < curve.markers["End Of Loading Index"]


def test_tungsten_pop_in_depth_against_the_file_zero(tungsten):
    # With the instrument's own zero (Surface Index) the README's 31-44 nm holds,
    # except where that marker sits before the load rises (Tests 11 and 14).
    for name, curve in tungsten.items():
        if name in NO_POP_IN | {"Test 11", "Test 14"}:
            continue
        assert 30.5 <= find_pop_in(curve).depth_nm <= 44.0, name


# ---------------------------------------------------------------------- elastic window
def test_elastic_window_stops_before_the_pop_in():
    curve = hertz_curve(jump_at=200, jump_nm=30, noise_nm=0.05)
    window = elastic_window(curve, end_fraction_before_pop_in=0.9, min_load_mN=0.1)
    pop_in = window.metadata["pop_in"]
    assert window.load_mN.max() <= 0.9 * pop_in.load_mN
    assert window.load_mN.min() >= 0.1
    assert window.depth_nm.max() < pop_in.depth_nm


def test_elastic_window_without_pop_in_keeps_the_loading():
    curve = hertz_curve(noise_nm=0.05)
    window = elastic_window(curve)
    assert window.metadata["pop_in"] is None
    assert len(window) == len(curve)
    assert "no pop-in" in window.metadata["history"][-1]


def test_elastic_window_rejects_bad_fraction():
    with pytest.raises(ValueError, match="end_fraction"):
        elastic_window(hertz_curve(), end_fraction_before_pop_in=1.5)


def test_tungsten_elastic_windows(tungsten):
    for name, curve in tungsten.items():
        window = elastic_window(curve)
        pop_in = window.metadata["pop_in"]
        if name in NO_POP_IN:
            assert window.load_mN.max() == pytest.approx(3.0, abs=0.01)
            continue
        assert window.load_mN.max() <= 0.95 * pop_in.load_mN
        assert len(window) > 500  # about 1000 points before each pop-in
        loaded = window.load_mN[1:] > 0.05  # Tests 10, 11, 14 start with approach rows
        assert np.all(np.diff(window.depth_nm)[loaded] < 2.0)  # no burst inside


# ---------------------------------------------------------------------- contact point
def test_contact_point_on_synthetic_approach():
    curve = hertz_curve(h0=12.0, pre=50, noise_nm=0.02, n=2000)
    assert estimate_contact_point(curve) == pytest.approx(12.0, abs=0.5)
    assert estimate_contact_point(curve, method="threshold") >= 12.0
    with pytest.raises(ValueError, match="Surface Index"):
        estimate_contact_point(curve, method="marker")


def test_contact_point_marker_method(tungsten):
    assert estimate_contact_point(tungsten["Test 1"], method="marker") == 0.0
    # The marker is ~30 nm early in Test 11: the load leaves its noise at 31-33 nm.
    assert 25.0 <= estimate_contact_point(tungsten["Test 11"]) <= 34.0


# ---------------------------------------------------------------------- drift
def test_drift_from_post_unload_hold():
    # load 0 -> 2 mN in 20 s, unload to 0.2 mN in 5 s, hold 30 s; drift 0.08 nm/s
    time = np.arange(0, 55, 0.1)
    load = np.interp(time, [0, 20, 25, 55], [0, 2, 0.2, 0.2])
    depth = 50 * (load / 2) ** 0.5 + 0.08 * time
    curve = MeasuredCurve(depth_nm=depth, load_mN=load, time_s=time)
    corrected = correct_thermal_drift(curve)
    assert corrected.metadata["drift_segment"] == "post-unload hold"
    assert corrected.metadata["drift_rate_nm_per_s"] == pytest.approx(0.08, rel=1e-6)
    np.testing.assert_allclose(corrected.depth_nm, 50 * (load / 2) ** 0.5, atol=1e-9)
    assert curve.depth_nm[-1] == pytest.approx(depth[-1])  # input untouched


def agilent_like_curve(*, drift_nm_per_s=0.0, file_flag=None, file_rate=None):
    """Load 0 -> 400 mN in 200 s, hold 10 s, unload to 40 mN, the file's "Thermal Drift"
    segment holding 40 mN for 100 s *and running on into the final unload* (as Agilent
    exports do); depth = 1000 (P/400)^0.6 + drift t."""
    from nanoindent_ase.io import InstrumentInfo
    from nanoindent_ase.io.segments import Segment

    time = np.arange(0.0, 340.0, 0.2)
    load = np.interp(time, [0, 200, 210, 230, 330, 340], [0, 400, 400, 40, 40, 0])
    depth = 1000.0 * (load / 400.0) ** 0.6 + drift_nm_per_s * time
    hold = int(np.searchsorted(time, 230.0))
    segments = [Segment("loading", 0, 1000, "file", "Load Segment Type"),
                Segment("hold", 1000, 1050, "file", "Hold Segment Type"),
                Segment("unloading", 1050, hold, "file", "Unload From Peak Segment Type"),
                Segment("drift", hold, time.size, "file", "Thermal Drift Hold Segment")]
    info = InstrumentInfo(drift_correction=file_flag, drift_rate_nm_per_s=file_rate)
    return MeasuredCurve(depth_nm=depth, load_mN=load, time_s=time, info=info,
                         file_segments=segments, name="agilent-like")


def test_drift_segment_is_its_plateau_not_the_final_unload():
    # The whole labelled segment (plateau + unload from 40 mN to 0) has a depth slope of
    # about -2.7 nm/s; the plateau's own is the true drift.
    for true_rate in (0.0, 0.03):
        curve = agilent_like_curve(drift_nm_per_s=true_rate)
        record = correct_thermal_drift(curve, True).metadata["drift"]
        assert record.source.startswith("drift segment")
        assert record.rate_nm_per_s == pytest.approx(true_rate, abs=1e-6)
        assert record.applied and record.plausible
        assert record.shift_nm == pytest.approx(-true_rate * 200.0, abs=1e-4)


def test_drift_auto_on_an_instrument_corrected_file_is_not_applied_again():
    curve = agilent_like_curve(drift_nm_per_s=0.004, file_flag=True, file_rate=-0.002)
    auto = correct_thermal_drift(curve, "auto")
    record = auto.metadata["drift"]
    assert not record.applied and record.shift_nm == 0.0
    np.testing.assert_array_equal(auto.depth_nm, curve.depth_nm)
    assert record.file_flag is True and record.file_rate_nm_per_s == -0.002
    assert "already drift-corrected" in record.note and "residual" in record.note
    assert record.rate_nm_per_s == pytest.approx(0.004, abs=1e-6)
    assert record.shift_if_applied_nm == pytest.approx(-0.8, abs=1e-3)
    # Asked explicitly, the residual is removed, and the note says it is a residual.
    on = correct_thermal_drift(curve, True).metadata["drift"]
    assert on.applied and "removes the residual" in on.note
    # The file's flag off (tungsten-like): auto measures and reports, does not remove.
    off_flag = agilent_like_curve(drift_nm_per_s=0.004, file_flag=False)
    assert not correct_thermal_drift(off_flag, "auto").metadata["drift"].applied


def test_implausible_drift_is_never_applied_silently():
    from nanoindent_ase.io.prepare_drift import DriftWarning

    # 1.2 nm/s shifts the 1000 nm peak depth by -240 nm (24 %): creep, not drift.
    curve = agilent_like_curve(drift_nm_per_s=1.2)
    with pytest.warns(DriftWarning, match="not a thermal drift"):
        result = correct_thermal_drift(curve, True)
    record = result.metadata["drift"]
    assert not record.applied and record.plausible is False and record.shift_nm == 0.0
    assert record.shift_if_applied_nm == pytest.approx(-240.0, rel=1e-3)
    np.testing.assert_array_equal(result.depth_nm, curve.depth_nm)
    # A rate within the fraction limit but faster than 1 nm/s is refused too; lifting
    # both limits applies it.
    with pytest.warns(DriftWarning, match="faster than the plausible 1 nm/s"):
        correct_thermal_drift(curve, True, max_shift_fraction=0.5)
    forced = correct_thermal_drift(curve, True, max_shift_fraction=None,
                                   max_rate_nm_per_s=None).metadata["drift"]
    assert forced.applied and forced.shift_nm == pytest.approx(-240.0, rel=1e-3)
    # "auto" and False never apply it either, and do not warn (nothing was asked).
    import warnings as _warnings
    with _warnings.catch_warnings():
        _warnings.simplefilter("error", DriftWarning)
        assert not correct_thermal_drift(curve, "auto").metadata["drift"].applied
        assert not correct_thermal_drift(curve, False).metadata["drift"].applied
    for bad in (0.0, -1.0, "10 %", True):
        with pytest.raises(ValueError, match="max_shift_fraction"):
            correct_thermal_drift(curve, True, max_shift_fraction=bad)


def test_drift_without_hold_is_a_noop_with_a_note():
    curve = hertz_curve()
    result = correct_thermal_drift(curve)
    assert result.metadata["drift_rate_nm_per_s"] is None
    assert "no hold" in result.metadata["drift_correction"]
    np.testing.assert_array_equal(result.depth_nm, curve.depth_nm)
    untimed = MeasuredCurve(depth_nm=[0, 1, 2], load_mN=[0, 1, 2])
    assert "no time" in correct_thermal_drift(untimed).metadata["drift_correction"]


def test_drift_from_hysitron_hold_at_max_load():
    (curve,) = read_curves(FIXTURES / "hysitron_indent.hld")
    corrected = correct_thermal_drift(curve)
    assert corrected.metadata["drift_segment"] == "hold at max load"
    assert corrected.metadata["drift_rate_nm_per_s"] == pytest.approx(0.05, abs=0.03)


def test_tungsten_drift_matches_the_instrument(tungsten):
    for name, curve in tungsten.items():
        corrected = correct_thermal_drift(curve)
        reported = curve.metadata["Results"]["Drift Rate [nm/s]"]
        # The file's own drift segment is the post-unload hold.
        assert corrected.metadata["drift_segment"] in ("drift segment", "post-unload hold"), name
        assert corrected.metadata["drift_rate_nm_per_s"] == pytest.approx(reported, abs=0.01), name


# ---------------------------------------------------------------------- Hertz limit
def sphere_loading(*, yield_mN=None, stiffen=0.0, noise_mN=0.02, n=4000, seed=1):
    """Load-controlled sphere loading P = A (h - h0)^1.5 to 100 mN, A = 0.0117 mN/nm^1.5
    (E* = 120 GPa, R = 5323 nm), h0 = 10 nm, after a 200-point approach. Beyond
    `yield_mN` the depth grows 30 % faster per load (plastic, no burst); `stiffen` > 0
    makes the load rise as (h - h0)^(1.5 + stiffen) (a compliant surface layer)."""
    rng = np.random.default_rng(seed)
    A, h0 = 0.0117, 10.0
    load = np.linspace(0.0, 100.0, n)
    depth = h0 + (load / A) ** (1.0 / (1.5 + stiffen)) * (30.0 ** (stiffen / (1.5 + stiffen)))
    if yield_mN is not None:
        hy = h0 + (yield_mN / A) ** (2.0 / 3.0)
        beyond = load > yield_mN
        depth = np.where(beyond, hy + 1.3 * (depth - hy), depth)
    approach = np.linspace(-30.0, h0, 200, endpoint=False)
    depth = np.concatenate([approach, depth])
    load = np.concatenate([np.zeros(200), load]) + rng.normal(0.0, noise_mN, n + 200)
    return MeasuredCurve(depth, load, name="sphere")


def test_hertz_limit_at_a_yield_without_burst():
    from nanoindent_ase.io.prepare import find_hertz_limit

    for yield_mN in (20.0, 45.0):
        limit = find_hertz_limit(sphere_loading(yield_mN=yield_mN))
        assert limit.reason == "departure"
        # The range ends within one load step (x 1.15, the test's resolution) of the yield.
        assert yield_mN / 1.15 ** 2 <= limit.load_mN <= yield_mN * 1.15, limit.steps
        assert limit.departure_percent < -2.0
        # The Hertz fit of the range kept gives back E* = 120 GPa (A = 0.0117).
        assert limit.coefficient_mN_per_nm15 == pytest.approx(0.0117, rel=0.01)
        assert limit.contact_nm == pytest.approx(10.0, abs=1.0)


def test_hertz_limit_elastic_and_stiffening_curves():
    from nanoindent_ase.io.prepare import find_hertz_limit

    elastic = find_hertz_limit(sphere_loading())
    assert elastic.reason == "end of range" and elastic.load_mN > 95.0
    assert "no yield" in elastic.describe()
    # A load rising above Hertz (exponent 1.65) is not a yield: the range is not cut ...
    stiff = sphere_loading(stiffen=0.15)
    assert find_hertz_limit(stiff).reason == "end of range"
    assert "stiffer than Hertz" in find_hertz_limit(stiff).describe()
    # ... unless asked to end on either departure.
    assert find_hertz_limit(stiff, departures="both").reason == "departure"
    for bad in ({"tolerance": 0.0}, {"step": 1.0}, {"persistence": 0},
                {"departures": "up"}):
        with pytest.raises(ValueError):
            find_hertz_limit(stiff, **bad)


def test_elastic_window_ends_at_the_hertz_limit_and_says_why():
    curve = sphere_loading(yield_mN=30.0)
    by_pop_in = elastic_window(curve)
    assert by_pop_in.metadata["window"]["end_reason"] == "end of loading"
    hertz = elastic_window(curve, elastic_limit="hertz")
    info = hertz.metadata["window"]
    assert info["end_reason"] == "hertz departure"
    assert 30.0 / 1.15 ** 2 <= info["end_load_mN"] <= 30.0 * 1.15
    assert info["hertz_limit"]["reason"] == "departure" and info["hertz_limit"]["steps"]
    assert any("Hertzian range ends" in note for note in info["notes"])
    # With max_load_mN as well the window ends at whichever limit comes first: the load
    # below the yield ...
    given = elastic_window(curve, elastic_limit="hertz", max_load_mN=10.0)
    assert given.metadata["window"]["end_reason"] == "max_load_mN"
    assert given.metadata["window"]["end_load_mN"] <= 10.0
    assert given.metadata["hertz_limit"].reason == "departure"
    # ... or the Hertz limit below max_load_mN (before, max_load_mN switched the test off).
    beyond = elastic_window(curve, elastic_limit="hertz", max_load_mN=60.0)
    assert beyond.metadata["window"]["end_reason"] == "hertz departure"
    assert beyond.metadata["window"]["end_load_mN"] == pytest.approx(info["end_load_mN"])
    with pytest.raises(ValueError, match="elastic_limit"):
        elastic_window(curve, elastic_limit="yield")


@pytest.mark.parametrize("n, window", [(50, 5), (200, 21), (31, 29), (1000, 101), (7, 5)])
def test_savgol_slope_is_scipys_quadratic_derivative(n, window):
    """The numpy slope filter against scipy.signal's (the peer it replaces, mode interp)."""
    from scipy.signal import savgol_filter

    from nanoindent_ase.io.prepare_surface import savgol_slope

    rng = np.random.default_rng(n)
    y = np.cumsum(rng.normal(size=n)) + 0.01 * np.arange(n) ** 2
    expected = savgol_filter(y, window, 2, deriv=1)
    assert np.allclose(savgol_slope(y, window), expected, rtol=0, atol=1e-10 * np.ptp(y))
