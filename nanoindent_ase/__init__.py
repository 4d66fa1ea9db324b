"""nanoindent_ase: elastic nanoindentation with tangential surface displacements.

Simulates the elastic indentation of a crystal by a rigid blunted Berkovich (and other)
tip with a boundary element method in the refined formulation that couples the normal
and tangential surface displacements (TD), following the model of the refined
blunted-Berkovich paper (equation numbers in the code refer to it), and analyses
measured curves: tip bluntness fits, Oliver-Pharr moduli with the TD correction, batch
screening of crystals.

Layers, bottom up (enforced by the import-linter contract in ``pyproject.toml``; see
``ARCHITECTURE.md``): :mod:`~nanoindent_ase.validation`, then :mod:`~nanoindent_ase.tips`
and :mod:`~nanoindent_ase.bem` (kernels, operators, solvers; they know nothing of
materials), :mod:`~nanoindent_ase.model` (P0, tables, load curves, stiffness, bias),
:mod:`~nanoindent_ase.materials`, the physical API :mod:`~nanoindent_ase.indentation` and
the ASE calculator, then io, fitting, Oliver-Pharr, screening, plotting and the CLI.

The public names below are imported on first use, so ``import nanoindent_ase`` loads
neither ase, pymatgen nor matplotlib (nor scipy) until a name that needs them is used.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ._lazy import lazy_attributes
from ._version import __version__

# Public name -> module that defines it (relative to this package).
_LAZY: dict[str, str] = {
    # The dimensionless problem and its solution (eq. 15).
    "solve": ".model",
    "ContactSolution": ".model",
    "SurfaceProfile": ".model",
    "ModelValidityWarning": ".model",
    "ConvergenceError": ".bem",
    "P0Model": ".model",
    "load_and_stiffness": ".model",
    # Tips.
    "Tip": ".tips",
    "BluntedBerkovich": ".tips",
    "Paraboloid": ".tips",
    "Pyramid": ".tips",
    "Cone": ".tips",
    "Sphere": ".tips",
    "tip_from_name": ".tips",
    # Load curves, stiffness, bias (eqs. 7-12, 17).
    "LoadCurve": ".model.curves",
    "ModulusBias": ".model.curves",
    "modulus_bias": ".model.curves",
    "relative_deviation": ".model.curves",
    "table1": ".model.table1",
    # Materials and the physical API.
    "ElasticConstants": ".materials",
    "Indenter": ".materials",
    "get_material": ".materials",
    "list_materials": ".materials",
    "load_curve": ".indentation",
    "resolve_material": ".indentation",
    "sample_moduli": ".indentation",
    "IndentationCalculator": ".calculator",
    # Measured data.
    "read_curves": ".io",
    "MeasuredCurve": ".io",
    "fit_bluntness": ".fitting",
    "fit_modulus": ".fitting",
    "CurveOptions": ".fitting",
    "FitResult": ".fitting",
    # Oliver-Pharr (issue 13's contract names).
    "oliver_pharr": ".oliverpharr",
    "calibrate": ".oliverpharr",
    "Calibration": ".oliverpharr",
    "OliverPharrResult": ".oliverpharr",
    "OliverPharrOptions": ".oliverpharr",
    # Screening.
    "screen": ".screening",
    "ScreenSettings": ".screening",
    "make_settings": ".screening",
}

__all__ = sorted([*_LAZY, "__version__"])


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, globals())


if TYPE_CHECKING:  # static type checkers and IDEs see the real objects
    from .bem import ConvergenceError
    from .calculator import IndentationCalculator
    from .fitting import CurveOptions, FitResult, fit_bluntness, fit_modulus
    from .indentation import load_curve, resolve_material, sample_moduli
    from .io import MeasuredCurve, read_curves
    from .materials import ElasticConstants, Indenter, get_material, list_materials
    from .model import (
        ContactSolution,
        ModelValidityWarning,
        P0Model,
        SurfaceProfile,
        load_and_stiffness,
        solve,
    )
    from .model.curves import LoadCurve, ModulusBias, modulus_bias, relative_deviation
    from .model.table1 import table1
    from .oliverpharr import (
        Calibration,
        OliverPharrOptions,
        OliverPharrResult,
        calibrate,
        oliver_pharr,
    )
    from .screening import ScreenSettings, make_settings, screen
    from .tips import BluntedBerkovich, Cone, Paraboloid, Pyramid, Sphere, Tip, tip_from_name
