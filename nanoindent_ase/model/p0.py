"""One model of ``P0(h/d)``: the shipped table, the eq. 7 formula, the BEM, the paper's
grid or a BEM spline, chosen in one place.

``P0Model.create(tip, poisson, ...)`` picks the method (``"auto"``: the cheapest that
meets ``tol`` over the requested range) and returns an object that evaluates ``P0`` and
``dP0/d(h/d)`` at any array of depths, with its error estimate and the range of ``h/d``
it covers. The load curve, the fits and screening all evaluate P0 through it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..tips import Tip, as_tip
from ..validation import as_bool, as_float, as_int, check_method, check_poisson, check_tol
from .p0_bem import bem_spline, bem_values
from .universal import coupling_strength, formula_for, table_for

__all__ = ["P0Evaluation", "P0Model", "evaluate_P0", "P0_METHODS", "DEFAULT_SPLINE_H_OVER_D_MAX",
           "BLOCK"]

#: Every way of computing P0 (``auto`` resolves to one of the others).
P0_METHODS = ("auto", "table", "formula", "bem", "paper", "spline")
#: Largest h/d a BEM spline covers when ``h_over_d_max`` is not given (tungsten ~ 7).
DEFAULT_SPLINE_H_OVER_D_MAX = 8.0
#: Depths per block of a table evaluation (64 kB arrays: cached and reused by the
#: allocator, where a 200 000-depth temporary is fresh, page-faulted memory).
BLOCK = 8192


@dataclass(frozen=True)
class P0Evaluation:
    """P0 at a set of depths, with the method that produced it and its error estimate."""

    h_over_d: np.ndarray
    P0: np.ndarray
    method: str
    error_estimate: float
    dP0_dh_over_d: np.ndarray | None = None

    def to_dict(self) -> dict:
        out = {"h_over_d": np.asarray(self.h_over_d).tolist(),
               "P0": np.asarray(self.P0).tolist(), "method": self.method,
               "error_estimate": self.error_estimate, "dP0_dh_over_d": None}
        if self.dP0_dh_over_d is not None:
            out["dP0_dh_over_d"] = np.asarray(self.dP0_dh_over_d).tolist()
        return out

    @classmethod
    def from_dict(cls, data: dict) -> P0Evaluation:
        derivative = data.get("dP0_dh_over_d")
        return cls(np.asarray(data["h_over_d"], dtype=float), np.asarray(data["P0"], dtype=float),
                   str(data["method"]), float(data["error_estimate"]),
                   None if derivative is None else np.asarray(derivative, dtype=float))


def _table_h_max(table: Any, nu: float, tangential: bool) -> float:
    """Largest h/d the table covers at ``nu``: from its q-range for a universal table
    (``q = eps sqrt(h/d) <= q_max``), else the table's own ``h_over_d_range``."""
    q = getattr(table, "q", None)
    if q is None:
        return float(table.h_over_d_range[1])
    eps = (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu))
    if not tangential or eps == 0.0:
        return float("inf")
    return float((q[-1] / eps) ** 2)


def _table_low(table: Any) -> float:
    q = getattr(table, "q", None)
    return 0.0 if q is not None else float(table.h_over_d_range[0])


def _table_covers(table: Any, depths: list[float], nu: float, tangential: bool) -> bool:
    """Whether the table serves every depth in ``depths`` at ``nu`` (its ``covers`` where
    it has one)."""
    if not depths:
        return True
    covers = getattr(table, "covers", None)
    if callable(covers):
        return bool(covers(np.asarray(depths, dtype=float), nu, tangential))
    if not tangential:
        return True
    return bool(coupling_strength(max(depths), nu) <= table.q[-1])


@dataclass(frozen=True)
class P0Model:
    """``P0(h/d)`` of one tip at one Poisson ratio, with or without TD, by one method.

    Build it with :meth:`create`. ``model(h_over_d)`` gives P0, ``model.derivative``
    ``dP0/d(h/d)``, ``model.evaluate`` both at once (one BEM run for ``bem``/``paper``).

    Attributes
    ----------
    tip : Tip
    poisson : float
    tangential : bool
    method : {"table", "formula", "bem", "paper", "spline"}
    error_estimate : float
        Relative error of an evaluated P0: the stored error of a table or formula, the
        BEM error plus interpolation error of a spline, the requested ``tol`` for
        ``bem`` (each :class:`P0Evaluation` carries the estimate actually reached) and
        NaN for ``paper`` (known once evaluated).
    h_over_d_range : tuple of float
        ``(low, high)``: the depths the model covers (``high`` may be inf).
    tol : float
        The tolerance it was created for.
    nodes_h_over_d, nodes_P0 : ndarray
        The spline's BEM nodes (empty for the other methods).
    """

    tip: Tip
    poisson: float
    tangential: bool
    method: str
    error_estimate: float
    h_over_d_range: tuple[float, float]
    tol: float
    nodes_h_over_d: np.ndarray = field(repr=False, default_factory=lambda: np.empty(0))
    nodes_P0: np.ndarray = field(repr=False, default_factory=lambda: np.empty(0))
    _source: Any = field(repr=False, compare=False, default=None)

    @classmethod
    def create(cls, tip: Any, poisson: Any, *, tangential: bool = True, method: str = "auto",
               tol: float = 1e-4, h_over_d_max: float | None = None,
               h_over_d_min: float | None = None, nodes: int = 13) -> P0Model:
        """The model of ``tip`` at ``poisson`` by ``method``.

        Parameters
        ----------
        tip : Tip or str
            A tip or a tip name (``"berkovich-exact"``, ``"cone:70.3"``).
        method : {"auto", "table", "formula", "bem", "paper", "spline"}
            ``auto``: the shipped table where its stored error meets ``tol`` and it covers
            ``h_over_d_max`` (when given), else the BEM.
        h_over_d_max : float, optional
            Deepest h/d the caller needs: decides ``auto``, and the range of a spline
            (default :data:`DEFAULT_SPLINE_H_OVER_D_MAX`).
        h_over_d_min : float, optional
            Shallowest h/d the caller needs (tables that start above 0 check it).
        nodes : int
            Spline nodes, uniform in ``sqrt(h/d)``.
        """
        tip = as_tip(tip)
        nu = check_poisson(poisson)
        tangential = as_bool(tangential, "tangential")
        tol = check_tol(tol)
        if method != "spline":
            method = check_method(method)
        h_max = None if h_over_d_max is None else as_float(h_over_d_max, "h_over_d_max")
        if h_max is not None and h_max <= 0:
            raise ValueError(f"h_over_d_max must be positive, got {h_over_d_max!r}")
        h_min = None if h_over_d_min is None else as_float(h_over_d_min, "h_over_d_min")
        if h_min is not None and h_min < 0:
            raise ValueError(f"h_over_d_min must be non-negative, got {h_over_d_min!r}")
        if h_min is not None and h_max is not None and h_min > h_max:
            raise ValueError(f"h_over_d_min ({h_over_d_min!r}) must not exceed h_over_d_max "
                             f"({h_over_d_max!r})")
        nodes = as_int(nodes, "nodes", minimum=4, maximum=200)
        table = table_for(tip)
        if method == "auto":
            method = "bem"
            depths = [x for x in (h_min, h_max) if x is not None]
            if table is not None and table.error_estimate <= tol \
                    and _table_covers(table, depths, nu, tangential):
                method = "table"
        if method in ("table", "formula"):
            source = table if method == "table" else formula_for(tip)
            if source is None:
                raise ValueError(f"no {method} for tip {tip.label()}; use method='bem'")
            if method == "table":
                span = (_table_low(table), _table_h_max(table, nu, tangential))
            else:
                span = (0.0, float("inf"))
            return cls(tip, nu, tangential, method, float(source.error_estimate), span,
                       tol, _source=source)
        limit = _depth_limit(tip)
        if method == "spline":
            high = DEFAULT_SPLINE_H_OVER_D_MAX if h_max is None else h_max
            high = min(high, 0.99 * limit) if np.isfinite(limit) else high
            fit = bem_spline(tip, nu, tangential, tol, high, nodes)
            return cls(tip, nu, tangential, "spline", fit.error_estimate, (0.0, high), tol,
                       fit.nodes_h_over_d, fit.nodes_P0, fit.evaluate)
        error = tol if method == "bem" else float("nan")
        return cls(tip, nu, tangential, method, error, (0.0, limit), tol)

    # -- evaluation -------------------------------------------------------------------

    def _depths(self, h_over_d: Any, *, copy: bool = True) -> np.ndarray:
        """``h_over_d`` as a float array (a copy unless ``copy=False``), checked once for
        the whole array: numbers, positive, finite, within the tip's and the model's range
        (from its extremes: no temporaries)."""
        values = np.asarray(h_over_d)
        if values.dtype.kind not in "iuf":
            raise ValueError(f"h_over_d must be numbers, got {h_over_d!r}")
        h = np.atleast_1d(values.astype(float, copy=copy))
        if h.size == 0:
            raise ValueError("h_over_d is empty: give at least one depth")
        low, high_h = float(h.min()), float(h.max())
        if not (low > 0 and np.isfinite(high_h)):  # NaN fails both comparisons
            bad = h[~(np.isfinite(h) & (h > 0))]
            first = float(bad[0]) if bad.size else high_h
            raise ValueError(f"h_over_d must be positive and finite, got {first!r}")
        message = self.tip.depth_limit_error(high_h)
        if message:
            raise ValueError(message)
        high = self.h_over_d_range[1]
        if self.method == "spline" and high_h > high * (1 + 1e-9):
            raise ValueError(
                f"h/d = {high_h:.3g} beyond the P0 spline of {self.tip.label()} "
                f"(h/d <= {high:.3g}); create it with a larger h_over_d_max")
        return h

    def evaluate(self, h_over_d: Any, *, progress: bool = False) -> P0Evaluation:
        """P0 and ``dP0/d(h/d)`` at ``h_over_d`` (1-D), with the error estimate reached."""
        h = self._depths(h_over_d)
        nu, tangential = self.poisson, self.tangential
        if self.method == "table":
            # The table's value and the derivative of the same spline, from one pass of
            # the checks (on a copy of the depths, which the evaluation keeps).
            values, derivative = self.value_and_derivative(h)
            return P0Evaluation(h, values, self.method, self.error_estimate, derivative)
        if self.method == "formula":
            # P0 and the central differences of its derivative (relative step 1e-5) in
            # one call: one pass of the formula's checks for the three sets of points.
            step = 1e-5 * h
            n = h.size
            points = np.concatenate([h, h + step, h - step])
            both = np.asarray(self._source(points, nu, tangential=tangential), dtype=float)
            derivative = (both[n:2 * n] - both[2 * n:]) / (2 * step)
            return P0Evaluation(h, both[:n], self.method, self.error_estimate, derivative)
        if self.method == "spline":
            values, derivative = self._source(h)
            return P0Evaluation(h, values, "spline", self.error_estimate, derivative)
        values, error, derivative = bem_values(self.tip, h, nu, tangential, self.method,
                                               self.tol, progress)
        return P0Evaluation(h, values, self.method, error, derivative)

    def value_and_derivative(self, h_over_d: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(P0, dP0/d(h/d))`` at ``h_over_d`` (any shape; new arrays of that shape).

        One check of the whole array (the depths, then the table's range from their
        extremes); a table then evaluates both from the same spline coordinates in blocks
        of :data:`BLOCK` depths (no per-point Python; a block's temporaries stay in cache
        and are reused, where whole-array temporaries of a long curve are fresh memory).
        The numbers are those of :meth:`evaluate`.

        Raises ValueError naming the bad depth (not positive, not finite, beyond the tip's
        or the model's range).
        """
        if self.method == "table":
            h = self.check_depths(h_over_d)
            flat = h.reshape(-1)
            value, slope = np.empty(flat.shape), np.empty(flat.shape)
            for start in range(0, flat.size, BLOCK):
                part = slice(start, start + BLOCK)
                value[part], slope[part] = self.value_and_derivative_inside(flat[part])
            return value.reshape(h.shape), slope.reshape(h.shape)
        evaluation = self.evaluate(h_over_d)
        derivative = evaluation.dP0_dh_over_d
        assert derivative is not None  # every method gives one
        return evaluation.P0, derivative

    def check_depths(self, h_over_d: Any) -> np.ndarray:
        """``h_over_d`` as a float array (not copied), after the one check
        :meth:`value_and_derivative` runs: numbers, positive, finite, within the tip's
        and the model's range (a table's from the extremes: its range is a box in h/d).

        A caller that evaluates a long array in blocks checks it once here, or checks
        the extremes of a range of depths, then calls :meth:`value_and_derivative_inside`.
        """
        h = self._depths(h_over_d, copy=False)
        if self.method == "table":
            self._source.check(np.array([h.min(), h.max()]), self.poisson, self.tangential)
        return h

    def value_and_derivative_inside(self, h_over_d: Any) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`value_and_derivative` of depths :meth:`check_depths` has passed: a table
        evaluates them without checking again (other methods check and evaluate, as
        :meth:`value_and_derivative`)."""
        if self.method == "table":
            return self._source.value_and_derivative_inside(h_over_d, self.poisson,
                                                            self.tangential)
        return self.value_and_derivative(h_over_d)

    def __call__(self, h_over_d: Any) -> np.ndarray:
        """P0 at ``h_over_d``."""
        return self.evaluate(h_over_d).P0

    def derivative(self, h_over_d: Any) -> np.ndarray:
        """``dP0/d(h/d)`` at ``h_over_d``."""
        return self.value_and_derivative(h_over_d)[1]

    def to_dict(self) -> dict:
        return {
            "tip": self.tip.label(), "poisson": self.poisson, "tangential": self.tangential,
            "method": self.method, "error_estimate": self.error_estimate,
            "h_over_d_range": list(self.h_over_d_range), "tol": self.tol,
            "nodes_h_over_d": np.asarray(self.nodes_h_over_d).tolist(),
            "nodes_P0": np.asarray(self.nodes_P0).tolist(),
        }


def _depth_limit(tip: Tip) -> float:
    """Deepest h/d a tip admits (1 for a sphere, inf for the others)."""
    return 1.0 if tip.depth_limit_error(1.0) else float("inf")


def evaluate_P0(tip: Tip, h_over_d, poisson, *, tangential=True, method="auto", tol=1e-4,
                progress=False) -> P0Evaluation:
    """P0 at each ``h_over_d`` by the cheapest method that meets ``tol`` (``method="auto"``).

    A thin wrapper: ``P0Model.create(..., h_over_d_max=max(h_over_d)).evaluate(h_over_d)``.
    """
    values = np.asarray(h_over_d)
    if values.dtype.kind not in "iuf":
        raise ValueError(f"h_over_d must be numbers, got {h_over_d!r}")
    h = np.atleast_1d(values.astype(float))
    if h.size == 0 or np.any(~np.isfinite(h)) or np.any(h <= 0):
        raise ValueError(f"h_over_d must be positive and finite, got {h_over_d!r}")
    model = P0Model.create(tip, poisson, tangential=tangential, method=method, tol=tol,
                           h_over_d_max=float(h.max()), h_over_d_min=float(h.min()))
    return model.evaluate(h, progress=progress)
