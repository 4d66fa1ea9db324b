"""Isotropic moduli of a crystal: the one Voigt-Reuss-Hill average and the one ``E/(1-nu^2)``.

Every layer that needs the aggregate moduli of a stiffness matrix (ElasticConstants,
the indentation API, the ASE calculator, screening, fitting) calls these functions, so
the average is computed in one place. They take one Voigt matrix ``(6, 6)`` or a stack
``(..., 6, 6)`` and answer elementwise (arrays for stacks, floats for one matrix).

Formulas (Hill 1952; Voigt order 11, 22, 33, 23, 13, 12, engineering shear strains)::

    K_V = (C11 + C22 + C33 + 2 (C12 + C23 + C13)) / 9
    G_V = (C11 + C22 + C33 - (C12 + C23 + C13) + 3 (C44 + C55 + C66)) / 15
    1/K_R = S11 + S22 + S33 + 2 (S12 + S23 + S13)
    15/G_R = 4 (S11 + S22 + S33) - 4 (S12 + S23 + S13) + 3 (S44 + S55 + S66)
    K = (K_V + K_R)/2,  G = (G_V + G_R)/2,  E = 9 K G / (3 K + G),  nu = (3K - 2G)/(2(3K + G))
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["VRH", "vrh", "plane_strain_modulus", "youngs_and_poisson",
           "reduced_modulus_from_plane_strain", "sample_modulus_from_reduced"]


@dataclass(frozen=True)
class VRH:
    """Voigt, Reuss and Hill bulk and shear moduli with the Hill E and nu (GPa).

    Fields are floats for one matrix and arrays for a stack.
    """

    bulk_voigt: Any
    bulk_reuss: Any
    shear_voigt: Any
    shear_reuss: Any

    @property
    def bulk(self) -> Any:
        """Hill bulk modulus K, GPa."""
        return 0.5 * (self.bulk_voigt + self.bulk_reuss)

    @property
    def shear(self) -> Any:
        """Hill shear modulus G, GPa."""
        return 0.5 * (self.shear_voigt + self.shear_reuss)

    @property
    def youngs(self) -> Any:
        """Young's modulus of the Hill aggregate, GPa."""
        return youngs_and_poisson(self.bulk, self.shear)[0]

    @property
    def poisson(self) -> Any:
        """Poisson ratio of the Hill aggregate."""
        return youngs_and_poisson(self.bulk, self.shear)[1]

    @property
    def plane_strain(self) -> Any:
        """``E/(1 - nu^2)`` of the Hill aggregate, GPa."""
        return plane_strain_modulus(self.youngs, self.poisson)

    def to_dict(self) -> dict[str, Any]:
        """The four bounds and the Hill values as plain floats (or lists for a stack)."""
        def plain(value: Any) -> Any:
            array = np.asarray(value, dtype=float)
            return float(array) if array.ndim == 0 else array.tolist()
        return {"bulk_voigt": plain(self.bulk_voigt), "bulk_reuss": plain(self.bulk_reuss),
                "shear_voigt": plain(self.shear_voigt), "shear_reuss": plain(self.shear_reuss),
                "bulk": plain(self.bulk), "shear": plain(self.shear),
                "youngs": plain(self.youngs), "poisson": plain(self.poisson)}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "VRH":
        """Inverse of :meth:`to_dict` (the derived values are recomputed)."""
        return cls(*(np.asarray(data[key], dtype=float)[()] for key in
                     ("bulk_voigt", "bulk_reuss", "shear_voigt", "shear_reuss")))


def _scalar_or_array(value: np.ndarray) -> Any:
    return float(value) if value.ndim == 0 else value


def vrh(voigt_GPa: Any) -> VRH:
    """Voigt-Reuss-Hill moduli of one stiffness matrix ``(6, 6)`` or a stack ``(..., 6, 6)``.

    The compliance is the inverse of the stiffness, symmetrised (as ElasticConstants
    stores it). No validation: give matrices already checked (ElasticConstants does).
    """
    C = np.asarray(voigt_GPa, dtype=float)
    if C.shape[-2:] != (6, 6):
        raise ValueError(f"vrh needs Voigt matrices of shape (..., 6, 6), got {C.shape}")
    S = np.linalg.inv(C)
    S = 0.5 * (S + np.swapaxes(S, -1, -2))

    def parts(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        normal = A[..., 0, 0] + A[..., 1, 1] + A[..., 2, 2]
        off = A[..., 0, 1] + A[..., 1, 2] + A[..., 0, 2]
        shear = A[..., 3, 3] + A[..., 4, 4] + A[..., 5, 5]
        return normal, off, shear

    cn, co, cs = parts(C)
    sn, so, ss = parts(S)
    return VRH(
        bulk_voigt=_scalar_or_array((cn + 2.0 * co) / 9.0),
        bulk_reuss=_scalar_or_array(1.0 / (sn + 2.0 * so)),
        shear_voigt=_scalar_or_array((cn - co + 3.0 * cs) / 15.0),
        shear_reuss=_scalar_or_array(15.0 / (4.0 * (sn - so) + 3.0 * ss)),
    )


def youngs_and_poisson(bulk_GPa: Any, shear_GPa: Any) -> tuple[Any, Any]:
    """Isotropic ``E = 9KG/(3K + G)`` (GPa) and ``nu = (3K - 2G)/(2(3K + G))``."""
    K, G = bulk_GPa, shear_GPa
    return 9.0 * K * G / (3.0 * K + G), (3.0 * K - 2.0 * G) / (2.0 * (3.0 * K + G))


def plane_strain_modulus(E_GPa: Any, poisson: Any) -> Any:
    """The plane-strain (indentation) modulus ``E/(1 - nu^2)`` of an isotropic solid, GPa.

    Elementwise over arrays. For an anisotropic sample the Vlassak-Nix indentation
    modulus takes its place (:func:`nanoindent_ase.materials.indentation_modulus`).
    """
    return E_GPa / (1.0 - poisson * poisson)


def reduced_modulus_from_plane_strain(M_GPa: Any, indenter_compliance_per_GPa: Any) -> Any:
    """``E* = 1/(1/M + (1 - nu_i^2)/E_i)``: the sample's ``M`` in series with the tip.

    ``indenter_compliance_per_GPa`` is ``(1 - nu_i^2)/E_i`` (0 for a rigid tip), i.e.
    ``Indenter.compliance_term``. Elementwise over arrays.
    """
    return 1.0 / (1.0 / M_GPa + indenter_compliance_per_GPa)


def sample_modulus_from_reduced(reduced_modulus_GPa: Any, poisson: Any,
                                indenter_compliance_per_GPa: Any) -> Any:
    """The sample's Young's modulus from a reduced modulus: the inverse of
    ``1/E* = (1 - nu^2)/E + (1 - nu_i^2)/E_i`` (Oliver-Pharr, modulus fits).

    ``indenter_compliance_per_GPa`` is ``Indenter.compliance_term``. Elementwise; ``inf``
    where ``E*`` reaches the indenter's own plane-strain modulus (no finite sample).
    """
    reduced = np.asarray(reduced_modulus_GPa, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        sample_compliance = 1.0 / reduced - indenter_compliance_per_GPa
        M = np.where(sample_compliance > 0, 1.0 / sample_compliance, np.inf)
    E = M * (1.0 - np.asarray(poisson, dtype=float) ** 2)
    return float(E) if np.ndim(E) == 0 else E
