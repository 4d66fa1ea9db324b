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


def _rows(E, nu, M, Er, zeners, settings: ScreenSettings, *, P0_td, P0_no, load_td,
          load_no, S_td, S_no, dev_formula_h, b, P0_half, method, error_estimate):
    """Key-value pairs and data of successful items from their curves, for many at once.

    ``E``, ``nu``, ``M``, ``Er``, ``b`` are 1-D arrays over the items; the curves 2-D
    arrays (items, ``settings.curve_depths_nm``); ``zeners`` a list (None entries are
    left out). Returns one ``(kv, data)`` per item.
    """
    curve = np.asarray(settings.curve_depths_nm)
    requested = np.searchsorted(curve, np.round(settings.depths_nm, 12))
    hmax = settings.hmax_nm
    i_max = int(np.searchsorted(curve, round(hmax, 12)))
    i_b = int(np.searchsorted(curve, round(hmax - settings.final_depth_nm, 12)))
    dev = (P0_td - P0_no) / P0_td
    d = settings.bluntness_nm
    x = (hmax - settings.final_depth_nm) / d if d else float("nan")
    bias = S_no[:, i_b] / S_td[:, i_b]
    depth_ok = settings.tip.validity_warning(hmax / d if d else 1.0) is None
    n = len(E)
    tip_E = settings.indenter.E_GPa
    rigid_ok = ~(E / tip_E > RIGID_TIP_RATIO) if math.isfinite(tip_E) else np.ones(n, bool)
    # Searchable numbers as key-value pairs (each costs ase.db a key check per row, so only
    # the ones worth querying); the rest in ``data`` (see ``to_dataframe(data=True)``).
    columns = {
        "E_GPa": E, "nu": nu, "M_GPa": M, "Er_GPa": Er, "hmax_nm": np.full(n, hmax),
        "P_td_mN": load_td[:, i_max], "P_notd_mN": load_no[:, i_max], "dev": dev[:, i_max],
        "dev_eq8": dev_formula_h[:, i_max], "bias_E": bias, "bias_eq11": eq11_bias(b, x),
        "bias_eq12": eq11_bias(b, 1.0), "error_estimate": np.full(n, error_estimate),
    }
    kv_values = [np.asarray(v, dtype=float).tolist() for v in columns.values()]
    valid = (rigid_ok & depth_ok).tolist()
    at_depths = np.stack([np.broadcast_to(np.asarray(settings.depths_nm), (n, requested.size)),
                          load_td[:, requested], load_no[:, requested], dev[:, requested],
                          dev_formula_h[:, requested]], axis=1)
    curves = np.stack([np.broadcast_to(curve, load_td.shape), load_td, load_no, S_td, S_no,
                       P0_td, P0_no], axis=1)
    data_values = [np.asarray(v, dtype=float).tolist() for v in (
        P0_td[:, i_max], P0_no[:, i_max], S_td[:, i_max], 100.0 * (1.0 / bias - 1.0), b)]
    out = []
    for i in range(n):
        kv = dict(zip(columns, (values[i] for values in kv_values)))
        kv["method"] = method
        kv["valid"] = bool(valid[i])
        if zeners[i] is not None:
            kv["zener"] = zeners[i]
        P0_i, P0_no_i, S_i, over_i, b_i = (values[i] for values in data_values)
        data = {
            "P0_td": P0_i, "P0_notd": P0_no_i, "S_td_mN_per_nm": S_i, "overestimate_pct": over_i,
            "b_nu": b_i, "P0_half": P0_half, "valid_depth": bool(depth_ok),
            "valid_rigid_tip": bool(rigid_ok[i]),
            "at_depths": at_depths[i],
            "at_depths_rows": "depth_nm,P_td_mN,P_notd_mN,dev,dev_eq8",
            "curve": curves[i],
            "curve_rows": "depth_nm,P_td_mN,P_notd_mN,S_td_mN_per_nm,S_notd_mN_per_nm,P0_td,"
                          "P0_notd",
        }
        out.append((kv, data))
    return out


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
    b, P0_half, dev_formula = _eq8(settings, np.array([moduli.poisson]), depths,
                                   formula_for(settings.tip))
    one = np.atleast_1d
    [(kv, data)] = _rows(
        one(moduli.E_GPa), one(moduli.poisson), one(moduli.indentation_modulus_GPa),
        one(moduli.reduced_modulus_GPa), [moduli.zener_ratio], settings,
        P0_td=td.P0[None], P0_no=no.P0[None], load_td=td.load_mN[None],
        load_no=no.load_mN[None], S_td=td.stiffness_mN_per_nm[None],
        S_no=no.stiffness_mN_per_nm[None], dev_formula_h=dev_formula, b=b, P0_half=P0_half,
        method=td.method, error_estimate=max(td.error_estimate, no.error_estimate))
    if isinstance(td, AnisotropicLoadCurve) and isinstance(no, AnisotropicLoadCurve):
        # The isotropic approximation's error at hmax, with TD (the searchable one) and
        # without (the non-circular contact alone).
        kv["model_error"] = td.model_error
        data["model_error_notd"] = no.model_error
    return kv, data


def _eq8(settings, poissons, depths, formula):
    """b(nu) per crystal, P0(nu=0.5) and eq. 8 at the depths (crystals, depths), from
    ``formula``, the Table-1 fit of the tip (``formula_for(tip)``; NaN where there is
    none)."""
    n = len(poissons)
    if formula is None or not settings.bluntness_nm:
        return np.full(n, np.nan), float("nan"), np.full((n, len(depths)), np.nan)
    # b(nu) of the Table-1 fit (eqs. 8, 11, 12)
    b = np.array([formula.coefficients(nu)[0] for nu in poissons])
    h_over_d = np.asarray(depths) / settings.bluntness_nm
    return b, formula.P0_half, eq8_deviation(b[:, None], formula.P0_half, h_over_d[None, :])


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


def compute_table_batch(voigts, names, settings: ScreenSettings, zeners=None,
                        moduli_backend: str = "auto"):
    """The table method for many items at once, vectorised over items and depths.

    The moduli come from :func:`nanoindent_ase.materials.vrh` (and
    :func:`~nanoindent_ase.materials.indentation_moduli` for a surface normal), P0 and
    its derivative from the tip's shipped table, the load and stiffness from
    :func:`nanoindent_ase.model.load_and_stiffness` -- one call each for the whole batch.
    Gives the numbers of :func:`compute_one` (checked in the tests to 1e-9); returns a
    list of ``(kv, data)`` or an error message per item. Items beyond the table run the
    BEM one by one with ``method="auto"`` and fail with ``method="table"``.
    ``moduli_backend`` is the ``backend`` of ``indentation_moduli`` (the run's choice,
    :func:`~nanoindent_ase.materials.anisotropic_batch.backend_for_run`).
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
        M = np.atleast_1d(indentation_moduli(V, settings.surface_normal,
                                             backend=moduli_backend))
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
    # The rows of all covered crystals at once, then every item in its order.
    covered = np.flatnonzero(ok)
    b, P0_half, dev_formula = _eq8(settings, nu[ok], depth, formula_for(tip))
    rows = _rows(E[ok], nu[ok], M[ok], Er[ok],
                 [None if zeners is None else zeners[i] for i in covered], settings,
                 P0_td=P0, P0_no=P0_no, load_td=load_td, load_no=load_no, S_td=S_td,
                 S_no=S_no, dev_formula_h=dev_formula, b=b, P0_half=P0_half, method="table",
                 error_estimate=float(table.error_estimate))
    out: list = []
    for i, name in enumerate(names):
        if ok[i]:
            out.append(rows[index[i]])
        elif not units_ok[i]:
            try:  # the one-line "looks like Pa" message
                check_modulus_GPa(float(E[i]), f"E_GPa (VRH) of {name}")
                check_modulus_GPa(float(M[i]), f"indentation modulus of {name}")
            except ValueError as bad:
                out.append(f"ValueError: {bad}")
        elif settings.method == "auto" or not stable[i]:
            # beyond the table: the BEM for this item only (or its own error)
            out.extend(_one_by_one([voigts[i]], [name], settings))
        else:
            out.append(f"nu = {nu[i]:.3g} at h/d up to {float(h.max()):.3g} is beyond the "
                       f"{tip.label()} table; use method='bem' or 'auto'")
    return out


def run_chunk(chunk, settings: ScreenSettings, batch: bool, moduli_backend: str = "auto"):
    """Worker entry point.

    Parameters
    ----------
    chunk : list of (key, voigt as nested lists, name, zener)
    settings : ScreenSettings
    batch : bool
        Vectorised table path (:func:`compute_table_batch`) or one item at a time.
    moduli_backend : str
        The Vlassak-Nix backend of the batch (see :func:`compute_table_batch`).

    Returns
    -------
    (list of (key, result), float)
        ``result`` is ``(kv, data)`` or an error message; the seconds spent.
    """
    t0 = time.perf_counter()
    if batch:
        results = compute_table_batch([c[1] for c in chunk], [c[2] for c in chunk],
                                      settings, [c[3] for c in chunk], moduli_backend)
    else:
        results = _one_by_one([c[1] for c in chunk], [c[2] for c in chunk], settings)
    return [(c[0], r) for c, r in zip(chunk, results)], time.perf_counter() - t0
