"""One resolver from any description of a crystal to its :class:`ElasticConstants`.

``resolve_material(x)`` dispatches with :func:`functools.singledispatch` on the type of
``x`` (``isinstance`` semantics, so subclasses work: a pymatgen ``Structure`` is an
``IStructure``, an ``ElasticTensor`` is an ``ndarray`` but has its own rule):

=================================  ==========================================================
input                              elastic constants from
=================================  ==========================================================
``ElasticConstants``               itself
``str``                            a database name or formula (``"LiF"``, ``"LiF-paper"``,
                                   ``"ClNa"``); a path ending in ``.json``: an MP document
``os.PathLike``                    a Materials Project elasticity document (JSON file)
``Mapping``                        ``ElasticConstants.to_dict()``, ``{"E_GPa", "poisson"}``
                                   (isotropic), else a Materials Project document
6x6 array / nested list            a Voigt matrix in GPa
pymatgen ``ElasticTensor``         its Voigt matrix (GPa)
pymatgen ``(I)Structure``          ``structure.properties`` elastic data, else formula look-up
ASE ``Atoms``                      a stress calculator (finite strain), ``atoms.info``
                                   elastic data, else formula look-up
ase.db ``AtomsRow``                ``row.data["voigt_GPa"]``, key-value pairs ``E_GPa`` and
                                   ``poisson`` (or ``nu``), else formula look-up
=================================  ==========================================================

Elastic data carried by structures and atoms: the key ``"voigt_GPa"`` (6x6 in GPa),
``"elastic_constants"`` (an ElasticConstants or its dict) or ``"elastic_tensor"`` (a
pymatgen ElasticTensor or 6x6), in ``Structure.properties`` or ``Atoms.info``.

A database look-up by formula happens only here, and says so: the returned constants'
``source`` starts with ``"database look-up by formula"``. ``allow_lookup=False`` refuses
it instead. Every modulus passes the units guard of ElasticConstants (above 2000 GPa:
"looks like Pa").

pymatgen and ASE are never imported by this module: their types are registered with
the dispatcher the first time an object is resolved after the library was imported by
the caller (an object of such a type cannot exist before). More types can be added with
``resolve_material.register(cls, func)``.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Mapping
from os import PathLike
from typing import Any, Callable

import numpy as np

from ..validation import as_float, check_modulus_GPa, check_poisson
from .database import get_material, lookup_formula
from .elastic import ElasticConstants

__all__ = ["resolve_material", "LOOKUP_NOTE"]

#: Prefix of ``ElasticConstants.source`` when the constants came from a formula look-up.
LOOKUP_NOTE = "database look-up by formula"

_DATA_KEYS = ("voigt_GPa", "elastic_constants", "elastic_tensor")


@functools.singledispatch
def _resolve(material: Any, *, allow_lookup: bool = True) -> ElasticConstants:
    raise ValueError(
        f"cannot read elastic constants from {type(material).__name__} {material!r:.60}; "
        "give a material name, ElasticConstants, a 6x6 Voigt matrix in GPa, a pymatgen "
        "ElasticTensor or Structure, a Materials Project document, ASE Atoms or an ase.db row")


def resolve_material(material: Any, *, allow_lookup: bool = True) -> ElasticConstants:
    """Elastic constants (GPa) of ``material``, whatever describes it (see the module doc).

    Parameters
    ----------
    material
        Name, ElasticConstants, 6x6 array, mapping, MP document path, pymatgen
        ElasticTensor or (I)Structure, ASE Atoms, ase.db AtomsRow.
    allow_lookup : bool
        Whether a structure or atoms without elastic data may be looked up by formula
        in the shipped database (the result's ``source`` then says so).

    Raises
    ------
    ValueError
        Naming what was wrong: an unknown type or name, a malformed or unstable tensor,
        moduli that look like Pa, a refused look-up.
    """
    _register_loaded_types()
    return _resolve.dispatch(type(material))(material, allow_lookup=allow_lookup)


resolve_material.register = _resolve.register  # type: ignore[attr-defined]
resolve_material.dispatch = _resolve.dispatch  # type: ignore[attr-defined]
resolve_material.registry = _resolve.registry  # type: ignore[attr-defined]


def _looked_up(formula: str, what: str, allow_lookup: bool) -> ElasticConstants:
    if not allow_lookup:
        raise ValueError(f"{what} {formula} carries no elastic data and allow_lookup=False")
    found = lookup_formula(formula)
    return ElasticConstants(found.voigt_GPa, name=found.name,
                            source=f"{LOOKUP_NOTE} {formula} ({what} without elastic data): "
                                   f"{found.source}")


def _from_data(data: Any, where: str) -> ElasticConstants | None:
    """ElasticConstants from the elastic data keys of a mapping, or None if it has none."""
    if not isinstance(data, Mapping):
        return None
    for key in _DATA_KEYS:
        value = data.get(key)
        if value is None:
            continue
        try:
            return resolve_material(value, allow_lookup=False)
        except ValueError as error:
            raise ValueError(f"{where}[{key!r}]: {error}") from None
    return None


# ---------------------------------------------------------------------- always-known types
@_resolve.register
def _(material: ElasticConstants, *, allow_lookup: bool = True) -> ElasticConstants:
    return material


@_resolve.register
def _(material: str, *, allow_lookup: bool = True) -> ElasticConstants:
    if material.strip().lower().endswith(".json"):
        from .mp import constants_from_mp_doc

        return constants_from_mp_doc(material)
    return get_material(material)


@_resolve.register
def _(material: PathLike, *, allow_lookup: bool = True) -> ElasticConstants:
    from .mp import constants_from_mp_doc

    return constants_from_mp_doc(material)


@_resolve.register
def _(material: Mapping, *, allow_lookup: bool = True) -> ElasticConstants:
    if "voigt_GPa" in material:
        return ElasticConstants.from_dict(material)
    if "E_GPa" in material or "poisson" in material:
        missing = {"E_GPa", "poisson"} - set(material)
        if missing:
            raise ValueError(f"isotropic elastic dict needs E_GPa and poisson "
                             f"(missing {', '.join(sorted(missing))})")
        return ElasticConstants.isotropic(material["E_GPa"], material["poisson"],
                                          name=material.get("name"),
                                          source=material.get("source"))
    from .mp import constants_from_mp_doc

    return constants_from_mp_doc(material)


def _voigt(material: Any, *, allow_lookup: bool = True) -> ElasticConstants:
    shape = np.shape(material)
    if shape != (6, 6):
        raise ValueError(f"an elastic array must be a 6x6 Voigt matrix in GPa, got shape "
                         f"{shape}")
    return ElasticConstants.from_voigt(material)


for _sequence in (np.ndarray, list, tuple):
    _resolve.register(_sequence, _voigt)


# ---------------------------------------------------------------------- lazily known types
def _elastic_tensor(material: Any, *, allow_lookup: bool = True) -> ElasticConstants:
    return ElasticConstants.from_pymatgen(material)


def _structure(material: Any, *, allow_lookup: bool = True) -> ElasticConstants:
    formula = material.composition.reduced_formula
    found = _from_data(getattr(material, "properties", None), "structure.properties")
    if found is not None:
        return found if found.name else ElasticConstants(found.voigt_GPa, name=formula,
                                                         source=found.source)
    return _looked_up(formula, "structure", allow_lookup)


def _reduced_formula(atoms: Any) -> str:
    from pymatgen.core import Composition

    return Composition(atoms.get_chemical_formula()).reduced_formula


def _atoms(material: Any, *, allow_lookup: bool = True) -> ElasticConstants:
    from .strain import finite_strain_constants, has_stress_calculator

    if len(material) == 0:
        raise ValueError("the Atoms object has no atoms: no formula to look up and no "
                         "structure to strain; give a crystal or elastic constants")
    if has_stress_calculator(material):
        return finite_strain_constants(material)
    found = _from_data(material.info, "atoms.info")
    if found is not None:
        return found if found.name else ElasticConstants(
            found.voigt_GPa, name=_reduced_formula(material), source=found.source)
    return _looked_up(_reduced_formula(material), "atoms", allow_lookup)


def _atoms_row(row: Any, *, allow_lookup: bool = True) -> ElasticConstants:
    label = str(row.get("name") or row.formula)
    found = _from_data(row.get("data") or {}, "row.data")
    if found is not None:
        return ElasticConstants(found.voigt_GPa, name=found.name or label, source=found.source)
    E = row.get("E_GPa")
    nu = row.get("poisson", row.get("nu"))
    if E is not None and nu is not None:
        where = f"ase.db row {row.get('id')}"
        return ElasticConstants.isotropic(
            check_modulus_GPa(as_float(E, f"{where} E_GPa"), f"{where} E_GPa"),
            check_poisson(nu, f"{where} poisson", allow_half=False), name=label,
            source=f"ase.db row {row.get('id')} key-value pairs")
    return _atoms(row.toatoms(), allow_lookup=allow_lookup)


#: (module, attribute, handler): registered once the module has been imported. pymatgen
#: moved the elasticity classes to pymatgen-core (``pymatgen.core.elasticity``) in 2025.
_LAZY: tuple[tuple[str, str, Callable[..., ElasticConstants]], ...] = (
    ("pymatgen.core.elasticity.elastic", "ElasticTensor", _elastic_tensor),
    ("pymatgen.analysis.elasticity.elastic", "ElasticTensor", _elastic_tensor),
    ("pymatgen.core.structure", "IStructure", _structure),
    ("ase.atoms", "Atoms", _atoms),
    ("ase.db.row", "AtomsRow", _atoms_row),
)


def _register_loaded_types() -> None:
    """Register the pymatgen/ASE types whose modules the caller has imported."""
    for module_name, attribute, handler in _LAZY:
        module = sys.modules.get(module_name)
        if module is None:
            continue
        cls = getattr(module, attribute, None)
        if cls is not None and cls not in _resolve.registry:
            _resolve.register(cls, handler)
