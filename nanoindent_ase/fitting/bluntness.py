"""Bluntness ``d`` of a blunted tip from an elastic loading curve.

Two procedures (paper, "Application of the refined model ..."):

- **pointwise** (Fig. 5, :mod:`.pointwise`): at each depth the ``d_i`` whose model load
  matches the measured one, averaged over the plateau above the limit displacement;
- **global**: least squares of ``d`` and the contact point ``h0`` (optionally ``E*``) over
  the elastic window, with 95 % profile-likelihood intervals that account for the
  correlation with ``h0`` (and ``E*``) and for correlated residuals (:mod:`.uncertainty`).

Either way the result carries both, a Hertz fit for comparison with tools that report a
tip radius, what the preparation found (surface, pop-ins, drift, window) and quality flags
(:mod:`.quality`). A parameter on a bound, a near-degenerate ``d``/``E*`` pair or a curve
that is not elastic is flagged and warned about, never returned silently.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..model.contact import ModelValidityWarning
from ..validation import as_float
from .core import fit_hertz, resolve_moduli
from .engine import run_fit, window_points
from .options import CurveOptions, check_tangential, resolve_curve_options
from .p0 import fit_p0_model, p0_and_slope, resolve_tip, split_p0
from .pointwise import PointwiseBluntness, limit_displacement, pointwise_bluntness
from .prepare import check_fit_options, prepare_curve
from .quality import FitQualityWarning, check_indentation_curve, quality_flags
from .results import BluntnessFit, PreparationRecord

__all__ = ["BluntnessFit", "PointwiseBluntness", "fit_bluntness", "pointwise_bluntness",
           "limit_displacement", "METHODS", "MATCH_TOLERANCE", "prepare_for_fit",
           "check_fit_method", "beyond_model_warning"]

METHODS = ("pointwise", "global")
#: The paper's pointwise criterion: model and measured load agree better than 0.5 %.
MATCH_TOLERANCE = 0.005


def check_fit_method(method) -> str:
    """``method`` if it is one of :data:`METHODS`, else a one-line ValueError."""
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"unknown method {method!r}; choose {' or '.join(METHODS)}")
    return method


def beyond_model_warning(h_over_d: float, p0) -> str:
    """The warning of a window reaching ``h_over_d``, past the range of the P0 model
    ``p0``, where :func:`~.p0.p0_and_slope` holds P0 at its last value. Its advice is one
    that moves the range: ``max_h_over_d`` sets a BEM spline's, not a shipped table's."""
    end = p0.h_over_d_range[1]
    if p0.method == "spline":
        advice = "raise max_h_over_d (or the h_over_d_max of the p0_model given)"
    else:
        advice = (f"the {p0.method} of this tip ends there whatever max_h_over_d says: shorten "
                  "the window (max_depth_nm) or use a tip whose model covers the depth")
    return (f"h/d reaches {h_over_d:.3g}, beyond the P0 model ({end:.3g}): P0 held at its "
            f"last value; {advice}")


def prepare_for_fit(curve, options: CurveOptions, contact_nm: float | None, tip=None):
    """Preparation and window shared by the fits: ``(prep, depth, load, time, h0, n)``
    (``tip`` chooses the elastic limit when the options leave it to the tip)."""
    prep = prepare_curve(curve, contact_nm=contact_nm, **options.preparation_keywords(tip))
    depth, load, time, h0 = window_points(prep, options.min_depth_nm, options.max_depth_nm)
    exponent = check_indentation_curve(depth, load, prep.surface.noise_mN,
                                       prep.source or prep.name or "curve")
    return prep, depth, load, time, h0, exponent


def record_of(prep) -> PreparationRecord:
    return PreparationRecord(prep.surface, prep.pop_ins, prep.drift, prep.window,
                             prep.plastic_fraction)


#: fit_bluntness's own keywords (beyond the CurveOptions fields), for its TypeError.
_OWN = ("material", "tangential", "method", "reduced_modulus_GPa", "poisson", "indenter", "tip",
        "contact_nm", "fit_contact", "fit_modulus", "pointwise_depths_nm", "step_nm",
        "plateau_tolerance", "d_guess_nm", "p0_model", "options")


def fit_bluntness(curve, material=None, *, tangential: bool = True, method: str = "global",
                  reduced_modulus_GPa: float | None = None, poisson: float | None = None,
                  indenter=None, tip=None, contact_nm: float | None = None,
                  fit_contact: bool | None = None, fit_modulus: bool = False,
                  pointwise_depths_nm=None, step_nm: float = 2.5,
                  plateau_tolerance: float | None = None, d_guess_nm: float | None = None,
                  p0_model=None, options: CurveOptions | None = None,
                  **curve_options) -> BluntnessFit:
    """Fit the tip bluntness ``d`` to an elastic loading curve.

    Parameters
    ----------
    curve : MeasuredCurve or (depth_nm, load_mN)
        A whole test (drift, surface, pop-ins and the window are handled) or plain arrays.
    material : optional
        Anything :func:`nanoindent_ase.indentation.resolve_material` accepts; gives E* (with
        ``indenter``, default diamond 1141/0.07) and nu.
    tangential : bool
        Refined model with tangential displacements (default), or without.
    method : {"global", "pointwise"}
        Which estimate ``d_nm`` reports (both are computed).
    reduced_modulus_GPa, poisson : float, optional
        Explicit E* and nu (override the material's; enough on their own).
    tip : Tip or str, optional
        Default the paper's tip (paraboloid cap, valid for h < d); ``"berkovich-exact"``
        is valid at any depth (its shipped table; a BEM spline only where the table does
        not meet the tolerance).
    contact_nm : float, optional
        Known contact depth h0 (fixed unless ``fit_contact=True``); default the surface
        found, then fitted.
    fit_modulus : bool
        Also fit E*. Near-degenerate with d where TD is small (only ``E* sqrt(d)`` is
        determined): detected, flagged ``"degenerate"`` and warned about.
    pointwise_depths_nm : array, optional
        Depths ``h_i`` (relative to h0) of the pointwise fit.
    step_nm, plateau_tolerance : float, optional
        Depth step of the pointwise fit of dense data, and its plateau criterion.
    d_guess_nm : float, optional
        Start of d (positive, finite); default from the Hertz radius.
    p0_model : nanoindent_ase.model.P0Model or P0Lookup, optional
        A P0 model built before (reused across a batch: a BEM spline takes seconds), or
        its :func:`~nanoindent_ase.fitting.p0.p0_lookup` (the fit's Hermite table of it,
        built once for many curves of one tip, Poisson ratio and TD choice: 0.4 ms a fit
        saved). It must be the model of ``tip``, ``poisson`` and ``tangential``.
    options : CurveOptions, optional
        Preparation and window (drift, surface, pop-ins, depth and load limits,
        ``max_h_over_d``); default ``CurveOptions()``.
    **curve_options
        Any field of :class:`CurveOptions` by name, over ``options``: ``drift="auto" |
        True | False``, ``surface_method``, ``surface_depth_nm``, ``surface_index``,
        ``min_depth_nm``, ``max_depth_nm``, ``max_load_mN``, ``start_depth_nm``,
        ``end_fraction_before_pop_in``, ``pop_in_noise_factor``, ``pop_in_min_jump_nm``,
        ``max_h_over_d``. (``model="td"|"no-td"`` is still read, deprecated: use
        ``tangential``.)

    Raises
    ------
    TypeError
        A keyword that is neither the fit's nor a CurveOptions field.
    ValueError
        Bad input: negative loads, an empty window, no points before the pop-in, noise or a
        straight line (no indentation curve), a non-positive ``d_guess_nm``, unknown
        method/tip, missing moduli.
    """
    tangential = check_tangential(tangential, curve_options.pop("model", None), "fit_bluntness")
    opts = resolve_curve_options(options, curve_options, "fit_bluntness", _OWN)
    check_fit_options(curve, p0_model=p0_model)
    method = check_fit_method(method)
    if d_guess_nm is not None:
        d_guess_nm = as_float(d_guess_nm, "d_guess_nm")
        if not d_guess_nm > 0:
            raise ValueError(f"d_guess_nm must be positive and finite, got {d_guess_nm!r}")
    tip_obj = resolve_tip(tip)
    moduli = resolve_moduli(material, reduced_modulus_GPa=reduced_modulus_GPa, poisson=poisson,
                            indenter=indenter)
    fit_contact = (contact_nm is None) if fit_contact is None else bool(fit_contact)
    prep, depth, load, time, h0, exponent = prepare_for_fit(curve, opts, contact_nm, tip_obj)
    p0, p0_fit = split_p0(p0_model or fit_p0_model(tip_obj, moduli.poisson,
                                                   tangential=tangential,
                                                   h_over_d_max=opts.max_h_over_d))
    E = moduli.reduced_modulus_GPa
    notes = list(prep.notes)
    warns = []
    hertz = fit_hertz(depth, load, E, h0=h0, fit_contact=fit_contact)
    if d_guess_nm is None:
        # Hertz radius over R_eq/d = (P0/P0_Hertz)^2 (~18.4 for the paper's tip).
        hertz_guess = hertz.radius_nm * (0.30011 / p0_and_slope(p0, 1e-6)[0]) ** 2
        d_guess_nm = float(np.clip(hertz_guess, 1e-1, 1e6))
    if fit_modulus and not tangential:
        warns.append("without TD only E* sqrt(d) is determined: fitting both E* and d is "
                     "degenerate")
    fit = run_fit(prep, depth, load, time, p0_fit, tip_obj, d0=d_guess_nm, E0=E, h0=h0,
                  fit_contact=fit_contact, fit_modulus=fit_modulus)
    flags = list(fit.flags)
    warns += list(fit.warnings)
    deepest = float(np.max(depth - fit.contact_nm) / fit.d_nm)
    if deepest > p0.h_over_d_range[1]:
        flags.append("beyond model")
        warns.append(beyond_model_warning(deepest, p0))
    if not fit.success:
        warns.append("least squares did not converge")
    h_rel = depth - fit.contact_nm
    try:
        # The fit's own model (its P0 lookup is already built) serves the pointwise d too.
        pw = pointwise_bluntness(h_rel, load, fit.reduced_modulus_GPa,
                                 fit.fit_model if fit.fit_model is not None else p0,
                                 depths_nm=pointwise_depths_nm, step_nm=step_nm,
                                 plateau_tolerance=plateau_tolerance,
                                 max_h_over_d=p0.h_over_d_range[1], tip=tip_obj,
                                 d_guess_nm=fit.d_nm)
    except ValueError as error:
        if method == "pointwise":
            raise
        notes.append(f"no pointwise fit: {error}")
        empty = np.empty(0)
        nan = float("nan")
        pw = PointwiseBluntness(empty, empty, empty, empty, nan, np.empty(0, bool), nan, nan,
                                nan, nan, nan)
    if np.any(np.isfinite(pw.mismatch)) and np.nanmax(pw.mismatch) > MATCH_TOLERANCE:
        warns.append("some pointwise d_i match the load only to "
                     f"{100 * np.nanmax(pw.mismatch):.2g} %")
    if np.any(~np.isfinite(pw.d_nm)):
        notes.append(f"{np.count_nonzero(~np.isfinite(pw.d_nm))} depths had no matching d")
    d_err = fit.d_err_nm if fit.d_err_nm is not None else float("nan")
    if method == "global":
        d, d_out_err = fit.d_nm, d_err
    else:
        d, d_out_err = pw.d_plateau_nm, pw.d_plateau_err_nm
    max_x = float(np.max(h_rel) / d)
    message = tip_obj.validity_warning(max_x)
    if message:
        warns.append(message)
    rms = float(np.sqrt(np.mean(fit.residuals_mN ** 2)))
    rms_rel = rms / float(np.max(load))
    extra_flags, extra_warns = quality_flags(
        not_elastic=prep.not_elastic, exponent=exponent,
        hertz_like=tip_obj.hertzian_loading,
        rms_relative=rms_rel, max_h_over_d=max_x)
    flags += extra_flags
    for w in warns:
        warnings.warn(w, FitQualityWarning if w in fit.warnings else ModelValidityWarning,
                      stacklevel=2)
    for w in extra_warns:
        warnings.warn(w, FitQualityWarning, stacklevel=2)
    warns += extra_warns
    pop = prep.pop_in
    return BluntnessFit(
        d_nm=float(d), d_err_nm=float(d_out_err), d_ci95_nm=fit.d_ci95_nm, method=method,
        tangential=tangential, tip=tip_obj.label(), global_d_nm=fit.d_nm,
        global_d_err_nm=d_err, pointwise_d_nm=pw.d_plateau_nm, contact_nm=fit.contact_nm,
        contact_err_nm=fit.contact_err_nm, reduced_modulus_GPa=fit.reduced_modulus_GPa,
        reduced_modulus_err_GPa=fit.reduced_modulus_err_GPa,
        reduced_modulus_ci95_GPa=fit.reduced_modulus_ci95_GPa, poisson=moduli.poisson,
        pointwise=pw, limit_displacement_nm=pw.limit_displacement_nm, depth_nm=h_rel,
        load_mN=load, residuals_mN=fit.residuals_mN, rms_residual_mN=rms, rms_relative=rms_rel,
        max_h_over_d=max_x, hertz=hertz, hertz_exponent=exponent, p0_source=p0.method,
        p0_error=p0.error_estimate, flags=tuple(flags), correlation=fit.correlation,
        inflation=fit.inflation, degenerate=fit.degenerate, er_sqrt_d=fit.er_sqrt_d,
        er_sqrt_d_rel_err=fit.er_sqrt_d_rel_err, error_method=fit.error_method,
        preparation=record_of(prep), material=moduli.material, curve=prep.name,
        source=prep.source, pop_in_depth_nm=None if pop is None else pop.depth_nm,
        pop_in_load_mN=None if pop is None else pop.load_mN, warnings=tuple(warns),
        notes=tuple(notes))
