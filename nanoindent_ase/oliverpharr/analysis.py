"""``oliver_pharr``: modulus and hardness from every unloading cycle of measured curves.

Per cycle: the power law ``P = B (h - h_f)^m`` over a fraction of the unloading (default
20-95 % of Pmax), ``S = dP/dh`` at Pmax (optionally Feng-Ngan creep-corrected), the frame
compliance removed (``1/S - C_f``, ``h - C_f P``), ``hc = hmax - eps Pmax/S``, ``A(hc)``,
``Er = sqrt(pi) S / (2 beta gamma sqrt(A))``, E from Er and the indenter, ``H = Pmax/A``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..validation import MAX_MODULUS_GPA, as_bool, as_float
from ._common import Settings, choose_area, choose_compliance, plane_modulus, reduced_modulus
from ._cycles import CycleData, curve_cycles, drift_corrected, expand_sources, zeroed_depth
from .area import AreaFunction, format_coefficients
from .calibration import as_calibration
from .csm import csm_profile, has_csm
from .options import OliverPharrOptions, resolve_options
from .results import CycleResult, OliverPharrResult
from .unloading import creep_term, epsilon_from_m, fit_unloading

__all__ = ["oliver_pharr"]

#: The area function must be positive and rising from this fraction of hc up to hc.
AREA_CHECK_FRACTION = 0.5
#: A creep term above this fraction of the measured 1/S flags the cycle ``creep``.
CREEP_FLAG_FRACTION = 0.05
#: A fit whose rms residual exceeds this fraction of Pmax is flagged ``fit_rms_high``.
RMS_FLAG = 0.01
#: Outlier test: depth at Pmax off the median of comparable cycles by more than this many
#: robust standard deviations and more than :data:`OUTLIER_MIN_RELATIVE` of the median.
OUTLIER_Z = 3.5
OUTLIER_MIN_RELATIVE = 0.02


def _first_pass(
    item,
    data: CycleData,
    *,
    settings: Settings,
    area: AreaFunction,
    compliance: float,
    fit_range,
    creep_correction: bool,
    depth_zero: str,
) -> dict:
    """Everything up to hc (no gamma yet); raises ValueError for a cycle that cannot be analysed."""
    fit = fit_unloading(data.unload_depth_nm, data.unload_load_mN, fit_range=fit_range)
    flags = []
    if fit.m_at_bound:
        flags.append("m_at_bound")
    if fit.rms_relative > RMS_FLAG:
        flags.append("fit_rms_high")
    if float(np.min(data.unload_load_mN)) > 1.02 * fit.fit_range[0] * fit.Pmax_mN:
        flags.append("partial_fit_range")
    compliance_measured = 1.0 / fit.S_mN_per_nm
    term, rate = float("nan"), float("nan")
    if (
        data.hold_depth_nm is not None
        and data.hold_time_s is not None
        and data.unload_time_s is not None
    ):
        term, rate = creep_term(
            data.hold_time_s, data.hold_depth_nm, data.unload_time_s, data.unload_load_mN
        )
        if np.isfinite(term) and term > CREEP_FLAG_FRACTION * compliance_measured:
            flags.append("creep")
    corrected = bool(creep_correction and np.isfinite(term))
    if corrected:
        compliance_measured += term
    if compliance >= compliance_measured:
        raise ValueError(
            f"frame compliance {compliance:.4g} nm/mN is not below this cycle's measured 1/S = "
            f"{compliance_measured:.4g} nm/mN: refused for this cycle"
        )
    stiffness = 1.0 / (compliance_measured - compliance)
    hmax = fit.hmax_nm - compliance * fit.Pmax_mN
    eps = epsilon_from_m(fit.m) if settings.epsilon == "auto" else float(settings.epsilon)
    hc = hmax - eps * fit.Pmax_mN / stiffness
    if not hc > 0:
        raise ValueError(
            f"contact depth hc = {hc:.4g} nm is not positive (hmax {hmax:.4g} nm, "
            f"Pmax/S {fit.Pmax_mN / stiffness:.4g} nm): is the depth zeroed at the surface?"
        )
    # The area must rise over the contact depths a cycle spans while it unloads elastically
    # (hc/2 to hc); below that, instrument fits (Hysitron C0..C5) often turn down: flagged.
    where = area.first_non_monotonic(hc, AREA_CHECK_FRACTION * hc)
    if where is not None:
        raise ValueError(
            f"area function {format_coefficients(area.coefficients)} is not monotonic "
            f"below hc = {hc:.4g} nm (A not positive and rising at {where:.4g} nm)"
        )
    if area.first_non_monotonic(hc, 0.1 * hc) is not None:
        flags.append("area_turns_down_below_hc")
    # S error scaled like S by the frame correction: dS_s/dS = (S_s/S)^2.
    s_err = fit.S_err_mN_per_nm * (stiffness / fit.S_mN_per_nm) ** 2
    return dict(
        file=item.file,
        test=item.test,
        cycle=data.index,
        Pmax_mN=fit.Pmax_mN,
        hmax_nm=hmax,
        hc_nm=hc,
        S_mN_per_nm=stiffness,
        S_err_mN_per_nm=s_err,
        S_measured_mN_per_nm=fit.S_mN_per_nm,
        m=fit.m,
        m_err=fit.m_err,
        final_depth_nm=fit.final_depth_nm,
        epsilon=eps,
        fit_low=fit.fit_range[0],
        fit_high=fit.fit_range[1],
        fit_points=fit.n_points,
        fit_rms_relative=fit.rms_relative,
        frame_compliance_nm_per_mN=compliance,
        creep_term_nm_per_mN=term,
        creep_rate_nm_per_s=rate,
        creep_corrected=corrected,
        area_source=area.source,
        depth_zero=depth_zero,
        flags=tuple(flags),
        _area=area,
    )


def _finish(core: dict, settings: Settings, calibration) -> CycleResult:
    """Area, gammas, moduli, hardness and their errors."""
    area: AreaFunction = core.pop("_area")
    hc, S, P, eps = core["hc_nm"], core["S_mN_per_nm"], core["Pmax_mN"], core["epsilon"]
    A = float(area(hc))
    used, hbp, refined = (float(g) for g in settings.gammas(hc, eps, area))
    er = float(reduced_modulus(S, A, settings.beta, used))
    nu, tip = settings.poisson, settings.indenter
    E = float(plane_modulus(er, nu, tip))
    if not (np.isfinite(E) and er <= MAX_MODULUS_GPA):
        raise ValueError(_implausible_modulus(er, tip))
    e_of = {
        g: float(plane_modulus(reduced_modulus(S, A, settings.beta, g), nu, tip))
        for g in (1.0, hbp, refined)
        if np.isfinite(g)
    }
    # Errors: S moves hc (and so A) with it; the area function's own covariance on top.
    dA_dhc = float(area.derivative(hc))
    dS = core["S_err_mN_per_nm"]
    dhc_dS = eps * P / S**2
    rel_er_S = dS * (1.0 / S - 0.5 * dA_dhc * dhc_dS / A)
    rel_A_coef = float(area.error(hc)) / A
    rel_er = float(np.hypot(rel_er_S, 0.5 * rel_A_coef))
    area_err = float(np.hypot(dA_dhc * dhc_dS * dS, rel_A_coef * A))
    dE_dEr = E**2 / ((1.0 - nu**2) * er**2) if np.isfinite(E) else float("nan")
    H = P / A * 1e6
    flags = list(core.pop("flags"))
    if area.source == "ideal":
        flags.append("ideal_area")
    if calibration is not None:
        low, high = calibration.depth_range_nm
        if not (0.9 * low <= hc <= 1.1 * high):
            flags.append("outside_calibration")
    if settings.gamma_model is not None and not bool(settings.gamma_model.covers(hc)):
        flags.append("gamma_extrapolated")
    return CycleResult(
        **core,
        area_nm2=A,
        area_err_nm2=area_err,
        Er_GPa=er,
        Er_err_GPa=rel_er * er,
        E_GPa=E,
        E_err_GPa=rel_er * er * dE_dEr,
        H_GPa=H,
        H_err_GPa=H * area_err / A,
        gamma=used,
        gamma_hbp=hbp,
        gamma_refined=refined,
        E_gamma1_GPa=e_of.get(1.0, float("nan")),
        E_hbp_GPa=e_of.get(hbp, float("nan")),
        E_refined_GPa=e_of.get(refined, float("nan")),
        flags=tuple(flags),
    )


def _implausible_modulus(er: float, indenter) -> str:
    """Why a reduced modulus no sample can have was refused (mostly a units mistake)."""
    own = indenter.compliance_term  # 1 / the indenter's plane-strain modulus (0: rigid)
    if own > 0 and er * own >= 1.0:
        limit = (f"at or above the {indenter.name} indenter's own plane-strain modulus "
                 f"({1.0 / own:.4g} GPa)")
    else:
        limit = f"stiffer than any solid (> {MAX_MODULUS_GPA:g} GPa)"
    return (f"reduced modulus Er = {er:.4g} GPa is {limit}: no sample modulus follows; "
            f"check the units (loads in mN, not uN; depths in nm) and the area function")


def _finished(core, settings: Settings, calibration) -> CycleResult:
    """:func:`_finish`, or the cycle's failure row with the reason."""
    if isinstance(core, CycleResult):
        return core
    try:
        return _finish(dict(core), settings, calibration)
    except ValueError as error:
        return CycleResult(core["file"], core["test"], core["cycle"], error=str(error))


def _flag_outliers(rows: list[CycleResult]) -> list[CycleResult]:
    """Flag ``outlier_hmax`` on cycles whose depth at Pmax is far from comparable ones'
    (same file, Pmax within 10 %; at least 3 of them)."""
    out = list(rows)
    good = [i for i, r in enumerate(rows) if r.ok]
    for i in good:
        peers = [
            j
            for j in good
            if rows[j].file == rows[i].file
            and abs(rows[j].Pmax_mN - rows[i].Pmax_mN) <= 0.1 * rows[i].Pmax_mN
        ]
        if len(peers) < 3:
            continue
        depths = np.array([rows[j].hmax_nm for j in peers])
        median = float(np.median(depths))
        spread = 1.4826 * float(np.median(np.abs(depths - median)))
        deviation = abs(rows[i].hmax_nm - median)
        if deviation > OUTLIER_Z * spread and deviation > OUTLIER_MIN_RELATIVE * median:
            out[i] = dataclasses.replace(rows[i], flags=(*rows[i].flags, "outlier_hmax"))
    return out


#: The keywords of :func:`oliver_pharr` beside the option fields (for the error message).
OWN_KEYWORDS = ("poisson", "options", "calibration", "area", "frame_compliance_nm_per_mN",
                "creep_correction", "csm", "gamma_model")


def oliver_pharr(
    source,
    *,
    poisson,
    options: OliverPharrOptions | None = None,
    calibration=None,
    area=None,
    frame_compliance_nm_per_mN=None,
    creep_correction=False,
    csm=True,
    gamma_model=None,
    **overrides,
) -> OliverPharrResult:
    """Oliver-Pharr modulus and hardness of every unloading cycle in ``source``.

    Parameters
    ----------
    source : path, MeasuredCurve or list of them
        Instrument files (read with :func:`nanoindent_ase.io.read_curves`) or curves.
    poisson : float
        Sample Poisson ratio (E from Er, and the TD correction).
    options : OliverPharrOptions, optional
        The analysis choices (gamma, bluntness_nm, tip, indenter, beta, epsilon,
        fit_range, drift); the same object serves :func:`calibrate`. Default
        ``OliverPharrOptions()``.
    calibration : Calibration or path, optional
        Frame compliance and area function from :func:`calibrate` (or its JSON file).
    area : sequence of float or AreaFunction, optional
        ``C0, C1, ...`` in nm units for ``A = sum C_i hc^(2^(1-i))``; overrides the
        calibration's. Without either, the file's coefficients, else the tip's ideal area.
    frame_compliance_nm_per_mN : float, optional
        Overrides the calibration's. Subtracted from ``1/S`` and ``C_f P`` from the depth.
    creep_correction : bool
        Apply Feng-Ngan's creep term ``hdot/|Pdot|`` to 1/S (it is computed and flagged
        either way).
    csm : bool
        Also compute E(h), H(h) profiles where the curve has harmonic stiffness.
    gamma_model : GammaModel, optional
        A refined-gamma model built beforehand (saves its BEM time on repeated calls).
    **overrides
        Fields of :class:`OliverPharrOptions` by name, applied over ``options``
        (``gamma="hbp"``, ``bluntness_nm=30``, ...); ``beta`` defaults to the
        calibration's. An unknown name is a TypeError listing the valid ones.

    Returns
    -------
    OliverPharrResult
        ``.cycles`` (one :class:`CycleResult` per cycle, failures as rows with ``error``),
        ``.profiles`` (CSM), ``.warnings``, ``.settings``.
    """
    options = resolve_options(options, overrides, "oliver_pharr", OWN_KEYWORDS)
    fit_range, drift = options.fit_range, options.drift
    calibration = as_calibration(calibration)
    creep_correction = as_bool(creep_correction, "creep_correction")
    csm = as_bool(csm, "csm")
    if frame_compliance_nm_per_mN is not None:
        frame_compliance_nm_per_mN = as_float(frame_compliance_nm_per_mN,
                                              "frame_compliance_nm_per_mN")
    settings = Settings.create(poisson, options, gamma_model=gamma_model,
                               beta=None if calibration is None else calibration.beta)
    if area is not None and not isinstance(area, AreaFunction):
        area = AreaFunction(tuple(area), source="user")
    warnings: list[str] = []
    if calibration is not None and str(calibration.gamma) != str(settings.gamma):
        warnings.append(
            f"the calibration was made with gamma={calibration.gamma}, this analysis "
            f"uses gamma={settings.gamma}: E scales with their ratio"
        )
    if frame_compliance_nm_per_mN is not None and frame_compliance_nm_per_mN < 0:
        warnings.append(
            f"negative frame compliance {frame_compliance_nm_per_mN:.4g} nm/mN "
            "applied because it was given explicitly (it is unphysical: it usually "
            "absorbs creep or a size effect)"
        )
    elif (frame_compliance_nm_per_mN is None and calibration is not None
          and calibration.frame_compliance_nm_per_mN < 0):
        warnings.append(
            f"negative frame compliance {calibration.frame_compliance_nm_per_mN:.4g} nm/mN "
            "of the calibration applied (it is unphysical: it usually absorbs creep or a "
            "size effect; override with frame_compliance_nm_per_mN=0)"
        )
    items = expand_sources(source)
    if not items:
        raise ValueError(f"source holds no test to analyse, got {source!r}")
    cores: list = []
    csm_inputs: list = []
    for item in items:
        if item.curve is None:
            cores.append(CycleResult(item.file, item.test, error=item.error))
            continue
        try:
            curve = item.curve
            drift_note = ""
            if drift is not False:
                curve, drift_note = drift_corrected(curve, drift)
            depth, depth_zero = zeroed_depth(curve)
            if drift_note:
                depth_zero = f"{depth_zero}; drift: {drift_note}"
            cycle_area, note = choose_area(area, calibration, curve, settings.tip)
            compliance, _ = choose_compliance(frame_compliance_nm_per_mN, calibration, curve)
            cycles = curve_cycles(curve, depth)
        except ValueError as error:
            cores.append(CycleResult(item.file, item.test, error=str(error)))
            continue
        if note and note not in warnings:
            warnings.append(note)
        if not cycles:
            cores.append(CycleResult(item.file, item.test, error="no unloading in this test"))
        for data in cycles:
            try:
                cores.append(
                    _first_pass(
                        item,
                        data,
                        settings=settings,
                        area=cycle_area,
                        compliance=compliance,
                        fit_range=fit_range,
                        creep_correction=creep_correction,
                        depth_zero=depth_zero,
                    )
                )
            except ValueError as error:
                cores.append(CycleResult(item.file, item.test, data.index, error=str(error)))
        if csm and has_csm(item.curve):
            csm_inputs.append((item, depth, cycle_area, compliance))
    hc_values = [c["hc_nm"] for c in cores if isinstance(c, dict)]
    hc_max = max(hc_values, default=1.0)
    for _, depth, _, _ in csm_inputs:
        hc_max = max(hc_max, float(np.max(depth)))
    settings = settings.with_gamma_model(hc_max)
    rows = [_finished(c, settings, calibration) for c in cores]
    rows = _flag_outliers(rows)
    profiles = []
    for item, depth, cycle_area, compliance in csm_inputs:
        try:
            profiles.append(
                csm_profile(item, depth, settings=settings, area=cycle_area, compliance=compliance)
            )
        except ValueError as error:
            warnings.append(f"{item.file}#{item.test}: no CSM profile: {error}")
    if settings.gamma_model is not None:
        warnings.extend(f"refined gamma: {n}" for n in settings.gamma_model.notes)
    failed = sum(1 for r in rows if not r.ok)
    if failed:
        warnings.append(f"{failed} of {len(rows)} cycles could not be analysed (see their 'error')")
    info = settings.to_dict()
    info.update(
        drift=drift,
        fit_range=list(fit_range),
        creep_correction=bool(creep_correction),
        frame_compliance_nm_per_mN=frame_compliance_nm_per_mN,
        area_coefficients=None if area is None else list(area.coefficients),
        calibration=None if calibration is None else calibration.to_dict(points=False),
    )
    return OliverPharrResult(tuple(rows), tuple(warnings), tuple(profiles), info)
