"""The fit shared by ``fit_bluntness`` and ``fit_modulus``: window, least squares, intervals.

Parameters ``log d``, ``h0`` and ``log E*`` (each fitted or fixed); 95 % intervals by the
profile likelihood of :mod:`.uncertainty`; the drift rate's own uncertainty (when drift was
removed) added by refitting with the rate moved by one standard error; a window
systematic (d refitted on the lower part of the window, its shift beyond the statistics of
the nested fits) added in quadrature; parameters on
bounds and near-degenerate pairs flagged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .core import FitModel
from .prepare import MIN_FIT_POINTS, PreparedCurve
from .uncertainty import METHOD, fit_with_profile

__all__ = ["EngineResult", "run_fit", "window_points", "DEGENERATE_CORRELATION", "D_BOUNDS_NM"]

#: |correlation| of log d and log E* above which only E* sqrt(d) is determined.
DEGENERATE_CORRELATION = 0.98
#: Bounds of d (nm): a fit that ends on one is flagged, never returned silently.
D_BOUNDS_NM = (1e-2, 1e7)
E_BOUNDS_GPA = (1e-3, 2000.0)
Z95 = 1.959963984540054
#: The window check refits below this fraction of the window's largest load.
WINDOW_CHECK_FRACTION = 0.6


@dataclass(frozen=True)
class EngineResult:
    """Fitted values, errors (1-sigma equivalents of the 95 % intervals) and flags."""

    d_nm: float
    d_err_nm: float | None
    d_ci95_nm: tuple | None
    contact_nm: float
    contact_err_nm: float | None
    reduced_modulus_GPa: float
    reduced_modulus_err_GPa: float | None
    reduced_modulus_ci95_GPa: tuple | None
    residuals_mN: np.ndarray
    correlation: dict
    inflation: dict
    flags: tuple
    warnings: tuple
    error_method: str
    drift_contribution_nm: float | None
    window_contribution_nm: float | None
    degenerate: bool
    er_sqrt_d: float | None
    er_sqrt_d_rel_err: float | None
    success: bool
    #: The model the fit evaluated (its P0 lookup built once): pass it to
    #: :func:`~.pointwise.pointwise_bluntness` as ``p0`` to reuse the lookup.
    fit_model: FitModel | None = None


def window_points(prep: PreparedCurve, min_depth_nm, max_depth_nm):
    """Window points (depth, load, time or None, h0 guess), cut by depth past the guess."""
    depth, load = prep.depth_nm, prep.load_mN
    h0 = prep.contact_guess_nm
    keep = load > 0
    if min_depth_nm is not None:
        keep &= depth - h0 >= min_depth_nm
    if max_depth_nm is not None:
        keep &= depth - h0 <= max_depth_nm
    if np.count_nonzero(keep) < MIN_FIT_POINTS:
        raise ValueError(f"the elastic window is empty: {np.count_nonzero(keep)} points between "
                         f"{min_depth_nm} and {max_depth_nm} nm past the contact (need "
                         f"{MIN_FIT_POINTS})")
    time = None if prep.time_s is None else prep.time_s[keep]
    return depth[keep], load[keep], time, h0


def _solve(depth, load, model: FitModel, *, d0, E0, h0, fit_d, fit_contact, fit_modulus,
           profile, near_start: bool = False, errors: bool = True):
    names = [n for n, f in (("log_d", fit_d), ("h0", fit_contact), ("log_E", fit_modulus)) if f]
    if not names:
        raise ValueError("nothing to fit")
    if depth.size <= len(names) + 1:
        raise ValueError(f"{depth.size} points cannot fit {len(names)} parameters")
    scale = float(np.max(load))
    fixed = {"log_d": np.log(d0), "h0": h0, "log_E": np.log(E0)}
    index = {n: i for i, n in enumerate(names)}
    columns = [index.get(n) for n in ("log_d", "h0", "log_E")]

    def unpack(x):
        values = [fixed[n] if k is None else x[k] for n, k in zip(fixed, columns)]
        return np.exp(values[0]), values[1], np.exp(values[2])

    last: dict = {}

    def evaluate(x):
        # The optimiser asks for the residual and the Jacobian at the same point: one
        # model evaluation serves both.
        key = np.asarray(x, dtype=float).tobytes()
        if last.get("key") != key:
            d, c, E = unpack(x)
            h = depth - c
            P, S = model.load_and_stiffness(h, d, E)
            last.update(key=key, h=h, P=P, S=S)
        return last["h"], last["P"], last["S"]

    def residual(x):
        P = evaluate(x)[1]
        return (P - load) / scale

    def jacobian(x):
        # One length parameter d: P(h; d) = d^2 F(h/d), so dP/dlog d = 2 P - h S exactly;
        # dP/dh0 = -S, dP/dlog E* = P.
        h, P, S = evaluate(x)
        J = np.empty((depth.size, len(names)))
        for k, name in enumerate(names):
            J[:, k] = -S if name == "h0" else P if name == "log_E" else 2.0 * P - h * S
        J /= scale
        return J

    span = max(float(np.ptp(depth)), 1.0)
    lower = {"log_d": np.log(D_BOUNDS_NM[0]), "h0": float(np.min(depth)) - 5.0 * span,
             "log_E": np.log(E_BOUNDS_GPA[0])}
    upper = {"log_d": np.log(D_BOUNDS_NM[1]), "h0": float(np.max(depth)) - 1e-3,
             "log_E": np.log(E_BOUNDS_GPA[1])}
    fit = fit_with_profile(residual, names, [fixed[n] for n in names],
                           [lower[n] for n in names], [upper[n] for n in names],
                           profile=[n for n in profile if n in index], jac=jacobian,
                           near_start=near_start, errors=errors)
    d, c, E = unpack(fit.x)
    return fit, names, (d, c, E), scale, unpack


def run_fit(prep: PreparedCurve, depth, load, time, p0, tip, *, d0, E0, h0, fit_d=True,
            fit_contact=True, fit_modulus=False, window_check: bool = True) -> EngineResult:
    """Least squares of the model over the window with profile intervals and flags.

    ``p0`` is the :class:`~nanoindent_ase.model.P0Model` (or a
    :class:`~.p0.P0Lookup` of it built before); it is read through one lookup for the
    whole fit, its refits and the residuals.
    """
    model = FitModel.create(p0, tip)
    profile = [n for n, f in (("log_d", fit_d), ("log_E", fit_modulus)) if f]
    fit, names, (d, c, E), scale, unpack = _solve(
        depth, load, model, d0=d0, E0=E0, h0=h0, fit_d=fit_d, fit_contact=fit_contact,
        fit_modulus=fit_modulus, profile=profile)
    flags, warns = [], []
    labels = {"log_d": "d", "h0": "h0", "log_E": "E*"}
    for name in fit.at_bound:
        flags.append(f"{labels[name]} at bound")
        warns.append(f"{labels[name]} ended on its bound of the fit: the curve does not "
                     "determine it (check the units: loads in mN, depths in nm)")
    for name, ends in fit.open_ends.items():
        if ends and name not in fit.at_bound:
            flags.append(f"{labels[name]} interval open")
            warns.append(f"the 95 % interval of {labels[name]} reaches the bound of the fit "
                         f"({', '.join(ends)} end): {labels[name]} is only bounded on one side")

    def interval(name):
        if name not in fit.intervals:
            return None, None
        lo, hi = np.exp(fit.intervals[name])
        return (float(lo), float(hi)), float((hi - lo) / (2.0 * Z95))

    d_ci, d_err = interval("log_d")
    E_ci, E_err = interval("log_E")
    c_err = (float(np.sqrt(fit.covariance[names.index("h0"), names.index("h0")]))
             if "h0" in names else None)
    drift_part = None
    record = prep.drift
    if (record is not None and record.applied and record.rate_err_nm_per_s and time is not None
            and record.reference_time_s is not None and fit_d):
        # Drift rate one standard error higher: the depth moves by -err (t - t_ref).
        moved = depth - record.rate_err_nm_per_s * (time - record.reference_time_s)
        refit, *_ = _solve(moved, load, model, d0=d, E0=E, h0=c, fit_d=fit_d,
                           fit_contact=fit_contact, fit_modulus=fit_modulus, profile=(),
                           near_start=True, errors=False)  # its d alone is used
        d_moved = float(np.exp(refit.x[names.index("log_d")]))
        drift_part = abs(d_moved - d)
        if d_err is not None:
            d_err = float(np.hypot(d_err, drift_part))
            d_ci = (max(d_ci[0] - _widen(d_ci[0], d, drift_part), 0.0),
                    d_ci[1] + _widen(d_ci[1], d, drift_part))
    window_part = None
    sub = load <= WINDOW_CHECK_FRACTION * float(np.max(load))
    if window_check and fit_d and np.count_nonzero(sub) >= 4 * MIN_FIT_POINTS:
        # Model inadequacy shows as a d that moves with the window: refit on the lower
        # part and count the shift beyond what the statistics of the nested fits explain
        # (var(difference) = var(sub) - var(full) for nested least squares).
        shorter, *_ = _solve(depth[sub], load[sub], model, d0=d, E0=E, h0=c, fit_d=fit_d,
                             fit_contact=fit_contact, fit_modulus=fit_modulus, profile=(),
                             near_start=True)
        k = names.index("log_d")
        shift = float(np.exp(shorter.x[k])) - d
        expected = d * d * max(float(shorter.covariance[k, k] - fit.covariance[k, k]), 0.0)
        window_part = float(np.sqrt(max(shift * shift - expected, 0.0)))
        if d_err is not None and window_part > 0:
            d_err = float(np.hypot(d_err, window_part))
            d_ci = (max(d_ci[0] - _widen(d_ci[0], d, window_part), 0.0),
                    d_ci[1] + _widen(d_ci[1], d, window_part))
    correlation = {}
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            correlation[f"{labels[names[i]]}/{labels[names[j]]}"] = float(fit.correlation[i, j])
    degenerate = False
    er_sqrt_d = rel = None
    if fit_d and fit_modulus:
        i, j = names.index("log_d"), names.index("log_E")
        rho = float(fit.correlation[i, j])
        g = np.zeros(len(names))
        g[i], g[j] = 0.5, 1.0
        er_sqrt_d = float(E * np.sqrt(d))
        rel = float(np.sqrt(max(g @ fit.covariance @ g, 0.0)))
        if abs(rho) > DEGENERATE_CORRELATION:
            degenerate = True
            flags.append("degenerate")
            warns.append(f"d and E* are degenerate (correlation {rho:+.3f}): only E* sqrt(d) = "
                         f"{er_sqrt_d:.4g} GPa nm^0.5 (+- {100 * rel:.2g} %) is determined; fix "
                         "E* or reach deeper h/d where TD separates them")
    inflation = {labels[n]: float(t) for n, t in zip(names, fit.inflation)}
    residuals = load - model.load(depth - c, d, E)
    method = METHOD + (f"; drift-rate error added ({drift_part:.2g} nm)" if drift_part else "")
    if window_part:
        method += (f"; window systematic added ({window_part:.2g} nm: d refitted below "
                   f"{WINDOW_CHECK_FRACTION:g} of the window's load)")
    return EngineResult(float(d), d_err, d_ci, float(c), c_err, float(E), E_err, E_ci,
                        residuals, correlation, inflation, tuple(flags), tuple(warns), method,
                        drift_part, window_part, degenerate, er_sqrt_d, rel, fit.success, model)


def _widen(end: float, center: float, drift_part: float) -> float:
    """How far to move a 95 % interval end so that its distance from the centre grows in
    quadrature with 1.96 times the drift part."""
    half = abs(end - center)
    return float(np.hypot(half, Z95 * drift_part) - half)
