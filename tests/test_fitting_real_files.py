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
            for tangential in (True, False):
                out[drift, tangential] = [fit_bluntness(c, reduced_modulus_GPa=ER, poisson=NU,
                                                        tangential=tangential, drift=drift)
                                          for c in curves]
    return out


@pytest.mark.slow
def test_tungsten_hertz_radius_with_and_without_drift(tungsten_fits):
    off = [f for f in tungsten_fits[False, True] if f.reliable]
    on = [f for f in tungsten_fits[True, True] if f.reliable]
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
    td = [f for f in tungsten_fits[False, True] if f.reliable]
    no_td = [f for f in tungsten_fits[False, False] if f.reliable]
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
    flagged = {f.curve for f in tungsten_fits[False, True] if not f.reliable}
    assert "Test 10" in flagged  # no pop-in, unloading far from the loading: not elastic


#: Glaucophane single-crystal stiffness (GPa, Voigt; Bezacier et al. 2010, EPSL 289, 198,
#: Brillouin scattering; x2 the monoclinic b axis), the mineral of the TriboScan grains.
GLAUCOPHANE_VOIGT = {(0, 0): 122.3, (1, 1): 231.5, (2, 2): 254.6, (3, 3): 79.6, (4, 4): 52.8,
                     (5, 5): 51.2, (0, 1): 45.7, (0, 2): 37.2, (1, 2): 74.9, (0, 4): 2.3,
                     (1, 4): -4.8, (2, 4): -2.37, (3, 5): 8.9}


def _triboscan_windows():
    """Each sphere file's elastic window by the Hertz test (fitting.prepare)."""
    from nanoindent_ase.fitting.prepare import prepare_curve

    out = {}
    for path in sorted((INSTRUMENTS / "triboscan").glob("*.txt")):
        (curve,) = read_curves(path)
        out[path.name.split("_")[0]] = (curve, prepare_curve(curve, elastic_limit="hertz"))
    return out


@needs_shared
def test_triboscan_elastic_limit_without_pop_in():
    windows = _triboscan_windows()
    assert sorted(windows) == ["grain1", "grain2", "grain3"]
    # grain 1 has no pop-in: the Hertz test ends its window where the load falls 2 %
    # below the Hertz law (measured 35 mN, 178 nm; the residuals of a 12 mN Hertz fit
    # stay within 0.2 mN up to 25 mN and reach -1 mN at 35 mN). Grains 2 and 3 end at
    # 0.95 of their first pop-in (32.7 mN, 5.7 nm burst; 84.8 mN, 45.7 nm burst).
    _, first = windows["grain1"]
    assert first.pop_in is None and first.window["end_reason"] == "hertz departure"
    assert 25.0 < first.window["end_load_mN"] < 45.0
    assert first.window["hertz_limit"]["departure_percent"] < -2.0
    for name, pop_load in (("grain2", 32.7), ("grain3", 84.8)):
        _, prep = windows[name]
        assert prep.window["end_reason"] == "pop-in"
        assert prep.pop_in.load_mN == pytest.approx(pop_load, abs=0.5)
        assert prep.window["hertz_limit"]["reason"] == "end of range"
    for _, prep in windows.values():
        # The preload, lift-off and re-approach stay out; the surface is in the result.
        assert prep.window["start_index"] >= prep.surface.index
        assert -45.0 < prep.surface.depth_nm < -25.0 and prep.surface.method
        for pop in prep.pop_ins:
            assert pop.load_mN > prep.surface.baseline_mN + 10 * prep.surface.noise_mN


@needs_shared
def test_triboscan_spheres_modulus_against_hertz():
    moduli = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for curve, prep in _triboscan_windows().values():
            # No limits given: a sphere's window ends at the Hertz limit or the first
            # pop-in by default, the same window as the Hertz test's above.
            td = fit_modulus(curve, tip=Sphere(radius_nm=5323), poisson=0.25)
            no_td = fit_modulus(curve, tip=Sphere(radius_nm=5323), poisson=0.25,
                                tangential=False)
            assert td.preparation.window["end_load_mN"] == pytest.approx(
                prep.window["end_load_mN"], rel=1e-9)
            assert td.preparation.window["end_reason"] == prep.window["end_reason"]
            assert td.tip == "sphere:5323" and td.reliable
            assert td.preparation.window["start_index"] >= td.preparation.surface.index
            # Without TD the sphere model is Hertz (h/R < 0.06): within 2 %; TD lowers E*
            # by 3-5 % (nu = 0.25), its stiffness being higher at the same E*.
            assert no_td.reduced_modulus_GPa == pytest.approx(td.hertz.reduced_modulus_GPa,
                                                              rel=0.02)
            assert 0.94 < td.reduced_modulus_GPa / no_td.reduced_modulus_GPa < 0.99
            moduli.append(no_td.reduced_modulus_GPa)
    # Measured (Hertz-equivalent, no TD): 118.7, 115.3, 141.7 GPa; the unloadings
    # (Oliver-Pharr, sphere area) give 118.8, 120.7, 145.6: grain 3 is stiffer either way.
    spread = np.ptp(moduli) / np.mean(moduli)
    assert 0.1 < spread < 0.3
    assert moduli[2] > 1.1 * max(moduli[:2])


def test_glaucophane_orientation_spread_covers_the_grains():
    from nanoindent_ase.materials import ElasticConstants
    from nanoindent_ase.materials.anisotropic_batch import indentation_moduli

    C = np.zeros((6, 6))
    for (i, j), value in GLAUCOPHANE_VOIGT.items():
        C[i, j] = C[j, i] = value
    glaucophane = ElasticConstants.from_voigt(C)
    normals = np.eye(3)
    M = indentation_moduli(glaucophane, normals, n_phi=64, n_omega=64)
    reduced = 1.0 / (1.0 / M + (1.0 - 0.07 ** 2) / 1141.0)  # diamond indenter
    # Vlassak-Nix: indenting along x1 (a*) gives E* = 113.9 GPa, along x3 (c) 171.4 GPa;
    # 2000 random normals give 113.6-171.5 GPa (median 146): a 40 % spread, twice the
    # 20 % between the three grains, whose 115-142 GPa sit inside it.
    assert reduced[0] == pytest.approx(113.9, abs=0.5)
    assert reduced[2] == pytest.approx(171.4, abs=0.5)
    assert (reduced.max() - reduced.min()) / reduced.mean() > 0.35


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
    result = fit_batch(INSTRUMENTS, reduced_modulus_GPa=100.0, poisson=0.3, tangential=(True,),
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
