"""load_curve(..., anisotropic=True): the refined model on the crystal face itself."""

import json
import warnings

import numpy as np
import pytest

from nanoindent_ase.indentation import AnisotropicLoadCurve, load_curve, sample_moduli
from nanoindent_ase.materials import resolve_material
from nanoindent_ase.model import ModelValidityWarning, anisotropic_P0
from nanoindent_ase.tips import BluntedBerkovich, Paraboloid


def _hertz_mN(modulus_GPa, radius_nm, depth_nm):
    """Hertz: P = 4/3 E* sqrt(R) h^(3/2), in mN with E* in GPa and lengths in nm."""
    return 4.0 / 3.0 * modulus_GPa * np.sqrt(radius_nm) * np.asarray(depth_nm) ** 1.5 * 1e-6


def _quiet(**kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelValidityWarning)
        return load_curve(**kwargs)


def test_nearly_isotropic_tungsten_equals_the_isotropic_curve():
    # W: Zener ratio 1.01, so the crystal's kernels are nearly the isotropic ones and
    # the refined curve equals the VN-modulus + VRH-TD one (measured: 2e-4 at tol 1e-2).
    common = dict(material="W", bluntness_nm=100.0, depth_nm=[10.0, 50.0, 100.0],
                  surface_normal=(0, 0, 1), tol=1e-2)
    crystal = _quiet(anisotropic=True, method="bem", **common)  # auto would keep the approx.
    isotropic = _quiet(**common)
    assert isinstance(crystal, AnisotropicLoadCurve)
    assert crystal.method == "bem-anisotropic"
    assert isotropic.method != "bem-anisotropic"
    np.testing.assert_allclose(crystal.load_mN, isotropic.load_mN, rtol=1e-3)
    np.testing.assert_allclose(crystal.stiffness_mN_per_nm, isotropic.stiffness_mN_per_nm,
                               rtol=1e-3)
    assert crystal.reduced_modulus_GPa == pytest.approx(isotropic.reduced_modulus_GPa,
                                                        rel=1e-12)
    assert abs(crystal.model_error) < 1e-3
    assert crystal.poisson == pytest.approx(isotropic.poisson, rel=1e-12)
    assert any("model error" in note for note in crystal.warnings)


def test_copper_001_without_td_is_hertz_with_the_vlassak_nix_modulus():
    # Cu (001), Zener 3.2: the paraboloid's contact is only slightly non-circular (the
    # four-fold term acts at second order), so the load is Hertz's with M (measured 1.3e-4).
    depth = np.array([5.0, 10.0, 20.0])
    curve = _quiet(material="Cu", bluntness_nm=None, depth_nm=depth, tip=Paraboloid(100.0),
                   indenter="rigid", tangential=False, anisotropic=True, tol=1e-2)
    M = sample_moduli("Cu", indenter="rigid", surface_normal=(0, 0, 1)).indentation_modulus_GPa
    assert curve.modulus_GPa == pytest.approx(M, rel=1e-9)
    assert curve.reduced_modulus_GPa == pytest.approx(M, rel=1e-9)  # rigid indenter
    np.testing.assert_allclose(curve.load_mN, _hertz_mN(M, 100.0, depth), rtol=2e-3)
    np.testing.assert_allclose(curve.stiffness_mN_per_nm,
                               2.0 * M * np.sqrt(100.0 * depth) * 1e-6, rtol=2e-3)
    # The same comparison held against Hertz with the isotropic VRH modulus fails:
    # the anisotropy of the normal problem is what the VN modulus captures.
    vrh = sample_moduli("Cu", indenter="rigid").indentation_modulus_GPa
    assert abs(M / vrh - 1) > 0.05


def test_the_curve_round_trips_through_json():
    curve = _quiet(material="W", bluntness_nm=100.0, depth_nm=[20.0, 40.0],
                   anisotropic=True, tol=1e-2, tip_azimuth_deg=10.0)
    data = json.loads(json.dumps(curve.to_dict(), allow_nan=False))
    back = AnisotropicLoadCurve.from_dict(data)
    assert back.model_error == curve.model_error
    assert back.surface_normal == (0.0, 0.0, 1.0)
    assert back.tip_azimuth_deg == 10.0
    np.testing.assert_array_equal(back.load_mN, curve.load_mN)


@pytest.mark.parametrize("kwargs, match", [
    ({"material": "LiF-paper"}, "isotropic"),
    ({"material": "LiF", "method": "table"}, "method='table'"),
    ({"material": "LiF", "surface_normal": (0, 0, 0)}, "surface_normal"),
])
def test_refusals(kwargs, match):
    with pytest.raises(ValueError, match=match):
        load_curve(bluntness_nm=100.0, depth_nm=[10.0], anisotropic=True, **kwargs)


def test_azimuth_without_anisotropy_is_refused():
    with pytest.raises(ValueError, match="tip_azimuth_deg"):
        load_curve("LiF", bluntness_nm=100.0, depth_nm=[10.0], tip_azimuth_deg=30.0)


def test_model_error_of_copper_agrees_with_the_one_grid_comparison():
    # The curve's model error (its sweep against the isotropic P0 model) against
    # anisotropic_P0, where all four problems share one grid (measured: P0 3e-5 apart,
    # model errors -1.81e-3 and -1.65e-3).
    curve = _quiet(material="Cu", bluntness_nm=100.0, depth_nm=[25.0, 50.0, 100.0],
                   anisotropic=True, tol=1e-3, indenter="rigid")
    reference = anisotropic_P0(resolve_material("Cu").voigt_GPa, BluntedBerkovich(), 1.0,
                               poisson=curve.poisson, grid=48)
    assert curve.P0[-1] == pytest.approx(reference.P0_td, rel=1e-3)
    assert curve.model_error == pytest.approx(reference.model_error, abs=1e-3)
    assert curve.model_error < 0  # Cu (001): the isotropic approximation overestimates


def test_berkovich_on_001_rotated_by_90_degrees_gives_the_same_curve():
    common = dict(material="LiF", bluntness_nm=100.0, depth_nm=[50.0, 100.0],
                  anisotropic=True, tol=1e-3)
    base = _quiet(tip_azimuth_deg=0.0, **common)
    turned = _quiet(tip_azimuth_deg=90.0, **common)
    np.testing.assert_allclose(turned.load_mN, base.load_mN, rtol=1e-6)
    # At 30 degrees the three faces meet other crystal directions (measured: +3.2e-4).
    other = _quiet(tip_azimuth_deg=30.0, **common)
    assert other.load_mN[-1] / base.load_mN[-1] - 1 > 1e-4



def test_auto_keeps_the_isotropic_approximation_where_its_bound_meets_tol():
    # W: Zener ratio 1.010, bound 0.0025 |ln A| = 2.5e-5 for the blunted Berkovich, below
    # tol = 1e-4: method="auto" keeps the cheap approximation and says so; bem solves.
    auto = load_curve("W", bluntness_nm=30.0, depth_nm=[5.0, 10.0, 20.0], anisotropic=True,
                      tol=1e-4)
    assert auto.method == "isotropic-approximation"
    assert auto.model_error == pytest.approx(0.0025 * np.log(1.0100629), rel=1e-3)
    assert any("kept" in note for note in auto.warnings)
    iso = load_curve("W", bluntness_nm=30.0, depth_nm=[5.0, 10.0, 20.0],
                     surface_normal=(0, 0, 1))
    np.testing.assert_allclose(auto.load_mN, iso.load_mN, rtol=1e-12)
    # LiF (A = 1.82): bound 0.0025 ln 1.82 = 1.5e-3, so auto solves on the crystal below it
    from nanoindent_ase.indentation import _isotropic_error_bound

    assert _isotropic_error_bound(BluntedBerkovich(), 1.82) == pytest.approx(1.497e-3,
                                                                            rel=1e-3)
    assert _isotropic_error_bound(Paraboloid(), 1.82) == pytest.approx(6.59e-3, rel=1e-3)
    assert _isotropic_error_bound(BluntedBerkovich(), None) is None  # not cubic: no bound
