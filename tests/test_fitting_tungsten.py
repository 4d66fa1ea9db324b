"""The real tungsten tip-radius data: Hertz radius vs the published 178 nm, d with/without TD."""

import json
import warnings

import numpy as np
import pytest

from nanoindent_ase.fitting import fit_bluntness

ER = 309.1  # the publisher's reduced modulus (GPa)


@pytest.fixture(scope="module")
def curves(tungsten_curves):
    return tungsten_curves


@pytest.fixture(scope="module")
def fits(curves):
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for model, tangential in (("td", True), ("no-td", False)):
            out[model] = [fit_bluntness(c, reduced_modulus_GPa=ER, poisson=0.28,
                                        tangential=tangential) for c in curves]
    return out


def test_all_fourteen_read_and_fitted(curves, fits):
    assert len(curves) == 14
    assert all(np.isfinite(f.d_nm) for f in fits["td"])
    no_pop = [f.curve for f in fits["td"] if f.pop_in_load_mN is None]
    assert no_pop == ["Test 10"]


def test_hertz_radius_matches_published(fits):
    radius = [f.hertz.radius_nm for f in fits["td"] if f.pop_in_load_mN is not None]
    assert len(radius) == 13
    assert np.mean(radius) == pytest.approx(178.0, rel=0.05)
    assert np.median(radius) == pytest.approx(178.0, rel=0.05)


def test_td_gives_smaller_bluntness_and_warns_beyond_cap(fits):
    td = np.array([f.d_nm for f in fits["td"] if f.pop_in_load_mN is not None])
    no_td = np.array([f.d_nm for f in fits["no-td"] if f.pop_in_load_mN is not None])
    assert np.all(td < no_td)
    assert 7.0 < td.mean() < 10.5 and 8.5 < no_td.mean() < 11.5
    # h/d ~ 3-4: beyond the paraboloid cap (h < d), so every fit warns.
    assert all(f.max_h_over_d > 1 and f.warnings for f in fits["td"] if f.pop_in_load_mN)
    limits = [f.limit_displacement_nm for f in fits["td"] if f.pop_in_load_mN is not None]
    assert 2.5 <= np.nanmedian(limits) <= 20


def test_exact_geometry_one_curve(curves):
    curve = next(c for c in curves if c.name == "Test 3")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cap = fit_bluntness(curve, reduced_modulus_GPa=ER, poisson=0.28)
        exact = fit_bluntness(curve, reduced_modulus_GPa=ER, poisson=0.28, tip="berkovich-exact")
    assert exact.tip == "berkovich-exact" and exact.p0_source in ("table", "spline")
    assert not any("h < d" in w for w in exact.warnings)
    # The pyramid faces carry load beyond the cap: a blunter cap is not needed.
    assert exact.d_nm < cap.d_nm


def test_summary_of_a_measured_curve_states_surface_drift_and_pop_in(fits):
    fit = next(f for f in fits["td"] if f.curve == "Test 3")
    summary = fit.summary()
    json.dumps(summary, allow_nan=False)
    # The workbook's drift flag is off: measured (0.06-0.07 nm/s), not removed.
    assert summary["drift_applied"] is False and summary["drift_shift_nm"] == 0.0
    assert 0.0 < summary["drift_rate_nm_per_s"] < 0.2
    assert summary["pop_in_load_mN"] == pytest.approx(1.1, abs=0.05) and summary["pop_ins"] >= 1
    assert summary["window_end_nm"] < summary["pop_in_depth_nm"]
    assert summary["d_nm"] == fit.d_nm and summary["hertz_radius_nm"] == fit.hertz.radius_nm
    assert "drift: " in fit.report() and "pop-in(s), first at" in fit.report()
