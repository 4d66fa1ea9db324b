"""The physical API: indentation.py (crystal -> moduli -> curve) and model/curves.py."""

import math
import warnings

import numpy as np
import pytest

from nanoindent_ase import load_curve, modulus_bias, relative_deviation, sample_moduli
from nanoindent_ase.materials import ElasticConstants, Indenter
from nanoindent_ase.model.contact import ModelValidityWarning
from nanoindent_ase.model.curves import NM2_GPA_TO_MN, load_curve_from_modulus, stiffness_eq9

D_LIF = 31.7


# -- moduli ----------------------------------------------------------------------------

def test_paper_preset_reduced_modulus_by_hand():
    m = sample_moduli("LiF-paper", indenter="paper")
    expected = 1.0 / ((1 - 0.2**2) / 114.0 + (1 - 0.072**2) / 1143.0)
    assert m.E_GPa == pytest.approx(114.0) and m.poisson == pytest.approx(0.2)
    assert m.indentation_modulus_GPa == pytest.approx(114.0 / 0.96)
    assert m.reduced_modulus_GPa == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("normal", [(0, 0, 1), (1, 1, 0), (1, 1, 1), (1, 2, 3)])
def test_tungsten_nearly_isotropic(normal):
    """W (Zener ratio 1.01): the Vlassak-Nix M equals E/(1-nu^2) to a fraction of 1 %."""
    m = sample_moduli("W", surface_normal=normal)
    plane_strain = m.E_GPa / (1 - m.poisson**2)
    assert m.zener_ratio == pytest.approx(1.01, abs=0.005)
    assert m.indentation_modulus_GPa == pytest.approx(plane_strain, rel=2e-3)


def test_anisotropic_lif_depends_on_surface():
    m001 = sample_moduli("LiF", surface_normal=(0, 0, 1)).indentation_modulus_GPa
    m111 = sample_moduli("LiF", surface_normal=(1, 1, 1)).indentation_modulus_GPa
    assert m111 > m001 * 1.02  # Zener ratio 1.8: stiffer along <111>


def test_rigid_indenter_gives_indentation_modulus():
    m = sample_moduli("KCl-paper", indenter=Indenter.rigid())
    assert m.reduced_modulus_GPa == pytest.approx(m.indentation_modulus_GPa, rel=1e-12)


# -- curves: eq. 17 --------------------------------------------------------------------

@pytest.mark.parametrize("method", ["table", "formula", "bem"])
def test_curve_is_exactly_h_to_three_halves_at_nu_half(method):
    """nu = 0.5: no TD arise (eps = 0), P0 is constant and P ~ h^(3/2) exactly."""
    depths = np.array([3.0, 12.0, 30.0]) if method == "bem" else np.linspace(1, 30, 30)
    curve = load_curve_from_modulus(100.0, 0.5, bluntness_nm=D_LIF, depth_nm=depths,
                                    method=method, tol=1e-3)
    ratio = curve.load_mN / curve.depth_nm**1.5
    assert np.ptp(ratio) <= 1e-12 * ratio.max()
    np.testing.assert_allclose(curve.stiffness_mN_per_nm, 1.5 * curve.load_mN / curve.depth_nm,
                               rtol=1e-8)
    no_td = load_curve_from_modulus(100.0, 0.5, bluntness_nm=D_LIF, depth_nm=depths,
                                    method=method, tol=1e-3, tangential=False)
    np.testing.assert_allclose(curve.load_mN, no_td.load_mN, rtol=1e-12)


def test_curve_follows_eq17_in_physical_units():
    """P = pi E* sqrt(2 d) P0 h^(3/2), with nm^2 GPa = 1e-6 mN."""
    curve = load_curve("LiF-paper", bluntness_nm=D_LIF, depth_nm=25.0, n_points=5,
                       indenter="paper")
    E = sample_moduli("LiF-paper", indenter="paper").reduced_modulus_GPa
    expected = math.pi * E * np.sqrt(2 * D_LIF) * curve.P0 * curve.depth_nm**1.5 * 1e-6
    np.testing.assert_allclose(curve.load_mN, expected, rtol=1e-12)
    assert NM2_GPA_TO_MN == 1e-6
    # 25 nm on LiF is a few tenths of a mN (Fig. 4 of the paper: ~0.4-0.5 mN).
    assert 0.3 < curve.load_mN[-1] < 0.6


def test_td_raises_the_load_by_eq8():
    """With TD the load is higher; dev = (P - P_noTD)/P follows eq. 8 within 0.3 %."""
    td = load_curve("LiF-paper", bluntness_nm=D_LIF, depth_nm=[25.0], indenter="paper")
    no = load_curve("LiF-paper", bluntness_nm=D_LIF, depth_nm=[25.0], indenter="paper",
                    tangential=False)
    dev = float((td.load_mN[0] - no.load_mN[0]) / td.load_mN[0])
    assert 0.025 < dev < 0.04
    model = relative_deviation(0.2, [25.0 / D_LIF])
    assert model.dev_model[0] == pytest.approx(dev, rel=1e-6)
    assert model.dev_formula[0] == pytest.approx(dev, abs=3e-3)


def test_load_scales_with_modulus_not_poisson_alone():
    a = load_curve_from_modulus(50.0, 0.3, bluntness_nm=30.0, depth_nm=20.0, n_points=4)
    b = load_curve_from_modulus(100.0, 0.3, bluntness_nm=30.0, depth_nm=20.0, n_points=4)
    np.testing.assert_allclose(b.load_mN, 2 * a.load_mN, rtol=1e-12)


def test_stiffness_is_the_derivative_of_the_load():
    h = np.array([2.0, 10.0, 25.0])
    step = 1e-3
    curve = load_curve("KCl-paper", bluntness_nm=31.5, depth_nm=h)
    up = load_curve("KCl-paper", bluntness_nm=31.5, depth_nm=h + step)
    down = load_curve("KCl-paper", bluntness_nm=31.5, depth_nm=h - step)
    numeric = (up.load_mN - down.load_mN) / (2 * step)
    np.testing.assert_allclose(curve.stiffness_mN_per_nm, numeric, rtol=1e-5)


def test_stiffness_eq9_close_to_the_model():
    """Eq. 9 (the derivative of the power-law fit, eq. 7) against the converged curve."""
    depth = np.array([10.0, 20.0, 30.0])
    curve = load_curve_from_modulus(100.0, 0.2, bluntness_nm=D_LIF, depth_nm=depth)
    eq9 = stiffness_eq9(100.0, 0.2, bluntness_nm=D_LIF, depth_nm=depth)
    np.testing.assert_allclose(eq9, curve.stiffness_mN_per_nm, rtol=0.01)


def test_lengths_in_metres_are_rejected():
    with pytest.raises(ValueError, match="metres"):
        load_curve("LiF", bluntness_nm=31.7e-9, depth_nm=30.0)
    with pytest.raises(ValueError, match="metres"):
        load_curve("LiF", bluntness_nm=31.7, depth_nm=30e-9)


@pytest.mark.parametrize("kw, message", [
    ({"bluntness_nm": "31.7"}, "bluntness_nm must be a number"),
    ({"depth_nm": "30"}, "depth_nm must be numbers"),
    ({"surface_normal": "001"}, "surface_normal must be a non-zero 3-vector"),
    ({"surface_normal": (0, 0, 0)}, "non-zero 3-vector"),
    ({"indenter": {"name": "x", "E_GPa": 1.141e12, "poisson": 0.07}}, "looks like Pa"),
])
def test_bad_values_are_refused_with_their_name(kw, message):
    """Issue 17: strings where numbers belong, and moduli in Pa, refused by name."""
    args = {"bluntness_nm": 31.7, "depth_nm": 30.0, "n_points": 3, **kw}
    with pytest.raises(ValueError, match=message):
        load_curve("LiF", **args)


def test_sample_moduli_dict_round_trip_and_indenter_dicts():
    from nanoindent_ase.indentation import SampleModuli

    moduli = sample_moduli("Cu", indenter={"name": "steel", "E_GPa": 200.0, "poisson": 0.3},
                           surface_normal=(1, 1, 1))
    assert moduli.indenter == "steel"
    assert SampleModuli.from_dict(moduli.to_dict()) == moduli
    # E* = 1/(1/M + (1 - 0.09)/200) with M the Vlassak-Nix modulus of Cu(111)
    expected = 1.0 / (1.0 / moduli.indentation_modulus_GPa + 0.91 / 200.0)
    assert moduli.reduced_modulus_GPa == pytest.approx(expected, rel=1e-14)


def test_unknown_material_suggests_close_names():
    with pytest.raises(KeyError, match="LiF"):
        load_curve("LiFF", bluntness_nm=31.7, depth_nm=30.0)


def test_stiff_sample_warns_that_the_tip_is_not_rigid():
    with pytest.warns(ModelValidityWarning, match="E_s/E_i"):
        load_curve(ElasticConstants.isotropic(600.0, 0.25), bluntness_nm=30, depth_nm=10,
                   n_points=3)


# -- the modulus bias, eqs. 11 and 12 -------------------------------------------------

@pytest.mark.parametrize("x", [0.1, 0.5, 1.0])
def test_bias_is_one_at_nu_half(x):
    bias = modulus_bias(0.5, x)
    for ratio in (bias.ratio_eq11, bias.ratio_eq11_unexpanded, bias.ratio_eq12, bias.ratio_bem):
        assert ratio == pytest.approx(1.0, abs=1e-12)
    assert bias.overestimate_percent == pytest.approx(0.0, abs=1e-10)


@pytest.mark.parametrize("nu", [0.0, 0.1, 0.2, 0.3, 0.4, 0.45])
@pytest.mark.parametrize("x", [0.1, 0.25, 0.5, 1.0])
def test_eq11_agrees_with_the_stiffness_of_the_converged_curves(nu, x):
    """Measured: eq. 11 and S_noTD/S_TD of the converged curves agree to <= 0.1 %
    (of the ratio; the bias 1 - ratio itself is 1-6 %); the issue expected about 1 %."""
    bias = modulus_bias(nu, x)
    assert bias.ratio_eq11 == pytest.approx(bias.ratio_bem, rel=1.2e-3)
    assert bias.ratio_eq11_unexpanded == pytest.approx(bias.ratio_bem, rel=1.2e-3)
    assert bias.ratio_bem < 1.0  # neglecting TD overestimates the modulus


def test_eq11_against_a_direct_bem_stiffness():
    """S_noTD/S_TD from three BEM solves around h/d = 0.5 (central difference)."""
    nu, x = 0.2, 0.5
    depths = np.array([0.45, 0.5, 0.55])
    td = load_curve_from_modulus(1.0, nu, bluntness_nm=1.0, depth_nm=depths, method="bem",
                                 tol=3e-4)
    no = load_curve_from_modulus(1.0, nu, bluntness_nm=1.0, depth_nm=depths, method="bem",
                                 tol=3e-4, tangential=False)
    ratio = no.stiffness_mN_per_nm[1] / td.stiffness_mN_per_nm[1]
    bias = modulus_bias(nu, x)
    assert ratio == pytest.approx(bias.ratio_eq11, rel=3e-3)
    assert ratio == pytest.approx(bias.ratio_bem, rel=3e-3)


def test_eq12_is_eq11_at_full_depth():
    bias = modulus_bias(0.2, 1.0)
    assert bias.ratio_eq12 == pytest.approx(bias.ratio_eq11, rel=1e-12)
    assert 0.04 < bias.b < 0.05  # Table 1: 1e2 b = 4.63 at nu = 0.2


def test_bias_with_residual_depth_uses_hmax_minus_hf():
    assert modulus_bias(0.2, 1.0, 0.5).ratio_eq11 == pytest.approx(
        modulus_bias(0.2, 0.5).ratio_eq11)
    with pytest.raises(ValueError, match="exceed"):
        modulus_bias(0.2, 0.5, 0.5)


def test_bias_names_its_depths_as_the_rest_of_the_api():
    # One spelling per concept: the maximum and the final (residual) depth over d.
    bias = modulus_bias(poisson=0.2, max_depth_over_d=1.0, final_depth_over_d=0.5)
    assert (bias.max_depth_over_d, bias.final_depth_over_d) == (1.0, 0.5)
    assert bias.ratio_eq11 == pytest.approx(modulus_bias(0.2, 0.5).ratio_eq11)
    assert {"max_depth_over_d", "final_depth_over_d"} <= set(bias.to_dict())
    with pytest.raises(TypeError):
        modulus_bias(poisson=0.2, hmax_over_d=1.0)  # the old spelling is gone


# -- known problems (reported; not fixed here because these files belong to others) ----

def test_modulus_bias_with_bem():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        bem = modulus_bias(0.2, 0.5, method="bem", tol=1e-3)
        table = modulus_bias(0.2, 0.5, method="table")
    assert bem.ratio_bem == pytest.approx(table.ratio_bem, abs=2e-3)


def test_self_similar_tip_stiffness_with_bem():
    from nanoindent_ase.tips import Cone

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        curve = load_curve_from_modulus(100.0, 0.3, bluntness_nm=None,
                                        depth_nm=np.array([10.0, 20.0, 30.0]),
                                        tip=Cone(70.3), method="bem", tol=1e-3)
    assert np.all(np.isfinite(curve.stiffness_mN_per_nm))
    # P = C E* h^2: S = 2 P / h exactly.
    assert np.allclose(curve.stiffness_mN_per_nm, 2 * curve.load_mN / curve.depth_nm, rtol=1e-4)


def test_no_td_curve_of_depth_dependent_tip_is_solved_per_depth():
    """Regression: the exact blunted tip's f0 changes with h/d, so even without TD P0 does."""
    import warnings

    from nanoindent_ase.model.curves import evaluate_P0
    from nanoindent_ase.tips import BluntedBerkovich

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ev = evaluate_P0(BluntedBerkovich(shape="exact"), [0.5, 5.0], 0.3, tangential=False,
                         method="bem", tol=1e-3)
    assert ev.P0[1] > ev.P0[0] * 1.03


def test_eq8_and_eq11_formulas_are_one_implementation():
    # eq. 8: b sqrt(x) / (P0(0.5) + b sqrt(x)); eq. 11: 1 - b sqrt(x); eq. 12 = eq. 11 at x = 1
    from nanoindent_ase.model.curves import eq8_deviation, eq11_bias, modulus_bias

    assert eq8_deviation(0.05, 1.25, 4.0) == pytest.approx(0.1 / 1.35)
    np.testing.assert_allclose(eq11_bias(np.array([0.05, 0.02]), 0.25), [0.975, 0.99])
    bias = modulus_bias(0.2, 1.0)
    assert bias.ratio_eq12 == pytest.approx(1.0 - bias.b)
