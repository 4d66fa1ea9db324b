"""Figures of fits (``matplotlib.figure.Figure``, no pyplot state), drawn from what the
fits hold (their window, loads and residuals): no model is evaluated again.

- :func:`plot_fits`: the fits of several tests, with and without TD, and the pointwise
  ``d_i`` (Fig. 5): :func:`nanoindent_ase.plotting.plot_measured_fits`, optionally saved;
- :func:`plot_test`: one test: the whole loading, the fits over their window, a residual
  panel, markers for the surface, ``h0``, the window and the pop-ins.
"""

from __future__ import annotations

import numpy as np

__all__ = ["plot_fits", "plot_test"]


def plot_fits(fits_by_model: dict, path=None):
    """Loads, fits and residuals of every test; right: pointwise ``d_i`` (Fig. 5).

    ``fits_by_model`` maps ``tangential`` (True/False) to lists of BluntnessFit; each
    fit's own ``tangential`` picks its style. The figure is
    :func:`~nanoindent_ase.plotting.plot_measured_fits` of all of them (data, fit,
    residual panel, markers for the surface, ``h0``, the window and the first pop-in).
    Returns the Figure, also written whole to ``path`` when given (format from the
    suffix; fixed margins, so it is drawn once).
    """
    from ..plotting import plot_measured_fits, save_figure

    for key in fits_by_model:
        if not isinstance(key, (bool, np.bool_)):
            raise TypeError(f"fits_by_model keys are tangential (True/False), got {key!r}")
    fig = plot_measured_fits([fit for fits in fits_by_model.values() for fit in fits])
    if path is not None:
        save_figure(fig, path, dpi=120, bbox_inches=None)
    return fig


def plot_test(curve, fits: dict, *, title: str = ""):
    """One test: the whole loading, the fits over their window, residuals below.

    ``curve`` is the MeasuredCurve; ``fits`` maps labels ("td", "no-td", "modulus") to
    BluntnessFit/ModulusFit of that curve (failed ones omitted). Depths are the file's;
    each fit is drawn as its measured load minus its residual, over its window. Returns
    a Figure with fixed margins (drawn once when saved).
    """
    from ..plotting import new_figure

    fig, (ax, axr) = new_figure(
        (7, 6), margins={"left": 0.12, "right": 0.97, "bottom": 0.09, "top": 0.94,
                         "hspace": 0.08},
        nrows=2, ncols=1, sharex=True, gridspec_kw={"height_ratios": [3, 1]})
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
        color = colors.get(label, None)
        shifted = np.asarray(fit.depth_nm) + fit.contact_nm
        order = np.argsort(shifted, kind="stable")
        model = np.asarray(fit.load_mN) - np.asarray(fit.residuals_mN)
        ax.plot(shifted[order], model[order], "-", lw=1.0, color=color, label=f"fit {label}")
        ax.axvline(fit.contact_nm, color=color, lw=0.5, ls=":")
        axr.plot(shifted, fit.residuals_mN, ".", ms=1.5, color=color)
    axr.axhline(0.0, color="0.3", lw=0.5)
    ax.set_ylabel("load (mN)")
    axr.set_ylabel("residual (mN)")
    axr.set_xlabel("depth (nm, file's zero; dotted: fitted h0)")
    ax.legend(fontsize=7)
    ax.set_title(title or getattr(curve, "source", "") or getattr(curve, "name", ""), fontsize=9)
    return fig
