"""ElasticConstants: validation, VRH against pymatgen, unit traps, sources."""

import json

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from nanoindent_ase.materials import ElasticConstants

CU = (168.4, 121.4, 75.4)  # GPa, Overton & Gaffney (1955)
W = (522.4, 204.4, 160.6)


@pytest.fixture
def copper():
    return ElasticConstants.cubic(*CU, name="Cu")


# ---------------------------------------------------------------- validation
def test_voigt_matrix_is_read_only(copper):
    with pytest.raises(ValueError):
        copper.voigt_GPa[0, 0] = 1.0
    with pytest.raises(ValueError):
        copper.compliance[0, 0] = 1.0


def test_born_unstable_tensor_rejected():
    # C12 > C11 makes the tetragonal shear C11 - C12 negative.
    with pytest.raises(ValueError, match="mechanically unstable"):
        ElasticConstants.cubic(100.0, 150.0, 50.0)
    voigt = ElasticConstants.cubic(*CU).voigt_GPa.copy()
    voigt[:3, :3] = 200.0  # C12 = C11: zero shear stiffness
    with pytest.raises(ValueError, match="not positive definite"):
        ElasticConstants.from_voigt(voigt)


def test_negative_modulus_rejected():
    with pytest.raises(ValueError, match="C44"):
        ElasticConstants.cubic(168.4, 121.4, -75.4)
    with pytest.raises(ValueError, match="Young's modulus"):
        ElasticConstants.isotropic(-10.0, 0.3)
    voigt = np.diag([100.0, 100.0, 100.0, -30.0, 30.0, 30.0])
    with pytest.raises(ValueError, match="non-positive diagonal modulus C44"):
        ElasticConstants.from_voigt(voigt)


@pytest.mark.parametrize("nu", [0.5, 0.7, -1.0, -1.5, float("nan")])
def test_isotropic_rejects_bad_poisson(nu):
    with pytest.raises(ValueError, match="poisson ratio must be"):
        ElasticConstants.isotropic(100.0, nu)


@pytest.mark.parametrize(
    "bad, message",
    [
        (np.eye(5), "shape"),
        (np.full((6, 6), np.nan), "non-finite"),
        ([["a"] * 6] * 6, "6x6 array of numbers"),
        ([["100"] * 6] * 6, "numbers, not '100'"),
        (np.triu(np.ones((6, 6))) * 10 + np.eye(6) * 100, "not symmetric"),
    ],
)
def test_malformed_tensors_rejected(bad, message):
    with pytest.raises(ValueError, match=message):
        ElasticConstants.from_voigt(bad)


# ---------------------------------------------------------------- VRH and pymatgen
def test_vrh_matches_pymatgen(copper):
    tensor = copper.to_pymatgen()
    assert copper.bulk_modulus_vrh == pytest.approx(tensor.k_vrh, rel=1e-12)
    assert copper.shear_modulus_vrh == pytest.approx(tensor.g_vrh, rel=1e-12)
    assert copper.poisson_vrh == pytest.approx(tensor.homogeneous_poisson, rel=1e-12)
    assert copper.youngs_modulus_vrh == pytest.approx(tensor.y_mod / 1e9, rel=1e-12)


def test_pymatgen_young_modulus_is_in_pascal_not_gpa(copper):
    # The trap: pymatgen's y_mod is SI (Pa) while its tensor is in GPa.
    y_mod = copper.to_pymatgen().y_mod
    assert y_mod > 1e10
    assert copper.youngs_modulus_vrh < 1e3
    assert copper.youngs_modulus_vrh == pytest.approx(127.35, abs=0.01)


def test_pymatgen_round_trip(copper):
    back = ElasticConstants.from_pymatgen(copper.to_pymatgen())
    np.testing.assert_allclose(back.voigt_GPa, copper.voigt_GPa, rtol=1e-12)
    with pytest.raises(ValueError, match="ElasticTensor"):
        ElasticConstants.from_pymatgen(np.eye(6))


def test_copper_known_values(copper):
    # Bulk modulus of a cubic crystal is (C11 + 2 C12)/3 for Voigt and Reuss alike.
    assert copper.bulk_modulus_vrh == pytest.approx((168.4 + 2 * 121.4) / 3, rel=1e-12)
    assert copper.zener_ratio == pytest.approx(2 * 75.4 / (168.4 - 121.4), rel=1e-12)
    assert copper.is_cubic and not copper.is_isotropic()
    np.testing.assert_allclose(copper.compliance @ copper.voigt_GPa, np.eye(6), atol=1e-12)
    expected = copper.youngs_modulus_vrh / (1 - copper.poisson_vrh**2)
    assert copper.plane_strain_modulus == pytest.approx(expected)


@settings(max_examples=40, deadline=None)
@given(E=st.floats(1.0, 2000.0), nu=st.floats(-0.95, 0.49))
def test_isotropic_round_trip_through_vrh(E, nu):
    # C11 = lambda + 2 mu above 2000 GPa is refused as "looks like Pa" (no solid has it)
    assume(E * (1 - nu) / ((1 + nu) * (1 - 2 * nu)) < 1999.0)
    constants = ElasticConstants.isotropic(E, nu)
    assert constants.youngs_modulus_vrh == pytest.approx(E, rel=1e-9)
    assert constants.poisson_vrh == pytest.approx(nu, rel=1e-9, abs=1e-9)
    assert constants.is_isotropic()
    assert constants.zener_ratio == pytest.approx(1.0, rel=1e-9)


def test_non_cubic_has_no_zener_ratio(copper):
    rotated = copper.rotated(_rotation_about_z(0.3))
    assert not rotated.is_cubic
    assert rotated.zener_ratio is None
    # Rotation leaves the aggregate moduli unchanged.
    assert rotated.bulk_modulus_vrh == pytest.approx(copper.bulk_modulus_vrh, rel=1e-10)
    assert rotated.shear_modulus_vrh == pytest.approx(copper.shear_modulus_vrh, rel=1e-10)
    # An isotropic tensor keeps its (cubic) form in any frame; a cubic one does not.
    iso = ElasticConstants.isotropic(200.0, 0.25).rotated(_rotation_about_z(0.7))
    assert iso.is_isotropic() and iso.is_cubic
    assert not rotated.is_isotropic(tol=1e-3)


def _rotation_about_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# ---------------------------------------------------------------- serialisation
def test_dict_json_round_trip(copper):
    text = json.dumps(copper.to_dict())
    back = ElasticConstants.from_dict(json.loads(text))
    assert back == copper
    assert hash(back) == hash(copper)
    with pytest.raises(ValueError, match="voigt_GPa"):
        ElasticConstants.from_dict({"name": "x"})


def _mp_doc(constants, **extra):
    return {
        "material_id": "mp-30",
        "formula_pretty": "Cu",
        "elastic_tensor": {"ieee_format": constants.voigt_GPa.tolist()},
        **extra,
    }


def test_from_mp_doc_current_layout_and_file(copper, tmp_path):
    young_pa = copper.to_pymatgen().y_mod  # MP stores Young's modulus in Pa
    doc = _mp_doc(copper, young_modulus=young_pa)
    parsed = ElasticConstants.from_mp_doc(doc)
    np.testing.assert_allclose(parsed.voigt_GPa, copper.voigt_GPa)
    assert parsed.name == "Cu" and parsed.source == "mp-30"
    path = tmp_path / "mp-30.json"
    path.write_text(json.dumps(doc))
    assert ElasticConstants.from_mp_doc(path) == parsed
    assert ElasticConstants.from_mp_doc(str(path)) == parsed


def test_from_mp_doc_legacy_layouts(copper):
    legacy = {"material_id": "mp-30", "elasticity": {"elastic_tensor": copper.voigt_GPa.tolist(),
                                                     "youngs_modulus": copper.youngs_modulus_vrh}}
    bare = {"elastic_tensor": copper.voigt_GPa.tolist()}
    for doc in (legacy, bare):
        np.testing.assert_allclose(ElasticConstants.from_mp_doc(doc).voigt_GPa, copper.voigt_GPa)


def test_from_mp_doc_rejects_inconsistent_or_missing(copper, tmp_path):
    with pytest.raises(ValueError, match="disagrees"):
        ElasticConstants.from_mp_doc(_mp_doc(copper, youngs_modulus=300.0))
    with pytest.raises(ValueError, match="no 6x6 elastic tensor"):
        ElasticConstants.from_mp_doc({"material_id": "mp-1"})
    with pytest.raises(ValueError, match="not found"):
        ElasticConstants.from_mp_doc(tmp_path / "missing.json")


# ---------------------------------------------------------------- ASE
def _emt_copper():
    from ase.build import bulk
    from ase.calculators.emt import EMT
    from scipy.optimize import minimize_scalar

    def energy(a):
        atoms = bulk("Cu", "fcc", a=a)
        atoms.calc = EMT()
        return atoms.get_potential_energy()

    a0 = minimize_scalar(energy, bounds=(3.5, 3.7), method="bounded",
                         options={"xatol": 1e-7}).x
    atoms = bulk("Cu", "fcc", a=a0, cubic=True)
    atoms.calc = EMT()
    return atoms


def _stress_GPa(atoms, deformation):
    from ase.units import GPa

    strained = atoms.copy()
    strained.calc = atoms.calc
    strained.set_cell(atoms.cell @ deformation, scale_atoms=True)
    return strained.get_stress(voigt=False) / GPa


def test_from_atoms_emt_matches_explicit_strains():
    atoms = _emt_copper()
    cell_before = atoms.cell.copy()
    constants = ElasticConstants.from_atoms(atoms, strain=1e-4)
    np.testing.assert_allclose(atoms.cell, cell_before)  # caller's atoms untouched

    # Independent estimate: central differences of the stress under a uniaxial
    # strain (C11, C12) and a symmetric engineering shear (C44).
    h = 1e-4
    uniaxial = [_stress_GPa(atoms, np.diag([1 + s * h, 1, 1])) for s in (1, -1)]
    c11 = (uniaxial[0][0, 0] - uniaxial[1][0, 0]) / (2 * h)
    c12 = (uniaxial[0][1, 1] - uniaxial[1][1, 1]) / (2 * h)
    shear = []
    for s in (1, -1):
        deformation = np.eye(3)
        deformation[1, 2] = deformation[2, 1] = s * h / 2  # engineering shear gamma = h
        shear.append(_stress_GPa(atoms, deformation))
    c44 = (shear[0][1, 2] - shear[1][1, 2]) / (2 * h)

    C = constants.voigt_GPa
    assert C[0, 0] == pytest.approx(c11, rel=1e-4)
    assert C[0, 1] == pytest.approx(c12, rel=1e-4)
    assert C[3, 3] == pytest.approx(c44, rel=1e-4)
    assert constants.is_cubic
    # EMT copper is a stiff, strongly anisotropic fcc metal (C11 > C12 > C44 > 0).
    assert 150 < c11 < 220 and 100 < c12 < 160 and 60 < c44 < 110
    assert constants.name == "Cu" and "EMT" in constants.source


def test_from_atoms_without_calculator_refuses_rather_than_looking_up():
    """No silent database fallback (issue 14): the resolver looks up, and says so."""
    from ase.build import bulk

    from nanoindent_ase.materials import LOOKUP_NOTE, resolve_material

    salt = bulk("NaCl", "rocksalt", a=5.64)
    with pytest.raises(ValueError, match="needs a calculator with stress.*resolve_material"):
        ElasticConstants.from_atoms(salt)
    constants = resolve_material(salt)
    assert constants.name == "NaCl"
    assert constants.voigt_GPa[0, 0] == pytest.approx(49.1)
    assert constants.source.startswith(LOOKUP_NOTE + " NaCl")
    with pytest.raises(KeyError, match="not in the materials database"):
        resolve_material(bulk("Xe", "fcc", a=6.2))
    with pytest.raises(ValueError, match="strain"):
        ElasticConstants.from_atoms(salt, strain=-1.0)


def test_indentation_modulus_delegates(copper):
    from nanoindent_ase.materials import indentation_modulus

    assert copper.indentation_modulus((1, 1, 1)) == indentation_modulus(copper, (1, 1, 1))
    w = ElasticConstants.cubic(*W)
    assert w.indentation_modulus() == pytest.approx(w.plane_strain_modulus, rel=5e-3)


def test_moduli_in_pa_are_refused_everywhere():
    """Issue 17: constants in Pa (cubic, Voigt, a pymatgen tensor times 1e9) and strings."""
    with pytest.raises(ValueError, match="C11 = 1.112e\\+11 GPa .* looks like Pa"):
        ElasticConstants.cubic(1.112e11, 4.2e10, 6.28e10)
    with pytest.raises(ValueError, match="elastic constant C11 .* looks like Pa"):
        ElasticConstants.from_voigt(np.diag([111.2e9] * 3 + [62.8e9] * 3))
    tensor = ElasticConstants.cubic(111.2, 42.0, 62.8).to_pymatgen()
    with pytest.raises(ValueError, match="looks like Pa"):
        ElasticConstants.from_pymatgen(tensor * 1e9)
    with pytest.raises(ValueError, match="looks like MPa"):
        ElasticConstants.cubic(111.2e3, 42.0e3, 62.8e3)
    with pytest.raises(ValueError, match="C11 must be a number"):
        ElasticConstants.cubic("111.2", 42.0, 62.8)
    # diamond, the stiffest solid, passes
    assert ElasticConstants.cubic(1079.0, 124.0, 578.0).voigt_GPa[0, 0] == 1079.0
