"""Surface, pop-ins and drift on the shared instrument files (references held here).

Every readable test of every file gets a surface; no pop-in is reported inside the noise;
the zero-load approach of KLA tests is not a pop-in; the ~20 nm burst of a Hysitron .hld
and the Agilent Popin.xls bursts are found; drift auto follows the file's flag.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from nanoindent_ase.io import MeasuredCurve, read_curves
from nanoindent_ase.io.prepare import correct_thermal_drift, find_pop_ins, find_surface

SHARED = Path(__file__).resolve().parents[2] / "shared" / "data"
INSTRUMENTS = SHARED / "instruments"
TUNGSTEN = Path(__file__).resolve().parents[1] / "data" / "tungsten" / "Tungsten_TipRadius.xlsx"

needs_shared = pytest.mark.skipif(not INSTRUMENTS.is_dir(), reason="shared data not present")


def _curves(relative):
    return read_curves(INSTRUMENTS / relative)


@needs_shared
@pytest.mark.slow
def test_every_test_has_a_surface_and_no_pop_in_inside_the_noise():
    files = [p for p in sorted(INSTRUMENTS.rglob("*")) if p.is_file() and p.suffix != ".md"]
    seen = 0
    for path in files:
        try:
            curves = read_curves(path)
        except ValueError:
            continue  # a format the readers do not know yet: recorded by the batch
        for curve in curves:
            surface = find_surface(curve)
            assert np.isfinite(surface.depth_nm) and surface.method, (path, curve.name)
            for pop in find_pop_ins(curve, surface=surface):
                assert pop.load_mN > surface.baseline_mN + 10 * surface.noise_mN, (path, pop)
                assert pop.jump_nm > 0
            seen += 1
    assert seen >= 80


@needs_shared
def test_hysitron_pop_in_of_about_20_nm_is_found():
    (curve,) = _curves("hysitron/experiment_d.hld")
    pops = find_pop_ins(curve)
    assert len(pops) >= 1
    assert pops[0].load_mN == pytest.approx(1.5, abs=0.1)
    assert 15.0 <= pops[0].jump_nm <= 25.0


@needs_shared
def test_agilent_popin_file_bursts():
    for curve in _curves("agilent/Popin.xls"):
        pops = find_pop_ins(curve)
        assert pops, curve.name
        assert 0.1 <= pops[0].load_mN <= 0.6 and 5.0 <= pops[0].jump_nm <= 40.0, curve.name


def test_kla_zero_load_approach_is_not_a_pop_in():
    curves = {c.name: c for c in read_curves(TUNGSTEN)}
    for name in ("Test 10", "Test 11", "Test 14"):  # 7-10 nm approach steps at 0 mN
        curve = curves[name]
        surface = find_surface(curve)
        assert surface.depth_nm > 15.0  # the approach is before the surface
        for pop in find_pop_ins(curve, surface=surface):
            assert pop.load_mN > 0.5, name


def test_surface_override_and_contradicting_mark():
    curve = {c.name: c for c in read_curves(TUNGSTEN)}["Test 14"]
    found = find_surface(curve)
    assert any("contradicts" in n for n in found.notes)  # Surface Index 26 nm early
    user = find_surface(curve, surface_depth_nm=20.0)
    assert user.method == "user" and user.depth_nm == 20.0
    assert curve.depth_nm[user.index] >= 20.0 > curve.depth_nm[user.index - 1]
    by_row = find_surface(curve, surface_index=40)
    assert by_row.index == 40 and by_row.depth_nm == curve.depth_nm[40]
    with pytest.raises(ValueError, match="not both"):
        find_surface(curve, surface_depth_nm=1.0, surface_index=3)
    with pytest.raises(ValueError, match="surface method"):
        find_surface(curve, "guess")


def test_surface_on_synthetic_approach_with_noise():
    rng = np.random.default_rng(3)
    approach = np.linspace(-40, 12, 200, endpoint=False)
    h = np.linspace(0, 60, 800)
    depth = np.concatenate([approach, 12 + h])
    load = np.concatenate([np.zeros(200), 2e-3 * h ** 1.5]) + rng.normal(0, 2e-4, 1000)
    curve = MeasuredCurve(depth, load)
    for method in ("auto", "extrapolate", "threshold", "gradient"):
        surface = find_surface(curve, method)
        assert surface.depth_nm == pytest.approx(12.0, abs=2.5), method
    assert find_surface(curve).noise_mN == pytest.approx(2e-4, rel=0.3)


def test_drift_auto_follows_the_file_flag_and_reports_the_shift():
    curve = read_curves(TUNGSTEN)[0]
    flag = getattr(getattr(curve, "info", None), "drift_correction", None)
    auto = correct_thermal_drift(curve, "auto").metadata["drift"]
    on = correct_thermal_drift(curve, True).metadata["drift"]
    off = correct_thermal_drift(curve, False).metadata["drift"]
    assert auto.applied is bool(flag) and auto.file_flag == flag
    assert on.applied and not off.applied and off.shift_nm == 0.0
    # The instrument reports 0.068 nm/s; removed over the 30 s loading it moves ~ -2 nm.
    assert on.rate_nm_per_s == pytest.approx(0.068, abs=0.01)
    assert -3.0 < on.shift_nm < -0.5 and off.shift_if_applied_nm == pytest.approx(on.shift_nm)
    with pytest.raises(ValueError, match="drift"):
        correct_thermal_drift(curve, "sometimes")


@needs_shared
def test_agilent_drift_corrected_files_are_not_corrected_again():
    # The exports say "Perform Drift Correction" 1 and give the rate the instrument applied
    # (-0.003 ... 0.084 nm/s). The thermal-drift segment of each test runs on into the
    # final unload: its plateau alone has a residual rate of |r| < 0.01 nm/s (measured:
    # -0.0074 ... +0.0073 nm/s on FS_Calibration.xls), not the -2 ... -5 nm/s that the
    # whole segment's slope gave (an 819 nm shift on Test 016).
    for name in ("FS_Calibration.xls", "NiAl_GM3.xls", "Example.xls"):
        for curve in _curves(f"agilent/{name}"):
            auto = correct_thermal_drift(curve, "auto").metadata["drift"]
            assert auto.file_flag is True and not auto.applied and auto.shift_nm == 0.0
            assert "already drift-corrected" in auto.note, (name, curve.name)
            assert auto.source.startswith("drift segment"), (name, curve.name)
            assert abs(auto.rate_nm_per_s) < 0.01, (name, curve.name, auto.rate_nm_per_s)
            assert abs(auto.shift_if_applied_nm) < 2.0, (name, curve.name)
            assert auto.file_rate_nm_per_s == curve.info.drift_rate_nm_per_s


@needs_shared
def test_creep_on_a_peak_hold_is_not_taken_for_drift():
    from nanoindent_ase.io.prepare_drift import DriftWarning

    # FQ.xls has no low-load hold: its only plateaus are the 5 s peak holds, where the
    # depth creeps at 1.4-1.5 nm/s (the instrument's own drift rate: 0.015-0.045 nm/s).
    for curve in _curves("agilent/FQ.xls")[:3]:
        assert not correct_thermal_drift(curve, "auto").metadata["drift"].applied
        with pytest.warns(DriftWarning, match="not a thermal drift"):
            on = correct_thermal_drift(curve, True).metadata["drift"]
        assert not on.applied and on.plausible is False
        assert on.rate_nm_per_s > 1.0 and on.shift_if_applied_nm < -100.0
