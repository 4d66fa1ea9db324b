"""The rigid cone: self-similar, axisymmetric (Sneddon's problem, Hay et al.'s gamma).

Plane units ``L = h tan(psi)``: ``f0 = r0`` and ``h/L = cot(psi)``. Sneddon without TD:
``P = (2/pi) E* tan(psi) h^2`` and contact radius ``a = (2/pi) h tan(psi)``, i.e.
``P0 = 2/pi^2 = 0.20264`` and ``a0 = 2/pi = 0.63662``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..validation import as_float
from .base import Tip
from .pyramid import SelfSimilarReport

__all__ = ["Cone", "SNEDDON_P0", "SNEDDON_CONTACT_RADIUS", "hay_gamma"]

SNEDDON_P0 = 2.0 / np.pi ** 2
SNEDDON_CONTACT_RADIUS = 2.0 / np.pi


def hay_gamma(half_angle_deg: float, poisson: float) -> float:
    """Hay, Bolshakov and Pharr (1999) correction factor for a rigid cone (their eq.)."""
    cot = 1.0 / np.tan(np.radians(half_angle_deg))
    k = cot * (1.0 - 2.0 * poisson) / (4.0 * (1.0 - poisson))
    return float(np.pi * (np.pi / 4.0 + 0.1548 * k) / (np.pi / 2.0 - 0.8311 * k) ** 2)


@dataclass(frozen=True)
class Cone(SelfSimilarReport, Tip):
    """Rigid cone of half-angle ``half_angle_deg`` (axis to generator), ``f = r cot(psi)``.

    The gradient at the apex is undefined; the collocation points never sit on it for an
    even number of cells (the core's grids), and any unit vector would do there.
    """

    half_angle_deg: float = 70.3
    symmetry_order = 0
    name = "cone"

    def __post_init__(self):
        object.__setattr__(self, "half_angle_deg", as_float(self.half_angle_deg, "half_angle_deg"))
        if not (0.0 < self.half_angle_deg < 90.0):
            raise ValueError(
                f"cone half-angle must be between 0 and 90 degrees, got {self.half_angle_deg}")

    def tan_length(self) -> float:
        return float(np.tan(np.radians(self.half_angle_deg)))

    def _angle_label(self) -> str:
        return f"{self.half_angle_deg:g}"

    def gap(self, x0, y0, h_over_d=1.0):
        return np.hypot(x0, y0)

    def gap_gradient(self, x0, y0, h_over_d=1.0):
        r = np.hypot(x0, y0)
        safe = np.where(r > 0, r, 1.0)
        return np.where(r > 0, x0 / safe, 1.0), np.where(r > 0, y0 / safe, 0.0)

    def overlap_radius(self, h_over_d=1.0):
        return 1.0

    def label(self) -> str:
        return f"cone:{self.half_angle_deg:g}"
