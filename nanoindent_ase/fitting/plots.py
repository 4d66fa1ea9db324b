"""Figures of fits (``matplotlib.figure.Figure``, no pyplot state): saving is the caller's.

- :func:`plot_fits`: measured loads with the global fits, and the pointwise ``d_i`` (Fig. 5);
- :func:`plot_test`: one test: data, fit, residual panel, markers for the surface, ``h0``,
  the window and the pop-ins.
"""

from __future__ import annotations

import numpy as np

__all__ = ["plot_fits", "plot_test"]

_STYLE = {True: dict(marker="o", color="k", label="with TD"),
          False: dict(marker="o", mfc="none", color="tab:red", label="without TD")}


def _tangential_key(key):
    """A key of ``fits_by_model`` as ``tangential``: a bool, or the label "td"/"no-td"."""
    from .core import check_model

    return bool(key) if isinstance(key, (bool, np.bool_)) else check_model(key)


def _model_curve(fit, h):
    from ..tips import as_tip
    from .core import model_load
    from .p0 import fit_p0_model

    tip = as_tip(fit.tip)
    d = getattr(fit, "global_d_nm", None) or fit.bluntness_nm
    p0 = fit_p0_model(tip, fit.poisson, tangential=fit.tangential,
                      h_over_d_max=max(float(np.max(h)) / d * 1.05, 1e-3)
                      if getattr(tip, "radius_nm", None) else None)
    return model_load(h, d, fit.reduced_modulus_GPa, p0, tip=tip)


def plot_fits(fits_by_model: dict, path=None):
    """Left: measured loads and the global fits; right: pointwise ``d_i`` (Fig. 5).

    ``fits_by_model`` maps ``tangential`` (True/False; the labels ``"td"``/``"no-td"``
    are read too) to lists of BluntnessFit. Returns a Figure (also written to ``path``
    when given).
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4))
    ax1, ax2 = fig.subplots(1, 2)
    for model, fits in fits_by_model.items():
        style = _STYLE[_tangential_key(model)]
        for k, fit in enumerate(fits):
            if model == next(iter(fits_by_model)):
                ax1.plot(fit.depth_nm, fit.load_mN, ".", ms=1, color="0.6",
                         label="measured" if k == 0 else None)
            h = np.linspace(0, float(np.max(fit.depth_nm)), 200)
            ax1.plot(h, _model_curve(fit, h), "-", color=style.get("color"), lw=0.8,
                     label=f"fit {style.get('label', model)}" if k == 0 else None)
            pw = fit.pointwise
            ax2.plot(pw.depth_nm, pw.d_nm, ls="none", ms=4, **{**style, "label": style.get(
                "label") if k == 0 else None})
            if np.isfinite(pw.limit_displacement_nm):
                ax2.axvline(pw.limit_displacement_nm, color=style.get("color"), lw=0.5, ls=":")
    ax1.set_xlabel("depth h - h0 (nm)")
    ax1.set_ylabel("load (mN)")
    ax1.legend(fontsize=8)
    ax2.set_xlabel("depth h_i (nm)")
    ax2.set_ylabel("pointwise bluntness d_i (nm)")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def plot_test(curve, fits: dict, *, title: str = ""):
    """One test: the whole loading, the fits over their window, residuals below.

    ``curve`` is the MeasuredCurve; ``fits`` maps labels ("td", "no-td", "modulus") to
    BluntnessFit/ModulusFit of that curve (failed ones omitted). Returns a Figure.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 6))
    ax, axr = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    first = next(iter(fits.values()), None)
    depth, load = np.asarray(curve.depth_nm), np.asarray(curve.load_mN)
    if first is not None:
        prep = first.preparation
        stop = max(prep.window.get("stop_index", len(curve)), 1)
        peak = int(np.argmax(load))
        extent = slice(max(prep.surface.index - 50, 0), max(peak + 1, stop))
        ax.plot(depth[extent], load[extent], ".", ms=1.5, color="0.6", label="measured")
        ax.axvline(prep.surface.depth_nm, color="tab:green", lw=0.8,
                   label=f"surface ({prep.surface.method})")
        ax.axvspan(prep.window["start_depth_nm"], prep.window["end_depth_nm"],
                   color="tab:blue", alpha=0.08, label="window")
        for k, pop in enumerate(prep.pop_ins):
            ax.plot([pop.depth_nm], [pop.load_mN], "v", color="tab:orange", ms=7,
                    label="pop-in" if k == 0 else None)
    else:
        ax.plot(depth, load, ".", ms=1.5, color="0.6", label="measured")
    colors = {"td": "k", "no-td": "tab:red", "modulus": "tab:purple"}
    for label, fit in fits.items():
        h = np.linspace(0.0, float(np.max(fit.depth_nm)), 200)
        color = colors.get(label, None)
        ax.plot(h + fit.contact_nm, _model_curve(fit, h), "-", lw=1.0, color=color,
                label=f"fit {label}")
        ax.axvline(fit.contact_nm, color=color, lw=0.5, ls=":")
        axr.plot(fit.depth_nm + fit.contact_nm, fit.residuals_mN, ".", ms=1.5, color=color)
    axr.axhline(0.0, color="0.3", lw=0.5)
    ax.set_ylabel("load (mN)")
    axr.set_ylabel("residual (mN)")
    axr.set_xlabel("depth (nm, file's zero; dotted: fitted h0)")
    ax.legend(fontsize=7)
    ax.set_title(title or getattr(curve, "source", "") or getattr(curve, "name", ""), fontsize=9)
    fig.tight_layout()
    return fig
