"""Fit quality: is the curve elastic, Hertz-like, deep enough, and does the model fit it?

Flags (strings, in every result and its table row):

- ``"not elastic"``: nothing closes the window (a pop-in, a load limit, the end of the
  Hertzian range) and the unloading does not retrace the
  loading (at a tenth of the peak load it is more than ``PLASTIC_FRACTION`` of the loaded
  depth deeper), as in an elastic-plastic curve (fused silica);
- ``"not hertzian"``: the free exponent of ``P ~ (h - h0)^n`` is far from 1.5 (a blunted
  tip within its cap, a sphere);
- ``"poor fit"``: relative rms residual above ``POOR_FIT``;
- ``"shallow"``: the window ends below ``h/d = SHALLOW_H_OVER_D``, where TD is small and
  only ``E* sqrt(d)`` is well determined;
- ``"beyond model"``: the fitted window reaches an ``h/d`` beyond the P0 model's range, where
  P0 is held at its last value: the fit's d is not a measurement (shorten the window with
  ``max_depth_nm``, use a tip whose model covers the depth, or for a BEM spline raise
  ``max_h_over_d``);
- ``"<name> at bound"``, ``"<name> interval open"``, ``"degenerate"`` from the fit.

:func:`check_indentation_curve` refuses (``ValueError``) what is no indentation curve at
all: a rise not above the noise, or a load growing no faster than linearly with depth.
"""

from __future__ import annotations

import numpy as np

__all__ = ["FitQualityWarning", "PLASTIC_FRACTION", "POOR_FIT", "SERIOUS_FLAGS", "SHALLOW_H_OVER_D",
           "check_indentation_curve", "quality_flags",
           "free_exponent", "plastic_fraction"]

PLASTIC_FRACTION = 0.1
POOR_FIT = 0.03
SHALLOW_H_OVER_D = 0.3
#: Exponent range of a Hertz-like blunted apex (1.5 with a little TD and face load).
HERTZ_EXPONENTS = (1.3, 1.8)


def free_exponent(depth, load, h0) -> tuple[float, float]:
    """``(n, h0)`` of ``P = C (h - h0)^n`` fitted with ``h0`` free (start at the given)."""
    from scipy.optimize import least_squares

    from .uncertainty import gauss_newton

    depth = np.asarray(depth, dtype=float)
    load = np.asarray(load, dtype=float)
    scale = float(np.max(np.abs(load))) or 1.0
    span = max(float(np.ptp(depth)), 1e-6)

    target = load / scale
    last: dict = {}

    def evaluate(x):
        # Gauss-Newton asks for the Jacobian where it evaluated the residual last: the
        # power law is computed once for both.
        key = (float(x[0]), float(x[1]), float(x[2]))
        if last.get("key") != key:
            u = np.clip(depth - x[2], 0.0, None) / span
            last.update(key=key, u=u, f=np.exp(x[0]) * u ** x[1])
        return last["u"], last["f"]

    def residual(x):
        return evaluate(x)[1] - target

    def jacobian(x):
        # Analytic: d/d ln C = f, d/dn = f ln u, d/dh0 = -n f / (u span), zero where u = 0
        # (three finite differences per step were two thirds of a curve's preparation).
        u, f = evaluate(x)
        inside = u > 0
        J = np.empty((u.size, 3))
        J[:, 0] = f
        if inside.all():  # h0 below every depth (the usual case): no masking needed
            J[:, 1] = f * np.log(u)
            J[:, 2] = -x[1] * f / (u * span)
            return J
        safe = np.where(inside, u, 1.0)
        J[:, 1] = np.where(inside, f * np.log(safe), 0.0)
        J[:, 2] = np.where(inside, -x[1] * f / (safe * span), 0.0)
        return J

    x0 = [0.0, 1.5, float(h0)]
    hi_h0 = float(depth.min()) + 0.5 * span
    x0[2] = min(x0[2], hi_h0 - 1e-6)
    lower = np.array([-50.0, 0.5, float(depth.min()) - span])
    upper = np.array([50.0, 4.0, hi_h0])
    # The start is near the minimum of a Hertz-like window (C ~ 1 in these units, n ~ 1.5,
    # h0 at the first point): Gauss-Newton, the trust region when it does not converge
    # within a few steps or ends on a bound.
    margin = 1e-9 * (upper - lower)
    x, _, _, converged = gauss_newton(residual, jacobian, np.array(x0), lower + margin,
                                      upper - margin, decrease_tol=1e-14, polish=True,
                                      max_iter=15)
    if not (converged and np.all(x > lower + 2.0 * margin) and np.all(x < upper - 2.0 * margin)):
        # From where Gauss-Newton stopped (lower in cost than the start, further along
        # the valley): the trust region's own steps handle the bounds.
        x = least_squares(residual, x, jac=jacobian, bounds=(lower, upper), x_scale="jac").x
    return float(x[1]), float(x[2])


def plastic_fraction(depth_nm, load_mN, surface_depth_nm, loading_stop: int) -> float | None:
    """How much deeper the unloading is than the loading at a tenth of the peak load,
    over the loaded depth; None without an unloading below that load."""
    depth = np.asarray(depth_nm, dtype=float)
    load = np.asarray(load_mN, dtype=float)
    peak_row = loading_stop - 1
    peak = float(load[peak_row])
    if peak <= 0 or peak_row + 2 >= load.size:
        return None
    level = 0.1 * peak
    after = np.flatnonzero(load[peak_row:] < level)
    if not after.size:
        return None
    unload_depth = float(depth[peak_row + int(after[0])])
    rising = np.flatnonzero(load[:peak_row + 1] >= level)
    if not rising.size:
        return None
    load_depth = float(depth[int(rising[0])])
    loaded = float(depth[peak_row]) - float(surface_depth_nm)
    if loaded <= 0:
        return None
    return (unload_depth - load_depth) / loaded


def check_indentation_curve(depth, load, noise_mN: float, where: str) -> float:
    """Refuse a window that is no indentation curve; return its free exponent.

    Raises
    ------
    ValueError
        If the load does not rise above 20 noise levels, or grows no faster than
        linearly with depth (a straight line or noise has no bluntness).
    """
    load = np.asarray(load, dtype=float)
    rise = float(np.max(load) - np.min(load))
    if noise_mN > 0 and rise < 20.0 * noise_mN:
        raise ValueError(f"{where}: the load rises only {rise:.3g} mN, {rise / noise_mN:.3g} "
                         "noise levels: no elastic contact to fit")
    n, _ = free_exponent(depth, load, float(np.min(depth)))
    if n < 1.15:
        raise ValueError(f"{where}: the load grows as depth^{n:.2f}, not faster than "
                         "linearly: not an elastic indentation curve (no bluntness to fit; if "
                         "it turns plastic without a pop-in, end the window with max_load_mN)")
    return n


class FitQualityWarning(UserWarning):
    """A fit that ran but should not be trusted as it stands (see its ``flags``)."""


#: Flags that make a fit unreliable (``reliable`` False).
SERIOUS_FLAGS = ("not elastic", "poor fit", "d at bound", "E* at bound", "h0 at bound",
                 "degenerate", "not hertzian", "beyond model")


def quality_flags(*, not_elastic: bool, exponent: float | None, hertz_like: bool,
                  rms_relative: float, max_h_over_d: float | None) -> tuple[list, list]:
    """(flags, warning messages) of the curve-level checks."""
    flags, warns = [], []
    if not_elastic:
        flags.append("not elastic")
        warns.append("not elastic: nothing ends the window (pop-in, load limit, Hertz "
                     "limit) and the unloading does not "
                     "retrace the loading (elastic-plastic curve); the elastic model does not "
                     "apply (give max_load_mN for an elastic start)")
    if hertz_like and exponent is not None and not (
            HERTZ_EXPONENTS[0] <= exponent <= HERTZ_EXPONENTS[1]):
        flags.append("not hertzian")
        warns.append(f"the free exponent of P ~ (h - h0)^n is {exponent:.2f}, not about 1.5: "
                     "the window is not the elastic contact of a rounded apex")
    if rms_relative > POOR_FIT:
        flags.append("poor fit")
        warns.append(f"rms residual {100 * rms_relative:.2g} % of the maximum load")
    if max_h_over_d is not None and max_h_over_d < SHALLOW_H_OVER_D:
        flags.append("shallow")
    return flags, warns
