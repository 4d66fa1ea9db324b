"""The ASE calculator for elastic nanoindentation of a crystal.

``from nanoindent_ase.calculator import IndentationCalculator``. Modules:

- :mod:`.core`: :class:`IndentationCalculator` (units, recomputation rules and
  serialisation are documented in its docstring);
- :mod:`.params`: parameter defaults, checks and JSON forms (tips and indenters by name
  or full spec);
- :mod:`.storage`: results kept through ``.traj``/``.extxyz``/ase.db
  (:func:`store_results`, :func:`read_results`), :func:`register_with_ase`;
- :mod:`.units`: GPa/nm/mN to ASE's eV/Å factors.
"""

from .core import IndentationCalculator, UnknownPropertyError
from .params import UnknownParameterError, tip_from_spec, tip_to_spec
from .storage import ASE_NAME, PREFIX, read_results, register_with_ase, store_results
from .units import GPA_TO_ASE, MN_PER_NM_TO_ASE, MN_TO_ASE, NM_TO_ASE

__all__ = [
    "IndentationCalculator", "UnknownParameterError", "UnknownPropertyError",
    "register_with_ase", "ASE_NAME", "PREFIX", "store_results", "read_results",
    "tip_to_spec", "tip_from_spec", "GPA_TO_ASE", "NM_TO_ASE", "MN_TO_ASE", "MN_PER_NM_TO_ASE",
]
