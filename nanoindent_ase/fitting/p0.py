"""P0 for the fits: the model layer's :class:`~nanoindent_ase.model.P0Model`, evaluated
without range errors while an optimiser explores.

A fit evaluates the model at thousands of (depth, bluntness) pairs, so P0 must be cheap:
the shipped table where the tip has one, else a BEM spline (``method="spline"``, built
once per tip, Poisson ratio and model; pass it back in with ``p0_model=`` to reuse it).
"""

from __future__ import annotations

import numpy as np

from ..model import P0Model
from ..model.universal import table_for
from ..tips import BluntedBerkovich, Tip, as_tip

__all__ = ["DEFAULT_MAX_H_OVER_D", "fit_p0_model", "p0_and_slope", "resolve_tip"]

#: Largest h/d a BEM spline covers by default (tungsten reaches h/d ~ 4-7).
DEFAULT_MAX_H_OVER_D = 8.0
_TINY = 1e-9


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


def p0_and_slope(model: P0Model, h_over_d) -> tuple[np.ndarray, np.ndarray]:
    """``(P0, dP0/d(h/d))`` at ``h_over_d`` clipped into the model's range (an optimiser
    may step outside; the fits check the final point and warn)."""
    x = np.asarray(h_over_d, dtype=float)
    low, high = model.h_over_d_range
    clipped = np.clip(x, max(low, _TINY), high if np.isfinite(high) else None)
    evaluation = model.evaluate(clipped.ravel())
    P0 = np.reshape(evaluation.P0, x.shape)
    slope = evaluation.dP0_dh_over_d
    slope = np.zeros(x.shape) if slope is None else np.reshape(slope, x.shape)
    return P0, np.where(clipped == x, slope, 0.0)
