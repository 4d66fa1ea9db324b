"""Fits to measured curves: the loads with their fitted model, and the pointwise bluntness.

:func:`plot_measured_fits` draws what the fits already hold (the fitted window, the
measured loads, their residuals and the pointwise ``d_i``): nothing is evaluated again,
so a figure of 14 tests costs one drawing. Inputs are duck-typed (mappings or objects
with the attributes of :class:`~nanoindent_ase.fitting.BluntnessFit`), so this module
needs nothing from :mod:`nanoindent_ase.fitting`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .style import get_field, new_figure

__all__ = ["plot_measured_fits", "evenly_spaced"]

#: Style with TD (filled black) and without (open red), the fit CLI's colours.
_STYLE = {True: {"color": "k", "markerfacecolor": "k", "label": "with TD"},
          False: {"color": "tab:red", "markerfacecolor": "none", "label": "without TD"}}


def evenly_spaced(size: int, at_most: int) -> np.ndarray:
    """At most ``at_most`` indices of ``range(size)``, evenly spread, first and last kept.

    Examples
    --------
    >>> evenly_spaced(10, 4).tolist()
    [0, 3, 6, 9]
    """
    if at_most < 2:
        raise ValueError(f"at_most must be at least 2, got {at_most!r}")
    if size <= at_most:
        return np.arange(size)
    return np.unique(np.linspace(0, size - 1, at_most).round().astype(int))


def plot_measured_fits(fits: Sequence, *, points_per_test: int = 150,
                       title: str | None = None):
    """Left: measured loads and the fitted model; right: the pointwise ``d_i`` (Fig. 5).

    Parameters
    ----------
    fits : sequence of fits, with and without TD
        Each has ``tangential`` (bool), ``depth_nm`` (the window, from the contact
        point), ``load_mN``, ``residuals_mN`` (measured minus model) and ``pointwise``
        with ``depth_nm``, ``d_nm`` and ``limit_displacement_nm``. The measured loads are
        drawn once, from the fits with TD (from those without if there are none).
    points_per_test : int
        At most this many measured points, and model points, per test (evenly spread
        over the window): a few hundred points show a smooth curve; the thousands a
        test holds would only cost drawing time.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    by_model: dict[bool, list] = {True: [], False: []}
    for fit in fits:
        by_model[bool(get_field(fit, "tangential", True))].append(fit)
    if not by_model[True] and not by_model[False]:
        raise ValueError("nothing to plot: give at least one fit")
    fig, (ax_load, ax_d) = new_figure(
        (10, 4), margins={"left": 0.07, "right": 0.985, "bottom": 0.13,
                          "top": 0.9 if title else 0.96, "wspace": 0.2}, ncols=2)
    measured_from = bool(by_model[True])
    for tangential, group in by_model.items():
        style = _STYLE[tangential]
        limits = set()
        for k, fit in enumerate(group):
            depth = np.asarray(get_field(fit, "depth_nm"), dtype=float)
            load = np.asarray(get_field(fit, "load_mN"), dtype=float)
            model_load = load - np.asarray(get_field(fit, "residuals_mN"), dtype=float)
            order = np.argsort(depth, kind="stable")
            keep = order[evenly_spaced(depth.size, points_per_test)]
            if tangential == measured_from:
                ax_load.plot(depth[keep], load[keep], ".", ms=1.5, color="0.6",
                             label="measured" if k == 0 else None)
            ax_load.plot(depth[keep], model_load[keep], "-", color=style["color"], lw=0.8,
                         label=f"fit {style['label']}" if k == 0 else None)
            pointwise = get_field(fit, "pointwise")
            ax_d.plot(np.asarray(get_field(pointwise, "depth_nm"), dtype=float),
                      np.asarray(get_field(pointwise, "d_nm"), dtype=float),
                      "o", ls="none", ms=4, color=style["color"],
                      markerfacecolor=style["markerfacecolor"],
                      label=style["label"] if k == 0 else None)
            limit = float(get_field(pointwise, "limit_displacement_nm", np.nan))
            if np.isfinite(limit) and limit not in limits:
                limits.add(limit)
                ax_d.axvline(limit, color=style["color"], lw=0.5, ls=":")
    ax_load.set_xlabel("depth h - h0 (nm)")
    ax_load.set_ylabel("load (mN)")
    ax_load.legend(fontsize=8, loc="upper left")  # fixed: "best" searches every point
    ax_d.set_xlabel("depth h_i (nm)")
    ax_d.set_ylabel("pointwise bluntness d_i (nm)")
    ax_d.legend(fontsize=8, loc="upper right")
    if title:
        fig.suptitle(title)
    return fig
