"""Oliver-Pharr and calibration on the shared Agilent files (fused silica, NiAl CSM).

References held here:
- fused silica E = 72 GPa, nu = 0.18 (the reference the calibration set is made for);
- micromechanics 1.3.5 (PyPI) on the same files, run by ``benchmarks/op_peer.py``: its
  calibration of ``FS_Calibration.xls`` gives area prefactors [25.9909, 305.698, 2050.70]
  (nm units, A = sum C_i hc^(2^(1-i)), no beta, no gamma; its own test expects the same
  list) and a frame compliance of 4.3662e-5 um/mN = 0.043662 nm/mN; with that calibration
  its NiAl E medians are 138.7, 144.2, 153.9, 164.8 GPa for hc in 100-200, 200-400,
  400-800, 800-1500 nm;
- the instrument's own CSM modulus and hardness channels (its area function, beta = 1).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from nanoindent_ase.io import read_curves
from nanoindent_ase.oliverpharr import calibrate, oliver_pharr

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "instruments" / "agilent"
FS, NIAL = DATA / "FS_Calibration.xls", DATA / "NiAl_GM3.xls"
PEER_PREFACTORS = (25.99088100777346, 305.6978416681741, 2050.70109154738)
PEER_COMPLIANCE_NM_PER_MN = 0.043662
PEER_NIAL_E = {(100, 200): 138.7, (200, 400): 144.2, (400, 800): 153.9, (800, 1500): 164.8}

pytestmark = pytest.mark.skipif(not FS.exists(), reason="shared instrument data not present")


def _peer_area(hc):
    return sum(c * hc ** (2.0 ** (1 - k)) for k, c in enumerate(PEER_PREFACTORS))


@pytest.fixture(scope="module")
def fused_silica():
    return read_curves(FS)


@pytest.fixture(scope="module")
def nial():
    return read_curves(NIAL)


def _profile_points(result):
    cat = np.concatenate
    return (cat([p.hc_nm for p in result.profiles]), cat([p.E_GPa for p in result.profiles]),
            cat([p.H_GPa for p in result.profiles]))


@pytest.mark.slow
def test_calibration_applied_back_gives_72_GPa_with_no_trend(fused_silica):
    calibration = calibrate(fused_silica, modulus_GPa=72.0, poisson=0.18)
    assert calibration.frame_compliance_nm_per_mN > 0
    low, high = calibration.depth_range_nm
    assert low < 50 and high > 1300
    result = oliver_pharr(fused_silica, poisson=0.18, calibration=calibration)
    assert len(result.cycles) == 16 and all(row.ok for row in result.cycles)
    for row in result.cycles:  # the unloadings, at hc ~ 1350 nm
        assert row.E_GPa == pytest.approx(72.0, rel=0.02), row.test
    hc, E, _ = _profile_points(result)
    inside = (hc >= low) & (hc <= high)
    edges = np.geomspace(low, high, 8)
    medians = [np.median(E[inside & (hc >= a) & (hc < b)]) for a, b in zip(edges, edges[1:])]
    np.testing.assert_allclose(medians, 72.0, rtol=0.02)
    slope = np.polyfit(np.log10(hc[inside]), E[inside], 1)[0]
    decades = np.log10(high / low)
    assert abs(slope * decades) < 0.02 * 72.0  # no trend over the calibrated range


@pytest.mark.slow
def test_calibration_agrees_with_micromechanics_as_areas(fused_silica):
    # The peer's convention: no beta, no gamma; compare areas, not coefficient lists.
    calibration = calibrate(fused_silica, modulus_GPa=72.0, poisson=0.18, gamma=1.0, beta=1.0)
    hc = np.array([100.0, 200.0, 500.0, 1000.0, 1500.0])
    np.testing.assert_allclose(calibration.area(hc) / _peer_area(hc), 1.0, atol=0.02)
    assert calibration.area(50.0) / _peer_area(50.0) == pytest.approx(1.0, abs=0.10)
    assert abs(calibration.frame_compliance_nm_per_mN - PEER_COMPLIANCE_NM_PER_MN) \
        < calibration.frame_compliance_err_nm_per_mN


@pytest.mark.slow
def test_file_area_function_reproduces_the_instruments_own_csm_channels(nial):
    result = oliver_pharr(nial[:4], poisson=0.3, gamma=1.0, beta=1.0)
    assert result.cycles[0].area_source == "file"
    for profile in result.profiles:
        ok = np.isfinite(profile.instrument_E_GPa) & (profile.hc_nm > 50)
        e_ratio = profile.E_GPa[ok] / profile.instrument_E_GPa[ok]
        h_ratio = profile.H_GPa[ok] / profile.instrument_H_GPa[ok]
        assert np.median(e_ratio) == pytest.approx(1.0, abs=5e-3)
        assert np.median(h_ratio) == pytest.approx(1.0, abs=5e-3)


@pytest.mark.slow
def test_nial_csm_profiles_with_the_fused_silica_calibration(fused_silica, nial):
    calibration = calibrate(fused_silica, modulus_GPa=72.0, poisson=0.18, gamma=1.0, beta=1.0)
    result = oliver_pharr(nial, poisson=0.3, calibration=calibration, gamma=1.0, beta=1.0)
    assert len(result.profiles) == 20
    hc, E, H = _profile_points(result)
    for (low, high), reference in PEER_NIAL_E.items():
        band = (hc >= low) & (hc < high)
        assert np.median(E[band]) == pytest.approx(reference, rel=0.02)
    # With the refined TD correction every E is lower by gamma (NiAl, nu = 0.3).
    refined = oliver_pharr(nial, poisson=0.3, calibration=calibration, gamma="refined", beta=1.0)
    ratio = np.median(np.concatenate([p.E_gamma1_GPa / p.E_refined_GPa for p in refined.profiles]))
    assert 1.03 < ratio < 1.09
