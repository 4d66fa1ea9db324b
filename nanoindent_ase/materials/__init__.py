"""Elastic constants, indenters and anisotropic indentation moduli (all moduli in GPa).

- :func:`resolve_material`: any description of a crystal to :class:`ElasticConstants`
  (the one resolver; database look-ups by formula happen there and say so);
- :func:`vrh` and :func:`plane_strain_modulus`: the one Voigt-Reuss-Hill average and the
  one ``E/(1 - nu^2)``;
- :func:`indentation_modulus` / :func:`indentation_moduli`: Vlassak-Nix, one crystal or a
  batch in one vectorised call.
"""

from .anisotropic import indentation_modulus, surface_green_g33
from .anisotropic_batch import indentation_moduli
from .database import get_material, list_materials, lookup_formula, material_record
from .elastic import ElasticConstants
from .indenter import Indenter, reduced_modulus
from .moduli import (
    VRH,
    plane_strain_modulus,
    reduced_modulus_from_plane_strain,
    sample_modulus_from_reduced,
    vrh,
    youngs_and_poisson,
)
from .resolve import LOOKUP_NOTE, resolve_material

__all__ = [
    "ElasticConstants",
    "Indenter",
    "reduced_modulus",
    "indentation_modulus",
    "indentation_moduli",
    "surface_green_g33",
    "get_material",
    "list_materials",
    "material_record",
    "lookup_formula",
    "resolve_material",
    "LOOKUP_NOTE",
    "VRH",
    "vrh",
    "plane_strain_modulus",
    "reduced_modulus_from_plane_strain",
    "sample_modulus_from_reduced",
    "youngs_and_poisson",
]
