"""The shipped table of a self-similar family (cones, ideal pyramids): :class:`CouplingTable`.

Their gap ``f0 = r0`` (cone) or ``r0 cos(dphi)`` (pyramid) has no angle in it; the angle
enters only the TD coupling ``eps cot(angle)``. So ``P0`` and the area are functions of
``k = eps cot(angle)`` alone per family (cone, pyramids of 3 or 4 faces), and one 1-D
table serves every half-angle or face angle whose ``k`` lies in it. Built by
:func:`.tables_build.build_coupling_table`, which stores the errors measured against
fresh BEM solves between the nodes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.interpolate import CubicSpline

from .tables_grid import (
    EPS_MAX,
    SLACK,
    TableBase,
    TableErrors,
    checked_depths,
    checked_poissons,
    frozen_nodes,
    poisson_of_eps,
    td_eps,
)

__all__ = ["CouplingTable"]


@dataclass(frozen=True, eq=False)
class CouplingTable(TableBase):
    """``P0`` and the contact area of a self-similar family over ``k = eps cot(angle)``.

    Unbound (``cot_angle`` NaN) as loaded; :meth:`bind` fixes the tip's angle, and then
    the table answers in ``(h_over_d, poisson)`` like every other table (``h_over_d`` is
    accepted and ignored: P0 of a self-similar tip does not change with depth).

    Attributes
    ----------
    name : str
        Family: ``"cone"``, ``"pyramid3"``, ``"pyramid4"``.
    k : ndarray
        Nodes in ``k = eps cot(angle)``, from 0 (no TD).
    P0, area : ndarray
        BEM values at the nodes (``area`` in units of ``L^2``, ``L = h tan(angle)``).
    errors : TableErrors
    seconds : float
        CPU time of the build.
    cot_angle : float
        ``cot`` of the bound tip's half-angle or face angle (NaN: unbound).
    tip_label : str
        Label of the bound tip ("" when unbound).
    """

    name: str
    k: np.ndarray = field(repr=False)
    P0: np.ndarray = field(repr=False)
    area: np.ndarray = field(repr=False)
    errors: TableErrors
    seconds: float = 0.0
    cot_angle: float = float("nan")
    tip_label: str = ""
    _p0_spline: CubicSpline = field(init=False, repr=False, compare=False)
    _area_spline: CubicSpline = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        k = frozen_nodes(self.k, "k", 1)
        P0 = frozen_nodes(self.P0, "P0", 1)
        area = frozen_nodes(self.area, "area", 1)
        if P0.shape != k.shape or area.shape != k.shape or k.size < 4 or k[0] != 0.0 \
                or np.any(np.diff(k) <= 0) or np.any(P0 <= 0):
            raise ValueError(f"table {self.name!r}: needs >= 4 increasing k nodes from 0 "
                             "and positive P0 and area of the same length")
        for key, value in (("k", k), ("P0", P0), ("area", area)):
            object.__setattr__(self, key, value)
        object.__setattr__(self, "_p0_spline", CubicSpline(k, P0))
        object.__setattr__(self, "_area_spline", CubicSpline(k, area))

    def bind(self, cot_angle: float, tip_label: str) -> CouplingTable:
        """This table for one tip: ``cot_angle`` of its half-angle or face angle."""
        cot_angle = float(cot_angle)
        if not (np.isfinite(cot_angle) and cot_angle > 0):
            raise ValueError(f"cot_angle must be positive and finite, got {cot_angle!r}")
        return replace(self, cot_angle=cot_angle, tip_label=str(tip_label))

    @property
    def bound(self) -> bool:
        return bool(np.isfinite(self.cot_angle))

    @property
    def h_over_d_range(self) -> tuple[float, float]:
        """Every depth: P0 of a self-similar tip has no ``h/d``."""
        return 0.0, math.inf

    @property
    def poisson_range(self) -> tuple[float, float]:
        """Poisson ratios with ``eps cot(angle)`` inside the table, for the bound tip."""
        self._require_bound()
        eps_max = min(float(self.k[-1]) / self.cot_angle, EPS_MAX)
        return float(poisson_of_eps(eps_max)), 0.5

    def _require_bound(self):
        if not self.bound:
            raise ValueError(f"the {self.name} table is not bound to a tip angle; "
                             "use table_for(tip) or table.bind(cot_angle, label)")

    def _coupling(self, h_over_d, poisson, tangential):
        self._require_bound()
        h = checked_depths(h_over_d)
        nu = checked_poissons(poisson)
        h, nu = np.broadcast_arrays(h, nu)
        k = td_eps(nu) * self.cot_angle if tangential else np.zeros(h.shape)
        return h, nu, k

    def covers(self, h_over_d, poisson, tangential: bool = True) -> bool:
        """True when every ``(h/d, nu)`` lies inside the table (no error raised)."""
        try:
            _, _, k = self._coupling(h_over_d, poisson, tangential)
        except ValueError:
            return False
        return bool(np.all(k <= self.k[-1] * (1 + SLACK)))

    def check(self, h_over_d, poisson, tangential: bool = True) -> None:
        """Raise the ValueError :meth:`__call__` raises for ``(h/d, nu)`` outside the table
        (or not positive and finite), else nothing."""
        h, nu, k = self._coupling(h_over_d, poisson, tangential)
        if np.any(k > self.k[-1] * (1 + SLACK)):
            self._refuse(h, nu, tangential)

    def _evaluate(self, spline, h_over_d, poisson, tangential):
        h, nu, k = self._coupling(h_over_d, poisson, tangential)
        if np.any(k > self.k[-1] * (1 + SLACK)):
            self._refuse(h, nu, tangential)
        return np.asarray(spline(np.minimum(k, self.k[-1])), dtype=float).reshape(h.shape)

    def __call__(self, h_over_d, poisson, tangential: bool = True) -> np.ndarray:
        """``P0`` for the bound tip (broadcast over ``h_over_d`` and ``poisson``)."""
        return self._evaluate(self._p0_spline, h_over_d, poisson, tangential)

    def derivative(self, h_over_d, poisson, tangential: bool = True) -> np.ndarray:
        """``dP0/d(h/d)``: zero (checked against the range like :meth:`__call__`)."""
        return np.zeros_like(self(h_over_d, poisson, tangential))

    def value_and_derivative(self, h_over_d, poisson,
                             tangential: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """``(P0, 0)``: P0 of the bound tip and its depth derivative, one check."""
        value = self(h_over_d, poisson, tangential)
        return value, np.zeros_like(value)

    def value_and_derivative_inside(self, h_over_d, poisson,
                                    tangential: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`value_and_derivative` without the checks, for depths :meth:`check` has
        passed (a caller evaluating a checked array in blocks)."""
        h, nu = np.broadcast_arrays(np.asarray(h_over_d, dtype=float),
                                    np.asarray(poisson, dtype=float))
        k = td_eps(nu) * self.cot_angle if tangential else np.zeros(h.shape)
        value = np.asarray(self._p0_spline(np.minimum(k, self.k[-1])),
                           dtype=float).reshape(h.shape)
        return value, np.zeros_like(value)

    def contact_area(self, h_over_d, poisson, tangential: bool = True) -> np.ndarray:
        """Contact area in units of ``L^2`` (``L = h tan(angle)``)."""
        return self._evaluate(self._area_spline, h_over_d, poisson, tangential)

    def to_dict(self) -> dict:
        return {
            "kind": "coupling", "name": self.name, "k": self.k.tolist(),
            "P0": self.P0.tolist(), "contact_area": self.area.tolist(),
            "errors": self.errors.to_dict(), "seconds": self.seconds,
            "note": "P0 and contact area (units of L^2, L = h tan(angle)) of the family "
                    "over k = eps(nu) cot(angle); k = 0 is the model without TD. Rebuilt "
                    "by `nanoindent build-table`.",
        }

    @classmethod
    def from_dict(cls, data: dict) -> CouplingTable:
        return cls(str(data["name"]), data["k"], data["P0"], data["contact_area"],
                   TableErrors.from_dict(data["errors"]), float(data.get("seconds", 0.0)))
