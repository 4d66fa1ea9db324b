"""Materials Project elasticity documents (emmet ``ElasticityDoc``) to ElasticConstants.

The current layout (``mp-api`` / emmet-core) holds ``elastic_tensor.ieee_format`` (GPa,
IEEE axes), ``formula_pretty``, ``material_id`` and ``young_modulus`` in SI units (Pa);
older documents hold ``elasticity.elastic_tensor`` or a bare ``elastic_tensor`` 6x6 list.
A single-entry API response ``{"data": [doc]}`` is unwrapped. The tensor goes through
ElasticConstants, so a tensor in Pa is refused ("looks like Pa"). The tests validate the
shipped fixtures against emmet-core's own ``ElasticityDoc`` model.
"""

from __future__ import annotations

import json
from os import PathLike
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..validation import as_float, check_modulus_GPa, refuse_non_numbers
from .elastic import ElasticConstants

__all__ = ["constants_from_mp_doc", "load_mp_doc", "find_mp_tensor", "MP_TENSOR_PLACES"]

#: Where a tensor is looked for, in order of preference.
MP_TENSOR_PLACES = ("elastic_tensor.ieee_format", "elasticity.elastic_tensor", "elastic_tensor")

# Young's modulus reported by the MP API is in SI units (Pa); above this a number is Pa.
_PA_THRESHOLD = 1e5


def load_mp_doc(doc_or_path: Mapping[str, Any] | str | PathLike) -> Mapping[str, Any]:
    """The document as a mapping: read from a JSON file, or unwrapped from ``{"data": [doc]}``."""
    if isinstance(doc_or_path, (str, PathLike)):
        path = Path(doc_or_path)
        if not path.is_file():
            raise ValueError(f"Materials Project document not found: {path}")
        try:
            doc = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise ValueError(f"{path} is not valid JSON: {exc}") from None
    else:
        doc = doc_or_path
    if not isinstance(doc, Mapping):
        raise ValueError(f"Materials Project document must be a JSON object, got {type(doc)}")
    data = doc.get("data")
    if isinstance(data, list):
        if len(data) != 1:
            raise ValueError(f"API response holds {len(data)} documents; pass exactly one")
        doc = data[0]
        if not isinstance(doc, Mapping):
            raise ValueError("API response 'data' entry is not a JSON object")
    return doc


def _is_matrix_6x6(value: Any) -> bool:
    if isinstance(value, (str, bytes)):
        return False
    try:
        return np.shape(value) == (6, 6)
    except (TypeError, ValueError):  # ragged
        return False


def _matrix(value: Any, place: str) -> np.ndarray:
    """The 6x6 at ``place`` as floats; text or booleans in it are refused, naming it (a
    float conversion would take "100" as 100 and true as 1 GPa)."""
    try:
        refuse_non_numbers(value, "entries")
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"Materials Project document {place!r}: {error}") from None


def find_mp_tensor(doc: Mapping[str, Any]) -> np.ndarray:
    """The 6x6 stiffness (GPa) of a document, from the first of :data:`MP_TENSOR_PLACES`."""
    tensor = doc.get("elastic_tensor")
    if isinstance(tensor, Mapping) and _is_matrix_6x6(tensor.get("ieee_format")):
        return _matrix(tensor["ieee_format"], MP_TENSOR_PLACES[0])
    legacy = doc.get("elasticity")
    if isinstance(legacy, Mapping) and _is_matrix_6x6(legacy.get("elastic_tensor")):
        return _matrix(legacy["elastic_tensor"], MP_TENSOR_PLACES[1])
    if _is_matrix_6x6(tensor):
        return _matrix(tensor, MP_TENSOR_PLACES[2])
    raise ValueError(
        "no 6x6 elastic tensor found in Materials Project document (looked for "
        + ", ".join(repr(place) for place in MP_TENSOR_PLACES) + ")")


def _cross_check_young(doc: Mapping[str, Any], constants: ElasticConstants) -> None:
    elasticity = doc.get("elasticity")
    places = [doc, elasticity if isinstance(elasticity, Mapping) else {}]
    for place in places:
        for key in ("young_modulus", "youngs_modulus"):
            value = place.get(key)
            if value is None:
                continue
            reported = as_float(value, f"document {key!r}")
            # The MP API stores Young's modulus in SI units (Pa); no solid exceeds 1e5 GPa.
            reported_GPa = reported / 1e9 if reported > _PA_THRESHOLD else reported
            check_modulus_GPa(reported_GPa, f"document {key!r}")
            expected = constants.youngs_modulus_vrh
            if abs(reported_GPa - expected) > 0.02 * expected:
                raise ValueError(
                    f"document '{key}' = {reported_GPa:.4g} GPa disagrees with the VRH "
                    f"Young's modulus of its elastic tensor ({expected:.4g} GPa)")


def constants_from_mp_doc(doc_or_path: Mapping[str, Any] | str | PathLike) -> ElasticConstants:
    """ElasticConstants of a Materials Project elasticity document (mapping or JSON path).

    ``name`` is ``formula_pretty`` and ``source`` the ``material_id`` (e.g. ``"mp-30"``).
    A document whose ``young_modulus`` disagrees by more than 2 % with the VRH Young's
    modulus of its tensor is refused (a unit or layout mistake).
    """
    doc = load_mp_doc(doc_or_path)
    voigt = find_mp_tensor(doc)
    material_id = doc.get("material_id")
    source = None if material_id is None else str(material_id)
    constants = ElasticConstants(voigt, name=doc.get("formula_pretty"), source=source)
    _cross_check_young(doc, constants)
    return constants
