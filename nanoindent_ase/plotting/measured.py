"""Fits to measured curves: the loads with their fitted model, and the pointwise bluntness.

:func:`plot_measured_fits` draws what the fits already hold (the fitted window, the
measured loads, their residuals, the pointwise ``d_i`` and the preparation's surface,
window and pop-in): nothing is evaluated again, so a figure of 14 tests costs one
drawing. Inputs are duck-typed (mappings or objects with the attributes of
:class:`~nanoindent_ase.fitting.BluntnessFit`), so this module needs nothing from
:mod:`nanoindent_ase.fitting`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .style import get_field, sparse_ticks

__all__ = ["plot_measured_fits", "evenly_spaced"]

#: Style with TD (filled black) and without (open red), the fit CLI's colours.
_STYLE = {True: {"color": "k", "markerfacecolor": "k", "label": "with TD"},
          False: {"color": "tab:red", "markerfacecolor": "none", "label": "without TD"}}
#: Markers of the preparation, drawn on the measured curve.
_SURFACE = {"marker": "s", "color": "tab:green", "ms": 5, "ls": "none"}
_WINDOW = {"marker": "|", "color": "tab:blue", "ms": 12, "mew": 1.5, "ls": "none"}
_POP_IN = {"marker": "v", "color": "tab:orange", "ms": 7, "ls": "none"}
_MARKER_STYLE = {"surface": _SURFACE, "window": _WINDOW, "pop-in": _POP_IN}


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


def preparation_markers(fit) -> dict[str, tuple[list[float], list[float]]]:
    """Where the surface, the window's ends and the first pop-in of ``fit`` lie.

    Depths are from the fitted contact point ``h0`` (``contact_nm``), as the fit's
    ``depth_nm``; loads in mN. A fit without ``preparation`` or ``contact_nm`` (a plain
    mapping of arrays) gives an empty dict; a missing part (no pop-in) is left out.

    Returns
    -------
    dict
        ``"surface"``, ``"window"``, ``"pop-in"`` -> (depths_nm, loads_mN).
    """
    prep, h0 = get_field(fit, "preparation"), get_field(fit, "contact_nm")
    if prep is None or h0 is None:
        return {}
    markers: dict[str, tuple[list[float], list[float]]] = {}
    surface = get_field(prep, "surface")
    if surface is not None:
        markers["surface"] = ([float(get_field(surface, "depth_nm")) - h0],
                              [float(get_field(surface, "load_mN", 0.0))])
    window = get_field(prep, "window") or {}
    if "start_depth_nm" in window and "end_depth_nm" in window:
        depth = np.asarray(get_field(fit, "depth_nm"), dtype=float)
        load = np.asarray(get_field(fit, "load_mN"), dtype=float)
        ends = np.array([window["start_depth_nm"], window["end_depth_nm"]], float) - h0
        order = np.argsort(depth, kind="stable")
        markers["window"] = (ends.tolist(),
                             np.interp(ends, depth[order], load[order]).tolist())
    pop_ins = list(get_field(prep, "pop_ins") or [])
    if pop_ins:
        first = pop_ins[0]
        markers["pop-in"] = ([float(get_field(first, "depth_nm")) - h0],
                             [float(get_field(first, "load_mN"))])
    return markers


def _new_layout(title: str | None):
    """The Figure and its axes: loads over residuals on the left, ``d_i`` on the right."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 5.2))
    grid = fig.add_gridspec(2, 2, height_ratios=[3, 1], left=0.085, right=0.985,
                            bottom=0.1, top=0.91 if title else 0.96, wspace=0.2,
                            hspace=0.08)
    ax_load = fig.add_subplot(grid[0, 0])
    ax_d = fig.add_subplot(grid[:, 1])
    ax_residual = fig.add_subplot(grid[1, 0], sharex=ax_load)
    ax_load.tick_params(labelbottom=False)
    return fig, ax_load, ax_d, ax_residual


def plot_measured_fits(fits: Sequence, *, points_per_test: int = 150,
                       title: str | None = None):
    """Left: measured loads, the fitted model and residuals; right: pointwise ``d_i`` (Fig. 5).

    Parameters
    ----------
    fits : sequence of fits, with and without TD
        Each has ``tangential`` (bool), ``depth_nm`` (the window, from the contact
        point), ``load_mN``, ``residuals_mN`` (measured minus model) and ``pointwise``
        with ``depth_nm``, ``d_nm`` and ``limit_displacement_nm``. The measured loads are
        drawn once, from the fits with TD (from those without if there are none). Fits
        that also carry ``contact_nm`` and ``preparation`` (a BluntnessFit does) get
        markers for the surface, the window's ends and the first pop-in
        (:func:`preparation_markers`), from the same fits as the measured loads; the
        contact point ``h0`` is the zero of the depth axis (a dotted line).
    points_per_test : int
        At most this many measured points, and model points, per test (evenly spread
        over the window): a few hundred points show a smooth curve; the thousands a
        test holds would only cost drawing time.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
        Axes in the order: loads, pointwise ``d_i``, residuals. The margins are fixed,
        so saving draws the figure once.
    """
    by_model: dict[bool, list] = {True: [], False: []}
    for fit in fits:
        by_model[bool(get_field(fit, "tangential", True))].append(fit)
    if not by_model[True] and not by_model[False]:
        raise ValueError("nothing to plot: give at least one fit")
    fig, ax_load, ax_d, ax_residual = _new_layout(title)
    measured_from = bool(by_model[True])
    labelled: set[str] = set()
    for tangential, group in by_model.items():
        style = _STYLE[tangential]
        limits = set()
        for k, fit in enumerate(group):
            depth = np.asarray(get_field(fit, "depth_nm"), dtype=float)
            load = np.asarray(get_field(fit, "load_mN"), dtype=float)
            residual = np.asarray(get_field(fit, "residuals_mN"), dtype=float)
            order = np.argsort(depth, kind="stable")
            keep = order[evenly_spaced(depth.size, points_per_test)]
            if tangential == measured_from:
                ax_load.plot(depth[keep], load[keep], ".", ms=1.5, color="0.6",
                             label="measured" if k == 0 else None)
                for name, (x, y) in preparation_markers(fit).items():
                    ax_load.plot(x, y, **_MARKER_STYLE[name],
                                 label=None if name in labelled else name)
                    labelled.add(name)
            ax_load.plot(depth[keep], load[keep] - residual[keep], "-", color=style["color"],
                         lw=0.8, label=f"fit {style['label']}" if k == 0 else None)
            ax_residual.plot(depth[keep], residual[keep], ".", ms=1.5, color=style["color"])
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
    ax_load.axvline(0.0, color="0.4", lw=0.6, ls=":", label="h0 (contact)")
    ax_residual.axhline(0.0, color="0.3", lw=0.5)
    ax_load.set_ylabel("load (mN)")
    ax_load.legend(fontsize=8, loc="upper left")  # fixed: "best" searches every point
    ax_residual.set_xlabel("depth h - h0 (nm)")
    ax_residual.set_ylabel("residual (mN)")
    ax_d.set_xlabel("depth h_i (nm)")
    ax_d.set_ylabel("pointwise bluntness d_i (nm)")
    ax_d.legend(fontsize=8, loc="upper right")
    sparse_ticks(ax_load, ax_residual, ax_d)
    if title:
        fig.suptitle(title)
    return fig
