"""The unloading power law of Oliver and Pharr, its stiffness, epsilon and the creep term.

``P = B (h - h_f)^m`` is fitted to the part of an unloading between two fractions of its
peak load; the contact stiffness is ``S = dP/dh`` at the peak. Units: nm, mN, s.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.special import gammaln

__all__ = [
    "DEFAULT_FIT_RANGE",
    "MIN_FIT_POINTS",
    "UnloadingFit",
    "check_fit_range",
    "creep_term",
    "epsilon_from_m",
    "fit_unloading",
]

#: Fraction of the peak load over which the unloading is fitted by default (20 % to 95 %):
#: the top 5 % is left out (creep and the turning point), the foot below 20 % is where
#: the power law stops describing real unloadings.
DEFAULT_FIT_RANGE = (0.20, 0.95)
#: Fewer unloading points than this inside the fit range cannot pin three parameters.
MIN_FIT_POINTS = 8
#: Bounds of the exponent: 1 is a flat punch, 2 a cone; beyond 3 the fit is not a power law.
M_BOUNDS = (1.0, 3.0)


def check_fit_range(fit_range) -> tuple[float, float]:
    """The fit range as two fractions ``0 <= low < high <= 1`` of the peak load."""
    try:
        low, high = (float(x) for x in fit_range)
    except (TypeError, ValueError):
        raise ValueError(f"fit_range must be two fractions of Pmax, got {fit_range!r}") from None
    if not (0.0 <= low < high <= 1.0):
        raise ValueError(f"fit_range must satisfy 0 <= low < high <= 1, got {fit_range!r}")
    return low, high


def epsilon_from_m(m: float) -> float:
    """Pharr and Bolshakov's geometry factor for the unloading exponent ``m``.

    ``epsilon = m [1 - 2 Gamma(m / (2 (m - 1))) (m - 1) / (sqrt(pi) Gamma(1 / (2 (m - 1))))]``:
    0.75 for ``m = 1.5`` (paraboloid), 0.727 for ``m = 2`` (cone), 1 for ``m -> 1``
    (flat punch).
    """
    m = float(m)
    if not np.isfinite(m) or m <= 1.0:
        if m == 1.0:
            return 1.0
        raise ValueError(f"epsilon needs an unloading exponent m > 1, got {m!r}")
    x = 1.0 / (2.0 * (m - 1.0))
    ratio = np.exp(gammaln(m * x) - gammaln(x))
    return float(m * (1.0 - 2.0 * ratio * (m - 1.0) / np.sqrt(np.pi)))


@dataclass(frozen=True)
class UnloadingFit:
    """A power-law fit ``P = B (h - h_f)^m`` to one unloading.

    Attributes
    ----------
    hmax_nm, Pmax_mN : float
        Depth and load at the start of the unloading (end of the hold).
    B, final_depth_nm, m : float
        Fitted parameters of ``P = B (h - h_f)^m``: ``B`` in mN / nm^m, the final
        (residual) depth ``h_f`` in nm, the exponent.
    S_mN_per_nm, S_err_mN_per_nm : float
        ``dP/dh`` at ``hmax`` and its standard error from the fit's covariance (the
        residuals of a smooth unloading are correlated, so this is a lower bound).
    m_err, final_depth_err_nm : float
        Standard errors of ``m`` and ``h_f``.
    fit_range : tuple of float
        Fractions of ``Pmax`` that bounded the fitted points.
    n_points : int
        Points fitted.
    rms_relative : float
        Root-mean-square residual over ``Pmax``.
    m_at_bound : bool
        The exponent ran to a bound of :data:`M_BOUNDS` (the power law does not fit).
    """

    hmax_nm: float
    Pmax_mN: float
    B: float
    final_depth_nm: float
    m: float
    S_mN_per_nm: float
    S_err_mN_per_nm: float
    m_err: float
    final_depth_err_nm: float
    fit_range: tuple[float, float]
    n_points: int
    rms_relative: float
    m_at_bound: bool

    def load(self, depth_nm) -> np.ndarray:
        """The fitted power law at ``depth_nm`` (zero below ``h_f``)."""
        x = np.clip(np.asarray(depth_nm, dtype=float) - self.final_depth_nm, 0.0, None)
        return self.B * x**self.m

    def to_dict(self) -> dict:
        """Plain-type dictionary (JSON-ready)."""
        out = asdict(self)
        out["fit_range"] = list(self.fit_range)
        return out

    @classmethod
    def from_dict(cls, data) -> UnloadingFit:
        """Inverse of :meth:`to_dict` (a dict written before the rename, with ``hf_nm``
        and ``hf_err_nm``, is read too)."""
        values = dict(data)
        for old, new in (("hf_nm", "final_depth_nm"), ("hf_err_nm", "final_depth_err_nm")):
            if old in values:
                values.setdefault(new, values.pop(old))
        values["fit_range"] = tuple(values["fit_range"])
        return cls(**values)


def fit_unloading(depth_nm, load_mN, *, fit_range=DEFAULT_FIT_RANGE) -> UnloadingFit:
    """Fit the Oliver-Pharr power law to one unloading.

    Parameters
    ----------
    depth_nm, load_mN : array_like
        The unloading, starting at the peak (first point = ``hmax``, ``Pmax``).
    fit_range : (float, float)
        Fractions of ``Pmax``: only points with ``low Pmax <= P <= high Pmax`` are fitted.

    Raises
    ------
    ValueError
        If fewer than :data:`MIN_FIT_POINTS` points fall in the fit range, or the
        unloading has no depth span.
    """
    low, high = check_fit_range(fit_range)
    depth = np.asarray(depth_nm, dtype=float)
    load = np.asarray(load_mN, dtype=float)
    if depth.size == 0 or depth.shape != load.shape:
        raise ValueError("the unloading needs equal, non-empty depth and load arrays")
    hmax, pmax = float(depth[0]), float(load[0])
    if not pmax > 0:
        raise ValueError(f"the unloading starts at a non-positive load ({pmax:.4g} mN)")
    inside = (load >= low * pmax) & (load <= high * pmax)
    n = int(np.count_nonzero(inside))
    if n < MIN_FIT_POINTS:
        raise ValueError(
            f"unloading too short to fit: {n} points between {100 * low:g} and "
            f"{100 * high:g} % of Pmax = {pmax:.4g} mN (need {MIN_FIT_POINTS})"
        )
    h, p = depth[inside], load[inside]
    span = float(hmax - h.min())
    if not span > 0:
        raise ValueError("the unloading does not recede in depth: no stiffness to fit")
    # Start: m = 1.5 and hf from the slope of the upper third of the fitted points.
    upper = p >= np.quantile(p, 2.0 / 3.0)
    slope = np.polyfit(h[upper], p[upper], 1)[0] if np.count_nonzero(upper) >= 2 else 0.0
    hf0 = hmax - 1.5 * pmax / slope if slope > 0 else h.min() - span
    hf_max = float(h.min()) - 1e-6 * max(span, 1e-9)
    hf0 = min(hf0, hf_max - 1e-3 * span)
    scale_h = max(hmax - hf0, 1e-9)

    # P = P1 ((h - hf) / (hmax - hf))^m with P1 the load at hmax: well conditioned.
    def model(params):
        p1, hf, m = params
        x = np.clip((h - hf) / (hmax - hf), 1e-12, None)
        return p1 * x**m

    def residual(params):
        return (model(params) - p) / pmax

    start = np.array([pmax, hf0, 1.5])
    lower = np.array([0.0, hf0 - 50.0 * scale_h, M_BOUNDS[0]])
    upper_b = np.array([np.inf, hf_max, M_BOUNDS[1]])
    start = np.clip(start, lower + 1e-12, upper_b - 1e-12)
    fit = least_squares(residual, start, bounds=(lower, upper_b), x_scale=[pmax, scale_h, 1.0])
    p1, hf, m = (float(v) for v in fit.x)
    dof = max(n - 3, 1)
    s2 = float(np.sum(fit.fun**2)) / dof * pmax**2
    jac = fit.jac * pmax
    try:
        cov = np.linalg.inv(jac.T @ jac) * s2
    except np.linalg.LinAlgError:
        cov = np.full((3, 3), np.nan)
    stiffness = m * p1 / (hmax - hf)
    # dS/d(p1, hf, m)
    grad = np.array([m / (hmax - hf), m * p1 / (hmax - hf) ** 2, p1 / (hmax - hf)])
    s_err = float(np.sqrt(max(grad @ cov @ grad, 0.0)))
    at_bound = bool(np.isclose(m, M_BOUNDS[0], atol=1e-6) or np.isclose(m, M_BOUNDS[1], atol=1e-6))
    return UnloadingFit(
        hmax_nm=hmax,
        Pmax_mN=pmax,
        B=p1 / (hmax - hf) ** m,
        final_depth_nm=hf,
        m=m,
        S_mN_per_nm=float(stiffness),
        S_err_mN_per_nm=s_err,
        m_err=float(np.sqrt(max(cov[2, 2], 0.0))),
        final_depth_err_nm=float(np.sqrt(max(cov[1, 1], 0.0))),
        fit_range=(low, high),
        n_points=n,
        rms_relative=float(np.sqrt(np.mean(fit.fun**2))),
        m_at_bound=at_bound,
    )


def _rate(time_s: np.ndarray, values: np.ndarray) -> float:
    """Slope of ``values`` against time by least squares (NaN with < 3 points)."""
    if time_s.size < 3 or np.ptp(time_s) <= 0:
        return float("nan")
    return float(np.polyfit(time_s, values, 1)[0])


def creep_term(hold_time_s, hold_depth_nm, unload_time_s, unload_load_mN, *,
               hold_fraction: float = 1.0 / 3.0,
               unload_range: tuple[float, float] = (0.8, 0.98)) -> tuple[float, float]:
    """Feng and Ngan's creep term ``hdot_hold / |Pdot_unload|`` (nm/mN) and the creep rate.

    ``1/S_e = 1/S_u + hdot_h / |Pdot_u|`` (Feng and Ngan, J. Mater. Res. 17, 660 (2002)):
    ``hdot_h`` is the depth rate at the end of the hold (a line through its last
    ``hold_fraction`` of the hold time, at least 3 points), ``Pdot_u`` the load rate at
    the start of the unloading (a line through the points between ``unload_range`` of
    the first load, at least 3). Returns ``(term, hdot_nm_per_s)``, NaN where a rate
    cannot be measured.
    """
    th, hh = np.asarray(hold_time_s, float), np.asarray(hold_depth_nm, float)
    tu, pu = np.asarray(unload_time_s, float), np.asarray(unload_load_mN, float)
    if th.size < 3 or tu.size < 3:
        return float("nan"), float("nan")
    late = th >= th[-1] - hold_fraction * (th[-1] - th[0])
    if np.count_nonzero(late) < 3:
        late = np.arange(th.size) >= th.size - 3
    hdot = _rate(th[late], hh[late])
    early = (pu >= unload_range[0] * pu[0]) & (pu <= unload_range[1] * pu[0])
    if np.count_nonzero(early) < 3:
        early = np.arange(tu.size) < 3
    pdot = _rate(tu[early], pu[early])
    if not (np.isfinite(hdot) and np.isfinite(pdot)) or pdot >= 0:
        return float("nan"), hdot
    return float(hdot / abs(pdot)), hdot
