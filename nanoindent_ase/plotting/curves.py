"""Figures in the style of the paper (matplotlib, Agg backend; files only, no windows).

Conventions, as in the paper's Figs. 4-6: simulations *with* tangential displacements are
filled markers, those *without* are open markers of the same colour and shape; measured
curves are lines; the relative deviation ``dev = (P - P_noTD)/P`` is dashed on a right-hand
axis. Every axis carries its unit. Each function saves one figure to ``path`` (format from
the suffix: .png, .pdf, .svg), closes it and returns the path.

Inputs are plain: :class:`~nanoindent_ase.model.curves.LoadCurve` objects, or series given
as mappings (or objects with the same attributes), so other modules can reuse these
functions without building special types.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = [
    "plot_load_curves", "plot_bluntness_vs_depth", "plot_p0_vs_h_over_d", "td_style",
    "COLORS", "MARKERS",
]

#: Colour per series (material), in order.
COLORS = ("#1f4e9c", "#c0392b", "#2e8b57", "#8e44ad", "#d35400", "#2c3e50")
#: Marker per series, in order.
MARKERS = ("o", "s", "^", "D", "v", "P")


def td_style(tangential: bool, index: int = 0) -> dict:
    """Marker style for a simulation: filled with TD, open without (paper's convention)."""
    color = COLORS[index % len(COLORS)]
    return {
        "marker": MARKERS[index % len(MARKERS)], "linestyle": "none", "markersize": 5.5,
        "markeredgecolor": color, "markeredgewidth": 1.1,
        "markerfacecolor": color if tangential else "none", "color": color,
    }


def _get(item, key, default=None):
    if isinstance(item, Mapping):
        return item.get(key, default)
    return getattr(item, key, default)


def _label(curve) -> str:
    parts = [str(_get(curve, "material") or "sample")]
    d = _get(curve, "bluntness_nm")
    if d is not None:
        parts.append(f"d = {d:g} nm")
    parts.append("with TD" if _get(curve, "tangential", True) else "without TD")
    return ", ".join(parts)


def _group_key(curve):
    return (_get(curve, "material"), _get(curve, "bluntness_nm"),
            _get(curve, "reduced_modulus_GPa"))


def _finish(fig, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=150, bbox_inches="tight")
    plt.close(fig)
    return path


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


def plot_load_curves(curves: Sequence, path, *, loglog: bool = True, deviation: bool = True,
                     labels: Sequence[str] | None = None, experiments: Sequence | None = None,
                     title: str | None = None, max_markers: int = 25) -> Path:
    """Load-displacement curves (paper Figs. 4 and 6).

    Parameters
    ----------
    curves : sequence of LoadCurve (or mappings with ``depth_nm``, ``load_mN``,
        ``tangential``, ``material``, ``bluntness_nm``)
        Curves of the same sample share a colour; TD filled, no-TD open markers.
    path : str or Path
        Output file.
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
    """
    curves = list(curves)
    if not curves and not experiments:
        raise ValueError("nothing to plot: give at least one curve")
    if labels is not None and len(labels) != len(curves):
        raise ValueError(f"{len(labels)} labels for {len(curves)} curves")
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    groups: dict = {}
    for curve in curves:
        groups.setdefault(_group_key(curve), len(groups))
    paired = _td_pairs(curves)
    for k, curve in enumerate(curves):
        depth = np.asarray(_get(curve, "depth_nm"), dtype=float)
        load = np.asarray(_get(curve, "load_mN"), dtype=float)
        tangential = bool(_get(curve, "tangential", True))
        style = td_style(tangential, groups[_group_key(curve)])
        if _group_key(curve) in paired:
            # TD and no-TD loads differ by a few per cent: markers on top of each other
            # would hide the open ones, so the pair takes alternate points.
            cut = _marker_indices(depth, 2 * max_markers, log=loglog)[0 if tangential else 1::2]
        else:
            cut = _marker_indices(depth, max_markers, log=loglog)
        ax.plot(depth[cut], load[cut], label=labels[k] if labels else _label(curve), **style)
    for j, exp in enumerate(experiments or ()):
        ax.plot(np.asarray(_get(exp, "depth_nm"), float), np.asarray(_get(exp, "load_mN"), float),
                "-", color="0.35" if j == 0 else COLORS[(j + 3) % len(COLORS)], lw=1.2,
                label=_get(exp, "label", "experiment"))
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
                depth = np.asarray(_get(td, "depth_nm"), dtype=float)
                p, q = (np.asarray(_get(c, "load_mN"), dtype=float) for c in (td, no_td))
                color = COLORS[groups[key] % len(COLORS)]
                (line,) = ax2.plot(depth, 100.0 * (p - q) / p, "--", color=color, lw=1.2)
                handles.append(line)
                names.append(f"dev, {_get(td, 'material') or 'sample'} (right axis)")
            ax2.set_ylabel(r"Relative deviation $(P - P_{noTD})/P$ (%)")
            top = ax2.get_ylim()[1]
            ax2.set_ylim(0, 2.0 * top)  # keep the dashed curves below the load markers
    ax.legend(handles, names, loc="upper left", fontsize=8, frameon=True, framealpha=0.9)
    if title:
        ax.set_title(title)
    return _finish(fig, path)


def _td_pairs(curves) -> dict:
    """TD / no-TD curves of the same sample at the same depths."""
    by_key: dict = {}
    for curve in curves:
        slot = by_key.setdefault(_group_key(curve), {})
        slot.setdefault(bool(_get(curve, "tangential", True)), curve)
    pairs = {}
    for key, slot in by_key.items():
        if True in slot and False in slot:
            a = np.asarray(_get(slot[True], "depth_nm"), dtype=float)
            b = np.asarray(_get(slot[False], "depth_nm"), dtype=float)
            if a.shape == b.shape and np.allclose(a, b):
                pairs[key] = (slot[True], slot[False])
    return pairs


def plot_bluntness_vs_depth(series: Sequence, path, *, title: str | None = None,
                            limit_depth_nm: float | None = None) -> Path:
    """Pointwise fitted bluntness against displacement (paper Fig. 5).

    Parameters
    ----------
    series : sequence of mappings (or objects) with ``depth_nm`` and ``bluntness_nm``
        arrays, ``tangential`` (bool) and optional ``label`` and ``group`` (series with the
        same group share a colour; default: the label without "with/without TD").
    limit_depth_nm : float, optional
        Draw the limit displacement (below it the smooth-cap model fails) as a dotted line.
    """
    series = list(series)
    if not series:
        raise ValueError("nothing to plot: give at least one series")
    fig, ax = plt.subplots(figsize=(6.0, 4.4))
    groups: dict = {}
    for k, item in enumerate(series):
        tangential = bool(_get(item, "tangential", True))
        label = _get(item, "label") or ("with TD" if tangential else "without TD")
        group = _get(item, "group", _get(item, "material", k))
        index = groups.setdefault(group, len(groups))
        ax.plot(np.asarray(_get(item, "depth_nm"), float),
                np.asarray(_get(item, "bluntness_nm"), float),
                label=label, **{**td_style(tangential, index), "linestyle": "-",
                                "linewidth": 0.6})
    if limit_depth_nm is not None:
        ax.axvline(limit_depth_nm, color="0.5", ls=":", lw=1.0,
                   label=f"limit displacement {limit_depth_nm:g} nm")
    ax.set_xlabel("Displacement h (nm)")
    ax.set_ylabel("Fitted bluntness d (nm)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title)
    return _finish(fig, path)


def plot_p0_vs_h_over_d(series: Sequence, path, *, title: str | None = None,
                        reference_P0: float | None = None) -> Path:
    """Dimensionless force ``P0`` against ``h/d`` (paper Fig. 2a).

    Parameters
    ----------
    series : sequence of mappings (or objects) with ``h_over_d`` and ``P0`` arrays, and
        optional ``label`` (e.g. ``"nu = 0.2"``), ``tangential`` and ``fit`` (a callable
        of ``h_over_d`` drawn as a line, such as the Table-1 fit).
    reference_P0 : float, optional
        Horizontal line for the no-TD value (the paper's 1.277).
    """
    series = list(series)
    if not series:
        raise ValueError("nothing to plot: give at least one series")
    fig, ax = plt.subplots(figsize=(6.0, 4.4))
    for k, item in enumerate(series):
        x = np.asarray(_get(item, "h_over_d"), float)
        y = np.asarray(_get(item, "P0"), float)
        style = td_style(bool(_get(item, "tangential", True)), k)
        ax.plot(x, y, label=_get(item, "label") or f"series {k + 1}", **style)
        fit = _get(item, "fit")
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
    if title:
        ax.set_title(title)
    return _finish(fig, path)
