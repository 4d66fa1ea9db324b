"""Parameters of the ASE calculator: defaults, checks, and their JSON form for ``todict``.

Every parameter is checked when it is set (through :mod:`nanoindent_ase.validation`, the
checks the rest of the package uses), and every parameter has a JSON form from which
``IndentationCalculator(**calc.todict())`` rebuilds the same calculator:

- tips: a preset name (``"berkovich"``, ``"cone:70.3"``, ``"sphere:250"``) when that name
  rebuilds the tip exactly, else the full spec ``{"type": "Pyramid", "faces": 3,
  "face_angle": 65.27, "orientation": 30.0}`` (every dataclass field);
- indenters: a preset name, else ``{"name", "E_GPa", "poisson"}``;
- elastic constants: a name or MP document path as given, else
  ``ElasticConstants.to_dict()`` of the resolved constants (pymatgen tensors, structures,
  arrays, MP documents given as dicts: all become their Voigt matrix in GPa);
- ``elastic_calculator``: **not serialisable** (an interatomic potential with its own
  state). ``todict`` writes a descriptor ``{"calculator": "EMT", "parameters": {...},
  "serialisable": False}`` so the record says what was used, and giving that descriptor
  back raises a ValueError saying to pass the calculator object again.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..indentation import resolve_indenter
from ..materials import ElasticConstants, Indenter, resolve_material
from ..tips import BluntedBerkovich, Cone, Paraboloid, Pyramid, Sphere, Tip, as_tip
from ..validation import (
    as_bool,
    as_float,
    check_length_nm,
    check_method,
    check_n_points,
    check_tol,
    check_vector3,
)

__all__ = ["DEFAULT_PARAMETERS", "UnknownParameterError", "check_parameters", "plain",
           "tip_to_spec", "tip_from_spec", "resolve_tip", "resolve_indenter"]

DEFAULT_PARAMETERS: dict[str, Any] = dict(
    bluntness_nm=None,
    max_depth_nm=30.0,
    n_points=50,
    final_depth_nm=0.0,
    indenter="diamond",
    tangential=True,
    surface_normal=None,
    elastic=None,
    elastic_calculator=None,
    tip="berkovich",
    method="auto",
    tol=1e-4,
    anisotropic=False,
    tip_azimuth_deg=0.0,
)

#: Tip classes a full spec may name (a serialisation format, not dispatch).
_TIP_TYPES: dict[str, type] = {cls.__name__: cls for cls in
                               (BluntedBerkovich, Paraboloid, Cone, Pyramid, Sphere)}


class UnknownParameterError(TypeError, ValueError):
    """An unknown keyword for :class:`IndentationCalculator` (a TypeError and a ValueError)."""


# ---------------------------------------------------------------------- tips and indenters
def tip_to_spec(tip: Tip) -> str | dict[str, Any]:
    """The tip's preset name if it rebuilds the tip exactly, else its full spec dict."""
    label = tip.label()
    try:
        if as_tip(label) == tip:
            return label
    except ValueError:
        pass
    if not dataclasses.is_dataclass(tip) or type(tip).__name__ not in _TIP_TYPES:
        raise ValueError(f"tip {tip!r} has no JSON form: only {', '.join(_TIP_TYPES)} "
                         "(dataclasses) can be written by todict")
    spec: dict[str, Any] = {"type": type(tip).__name__}
    for field in dataclasses.fields(tip):
        spec[field.name] = plain(getattr(tip, field.name))
    return spec


def tip_from_spec(spec: dict[str, Any]) -> Tip:
    """Inverse of :func:`tip_to_spec` for a dict spec."""
    kind = spec.get("type")
    if kind not in _TIP_TYPES:
        raise ValueError(f"tip spec type must be one of {', '.join(_TIP_TYPES)}, got {kind!r}")
    cls = _TIP_TYPES[kind]
    names = {field.name for field in dataclasses.fields(cls)}
    unknown = set(spec) - names - {"type"}
    if unknown:
        raise ValueError(f"tip spec for {kind} has unknown fields {sorted(unknown)}; "
                         f"fields are {sorted(names)}")
    tip: Tip = cls(**{key: value for key, value in spec.items() if key != "type"})
    return tip


def resolve_tip(value: Any) -> Tip:
    """A Tip from a Tip, a tip name or a spec dict."""
    if isinstance(value, dict):
        return tip_from_spec(value)
    return as_tip(value)


# ---------------------------------------------------------------------- checks
def _unknown_message(unknown: list[str]) -> str:
    hints = {
        "mn": "this calculator is driven by depth: loads are results, not inputs; give "
              "max_depth_nm (a depth in nm)",
        "load": "this calculator is driven by depth: give max_depth_nm (nm); loads are results",
        "pa": "moduli come from elastic= (GPa) or from the atoms, not from a keyword",
        "gpa": "moduli come from elastic= (GPa) or from the atoms, not from a keyword",
        "um": "lengths are in nm: use bluntness_nm / max_depth_nm",
        "angstrom": "lengths are in nm: use bluntness_nm / max_depth_nm",
    }
    valid = list(DEFAULT_PARAMETERS)
    parts = []
    for key in unknown:
        close = difflib.get_close_matches(key, valid, n=2, cutoff=0.6)
        hint = next((text for token, text in hints.items()
                     if token in key.lower().replace("-", "_").split("_")), None)
        note = f"unknown parameter {key!r}"
        if hint:
            note += f" ({hint})"
        elif close:
            note += f" (did you mean {' or '.join(close)}?)"
        parts.append(note)
    return "; ".join(parts) + f". Valid parameters: {', '.join(valid)}"


def _check_elastic(value: Any) -> None:
    if value is not None:
        resolve_material(value)


def _check_elastic_calculator(value: Any) -> None:
    if value is None:
        return
    if isinstance(value, dict):
        name = value.get("calculator", "?")
        raise ValueError(
            f"elastic_calculator cannot be rebuilt from its todict() descriptor ({name}): an "
            "interatomic calculator is not serialisable; pass the calculator object again "
            "(elastic_calculator=EMT()), or elastic= with the elastic constants")
    from .core import IndentationCalculator

    if isinstance(value, IndentationCalculator):
        raise ValueError("elastic_calculator must be an interatomic calculator with stress "
                         "(e.g. EMT()), not an IndentationCalculator")
    if "stress" not in (getattr(value, "implemented_properties", None) or ()):
        raise ValueError(f"elastic_calculator {type(value).__name__} does not implement "
                         "'stress', so it cannot give elastic constants")


_VALIDATORS: dict[str, Callable[[Any], Any]] = {
    "bluntness_nm": lambda v: check_length_nm(v, "bluntness_nm", allow_none=True),
    "max_depth_nm": lambda v: check_length_nm(v, "max_depth_nm"),
    "final_depth_nm": lambda v: check_length_nm(v, "final_depth_nm", allow_zero=True),
    "n_points": lambda v: check_n_points(v, "n_points"),
    "indenter": resolve_indenter,
    "tangential": lambda v: as_bool(v, "tangential"),
    "surface_normal": lambda v: None if v is None else check_vector3(v, "surface_normal"),
    "elastic": _check_elastic,
    "elastic_calculator": _check_elastic_calculator,
    "tip": resolve_tip,
    "method": check_method,
    "tol": check_tol,
    "anisotropic": lambda v: as_bool(v, "anisotropic"),
    "tip_azimuth_deg": lambda v: as_float(v, "tip_azimuth_deg"),
}


def check_parameters(kwargs: dict[str, Any]) -> None:
    """Refuse unknown keywords and invalid values before anything changes."""
    if "parameters" in kwargs:
        raise UnknownParameterError(
            "IndentationCalculator does not read parameter files; pass keywords")
    unknown = [key for key in kwargs if key not in DEFAULT_PARAMETERS]
    if unknown:
        raise UnknownParameterError(_unknown_message(unknown))
    for key, value in kwargs.items():
        _VALIDATORS[key](value)


# ---------------------------------------------------------------------- JSON forms
def _plain_elastic(value: Any) -> Any:
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, dict) and "voigt_GPa" in value:
        return plain(value)
    return resolve_material(value).to_dict()


def _plain_calculator(value: Any) -> Any:
    if value is None:
        return None
    parameters = value.todict() if hasattr(value, "todict") else {}
    return {"calculator": getattr(value, "name", type(value).__name__),
            "parameters": plain(parameters), "serialisable": False}


def plain(value: Any, key: str | None = None) -> Any:
    """A JSON-clean form of a parameter value (see the module docstring)."""
    if key == "elastic":
        return _plain_elastic(value)
    if key == "elastic_calculator":
        return _plain_calculator(value)
    if key == "tip" and isinstance(value, (Tip, dict)):
        return tip_to_spec(resolve_tip(value))
    if key == "indenter" and isinstance(value, (Indenter, dict)):
        indenter = resolve_indenter(value)
        if indenter.name in Indenter.choices() and Indenter.from_name(indenter.name) == indenter:
            return indenter.name
        return indenter.to_dict()
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        number = float(value)
        return number if math.isfinite(number) else str(number)
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, ElasticConstants):
        return value.to_dict()
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [plain(v) for v in np.asarray(value, dtype=object).tolist()]
    return repr(value)
