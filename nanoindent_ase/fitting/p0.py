"""P0 for the fits: the model layer's :class:`~nanoindent_ase.model.P0Model`, evaluated
without range errors while an optimiser explores.

A fit evaluates the model at thousands of (depth, bluntness) pairs, so P0 must be cheap:
the shipped table where the tip has one, else a BEM spline (``method="spline"``, built
once per tip, Poisson ratio and model; pass it back in with ``p0_model=`` to reuse it).
Inside one fit the model is read through a :class:`P0Lookup`: a cubic Hermite table of
the model's own values and slopes, uniform in ``ln(h/d)``, built with one call of
:meth:`~nanoindent_ase.model.P0Model.value_and_derivative` and then evaluated by array
arithmetic alone (no range checks, no spline search per evaluation).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model import P0Model
from ..model.universal import table_for
from ..tips import BluntedBerkovich, Tip, as_tip
from ..tips.base import MAX_DEPTH_OVER_LENGTH

__all__ = ["DEFAULT_MAX_H_OVER_D", "fit_p0_model", "p0_and_slope", "resolve_tip",
           "P0Lookup", "p0_lookup", "LOOKUP_STEP", "split_p0"]

#: Largest h/d a BEM spline covers by default (tungsten reaches h/d ~ 4-7).
DEFAULT_MAX_H_OVER_D = 8.0
_TINY = 1e-9
#: Node spacing of a :class:`P0Lookup` in ln(h/d). Cubic Hermite interpolation of a
#: smooth P0 errs by about ``step^4 / 384`` times its fourth ln-derivative: below 1e-9 of
#: P0 for the shipped tables (measured against the model in tests/test_fitting_engine.py).
LOOKUP_STEP = 0.01


def resolve_tip(tip) -> Tip:
    """A Tip with a length parameter from None (the paper's tip), a Tip or a tip name."""
    obj = as_tip(tip, "tip", default=BluntedBerkovich())
    if not obj.has_length_parameter:
        raise ValueError(f"tip {obj.label()} has no bluntness to fit (self-similar tip)")
    return obj


def fit_p0_model(tip: Tip, poisson: float, *, tangential: bool,
                 h_over_d_max: float | None = None, nodes: int = 13) -> P0Model:
    """The table where ``tip`` has one, else a BEM spline up to ``h_over_d_max``."""
    if table_for(tip) is not None:
        return P0Model.create(tip, poisson, tangential=tangential, method="table")
    limit = DEFAULT_MAX_H_OVER_D if h_over_d_max is None else float(h_over_d_max)
    return P0Model.create(tip, poisson, tangential=tangential, method="spline",
                          h_over_d_max=limit, nodes=nodes)


def _clip_range(model: P0Model) -> tuple[float, float]:
    """The ``h/d`` interval an optimiser's depths are clipped into (``high`` may be inf)."""
    low, high = model.h_over_d_range
    return max(float(low), _TINY), float(high)


def p0_and_slope(model: P0Model, h_over_d) -> tuple[np.ndarray, np.ndarray]:
    """``(P0, dP0/d(h/d))`` at ``h_over_d`` clipped into the model's range (an optimiser
    may step outside; the fits check the final point and warn)."""
    x = np.asarray(h_over_d, dtype=float)
    low, high = _clip_range(model)
    clipped = np.clip(x, low, high if np.isfinite(high) else None)
    evaluation = model.evaluate(clipped.ravel())
    P0 = np.reshape(evaluation.P0, x.shape)
    slope = evaluation.dP0_dh_over_d
    slope = np.zeros(x.shape) if slope is None else np.reshape(slope, x.shape)
    return P0, np.where(clipped == x, slope, 0.0)


@dataclass(frozen=True)
class P0Lookup:
    """``P0(h/d)`` and its slope of one :class:`~nanoindent_ase.model.P0Model` for the
    inner loop of a fit, with :func:`p0_and_slope`'s clipping.

    Between nodes ``t_k = ln(h/d)_k`` (spacing ``step``) the cubic Hermite polynomial of
    the model's P0 and ``dP0/dt`` at both ends, stored as power coefficients in the local
    coordinate ``s = (t - t_k) / step``. Depths beyond the table (a model without an upper
    end, past the deepest h/d a tip admits) and models that solve the BEM per call are
    read from the model directly.

    Attributes
    ----------
    model : P0Model
    low, clip_high : float
        The clipping range of ``h/d`` (:func:`p0_and_slope`'s; ``clip_high`` may be inf).
    high : float
        Deepest node of the Hermite table.
    log_low, step : float
        First node and spacing in ``ln(h/d)``.
    coefficients : ndarray, shape (4, n_intervals)
        ``a + b s + c s^2 + e s^3`` per interval (no intervals: read directly).
    """

    model: P0Model
    low: float
    clip_high: float
    high: float
    log_low: float = 0.0
    step: float = LOOKUP_STEP
    coefficients: np.ndarray = field(repr=False, default_factory=lambda: np.empty((4, 0)))

    @property
    def direct(self) -> bool:
        """True when the model is evaluated directly (no Hermite table)."""
        return self.coefficients.shape[1] == 0

    def value_and_slope(self, h_over_d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(P0, dP0/d(h/d))`` at ``h_over_d`` (a float array, any shape), clipped into
        ``[low, high]`` with a zero slope where clipped, as :func:`p0_and_slope`."""
        value, slope = self._lookup(h_over_d, True)
        assert slope is not None
        return value, slope

    def value(self, h_over_d: np.ndarray) -> np.ndarray:
        """P0 alone at ``h_over_d`` (clipped as :meth:`value_and_slope`)."""
        return self._lookup(h_over_d, False)[0]

    def _lookup(self, h_over_d, with_slope: bool) -> tuple[np.ndarray, np.ndarray | None]:
        if self.direct:
            return p0_and_slope(self.model, h_over_d)
        x = np.asarray(h_over_d, dtype=float)
        low, high = float(x.min()), float(x.max())
        inside = low >= self.low and high <= self.clip_high
        clipped = x if inside else np.clip(x, self.low, self.clip_high)
        u = np.log(clipped if high <= self.high else np.minimum(clipped, self.high))
        u -= self.log_low
        u *= 1.0 / self.step
        index = u.astype(np.intp)
        # Always clipped: an h/d within rounding below the top node can give u equal to
        # the number of intervals (u >= 0 as clipped >= low, log_low = log(low)).
        np.minimum(index, self.coefficients.shape[1] - 1, out=index)
        s = u - index
        a, b, c, e = (row.take(index) for row in self.coefficients)
        value = e * s
        value += c
        value *= s
        value += b
        value *= s
        value += a
        slope = None
        if with_slope:
            slope = 3.0 * e  # dP0/ds, then dP0/d(h/d) = dP0/ds / (step h/d)
            slope *= s
            slope += 2.0 * c
            slope *= s
            slope += b
            slope /= clipped
            slope *= 1.0 / self.step
        if high > self.high and self.clip_high > self.high:
            beyond = clipped > self.high  # past the table: the model itself
            if beyond.any():
                P0, dP0 = p0_and_slope(self.model, clipped[beyond])
                value[beyond] = P0
                if slope is not None:
                    slope[beyond] = dP0
        if slope is not None and not inside:
            slope[clipped != x] = 0.0
        return value, slope


def p0_lookup(model: P0Model, *, step: float = LOOKUP_STEP) -> P0Lookup:
    """A :class:`P0Lookup` of ``model``: one evaluation of the model at its nodes.

    Tables, formulas and BEM splines get the Hermite table up to the model's range or
    the deepest h/d a tip admits (:data:`~nanoindent_ase.tips.base.MAX_DEPTH_OVER_LENGTH`);
    the per-call BEM methods are read directly.
    """
    low, clip_high = _clip_range(model)
    high = min(clip_high, MAX_DEPTH_OVER_LENGTH)
    if model.method not in ("table", "formula", "spline") or not high > low:
        return P0Lookup(model, low, clip_high, clip_high)
    log_low, log_high = float(np.log(low)), float(np.log(high))
    intervals = max(int(np.ceil((log_high - log_low) / step)), 1)
    step = (log_high - log_low) / intervals
    nodes = np.exp(log_low + step * np.arange(intervals + 1))
    nodes[0], nodes[-1] = low, high  # exactly the range, whatever exp's rounding
    P0, dP0 = model.value_and_derivative(nodes)
    f = np.asarray(P0, dtype=float)
    g = np.asarray(dP0, dtype=float) * nodes * step  # dP0/ds at the nodes
    f0, f1, g0, g1 = f[:-1], f[1:], g[:-1], g[1:]
    coefficients = np.array([f0, g0, 3.0 * (f1 - f0) - 2.0 * g0 - g1,
                             2.0 * (f0 - f1) + g0 + g1])  # each row contiguous
    coefficients.setflags(write=False)
    return P0Lookup(model, low, clip_high, high, log_low, step, coefficients)


def split_p0(p0: P0Model | P0Lookup) -> tuple[P0Model, P0Model | P0Lookup]:
    """``(model, for_the_fit)`` of what a caller passed as ``p0_model``: a model is both;
    a :class:`P0Lookup` (built once with :func:`p0_lookup` for a batch of curves of one
    tip, Poisson ratio and TD choice) gives its model (range, method, stated error) and
    itself, so the fit does not build the lookup again."""
    return (p0.model, p0) if isinstance(p0, P0Lookup) else (p0, p0)
