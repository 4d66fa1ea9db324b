"""Reduced modulus ``E*`` from an elastic loading curve at a known bluntness or radius.

The paper's alternative to Oliver-Pharr: fit ``P(h)`` of eq. 7 (here the converged model)
to the elastic part of the curve for ``E* = 1/(pi lambda)``. Pointwise, ``E*_i`` follows in
closed form from each measured load, ``E*_i = P_i / (pi h_i L_i P0_i)``. For a sphere the
length is its radius (``tip=Sphere(radius_nm=5323)``) and the P0 spline covers only the
depths of the window, so the defaults suit any radius.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..model.contact import ModelValidityWarning
from ..validation import check_length_nm, check_tip_length
from .bluntness import beyond_model_warning, prepare_for_fit, record_of
from .core import fit_hertz, model_load, resolve_moduli
from .engine import run_fit
from .options import CurveOptions, check_tangential, resolve_curve_options
from .p0 import DEFAULT_MAX_H_OVER_D, fit_p0_model, resolve_tip, split_p0
from .prepare import check_fit_options
from .quality import FitQualityWarning, quality_flags
from .results import ModulusFit

__all__ = ["ModulusFit", "fit_modulus"]


def _spline_range(tip, depth, h0, d, max_h_over_d):
    """h/d covered by the P0 model: the window's with a margin for a round tip whose length
    is its radius (``Tip.hertzian_throughout``: a sphere cannot go beyond h/R = 1), the
    default otherwise."""
    if max_h_over_d is not None:
        return float(max_h_over_d)
    if tip.hertzian_throughout:
        deepest = max(float(np.max(depth) - h0), 1e-6) / d
        return float(min(0.95, max(1.5 * deepest + 0.01, 0.02)))
    return DEFAULT_MAX_H_OVER_D


#: fit_modulus's own keywords (beyond the CurveOptions fields), for its TypeError.
_OWN = ("bluntness_nm", "material", "tangential", "poisson", "indenter", "tip", "contact_nm",
        "fit_contact", "modulus_guess_GPa", "p0_model", "options")


def fit_modulus(curve, bluntness_nm: float | None = None, material=None, *,
                tangential: bool = True, poisson: float | None = None, indenter=None, tip=None,
                contact_nm: float | None = None, fit_contact: bool | None = None,
                modulus_guess_GPa: float | None = None, p0_model=None,
                options: CurveOptions | None = None, **curve_options) -> ModulusFit:
    """Fit ``E*`` (and the contact point) at a known bluntness or tip radius.

    Parameters
    ----------
    curve : MeasuredCurve or (depth_nm, load_mN)
    bluntness_nm : float, optional
        ``d`` of a blunted tip; omit for a tip that carries its radius
        (``Sphere(radius_nm=...)``).
    material, poisson, indenter
        The Poisson ratio of the TD term (and a starting E*); the indenter (default
        diamond) converts E* to the sample's E.
    tangential : bool
        Refined model with tangential displacements (default), or without.
    modulus_guess_GPa : float, optional
        Start of E* (default the material's, else a linear fit of the window).
    p0_model : nanoindent_ase.model.P0Model or P0Lookup, optional
        A P0 model built before (reused across a batch), or its
        :func:`~nanoindent_ase.fitting.p0.p0_lookup` (built once for many curves).
    options : CurveOptions, optional
        Preparation and window; its ``max_h_over_d`` (range of the P0 model) defaults to
        the window's depth with a margin for a sphere.
    **curve_options
        Any field of :class:`CurveOptions` by name, over ``options``.
    Other parameters as :func:`~nanoindent_ase.fitting.fit_bluntness`.
    """
    tangential = check_tangential(tangential, curve_options.pop("model", None), "fit_modulus")
    opts = resolve_curve_options(options, curve_options, "fit_modulus", _OWN)
    check_fit_options(curve, p0_model=p0_model, modulus_guess_GPa=modulus_guess_GPa)
    tip_obj = resolve_tip(tip)
    if bluntness_nm is not None:  # a sphere's radius is its length: a different d is refused
        check_tip_length(tip_obj, check_length_nm(bluntness_nm, "bluntness_nm"))
    length = tip_obj.characteristic_length_nm(bluntness_nm)
    if length is None:
        raise ValueError(f"bluntness_nm must be positive, got {bluntness_nm!r} (or give a tip "
                         "with its radius, e.g. Sphere(radius_nm=5323))")
    d = check_length_nm(length, "bluntness_nm")
    assert d is not None, "check_length_nm without allow_none raises instead of returning None"
    moduli = resolve_moduli(material, poisson=poisson, indenter=indenter, need_modulus=False)
    fit_contact = (contact_nm is None) if fit_contact is None else bool(fit_contact)
    prep, depth, load, time, h0, exponent = prepare_for_fit(curve, opts, contact_nm, tip_obj)
    limit = _spline_range(tip_obj, depth, h0, d, opts.max_h_over_d)
    p0, p0_fit = split_p0(p0_model or fit_p0_model(tip_obj, moduli.poisson,
                                                   tangential=tangential, h_over_d_max=limit))
    h_rel0 = np.clip(depth - h0, 0, None)
    unit = model_load(h_rel0, d, 1.0, p0, tip=tip_obj)
    E0 = modulus_guess_GPa or moduli.reduced_modulus_GPa or float(load @ unit / (unit @ unit))
    fit = run_fit(prep, depth, load, time, p0_fit, tip_obj, d0=d, E0=E0, h0=h0, fit_d=False,
                  fit_contact=fit_contact, fit_modulus=True)
    warns = list(fit.warnings)
    h_rel = depth - fit.contact_nm
    max_x = float(np.max(h_rel) / d)
    message = tip_obj.validity_warning(max_x)
    if message:
        warns.append(message)
    beyond_model = max_x > p0.h_over_d_range[1]
    if beyond_model:
        warns.append(beyond_model_warning(max_x, p0))
    radius = getattr(tip_obj, "radius_nm", None)
    hertz = fit_hertz(depth, load, fit.reduced_modulus_GPa, h0=h0, fit_contact=fit_contact,
                      radius_nm=radius)
    rms = float(np.sqrt(np.mean(fit.residuals_mN ** 2)))
    rms_rel = rms / float(np.max(load))
    flags, extra = quality_flags(
        not_elastic=prep.not_elastic, exponent=exponent,
        hertz_like=tip_obj.hertzian_loading,
        rms_relative=rms_rel, max_h_over_d=None)
    flags = list(fit.flags) + flags + (["beyond model"] if beyond_model else [])
    for w in warns:
        warnings.warn(w, FitQualityWarning if w in fit.warnings else ModelValidityWarning,
                      stacklevel=2)
    for w in extra:
        warnings.warn(w, FitQualityWarning, stacklevel=2)
    use = h_rel > 0
    # The pointwise E*_i = P_i / (pi h_i L_i P0_i) (eq. 17 at E* = 1) from the fit's own
    # model, whose P0 lookup is already built.
    if fit.fit_model is not None:
        unit = fit.fit_model.load(h_rel[use], d, 1.0)
    else:
        unit = model_load(h_rel[use], d, 1.0, p0, tip=tip_obj)
    E = fit.reduced_modulus_GPa
    sample = None
    if moduli.indenter_E_GPa is not None and moduli.indenter_poisson is not None:
        inv = 1.0 / E - (1.0 - moduli.indenter_poisson ** 2) / moduli.indenter_E_GPa
        if inv > 0:
            sample = float((1.0 - moduli.poisson ** 2) / inv)
    pop = prep.pop_in
    E_err = fit.reduced_modulus_err_GPa
    assert E_err is not None, "run_fit(fit_modulus=True) profiles E*, so its error exists"
    return ModulusFit(
        reduced_modulus_GPa=E, reduced_modulus_err_GPa=float(E_err),
        reduced_modulus_ci95_GPa=fit.reduced_modulus_ci95_GPa, sample_modulus_GPa=sample,
        bluntness_nm=d, poisson=moduli.poisson, tangential=tangential,
        tip=tip_obj.label(), contact_nm=fit.contact_nm, contact_err_nm=fit.contact_err_nm,
        pointwise_depth_nm=h_rel[use], pointwise_modulus_GPa=load[use] / unit, depth_nm=h_rel,
        load_mN=load, residuals_mN=fit.residuals_mN, rms_residual_mN=rms, rms_relative=rms_rel,
        max_h_over_d=max_x, hertz=hertz, hertz_exponent=exponent, flags=tuple(flags),
        error_method=fit.error_method, preparation=record_of(prep), curve=prep.name,
        source=prep.source, pop_in_depth_nm=None if pop is None else pop.depth_nm,
        pop_in_load_mN=None if pop is None else pop.load_mN, warnings=tuple(warns + extra),
        notes=prep.notes)
