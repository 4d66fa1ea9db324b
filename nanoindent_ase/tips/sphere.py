"""The spherical tip with its exact cap ``f = R - sqrt(R^2 - r^2)`` (not the paraboloid).

``h_over_d`` is the depth over the radius, ``delta = h/R``. Plane units as for the
paraboloid, ``L = sqrt(2 h R)``, so that the two tips share ``P0`` (Hertz, 0.30011) as
``h/R -> 0``:

    f0 = f/h = (1 - sqrt(1 - 2 delta r0^2)) / delta,   h/L = sqrt(delta/2).

Beyond the equator (``r = R``, ``r0 = 1/sqrt(2 delta)``) a sphere is vertical and has no
gap as a function of the projection; the tip is continued there by a steep wall (slope
``WALL_SLOPE``) so that arrays stay finite, and the slope of the cap in the TD coupling is
capped at the same value. Both matter only when the contact nears ``r = R``, which
:meth:`Sphere.validity_warning` reports.

For the frictionless problem without TD the exact-sphere solution is known in closed form
(Segedin 1957; Johnson, Contact Mechanics, 5.2): with ``a`` the contact radius,
``h = (a/2) ln((R+a)/(R-a))`` and ``P = (E*/2) ((a^2 + R^2) ln((R+a)/(R-a)) - 2 a R)``;
see :func:`segedin_sphere`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.optimize

from ..validation import check_length_nm
from .base import Tip, as_ratio, half_root

__all__ = ["Sphere", "segedin_sphere", "WALL_SLOPE"]

#: Slope ``df/dr`` of the wall beyond the equator and the cap on the TD coupling.
WALL_SLOPE = 20.0
#: Warn when the contact may reach this fraction of R.
_WARN_CONTACT_OVER_R = 0.6


def segedin_sphere(h_over_R: float) -> tuple[float, float]:
    """``(P0, a0)`` of the exact sphere without TD in the plane units ``L = sqrt(2 h R)``.

    ``P = h L P0 / lambda`` with ``lambda = 1/(pi E*)``, so ``P0 = P / (pi E* h L)``.
    """
    if not (0.0 < h_over_R < 1.0):
        raise ValueError(f"h/R must be in (0, 1) for the closed form, got {h_over_R}")

    def depth(a):  # in units of R
        return 0.5 * a * np.log((1 + a) / (1 - a)) - h_over_R

    a = scipy.optimize.brentq(depth, 1e-12, 1 - 1e-15, xtol=1e-15)
    load = 0.5 * ((a * a + 1) * np.log((1 + a) / (1 - a)) - 2 * a)  # P / (E* R^2)
    length = np.sqrt(2 * h_over_R)  # L / R
    return float(load / (np.pi * h_over_R * length)), float(a / length)


@dataclass(frozen=True)
class Sphere(Tip):
    """Spherical tip of radius ``radius_nm`` (exact cap; ``h_over_d`` is ``h/R``).

    Parameters
    ----------
    radius_nm : float, optional
        Tip radius, needed only for physical load curves.
    """

    radius_nm: float | None = None
    symmetry_order = 0
    name = "sphere"
    hertzian_loading = True
    hertzian_throughout = True
    #: The exact cap departs from the paraboloid by O(h/R): f0 changes with depth.
    gap_depends_on_depth = True

    def __post_init__(self):
        object.__setattr__(self, "radius_nm",
                           check_length_nm(self.radius_nm, "radius_nm", allow_none=True))

    def characteristic_length_nm(self, bluntness_nm):
        return self.radius_nm if self.radius_nm is not None else bluntness_nm

    @staticmethod
    def _slope_limit_radius() -> float:
        """``r/R`` where the cap's slope ``r/sqrt(R^2 - r^2)`` reaches ``WALL_SLOPE``."""
        return WALL_SLOPE / np.sqrt(1.0 + WALL_SLOPE ** 2)

    def gap(self, x0, y0, h_over_d):
        delta = float(h_over_d)
        rho = np.hypot(x0, y0) * np.sqrt(2.0 * delta)  # r / R
        inside = np.minimum(rho, 1.0)
        cap = inside * inside / (1.0 + np.sqrt(1.0 - inside * inside))  # 1 - sqrt(1 - rho^2)
        f_over_R = np.where(rho <= 1.0, cap, 1.0 + WALL_SLOPE * (rho - 1.0))
        return f_over_R / delta

    def gap_gradient(self, x0, y0, h_over_d):
        delta = float(h_over_d)
        r0 = np.hypot(x0, y0)
        rho = r0 * np.sqrt(2.0 * delta)
        limit = self._slope_limit_radius()
        inside = np.minimum(rho, limit)
        slope = np.where(rho < limit, inside / np.sqrt(1.0 - inside * inside), WALL_SLOPE)
        # d f0 / d r0 = (L/h) df/dr = sqrt(2/delta) df/dr
        radial = np.sqrt(2.0 / delta) * slope
        safe = np.where(r0 > 0, r0, 1.0)
        return radial * x0 / safe, radial * y0 / safe

    length_exponent = 0.5  # L = sqrt(2 h d)

    def depth_over_length(self, h_over_d):
        return as_ratio(half_root(h_over_d))

    def overlap_radius(self, h_over_d):
        delta = float(h_over_d)
        if delta >= 1.0:
            return float(1.0 / np.sqrt(2.0 * delta))  # the equator
        return float(np.sqrt(1.0 - delta / 2.0))  # r^2 = 2 h R - h^2

    def depth_limit_error(self, h_over_d):
        if h_over_d >= 1.0:
            return (
                f"h/R = {h_over_d:.3g} >= 1: a sphere pushed deeper than its radius has no "
                "contact a half-space model can describe (the tip is vertical at r = R); "
                "use a deeper-reaching tip model or a smaller depth")
        return None

    def validity_warning(self, h_over_d):
        # Hertz: a^2 ~ h R, so a/R ~ sqrt(h/R); the overlap is sqrt(2 h/R - (h/R)^2).
        if np.sqrt(h_over_d) > _WARN_CONTACT_OVER_R:
            return (
                f"h/R = {h_over_d:.3g}: the contact approaches the sphere's equator r = R "
                f"(a/R ~ {min(np.sqrt(h_over_d), 1.0):.2f}), where the tip turns vertical; "
                "the half-space model and the linearised TD coupling lose accuracy"
            )
        return None

    def label(self) -> str:
        return "sphere" if self.radius_nm is None else f"sphere:{self.radius_nm:g}"
