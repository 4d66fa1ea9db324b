"""Compatibility names for modules that still import ``nanoindent_ase.model.contact``.

The contact problem now lives in :mod:`.problem` (the discretised problem),
:mod:`.refinement` (grids, error estimate, ``solve``), :mod:`.solution` (the result) and
:mod:`.sweep` (depth continuation). Import from :mod:`nanoindent_ase.model` instead.
"""

from __future__ import annotations

from typing import Any

from ..validation import check_poisson as _check_poisson
from .problem import ContactProblem, GridSolution, ModelValidityWarning, td_epsilon
from .refinement import AUTO_GRID_SEQUENCE, MIN_CELLS_ACROSS, PAPER_GRID, solve
from .solution import ContactSolution, SurfaceProfile
from .sweep import SweepResult, solve_sweep

__all__ = [
    "ContactSolution", "SurfaceProfile", "solve", "solve_sweep", "SweepResult",
    "check_poisson", "td_epsilon", "ModelValidityWarning", "AUTO_GRID_SEQUENCE",
    "PAPER_GRID", "MIN_CELLS_ACROSS", "ContactProblem", "GridSolution",
]


def check_poisson(poisson: Any) -> float:
    """Validate a Poisson ratio, ``-1 < nu <= 0.5``: a thin re-export of
    :func:`nanoindent_ase.validation.check_poisson` for the modules that import it here."""
    return _check_poisson(poisson, "poisson")
