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

from ..indentation import RIGID_TIP_RATIO, AnisotropicLoadCurve, load_curve, sample_moduli
from ..materials import (
    ElasticConstants,
    indentation_moduli,
    plane_strain_modulus,
    reduced_modulus_from_plane_strain,
    vrh,
)
from ..model import ModelValidityWarning, load_and_stiffness, load_curve_from_modulus
from ..model.curves import eq8_deviation, eq11_bias
from ..model.universal import formula_for, table_for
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
    i_b = int(np.searchsorted(curve, round(hmax - settings.final_depth_nm, 12)))
    dev = (P0_td - P0_no) / P0_td
    d = settings.bluntness_nm
    x = (hmax - settings.final_depth_nm) / d if d else float("nan")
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
        "bias_E": bias, "bias_eq11": float(eq11_bias(b, x)), "bias_eq12": float(eq11_bias(b, 1.0)),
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
    depths = np.asarray(settings.curve_depths_nm)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelValidityWarning)  # recorded as flags
        if settings.anisotropic:
            td, no = (load_curve(
                constants, bluntness_nm=settings.bluntness_nm, depth_nm=depths,
                indenter=settings.indenter, tangential=tangential, method=settings.method,
                tip=settings.tip, tol=settings.tol, surface_normal=settings.surface_normal,
                anisotropic=True, tip_azimuth_deg=settings.tip_azimuth_deg)
                for tangential in (True, False))
        else:
            td, no = (load_curve_from_modulus(
                moduli.reduced_modulus_GPa, moduli.poisson, bluntness_nm=settings.bluntness_nm,
                depth_nm=depths, tip=settings.tip, tangential=tangential,
                method=settings.method, tol=settings.tol) for tangential in (True, False))
    b, P0_half, dev_formula = _eq8(settings, moduli.poisson, depths, formula_for(settings.tip))
    kv, data = _row(name, moduli.E_GPa, moduli.poisson, moduli.indentation_modulus_GPa,
                moduli.reduced_modulus_GPa, moduli.zener_ratio, settings, depths=depths,
                P0_td=td.P0, P0_no=no.P0, load_td=td.load_mN, load_no=no.load_mN,
                S_td=td.stiffness_mN_per_nm, S_no=no.stiffness_mN_per_nm,
                dev_formula_h=dev_formula, b=b, P0_half=P0_half, method=td.method,
                error_estimate=max(td.error_estimate, no.error_estimate))
    if isinstance(td, AnisotropicLoadCurve) and isinstance(no, AnisotropicLoadCurve):
        # The isotropic approximation's error at hmax, with TD (the searchable one) and
        # without (the non-circular contact alone).
        kv["model_error"] = td.model_error
        data["model_error_notd"] = no.model_error
    return kv, data


def _eq8(settings, nu, depths, formula):
    """b(nu), P0(nu=0.5) and eq. 8 at the depths, from ``formula``, the Table-1 fit of
    the tip (``formula_for(tip)``; NaN where there is none)."""
    if formula is None or not settings.bluntness_nm:
        nan = np.full(len(depths), np.nan)
        return float("nan"), float("nan"), nan
    b = formula.coefficients(nu)[0]  # b(nu) of the Table-1 fit (eqs. 8, 11, 12)
    h_over_d = np.asarray(depths) / settings.bluntness_nm
    return b, formula.P0_half, eq8_deviation(b, formula.P0_half, h_over_d)


def _one_by_one(voigts, names, settings):
    out = []
    for voigt, name in zip(voigts, names):
        try:
            out.append(compute_one(voigt, name, settings))
        except Exception as error:  # noqa: BLE001 - one bad item must not stop the run
            out.append(f"{type(error).__name__}: {_message(error)}")
    return out


def _covered(table, h_over_d, poisson) -> np.ndarray:
    """Per crystal: whether the table covers every depth at its Poisson ratio (one
    vectorised check when all are covered, the usual case; else crystal by crystal)."""
    if table.covers(h_over_d[None, :], poisson[:, None], True):
        return np.ones(len(poisson), bool)
    return np.fromiter((table.covers(h_over_d, nu, True) for nu in poisson), bool,
                       count=len(poisson))


def compute_table_batch(voigts, names, settings: ScreenSettings, zeners=None):
    """The table method for many items at once, vectorised over items and depths.

    The moduli come from :func:`nanoindent_ase.materials.vrh` (and
    :func:`~nanoindent_ase.materials.indentation_moduli` for a surface normal), P0 and
    its derivative from the tip's shipped table, the load and stiffness from
    :func:`nanoindent_ase.model.load_and_stiffness` -- one call each for the whole batch.
    Gives the numbers of :func:`compute_one` (checked in the tests to 1e-9); returns a
    list of ``(kv, data)`` or an error message per item. Items beyond the table run the
    BEM one by one with ``method="auto"`` and fail with ``method="table"``.
    """
    tip = settings.tip
    table = table_for(tip)
    if table is None or settings.anisotropic:
        return _one_by_one(voigts, names, settings)
    V = np.asarray(voigts, dtype=float).reshape(-1, 6, 6)
    moduli = vrh(V)
    E, nu = np.atleast_1d(moduli.youngs), np.atleast_1d(moduli.poisson)
    if settings.surface_normal is None:
        M = plane_strain_modulus(E, nu)
    else:
        M = np.atleast_1d(indentation_moduli(V, settings.surface_normal))
    Er = reduced_modulus_from_plane_strain(M, settings.indenter.compliance_term)
    depth = np.asarray(settings.curve_depths_nm)
    d = settings.bluntness_nm
    h = tip.h_over_d(depth, d)
    units_ok = (E <= MAX_MODULUS_GPA) & (M <= MAX_MODULUS_GPA)
    stable = (nu > -1) & (nu <= 0.5) & np.isfinite(E) & (E > 0)
    ok = units_ok & stable
    ok[ok] = _covered(table, h, nu[ok])
    # The table and eq. 17 once for all covered crystals: arrays (n_covered, n_depths).
    index = np.cumsum(ok) - 1  # row of crystal i among the covered ones
    nu_ok = nu[ok][:, None]
    P0 = P0_no = load_td = S_td = load_no = S_no = np.empty((0, h.size))
    if ok.any():
        P0, P0_no = table(h, nu_ok, True), table(h, nu_ok, False)
        load_td, S_td = load_and_stiffness(tip, depth, d, Er[ok][:, None],
                                           (P0, table.derivative(h, nu_ok, True)))
        load_no, S_no = load_and_stiffness(tip, depth, d, Er[ok][:, None],
                                           (P0_no, table.derivative(h, nu_ok, False)))
    error = float(table.error_estimate)
    formula = formula_for(tip)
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
            if settings.method == "auto" or not stable[i]:
                # beyond the table: the BEM for this item only (or its own error)
                out.extend(_one_by_one([voigts[i]], [name], settings))
                continue
            out.append(f"nu = {nu[i]:.3g} at h/d up to {float(h.max()):.3g} is beyond the "
                       f"{tip.label()} table; use method='bem' or 'auto'")
            continue
        b, P0_half, dev_formula = _eq8(settings, float(nu[i]), depth, formula)
        j = index[i]
        out.append(_row(
            name, float(E[i]), float(nu[i]), float(M[i]), float(Er[i]),
            None if zeners is None else zeners[i], settings, depths=depth,
            P0_td=P0[j], P0_no=P0_no[j], load_td=load_td[j], load_no=load_no[j],
            S_td=S_td[j], S_no=S_no[j], dev_formula_h=dev_formula, b=b, P0_half=P0_half,
            method="table", error_estimate=error))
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
