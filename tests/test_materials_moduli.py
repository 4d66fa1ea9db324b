"""The one VRH average and the one E/(1-nu^2): against pymatgen and closed forms."""

import numpy as np
import pytest

from nanoindent_ase.materials import (
    VRH,
    ElasticConstants,
    Indenter,
    get_material,
    list_materials,
    plane_strain_modulus,
    reduced_modulus_from_plane_strain,
    sample_modulus_from_reduced,
    vrh,
)


def test_vrh_of_a_stack_equals_pymatgen_per_crystal():
    crystals = [get_material(name) for name in list_materials()]
    stack = vrh(np.stack([c.voigt_GPa for c in crystals]))
    for i, crystal in enumerate(crystals):
        tensor = crystal.to_pymatgen()
        assert stack.bulk[i] == pytest.approx(tensor.k_vrh, rel=1e-12)
        assert stack.shear[i] == pytest.approx(tensor.g_vrh, rel=1e-12)
        assert stack.youngs[i] == pytest.approx(tensor.y_mod / 1e9, rel=1e-12)  # y_mod: Pa
        assert stack.poisson[i] == pytest.approx(tensor.homogeneous_poisson, rel=1e-12)
    one = vrh(crystals[0].voigt_GPa)
    assert isinstance(one.bulk, float) and one.bulk == stack.bulk[0]
    assert VRH.from_dict(one.to_dict()).youngs == pytest.approx(one.youngs, rel=1e-15)
    with pytest.raises(ValueError, match="6, 6"):
        vrh(np.eye(3))


def test_plane_strain_and_reduced_modulus_closed_forms():
    assert plane_strain_modulus(114.0, 0.2) == pytest.approx(114.0 / 0.96)
    np.testing.assert_allclose(plane_strain_modulus(np.array([100.0, 200.0]), 0.5),
                               [400.0 / 3, 800.0 / 3])
    iso = ElasticConstants.isotropic(114.0, 0.2)
    assert iso.plane_strain_modulus == pytest.approx(114.0 / 0.96, rel=1e-12)
    tip = Indenter.paper()
    Er = reduced_modulus_from_plane_strain(114.0 / 0.96, tip.compliance_term)
    assert 1 / Er == pytest.approx(0.96 / 114.0 + (1 - 0.072**2) / 1143.0, rel=1e-14)
    assert sample_modulus_from_reduced(Er, 0.2, tip.compliance_term) == pytest.approx(114.0,
                                                                                     rel=1e-12)
    back = sample_modulus_from_reduced([Er, 2000.0], 0.2, tip.compliance_term)
    assert back[0] == pytest.approx(114.0, rel=1e-12) and np.isinf(back[1])
