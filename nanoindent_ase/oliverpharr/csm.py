"""E(h) and H(h) from the harmonic contact stiffness of CSM (continuous stiffness) tests.

Each point of the loading with a valid harmonic stiffness is an Oliver-Pharr analysis of
its own: the frame compliance removed, ``hc = h - eps P / S`` (eps 0.75), ``A(hc)``, Er, E
and H, with the same gamma choices as the unloading analysis.
"""

from __future__ import annotations

import numpy as np

from ._common import Settings, plane_modulus, reduced_modulus
from .area import AreaFunction, format_coefficients
from .results import CsmProfile

__all__ = ["CSM_STIFFNESS", "csm_points", "csm_profile", "has_csm"]

#: The channel the readers give harmonic contact stiffness in (mN/nm).
CSM_STIFFNESS = "harmonic_stiffness_mN_per_nm"
#: The instrument's own E and H channels, kept beside ours.
CSM_MODULUS, CSM_HARDNESS = "modulus_GPa", "hardness_GPa"
#: CSM epsilon (the unloading exponent is not measured point by point).
CSM_EPSILON = 0.75


def has_csm(curve) -> bool:
    """Whether ``curve`` has a harmonic contact stiffness channel."""
    channels = getattr(curve, "channels", None) or {}
    return CSM_STIFFNESS in channels


def _loading_rows(curve) -> np.ndarray:
    """Row indices of the loading segments (first loading to the peak without segments)."""
    cycles = getattr(curve, "cycles", None)
    if cycles:
        return np.concatenate([np.arange(c.loading.start, c.loading.stop) for c in cycles])
    return np.arange(0, int(np.argmax(curve.load_mN)) + 1)


def csm_points(curve, depth_nm: np.ndarray):
    """(rows, depth, load, stiffness) of the loading points with a usable harmonic stiffness."""
    rows = _loading_rows(curve)
    stiffness = np.asarray(curve.channels[CSM_STIFFNESS], dtype=float)[rows]
    depth, load = depth_nm[rows], curve.load_mN[rows]
    ok = np.isfinite(stiffness) & (stiffness > 0) & (stiffness < 1e3) & (depth > 0) & (load > 0)
    return rows[ok], depth[ok], load[ok], stiffness[ok]


def csm_profile(
    item, depth_nm: np.ndarray, *, settings: Settings, area: AreaFunction, compliance: float
) -> CsmProfile:
    """The CSM profile of one test (see the module notes); ValueError if nothing is usable."""
    curve = item.curve
    rows, depth, load, stiffness = csm_points(curve, depth_nm)
    notes = []
    keep = 1.0 / stiffness > compliance
    if not np.all(keep):
        notes.append(
            f"{int(np.count_nonzero(~keep))} points with 1/S below the frame compliance "
            f"{compliance:.4g} nm/mN dropped"
        )
    rows, depth, load, stiffness = rows[keep], depth[keep], load[keep], stiffness[keep]
    s = 1.0 / (1.0 / stiffness - compliance)
    h = depth - compliance * load
    hc = h - CSM_EPSILON * load / s
    ok = hc > 0
    if not np.any(ok):
        raise ValueError("no CSM point with a positive contact depth")
    rows, h, load, s, hc = rows[ok], h[ok], load[ok], s[ok], hc[ok]
    rising = (area.derivative(hc) > 0) & (area(hc) > 0)
    if not np.any(rising):
        raise ValueError(f"area function {format_coefficients(area.coefficients)} is not "
                         f"positive and rising at any CSM contact depth")
    if not np.all(rising):
        notes.append(f"{int(np.count_nonzero(~rising))} points where the area function is not "
                     "positive and rising dropped")
    rows, h, load, s, hc = rows[rising], h[rising], load[rising], s[rising], hc[rising]
    A = area(hc)
    used, hbp, refined = settings.gammas(hc, CSM_EPSILON, area)
    nu, tip, beta = settings.poisson, settings.indenter, settings.beta
    er = reduced_modulus(s, A, beta, used)
    channels = curve.channels

    def instrument(name):
        if name not in channels:
            return None
        values = np.asarray(channels[name], dtype=float)[rows]
        return np.where(np.abs(values) < 1e100, values, np.nan)

    return CsmProfile(
        file=item.file,
        test=item.test,
        depth_nm=h,
        load_mN=load,
        hc_nm=hc,
        S_mN_per_nm=s,
        area_nm2=A,
        Er_GPa=er,
        E_GPa=plane_modulus(er, nu, tip),
        H_GPa=load / A * 1e6,
        E_gamma1_GPa=plane_modulus(reduced_modulus(s, A, beta, 1.0), nu, tip),
        E_hbp_GPa=plane_modulus(reduced_modulus(s, A, beta, hbp), nu, tip),
        E_refined_GPa=plane_modulus(reduced_modulus(s, A, beta, refined), nu, tip),
        instrument_E_GPa=instrument(CSM_MODULUS),
        instrument_H_GPa=instrument(CSM_HARDNESS),
        frame_compliance_nm_per_mN=float(compliance),
        notes=tuple(notes),
    )
