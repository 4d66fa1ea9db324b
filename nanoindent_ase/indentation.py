"""From a crystal to its indentation: the public physical API in nm, mN and GPa.

This module joins the materials layer (elastic constants, indenter, anisotropic
indentation modulus) to the model layer (load curves, stiffness, bias). The TD term uses
the isotropic (Voigt-Reuss-Hill) Poisson ratio of the crystal even when the reduced
modulus comes from the anisotropic indentation modulus: the refined model of the paper is
isotropic, and only the leading normal term is corrected for anisotropy.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

from .materials import Indenter, plane_strain_modulus, resolve_material
from .model import LoadCurve, ModelValidityWarning, load_curve_from_modulus
from .tips import BluntedBerkovich, Tip
from .validation import check_length_nm, check_lengths_nm, check_vector3

__all__ = ["resolve_material", "resolve_indenter", "SampleModuli", "sample_moduli", "load_curve"]

#: Above this E_s/E_i the indenter's own tangential displacements are no longer negligible.
RIGID_TIP_RATIO = 0.25


def resolve_indenter(indenter: Any) -> Indenter:
    """An :class:`Indenter` from None (diamond), an Indenter, a preset name or its dict."""
    if indenter is None:
        return Indenter.diamond()
    if isinstance(indenter, Indenter):
        return indenter
    if isinstance(indenter, str):
        return Indenter.from_name(indenter)
    if isinstance(indenter, dict):
        return Indenter.from_dict(indenter)
    raise ValueError(f"indenter must be an Indenter or a preset name, got {indenter!r}")


@dataclass(frozen=True)
class SampleModuli:
    """The moduli of a sample under an indenter, in GPa.

    ``indentation_modulus_GPa`` is Vlassak-Nix's M for ``surface_normal`` when one is given
    (else the isotropic ``E/(1 - nu^2)``); ``reduced_modulus_GPa`` includes the tip.
    """

    name: str | None
    E_GPa: float
    poisson: float
    indentation_modulus_GPa: float
    reduced_modulus_GPa: float
    surface_normal: tuple | None
    zener_ratio: float | None
    indenter: str

    def to_dict(self) -> dict:
        """Plain JSON types."""
        return {
            "name": self.name, "E_GPa": self.E_GPa, "poisson": self.poisson,
            "indentation_modulus_GPa": self.indentation_modulus_GPa,
            "reduced_modulus_GPa": self.reduced_modulus_GPa,
            "surface_normal": None if self.surface_normal is None else list(self.surface_normal),
            "zener_ratio": self.zener_ratio, "indenter": self.indenter,
        }


    @classmethod
    def from_dict(cls, data: dict) -> "SampleModuli":
        """Inverse of :meth:`to_dict`."""
        normal = data.get("surface_normal")
        return cls(data.get("name"), float(data["E_GPa"]), float(data["poisson"]),
                   float(data["indentation_modulus_GPa"]), float(data["reduced_modulus_GPa"]),
                   None if normal is None else tuple(float(c) for c in normal),
                   data.get("zener_ratio"), data["indenter"])


def sample_moduli(material: Any, *, indenter: Any = None,
                  surface_normal: Any = None) -> SampleModuli:
    """VRH E and nu, the indentation modulus and the reduced modulus of a sample.

    ``material``: anything :func:`resolve_material` takes. ``surface_normal``: the
    Vlassak-Nix indentation modulus of that surface; None uses the isotropic VRH
    ``E/(1 - nu^2)``.
    """
    constants = resolve_material(material)
    tip = resolve_indenter(indenter)
    bounds = constants.vrh
    E, nu = float(bounds.youngs), float(bounds.poisson)
    if surface_normal is None:
        M = plane_strain_modulus(E, nu)
        normal = None
    else:
        normal = tuple(float(c) for c in check_vector3(surface_normal, "surface_normal"))
        M = constants.indentation_modulus(normal)
    reduced = tip.reduced_modulus_from_plane_strain(M)
    return SampleModuli(constants.name, float(E), float(nu), float(M), float(reduced), normal,
                        constants.zener_ratio, tip.name)


def load_curve(
    material: Any,
    *,
    bluntness_nm: float | None,
    depth_nm: Any,
    indenter: Any = None,
    tangential: bool = True,
    method: str = "auto",
    tip: Tip | None = None,
    tol: float = 1e-4,
    n_points: int = 50,
    surface_normal: Any = None,
    progress: bool = False,
) -> LoadCurve:
    """Elastic loading curve of a crystal under a blunted Berkovich (or other) tip.

    Parameters
    ----------
    material : str, ElasticConstants, ElasticTensor, Structure, Atoms or MP document
        The sample (names are looked up in ``data/materials.json``, e.g. ``"LiF"``,
        ``"LiF-paper"``).
    bluntness_nm : float
        Tip bluntness ``d`` in nm.
    depth_nm : float or array
        Maximum depth in nm (then ``n_points`` depths) or the depths themselves.
    indenter : Indenter or str, optional
        Default diamond (1141 GPa, 0.07); ``"paper"`` is the paper's 1143 GPa / 0.072.
    tangential : bool
        Refined model with tangential displacements (True) or without.
    method : {"auto", "table", "formula", "bem", "paper"}
        How P0 is computed; "auto" picks the cheapest that meets ``tol``.
    surface_normal : 3-vector, optional
        Use the anisotropic indentation modulus for this surface; default the isotropic
        VRH ``E/(1 - nu^2)``.

    Returns
    -------
    LoadCurve
        ``depth_nm``, ``load_mN``, ``stiffness_mN_per_nm``, the method and error estimate.
    """
    _reject_unit_confusion(bluntness_nm, depth_nm)
    moduli = sample_moduli(material, indenter=indenter, surface_normal=surface_normal)
    tip_obj = resolve_indenter(indenter)
    if math.isfinite(tip_obj.E_GPa) and moduli.E_GPa / tip_obj.E_GPa > RIGID_TIP_RATIO:
        warnings.warn(
            f"E_s/E_i = {moduli.E_GPa / tip_obj.E_GPa:.2f} is not small: the model neglects "
            "the indenter's own tangential displacements", ModelValidityWarning, stacklevel=2)
    return load_curve_from_modulus(
        moduli.reduced_modulus_GPa, moduli.poisson, bluntness_nm=bluntness_nm,
        depth_nm=depth_nm, tip=tip or BluntedBerkovich(), tangential=tangential, method=method,
        tol=tol, n_points=n_points, material=moduli.name, indenter=moduli.indenter,
        progress=progress,
    )


def _reject_unit_confusion(bluntness_nm: Any, depth_nm: Any) -> None:
    """Catch lengths given in metres where nm are expected, and strings for numbers."""
    check_length_nm(bluntness_nm, "bluntness_nm", allow_none=True)
    check_lengths_nm(depth_nm, "depth_nm", allow_zero=True)
