"""Least squares with honest intervals: profile likelihood, inflated for correlated residuals.

Measured loading curves have hundreds of points whose residuals are not independent (a
model that is slightly wrong, drift, vibration), so ``s^2 (J^T J)^-1`` understates the
errors by the square root of the residuals' correlation length. Here:

1. the full fit (scipy ``least_squares``, trust region with bounds, parameters ``log d``,
   ``h0``, ``log E*`` as fitted);
2. the variance inflation ``tau_j`` of each parameter from a heteroscedasticity- and
   autocorrelation-consistent (Newey-West, Bartlett weights) covariance against the
   naive one, the bandwidth set by where the residuals' autocorrelation dies out;
3. the 95 % interval of each reported parameter from its profile: the values where the
   residual sum of squares, minimised over the other parameters, rises by
   ``chi2_1(0.95) s^2 tau_j``. Asymmetric intervals, and the correlation with ``h0`` and
   ``E*``, are therefore in it. An interval that reaches a bound is flagged.

Why not lmfit: its ``conf_interval`` is also a profile, but it assumes independent
residuals (no inflation for correlated ones), refits from scratch at many trial values
(slow for 14 tests in a second) and adds a dependency; scipy's ``least_squares`` with this
profile does the same job with exact Jacobians, a few inner fits per end, and the HAC
factor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.fft import irfft, next_fast_len, rfft
from scipy.optimize import least_squares

__all__ = ["ProfileFit", "fit_with_profile", "CHI2_95", "autocorrelation_inflation",
           "gauss_newton"]

#: chi^2 quantile for one parameter at 95 %.
CHI2_95 = 3.841458820694124
#: Gauss-Newton steps a fit from a rough start may take before the trust region decides.
START_ITERATIONS = 12
METHOD = ("profile likelihood (95 %), threshold inflated by the Newey-West variance factor of "
          "correlated residuals")


@dataclass(frozen=True)
class ProfileFit:
    """Result of :func:`fit_with_profile` (parameters in the fit's own coordinates).

    Attributes
    ----------
    names : tuple of str
    x : ndarray
        Best-fit parameters.
    covariance : ndarray
        Newey-West (HAC) covariance of ``x``.
    correlation : ndarray
    inflation : ndarray
        Variance factor ``tau_j`` of each parameter (1 for independent residuals).
    intervals : dict
        ``name -> (lo, hi)`` 95 % profile intervals, for the names asked.
    open_ends : dict
        ``name -> list`` of the ends ("lower"/"upper") that reached a bound.
    at_bound : tuple of str
        Parameters whose best fit sits on a bound.
    residuals : ndarray
        Scaled residuals at the best fit.
    rss, s2 : float
    bandwidth : int
        Lags in the HAC estimate.
    success : bool
    message : str
    """

    names: tuple
    x: np.ndarray
    covariance: np.ndarray
    correlation: np.ndarray
    inflation: np.ndarray
    intervals: dict
    open_ends: dict
    at_bound: tuple
    residuals: np.ndarray
    rss: float
    s2: float
    bandwidth: int
    success: bool
    message: str
    method: str = field(default=METHOD)


def _autocorrelation(r: np.ndarray, max_lag: int) -> np.ndarray:
    r = r - r.mean()
    n = r.size
    size = next_fast_len(n + max_lag + 1, real=True)  # no wrap-around up to max_lag
    f = rfft(r, size)
    acov = irfft(f * np.conj(f), size)[: max_lag + 1] / n
    return acov


def pinv_small(a: np.ndarray) -> np.ndarray:
    """``np.linalg.pinv(a)`` of a small real matrix (default cutoff ``1e-15`` of the largest
    singular value), its steps written out: the same SVD and products, so the same bits
    (checked against numpy on random systems in tests/test_fitting_speedups.py), without
    its argument handling (about a third of its time on a 2 x 2 normal matrix)."""
    u, s, vt = np.linalg.svd(a, full_matrices=False)
    large = s > 1e-15 * s.max()
    s = np.divide(1.0, s, where=large, out=s)
    s[~large] = 0.0
    return vt.T @ (s[:, None] * u.T)


def autocorrelation_inflation(J: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """``(hac_covariance, tau, bandwidth)`` for residuals ``r`` and Jacobian ``J``.

    The bandwidth is twice the first lag at which the residual autocorrelation falls
    below ``2/sqrt(n)`` (at least 1, at most n/4). The Newey-West middle term
    ``sum_k w_k gamma_k (A_k + A_k^T)``, ``A_k = A[:, :-k] A[:, k:]^T``, is summed as
    ``A Y^T`` with ``Y`` the rows of ``A`` correlated with the weights ``w_k gamma_k``
    (one correlation per parameter instead of one product per lag).
    """
    return _inflation(J, r)[:3]


def _inflation(J: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
    """:func:`autocorrelation_inflation` and the ``(J^T J)^-1`` it computed on the way
    (the fit's naive covariance shape, reused by the profiles)."""
    n, p = J.shape
    max_lag = max(1, n // 4)
    acov = _autocorrelation(r, max_lag)
    rho = acov / acov[0] if acov[0] > 0 else np.zeros_like(acov)
    below = np.flatnonzero(rho[1:] < 2.0 / np.sqrt(n))
    first = int(below[0]) + 1 if below.size else max_lag
    bandwidth = int(min(max_lag, max(1, 2 * first)))
    JtJ_inv = pinv_small(J.T @ J)
    A = JtJ_inv @ J.T  # p x n
    lags = np.arange(1, bandwidth + 1)
    kernel = np.zeros(bandwidth + 1)
    kernel[1:] = (1.0 - lags / (bandwidth + 1.0)) * acov[1:bandwidth + 1]
    # Y_i(t) = sum_k g_k A_i(t + k): a correlation, by FFT on n + bandwidth points (no
    # wrap-around).
    size = next_fast_len(n + bandwidth + 1, real=True)
    spectrum = rfft(A, size, axis=1) * np.conj(rfft(kernel, size))
    Y = irfft(spectrum, size, axis=1)[:, :n]
    cross = A @ Y.T
    middle = acov[0] * (A @ A.T) + cross + cross.T
    dof_scale = n / max(n - p, 1)
    hac = middle * dof_scale
    naive = JtJ_inv * float(r @ r) / max(n - p, 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(np.diag(naive) > 0, np.diag(hac) / np.diag(naive), 1.0)
    return hac, np.maximum(tau, 1.0), bandwidth, JtJ_inv


#: An interval end is accepted when sqrt(profile rise / threshold) is within this of 1; the
#: end returned is then the secant (or bracket) interpolation through the last two points,
#: exact for a quadratic profile, so its error is second order in this tolerance.
CROSSING_TOLERANCE = 0.05
#: Profile evaluations per interval end before the search gives up (it never has on the
#: shared data: a bracket at least halves every third step).
CROSSING_EVALUATIONS = 60
#: Without a finite bound, an end farther than this many quadratic estimates is open.
FAR_BEYOND = 1e6


def _crossing(excess, center: float, sign: float, bound: float, guess: float):
    """``(value, open)``: where ``excess`` (profile rise over the threshold, minus 1) crosses
    zero on one side of ``center``.

    The search works on ``root = sqrt(rise / threshold)``, linear in the distance ``t`` from
    the centre for a quadratic profile, so the secant through the centre (``root = 0``) and
    the quadratic estimate ``guess`` usually lands on the end at once. Until a point lies
    beyond the end it extrapolates by secant (at most 4x the distance); then it interpolates
    inside the bracket (Illinois regula falsi, bisecting when one end stays three times, so a
    flat-then-steep profile, as near a second minimum, or a step still converges). The end
    returned is the interpolation through the last two
    points once ``root`` is within ``CROSSING_TOLERANCE`` of 1. ``open`` when the bound is
    reached with the rise still below the threshold; where the rise jumps across the
    threshold the end is the jump.

    Raises
    ------
    RuntimeError
        When no end is found within ``CROSSING_EVALUATIONS`` evaluations.
    ValueError
        When the profile is NaN at a point tried (its inner fit failed), or ``guess`` is
        not positive (or infinite without a finite bound: no point to start from).
    """
    limit = abs(bound - center)
    # A zero guess stalled at the centre for every evaluation, a NaN one was reported as a
    # NaN profile, and an infinite one without a bound returned an infinite closed end.
    if not guess > 0 or (math.isinf(guess) and math.isinf(limit)):
        raise ValueError(f"the profile end search needs a positive first step (the quadratic "
                         f"estimate of the interval's half-width), got {guess!r}")
    t = min(guess, limit)
    previous = (0.0, 0.0)  # (t, root) of the last point; the centre has no rise
    inside = (0.0, 0.0)  # the farthest point known below the threshold
    outside: tuple[float, float] | None = None  # the nearest point known beyond it
    run = 0  # +n: the last n points were inside, -n: outside (Illinois)
    for _ in range(CROSSING_EVALUATIONS):
        rise = excess(center + sign * t) + 1.0
        if math.isnan(rise):
            raise ValueError(f"the profile is not a number at {center + sign * t:.6g} (the "
                             f"inner fit failed there)")
        root = math.sqrt(max(rise, 0.0))
        if root < 1.0:
            inside, run = (t, root), max(run, 0) + 1
        else:
            outside, run = (t, root), min(run, 0) - 1
        if outside is None:
            if t >= limit or (math.isinf(limit) and t > FAR_BEYOND * guess):
                return float(bound), True
            t0, r0 = previous
            secant = t + (1.0 - root) * (t - t0) / (root - r0) if root > r0 else 4.0 * t
            estimate = t_next = min(secant, 4.0 * t, limit)
        else:
            (ta, ra), (tb, rb) = inside, outside
            estimate = ta + (1.0 - ra) * (tb - ta) / (rb - ra)
            # Illinois: the end kept twice running counts half, so both ends move; kept
            # three times (a profile far from linear, or with a step), bisect.
            fa = (ra - 1.0) * (0.5 if run <= -2 else 1.0)
            fb = (rb - 1.0) * (0.5 if run >= 2 else 1.0)
            t_next = 0.5 * (ta + tb) if abs(run) >= 3 or math.isinf(rb) \
                else ta - fa * (tb - ta) / (fb - fa)
        if abs(root - 1.0) < CROSSING_TOLERANCE:
            return center + sign * float(estimate), False
        if outside is not None and \
                outside[0] - inside[0] <= 1e-7 * outside[0] + 1e-12 * max(abs(center), 1.0):
            # The rise jumps across the threshold here (a profile with a step, or noise-free
            # data whose threshold is at round-off): the end is the jump.
            return center + sign * float(outside[0]), False
        previous, t = (t, root), float(t_next)
    raise RuntimeError(f"profile interval end not found in {CROSSING_EVALUATIONS} evaluations "
                       f"(centre {center:.6g}, side {sign:+g}, last tried {center + sign * t:.6g})")


def gauss_newton(residual, jac, x0, lower, upper, free=None, *, decrease_tol: float = 1e-12,
                 polish: bool = False, max_iter: int = 50):
    """Least squares from a start near the minimum: ``(x, r, cost, converged)``.

    Gauss-Newton with the exact Jacobian (one residual and one Jacobian at each point:
    a caller that caches its model evaluation serves both from one) over the parameters
    ``free`` (default all; the others stay at ``x0``), each step clipped into
    ``[lower, upper]``. A step that does not lower the sum of squares is retried with
    Levenberg-Marquardt damping (``J^T J + lambda diag(J^T J)``, lambda growing tenfold),
    which keeps a nearly degenerate valley from costing many evaluations. It stops when
    the linearised decrease of the next undamped step is below ``decrease_tol`` times the
    sum of squares, or the residual is orthogonal to every Jacobian column to 1e-10
    (MINPACK's ``gtol``); with ``polish`` that last step is taken too (its residual evaluated),
    which puts the parameters at the minimum to about the square of that step.

    For refits and profiles that start at or next to a converged fit; a fit from a rough
    start is scipy's trust region (:func:`fit_with_profile`).
    """
    x = np.array(x0, dtype=float)
    # Every parameter free (the fits) or some (the profiles' nuisances): the same steps,
    # without the index copies when all are free.
    every = free is None or len(free) == x.size and bool(np.all(np.asarray(free) ==
                                                                   np.arange(x.size)))
    free = np.arange(x.size) if free is None else np.asarray(free)
    low, high = (lower, upper) if every else (lower[free], upper[free])

    def moved(step):
        # x + step clipped into the bounds (np.minimum(np.maximum()) is np.clip's value)
        if every:
            trial = x + step
            np.maximum(trial, low, out=trial)
            return np.minimum(trial, high, out=trial)
        trial = x.copy()
        part = x[free] + step
        np.maximum(part, low, out=part)
        trial[free] = np.minimum(part, high, out=part)
        return trial

    r = residual(x)
    cost = float(r @ r)
    damping = 0.0
    for _ in range(max_iter):
        # Column-major as the column selection gives it (the same BLAS sums, so the
        # same bits, whether all parameters are free or some).
        J = np.asfortranarray(jac(x)) if every else jac(x)[:, free]
        gradient = J.T @ r
        normal = J.T @ J
        step = _solve_normal(normal, gradient, J, r)
        predicted = float(-gradient @ step)  # |J step|^2 at the Gauss-Newton step
        # The largest cosine between the residual and a Jacobian column (MINPACK's gtol):
        # at the minimum it is rounding, where a nearly singular J^T J can still predict
        # a decrease.
        diagonal = normal.diagonal()
        column = np.sqrt(diagonal) * math.sqrt(cost)
        cosine = float((np.abs(gradient) / np.where(column > 0, column, np.inf)).max())
        if not (predicted > decrease_tol * cost and cosine > 1e-10):
            if polish and math.isfinite(predicted) and predicted > 0:
                trial = moved(step)
                r_trial = residual(trial)
                cost_trial = float(r_trial @ r_trial)
                if cost_trial <= cost:
                    x, r, cost = trial, r_trial, cost_trial
            return x, r, cost, True
        lowered = False
        for _ in range(8):
            if damping > 0:
                step = _solve_normal(normal + damping * np.diag(diagonal), gradient, J, r)
            trial = moved(step)
            r_trial = residual(trial)
            cost_trial = float(r_trial @ r_trial)
            if cost_trial < cost:
                lowered = True
                damping *= 0.1 if damping > 1e-6 else 0.0
                break
            damping = max(10.0 * damping, 1e-3)
        if not lowered:
            return x, r, cost, True  # no step lowers the sum of squares: at the minimum
        x, r, cost = trial, r_trial, cost_trial
    return x, r, cost, False


def _solve_normal(normal: np.ndarray, gradient: np.ndarray, J: np.ndarray,
                  r: np.ndarray) -> np.ndarray:
    """The step ``-normal^-1 gradient`` (least squares of ``J step = -r`` if singular).

    One and two parameters (the profiles' nuisance, the two-parameter fits) are solved
    written out, as LAPACK's ``gesv`` does (LU with partial pivoting, the multiplier by
    the pivot's reciprocal, the triangular solves by division: bit for bit
    ``np.linalg.solve``'s answers on 20 000 random systems on the development machine,
    to rounding on any BLAS, tests/test_fitting_speedups.py), without its ~10 us of
    argument handling per call; larger systems and exactly singular ones go to numpy.
    """
    size = gradient.size
    if size == 1:
        pivot = float(normal[0, 0])
        if pivot != 0.0:
            return np.array([-(float(gradient[0]) / pivot)])
    elif size == 2:
        step = _solve_two(normal, gradient)
        if step is not None:
            return step
    try:
        return -np.linalg.solve(normal, gradient)
    except np.linalg.LinAlgError:
        return -np.linalg.lstsq(J, r, rcond=None)[0]


def _solve_two(normal: np.ndarray, gradient: np.ndarray) -> np.ndarray | None:
    """``-normal^-1 gradient`` of a 2 x 2 system by LU with partial pivoting (None when a
    pivot is exactly zero: numpy decides)."""
    (a11, a12), (a21, a22) = normal.tolist()
    b1, b2 = gradient.tolist()
    if abs(a21) > abs(a11):
        a11, a12, a21, a22, b1, b2 = a21, a22, a11, a12, b2, b1
    if a11 == 0.0:
        return None
    multiplier = a21 * (1.0 / a11)
    u22 = a22 - multiplier * a12
    if u22 == 0.0:
        return None
    x2 = (b2 - multiplier * b1) / u22
    x1 = (b1 - a12 * x2) / a11
    return np.array([-x1, -x2])


def _nuisance_minimum(residual, jac, x_start: np.ndarray, j: int, value: float, others,
                      lower: np.ndarray, upper: np.ndarray):
    """``(sum of squares, x)``: the minimum over the parameters ``others`` with ``x[j]``
    held at ``value``, from ``x_start``, by :func:`gauss_newton` (to a linearised
    decrease below ``1e-10`` of the sum of squares: the profile compares sums of squares
    with a threshold of about ``4 rss / n``, so the rise is known to ``1e-10 n / 4``, a
    few 1e-8 of the threshold; 1e-12 took a tenth more evaluations for intervals that
    agree to 3e-9)."""
    full = np.array(x_start, dtype=float)
    full[j] = value
    x, _, cost, converged = gauss_newton(residual, jac, full, lower, upper, others,
                                         decrease_tol=1e-10, max_iter=15)
    if converged:
        return cost, x
    # Far from the start (a profile running along a degenerate valley or to a bound):
    # the trust region with bounds from where Gauss-Newton stopped.

    def sub(y):
        trial = x.copy()
        trial[others] = y
        return residual(trial)

    def sub_jac(y):
        trial = x.copy()
        trial[others] = y
        return jac(trial)[:, others]

    inner = least_squares(sub, x[others], jac=sub_jac, bounds=(lower[others], upper[others]),
                          method="trf", x_scale="jac", xtol=1e-10, ftol=1e-12, gtol=1e-10)
    if 2.0 * inner.cost < cost:
        x = x.copy()
        x[others] = inner.x
        cost = 2.0 * float(inner.cost)
    return cost, x


def fit_with_profile(residual, names, x0, lower, upper, *, jac, profile=(), x_scale=None,
                     tol: float = 1e-10, near_start: bool = False,
                     errors: bool = True) -> ProfileFit:
    """Fit ``residual(x)`` and profile the parameters named in `profile`.

    Parameters
    ----------
    residual : callable
        ``x (full vector) -> residual vector`` (scaled to order 1).
    names : sequence of str
    x0, lower, upper : array_like
        Start and bounds, one per name.
    profile : sequence of str
        Parameters to give a 95 % profile interval.
    jac : callable
        ``x -> Jacobian`` of the residual (required: the profiles' inner minima are
        bounded Gauss-Newton and trust-region fits on it, :func:`_nuisance_minimum`).
    near_start : bool
        ``x0`` is next to the minimum (a refit from a converged fit on a shifted or
        shortened curve): :func:`gauss_newton` with ``jac``, polished, in place of the
        trust region (which it falls back on if Gauss-Newton does not converge).
    errors : bool
        Compute the covariance (HAC), correlation and inflation (default); False for a
        refit whose parameters alone are wanted (the drift check): those arrays are NaN
        and no profile is taken (``profile`` must be empty).
    """
    names = tuple(names)
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    margin = 1e-9 * np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    x0 = np.clip(np.asarray(x0, dtype=float), lo + margin, hi - margin)
    # From a converged neighbour Gauss-Newton needs a few steps; from a rough start (the
    # Hertz fit's d) it converges within START_ITERATIONS on a well-posed curve, and
    # when it does not (a long damped walk along a valley, which can end in another
    # minimum than the trust region's) or ends on a bound, the trust region decides.
    x, r, _, converged = gauss_newton(residual, jac, x0, lo + margin, hi - margin,
                                      decrease_tol=1e-14, polish=True,
                                      max_iter=8 if near_start else START_ITERATIONS)
    if converged and not near_start:
        converged = bool(np.all(x > lo + 2.0 * margin) and np.all(x < hi - 2.0 * margin))
    if converged:
        J = jac(x)
        success, message = True, ("Gauss-Newton from a converged neighbour" if near_start
                                  else "Gauss-Newton from the start")
    else:
        options = dict(method="trf", xtol=tol, ftol=tol, gtol=tol, max_nfev=500)
        # A refit starts where Gauss-Newton stopped (lower in cost than its start); a
        # fit from a rough start again from that start (Gauss-Newton may have walked
        # into another valley).
        result = least_squares(residual, x if near_start else x0, bounds=(lo, hi),
                               jac=jac,
                               x_scale="jac" if x_scale is None else x_scale, **options)
        x, r, J = result.x, result.fun, result.jac
        success, message = bool(result.success), str(result.message)
    n, p = r.size, x.size
    rss = float(r @ r)
    s2 = rss / max(n - p, 1)
    if not errors:
        if profile:
            raise ValueError("a profile needs the errors (errors=True)")
        unknown = np.full((p, p), np.nan)
        return ProfileFit(names, x, unknown, unknown.copy(), np.full(p, np.nan), {}, {}, (),
                          r, rss, s2, 0, success, message)
    cov, tau, bandwidth, naive_inverse = _inflation(J, r)  # naive: the unscaled (J^T J)^-1
    sd = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
    corr = cov / np.outer(sd, sd)
    span = hi - lo
    near = 1e-6 * np.where(np.isfinite(span), span, np.abs(x) + 1.0)
    at_bound = tuple(nm for nm, v, a, b in zip(names, x, lo, hi)
                     if v - a <= near[names.index(nm)] or b - v <= near[names.index(nm)])
    intervals: dict[str, tuple[float, float]] = {}
    open_ends: dict[str, list[str]] = {}
    for name in profile:
        j = names.index(name)
        others = [k for k in range(p) if k != j]
        threshold = CHI2_95 * s2 * tau[j]
        if threshold == 0.0:
            # Exact data (every residual zero, s^2 = 0): any other value raises the sum of
            # squares past the threshold, so the interval is the point (the search divided
            # by zero, with numpy's RuntimeWarning, and stopped at round-off).
            intervals[name], open_ends[name] = (float(x[j]), float(x[j])), []
            continue
        start = {"x": x.copy(), "v": x[j]}
        # Along the profile the nuisances follow their regression on x_j (exact for a
        # linear model): the inner fits start there, from the previous point.
        follow = naive_inverse[others, j] / naive_inverse[j, j] if others else None

        def excess(v, j=j, others=others, threshold=threshold, start=start, follow=follow):
            if not others:
                full = x.copy()
                full[j] = v
                res = residual(full)
                return (float(res @ res) - rss) / threshold - 1.0
            guess = start["x"].copy()
            guess[others] = np.clip(guess[others] + follow * (v - start["v"]),
                                    lo[others] + margin[others],
                                    hi[others] - margin[others])
            cost, start["x"] = _nuisance_minimum(residual, jac, guess, j, v, others,
                                                 lo + margin, hi - margin)
            start["v"] = v
            return (cost - rss) / threshold - 1.0

        ends, flags = [], []
        for sign, bound, label in ((-1.0, lo[j], "lower"), (1.0, hi[j], "upper")):
            start["x"], start["v"] = x.copy(), x[j]
            value, is_open = _crossing(excess, x[j], sign, bound, max(1.96 * sd[j], 1e-9))
            if is_open:
                flags.append(label)
            ends.append(value)
        intervals[name] = (min(ends), max(ends))
        open_ends[name] = flags
    return ProfileFit(names, x, cov, corr, tau, intervals, open_ends, at_bound, r, rss, s2,
                      bandwidth, success, message)
