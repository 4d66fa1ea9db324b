"""``calibrate``: frame compliance and area function from a reference of known modulus.

``calibrate`` collects ``(h, P, S)`` triples from every unloading (the power-law stiffness
at Pmax) and, where the files have it, every CSM point of the loading, then:

1. frame compliance ``C_f``: the intercept of ``1/S = C_f + sqrt(pi H) / (2 beta gamma Er)
   / sqrt(P)`` over the deeper points (depth above half the deepest, where H and E are
   constant), with its standard error (method ``"stiffness"``); or Oliver and Pharr's
   iteration (``"iterative"``): area function and ``C_f`` refitted in turn, ``C_f`` the
   intercept of ``1/S`` against ``1/(gamma sqrt(A(hc)))`` over the same points;
2. area: ``A = pi S^2 / (4 beta^2 gamma^2 Er^2)`` at ``hc = h - C_f P - eps P / S``,
   fitted by :func:`~nanoindent_ase.oliverpharr.fit_area_function` (relative residuals,
   ``n_terms`` terms, C0 free or fixed).

A negative compliance is unphysical (it absorbs creep or a size effect): it is kept in
``frame_compliance_fit_nm_per_mN``, warned, and not applied (``frame_compliance_nm_per_mN``
is 0) unless ``allow_negative_compliance=True``. A non-monotonic area function is refused.
"""

from __future__ import annotations

import numpy as np

from ..validation import as_bool, as_float, as_int, check_length_nm, check_modulus_GPa
from ._common import MN_PER_NM2_IN_GPA, Settings
from ._cycles import curve_cycles, drift_corrected, expand_sources, zeroed_depth
from .area import fit_area_points, ideal_area_function
from .calibration import Calibration
from .csm import csm_points, has_csm
from .options import OliverPharrOptions, resolve_options
from .unloading import epsilon_from_m, fit_unloading

__all__ = ["calibrate"]

#: Points deeper than this fraction of the deepest enter the compliance fit.
COMPLIANCE_DEPTH_FRACTION = 0.5
#: Default floor of the calibration data, as a fraction of the deepest point.
MIN_DEPTH_FRACTION = 0.01
#: Points kept in the saved calibration for plots.
MAX_SAVED_POINTS = 2000
#: The keywords of :func:`calibrate` beside the option fields (for the error message).
OWN_KEYWORDS = ("modulus_GPa", "poisson", "options", "n_terms", "C0", "compliance_method",
                "allow_negative_compliance", "use_csm", "use_unloading", "min_depth_nm")


def _collect(sources, use_csm: bool, use_unloading: bool, options: OliverPharrOptions):
    """(h, P, S, eps, kind, test) arrays from every unloading and CSM point; and notes."""
    fit_range, epsilon = options.fit_range, options.epsilon
    h: list[np.ndarray] = []
    p: list[np.ndarray] = []
    s: list[np.ndarray] = []
    eps: list[np.ndarray] = []
    kind: list[np.ndarray] = []
    tests: set[tuple[str, str]] = set()
    notes: list[str] = []
    for item in expand_sources(sources):
        if item.curve is None:
            notes.append(f"{item.file}#{item.test}: skipped: {item.error}")
            continue
        curve = item.curve
        try:
            if options.drift is not False:
                curve, _ = drift_corrected(curve, options.drift)
            depth, _ = zeroed_depth(curve)
        except ValueError as error:
            notes.append(f"{item.file}#{item.test}: skipped: {error}")
            continue
        if use_unloading:
            for data in curve_cycles(curve, depth):
                try:
                    fit = fit_unloading(
                        data.unload_depth_nm, data.unload_load_mN, fit_range=fit_range
                    )
                except ValueError as error:
                    notes.append(f"{item.file}#{item.test} cycle {data.index}: skipped: {error}")
                    continue
                h.append(np.array([fit.hmax_nm]))
                p.append(np.array([fit.Pmax_mN]))
                s.append(np.array([fit.S_mN_per_nm]))
                e = epsilon_from_m(fit.m) if epsilon == "auto" else float(epsilon)
                eps.append(np.array([e]))
                kind.append(np.array(["unloading"]))
                tests.add((item.file, item.test))
        if use_csm and has_csm(curve):
            _, dh, dp, ds = csm_points(curve, depth)
            h.append(dh)
            p.append(dp)
            s.append(ds)
            eps.append(np.full(dh.size, 0.75))
            kind.append(np.array(["csm"] * dh.size))
            tests.add((item.file, item.test))
    if not h:
        raise ValueError(
            "calibration: no unloading or CSM point could be used"
            + (f" ({notes[0]})" if notes else "")
        )
    cat = np.concatenate
    return cat(h), cat(p), cat(s), cat(eps), cat(kind), len(tests), notes


def _line_intercept(x, y):
    """Intercept, its standard error and the slope of a straight line through (x, y)."""
    if x.size < 3:
        raise ValueError(f"the compliance fit needs at least 3 points, got {x.size}")
    if np.ptp(x) <= 1e-9 * float(np.max(np.abs(x))):
        raise ValueError(f"the compliance fit needs tests at different peak loads; all "
                         f"{x.size} points share 1/sqrt(Pmax) = {float(x[0]):.4g}")
    coefficients, cov = np.polyfit(x, y, 1, cov=True)
    return float(coefficients[1]), float(np.sqrt(max(cov[1, 1], 0.0))), float(coefficients[0])


def _iterative_compliance(h, p, s, eps, deep, settings, er_mn, area_fit, warnings) -> float:
    """Oliver and Pharr's iteration: C_f the intercept of 1/S against 1/(gamma sqrt(A(hc)))
    over the deep points, with the area function refitted to every point in between."""
    area = ideal_area_function(settings.tip, settings.bluntness_nm)
    cf = 0.0
    for _ in range(100):
        ok = deep & (1.0 / s > cf)
        ss = 1.0 / (1.0 / s[ok] - cf)
        hc = h[ok] - cf * p[ok] - eps[ok] * p[ok] / ss
        g, _, _ = settings.gammas(hc, 0.75, area)
        x = 1.0 / (g * np.sqrt(np.clip(area(hc), 1e-12, None)))
        new, _, _ = _line_intercept(x, 1.0 / s[ok])
        area = area_fit(new)[0]
        if abs(new - cf) <= 1e-6 * (1.0 + abs(new)) + 1e-4 * float(np.median(1.0 / s[deep])):
            return new
        cf = new
    warnings.append("the iterative compliance did not settle in 100 rounds")
    return cf


def calibrate(
    sources,
    *,
    modulus_GPa,
    poisson,
    options: OliverPharrOptions | None = None,
    n_terms=3,
    C0=None,
    compliance_method="stiffness",
    allow_negative_compliance=False,
    use_csm=True,
    use_unloading=True,
    min_depth_nm=None,
    **overrides,
) -> Calibration:
    """Frame compliance and area function from reference measurements of known E and nu.

    Parameters
    ----------
    sources : path, MeasuredCurve or list of them
        The reference tests (e.g. fused silica, E = 72 GPa, nu = 0.18).
    modulus_GPa, poisson : float
        The reference's Young's modulus and Poisson ratio.
    options : OliverPharrOptions, optional
        The analysis choices, as in :func:`oliver_pharr`: the same must be used when
        applying the calibration. Default ``OliverPharrOptions()``.
    n_terms : int
        Terms of the area function (3: ``C0 hc^2 + C1 hc + C2 hc^(1/2)``).
    C0 : float, optional
        Hold ``C0`` at this value (e.g. 24.5); free by default.
    compliance_method : {"stiffness", "iterative"}
        Which frame compliance is applied (both are computed and reported).
    allow_negative_compliance : bool
        Apply a negative fitted compliance (it is otherwise reported and set to 0).
    use_csm, use_unloading : bool
        Which stiffness data enter.
    min_depth_nm : float, optional
        Leave out points shallower than this (nm). Default: 1 % of the deepest point, so
        the area is calibrated over the upper two decades of depth (the first nanometres
        of CSM stiffness are noise; what is left is also screened by the area fit's
        outlier rejection).
    **overrides
        Fields of :class:`OliverPharrOptions` by name (``gamma=1.0``, ``beta=1.0``,
        ``tip=...``), applied over ``options``; an unknown name is a TypeError listing
        the valid ones.

    Raises
    ------
    ValueError
        No usable data, too few points for the fits, or a non-monotonic area function.
    """
    options = resolve_options(options, overrides, "calibrate", OWN_KEYWORDS)
    if compliance_method not in ("stiffness", "iterative"):
        raise ValueError(
            f"compliance_method must be 'stiffness' or 'iterative', got {compliance_method!r}"
        )
    modulus = check_modulus_GPa(modulus_GPa, "modulus_GPa")
    n_terms = as_int(n_terms, "n_terms", minimum=1)
    C0 = None if C0 is None else as_float(C0, "C0")
    allow_negative_compliance = as_bool(allow_negative_compliance, "allow_negative_compliance")
    use_csm = as_bool(use_csm, "use_csm")
    use_unloading = as_bool(use_unloading, "use_unloading")
    min_depth = check_length_nm(min_depth_nm, "min_depth_nm", allow_zero=True, allow_none=True)
    settings = Settings.create(poisson, options)
    er = settings.indenter.reduced_modulus(modulus, settings.poisson)
    er_mn = er / MN_PER_NM2_IN_GPA
    h, p, s, eps, kind, n_tests, notes = _collect(sources, use_csm, use_unloading, options)
    floor = MIN_DEPTH_FRACTION * float(h.max()) if min_depth is None else min_depth
    keep = h >= floor
    if not np.any(keep):
        raise ValueError(f"calibration: min_depth_nm = {min_depth:g} leaves no point (the "
                         f"deepest is at {float(h.max()):.4g} nm)")
    h, p, s, eps, kind = h[keep], p[keep], s[keep], eps[keep], kind[keep]
    settings = settings.with_gamma_model(float(h.max()))
    warnings = list(notes)
    # The deeper half (at least the three deepest points): H and E constant there.
    deep = h >= min(COMPLIANCE_DEPTH_FRACTION * h.max(), np.sort(h)[-min(3, h.size)])
    cf_stiff, cf_stiff_err, _ = _line_intercept(1.0 / np.sqrt(p[deep]), 1.0 / s[deep])

    def area_fit(cf):
        ok = 1.0 / s > cf
        ss = 1.0 / (1.0 / s[ok] - cf)
        hc = h[ok] - cf * p[ok] - eps[ok] * p[ok] / ss
        use = hc > 0
        hc, ss = hc[use], ss[use]
        area = None
        g = np.ones_like(hc)
        for _ in range(3):  # gamma depends on hc and the area's log slope
            A = np.pi * ss**2 / (4.0 * settings.beta**2 * g**2 * er_mn**2)
            area, kept = fit_area_points(hc, A, n_terms=n_terms, C0=C0)
            g, _, _ = settings.gammas(hc, 0.75, area)
        return area, hc[kept], A[kept], hc.size

    cf_iter = _iterative_compliance(h, p, s, eps, deep, settings, er_mn, area_fit, warnings)
    fitted = cf_stiff if compliance_method == "stiffness" else cf_iter
    applied = fitted
    if fitted < 0:
        warnings.append(
            f"negative frame compliance {fitted:.4g} nm/mN from the {compliance_method} "
            "method is unphysical (creep or a size effect?): "
            + ("applied as asked" if allow_negative_compliance else "not applied (0 used)")
        )
        if not allow_negative_compliance:
            applied = 0.0
    above = int(np.count_nonzero(1.0 / s <= applied))
    if above:
        warnings.append(f"{above} points with 1/S not above the frame compliance "
                        f"{applied:.4g} nm/mN refused")
    area, hc, A, n_candidates = area_fit(applied)
    if hc.size < n_candidates:
        warnings.append(f"{n_candidates - hc.size} of {n_candidates} points left out of the area "
                        "fit (residual above 4 robust standard deviations: near-surface noise)")
    area.check_monotonic(float(hc.max()), "calibrated area function", hc_min_nm=float(hc.min()))
    rms = float(np.sqrt(np.mean((area(hc) / A - 1.0) ** 2)))
    step = max(1, hc.size // MAX_SAVED_POINTS)
    points = {
        "hc_nm": hc[::step].tolist(),
        "area_nm2": A[::step].tolist(),
        "inv_sqrt_P": (1.0 / np.sqrt(p[::step])).tolist(),
        "inv_S": (1.0 / s[::step]).tolist(),
        "deep": deep[::step].tolist(),
    }
    cov = np.asarray(area.covariance)
    return Calibration(
        frame_compliance_nm_per_mN=float(applied),
        frame_compliance_err_nm_per_mN=cf_stiff_err,
        frame_compliance_fit_nm_per_mN=float(fitted),
        compliance_method=compliance_method,
        frame_compliance_stiffness_nm_per_mN=cf_stiff,
        frame_compliance_iterative_nm_per_mN=cf_iter,
        area_coefficients=area.coefficients,
        area_coefficient_errors=tuple(area.errors),
        area_covariance=tuple(tuple(float(v) for v in r) for r in cov),
        depth_range_nm=(float(hc.min()), float(hc.max())),
        modulus_GPa=modulus,
        poisson=settings.poisson,
        reduced_modulus_GPa=float(er),
        beta=settings.beta,
        epsilon=settings.epsilon,
        gamma=settings.gamma,
        tip=settings.tip.label(),
        bluntness_nm=settings.bluntness_nm,
        n_points=int(hc.size),
        n_tests=n_tests,
        area_rms_relative=rms,
        warnings=tuple(warnings),
        points=points,
    )
