"""Linear elastic constants of crystals, in GPa.

`ElasticConstants` is an immutable holder of a 6x6 Voigt stiffness matrix with
constructors from the usual sources (cubic constants, isotropic E and nu,
pymatgen, Materials Project documents, ASE atoms with a calculator, the shipped
database) and the derived quantities needed by indentation models.

Conventions
-----------
* Voigt order 11, 22, 33, 23, 13, 12; engineering shear strains, so the
  elastic energy density is ``0.5 * e @ C @ e``.
* All moduli in the public API are in GPa; compliances in 1/GPa.
  Beware pymatgen's ``ElasticTensor.y_mod``, which is in Pa. An entry above
  ``validation.MAX_MODULUS_GPA`` (2000 GPa) is refused as "looks like Pa".
* The aggregate moduli come from :func:`nanoindent_ase.materials.moduli.vrh`, the
  one Voigt-Reuss-Hill implementation of the package.
"""

from __future__ import annotations

from dataclasses import dataclass
from os import PathLike
from typing import Any, Mapping

import numpy as np

from ..validation import MAX_MODULUS_GPA, as_float, check_modulus_GPa, check_poisson
from .moduli import VRH, plane_strain_modulus, vrh
from .voigt import _STRUCTURE_RTOL, _validated_voigt, tensor_to_voigt, voigt_to_tensor

__all__ = ["ElasticConstants", "voigt_to_tensor", "tensor_to_voigt"]


def _read_only(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


# Where C11, C12 and C44 sit in a cubic Voigt matrix (0/1 masks): C11 * _C11_PLACES + ...
# is the cubic matrix, entry by entry exactly.
_C11_PLACES = _read_only(np.diag([1.0, 1.0, 1.0, 0.0, 0.0, 0.0]))
_C12_PLACES = _read_only(np.pad(1.0 - np.eye(3), ((0, 3), (0, 3))))
_C44_PLACES = _read_only(np.diag([0.0, 0.0, 0.0, 1.0, 1.0, 1.0]))


@dataclass(frozen=True, eq=False)
class ElasticConstants:
    """Elastic stiffness of a crystal as an immutable 6x6 Voigt matrix in GPa.

    Parameters
    ----------
    voigt_GPa : array_like, shape (6, 6)
        Stiffness in Voigt notation (order 11, 22, 33, 23, 13, 12), GPa.
        Stored as a read-only float array; must be symmetric, finite and
        positive definite.
    name : str, optional
        Human-readable label, e.g. ``"Cu"``.
    source : str, optional
        Where the numbers come from (citation, Materials Project id, ...).

    Raises
    ------
    ValueError
        If the matrix is malformed or mechanically unstable.
    """

    voigt_GPa: np.ndarray
    name: str | None = None
    source: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "voigt_GPa", _validated_voigt(self.voigt_GPa))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ElasticConstants):
            return NotImplemented
        return (
            np.array_equal(self.voigt_GPa, other.voigt_GPa)
            and self.name == other.name
            and self.source == other.source
        )

    def __hash__(self) -> int:
        return hash((self.voigt_GPa.tobytes(), self.name, self.source))

    def __repr__(self) -> str:
        label = self.name or "unnamed"
        return (
            f"ElasticConstants({label!r}, C11={self.voigt_GPa[0, 0]:.4g}, "
            f"C12={self.voigt_GPa[0, 1]:.4g}, C44={self.voigt_GPa[3, 3]:.4g} GPa)"
        )

    # ------------------------------------------------------------------ constructors
    @classmethod
    def cubic(
        cls,
        C11: float,
        C12: float,
        C44: float,
        *,
        name: str | None = None,
        source: str | None = None,
    ) -> "ElasticConstants":
        """Cubic crystal from its three independent constants (GPa, crystal axes)."""
        C11 = check_modulus_GPa(C11, "C11")
        C44 = check_modulus_GPa(C44, "C44")
        C12 = as_float(C12, "C12")
        if abs(C12) > MAX_MODULUS_GPA:
            check_modulus_GPa(abs(C12), "C12")
        # Born stability of a cubic crystal, checked here for a specific message.
        if not (C11 - C12 > 0.0 and C11 + 2.0 * C12 > 0.0):
            raise ValueError(
                "cubic constants violate Born stability (C11 - C12 > 0 and "
                f"C11 + 2 C12 > 0 are required), got C11={C11}, C12={C12} GPa: "
                "mechanically unstable"
            )
        voigt = np.zeros((6, 6))
        voigt[:3, :3] = C12
        voigt[np.arange(3), np.arange(3)] = C11
        voigt[np.arange(3, 6), np.arange(3, 6)] = C44
        return cls(voigt, name=name, source=source)

    @classmethod
    def isotropic(
        cls,
        E: float,
        nu: float,
        *,
        name: str | None = None,
        source: str | None = None,
    ) -> "ElasticConstants":
        """Isotropic solid from Young's modulus ``E`` (GPa) and Poisson ratio ``nu``."""
        E = check_modulus_GPa(E, "Young's modulus E")
        # nu = 0.5 (incompressible) has an infinite Lame constant: no finite stiffness.
        nu = check_poisson(nu, "poisson ratio", allow_half=False)
        lame_lambda = E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
        shear = E / (2.0 * (1.0 + nu))
        return cls.cubic(lame_lambda + 2.0 * shear, lame_lambda, shear, name=name, source=source)

    @classmethod
    def from_voigt(
        cls, C: Any, *, name: str | None = None, source: str | None = None
    ) -> "ElasticConstants":
        """From any 6x6 Voigt stiffness matrix in GPa."""
        return cls(C, name=name, source=source)

    @classmethod
    def from_pymatgen(
        cls, elastic_tensor: Any, *, name: str | None = None, source: str | None = None
    ) -> "ElasticConstants":
        """From a pymatgen ``ElasticTensor`` (whose values are in GPa; a tensor in Pa is
        refused as "looks like Pa")."""
        voigt = getattr(elastic_tensor, "voigt", None)
        if voigt is None:
            raise ValueError(
                "from_pymatgen expects a pymatgen ElasticTensor, got "
                f"{type(elastic_tensor).__name__}"
            )
        return cls(np.asarray(voigt, dtype=float), name=name, source=source)

    @classmethod
    def from_mp_doc(cls, doc_or_path: Mapping[str, Any] | str | PathLike) -> "ElasticConstants":
        """From a Materials Project elasticity document (dict or JSON file path).

        Reads, in order of preference, ``elastic_tensor.ieee_format`` (current
        MP API, GPa), a legacy ``elasticity.elastic_tensor`` 6x6 list, or a bare
        ``elastic_tensor`` 6x6 list. A single-entry ``{"data": [doc]}`` API
        response is unwrapped. If the document carries ``young_modulus`` or
        ``youngs_modulus`` it is used as a cross-check against the VRH Young's
        modulus of the tensor: values above 1e5 are taken to be in Pa (as in the
        MP API, "SI units"), otherwise GPa.

        Raises
        ------
        ValueError
            If no tensor is found, or the cross-check fails by more than 2 %.
        """
        from .mp import constants_from_mp_doc

        return constants_from_mp_doc(doc_or_path)

    @classmethod
    def from_atoms(cls, atoms: Any, *, strain: float = 1e-3) -> "ElasticConstants":
        """Finite-strain elastic constants of ASE ``Atoms`` from their own calculator.

        The atoms' calculator must implement ``"stress"``: the tensor is obtained by
        central finite differences of the stress with ``ase.stress.get_elasticity_tensor``
        (deformation ``strain``) on a copy of the atoms; ASE returns eV/Å^3, converted
        here to GPa. The cell should be relaxed (zero stress): residual stress biases the
        result. Internal relaxations are not performed (clamped-ion constants), which is
        exact for monatomic Bravais lattices such as fcc/bcc metals.

        There is no silent database fallback: without a stress calculator this raises.
        :func:`nanoindent_ase.materials.resolve_material` takes atoms too, and looks the
        formula up in the shipped database (recording it in ``source``) when they carry
        no elastic data.

        Raises
        ------
        ValueError
            If the strain is not in (0, 0.05], the cell is not fully periodic, or the
            atoms have no calculator with ``stress``.
        """
        from .strain import finite_strain_constants

        return finite_strain_constants(atoms, strain=strain)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "ElasticConstants":
        """Inverse of :meth:`to_dict`."""
        if "voigt_GPa" not in data:
            raise ValueError("dict has no 'voigt_GPa' entry; not an ElasticConstants dict")
        return cls(data["voigt_GPa"], name=data.get("name"), source=data.get("source"))

    # ------------------------------------------------------------------ conversions
    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable representation (plain lists and strings)."""
        return {
            "voigt_GPa": self.voigt_GPa.tolist(),
            "name": self.name,
            "source": self.source,
        }

    def to_pymatgen(self) -> Any:
        """The same stiffness as a pymatgen ``ElasticTensor`` (GPa)."""
        from pymatgen.analysis.elasticity import ElasticTensor

        return ElasticTensor.from_voigt(np.array(self.voigt_GPa))

    @property
    def tensor_GPa(self) -> np.ndarray:
        """Full 3x3x3x3 stiffness tensor C_ijkl in GPa (a new array)."""
        return voigt_to_tensor(self.voigt_GPa)

    def rotated(self, rotation: Any) -> "ElasticConstants":
        """Stiffness expressed in a rotated frame, C'_ijkl = R_ia R_jb R_kc R_ld C_abcd.

        Parameters
        ----------
        rotation : array_like, shape (3, 3)
            Proper or improper orthogonal matrix.
        """
        rotation = np.asarray(rotation, dtype=float)
        if rotation.shape != (3, 3) or not np.allclose(
            rotation @ rotation.T, np.eye(3), atol=1e-10
        ):
            raise ValueError("rotation must be an orthogonal 3x3 matrix")
        tensor = np.einsum(
            "ia,jb,kc,ld,abcd->ijkl", rotation, rotation, rotation, rotation, self.tensor_GPa
        )
        return ElasticConstants(tensor_to_voigt(tensor), name=self.name, source=self.source)

    # ------------------------------------------------------------------ derived moduli
    @property
    def compliance(self) -> np.ndarray:
        """Voigt compliance S = C^-1 in 1/GPa (read-only)."""
        compliance = np.linalg.inv(self.voigt_GPa)
        compliance = 0.5 * (compliance + compliance.T)
        compliance.setflags(write=False)
        return compliance

    @property
    def vrh(self) -> VRH:
        """Voigt, Reuss and Hill moduli (:func:`nanoindent_ase.materials.moduli.vrh`)."""
        return vrh(self.voigt_GPa)

    @property
    def bulk_modulus_voigt(self) -> float:
        """Voigt bulk modulus, GPa."""
        return float(self.vrh.bulk_voigt)

    @property
    def bulk_modulus_reuss(self) -> float:
        """Reuss bulk modulus, GPa."""
        return float(self.vrh.bulk_reuss)

    @property
    def shear_modulus_voigt(self) -> float:
        """Voigt shear modulus, GPa."""
        return float(self.vrh.shear_voigt)

    @property
    def shear_modulus_reuss(self) -> float:
        """Reuss shear modulus, GPa."""
        return float(self.vrh.shear_reuss)

    @property
    def bulk_modulus_vrh(self) -> float:
        """Voigt-Reuss-Hill bulk modulus, GPa."""
        return float(self.vrh.bulk)

    @property
    def shear_modulus_vrh(self) -> float:
        """Voigt-Reuss-Hill shear modulus, GPa."""
        return float(self.vrh.shear)

    @property
    def youngs_modulus_vrh(self) -> float:
        """Young's modulus of the VRH aggregate, E = 9KG/(3K+G), GPa."""
        return float(self.vrh.youngs)

    @property
    def poisson_vrh(self) -> float:
        """Poisson ratio of the VRH aggregate, (3K-2G)/(2(3K+G))."""
        return float(self.vrh.poisson)

    @property
    def plane_strain_modulus(self) -> float:
        """E/(1-nu^2) of the VRH aggregate, GPa (isotropic stand-in for M)."""
        values = self.vrh
        return float(plane_strain_modulus(values.youngs, values.poisson))

    @property
    def is_cubic(self) -> bool:
        """True if the matrix has cubic form in its current (crystal) axes.

        Isotropic matrices are cubic too. A cubic crystal given in rotated axes
        is not recognised (this is a check of form, not of symmetry group).
        """
        C = self.voigt_GPa
        tol = _STRUCTURE_RTOL * float(np.abs(C).max())
        template = C[0, 0] * _C11_PLACES + C[0, 1] * _C12_PLACES + C[3, 3] * _C44_PLACES
        return bool(np.abs(C - template).max() <= tol)

    def is_isotropic(self, tol: float = 1e-8) -> bool:
        """True if C equals its isotropic (Voigt) projection to relative ``tol``.

        The test uses the Frobenius norm of the full 3x3x3x3 tensor, so it is
        independent of the frame the matrix is written in.
        """
        tensor = self.tensor_GPa
        K, G = self.bulk_modulus_voigt, self.shear_modulus_voigt
        delta = np.eye(3)
        isotropic = (K - 2.0 * G / 3.0) * np.einsum("ij,kl->ijkl", delta, delta) + G * (
            np.einsum("ik,jl->ijkl", delta, delta) + np.einsum("il,jk->ijkl", delta, delta)
        )
        return bool(np.linalg.norm(tensor - isotropic) <= tol * np.linalg.norm(tensor))

    @property
    def zener_ratio(self) -> float | None:
        """Zener anisotropy ratio 2 C44/(C11 - C12) for cubic form, else None.

        Returns None (rather than raising) for non-cubic matrices so batch
        screening over mixed crystal systems does not need try/except.
        """
        if not self.is_cubic:
            return None
        C = self.voigt_GPa
        return float(2.0 * C[3, 3] / (C[0, 0] - C[0, 1]))

    def indentation_modulus(self, normal: Any = (0.0, 0.0, 1.0), **kwargs: Any) -> float:
        """Vlassak-Nix indentation modulus M for the surface with this normal, GPa.

        See :func:`nanoindent_ase.materials.anisotropic.indentation_modulus`.
        """
        from .anisotropic import indentation_modulus

        return indentation_modulus(self, normal, **kwargs)

