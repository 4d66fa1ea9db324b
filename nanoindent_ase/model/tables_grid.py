"""The shared pieces of the shipped tables of converged BEM beyond the ``q`` reduction of
:mod:`.universal`: the TD coupling's Poisson factor, the measured errors, the checks.

Two kinds of table build on them, with the interface the model layer uses
(``table(h_over_d, poisson, tangential=True)``, ``.derivative``,
``.value_and_derivative``, ``.check``, ``.contact_area``, ``.error_estimate``,
``.h_over_d_range``, ``.poisson_range``, ``.covers``):

- :class:`~.tables_depth.DepthTable`: tips whose gap changes with depth (the exact
  blunted Berkovich, the sphere), ``P0`` over ``(ln h/d, eps)``;
- :class:`~.tables_coupling.CouplingTable`: self-similar tips (cones, ideal pyramids),
  ``P0`` over ``k = eps cot(angle)``.

Here ``eps = (1 - 2 nu) / (2 (1 - nu))``: the problem of eq. 15 depends on ``nu`` only
through it, and ``eps = 0`` is the model without TD. Each table stores the errors
measured against fresh BEM solves between its nodes (see :mod:`.tables_build`), not
assumed ones.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["TableErrors", "td_eps", "poisson_of_eps", "EPS_MAX", "SLACK", "TableBase",
           "checked_depths", "checked_poissons", "frozen_nodes"]

#: eps at nu = -1, the bound of a stable isotropic solid.
EPS_MAX = 0.75
#: Relative slack on the range checks (nodes stored in JSON round-trip exactly, but
#: callers compute their ranges).
SLACK = 1e-9


def td_eps(poisson) -> np.ndarray:
    """``eps = (1 - 2 nu) / (2 (1 - nu))``, elementwise."""
    nu = np.asarray(poisson, dtype=float)
    return (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu))


def poisson_of_eps(eps) -> np.ndarray:
    """The inverse of :func:`td_eps` (the same formula: the map is an involution)."""
    return td_eps(eps)


def checked_depths(h_over_d) -> np.ndarray:
    h = np.asarray(h_over_d, dtype=float)
    if np.any(~np.isfinite(h)) or np.any(h <= 0):
        raise ValueError(f"h_over_d must be positive and finite, got {h_over_d!r}")
    return h


def checked_poissons(poisson) -> np.ndarray:
    nu = np.asarray(poisson, dtype=float)
    if np.any(~np.isfinite(nu)) or np.any(nu <= -1) or np.any(nu > 0.5):
        raise ValueError(f"poisson must be in (-1, 0.5], got {poisson!r}")
    return nu


def frozen_nodes(values, name: str, ndim: int) -> np.ndarray:
    array = np.array(values, dtype=float)
    if array.ndim != ndim or np.any(~np.isfinite(array)):
        raise ValueError(f"table field {name!r} must be a finite {ndim}-D array")
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class TableErrors:
    """Errors of a table, measured against fresh BEM solves between its nodes.

    Attributes
    ----------
    P0 : float
        Relative error bound of an interpolated ``P0``: the largest relative deviation
        from the check solves plus the largest error estimate of those solves.
    derivative : float
        Bound on the error of ``(h/d) dP0/d(h/d)`` relative to ``P0`` (what the stiffness
        sees): the largest deviation from central differences of BEM solves on one grid,
        plus the pair's own error bound over its step (0 for self-similar tips, whose P0
        does not change with depth).
    contact_area : float
        Relative error bound of the interpolated contact area: the largest deviation from
        the check solves plus the largest counting uncertainty of a check's area (half
        its edge cells; areas are counted in cells, about 1-2 %).
    interpolation : float
        Largest relative deviation of P0 from the check solves alone.
    node : float
        Largest BEM error estimate of a node.
    checks : int
        Number of check solves.
    tol : float
        Tolerance the nodes were solved to.
    check_tol : float
        Tolerance the check points were solved to.
    """

    P0: float
    derivative: float
    contact_area: float
    interpolation: float
    node: float
    checks: int
    tol: float
    check_tol: float

    def to_dict(self) -> dict:
        return {"P0": self.P0, "derivative": self.derivative,
                "contact_area": self.contact_area, "interpolation": self.interpolation,
                "node": self.node, "checks": self.checks, "tol": self.tol,
                "check_tol": self.check_tol}

    @classmethod
    def from_dict(cls, data: dict) -> TableErrors:
        return cls(float(data["P0"]), float(data["derivative"]),
                   float(data["contact_area"]), float(data["interpolation"]),
                   float(data["node"]), int(data["checks"]), float(data["tol"]),
                   float(data["check_tol"]))


class TableBase:
    """Shared accessors of both table kinds (``errors`` and ``name`` set by subclasses)."""

    errors: TableErrors
    name: str
    has_contact_area = True

    @property
    def error_estimate(self) -> float:
        """Relative error bound of an interpolated P0 (measured, see :class:`TableErrors`)."""
        return self.errors.P0

    @property
    def derivative_error(self) -> float:
        return self.errors.derivative

    @property
    def contact_area_error(self) -> float:
        return self.errors.contact_area

    def _refuse(self, h, nu, tangential):
        lo, hi = self.h_over_d_range
        nu_lo, nu_hi = self.poisson_range
        detail = f"h/d in [{lo:.3g}, {hi:.3g}]"
        if tangential:
            detail += f" and poisson in [{nu_lo:.3g}, {nu_hi:.3g}]"
        raise ValueError(
            f"(h/d = {np.min(h):.3g}..{np.max(h):.3g}, poisson = {np.min(nu):.3g}.."
            f"{np.max(nu):.3g}) is outside the {self.name} table ({detail}); "
            "use method='bem'")
