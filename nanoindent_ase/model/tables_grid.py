"""Shipped tables of converged BEM beyond the ``q`` reduction of :mod:`.universal`.

Two kinds, both with the interface the model layer uses (``table(h_over_d, poisson,
tangential=True)``, ``.derivative``, ``.contact_area``, ``.error_estimate``,
``.h_over_d_range``, ``.poisson_range``, ``.covers``):

- :class:`DepthTable`: tips whose gap changes with depth (the exact blunted Berkovich,
  the sphere). ``P0`` over ``(ln h/d, eps)`` by a bicubic spline, where
  ``eps = (1 - 2 nu) / (2 (1 - nu))`` is the TD coupling's Poisson factor: the problem of
  eq. 15 depends on ``nu`` only through ``eps``, and ``eps = 0`` is the model without TD,
  so one grid holds both models. The spline interpolates
  ``ln P0 - growth ln(1 + h/d)``, flat at both ends for the exact tip (``growth = 1/2``:
  the paraboloid cap's constant P0 at small depth, the pyramid's ``P0 ~ sqrt(h/d)`` at
  large depth); its derivative gives ``dP0/d(h/d)`` for the stiffness.
- :class:`CouplingTable`: self-similar tips (cones, ideal pyramids). Their gap
  ``f0 = r0`` (cone) or ``r0 cos(dphi)`` (pyramid) has no angle in it; the angle enters
  only the TD coupling ``eps cot(angle)``. So ``P0`` and the area are functions of
  ``k = eps cot(angle)`` alone per family (cone, pyramids of 3 or 4 faces), and one 1-D
  table serves every half-angle or face angle whose ``k`` lies in it.

Each table stores the errors measured against fresh BEM solves between its nodes (see
:mod:`.tables_build`), not assumed ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.interpolate import CubicSpline, RectBivariateSpline

__all__ = ["DepthTable", "CouplingTable", "TableErrors", "td_eps", "poisson_of_eps",
           "EPS_MAX"]

#: eps at nu = -1, the bound of a stable isotropic solid.
EPS_MAX = 0.75
#: Relative slack on the range checks (nodes stored in JSON round-trip exactly, but
#: callers compute their ranges).
_SLACK = 1e-9


def td_eps(poisson) -> np.ndarray:
    """``eps = (1 - 2 nu) / (2 (1 - nu))``, elementwise."""
    nu = np.asarray(poisson, dtype=float)
    return (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu))


def poisson_of_eps(eps) -> np.ndarray:
    """The inverse of :func:`td_eps` (the same formula: the map is an involution)."""
    return td_eps(eps)


def _depths(h_over_d) -> np.ndarray:
    h = np.asarray(h_over_d, dtype=float)
    if np.any(~np.isfinite(h)) or np.any(h <= 0):
        raise ValueError(f"h_over_d must be positive and finite, got {h_over_d!r}")
    return h


def _poissons(poisson) -> np.ndarray:
    nu = np.asarray(poisson, dtype=float)
    if np.any(~np.isfinite(nu)) or np.any(nu <= -1) or np.any(nu > 0.5):
        raise ValueError(f"poisson must be in (-1, 0.5], got {poisson!r}")
    return nu


def _frozen(values, name: str, ndim: int) -> np.ndarray:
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


class _TableBase:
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


@dataclass(frozen=True, eq=False)
class DepthTable(_TableBase):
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
        log_h = _frozen(self.log_h, "log_h", 1)
        eps = _frozen(self.eps, "eps", 1)
        P0 = _frozen(self.P0, "P0", 2)
        area = _frozen(self.area, "area", 2)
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
        h = _depths(h_over_d)
        nu = _poissons(poisson)
        h, nu = np.broadcast_arrays(h, nu)
        eps = td_eps(nu) if tangential else np.zeros(h.shape)
        return h, nu, eps

    def _inside(self, log_h, eps) -> bool:
        lo, hi = self.log_h[0], self.log_h[-1]
        return bool(np.all((log_h >= lo - _SLACK) & (log_h <= hi + _SLACK)
                           & (eps <= self.eps[-1] + _SLACK)))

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


@dataclass(frozen=True, eq=False)
class CouplingTable(_TableBase):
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
        k = _frozen(self.k, "k", 1)
        P0 = _frozen(self.P0, "P0", 1)
        area = _frozen(self.area, "area", 1)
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
        h = _depths(h_over_d)
        nu = _poissons(poisson)
        h, nu = np.broadcast_arrays(h, nu)
        k = td_eps(nu) * self.cot_angle if tangential else np.zeros(h.shape)
        return h, nu, k

    def covers(self, h_over_d, poisson, tangential: bool = True) -> bool:
        """True when every ``(h/d, nu)`` lies inside the table (no error raised)."""
        try:
            _, _, k = self._coupling(h_over_d, poisson, tangential)
        except ValueError:
            return False
        return bool(np.all(k <= self.k[-1] * (1 + _SLACK)))

    def check(self, h_over_d, poisson, tangential: bool = True) -> None:
        """Raise the ValueError :meth:`__call__` raises for ``(h/d, nu)`` outside the table
        (or not positive and finite), else nothing."""
        h, nu, k = self._coupling(h_over_d, poisson, tangential)
        if np.any(k > self.k[-1] * (1 + _SLACK)):
            self._refuse(h, nu, tangential)

    def _evaluate(self, spline, h_over_d, poisson, tangential):
        h, nu, k = self._coupling(h_over_d, poisson, tangential)
        if np.any(k > self.k[-1] * (1 + _SLACK)):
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
