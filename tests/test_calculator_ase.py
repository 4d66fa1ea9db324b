"""IndentationCalculator against ASE's conventions: check_state, writers, todict, gamma."""

import json
import warnings

import pytest
from ase.build import bulk
from ase.calculators.emt import EMT
from calculator_setup import lif_crystal, make_calc

from nanoindent_ase.calculator import (
    IndentationCalculator,
    read_results,
    store_results,
    tip_from_spec,
    tip_to_spec,
)
from nanoindent_ase.materials import LOOKUP_NOTE, ElasticConstants, Indenter
from nanoindent_ase.model import load_curve_from_modulus
from nanoindent_ase.tips import BluntedBerkovich, Cone, Paraboloid, Pyramid, Sphere, hay_gamma


@pytest.fixture
def lif():
    return lif_crystal()


_calc = make_calc


class _Counting(IndentationCalculator):
    """Counts how often the constants are resolved (one per recomputation)."""

    resolved = 0

    def _elastic_constants(self, atoms):
        type(self).resolved += 1
        return super()._elastic_constants(atoms)


# -- check_state ------------------------------------------------------------------------

def test_rattling_positions_does_not_recompute(lif):
    _Counting.resolved = 0
    lif.calc = _Counting(bluntness_nm=31.7, max_depth_nm=25.0, n_points=5)
    first = lif.calc.get_reduced_modulus_GPa(lif)
    lif.rattle(stdev=0.05, seed=1)
    assert lif.calc.check_state(lif) == []
    assert lif.calc.get_reduced_modulus_GPa(lif) == first
    assert _Counting.resolved == 1


@pytest.mark.parametrize("change, expected", [
    (lambda a: a.set_cell(a.cell * 1.01, scale_atoms=True), "cell"),
    (lambda a: a.set_atomic_numbers([11, 17]), "numbers"),
    (lambda a: a.info.update(voigt_GPa=ElasticConstants.cubic(40.5, 6.9, 6.27).voigt_GPa),
     "info"),
])
def test_cell_numbers_and_elastic_data_recompute(lif, change, expected):
    _Counting.resolved = 0
    lif.calc = _Counting()
    before = lif.calc.get_youngs_modulus_GPa(lif)
    change(lif)
    assert expected in lif.calc.check_state(lif)
    after = lif.calc.get_youngs_modulus_GPa(lif)
    assert _Counting.resolved == 2
    if expected != "cell":  # NaCl by look-up, KCl-like constants from info
        assert after != pytest.approx(before, rel=1e-3)


@pytest.mark.slow
def test_positions_matter_with_an_elastic_calculator():
    cu = bulk("Cu", "fcc", a=3.6)
    cu.calc = IndentationCalculator(elastic_calculator=EMT())
    cu.calc.get_youngs_modulus_GPa(cu)
    cu.rattle(stdev=0.01, seed=2)
    assert "positions" in cu.calc.check_state(cu)


def test_explicit_elastic_ignores_the_atoms(lif):
    calc = _calc(elastic="KCl-paper")
    calc.get_reduced_modulus_GPa(lif)
    assert calc.check_state(bulk("Cu", "fcc", a=3.6)) == []


def test_formula_look_up_is_recorded(lif):
    calc = _calc()
    constants = calc.get_elastic_constants(lif)
    assert constants.source.startswith(f"{LOOKUP_NOTE} LiF")
    given = _calc(elastic="LiF").get_elastic_constants()
    assert given.source is not None and not given.source.startswith(LOOKUP_NOTE)


def test_unit_less_getters_are_deprecated_but_agree(lif):
    calc = _calc()
    with pytest.warns(DeprecationWarning, match="get_reduced_modulus_GPa"):
        old = calc.get_reduced_modulus(lif)
    assert old == calc.get_reduced_modulus_GPa(lif)


# -- results through ASE's writers ------------------------------------------------------

@pytest.mark.parametrize("suffix", [".traj", ".extxyz"])
def test_results_survive_traj_and_extxyz(lif, tmp_path, suffix):
    from ase.io import read, write

    lif.calc = _calc()
    lif.calc.get_load_curve(lif)
    stored = store_results(lif)
    assert stored["indentation_reduced_modulus_GPa"] == pytest.approx(
        lif.calc.get_reduced_modulus_GPa(lif))
    path = tmp_path / f"lif{suffix}"
    write(path, lif)
    back = read_results(read(path))
    assert back["reduced_modulus_GPa"] == pytest.approx(111.18, rel=1e-3)
    assert back["max_load_mN"] == pytest.approx(lif.calc.get_load_curve().load_mN[-1])
    assert back["method"] == lif.calc.get_load_curve().method
    assert set(back) == {key[len("indentation_"):] for key in stored}


def test_results_survive_ase_db(lif, tmp_path):
    from ase.db import connect

    calc = _calc()
    lif.calc = calc
    calc.get_load_curve(lif)
    with connect(tmp_path / "r.db") as db:
        db.write(lif, key_value_pairs=calc.key_value_pairs())
    db = connect(tmp_path / "r.db")
    row = db.get(indentation_reduced_modulus_GPa=calc.get_reduced_modulus_GPa(lif))
    back = read_results(row)
    assert back["max_stiffness_mN_per_nm"] == pytest.approx(calc.get_stiffness_mN_per_nm()[-1])
    assert len(list(db.select("indentation_reduced_modulus_GPa>100"))) == 1
    with pytest.raises(ValueError, match="IndentationCalculator"):
        store_results(lif, EMT())


# -- todict round trips -----------------------------------------------------------------

_TIPS = [Cone(60.0), Sphere(250.0), Sphere(), Paraboloid(400.0), Pyramid.vickers(),
         Pyramid.berkovich(orientation=30.0), BluntedBerkovich(orientation=60.0),
         BluntedBerkovich(shape="exact"), Pyramid(4, 70.0, 10.0)]


@pytest.mark.parametrize("tip", _TIPS, ids=lambda t: repr(t))
def test_todict_round_trips_every_tip(tip):
    calc = IndentationCalculator(tip=tip, bluntness_nm=40.0, elastic="W")
    text = json.dumps(calc.todict(), allow_nan=False)
    again = IndentationCalculator(**json.loads(text))
    assert again._tip() == tip
    assert again.todict() == calc.todict()
    spec = tip_to_spec(tip)
    assert (tip_from_spec(spec) if isinstance(spec, dict) else again._tip()) == tip


def test_todict_round_trips_indenters_and_elastic(lif):
    tensor = ElasticConstants.cubic(111.2, 42.0, 62.8).to_pymatgen()
    for indenter in (Indenter("steel", 200.0, 0.3), Indenter.rigid(), "sapphire"):
        calc = IndentationCalculator(indenter=indenter, elastic=tensor, surface_normal=(1, 1, 1),
                                     tol=1e-3, method="table", final_depth_nm=2.0)
        again = IndentationCalculator(**json.loads(json.dumps(calc.todict(), allow_nan=False)))
        assert again.get_reduced_modulus_GPa() == pytest.approx(calc.get_reduced_modulus_GPa(),
                                                                rel=1e-14)
        assert again.todict() == calc.todict()


def test_elastic_calculator_is_not_serialisable_and_says_so():
    calc = IndentationCalculator(elastic_calculator=EMT())
    record = calc.todict()["elastic_calculator"]
    assert record["calculator"] == "emt" and record["serialisable"] is False
    json.dumps(record, allow_nan=False)
    with pytest.raises(ValueError, match="not serialisable.*pass the calculator object"):
        IndentationCalculator(**calc.todict())


# -- the TD correction gamma ------------------------------------------------------------

def test_td_correction_is_the_stiffness_ratio_of_the_model(lif):
    calc = _calc()
    gamma = calc.get_td_correction(lif)
    m = calc.get_sample_moduli()
    depths = calc.get_load_curve().depth_nm
    curves = [load_curve_from_modulus(m.reduced_modulus_GPa, m.poisson, bluntness_nm=31.7,
                                      depth_nm=depths, tangential=td) for td in (True, False)]
    expected = curves[0].stiffness_mN_per_nm[-1] / curves[1].stiffness_mN_per_nm[-1]
    assert gamma == pytest.approx(expected, rel=1e-12)
    assert calc.results["td_correction"] == gamma
    assert 1.0 < gamma < 1.1  # nu = 0.2: TD stiffens the contact by a few per cent


@pytest.mark.slow
def test_td_correction_of_a_cone_against_hay_bolshakov_pharr():
    calc = IndentationCalculator(tip="cone:70.3", elastic={"E_GPa": 100.0, "poisson": 0.3},
                                 indenter="rigid", max_depth_nm=50.0, n_points=3, tol=1e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gamma = calc.get_td_correction()
    # README: cone 1.0669 at nu = 0.3 against HBP's 1.0671 (within 0.07 %)
    assert gamma == pytest.approx(hay_gamma(70.3, 0.3), rel=2e-3)
