"""Indenter presets and reduced modulus."""

import dataclasses
import json
import math

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from nanoindent_ase.materials import ElasticConstants, Indenter, reduced_modulus


def test_presets():
    diamond = Indenter.diamond()
    assert (diamond.E_GPa, diamond.poisson) == (1141.0, 0.07)
    paper = Indenter.paper()
    assert (paper.E_GPa, paper.poisson) == (1143.0, 0.072)
    assert math.isinf(Indenter.rigid().E_GPa)
    assert Indenter.rigid().compliance_term == 0.0


def test_indenter_is_immutable():
    with pytest.raises(dataclasses.FrozenInstanceError):
        Indenter.diamond().E_GPa = 1.0


def test_reduced_modulus_formula():
    # 1/E* = (1-0.3^2)/100 + (1-0.07^2)/1141
    expected = 1.0 / (0.91 / 100.0 + (1 - 0.0049) / 1141.0)
    assert reduced_modulus(100.0, 0.3) == pytest.approx(expected, rel=1e-14)
    assert Indenter.diamond().reduced_modulus(100.0, 0.3) == pytest.approx(expected, rel=1e-14)
    assert reduced_modulus(100.0, 0.3, Indenter.rigid()) == pytest.approx(100.0 / 0.91)


def test_paper_kcl_against_diamond_is_close_to_plane_strain_modulus():
    # A compliant sample barely feels the diamond: E* within 3 % of E/(1-nu^2).
    plane_strain = 24.1 / (1 - 0.29**2)
    e_star = Indenter.paper().reduced_modulus(24.1, 0.29)
    assert e_star < plane_strain
    assert e_star == pytest.approx(plane_strain, rel=0.03)


@settings(max_examples=50, deadline=None)
@given(E=st.floats(0.5, 2000.0), nu=st.floats(-0.99, 0.5))
def test_plane_strain_form_agrees_with_isotropic_form(E, nu):
    # moduli above 2000 GPa are refused as "looks like Pa" (issue 17)
    assume(E / (1 - nu**2) <= 2000.0)
    tip = Indenter.paper()
    M = E / (1 - nu**2)
    assert tip.reduced_modulus_from_plane_strain(M) == pytest.approx(
        tip.reduced_modulus(E, nu), rel=1e-12
    )
    # The reduced modulus never exceeds either body's plane-strain modulus.
    assert tip.reduced_modulus(E, nu) < min(M, tip.E_GPa / (1 - tip.poisson**2))


def test_anisotropic_sample_uses_indentation_modulus():
    copper = ElasticConstants.cubic(168.4, 121.4, 75.4)
    tip = Indenter.diamond()
    e100 = tip.reduced_modulus_from_plane_strain(copper.indentation_modulus((0, 0, 1)))
    e111 = tip.reduced_modulus_from_plane_strain(copper.indentation_modulus((1, 1, 1)))
    assert e111 > e100 * 1.08


@pytest.mark.parametrize("nu", [0.7, -1.0, 0.51, float("nan")])
def test_bad_poisson_rejected(nu):
    with pytest.raises(ValueError, match=r"indenter poisson must be (in \(-1, 0.5\]|finite)"):
        Indenter("tip", 1000.0, nu)
    with pytest.raises(ValueError, match="sample poisson must be"):
        reduced_modulus(100.0, nu)


@pytest.mark.parametrize("E", [0.0, -5.0, float("nan")])
def test_bad_modulus_rejected(E):
    with pytest.raises(ValueError, match="indenter modulus E_GPa must be a (positive|finite)"):
        Indenter("tip", E, 0.1)
    with pytest.raises(ValueError, match="sample modulus"):
        reduced_modulus(E, 0.3)
    with pytest.raises(ValueError, match="indentation modulus M"):
        Indenter.diamond().reduced_modulus_from_plane_strain(E)


def test_infinite_sample_modulus_rejected():
    with pytest.raises(ValueError, match="sample modulus"):
        reduced_modulus(math.inf, 0.3)


def test_poisson_half_is_allowed_for_indenter_and_sample():
    assert Indenter("rubber", 0.01, 0.5).compliance_term == pytest.approx(75.0)
    assert reduced_modulus(10.0, 0.5, Indenter.rigid()) == pytest.approx(10.0 / 0.75)


def test_from_name():
    assert Indenter.from_name("Diamond") == Indenter.diamond()
    assert Indenter.from_name(" paper ") == Indenter.paper()
    assert Indenter.from_name("rigid") == Indenter.rigid()
    assert Indenter.from_name("sapphire").E_GPa == 400.0
    assert set(Indenter.choices()) == {"diamond", "paper", "rigid", "sapphire"}
    with pytest.raises(ValueError, match="unknown indenter 'ruby'; choose one of: diamond"):
        Indenter.from_name("ruby")


def test_indenter_in_pa_and_strings_refused():
    """Issue 17: Indenter("x", 1.141e12, 0.07) is a modulus in Pa; strings are not numbers."""
    with pytest.raises(ValueError, match="looks like Pa"):
        Indenter("x", 1.141e12, 0.07)
    with pytest.raises(ValueError, match="indenter modulus E_GPa must be a number"):
        Indenter("x", "1141", 0.07)
    with pytest.raises(ValueError, match="indenter poisson must be a number"):
        Indenter("x", 1141.0, "0.07")
    with pytest.raises(ValueError, match="looks like Pa"):
        reduced_modulus(1.1e11, 0.3)


def test_indenter_dict_round_trip():
    for tip in (Indenter.diamond(), Indenter.rigid(), Indenter("steel", 200.0, 0.3)):
        data = tip.to_dict()
        assert Indenter.from_dict(json.loads(json.dumps(data, allow_nan=False))) == tip
