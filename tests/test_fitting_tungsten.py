"""The real tungsten tip-radius data: Hertz radius vs the published 178 nm, d with/without TD."""

import warnings
from pathlib import Path

import numpy as np
import pytest

from nanoindent_ase.fitting import fit_bluntness

DATA = Path(__file__).resolve().parents[1] / "data" / "tungsten" / "Tungsten_TipRadius.xlsx"
ER = 309.1  # the publisher's reduced modulus (GPa)


@pytest.fixture(scope="module")
def curves():
    from nanoindent_ase.io import read_curves

    return read_curves(DATA)


@pytest.fixture(scope="module")
def fits(curves):
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for model in ("td", "no-td"):
            out[model] = [fit_bluntness(c, reduced_modulus_GPa=ER, poisson=0.28, model=model)
                          for c in curves]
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
