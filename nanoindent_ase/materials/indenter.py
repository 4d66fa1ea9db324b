"""Indenter materials and the reduced (contact) modulus.

The reduced modulus combines sample and indenter compliances,

    1/E* = (1 - nu_s^2)/E_s + (1 - nu_i^2)/E_i ,

and for an anisotropic sample the plane-strain modulus E_s/(1-nu_s^2) is
replaced by the Vlassak-Nix indentation modulus M (see ``anisotropic.py``).
All moduli are in GPa.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..validation import check_modulus_GPa, check_poisson
from .moduli import plane_strain_modulus, reduced_modulus_from_plane_strain

__all__ = ["Indenter", "reduced_modulus"]


@dataclass(frozen=True)
class Indenter:
    """Elastic indenter tip material.

    Parameters
    ----------
    name : str
        Label, e.g. ``"diamond"``.
    E_GPa : float
        Young's modulus in GPa, > 0 and at most 2000 GPa (a larger number "looks like
        Pa" and is refused); ``math.inf`` for a rigid tip.
    poisson : float
        Poisson ratio in (-1, 0.5].
    """

    name: str
    E_GPa: float
    poisson: float

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise ValueError(f"indenter name must be a string, got {self.name!r}")
        object.__setattr__(
            self, "E_GPa", check_modulus_GPa(self.E_GPa, "indenter modulus E_GPa",
                                             allow_inf=True))
        object.__setattr__(self, "poisson", check_poisson(self.poisson, "indenter poisson"))

    @classmethod
    def diamond(cls) -> "Indenter":
        """Diamond tip, E = 1141 GPa, nu = 0.07 (Oliver & Pharr, J. Mater. Res. 7, 1564 (1992))."""
        return cls("diamond", 1141.0, 0.07)

    @classmethod
    def paper(cls) -> "Indenter":
        """The seed paper's diamond, E = 1143 GPa, nu = 0.072."""
        return cls("paper", 1143.0, 0.072)

    @classmethod
    def rigid(cls) -> "Indenter":
        """Infinitely stiff tip: E* equals the sample's plane-strain modulus."""
        return cls("rigid", math.inf, 0.0)

    @classmethod
    def sapphire(cls) -> "Indenter":
        """Sapphire (alpha-Al2O3) sphere, E = 400 GPa, nu = 0.23.

        Approximate isotropic values as commonly quoted for alumina/sapphire
        spheres; sapphire itself is anisotropic (E ~ 345-470 GPa by direction).
        """
        return cls("sapphire", 400.0, 0.23)

    @classmethod
    def from_name(cls, name: str) -> "Indenter":
        """Indenter by name: one of ``Indenter.choices()`` (case-insensitive)."""
        key = str(name).strip().lower()
        factories = _FACTORIES
        if key not in factories:
            raise ValueError(
                f"unknown indenter {name!r}; choose one of: {', '.join(sorted(factories))}"
            )
        return getattr(cls, factories[key])()

    @staticmethod
    def choices() -> tuple[str, ...]:
        """Names accepted by :meth:`from_name`."""
        return tuple(sorted(_FACTORIES))

    def to_dict(self) -> dict:
        """``{"name", "E_GPa", "poisson"}``; ``E_GPa`` is the string ``"inf"`` for a rigid
        tip so the dict stays strict JSON."""
        E = "inf" if math.isinf(self.E_GPa) else self.E_GPa
        return {"name": self.name, "E_GPa": E, "poisson": self.poisson}

    @classmethod
    def from_dict(cls, data: dict) -> "Indenter":
        """Inverse of :meth:`to_dict`."""
        missing = {"name", "E_GPa", "poisson"} - set(data)
        if missing:
            raise ValueError(f"indenter dict needs name, E_GPa and poisson "
                             f"(missing {', '.join(sorted(missing))})")
        E = math.inf if data["E_GPa"] in ("inf", "Infinity") else data["E_GPa"]
        return cls(data["name"], E, data["poisson"])

    @property
    def compliance_term(self) -> float:
        """(1 - nu_i^2)/E_i in 1/GPa (zero for a rigid tip)."""
        return 1.0 / plane_strain_modulus(self.E_GPa, self.poisson)

    def reduced_modulus(self, sample_E_GPa: float, sample_poisson: float) -> float:
        """E* from the sample's isotropic E (GPa) and Poisson ratio."""
        E_s = check_modulus_GPa(sample_E_GPa, "sample modulus")
        nu_s = check_poisson(sample_poisson, "sample poisson")
        return self.reduced_modulus_from_plane_strain(plane_strain_modulus(E_s, nu_s))

    def reduced_modulus_from_plane_strain(self, M_GPa: float) -> float:
        """E* from a sample indentation (plane-strain) modulus M in GPa.

        1/E* = 1/M + (1-nu_i^2)/E_i; use the Vlassak-Nix M of an anisotropic
        sample in place of E_s/(1-nu_s^2).
        """
        M = check_modulus_GPa(M_GPa, "sample indentation modulus M")
        return float(reduced_modulus_from_plane_strain(M, self.compliance_term))


_FACTORIES = {
    "diamond": "diamond",
    "paper": "paper",
    "rigid": "rigid",
    "sapphire": "sapphire",
}


def reduced_modulus(E_s: float, nu_s: float, indenter: Indenter | None = None) -> float:
    """Reduced modulus E* (GPa) of a sample (E_s GPa, nu_s) against ``indenter``.

    ``indenter`` defaults to :meth:`Indenter.diamond`.
    """
    tip = Indenter.diamond() if indenter is None else indenter
    return tip.reduced_modulus(E_s, nu_s)
