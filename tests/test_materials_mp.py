"""Materials Project elasticity documents against the real emmet-core ``ElasticityDoc``."""

import json
from pathlib import Path

import numpy as np
import pytest

from nanoindent_ase.materials import ElasticConstants, get_material, resolve_material
from nanoindent_ase.materials.mp import constants_from_mp_doc, load_mp_doc

emmet = pytest.importorskip("emmet.core.elasticity")
ElasticityDoc, ElasticTensorDoc = emmet.ElasticityDoc, emmet.ElasticTensorDoc

FIXTURES = Path(__file__).parent / "fixtures" / "mp_elasticity"


def _fixture_docs():
    lines = (FIXTURES / "elasticity.jsonl").read_text().splitlines()
    docs = [json.loads(line) for line in lines if line.strip()]
    docs.append(load_mp_doc(FIXTURES / "Mg_hexagonal.json"))
    return docs


@pytest.mark.parametrize("doc", _fixture_docs(), ids=lambda d: d["material_id"])
def test_fixtures_follow_the_emmet_schema(doc):
    """Every field of the fixtures validates; only their made-up ids ("fixture-Cu") are
    not Materials Project ids, which the schema checks."""
    from pydantic import ValidationError

    with pytest.raises(ValidationError) as info:
        ElasticityDoc.model_validate(doc)
    assert {error["loc"][0] for error in info.value.errors()} == {"material_id"}
    model = ElasticityDoc.model_validate({**doc, "material_id": "mp-30"})
    np.testing.assert_array_equal(model.elastic_tensor.ieee_format,
                                  doc["elastic_tensor"]["ieee_format"])
    ours = resolve_material(doc)
    for by_alias in (False, True):
        dumped = model.model_dump(mode="json", by_alias=by_alias)
        again = resolve_material(dumped)
        np.testing.assert_array_equal(again.voigt_GPa, ours.voigt_GPa)
        assert again.name == doc["formula_pretty"]


def test_document_built_by_emmet_round_trips():
    copper = get_material("Cu")
    tensor = ElasticTensorDoc(raw=copper.voigt_GPa.tolist(), ieee_format=copper.voigt_GPa.tolist())
    # emmet's field is young_modulus with the alias youngs_modulus, in SI units (Pa)
    model = ElasticityDoc(material_id="mp-30", formula_pretty="Cu", elastic_tensor=tensor,
                          youngs_modulus=copper.youngs_modulus_vrh * 1e9, order=2)
    assert model.young_modulus == pytest.approx(copper.youngs_modulus_vrh * 1e9)
    for by_alias in (False, True):
        dumped = json.loads(model.model_dump_json(by_alias=by_alias))
        constants = constants_from_mp_doc(dumped)
        np.testing.assert_array_equal(constants.voigt_GPa, copper.voigt_GPa)
        assert constants.name == "Cu" and constants.source == dumped["material_id"]
    wrong = ElasticityDoc(material_id="mp-30", formula_pretty="Cu", elastic_tensor=tensor,
                          youngs_modulus=2.0 * copper.youngs_modulus_vrh * 1e9)
    with pytest.raises(ValueError, match="disagrees with the VRH"):
        constants_from_mp_doc(wrong.model_dump(mode="json"))


def test_document_with_a_tensor_in_pa_is_refused():
    voigt = (ElasticConstants.cubic(168.4, 121.4, 75.4).voigt_GPa * 1e9).tolist()
    model = ElasticityDoc(material_id="mp-30", formula_pretty="Cu",
                          elastic_tensor=ElasticTensorDoc(raw=voigt, ieee_format=voigt))
    with pytest.raises(ValueError, match="looks like Pa"):
        resolve_material(model.model_dump(mode="json"))
