"""Load curves, pointwise bluntness and P0 in the style of the paper (Figs. 2a, 4-6).

Conventions (as in the paper's Figs. 4-6): simulations *with* tangential displacements are
filled markers, those *without* are open markers of the same colour and shape; measured
curves are lines; the relative deviation ``dev = (P - P_noTD)/P`` is dashed on a right-hand
axis. Every axis carries its unit. Each function returns a
:class:`matplotlib.figure.Figure`; :func:`nanoindent_ase.plotting.save_figure` writes it.

Inputs are plain: :class:`~nanoindent_ase.model.LoadCurve` objects, or series given as
mappings (or objects with the same attributes), so other modules can reuse these
functions without building special types.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .style import COLORS, get_field, new_figure, sparse_ticks, td_style

__all__ = ["plot_load_curves", "plot_bluntness_vs_depth", "plot_p0_vs_h_over_d"]

def _label(curve) -> str:
    parts = [str(get_field(curve, "material") or "sample")]
    d = get_field(curve, "bluntness_nm")
    if d is not None:
        parts.append(f"d = {d:g} nm")
    parts.append("with TD" if get_field(curve, "tangential", True) else "without TD")
    return ", ".join(parts)


def _group_key(curve):
    return (get_field(curve, "material"), get_field(curve, "bluntness_nm"),
            get_field(curve, "reduced_modulus_GPa"))


def _marker_indices(depth: np.ndarray, max_markers: int, *, log: bool) -> np.ndarray:
    """At most ``max_markers`` indices of data points, evenly spread in h (or log h)."""
    n = depth.size
    if n <= max_markers:
        return np.arange(n)
    lo, hi = float(depth.min()), float(depth.max())
    grid = depth
    if log and lo > 0:
        grid, lo, hi = np.log(depth), np.log(lo), np.log(hi)
    targets = np.linspace(lo, hi, max(2, max_markers))
    return np.unique(np.abs(grid[:, None] - targets[None, :]).argmin(axis=0))


def plot_load_curves(curves: Sequence, *, loglog: bool = True, deviation: bool = True,
                     labels: Sequence[str] | None = None, experiments: Sequence | None = None,
                     title: str | None = None, max_markers: int = 25):
    """Load-displacement curves (paper Figs. 4 and 6).

    Parameters
    ----------
    curves : sequence of LoadCurve (or mappings with ``depth_nm``, ``load_mN``,
        ``tangential``, ``material``, ``bluntness_nm``)
        Curves of the same sample share a colour; TD filled, no-TD open markers.
    loglog : bool
        Logarithmic axes, as in Fig. 4.
    deviation : bool
        For each sample with both a TD and a no-TD curve at the same depths, plot
        ``dev = (P - P_noTD)/P`` in per cent, dashed, on a right-hand axis.
    labels : sequence of str, optional
        Legend entries (default: material, bluntness, with/without TD).
    experiments : sequence of mappings with ``depth_nm``, ``load_mN`` and ``label``
        Measured curves, drawn as lines.
    max_markers : int
        At most this many markers per curve (data points spread evenly in h, or log h with
        ``loglog``); a TD / no-TD pair of one sample shares them alternately.

    Returns
    -------
    matplotlib.figure.Figure
    """
    curves = list(curves)
    if not curves and not experiments:
        raise ValueError("nothing to plot: give at least one curve")
    if labels is not None and len(labels) != len(curves):
        raise ValueError(f"{len(labels)} labels for {len(curves)} curves")
    fig, ax = new_figure((6.4, 4.6))
    groups: dict = {}
    for curve in curves:
        groups.setdefault(_group_key(curve), len(groups))
    paired = _td_pairs(curves)
    for k, curve in enumerate(curves):
        depth = np.asarray(get_field(curve, "depth_nm"), dtype=float)
        load = np.asarray(get_field(curve, "load_mN"), dtype=float)
        tangential = bool(get_field(curve, "tangential", True))
        style = td_style(tangential, groups[_group_key(curve)])
        if _group_key(curve) in paired:
            # TD and no-TD loads differ by a few per cent: markers on top of each other
            # would hide the open ones, so the pair takes alternate points.
            cut = _marker_indices(depth, 2 * max_markers, log=loglog)[0 if tangential else 1::2]
        else:
            cut = _marker_indices(depth, max_markers, log=loglog)
        ax.plot(depth[cut], load[cut], label=labels[k] if labels else _label(curve), **style)
    for j, exp in enumerate(experiments or ()):
        ax.plot(np.asarray(get_field(exp, "depth_nm"), float),
                np.asarray(get_field(exp, "load_mN"), float), "-",
                color="0.35" if j == 0 else COLORS[(j + 3) % len(COLORS)], lw=1.2,
                label=get_field(exp, "label", "experiment"))
    if loglog:
        ax.set_xscale("log")
        ax.set_yscale("log")
    ax.set_xlabel("Displacement h (nm)")
    ax.set_ylabel("Load P (mN)")
    ax.grid(True, which="major", alpha=0.3)
    handles, names = ax.get_legend_handles_labels()
    if deviation:
        if paired:
            ax2 = ax.twinx()
            for key, (td, no_td) in paired.items():
                depth = np.asarray(get_field(td, "depth_nm"), dtype=float)
                p, q = (np.asarray(get_field(c, "load_mN"), dtype=float) for c in (td, no_td))
                color = COLORS[groups[key] % len(COLORS)]
                (line,) = ax2.plot(depth, 100.0 * (p - q) / p, "--", color=color, lw=1.2)
                handles.append(line)
                names.append(f"dev, {get_field(td, 'material') or 'sample'} (right axis)")
            ax2.set_ylabel(r"Relative deviation $(P - P_{noTD})/P$ (%)")
            top = ax2.get_ylim()[1]
            ax2.set_ylim(0, 2.0 * top)  # keep the dashed curves below the load markers
            sparse_ticks(ax2)
    ax.legend(handles, names, loc="upper left", fontsize=8, frameon=True, framealpha=0.9)
    sparse_ticks(ax)  # the linear axes (loglog=False)
    if title:
        ax.set_title(title)
    return fig


def _td_pairs(curves) -> dict:
    """TD / no-TD curves of the same sample at the same depths."""
    by_key: dict = {}
    for curve in curves:
        slot = by_key.setdefault(_group_key(curve), {})
        slot.setdefault(bool(get_field(curve, "tangential", True)), curve)
    pairs = {}
    for key, slot in by_key.items():
        if True in slot and False in slot:
            a = np.asarray(get_field(slot[True], "depth_nm"), dtype=float)
            b = np.asarray(get_field(slot[False], "depth_nm"), dtype=float)
            if a.shape == b.shape and np.allclose(a, b):
                pairs[key] = (slot[True], slot[False])
    return pairs


def plot_bluntness_vs_depth(series: Sequence, *, title: str | None = None,
                            limit_depth_nm: float | None = None):
    """Pointwise fitted bluntness against displacement (paper Fig. 5).

    Parameters
    ----------
    series : sequence of mappings (or objects) with ``depth_nm`` and ``bluntness_nm``
        arrays, ``tangential`` (bool) and optional ``label`` and ``group`` (series with the
        same group share a colour; default: the label without "with/without TD").
    limit_depth_nm : float, optional
        Draw the limit displacement (below it the smooth-cap model fails) as a dotted line.

    Returns
    -------
    matplotlib.figure.Figure
    """
    series = list(series)
    if not series:
        raise ValueError("nothing to plot: give at least one series")
    fig, ax = new_figure((6.0, 4.4), margins={"left": 0.11, "right": 0.97, "bottom": 0.12,
                                              "top": 0.91 if title else 0.96})
    groups: dict = {}
    for k, item in enumerate(series):
        tangential = bool(get_field(item, "tangential", True))
        label = get_field(item, "label") or ("with TD" if tangential else "without TD")
        group = get_field(item, "group", get_field(item, "material", k))
        index = groups.setdefault(group, len(groups))
        ax.plot(np.asarray(get_field(item, "depth_nm"), float),
                np.asarray(get_field(item, "bluntness_nm"), float),
                label=label, **{**td_style(tangential, index), "linestyle": "-",
                                "linewidth": 0.6})
    if limit_depth_nm is not None:
        ax.axvline(limit_depth_nm, color="0.5", ls=":", lw=1.0,
                   label=f"limit displacement {limit_depth_nm:g} nm")
    ax.set_xlabel("Displacement h (nm)")
    ax.set_ylabel("Fitted bluntness d (nm)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    sparse_ticks(ax)
    if title:
        ax.set_title(title)
    return fig


def plot_p0_vs_h_over_d(series: Sequence, *, title: str | None = None,
                        reference_P0: float | None = None):
    """Dimensionless force ``P0`` against ``h/d`` (paper Fig. 2a).

    Parameters
    ----------
    series : sequence of mappings (or objects) with ``h_over_d`` and ``P0`` arrays, and
        optional ``label`` (e.g. ``"nu = 0.2"``), ``tangential`` and ``fit`` (a callable
        of ``h_over_d`` drawn as a line, such as the Table-1 fit).
    reference_P0 : float, optional
        Horizontal line for the no-TD value (the paper's 1.277).

    Returns
    -------
    matplotlib.figure.Figure
    """
    series = list(series)
    if not series:
        raise ValueError("nothing to plot: give at least one series")
    fig, ax = new_figure((6.0, 4.4))
    for k, item in enumerate(series):
        x = np.asarray(get_field(item, "h_over_d"), float)
        y = np.asarray(get_field(item, "P0"), float)
        style = td_style(bool(get_field(item, "tangential", True)), k)
        ax.plot(x, y, label=get_field(item, "label") or f"series {k + 1}", **style)
        fit = get_field(item, "fit")
        if callable(fit):
            xs = np.linspace(x.min(), x.max(), 200)
            ax.plot(xs, fit(xs), "-", color=style["color"], lw=1.0)
    if reference_P0 is not None:
        ax.axhline(reference_P0, color="0.4", ls="--", lw=1.0,
                   label=f"without TD, P0 = {reference_P0:g}")
    ax.set_xlabel("Dimensionless displacement h/d (–)")
    ax.set_ylabel(r"Dimensionless force $P_0$ (–)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    sparse_ticks(ax)
    if title:
        ax.set_title(title)
    return fig
