"""Pointwise bluntness (the paper's Fig. 5): ``d_i`` at each depth, and its plateau.

At each depth ``h_i`` the ``d_i`` whose model load matches the measured one (well within
0.5 %); ``d_i`` is roughly constant above the *limit displacement* and is averaged over
that plateau (Table 2).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..tips import BluntedBerkovich, as_tip
from .core import FitModel
from .p0 import DEFAULT_MAX_H_OVER_D

__all__ = ["PointwiseBluntness", "pointwise_bluntness", "limit_displacement"]

#: Largest condition number of a window's 3 x 3 normal matrix (depths scaled to [-1, 1])
#: solved for its quadratic; beyond it the window is degenerate (fewer than three
#: distinct depths) and the load is interpolated.
MAX_NORMAL_CONDITION = 1e10


@dataclass(frozen=True)
class PointwiseBluntness:
    """``d_i`` at depths ``h_i`` (relative to the contact point), as in the paper's Fig. 5.

    Attributes
    ----------
    depth_nm, load_mN : ndarray
        ``h_i`` and the measured load there (locally smoothed for dense data).
    d_nm : ndarray
        Matching bluntness (NaN where no ``d`` in range matches).
    mismatch : ndarray
        ``|P_model(h_i; d_i) - P_i| / P_i`` (the paper requires < 0.5 %).
    limit_displacement_nm : float
        Smallest ``h_i`` from which ``d_i`` stays within ``plateau_tolerance`` of the
        plateau mean (NaN if there is no plateau).
    plateau : ndarray of bool
        The ``h_i`` averaged over.
    d_plateau_nm, d_plateau_err_nm : float
        Plateau mean and its standard error.
    trend_per_nm : float
        Relative slope ``(dd/dh)/d`` over the plateau (flat for an adequate model).
    growth : float
        Relative change of the fitted ``d`` line across the plateau.
    plateau_tolerance : float
    """

    depth_nm: np.ndarray
    load_mN: np.ndarray
    d_nm: np.ndarray
    mismatch: np.ndarray
    limit_displacement_nm: float
    plateau: np.ndarray
    d_plateau_nm: float
    d_plateau_err_nm: float
    trend_per_nm: float
    growth: float
    plateau_tolerance: float

    def to_dict(self) -> dict:
        out = asdict(self)
        for key in ("depth_nm", "load_mN", "d_nm", "mismatch", "plateau"):
            out[key] = np.asarray(out[key]).tolist()
        return out

    @classmethod
    def from_dict(cls, data: dict) -> PointwiseBluntness:
        values = dict(data)
        for key in ("depth_nm", "load_mN", "d_nm", "mismatch"):
            values[key] = np.asarray(values[key], dtype=float)
        values["plateau"] = np.asarray(values["plateau"], dtype=bool)
        return cls(**values)


def _local_load(depth, load, at, half_width):
    """Measured load at ``at``: quadratic least squares within ``half_width`` (at least 7
    points at three or more distinct depths; else linear interpolation), every depth at
    once.

    The points of each window, centred on its depth and scaled by ``half_width``, are
    gathered into one padded array; the 3 x 3 normal equations of all windows are solved
    together.
    """
    at = np.asarray(at, dtype=float)
    order = np.argsort(depth)
    ds, ls = depth[order], load[order]
    out = np.interp(at, ds, ls)
    if at.size == 0 or ds.size == 0:
        return out
    # Candidate ranges a little wider than the window; the window itself is then
    # |depth - h| <= half_width, as the points are compared.
    slack = 1e-9 * (abs(half_width) + np.abs(at))
    first = np.searchsorted(ds, at - half_width - slack, "left")
    last = np.searchsorted(ds, at + half_width + slack, "right")
    width = int(np.max(last - first))
    if width < 7:
        return out
    index = first[:, None] + np.arange(width)
    inside = index < last[:, None]
    index = np.minimum(index, ds.size - 1)
    offset = ds[index] - at[:, None]
    inside &= np.abs(offset) <= half_width
    fitted = np.count_nonzero(inside, axis=1) >= 7
    if not fitted.any():
        return out
    u = np.where(inside, offset / half_width, 0.0)[fitted]
    w = inside[fitted].astype(float)
    y = np.where(inside, ls[index], 0.0)[fitted]
    powers = [w, w * u]
    for _ in range(3):
        powers.append(powers[-1] * u)
    moments = np.stack([p.sum(axis=1) for p in powers], axis=1)  # sum w u^k, k = 0..4
    normal = np.stack([moments[:, k:k + 3] for k in range(3)], axis=1)
    rhs = np.stack([(y * powers[k]).sum(axis=1) for k in range(3)], axis=1)
    # A window with fewer than three distinct depths (a plateau, quantised depths) has a
    # singular or ill-conditioned normal matrix: it keeps the interpolated load.
    solvable = np.linalg.cond(normal) < MAX_NORMAL_CONDITION
    rows = np.flatnonzero(fitted)[solvable]
    if rows.size:
        # the value at u = 0
        out[rows] = np.linalg.solve(normal[solvable], rhs[solvable, :, None])[:, 0, 0]
    return out


def limit_displacement(depth_nm, d_nm, *, tolerance: float = 0.02, min_points: int = 3):
    """``(h_limit, plateau mask)``: the smallest ``h_i`` from which every ``d_j`` (j >= i)
    lies within ``tolerance`` of their mean; ``(nan, all False)`` if none."""
    h = np.asarray(depth_nm, dtype=float)
    d = np.asarray(d_nm, dtype=float)
    ok = np.isfinite(d)
    idx = np.flatnonzero(ok)
    mask = np.zeros(h.size, dtype=bool)
    for k in range(max(idx.size - min_points + 1, 0)):
        sel = idx[k:]
        mean = float(np.mean(d[sel]))
        if np.max(np.abs(d[sel] / mean - 1.0)) <= tolerance:
            mask[sel] = True
            return float(h[sel[0]]), mask
    return float("nan"), mask


#: Bisection steps taken per model evaluation (the midpoints of all of them at once).
_STEPS_PER_EVALUATION = 4


def _bisect(f, a: np.ndarray, b: np.ndarray, fa: np.ndarray,
            iterations: int) -> tuple[np.ndarray, np.ndarray]:
    """``iterations`` bisections of ``[a, b]`` for the sign change of ``f``, elementwise.

    Each evaluation of ``f`` takes the ``2^k - 1`` points that ``k`` bisection steps could
    visit (:data:`_STEPS_PER_EVALUATION`), and the steps then walk them: the same brackets
    as one midpoint per evaluation, with a quarter of the calls (each call's cost is
    mostly its fixed overhead on a few dozen depths).
    """
    parts = 2 ** _STEPS_PER_EVALUATION
    fractions = np.arange(1, parts) / parts
    columns = np.arange(a.size)
    done = 0
    while done < iterations:
        steps = min(_STEPS_PER_EVALUATION, iterations - done)
        grid = a + fractions[:, None] * (b - a)  # row k - 1: a + k (b - a) / parts
        values = f(grid)
        # Which grid points have the sign of f(a), for every point at once; the walk
        # then reads it by flat index (row mid - 1 of column j at (mid - 1) n + j).
        same = (np.sign(values) == np.sign(fa)).ravel()
        low = np.zeros(a.size, dtype=np.intp)  # the bracket [low, high] in 1/parts widths
        high = np.full(a.size, parts, dtype=np.intp)
        for _ in range(steps):
            mid = (low + high) // 2
            left = same.take((mid - 1) * a.size + columns)
            np.copyto(low, mid, where=left)
            np.copyto(high, mid, where=~left)
        moved, row_low = low > 0, np.maximum(low - 1, 0)
        row_high = np.minimum(high, parts - 1) - 1
        fa = np.where(moved, values[row_low, columns], fa)
        a, b = (np.where(moved, grid[row_low, columns], a),
                np.where(high < parts, grid[row_high, columns], b))
        done += steps
    return a, b


def pointwise_bluntness(depth_nm, load_mN, reduced_modulus_GPa, p0, *, depths_nm=None,
                        step_nm: float = 2.5, smoothing_nm: float | None = None,
                        plateau_tolerance: float | None = None,
                        max_h_over_d: float = DEFAULT_MAX_H_OVER_D,
                        tip=None, d_guess_nm: float | None = None) -> PointwiseBluntness:
    """Fig. 5: ``d_i`` at each depth (depths already relative to the contact point).

    ``p0`` is the :class:`~nanoindent_ase.model.P0Model` (or a
    :class:`~.p0.P0Lookup` or :class:`~.core.FitModel` built from it before).

    Sparse data (<= 60 points) are matched point by point; dense measured data at depths
    ``step_nm, 2 step_nm, ...`` (the paper's 2.5 nm), the load there taken from a local
    quadratic fit over ``+- smoothing_nm`` (default ``step_nm / 2``).
    ``plateau_tolerance`` defaults to the larger of 2 % and three times the point-to-point
    scatter of ``d_i`` in the deeper half. ``d_guess_nm`` (e.g. the global fit's d) narrows
    the search where every depth's d lies within a factor 20 of it.
    """
    depth = np.asarray(depth_nm, dtype=float)
    load = np.asarray(load_mN, dtype=float)
    positive = (depth > 0) & (load > 0)
    if depths_nm is not None:
        h = np.asarray(depths_nm, dtype=float)
        h = h[(h > 0) & (h <= depth.max())]
        P = _local_load(depth[positive], load[positive], h, smoothing_nm or step_nm / 2)
    elif np.count_nonzero(positive) <= 60:
        h, P = depth[positive], load[positive]
    else:
        if not step_nm > 0:
            raise ValueError(f"step_nm must be positive, got {step_nm!r}")
        h = np.arange(step_nm, depth[positive].max() + 1e-9, step_nm)
        P = _local_load(depth[positive], load[positive], h, smoothing_nm or step_nm / 2)
    if h.size < 3:
        raise ValueError(f"only {h.size} depths for the pointwise fit; need 3")
    d = np.full(h.size, np.nan)
    mismatch = np.full(h.size, np.nan)
    # Bisection in log d at every depth at once (the load grows with d at fixed depth).
    valid = P > 0
    hv, Pv = h[valid], P[valid]

    if isinstance(p0, FitModel):
        if tip is None:
            tip = p0.tip
        elif as_tip(tip, "tip") != p0.tip:
            raise ValueError(f"tip {as_tip(tip, 'tip').label()} differs from the tip "
                             f"{p0.tip.label()} of the FitModel passed as p0")
    tip = as_tip(tip, "tip", default=BluntedBerkovich())
    if tip.characteristic_length_nm(1.0) != 1.0:
        raise ValueError(f"tip {tip.label()} carries its own length: no bluntness to match")
    model = p0 if isinstance(p0, FitModel) else FitModel.create(p0, tip)

    def f(log_d):
        # One length parameter: P(h; d) = d^2 P(h/d; 1), so every depth's d at once.
        d = np.exp(log_d)
        return model.load(hv / d, 1.0, reduced_modulus_GPa) * d ** 2 / Pv - 1.0

    a = (np.log(hv / max_h_over_d) + 1e-9 if np.isfinite(max_h_over_d)
         else np.log(1e-3 * hv))
    b = np.full(hv.size, np.log(1e7))
    iterations = 48
    if d_guess_nm is not None and np.isfinite(d_guess_nm) and d_guess_nm > 0:
        # A bracket of a factor 20 around the global d: half the bisections.
        a = np.maximum(a, np.log(d_guess_nm) - 3.0)
        b = np.minimum(b, np.log(d_guess_nm) + 3.0)
        iterations = 28
    fa, fb = f(a), f(b)
    if d_guess_nm is not None and not np.all(fa * fb <= 0):
        return pointwise_bluntness(depth_nm, load_mN, reduced_modulus_GPa, model,
                                   depths_nm=depths_nm, step_nm=step_nm,
                                   smoothing_nm=smoothing_nm,
                                   plateau_tolerance=plateau_tolerance,
                                   max_h_over_d=max_h_over_d, tip=tip)
    bracketed = fa * fb <= 0
    a, b = _bisect(f, a, b, fa, iterations)
    root = 0.5 * (a + b)
    dv = np.where(bracketed, np.exp(root), np.nan)
    mv = np.where(bracketed, np.abs(f(root)), np.nan)
    d[valid], mismatch[valid] = dv, mv
    finite = np.isfinite(d)
    if plateau_tolerance is None:
        deep = d[finite][np.count_nonzero(finite) // 2:]
        scatter = (1.4826 * np.median(np.abs(np.diff(deep))) / np.sqrt(2) / np.mean(deep)
                   if deep.size >= 3 else 0.0)
        plateau_tolerance = max(0.02, 3.0 * scatter)
    h_lim, mask = limit_displacement(h, d, tolerance=plateau_tolerance)
    if not mask.any():
        mask = finite.copy()
    dp = d[mask]
    mean = float(np.mean(dp)) if dp.size else float("nan")
    err = float(np.std(dp, ddof=1) / np.sqrt(dp.size)) if dp.size > 1 else float("nan")
    if dp.size >= 2:
        slope = float(np.polyfit(h[mask], dp, 1)[0])
        trend = slope / mean
        growth = slope * float(np.ptp(h[mask])) / mean
    else:
        trend = growth = float("nan")
    return PointwiseBluntness(h, P, d, mismatch, h_lim, mask, mean, err, trend, growth,
                              float(plateau_tolerance))
