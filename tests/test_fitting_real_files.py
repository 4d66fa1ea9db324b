"""Fits on real measurements: tungsten (published Hertz radius 178 nm), TriboScan spheres,
fused silica (elastic-plastic), and the whole instrument folder as a batch."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from nanoindent_ase.fitting import fit_bluntness, fit_modulus
from nanoindent_ase.fitting.batch import fit_batch
from nanoindent_ase.io import read_curves
from nanoindent_ase.tips import Sphere

TUNGSTEN = Path(__file__).resolve().parents[1] / "data" / "tungsten" / "Tungsten_TipRadius.xlsx"
INSTRUMENTS = Path(__file__).resolve().parents[2] / "shared" / "data" / "instruments"
needs_shared = pytest.mark.skipif(not INSTRUMENTS.is_dir(), reason="shared data not present")
ER, NU = 309.1, 0.28  # the publisher's reduced modulus; tungsten's Poisson ratio
PUBLISHED_RADIUS_NM = 178.0


@pytest.fixture(scope="module")
def tungsten_fits():
    curves = read_curves(TUNGSTEN)
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for drift in (False, True):
            for model in ("td", "no-td"):
                out[drift, model] = [fit_bluntness(c, reduced_modulus_GPa=ER, poisson=NU,
                                                   model=model, drift=drift) for c in curves]
    return out


@pytest.mark.slow
def test_tungsten_hertz_radius_with_and_without_drift(tungsten_fits):
    off = [f for f in tungsten_fits[False, "td"] if f.reliable]
    on = [f for f in tungsten_fits[True, "td"] if f.reliable]
    assert len(off) >= 12
    radius_off = np.mean([f.hertz.radius_nm for f in off])
    radius_on = np.mean([f.hertz.radius_nm for f in on])
    assert radius_off == pytest.approx(PUBLISHED_RADIUS_NM, rel=0.01)
    # Drift removed (0.06-0.07 nm/s over 30 s): 1-2 nm less depth at the peak, a blunter
    # Hertz radius, and the shift is stated in every result.
    assert 1.01 < radius_on / radius_off < 1.06
    for f in on:
        drift = f.preparation.drift
        assert drift.applied and -3.0 < drift.shift_nm < 0.0 and "removed" in drift.note
    for f in off:
        assert not f.preparation.drift.applied and f.preparation.drift.shift_nm == 0.0


@pytest.mark.slow
def test_tungsten_d_with_and_without_td_and_honest_errors(tungsten_fits):
    td = [f for f in tungsten_fits[False, "td"] if f.reliable]
    no_td = [f for f in tungsten_fits[False, "no-td"] if f.reliable]
    d_td = np.array([f.d_nm for f in td])
    d_no = np.array([f.d_nm for f in no_td])
    # The README's figures (paper's cap): 8.5 +- 0.4 nm with TD, 9.7 +- 0.4 without.
    assert 8.0 < d_td.mean() < 9.0 and 9.2 < d_no.mean() < 10.3
    assert d_no.mean() / d_td.mean() == pytest.approx(1.146, abs=0.03)
    errors = np.array([f.d_err_nm for f in td])
    # Per-test errors (profile likelihood, correlated residuals, window systematic) are
    # of the size of the test-to-test spread, not 40x below it.
    assert np.sqrt(np.mean(errors ** 2)) > 0.5 * d_td.std(ddof=1)
    assert all(f.d_ci95_nm[0] < f.d_nm < f.d_ci95_nm[1] for f in td)
    flagged = {f.curve for f in tungsten_fits[False, "td"] if not f.reliable}
    assert "Test 10" in flagged  # no pop-in, unloading far from the loading: not elastic


@needs_shared
def test_triboscan_spheres_modulus_against_hertz():
    files = sorted((INSTRUMENTS / "triboscan").glob("*.txt"))
    assert len(files) == 3
    moduli = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for path in files:
            (curve,) = read_curves(path)
            td = fit_modulus(curve, tip=Sphere(radius_nm=5323), poisson=0.25, max_load_mN=20)
            no_td = fit_modulus(curve, tip=Sphere(radius_nm=5323), poisson=0.25,
                                max_load_mN=20, model="no-td")
            prep = td.preparation
            # The preload, lift-off and re-approach stay out of the window.
            assert prep.window["start_index"] >= prep.surface.index
            assert prep.window["start_depth_nm"] >= prep.surface.depth_nm - 1.0
            assert td.tip == "sphere:5323" and td.reliable
            # Without TD the sphere model is Hertz (h/R < 0.03): within 2 %; TD lowers E*
            # by a few per cent (nu = 0.25), as its stiffness is higher at the same E*.
            assert no_td.reduced_modulus_GPa == pytest.approx(td.hertz.reduced_modulus_GPa,
                                                              rel=0.02)
            assert 0.95 < td.reduced_modulus_GPa / no_td.reduced_modulus_GPa < 0.995
            moduli.append(td.reduced_modulus_GPa)
    # Three grains of an anisotropic mineral on a thin section: 105-135 GPa.
    assert np.ptp(moduli) / np.mean(moduli) < 0.25


@needs_shared
def test_fused_silica_is_flagged_not_elastic():
    curve = read_curves(INSTRUMENTS / "agilent" / "FS_Calibration.xls")[0]
    with pytest.warns(UserWarning, match="not elastic"):
        fit = fit_bluntness(curve, reduced_modulus_GPa=69.6, poisson=0.18)
    assert "not elastic" in fit.flags and not fit.reliable
    assert fit.preparation.plastic_fraction > 0.2


@needs_shared
@pytest.mark.slow
def test_instrument_folder_batch_every_test_is_a_row(tmp_path):
    result = fit_batch(INSTRUMENTS, reduced_modulus_GPa=100.0, poisson=0.3, models=("td",),
                       out=tmp_path, figures=False, progress=False)
    rows = result.rows
    assert len(rows) >= 80
    for row in rows:
        if row.status == "failed":
            assert row.error, row
        else:
            assert row.surface_nm is not None and row.surface_method and row.d_td_nm > 0, row
    assert sum(r.status != "failed" for r in rows) >= 60
    assert (tmp_path / "fits.csv").exists() and (tmp_path / "fits.json").exists()
