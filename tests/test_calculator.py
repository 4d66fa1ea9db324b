"""IndentationCalculator: ASE conventions, units, parameters and bad input."""

import json
import warnings

import numpy as np
import pytest
from ase import units
from ase.build import bulk
from ase.calculators.calculator import PropertyNotImplementedError, all_changes
from ase.calculators.emt import EMT
from calculator_setup import lif_crystal, make_calc

from nanoindent_ase import modulus_bias, sample_moduli
from nanoindent_ase.calculator import (
    GPA_TO_ASE,
    MN_PER_NM_TO_ASE,
    MN_TO_ASE,
    NM_TO_ASE,
    IndentationCalculator,
    UnknownParameterError,
    register_with_ase,
)
from nanoindent_ase.materials import ElasticConstants, Indenter
from nanoindent_ase.tips import BluntedBerkovich


@pytest.fixture
def lif():
    return lif_crystal()


_calc = make_calc


# -- units -----------------------------------------------------------------------------

def test_unit_constants_from_first_principles():
    # 1 eV/Å = e J / 1e-10 m, so 1 mN = 1e-3 N is 1e-3 * 1e-10 / e eV/Å.
    assert MN_TO_ASE == pytest.approx(1e-3 * 1e-10 / units._e, rel=1e-9)
    assert MN_TO_ASE == pytest.approx(6.2415e5, rel=1e-4)
    # 1 GPa = 1e9 J/m^3 = 1e9 * 1e-30 / e eV/Å^3 (1/160.2 eV/Å^3).
    assert GPA_TO_ASE == pytest.approx(1e9 * 1e-30 / units._e, rel=1e-9)
    assert 1 / GPA_TO_ASE == pytest.approx(160.2177, rel=1e-5)
    assert NM_TO_ASE == 10.0
    assert MN_PER_NM_TO_ASE == pytest.approx(MN_TO_ASE / 10.0)


def test_results_in_ase_units_getters_in_gpa_nm_mn(lif):
    calc = _calc()
    lif.calc = calc
    E_ase = calc.get_property("reduced_modulus", lif)
    assert E_ase == pytest.approx(sample_moduli("LiF").reduced_modulus_GPa * units.GPa)
    assert 0.5 < E_ase < 1.0  # ~111 GPa is ~0.69 eV/Å^3, not 111 and not 1.1e11
    assert calc.get_reduced_modulus_GPa() == pytest.approx(E_ase / units.GPa, rel=1e-14)
    curve = calc.get_load_curve()
    np.testing.assert_allclose(calc.results["depths"], curve.depth_nm * 10.0)
    np.testing.assert_allclose(calc.results["loads"], curve.load_mN * MN_TO_ASE)
    np.testing.assert_allclose(calc.results["load_curve"][:, 1], calc.results["loads"])
    np.testing.assert_allclose(calc.results["stiffness"],
                               curve.stiffness_mN_per_nm * MN_TO_ASE / 10.0)
    np.testing.assert_allclose(calc.get_stiffness_mN_per_nm(), curve.stiffness_mN_per_nm)
    assert curve.depth_nm[-1] == pytest.approx(25.0)
    assert 0.3 < curve.load_mN[-1] < 0.6  # mN, not N or µN


def test_pymatgen_young_modulus_is_in_pa():
    """pymatgen's ElasticTensor.y_mod is in Pa; the calculator works in GPa throughout."""
    constants = ElasticConstants.cubic(111.2, 42.0, 62.8)
    tensor = constants.to_pymatgen()
    calc = IndentationCalculator(elastic=tensor)
    assert calc.get_youngs_modulus_GPa() == pytest.approx(tensor.y_mod / 1e9, rel=1e-6)
    assert calc.get_reduced_modulus_GPa() == pytest.approx(
        IndentationCalculator(elastic=constants).get_reduced_modulus_GPa(), rel=1e-12)


@pytest.mark.parametrize("elastic", [
    lambda: {"E_GPa": 114e9, "poisson": 0.2},
    lambda: ElasticConstants.isotropic(114e9, 0.2),
    lambda: np.diag([111.2e9] * 3 + [62.8e9] * 3),
    lambda: ElasticConstants.cubic(111.2, 42.0, 62.8).to_pymatgen() * 1e9,
    lambda: ElasticConstants.cubic(1.112e11, 4.2e10, 6.28e10),
])
def test_constants_in_pa_are_rejected(elastic):
    """Issue 17: moduli in Pa are refused wherever they enter, with "looks like Pa"."""
    with pytest.raises(ValueError, match="looks like Pa"):
        IndentationCalculator(elastic=elastic())


def test_indenter_in_pa_is_rejected():
    with pytest.raises(ValueError, match="looks like Pa"):
        IndentationCalculator(indenter=Indenter("x", 1.141e12, 0.07))
    with pytest.raises(ValueError, match="looks like Pa"):
        IndentationCalculator(indenter={"name": "x", "E_GPa": 1.141e12, "poisson": 0.07})


# -- ASE behaviour ---------------------------------------------------------------------

def test_get_property_and_atoms_calc(lif):
    lif.calc = _calc()
    for name in ("reduced_modulus", "indentation_modulus", "youngs_modulus", "poisson",
                 "load_curve", "depths", "loads", "stiffness", "modulus_bias"):
        value = lif.calc.get_property(name, lif)
        assert np.all(np.isfinite(value))
    assert lif.calc.get_property("load_curve", lif).shape == (5, 2)
    with pytest.raises(PropertyNotImplementedError):
        lif.calc.get_property("energy", lif)
    with pytest.raises(PropertyNotImplementedError):
        lif.get_potential_energy()


def test_calculate_directly(lif):
    calc = _calc()
    calc.calculate(lif, ["load_curve"], all_changes)
    assert {"reduced_modulus", "load_curve", "stiffness"} <= set(calc.results)
    assert "modulus_bias" not in calc.results  # computed only on request
    assert calc.check_state(lif) == []
    assert "cell" in calc.check_state(bulk("KCl", "rocksalt", a=6.293))
    with pytest.raises(PropertyNotImplementedError, match="unknown properties"):
        calc.calculate(lif, ["energy"], all_changes)
    with pytest.raises(ValueError, match="unknown properties"):
        calc.calculate(lif, ["magmom"], all_changes)


def test_set_resets_results_only_on_change(lif):
    calc = _calc()
    lif.calc = calc
    td = calc.get_load_curve(lif)
    assert calc.set(tangential=True) == {}
    assert "load_curve" in calc.results
    assert calc.set(tangential=False) == {"tangential": False}
    assert calc.results == {}
    no_td = calc.get_load_curve()  # the getters fall back on the last atoms
    assert np.all(no_td.load_mN < td.load_mN)
    assert not no_td.tangential


def test_new_atoms_new_material(lif):
    calc = _calc()
    E_lif = calc.get_reduced_modulus_GPa(lif)
    kcl = bulk("KCl", "rocksalt", a=6.293)
    E_kcl = calc.get_reduced_modulus_GPa(kcl)
    assert E_lif == pytest.approx(sample_moduli("LiF").reduced_modulus_GPa)
    assert E_kcl == pytest.approx(sample_moduli("KCl").reduced_modulus_GPa)


def test_elastic_parameter_overrides_atoms(lif):
    calc = _calc(elastic="LiF-paper", indenter="paper")
    assert calc.get_reduced_modulus_GPa(lif) == pytest.approx(
        sample_moduli("LiF-paper", indenter="paper").reduced_modulus_GPa)
    # no atoms needed at all
    assert _calc(elastic="LiF-paper").get_reduced_modulus_GPa() > 100
    with pytest.raises(ValueError, match="no elastic constants"):
        _calc().get_reduced_modulus_GPa()


def test_from_atoms_never_asks_this_calculator_for_stress():
    """atoms.calc is the IndentationCalculator: the constants come from a calculator-free
    copy (formula look-up) or from elastic_calculator on that copy."""
    cu = bulk("Cu", "fcc", a=3.6)
    cu.calc = IndentationCalculator()
    lookup = cu.calc.get_youngs_modulus_GPa(cu)
    assert lookup == pytest.approx(sample_moduli("Cu").E_GPa)
    cu.calc = IndentationCalculator(elastic_calculator=EMT())
    emt = cu.calc.get_youngs_modulus_GPa(cu)
    probe = cu.copy()
    probe.calc = EMT()
    assert emt == pytest.approx(ElasticConstants.from_atoms(probe).youngs_modulus_vrh)
    assert emt != pytest.approx(lookup, rel=1e-3)
    assert isinstance(cu.calc, IndentationCalculator)  # the caller's atoms keep our calc
    with pytest.raises(ValueError, match="stress"):
        IndentationCalculator(elastic_calculator=IndentationCalculator())


def test_todict_is_json_clean_and_round_trips(lif):
    calc = IndentationCalculator(
        bluntness_nm=31.7, elastic=ElasticConstants.cubic(111.2, 42.0, 62.8),
        indenter=Indenter.rigid(), tip=BluntedBerkovich(), surface_normal=np.array([0, 0, 1]),
        tangential=np.bool_(False), n_points=np.int64(7), tol=np.float64(1e-3))
    d = calc.todict()
    text = json.dumps(d, allow_nan=False)
    assert d["indenter"] == "rigid" and "tip" not in d  # default tip skipped
    again = IndentationCalculator(**json.loads(text))
    assert again.get_reduced_modulus_GPa() == pytest.approx(calc.get_reduced_modulus_GPa())
    assert json.dumps(IndentationCalculator().todict()) == "{}"
    custom = IndentationCalculator(indenter=Indenter("steel", 200.0, 0.3),
                                   elastic_calculator=EMT(), elastic="KCl-paper")
    json.dumps(custom.todict(skip_default=False), allow_nan=False)


def test_modulus_bias_matches_model(lif):
    calc = _calc(max_depth_nm=31.7, final_depth_nm=3.17)
    bias = calc.get_modulus_bias(lif)
    expected = modulus_bias(sample_moduli("LiF").poisson, 1.0, 0.1)
    assert bias.ratio_bem == pytest.approx(expected.ratio_bem)
    assert calc.results["modulus_bias"] == pytest.approx(expected.ratio_bem)
    assert 0.94 < bias.ratio_bem < 0.97
    with pytest.raises(ValueError, match="below max_depth_nm"):
        _calc(final_depth_nm=30.0).get_modulus_bias(lif)
    with pytest.raises(ValueError, match="blunted Berkovich"):
        _calc(tip="paraboloid").get_modulus_bias(lif)


def test_other_tips_and_missing_bluntness(lif):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sphere = _calc(tip="paraboloid", bluntness_nm=500.0).get_load_curve(lif)
    assert sphere.tip == "paraboloid"
    with pytest.raises(ValueError, match="bluntness_nm is required"):
        IndentationCalculator().get_load_curve(lif)


def test_registration_with_ase():
    from ase.calculators.calculator import get_calculator_class

    assert register_with_ase() is IndentationCalculator
    assert register_with_ase() is IndentationCalculator  # idempotent
    assert get_calculator_class("indentation") is IndentationCalculator
    with pytest.raises(ValueError, match="already"):
        register_with_ase("emt")


# -- bad input -------------------------------------------------------------------------

@pytest.mark.parametrize("kw, message", [
    ({"max_load_mN": 30}, "driven by depth"),
    ({"depth_mN": 30}, "max_depth_nm"),
    ({"blunt_nm": 30}, "did you mean bluntness_nm"),
    ({"E_GPa": 100}, "elastic="),
])
def test_unknown_keywords_list_the_valid_ones(kw, message):
    with pytest.raises(UnknownParameterError, match=message) as info:
        IndentationCalculator(**kw)
    assert "Valid parameters: bluntness_nm, max_depth_nm" in str(info.value)
    assert isinstance(info.value, TypeError) and isinstance(info.value, ValueError)
    calc = IndentationCalculator()
    with pytest.raises(UnknownParameterError):
        calc.set(**kw)


@pytest.mark.parametrize("kw, message", [
    ({"elastic": "LiFF"}, "did you mean: LiF"),
    ({"elastic": {"E_GPa": -114.0, "poisson": 0.2}}, "positive"),
    ({"elastic": {"E_GPa": 114.0}}, "poisson"),
    ({"elastic": np.diag([-100.0] * 6)}, "negative|positive|unstable"),
    ({"elastic": np.ones((3, 3))}, "6x6"),
    ({"tangential": "no"}, "True or False"),
    ({"max_depth_nm": 30e-9}, "metres"),
    ({"bluntness_nm": -3.0}, "positive"),
    ({"n_points": 1}, "at least 2"),
    ({"n_points": 2.5}, "n_points must be a whole number"),
    ({"tol": "1e-3"}, "tol must be a number"),
    ({"bluntness_nm": "30"}, "bluntness_nm must be a number"),
    ({"tip": {"type": "Spoon"}}, "tip spec type"),
    ({"tip": {"type": "Cone", "angle": 3}}, "unknown fields"),
    ({"method": "fast"}, "unknown method"),
    ({"tip": "spoon"}, "unknown tip"),
    ({"indenter": "steel"}, "unknown indenter"),
    ({"surface_normal": (0, 0, 0)}, "non-zero"),
    ({"tol": 0.0}, "tolerance"),
])
def test_bad_values_rejected_at_set(kw, message):
    with pytest.raises((ValueError, KeyError), match=message):
        IndentationCalculator(**kw)


def test_unstable_cubic_constants_rejected():
    with pytest.raises(ValueError, match="unstable"):
        IndentationCalculator(elastic=ElasticConstants.cubic(100.0, 120.0, 50.0))


def test_rejected_set_leaves_parameters_unchanged(lif):
    calc = _calc()
    calc.get_reduced_modulus_GPa(lif)
    with pytest.raises(ValueError):
        calc.set(n_points=20, method="fast")
    assert calc.parameters["n_points"] == 5 and "reduced_modulus" in calc.results


# -- the refined model on the crystal face -----------------------------------------------

def test_anisotropic_option_passes_through_and_round_trips():
    from nanoindent_ase.indentation import load_curve

    calc = _calc(elastic="LiF", anisotropic=True, tip_azimuth_deg=30.0, tol=1e-2,
                 max_depth_nm=30.0, n_points=3)
    d = calc.todict()
    assert d["anisotropic"] is True and d["tip_azimuth_deg"] == 30.0
    again = IndentationCalculator(**json.loads(json.dumps(d, allow_nan=False)))
    assert again.todict() == d
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        curve = calc.get_load_curve()
        direct = load_curve("LiF", bluntness_nm=31.7, depth_nm=30.0, n_points=3,
                            anisotropic=True, tip_azimuth_deg=30.0, tol=1e-2)
    # tol 1e-2 is above LiF's measured bound (1.5e-3): auto keeps the approximation, in both
    assert curve.method == direct.method == "isotropic-approximation"
    np.testing.assert_allclose(curve.load_mN, direct.load_mN, rtol=1e-12)
    # Without surface_normal the face is (001): the moduli are that face's.
    face = sample_moduli("LiF", surface_normal=(0, 0, 1))
    assert calc.get_reduced_modulus_GPa() == pytest.approx(face.reduced_modulus_GPa)
    assert curve.reduced_modulus_GPa == pytest.approx(face.reduced_modulus_GPa)
    assert calc.get_model_error() == direct.model_error
    assert calc.key_value_pairs()["indentation_model_error"] == direct.model_error


def test_anisotropic_option_refusals():
    with pytest.raises(ValueError, match="anisotropic"):
        IndentationCalculator(anisotropic="maybe")
    with pytest.raises(ValueError, match="tip_azimuth_deg"):
        IndentationCalculator(tip_azimuth_deg="north")
    with pytest.raises(ValueError, match="isotropic"):
        _calc(elastic="LiF-paper", anisotropic=True).get_load_curve()
    with pytest.raises(ValueError, match="anisotropic=True"):
        _calc(elastic="LiF").get_model_error()
