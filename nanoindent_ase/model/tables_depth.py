"""The shipped table of a tip whose gap changes with depth: :class:`DepthTable`.

The exact blunted Berkovich and the sphere: ``P0`` over ``(ln h/d, eps)`` by a bicubic
spline, with ``eps = (1 - 2 nu) / (2 (1 - nu))`` the TD coupling's Poisson factor (the
problem of eq. 15 depends on ``nu`` only through it, and ``eps = 0`` is the model without
TD, so one grid holds both models). The spline interpolates
``ln P0 - growth ln(1 + h/d)``, flat at both ends for the exact tip (``growth = 1/2``: the
paraboloid cap's constant P0 at small depth, the pyramid's ``P0 ~ sqrt(h/d)`` at large
depth); its derivative gives ``dP0/d(h/d)`` for the stiffness. Built by
:func:`.tables_build.build_depth_table`, which stores the errors measured against fresh
BEM solves between the nodes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import RectBivariateSpline

from .tables_grid import (
    SLACK,
    TableBase,
    TableErrors,
    checked_depths,
    checked_poissons,
    frozen_nodes,
    poisson_of_eps,
    td_eps,
)

__all__ = ["DepthTable"]


@dataclass(frozen=True, eq=False)
class DepthTable(TableBase):
    """``P0(h/d, nu)`` and the contact area of a tip with a length parameter.

    Attributes
    ----------
    name : str
        Table name (``"berkovich-exact"``, ``"sphere"``).
    tip_label : str
        Label of the tip the nodes were solved for.
    log_h : ndarray
        Nodes in ``ln(h/d)`` (``h/R`` for the sphere).
    eps : ndarray
        Nodes in ``eps``, from 0 (no TD, or nu = 0.5) up.
    P0 : ndarray
        BEM values, shape ``(len(log_h), len(eps))``.
    area : ndarray
        Contact areas (units of ``L^2``), same shape.
    growth : float
        The spline interpolates ``ln P0 - growth ln(1 + h/d)`` (and the area with
        ``2 growth``).
    errors : TableErrors
    seconds : float
        CPU time of the build.
    """

    name: str
    tip_label: str
    log_h: np.ndarray = field(repr=False)
    eps: np.ndarray = field(repr=False)
    P0: np.ndarray = field(repr=False)
    area: np.ndarray = field(repr=False)
    growth: float
    errors: TableErrors
    seconds: float = 0.0
    _p0_spline: RectBivariateSpline = field(init=False, repr=False, compare=False)
    _area_spline: RectBivariateSpline = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        log_h = frozen_nodes(self.log_h, "log_h", 1)
        eps = frozen_nodes(self.eps, "eps", 1)
        P0 = frozen_nodes(self.P0, "P0", 2)
        area = frozen_nodes(self.area, "area", 2)
        if P0.shape != (log_h.size, eps.size) or area.shape != P0.shape:
            raise ValueError(f"table {self.name!r}: P0/area shape {P0.shape} does not match "
                             f"the nodes ({log_h.size}, {eps.size})")
        if log_h.size < 4 or eps.size < 4 or np.any(np.diff(log_h) <= 0) \
                or np.any(np.diff(eps) <= 0) or eps[0] != 0.0 or np.any(P0 <= 0):
            raise ValueError(f"table {self.name!r}: needs >= 4 increasing nodes per axis, "
                             "eps starting at 0 and positive P0")
        for key, value in (("log_h", log_h), ("eps", eps), ("P0", P0), ("area", area)):
            object.__setattr__(self, key, value)
        shift = np.log1p(np.exp(log_h))[:, None]
        object.__setattr__(self, "_p0_spline", RectBivariateSpline(
            log_h, eps, np.log(P0) - self.growth * shift, kx=3, ky=3, s=0))
        object.__setattr__(self, "_area_spline", RectBivariateSpline(
            log_h, eps, np.log(area) - 2.0 * self.growth * shift, kx=3, ky=3, s=0))

    @property
    def h_over_d_range(self) -> tuple[float, float]:
        return (float(f"{math.exp(self.log_h[0]):.12g}"),
                float(f"{math.exp(self.log_h[-1]):.12g}"))  # JSON round-off off the ends

    @property
    def poisson_range(self) -> tuple[float, float]:
        """Poisson ratios the TD table covers (the model without TD covers every nu)."""
        return float(f"{float(poisson_of_eps(self.eps[-1])):.12g}"), 0.5

    def _coordinates(self, h_over_d, poisson, tangential):
        h = checked_depths(h_over_d)
        nu = checked_poissons(poisson)
        h, nu = np.broadcast_arrays(h, nu)
        eps = td_eps(nu) if tangential else np.zeros(h.shape)
        return h, nu, eps

    def _inside(self, log_h, eps) -> bool:
        lo, hi = self.log_h[0], self.log_h[-1]
        return bool(np.all((log_h >= lo - SLACK) & (log_h <= hi + SLACK)
                           & (eps <= self.eps[-1] + SLACK)))

    def covers(self, h_over_d, poisson, tangential: bool = True) -> bool:
        """True when every ``(h/d, nu)`` lies inside the table (no error raised)."""
        try:
            h, _, eps = self._coordinates(h_over_d, poisson, tangential)
        except ValueError:
            return False
        return self._inside(np.log(h), eps)

    def check(self, h_over_d, poisson, tangential: bool = True) -> None:
        """Raise the ValueError :meth:`__call__` raises for ``(h/d, nu)`` outside the table
        (or not positive and finite), else nothing (a box: a range of depths is checked
        by its extremes)."""
        h, nu, eps = self._coordinates(h_over_d, poisson, tangential)
        if not self._inside(np.log(h), eps):
            self._refuse(h, nu, tangential)

    def _clipped(self, h, log_h, eps):
        """``(h, ln h, eps)`` clipped to the nodes (JSON round-off at the ends)."""
        return h, np.clip(log_h, self.log_h[0], self.log_h[-1]), np.minimum(eps, self.eps[-1])

    def _located(self, h_over_d, poisson, tangential):
        """The spline coordinates of checked depths (refused outside the table)."""
        h, nu, eps = self._coordinates(h_over_d, poisson, tangential)
        log_h = np.log(h)
        if not self._inside(log_h, eps):
            self._refuse(h, nu, tangential)
        return self._clipped(h, log_h, eps)

    def _evaluate(self, spline, scale, h_over_d, poisson, tangential, dx=0):
        h, log_h, eps = self._located(h_over_d, poisson, tangential)
        value = np.exp(spline.ev(log_h, eps) + scale * np.log1p(h)).reshape(h.shape)
        if dx:
            slope = spline.ev(log_h, eps, dx=1).reshape(h.shape)  # d/d ln(h/d)
            value = value * (slope / h + scale / (1.0 + h))
        return value

    def _value_and_slope(self, h, log_h, eps):
        spline, scale = self._p0_spline, self.growth
        value = np.exp(spline.ev(log_h, eps) + scale * np.log1p(h)).reshape(h.shape)
        slope = spline.ev(log_h, eps, dx=1).reshape(h.shape)  # d/d ln(h/d)
        return value, value * (slope / h + scale / (1.0 + h))

    def value_and_derivative(self, h_over_d, poisson,
                             tangential: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """``(P0, dP0/d(h/d))`` as :meth:`__call__` and :meth:`derivative` give them, from
        one pass of the checks and one set of spline coordinates."""
        return self._value_and_slope(*self._located(h_over_d, poisson, tangential))

    def value_and_derivative_inside(self, h_over_d, poisson,
                                    tangential: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`value_and_derivative` without the checks, for depths :meth:`check` has
        passed (a caller evaluating a checked array in blocks)."""
        h, nu = np.broadcast_arrays(np.asarray(h_over_d, dtype=float),
                                    np.asarray(poisson, dtype=float))
        eps = td_eps(nu) if tangential else np.zeros(h.shape)
        return self._value_and_slope(*self._clipped(h, np.log(h), eps))

    def __call__(self, h_over_d, poisson, tangential: bool = True) -> np.ndarray:
        """Interpolated ``P0`` (broadcast over ``h_over_d`` and ``poisson``).

        Raises ValueError outside :attr:`h_over_d_range` / :attr:`poisson_range`.
        """
        return self._evaluate(self._p0_spline, self.growth, h_over_d, poisson, tangential)

    def derivative(self, h_over_d, poisson, tangential: bool = True) -> np.ndarray:
        """``dP0/d(h/d)``, the derivative of the same spline (for the stiffness)."""
        return self._evaluate(self._p0_spline, self.growth, h_over_d, poisson, tangential,
                              dx=1)

    def contact_area(self, h_over_d, poisson, tangential: bool = True) -> np.ndarray:
        """Interpolated contact area in units of ``L^2``."""
        return self._evaluate(self._area_spline, 2.0 * self.growth, h_over_d, poisson,
                              tangential)

    def to_dict(self) -> dict:
        return {
            "kind": "depth", "name": self.name, "tip": self.tip_label,
            "h_over_d": np.exp(self.log_h).tolist(), "log_h": self.log_h.tolist(),
            "eps": self.eps.tolist(), "poisson": poisson_of_eps(self.eps).tolist(),
            "P0": self.P0.tolist(), "contact_area": self.area.tolist(),
            "growth": self.growth, "errors": self.errors.to_dict(),
            "h_over_d_range": list(self.h_over_d_range),
            "poisson_range": list(self.poisson_range), "seconds": self.seconds,
            "note": "P0[i][j] at h/d = exp(log_h[i]) and eps[j] = (1-2nu)/(2(1-nu)); "
                    "eps = 0 is the model without TD. Rebuilt by `nanoindent build-table`.",
        }

    @classmethod
    def from_dict(cls, data: dict) -> DepthTable:
        return cls(str(data["name"]), str(data["tip"]), data["log_h"], data["eps"],
                   data["P0"], data["contact_area"], float(data["growth"]),
                   TableErrors.from_dict(data["errors"]), float(data.get("seconds", 0.0)))
