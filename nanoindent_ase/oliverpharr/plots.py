"""Figures of the Oliver-Pharr analysis (matplotlib ``Figure`` objects; no pyplot state).

Save with ``fig.savefig(path)``. Every function builds its own figure.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..tips import BluntedBerkovich, Pyramid
from ._cycles import curve_cycles, zeroed_depth
from .area import ideal_area_function
from .gamma import GammaModel, hbp_gamma
from .unloading import DEFAULT_FIT_RANGE, fit_unloading

__all__ = ["area_figure", "compliance_figure", "gamma_chart", "gamma_chart_models",
           "modulus_hardness_figure", "unloading_figure"]


def unloading_figure(curve, *, fit_range=DEFAULT_FIT_RANGE) -> Figure:
    """Each unloading of ``curve`` with its power-law fit, and the residuals below."""
    fig = Figure(figsize=(6.4, 5.6))
    top, bottom = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    depth, _ = zeroed_depth(curve)
    top.plot(depth, curve.load_mN, color="0.75", lw=0.8, label="test")
    for data in curve_cycles(curve, depth):
        try:
            fit = fit_unloading(data.unload_depth_nm, data.unload_load_mN, fit_range=fit_range)
        except ValueError:
            continue
        h, p = data.unload_depth_nm, data.unload_load_mN
        inside = (p >= fit.fit_range[0] * fit.Pmax_mN) & (p <= fit.fit_range[1] * fit.Pmax_mN)
        top.plot(h[inside], p[inside], ".", ms=3, label=f"cycle {data.index} fitted points")
        grid = np.linspace(max(fit.final_depth_nm, h.min()), fit.hmax_nm, 200)
        top.plot(grid, fit.load(grid), "k-", lw=0.8)
        bottom.plot(h[inside], (p[inside] - fit.load(h[inside])) / fit.Pmax_mN * 100, ".", ms=3)
    top.set_ylabel("load (mN)")
    top.legend(fontsize=7)
    top.set_title(f"{curve.name}: P = B (h - hf)^m over {100 * fit_range[0]:g}-"
                  f"{100 * fit_range[1]:g} % of Pmax", fontsize=9)
    bottom.axhline(0, color="k", lw=0.6)
    bottom.set_xlabel("depth (nm)")
    bottom.set_ylabel("residual (% Pmax)")
    return fig


def modulus_hardness_figure(result, *, reference_E_GPa: float | None = None) -> Figure:
    """E and H against hc: cycles as points (three gammas), CSM profiles as lines."""
    fig = Figure(figsize=(6.4, 6.4))
    ax_e, ax_h = fig.subplots(2, 1, sharex=True)
    for profile in result.profiles:
        ax_e.plot(profile.hc_nm, profile.E_GPa, lw=0.6, alpha=0.6)
        ax_h.plot(profile.hc_nm, profile.H_GPa, lw=0.6, alpha=0.6)
    rows = result.ok_cycles
    if rows:
        hc = np.array([r.hc_nm for r in rows])
        for key, marker, label in (("E_gamma1_GPa", "s", "gamma = 1"), ("E_hbp_GPa", "^", "HBP"),
                                   ("E_refined_GPa", "o", "refined")):
            ax_e.plot(hc, [getattr(r, key) for r in rows], marker, ms=4, mfc="none", label=label)
        ax_h.errorbar(hc, [r.H_GPa for r in rows], yerr=[r.H_err_GPa for r in rows], fmt="o",
                      ms=4, mfc="none", label="unloadings")
        ax_e.legend(fontsize=7)
    if reference_E_GPa is not None:
        ax_e.axhline(reference_E_GPa, color="k", lw=0.8, ls="--")
    values = [p.E_GPa for p in result.profiles] + [[r.E_gamma1_GPa for r in rows]]
    finite = np.concatenate([np.asarray(v, dtype=float) for v in values])
    finite = finite[np.isfinite(finite)]
    if finite.size:  # the first nanometres of CSM are noise: keep them off the scale
        ax_e.set_ylim(0, 1.3 * float(np.percentile(finite, 98)))
    hardness = [p.H_GPa for p in result.profiles] + [[r.H_GPa for r in rows]]
    finite = np.concatenate([np.asarray(v, dtype=float) for v in hardness])
    finite = finite[np.isfinite(finite)]
    if finite.size:
        ax_h.set_ylim(0, 1.3 * float(np.percentile(finite, 98)))
    ax_e.set_ylabel("E (GPa)")
    ax_h.set_ylabel("H (GPa)")
    ax_h.set_xlabel("contact depth hc (nm)")
    return fig


def compliance_figure(calibration) -> Figure:
    """Measured 1/S against 1/sqrt(P): the frame compliance is the intercept."""
    fig = Figure(figsize=(6.0, 4.5))
    ax = fig.subplots()
    points = calibration.points or {}
    x, y = np.asarray(points.get("inv_sqrt_P", [])), np.asarray(points.get("inv_S", []))
    deep = np.asarray(points.get("deep", []), dtype=bool)
    if x.size:
        ax.plot(x[~deep], y[~deep], ".", ms=2, color="0.6", label="not fitted")
        ax.plot(x[deep], y[deep], ".", ms=3, label="fitted (deep half)")
        if np.count_nonzero(deep) >= 2:
            slope, intercept = np.polyfit(x[deep], y[deep], 1)
            grid = np.linspace(0, x[deep].max() * 1.1, 50)
            ax.plot(grid, intercept + slope * grid, "k--", lw=0.8)
    ax.axhline(calibration.frame_compliance_nm_per_mN, color="C3", lw=0.8,
               label=f"C_f = {calibration.frame_compliance_nm_per_mN:.4g} nm/mN (applied)")
    ax.set_xlabel("1/sqrt(P) (mN^-1/2)")
    ax.set_ylabel("1/S (nm/mN)")
    ax.legend(fontsize=7)
    return fig


def area_figure(calibration) -> Figure:
    """The calibrated area function with its data, and the relative residuals below."""
    fig = Figure(figsize=(6.0, 5.6))
    top, bottom = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    points = calibration.points or {}
    hc, area = np.asarray(points.get("hc_nm", [])), np.asarray(points.get("area_nm2", []))
    function = calibration.area
    if hc.size:
        top.plot(hc, area, ".", ms=2, label="data")
        grid = np.linspace(0, hc.max(), 300)
        top.plot(grid, function(grid), "k-", lw=0.8, label="fit")
        top.plot(grid, 24.5 * grid ** 2, "k:", lw=0.8, label="ideal Berkovich")
        bottom.plot(hc, (area / function(hc) - 1.0) * 100, ".", ms=2)
    top.set_ylabel("A (nm^2)")
    top.legend(fontsize=7)
    bottom.axhline(0, color="k", lw=0.6)
    bottom.set_ylabel("data / fit - 1 (%)")
    bottom.set_xlabel("contact depth hc (nm)")
    return fig


def gamma_chart_models(poissons=(0.1, 0.2, 0.3, 0.4), *, hc_over_d_max: float = 10.0,
                       tol: float = 1e-3) -> list[GammaModel]:
    """Refined-gamma models of the exact blunted Berkovich (d = 1 nm) for the chart."""
    return [GammaModel.create(nu, tip=BluntedBerkovich(shape="exact"), bluntness_nm=1.0,
                              hc_max_nm=hc_over_d_max, tol=tol) for nu in poissons]


def gamma_chart(models, *, sharp: dict | None = None, hc_over_d=None) -> Figure:
    """gamma against hc/d for each model (blunted tip), with HBP's cone and the sharp pyramid.

    The area's log slope at hc is that of the ideal blunted tip, ``24.5 hc^2 + 2 pi d hc``.

    Parameters
    ----------
    models : list of GammaModel
        From :func:`gamma_chart_models` (tips with a length ``d``).
    sharp : dict of float to float, optional
        The refined gamma of the ideal pyramid per Poisson ratio (dashed lines).
    hc_over_d : array, optional
        Where to draw the curves (default 0.05 ... the models' end, log-spaced).
    """
    fig = Figure(figsize=(6.4, 4.6))
    ax = fig.subplots()
    tip = Pyramid.berkovich()
    for index, model in enumerate(models):
        d = float(model.length_nm)
        top = (np.asarray(model.depth_nm)[-1] / d) * 0.6
        x = np.geomspace(0.05, top, 120) if hc_over_d is None else np.asarray(hc_over_d)
        color = f"C{index}"
        slope = ideal_area_function(BluntedBerkovich(), d).log_slope(x * d)
        ax.plot(x, model.gamma(x * d, area_log_slope=slope), color=color,
                label=f"blunted, nu = {model.poisson:g}")
        ax.axhline(hbp_gamma(tip, model.poisson), color=color, ls=":", lw=0.8)
        if sharp and model.poisson in sharp:
            ax.axhline(sharp[model.poisson], color=color, ls="--", lw=0.8)
    ax.set_xscale("log")
    ax.set_xlabel("hc / d")
    ax.set_ylabel("gamma = (S/sqrt(A))_TD / (S/sqrt(A))_noTD")
    ax.set_title("refined gamma (solid), ideal pyramid (dashed), Hay-Bolshakov-Pharr cone (dotted)",
                 fontsize=8)
    ax.legend(fontsize=7)
    return fig
