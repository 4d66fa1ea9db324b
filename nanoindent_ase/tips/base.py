"""The interface every tip offers to the BEM core.

The core solves eq. 15 on a dimensionless plane: lengths in the plane are in units of the
tip's length scale ``L`` (``sqrt(2 h d)`` for the blunted Berkovich of Appendix B) and
heights in units of the depth ``h``. A tip supplies, on that plane,

- the gap before deformation ``f0 = f/h`` (the right-hand side of eq. 15 is ``1 - f0``);
- its gradient ``grad0 f0``, which multiplies the tangential displacement in the TD term
  (Appendix A: ``f(M + u) ~ f(M) + grad f(M) . u``);
- the ratio ``h / L``, which converts ``grad0 f0`` to the physical slope ``grad f`` and the
  dimensionless tangential displacement to ``u / L``.

With ``eps = (1 - 2 nu)/(2 (1 - nu))`` the TD coupling vector at a collocation point is
``t(M) = eps (h/L) grad0 f0(M)``; for the paper's tip this is ``sqrt(2 h/d) eps M0 / s(M)``,
the ``c(M) M0`` of eq. 15. The core never sees anything but these arrays.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np

from ..validation import as_float

__all__ = ["Tip", "check_h_over_d", "as_ratio", "half_root"]


#: Deepest h/d (depth over the tip's length parameter) a solve accepts: far beyond every
#: tip's own validity (the exact blunted Berkovich is within 0.03 % of the ideal pyramid at
#: h/d = 20), and where the TD coupling c ~ sqrt(2 h/d) would defeat the solver.
MAX_DEPTH_OVER_LENGTH = 1e4


def check_h_over_d(h_over_d: Any) -> float:
    """Validate a dimensionless depth ``h/d``: a positive, finite number (not a string)."""
    value = as_float(h_over_d, "h_over_d", finite=False)
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"h_over_d must be positive and finite, got {h_over_d!r}")
    return value


def half_root(h_over_d: Any) -> np.ndarray:
    """``sqrt(h_over_d / 2)`` elementwise (``h / L`` for ``L = sqrt(2 h d)``), one array."""
    ratio = np.divide(h_over_d, 2.0, dtype=float)
    return np.sqrt(ratio, out=ratio) if ratio.ndim else np.sqrt(ratio)


def as_ratio(values: Any) -> Any:
    """``values`` as a float when a scalar was given, else as a float array.

    The tips' elementwise methods (``depth_over_length``) take one ``h/d`` or an array of
    them and answer in kind.
    """
    array = np.asarray(values, dtype=float)
    return float(array) if array.ndim == 0 else array


class Tip(ABC):
    """A rigid indenter seen from the dimensionless plane of eq. 15.

    Subclasses are small immutable dataclasses. ``h_over_d`` is the depth over the tip's
    own length parameter (the bluntness ``d`` of a blunted tip, the radius of a sphere or
    paraboloid); self-similar tips ignore it.
    """

    #: Rotational symmetry order of the tip about its axis (3 for Berkovich); for tests.
    symmetry_order: int = 0
    #: Short name used by the CLI and in results.
    name: str = "tip"

    @abstractmethod
    def gap(self, x0: np.ndarray, y0: np.ndarray, h_over_d: float) -> np.ndarray:
        """Gap before deformation over the depth, ``f0 = f/h``, at dimensionless ``(x0, y0)``."""

    @abstractmethod
    def gap_gradient(self, x0, y0, h_over_d: float) -> tuple[np.ndarray, np.ndarray]:
        """``grad0 f0`` with respect to the dimensionless coordinates (the TD coupling)."""

    def gap_and_gradient(self, x0, y0, h_over_d: float):
        """``(f0, (df0/dx0, df0/dy0))`` together; tips override it where the two share
        expensive terms (the solver needs both on every grid)."""
        return self.gap(x0, y0, h_over_d), self.gap_gradient(x0, y0, h_over_d)

    @abstractmethod
    def depth_over_length(self, h_over_d: Any) -> Any:
        """``h / L``: depth over the length unit of the dimensionless plane.

        Elementwise: a float for one ``h/d``, an array for an array (no Python loop).
        """

    @abstractmethod
    def overlap_radius(self, h_over_d: float) -> float:
        """Largest dimensionless radius where the undeformed tip overlaps the surface
        (``f0 <= 1``); the contact lies inside it."""

    #: True where ``f0`` itself changes with ``h/d`` (exact caps); then even the model
    #: without TD needs a solve per depth.
    gap_depends_on_depth: bool = False
    #: False for self-similar tips (cones, ideal pyramids), whose P0 has no ``h/d``.
    has_length_parameter: bool = True
    #: True where the model's loading is Hertz's ``P ~ h^1.5`` over the depths it covers
    #: (a rounded apex: sphere, paraboloid, the paper's paraboloid-capped Berkovich, valid
    #: for h < d); False for the exact blunted Berkovich (which turns into a pyramid) and
    #: for pyramids and cones. A fitted exponent far from 1.5 then flags "not hertzian".
    hertzian_loading: bool = False
    #: True for a round tip of radius R (sphere, paraboloid): its length parameter is that
    #: radius and its loading stays Hertzian up to the sample's yield, so a departure from
    #: Hertz marks the elastic limit (the fits' default ``elastic_limit="hertz"``). False
    #: for the blunted Berkovich of either shape, whose loading leaves Hertz beyond h ~ d.
    hertzian_throughout: bool = False
    #: ``k`` in ``L ~ h^k`` where the length scale is a power of the depth (1/2 for
    #: ``L = sqrt(2 h d)``, 1 for ``L = h tan(theta)``): then ``d(h L)/dh = (1 + k) L``
    #: exactly. None: the model differentiates ``h L(h)`` numerically.
    length_exponent: float | None = None

    def characteristic_length_nm(self, bluntness_nm: float | None) -> float | None:
        """The tip's own length ``d`` in nm: the bluntness given by the caller for blunted
        tips; tips that carry a radius return it; self-similar tips return None."""
        return bluntness_nm

    def h_over_d(self, depth_nm: Any, bluntness_nm: float | None) -> np.ndarray:
        """Dimensionless depth for physical depths (1 for self-similar tips, where unused).

        Elementwise over ``depth_nm`` (any shape).
        """
        depth_nm = np.asarray(depth_nm, dtype=float)
        if not self.has_length_parameter:
            return np.ones_like(depth_nm)
        length = self.characteristic_length_nm(bluntness_nm)
        if length is None or isinstance(length, (str, bytes)) \
                or not np.isfinite(length) or length <= 0:
            raise ValueError(
                f"{self.label()} needs a positive bluntness/radius in nm, got {length!r}")
        return depth_nm / length

    def length_scale_nm(self, depth_nm: Any, bluntness_nm: float | None = None) -> np.ndarray:
        """``L`` in nm, the length unit of the dimensionless plane, at each depth.

        Vectorised: one array expression for any number of depths.
        """
        depth_nm = np.asarray(depth_nm, dtype=float)
        ratio = self.depth_over_length(self.h_over_d(depth_nm, bluntness_nm))
        return depth_nm / ratio

    def validity_warning(self, h_over_d: float) -> str | None:
        """A message when ``h_over_d`` lies outside the tip model's validity, else None."""
        return None

    def depth_limit_error(self, h_over_d: float) -> str | None:
        """A message when no contact of this tip can exist at ``h_over_d`` (the solve is
        refused with it, before any work), else None. E.g. a sphere pushed deeper than
        its radius."""
        if self.has_length_parameter and h_over_d > MAX_DEPTH_OVER_LENGTH:
            return (f"h_over_d = {h_over_d:.3g} is beyond {MAX_DEPTH_OVER_LENGTH:g}: that deep "
                    "the tip's length scale no longer matters and the BEM cannot resolve "
                    "it; use the self-similar tip (ideal pyramid or cone)")
        return None

    def label(self) -> str:
        return self.name
