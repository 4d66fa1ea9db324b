"""The model layer: dimensionless solutions, P0 models, load curves, stiffness and bias.

Import from here (``from nanoindent_ase.model import solve``), not from the modules.
"""

from .curves import (
    LoadCurve,
    ModulusBias,
    RelativeDeviation,
    load_curve_from_modulus,
    modulus_bias,
    relative_deviation,
    stiffness_eq9,
)
from .load import NM2_GPA_TO_MN, load_and_stiffness
from .p0 import P0_METHODS, P0Evaluation, P0Model, evaluate_P0
from .problem import ContactProblem, GridSolution, ModelValidityWarning, td_epsilon
from .refinement import AUTO_GRID_SEQUENCE, PAPER_GRID, solve
from .solution import ContactSolution, SurfaceProfile
from .substrate import AnisotropicP0, Substrate, anisotropic_P0, substrate_P0
from .sweep import SweepResult, solve_sweep

__all__ = [
    "ContactSolution", "SurfaceProfile", "ModelValidityWarning", "SweepResult", "solve",
    "solve_sweep", "td_epsilon", "LoadCurve", "ModulusBias", "RelativeDeviation",
    "load_curve_from_modulus", "modulus_bias", "relative_deviation", "stiffness_eq9",
    "NM2_GPA_TO_MN", "load_and_stiffness", "P0_METHODS", "P0Evaluation", "P0Model",
    "evaluate_P0", "ContactProblem", "GridSolution", "AUTO_GRID_SEQUENCE", "PAPER_GRID",
    "Substrate", "AnisotropicP0", "anisotropic_P0", "substrate_P0",
]
