"""Bad values against the public Python API, as a hostile user would give them.

Every case asserts the exception type and a fragment of the message naming the value or
the parameter (the brief: a clear one-line ``ValueError`` or subclass, never a traceback
from deep inside numpy/scipy, never a silently wrong number). Findings in modules owned by
others are ``xfail(strict=True)`` so they fail the moment they are fixed. Files, paths,
fits, Oliver-Pharr and screening are in ``test_hostile_files.py``.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from one_line_errors import raises_one_line

from nanoindent_ase import (
    BluntedBerkovich,
    Cone,
    ElasticConstants,
    IndentationCalculator,
    Indenter,
    P0Model,
    Paraboloid,
    Sphere,
    load_and_stiffness,
    load_curve,
    modulus_bias,
    solve,
)

NAN = float("nan")
_raises = raises_one_line


# -- solve ------------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, fragment", [
    (dict(tip="nonsense"), "unknown tip 'nonsense'"),
    (dict(tip=None), "tip must be a Tip"),
    (dict(tip=5), "got 5"),
    (dict(h_over_d=NAN), "h_over_d must be positive and finite, got nan"),
    (dict(h_over_d=-1.0), "got -1.0"),
    (dict(h_over_d=0.0), "got 0.0"),
    (dict(h_over_d=math.inf), "got inf"),
    (dict(h_over_d="1"), "h_over_d must be a number, got '1'"),
    (dict(h_over_d=np.array([1.0, 2.0])), "h_over_d must be a number"),
    (dict(poisson=0.6), "poisson must be in (-1, 0.5]"),
    (dict(poisson=NAN), "poisson must be finite"),
    (dict(grid=3), "at least 4 cells"),
    (dict(grid=2.5), "got 2.5"),
    (dict(grid="x"), "got 'x'"),
    (dict(tol=0), "tol must be a relative tolerance in (0, 1), got 0"),
    (dict(tol="1e-3"), "tol must be a number, got '1e-3'"),
    (dict(operator="magic"), "unknown operator kind 'magic'"),
    (dict(inner="magic"), "unknown inner solver 'magic'"),
])
def test_solve_refuses_bad_values(kwargs, fragment):
    args = dict(tip=BluntedBerkovich(), h_over_d=1.0, poisson=0.3)
    args.update(kwargs)
    _raises(lambda: solve(args.pop("tip"), args.pop("h_over_d"), args.pop("poisson"), **args),
            fragment)


def test_solve_refuses_a_string_for_tangential():
    _raises(lambda: solve(BluntedBerkovich(), 1.0, 0.3, tangential="no", grid=8),
            "tangential must be True or False")


# -- P0Model ----------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, fragment", [
    (dict(tip="foo"), "unknown tip 'foo'"),
    (dict(poisson=2), "poisson must be in (-1, 0.5]"),
    (dict(method="magic"), "unknown method 'magic'"),
    (dict(tol=0), "tol must be a relative tolerance"),
    (dict(h_over_d_max=-1), "h_over_d_max must be positive, got -1"),
    (dict(h_over_d_max=NAN), "h_over_d_max must be finite"),
    (dict(h_over_d_min=5.0, h_over_d_max=1.0), "h_over_d_min (5.0) must not exceed"),
    (dict(h_over_d_min=-1.0), "h_over_d_min must be non-negative"),
    (dict(nodes=1), "nodes must be at least 4, got 1"),
    (dict(nodes=2.5), "nodes must be a whole number, got 2.5"),
    (dict(nodes=10**9), "nodes must be at most 200"),
    (dict(tangential="yes"), "tangential must be True or False"),
])
def test_p0_model_create_refuses_bad_values(kwargs, fragment):
    args = dict(tip=BluntedBerkovich(), poisson=0.3)
    args.update(kwargs)
    _raises(lambda: P0Model.create(args.pop("tip"), args.pop("poisson"), **args), fragment)


@pytest.fixture(scope="module")
def table_model():
    return P0Model.create(BluntedBerkovich(), 0.3)


@pytest.mark.parametrize("h_over_d, fragment", [
    (NAN, "h_over_d must be positive and finite, got nan"),
    (-1.0, "got -1.0"),
    ("1", "h_over_d must be numbers, got '1'"),
    ([], "h_over_d is empty"),
    ([1.0, NAN], "got nan"),
    (1e6, "h_over_d = 1e+06 is beyond 10000"),
    (2e3, "beyond the table"),
])
def test_p0_model_evaluation_refuses_bad_depths(table_model, h_over_d, fragment):
    _raises(lambda: table_model(h_over_d), fragment)
    _raises(lambda: table_model.derivative(h_over_d), fragment)


# -- load_and_stiffness -----------------------------------------------------------------

@pytest.mark.parametrize("args, fragment", [
    (dict(modulus=1e11), "reduced_modulus_GPa = 1e+11 GPa is stiffer than any solid"),
    (dict(modulus=np.array([[100.0], [2e11]])), "looks like Pa"),
    (dict(modulus=-100.0), "reduced_modulus_GPa must be a positive modulus"),
    (dict(modulus=NAN), "reduced_modulus_GPa must be a finite modulus"),
    (dict(modulus="100"), "reduced_modulus_GPa must be numbers, got '100'"),
    (dict(depth=[-1.0, 10.0]), "depth_nm must be positive, finite depths in nm, got [-1.0, 10.0]"),
    (dict(depth=[NAN]), "depth_nm must be positive, finite depths"),
    (dict(depth=[]), "got []"),
    (dict(depth="10"), "depth_nm must be numbers, got '10'"),
    (dict(bluntness=0.0), "bluntness_nm must be a positive length in nm, got 0.0"),
    (dict(bluntness=3e-8), "bluntness_nm = 3e-08 looks like metres"),
    (dict(p0=None), "p0 must be a P0Model, a P0Evaluation or a pair of arrays"),
    (dict(p0="table"), "got str"),
    (dict(p0=(np.ones(3), np.ones(3)), depth=[10.0, 20.0]), "P0 of shape (3,) does not match"),
    (dict(p0=(np.array([NAN]), np.array([1.0]))), "P0 must be finite"),
    (dict(tip="nonsense"), "unknown tip 'nonsense'"),
    (dict(tip=Cone(70.3)), "p0 is the P0 model of tip berkovich, not of cone:70.3"),
])
def test_load_and_stiffness_refuses_bad_values(table_model, args, fragment):
    values = dict(tip=BluntedBerkovich(), depth=[10.0], bluntness=30.0, modulus=100.0,
                  p0=table_model)
    values.update(args)
    _raises(lambda: load_and_stiffness(values["tip"], values["depth"], values["bluntness"],
                                       values["modulus"], values["p0"]), fragment)


def test_load_and_stiffness_still_takes_tip_names_and_broadcasts(table_model):
    # The reference: eq. 17 at h = d = 30 nm (h/d = 1) against the same call with a Tip.
    by_name = load_and_stiffness("berkovich", [30.0], 30.0, [[100.0], [200.0]], table_model)
    by_tip = load_and_stiffness(BluntedBerkovich(), [30.0], 30.0, [[100.0], [200.0]],
                                table_model)
    assert by_name[0].shape == (2, 1)
    np.testing.assert_allclose(by_name[0], by_tip[0], rtol=0, atol=0)
    assert by_name[0][1, 0] == pytest.approx(2 * by_name[0][0, 0], rel=1e-14)


# -- load_curve -------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, fragment", [
    (dict(material="Unobtainium"), "unknown material 'Unobtainium'"),
    (dict(material=5), "cannot read elastic constants from int 5"),
    (dict(material=None), "from NoneType None"),
    (dict(bluntness_nm=3e-8), "bluntness_nm = 3e-08 looks like metres"),
    (dict(bluntness_nm=-3), "bluntness_nm must be a positive length in nm, got -3"),
    (dict(bluntness_nm=None), "needs a positive bluntness/radius in nm, got None"),
    (dict(depth_nm=5e-8), "depth_nm = 5e-08 looks like metres"),
    (dict(depth_nm=0), "depth_nm must be a positive length in nm, got 0"),
    (dict(depth_nm=NAN), "depth_nm must be finite"),
    (dict(depth_nm="50"), "depth_nm must be numbers of nm, got '50'"),
    (dict(n_points=1), "n_points must be at least 2, got 1"),
    (dict(n_points=2.5), "n_points must be a whole number, got 2.5"),
    (dict(n_points=10**8), "n_points must be at most"),
    (dict(method="x"), "unknown method 'x'"),
    (dict(tip="cone:abc"), "tip 'cone:abc'"),
    (dict(tip="cone:-5"), "got -5.0"),
    (dict(tip="sphere:100", bluntness_nm=None, depth_nm=500), "h/R = 5 >= 1"),
    (dict(indenter="foo"), "unknown indenter 'foo'"),
    (dict(indenter=Indenter("x", 1141.0, 0.07), tol=0), "tol must be a relative tolerance"),
    (dict(surface_normal=(0, 0, 0)), "surface_normal must be a non-zero 3-vector"),
    (dict(surface_normal="100"), "got '100'"),
    (dict(surface_normal=(1, 0, NAN)), "surface_normal must be a non-zero 3-vector"),
    (dict(tangential="yes"), "tangential must be True or False, got 'yes'"),
])
def test_load_curve_refuses_bad_values(kwargs, fragment):
    args = dict(material="W", bluntness_nm=30.0, depth_nm=50.0)
    args.update(kwargs)
    _raises(lambda: load_curve(args.pop("material"), **args), fragment)


def test_load_curve_takes_a_tip_name():
    # Issue 17: tip="cone:70.3" failed with AttributeError. Reference: the same Cone object.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        by_name = load_curve("W", bluntness_nm=None, depth_nm=50.0, tip="cone:70.3")
        by_tip = load_curve("W", bluntness_nm=None, depth_nm=50.0, tip=Cone(70.3))
    assert by_name.load_mN[-1] == pytest.approx(by_tip.load_mN[-1], rel=1e-12)


# -- modulus_bias -----------------------------------------------------------------------

@pytest.mark.parametrize("args, fragment", [
    ((0.7, 2.0), "poisson must be in (-1, 0.5]"),
    (("0.3", 2.0), "poisson must be a number, got '0.3'"),
    ((0.3, 0.0), "max_depth_over_d (0.0) must exceed final_depth_over_d (0.0)"),
    ((0.3, -1.0), "max_depth_over_d must be non-negative, got -1.0"),
    ((0.3, 2.0, 3.0), "max_depth_over_d (2.0) must exceed final_depth_over_d (3.0)"),
    ((0.3, 2.0, -1.0), "final_depth_over_d must be non-negative"),
    ((0.3, NAN), "max_depth_over_d must be finite"),
])
def test_modulus_bias_refuses_bad_values(args, fragment):
    _raises(lambda: modulus_bias(*args), fragment)


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(method="x"), "unknown method 'x'"), (dict(tol=2), "got 2")])
def test_modulus_bias_refuses_bad_settings(kwargs, fragment):
    _raises(lambda: modulus_bias(0.3, 2.0, **kwargs), fragment)


# -- materials and indenters ------------------------------------------------------------

@pytest.mark.parametrize("call, fragment", [
    (lambda: ElasticConstants.cubic(1.112e11, 4.2e10, 6.28e10), "C11 = 1.112e+11 GPa is stiffer"),
    (lambda: ElasticConstants.cubic(-10, 4, 6), "C11 must be a positive modulus"),
    (lambda: ElasticConstants.cubic(10, 20, 6), "violate Born stability"),
    (lambda: ElasticConstants.cubic(NAN, 4, 6), "C11 must be a finite modulus"),
    (lambda: ElasticConstants.cubic("111", 42, 62), "C11 must be a number, got '111'"),
    (lambda: ElasticConstants.from_voigt(np.eye(5)), "Voigt shape (6, 6), got (5, 5)"),
    (lambda: ElasticConstants.from_voigt(np.zeros((3, 3, 3, 3))), "got (3, 3, 3, 3)"),
    (lambda: ElasticConstants.from_voigt(np.full((6, 6), NAN)), "non-finite entries"),
    (lambda: ElasticConstants.from_voigt("abc"), "6x6 array of numbers"),
    (lambda: ElasticConstants.from_voigt(np.eye(6) * 1e11), "looks like Pa"),
    (lambda: ElasticConstants.from_voigt(np.zeros((6, 6))), "all zeros"),
    (lambda: ElasticConstants.from_voigt(-np.eye(6) * 100), "non-positive diagonal modulus"),
    (lambda: ElasticConstants.from_voigt(np.eye(6) * 100 + np.triu(np.ones((6, 6)), 1) * 10),
     "not symmetric"),
    (lambda: ElasticConstants.isotropic(1e11, 0.3), "E = 1e+11 GPa is stiffer"),
    (lambda: ElasticConstants.isotropic(100, 0.5), "got 0.5"),
    (lambda: ElasticConstants.from_pymatgen("LiF"), "expects a pymatgen ElasticTensor, got str"),
    (lambda: ElasticConstants.from_dict({}), "no 'voigt_GPa' entry"),
    (lambda: ElasticConstants.from_dict({"voigt_GPa": (np.eye(6) * 1e11).tolist()}),
     "looks like Pa"),
    (lambda: Indenter("x", 1.141e12, 0.07), "E_GPa = 1.141e+12 GPa is stiffer"),
    (lambda: Indenter("x", -1, 0.07), "must be a positive modulus"),
    (lambda: Indenter("x", 1141, 0.7), "indenter poisson must be in (-1, 0.5]"),
    (lambda: Indenter("x", "1141", 0.07), "must be a number, got '1141'"),
    (lambda: Indenter("x", NAN, 0.07), "must be a finite modulus"),
    (lambda: Indenter(5, 1141, 0.07), "indenter name must be a string, got 5"),
])
def test_materials_refuse_bad_values(call, fragment):
    _raises(call, fragment)


def test_a_pymatgen_tensor_in_pa_is_refused():
    pytest.importorskip("pymatgen")
    from pymatgen.analysis.elasticity import ElasticTensor

    voigt = np.asarray(ElasticConstants.cubic(111.2, 42.0, 62.8).voigt_GPa)
    ok = ElasticConstants.from_pymatgen(ElasticTensor.from_voigt(voigt))
    assert ok.voigt_GPa[0, 0] == pytest.approx(111.2)
    _raises(lambda: ElasticConstants.from_pymatgen(ElasticTensor.from_voigt(voigt * 1e9)),
            "C11 = 1.112e+11 GPa is stiffer than any solid")


# -- the ASE calculator -----------------------------------------------------------------

@pytest.mark.parametrize("kwargs, fragment", [
    (dict(bluntness_nm=-1), "bluntness_nm must be a positive length in nm, got -1"),
    (dict(bluntness_nm=3e-8), "looks like metres"),
    (dict(bluntness_nm="30"), "bluntness_nm must be a number, got '30'"),
    (dict(max_depth_nm=-1), "max_depth_nm must be a positive length"),
    (dict(max_depth_nm=math.inf), "max_depth_nm must be finite"),
    (dict(final_depth_nm=-1), "final_depth_nm must be a positive length"),
    (dict(depth_nm=10), "unknown parameter 'depth_nm' (did you mean max_depth_nm"),
    (dict(nonsense_key=3), "unknown parameter 'nonsense_key'"),
    (dict(tip="nonsense"), "unknown tip 'nonsense'"),
    (dict(indenter="foo"), "unknown indenter 'foo'"),
    (dict(method="x"), "unknown method 'x'"),
    (dict(tol=0), "tol must be a relative tolerance"),
    (dict(n_points=1), "n_points must be at least 2"),
    (dict(n_points=2.5), "n_points must be a whole number"),
    (dict(surface_normal=(0, 0, 0)), "surface_normal must be a non-zero 3-vector"),
    (dict(tangential="yes"), "tangential must be True or False"),
    (dict(elastic="foo"), "unknown material 'foo'"),
    (dict(elastic=np.eye(6) * 1e11), "looks like Pa"),
    (dict(elastic_calculator=5), "does not implement 'stress'"),
])
def test_calculator_refuses_bad_settings_in_init_and_set(kwargs, fragment):
    _raises(lambda: IndentationCalculator(**kwargs), fragment)
    calc = IndentationCalculator()
    _raises(lambda: calc.set(**kwargs), fragment)


def test_calculator_refuses_a_final_depth_beyond_the_maximum():
    _raises(lambda: IndentationCalculator(max_depth_nm=10.0, final_depth_nm=20.0),
            "final_depth_nm")


@pytest.mark.parametrize("kwargs", [
    dict(tip="cone:70.3"),
    dict(tip=Sphere(100.0)),
    dict(tip=Paraboloid(200.0)),
    dict(tip=BluntedBerkovich(orientation=30.0)),
    dict(indenter=Indenter("custom", 900.0, 0.1)),
    dict(surface_normal=(1, 1, 0), bluntness_nm=55.0, max_depth_nm=20.0),
])
def test_calculator_todict_round_trips(kwargs):
    calc = IndentationCalculator(**kwargs)
    again = IndentationCalculator(**calc.todict())
    assert again.todict() == calc.todict()
    for key in kwargs:
        assert key in calc.todict()


# -- eq. 9, eq. 8 and LoadCurve ---------------------------------------------------------

@pytest.mark.parametrize("args, kwargs, fragment", [
    ((1e11, 0.3), {}, "reduced_modulus_GPa = 1e+11 GPa is stiffer"),
    (("100", 0.3), {}, "reduced_modulus_GPa must be a number, got '100'"),
    ((100.0, 0.7), {}, "poisson must be in (-1, 0.5]"),
    ((100.0, 0.3), dict(bluntness_nm=3e-8), "bluntness_nm = 3e-08 looks like metres"),
    ((100.0, 0.3), dict(depth_nm=-10.0), "depth_nm must be positive lengths in nm, got min -10.0"),
    ((100.0, 0.3), dict(tangential="no"), "tangential must be True or False"),
])
def test_stiffness_eq9_refuses_bad_values(args, kwargs, fragment):
    from nanoindent_ase.model.curves import stiffness_eq9

    values = dict(bluntness_nm=30.0, depth_nm=10.0)
    values.update(kwargs)
    _raises(lambda: stiffness_eq9(*args, **values), fragment)


def test_stiffness_eq9_keeps_scalars_and_arrays():
    from nanoindent_ase.model.curves import stiffness_eq9

    # Reference: S scales as E* (eq. 9 is linear in the modulus).
    one = stiffness_eq9(100.0, 0.2, bluntness_nm=30.0, depth_nm=10.0)
    both = stiffness_eq9(200.0, 0.2, bluntness_nm=30.0, depth_nm=[10.0, 20.0])
    assert np.ndim(one) == 0 and both.shape == (2,)
    assert both[0] == pytest.approx(2 * one, rel=1e-14)


@pytest.mark.parametrize("h_over_d, fragment", [
    ("1", "h_over_d must be numbers, got '1'"),
    ([-1.0], "positive, finite ratios, got [-1.0]"),
    ([], "got []"),
    ([NAN], "got [nan]"),
])
def test_relative_deviation_refuses_bad_depths(h_over_d, fragment):
    from nanoindent_ase.model.curves import relative_deviation

    _raises(lambda: relative_deviation(0.3, h_over_d), fragment)


@pytest.fixture(scope="module")
def small_curve():
    from nanoindent_ase.model.curves import load_curve_from_modulus

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_curve_from_modulus(100.0, 0.3, bluntness_nm=30.0, depth_nm=10.0,
                                       n_points=5)


@pytest.mark.parametrize("make, fragment, error", [
    (lambda d: d / "missing" / "c.csv", "the folder", FileNotFoundError),
    (lambda d: d, "is a directory", IsADirectoryError),
    (lambda d: 7, "CSV path must be a file path, got 7", ValueError),
])
def test_load_curve_csv_to_a_bad_path_names_it(small_curve, tmp_path, make, fragment, error):
    _raises(lambda: small_curve.to_csv(make(tmp_path)), fragment, error)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("data, fragment", [
    (None, "a LoadCurve dict is needed, got NoneType"),
    ({"x": 1}, "not a LoadCurve dict: missing depth_nm"),
])
def test_load_curve_from_a_bad_dict_is_refused(data, fragment):
    from nanoindent_ase import LoadCurve

    _raises(lambda: LoadCurve.from_dict(data), fragment)


def test_load_curve_from_dict_refuses_text_for_numbers(small_curve):
    from nanoindent_ase import LoadCurve

    data = small_curve.to_dict()
    data["load_mN"] = ["a", "b"]
    _raises(lambda: LoadCurve.from_dict(data), "LoadCurve field load_mN must be numbers")
    assert LoadCurve.from_dict(small_curve.to_dict()).load_mN[-1] == small_curve.load_mN[-1]


@pytest.mark.slow
def test_solve_far_beyond_any_depth_names_the_depth():
    _raises(lambda: solve(BluntedBerkovich(), 1e9, 0.3, grid=16), "1e+09")


# -- Table 1 ----------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, fragment", [
    (dict(h_over_d=()), "needs at least 3 distinct h/d, got ()"),
    (dict(h_over_d=(0.5, 0.5, 0.5)), "needs at least 3 distinct h/d"),
    (dict(h_over_d=("a", 0.2, 0.3)), "h_over_d must be a number, got 'a'"),
    (dict(poissons=()), "poissons is empty"),
    (dict(poissons=(0.7,)), "poisson must be in (-1, 0.5]"),
    (dict(poissons="0.3"), "must be sequences of numbers, got '0.3'"),
    (dict(tip="cone:70.3"), "tip cone:70.3 is self-similar"),
    (dict(tip="nonsense"), "unknown tip 'nonsense'"),
])
def test_table1_refuses_bad_inputs_before_solving(kwargs, fragment):
    from nanoindent_ase import table1

    _raises(lambda: table1(**kwargs), fragment)


def test_the_power_law_fit_refuses_data_without_an_excess():
    from nanoindent_ase.model.table1 import fit_power_law

    # Reference: an exact power law 0.05 (h/d)^0.53 is recovered; a falling excess is refused.
    h = np.array([0.1, 0.4, 0.7, 1.0])
    b, chi, _, _ = fit_power_law(h, 1.277 + 0.05 * h ** 0.53, 1.277)
    assert (b, chi) == (pytest.approx(0.05, rel=1e-6), pytest.approx(0.53, rel=1e-6))
    _raises(lambda: fit_power_law(h, 1.277 - 0.05 * h, 1.277), "is positive at 0 of 4 depths")


def test_an_empty_atoms_object_is_refused_in_our_words():
    import ase

    atoms = ase.Atoms()
    atoms.calc = IndentationCalculator(bluntness_nm=30.0, max_depth_nm=10.0, n_points=5)
    with pytest.raises(ValueError) as info:
        atoms.calc.get_property("loads", atoms)
    assert "atoms" in str(info.value).lower()
    assert "pymatgen" not in info.traceback[-1].path.as_posix()


def test_an_unknown_crystal_names_its_formula():
    from ase.build import bulk

    atoms = bulk("Po", "sc", a=3.3)
    atoms.calc = IndentationCalculator(bluntness_nm=30.0, max_depth_nm=10.0, n_points=5)
    _raises(lambda: atoms.calc.get_property("loads", atoms),
            "formula 'Po' is not in the materials database")


def test_an_elastic_tensor_in_pa_in_atoms_info_is_refused():
    from ase.build import bulk

    atoms = bulk("Cu")
    atoms.info["elastic_tensor"] = (np.eye(6) * 1e11).tolist()
    atoms.calc = IndentationCalculator(bluntness_nm=30.0, max_depth_nm=10.0, n_points=5)
    _raises(lambda: atoms.calc.get_property("loads", atoms),
            "atoms.info['elastic_tensor']: elastic constant C11 = 1e+11 GPa is stiffer")


def test_an_elastic_calculator_is_not_silently_dropped_by_todict():
    from ase.calculators.emt import EMT

    calc = IndentationCalculator(elastic_calculator=EMT(), bluntness_nm=30.0)
    _raises(lambda: IndentationCalculator(**calc.todict()),
            "elastic_calculator cannot be rebuilt from its todict() descriptor (emt)")
