"""Elastic constants of ASE atoms by finite strain of their own stress calculator."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..validation import as_float
from .elastic import ElasticConstants, tensor_to_voigt

__all__ = ["finite_strain_constants", "has_stress_calculator"]

# A finite-strain tensor further from symmetry than this (relative) means a stressed cell.
_FINITE_STRAIN_SYMMETRY_RTOL = 1e-2


def has_stress_calculator(atoms: Any) -> bool:
    """True if ``atoms.calc`` implements ``"stress"``."""
    calculator = getattr(atoms, "calc", None)
    return calculator is not None and "stress" in (
        getattr(calculator, "implemented_properties", ()) or ())


def finite_strain_constants(atoms: Any, *, strain: float = 1e-3) -> ElasticConstants:
    """Clamped-ion elastic constants (GPa) of ``atoms`` from ``atoms.calc``'s stress.

    See :meth:`ElasticConstants.from_atoms`. Works on a copy: the caller's atoms and
    their calculator state are untouched.
    """
    strain = as_float(strain, "strain")
    if not 0.0 < strain <= 0.05:
        raise ValueError(f"strain must be in (0, 0.05], got {strain}")
    if not has_stress_calculator(atoms):
        calculator = getattr(atoms, "calc", None)
        what = "no calculator" if calculator is None else \
            f"calculator {type(calculator).__name__} without 'stress'"
        raise ValueError(
            f"from_atoms needs a calculator with stress, the atoms have {what}; attach one "
            "(e.g. EMT()), or use resolve_material(atoms) for a database look-up by formula")
    from ase.stress import get_elasticity_tensor
    from ase.units import GPa
    from pymatgen.core import Composition

    if not np.all(atoms.pbc):
        raise ValueError("from_atoms needs a fully periodic bulk cell (atoms.pbc all True)")
    calculator = atoms.calc
    strained = atoms.copy()  # ASE strains the cell in place; keep the caller's atoms intact
    strained.calc = calculator
    tensor = get_elasticity_tensor(strained, h=strain) / GPa  # eV/Å^3 -> GPa
    voigt = tensor_to_voigt(tensor)
    scale = float(np.max(np.abs(voigt)))
    asymmetry = float(np.max(np.abs(voigt - voigt.T)))
    if asymmetry > _FINITE_STRAIN_SYMMETRY_RTOL * scale:
        raise ValueError(
            f"finite-strain elastic tensor is far from symmetric (max asymmetry "
            f"{asymmetry:.3g} GPa); is the cell relaxed to zero stress?")
    formula = Composition(atoms.get_chemical_formula()).reduced_formula
    label = type(calculator).__name__
    return ElasticConstants(
        0.5 * (voigt + voigt.T), name=formula,
        source=f"finite strain (h={strain:g}) with ASE calculator {label}")
