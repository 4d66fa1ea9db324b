"""The computation of one screening row: moduli, P0 with and without TD, loads, stiffness,
eq. 8, the modulus bias and validity flags.

Workers run :func:`run_chunk` on plain picklable inputs (the 6x6 Voigt matrix, a name, the
settings) and return plain dicts; the database is written only by the main process.
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np

from ..indentation import RIGID_TIP_RATIO, sample_moduli
from ..materials import ElasticConstants
from ..model.contact import ModelValidityWarning
from ..model.curves import NM2_GPA_TO_MN, load_curve_from_modulus
from ..model.universal import coupling_strength, formula_for, table_for
from ..validation import MAX_MODULUS_GPA, check_modulus_GPa
from .settings import ScreenSettings

__all__ = ["compute_one", "compute_table_batch", "run_chunk"]


def _message(error: BaseException) -> str:
    if isinstance(error, KeyError) and error.args:
        return str(error.args[0])
    return str(error) or type(error).__name__


def _row(name, E, nu, M, Er, zener, settings: ScreenSettings, *, depths, P0_td, P0_no,
         load_td, load_no, S_td, S_no, dev_formula_h, b, P0_half, method, error_estimate):
    """Key-value pairs and data of one successful item from its curves (all 1-D arrays
    over ``settings.curve_depths_nm``)."""
    curve = np.asarray(settings.curve_depths_nm)
    requested = np.searchsorted(curve, np.round(settings.depths_nm, 12))
    hmax = settings.hmax_nm
    i_max = int(np.searchsorted(curve, round(hmax, 12)))
    i_b = int(np.searchsorted(curve, round(hmax - settings.hf_nm, 12)))
    dev = (P0_td - P0_no) / P0_td
    d = settings.bluntness_nm
    x = (hmax - settings.hf_nm) / d if d else float("nan")
    bias = float(S_no[i_b] / S_td[i_b])
    depth_ok = settings.tip.validity_warning(hmax / d if d else 1.0) is None
    rigid_ok = not (math.isfinite(settings.indenter.E_GPa)
                    and E / settings.indenter.E_GPa > RIGID_TIP_RATIO)
    # Searchable numbers as key-value pairs (each costs ase.db a key check per row, so only
    # the ones worth querying); the rest in ``data`` (see ``to_dataframe(data=True)``).
    kv = {
        "E_GPa": E, "nu": nu, "M_GPa": M, "Er_GPa": Er, "hmax_nm": hmax,
        "P_td_mN": float(load_td[i_max]), "P_notd_mN": float(load_no[i_max]),
        "dev": float(dev[i_max]), "dev_eq8": float(dev_formula_h[i_max]),
        "bias_E": bias, "bias_eq11": float(1.0 - b * math.sqrt(x)), "bias_eq12": 1.0 - b,
        "error_estimate": error_estimate, "method": method,
        "valid": bool(depth_ok and rigid_ok),
    }
    if zener is not None:
        kv["zener"] = zener
    data = {
        "P0_td": float(P0_td[i_max]), "P0_notd": float(P0_no[i_max]),
        "S_td_mN_per_nm": float(S_td[i_max]), "overestimate_pct": 100.0 * (1.0 / bias - 1.0),
        "b_nu": b, "P0_half": P0_half, "valid_depth": bool(depth_ok),
        "valid_rigid_tip": bool(rigid_ok),
        "at_depths": np.vstack([np.asarray(settings.depths_nm), load_td[requested],
                                load_no[requested], dev[requested], dev_formula_h[requested]]),
        "at_depths_rows": "depth_nm,P_td_mN,P_notd_mN,dev,dev_eq8",
        "curve": np.vstack([curve, load_td, load_no, S_td, S_no, P0_td, P0_no]),
        "curve_rows": "depth_nm,P_td_mN,P_notd_mN,S_td_mN_per_nm,S_notd_mN_per_nm,P0_td,"
                      "P0_notd",
    }
    return kv, data


def compute_one(voigt, name, settings: ScreenSettings):
    """One item through the public API (any method).

    Parameters
    ----------
    voigt : array_like (6, 6)
        Elastic constants in GPa (Voigt notation).
    name : str
    settings : ScreenSettings

    Returns
    -------
    (dict, dict)
        Key-value pairs and data of the row. Raises on failure (a modulus that looks
        like Pa included).
    """
    constants = ElasticConstants(voigt, name=name)
    moduli = sample_moduli(constants, indenter=settings.indenter,
                           surface_normal=settings.surface_normal)
    check_modulus_GPa(moduli.E_GPa, f"E_GPa (VRH) of {name}")
    check_modulus_GPa(moduli.indentation_modulus_GPa, f"indentation modulus of {name}")
    depths = np.asarray(settings.curve_depths_nm)
    curves = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelValidityWarning)  # recorded as flags
        for td in (True, False):
            curves[td] = load_curve_from_modulus(
                moduli.reduced_modulus_GPa, moduli.poisson, bluntness_nm=settings.bluntness_nm,
                depth_nm=depths, tip=settings.tip, tangential=td, method=settings.method,
                tol=settings.tol)
    b, P0_half, dev_formula = _eq8(settings, moduli.poisson, depths)
    td, no = curves[True], curves[False]
    return _row(name, moduli.E_GPa, moduli.poisson, moduli.indentation_modulus_GPa,
                moduli.reduced_modulus_GPa, moduli.zener_ratio, settings, depths=depths,
                P0_td=td.P0, P0_no=no.P0, load_td=td.load_mN, load_no=no.load_mN,
                S_td=td.stiffness_mN_per_nm, S_no=no.stiffness_mN_per_nm,
                dev_formula_h=dev_formula, b=b, P0_half=P0_half, method=td.method,
                error_estimate=max(td.error_estimate, no.error_estimate))


def _eq8(settings, nu, depths):
    """b(nu), P0(nu=0.5) and eq. 8 at the depths, from the Table-1 fit of the tip."""
    formula = formula_for(settings.tip)
    if formula is None or not settings.bluntness_nm:
        nan = np.full(len(depths), np.nan)
        return float("nan"), float("nan"), nan
    b = formula.coefficients(nu)[0]  # b(nu) of the Table-1 fit (eqs. 8, 11, 12)
    root = np.sqrt(np.asarray(depths) / settings.bluntness_nm)
    return b, formula.P0_half, b * root / (formula.P0_half + b * root)


def _vrh_batch(voigt: np.ndarray):
    """VRH E and nu of a stack of Voigt matrices (n, 6, 6), as ElasticConstants does."""
    C = voigt
    S = np.linalg.inv(C)
    S = 0.5 * (S + np.swapaxes(S, 1, 2))
    tr3 = lambda A: A[:, 0, 0] + A[:, 1, 1] + A[:, 2, 2]  # noqa: E731
    off = lambda A: A[:, 0, 1] + A[:, 1, 2] + A[:, 0, 2]  # noqa: E731
    sh = lambda A: A[:, 3, 3] + A[:, 4, 4] + A[:, 5, 5]  # noqa: E731
    KV = (tr3(C) + 2.0 * off(C)) / 9.0
    KR = 1.0 / (tr3(S) + 2.0 * off(S))
    GV = (tr3(C) - off(C) + 3.0 * sh(C)) / 15.0
    GR = 15.0 / (4.0 * (tr3(S) - off(S)) + 3.0 * sh(S))
    K, G = 0.5 * (KV + KR), 0.5 * (GV + GR)
    return 9.0 * K * G / (3.0 * K + G), (3.0 * K - 2.0 * G) / (2.0 * (3.0 * K + G))


def _one_by_one(voigts, names, settings):
    out = []
    for voigt, name in zip(voigts, names):
        try:
            out.append(compute_one(voigt, name, settings))
        except Exception as error:  # noqa: BLE001 - one bad item must not stop the run
            out.append(f"{type(error).__name__}: {_message(error)}")
    return out


def compute_table_batch(voigts, names, settings: ScreenSettings, zeners=None):
    """The table method for many items at once, vectorised over items and depths.

    Gives the same numbers as :func:`compute_one` (checked in the tests to 1e-9); returns
    a list of ``(kv, data)`` or an error message per item.
    """
    tip = settings.tip
    table, formula = table_for(tip), formula_for(tip)
    if table is None or formula is None or settings.surface_normal is not None:
        return _one_by_one(voigts, names, settings)
    V = np.asarray(voigts, dtype=float).reshape(-1, 6, 6)
    E, nu = _vrh_batch(V)
    M = E / (1.0 - nu * nu)
    Er = 1.0 / (1.0 / M + settings.indenter.compliance_term)
    depth = np.asarray(settings.curve_depths_nm)
    d = settings.bluntness_nm
    h = tip.h_over_d(depth, d)
    L = tip.length_scale_nm(depth, d)
    q = coupling_strength(h[None, :], nu[:, None])
    in_range = (np.max(q, axis=1) <= table.q[-1] * (1 + 1e-12)) & (nu > -1) & (nu <= 0.5)
    units_ok = (E <= MAX_MODULUS_GPA) & (M <= MAX_MODULUS_GPA)
    ok = in_range & units_ok
    nu_ok = np.where(ok, nu, 0.3)[:, None]
    P0 = table(h[None, :], nu_ok)
    step = 1e-5 * h
    dP0 = (table(h + step, nu_ok) - table(h - step, nu_ok)) / (2 * step)
    P0_half = table.P0_half
    eps = 1e-6 * depth
    hl = lambda x: x * tip.length_scale_nm(x, d)  # noqa: E731
    d_hl = (hl(depth + eps) - hl(depth - eps)) / (2 * eps)
    pref = np.pi * Er[:, None] * NM2_GPA_TO_MN
    load_td = pref * depth * L * P0
    load_no = pref * depth * L * P0_half
    S_td = pref * (d_hl * P0 + depth * L * dP0 * (h / depth))
    S_no = pref * (d_hl * P0_half)
    b = np.interp(np.where(ok, nu, 0.3), formula.poisson, formula.b)
    root = np.sqrt(depth / d)
    error = float(table.error_estimate)
    out = []
    for i, name in enumerate(names):
        if not units_ok[i]:
            try:  # the one-line "looks like Pa" message
                check_modulus_GPa(float(E[i]), f"E_GPa (VRH) of {name}")
                check_modulus_GPa(float(M[i]), f"indentation modulus of {name}")
            except ValueError as bad:
                out.append(f"ValueError: {bad}")
            continue
        if not ok[i]:
            if settings.method == "auto":  # beyond the table: the BEM for this item only
                out.extend(_one_by_one([voigts[i]], [name], settings))
                continue
            out.append(f"eps(nu) sqrt(h/d) = {float(np.max(q[i])):.3g} is beyond the table "
                       f"(q <= {table.q[-1]:.3g}, nu = {nu[i]:.3g}); use method='bem'")
            continue
        out.append(_row(
            name, float(E[i]), float(nu[i]), float(M[i]), float(Er[i]),
            None if zeners is None else zeners[i], settings, depths=depth,
            P0_td=P0[i], P0_no=np.full(depth.shape, P0_half), load_td=load_td[i],
            load_no=load_no[i], S_td=S_td[i], S_no=S_no[i],
            dev_formula_h=b[i] * root / (P0_half + b[i] * root), b=float(b[i]),
            P0_half=P0_half, method="table", error_estimate=error))
    return out


def run_chunk(chunk, settings: ScreenSettings, batch: bool):
    """Worker entry point.

    Parameters
    ----------
    chunk : list of (key, voigt as nested lists, name, zener)
    settings : ScreenSettings
    batch : bool
        Vectorised table path (:func:`compute_table_batch`) or one item at a time.

    Returns
    -------
    (list of (key, result), float)
        ``result`` is ``(kv, data)`` or an error message; the seconds spent.
    """
    t0 = time.perf_counter()
    if batch:
        results = compute_table_batch([c[1] for c in chunk], [c[2] for c in chunk],
                                      settings, [c[3] for c in chunk])
    else:
        results = _one_by_one([c[1] for c in chunk], [c[2] for c in chunk], settings)
    return [(c[0], r) for c, r in zip(chunk, results)], time.perf_counter() - t0
