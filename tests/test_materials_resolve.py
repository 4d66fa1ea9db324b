"""The one material resolver: every accepted input, isinstance dispatch, look-ups that say so."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from nanoindent_ase.materials import (
    LOOKUP_NOTE,
    ElasticConstants,
    get_material,
    resolve_material,
)

FIXTURES = Path(__file__).parent / "fixtures" / "mp_elasticity"
KCL = ElasticConstants.cubic(40.5, 6.9, 6.27, name="KCl")


def test_plain_inputs():
    assert resolve_material(KCL) is KCL
    assert resolve_material("LiF") == get_material("LiF")
    assert resolve_material("ClNa") == get_material("NaCl")  # a formula names the crystal
    assert resolve_material(KCL.to_dict()) == KCL
    np.testing.assert_array_equal(resolve_material(KCL.voigt_GPa.tolist()).voigt_GPa,
                                  KCL.voigt_GPa)
    np.testing.assert_array_equal(resolve_material(tuple(map(tuple, KCL.voigt_GPa))).voigt_GPa,
                                  KCL.voigt_GPa)
    iso = resolve_material({"E_GPa": 114.0, "poisson": 0.2, "name": "LiF-like"})
    assert iso.youngs_modulus_vrh == pytest.approx(114.0) and iso.name == "LiF-like"


def test_mp_documents_by_dict_str_and_path(tmp_path):
    doc = json.loads((FIXTURES / "elasticity.jsonl").read_text().splitlines()[0])
    path = tmp_path / "doc.json"
    path.write_text(json.dumps(doc))
    by_dict, by_path, by_str = (resolve_material(x) for x in (doc, path, str(path)))
    assert by_dict == by_path == by_str == ElasticConstants.from_mp_doc(doc)
    assert by_dict.source == doc["material_id"]


def test_subclasses_dispatch_by_isinstance():
    class Labelled(ElasticConstants):
        pass

    class Voigt(np.ndarray):
        pass

    labelled = Labelled(KCL.voigt_GPa, name="mine")
    assert resolve_material(labelled) is labelled
    array = np.array(KCL.voigt_GPa).view(Voigt)
    np.testing.assert_array_equal(resolve_material(array).voigt_GPa, KCL.voigt_GPa)


def test_pymatgen_tensor_and_structure():
    from pymatgen.core import IStructure, Lattice, Structure

    tensor = KCL.to_pymatgen()
    assert isinstance(tensor, np.ndarray)  # an ndarray subclass with its own rule
    np.testing.assert_allclose(resolve_material(tensor).voigt_GPa, KCL.voigt_GPa, rtol=1e-12)
    lattice = Lattice.cubic(6.29)
    salt = Structure(lattice, ["K", "Cl"], [[0, 0, 0], [0.5, 0.5, 0.5]])
    looked_up = resolve_material(salt)
    assert looked_up.name == "KCl" and looked_up.source.startswith(f"{LOOKUP_NOTE} KCl")
    np.testing.assert_array_equal(looked_up.voigt_GPa, get_material("KCl").voigt_GPa)
    frozen = IStructure(lattice, ["K", "Cl"], [[0, 0, 0], [0.5, 0.5, 0.5]],
                        properties={"elastic_tensor": tensor})
    carried = resolve_material(frozen)
    assert carried.name == "KCl" and not (carried.source or "").startswith(LOOKUP_NOTE)
    np.testing.assert_allclose(carried.voigt_GPa, KCL.voigt_GPa, rtol=1e-12)
    with pytest.raises(ValueError, match="allow_lookup=False"):
        resolve_material(salt, allow_lookup=False)


def test_atoms_with_info_or_look_up():
    from ase.build import bulk

    atoms = bulk("NaCl", "rocksalt", a=5.64)
    assert resolve_material(atoms).source.startswith(f"{LOOKUP_NOTE} NaCl")
    atoms.info["voigt_GPa"] = KCL.voigt_GPa.tolist()
    carried = resolve_material(atoms)
    np.testing.assert_array_equal(carried.voigt_GPa, KCL.voigt_GPa)
    assert carried.name == "NaCl"
    atoms.info["voigt_GPa"] = (KCL.voigt_GPa * 1e9).tolist()
    with pytest.raises(ValueError, match=r"atoms.info\['voigt_GPa'\].*looks like Pa"):
        resolve_material(atoms)


def test_ase_db_rows(tmp_path):
    from ase.build import bulk
    from ase.db import connect

    db = connect(tmp_path / "x.db")
    db.write(bulk("KCl", "rocksalt", a=6.29), name="voigt", data={"voigt_GPa": KCL.voigt_GPa})
    db.write(bulk("Cu", "fcc", a=3.6), name="iso", E_GPa=130.0, poisson=0.34)
    db.write(bulk("Cu", "fcc", a=3.6), name="pa", E_GPa=1.3e11, nu=0.34)
    db.write(bulk("LiF", "rocksalt", a=4.03))
    rows = {row.get("name", "lookup"): row for row in db.select()}
    voigt = resolve_material(rows["voigt"])
    assert voigt.name == "voigt"
    np.testing.assert_array_equal(voigt.voigt_GPa, KCL.voigt_GPa)
    assert resolve_material(rows["iso"]).youngs_modulus_vrh == pytest.approx(130.0)
    with pytest.raises(ValueError, match="E_GPa.*looks like Pa"):
        resolve_material(rows["pa"])
    assert resolve_material(rows["lookup"]).source.startswith(f"{LOOKUP_NOTE} LiF")


@pytest.mark.parametrize("bad, message", [
    (3.14, "cannot read elastic constants from float"),
    (None, "cannot read elastic constants from NoneType"),
    (np.ones((3, 3)), "6x6 Voigt matrix"),
    ("LiFF", "did you mean: LiF"),
    ({"E_GPa": 114.0}, "missing poisson"),
    ({"E_GPa": "114", "poisson": 0.2}, "Young's modulus E must be a number"),
    ({"elastic_tensor": {"ieee_format": "x"}}, "no 6x6 elastic tensor"),
    (np.eye(6) * 1.1e11, "looks like Pa"),
])
def test_bad_inputs_say_what_is_wrong(bad, message):
    with pytest.raises(ValueError, match=message):
        resolve_material(bad)


def test_new_types_can_be_registered():
    class Vendor:
        def __init__(self, voigt):
            self.voigt = voigt

    # (the registration of this test-local class stays in the dispatcher; nothing else
    # can be an instance of it)
    resolve_material.register(Vendor, lambda item, **kw: ElasticConstants(item.voigt))
    assert resolve_material(Vendor(KCL.voigt_GPa)).voigt_GPa[0, 0] == 40.5
    assert Vendor in resolve_material.registry


def test_import_stays_light():
    code = ("import sys, nanoindent_ase.materials, nanoindent_ase.indentation;"
            "print(sorted(m for m in ('ase', 'pymatgen', 'numba', 'matplotlib') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"
