"""The paper's plotting conventions and a Figure factory that touches no global state.

With TD: filled markers; without TD: open markers of the same colour and shape; measured
curves: lines; the relative deviation: dashed, on a right-hand axis. Figures are built
with :class:`matplotlib.figure.Figure` directly (no pyplot, no backend switch), so they
work in scripts, notebooks and servers alike and never open a window.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal

__all__ = ["COLORS", "MARKERS", "PAPER_STYLE", "td_style", "new_figure", "get_field",
           "plain_log_axis", "sparse_ticks"]

#: The layout engines ``Figure(layout=...)`` accepts by name.
Layout = Literal["constrained", "compressed", "tight"]

#: Colour per series (material), in order.
COLORS = ("#1f4e9c", "#c0392b", "#2e8b57", "#8e44ad", "#d35400", "#2c3e50")
#: Marker per series, in order.
MARKERS = ("o", "s", "^", "D", "v", "P")
#: matplotlib rc settings of the figures ``nanoindent reproduce`` writes; applied with
#: ``matplotlib.rc_context(PAPER_STYLE)`` around the drawing, never set globally.
PAPER_STYLE = {"font.size": 11, "axes.grid": True, "grid.alpha": 0.3}


def td_style(tangential: bool, index: int = 0) -> dict:
    """Marker style for a simulation: filled with TD, open without (paper's convention)."""
    color = COLORS[index % len(COLORS)]
    return {
        "marker": MARKERS[index % len(MARKERS)], "linestyle": "none", "markersize": 5.5,
        "markeredgecolor": color, "markeredgewidth": 1.1,
        "markerfacecolor": color if tangential else "none", "color": color,
    }


def get_field(item: Any, key: str, default: Any = None) -> Any:
    """``item[key]`` for mappings, ``item.key`` for objects (plain inputs either way)."""
    if isinstance(item, Mapping):
        return item.get(key, default)
    return getattr(item, key, default)


def new_figure(figsize: tuple[float, float], *, layout: Layout | None = None,
               margins: Mapping[str, float] | None = None, **subplots: Any):
    """A new ``Figure`` of ``figsize`` inches and its axes (``Figure.subplots`` arguments).

    ``margins`` fixes the subplot margins (``Figure.subplots_adjust`` keywords: ``left``,
    ``right``, ``bottom``, ``top``, ``wspace``, ``hspace``, as fractions of the figure):
    the figure is then drawn once when saved. ``layout="tight"`` instead measures every
    label first, which costs about as much again as the drawing itself (use it for
    figures whose labels are not known in advance).

    Returns
    -------
    (matplotlib.figure.Figure, Axes or array of Axes)
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout=layout)
    if margins is not None:
        fig.subplots_adjust(**margins)
    return fig, fig.subplots(**subplots)


def plain_log_axis(axis) -> None:
    """Ticks of a logarithmic ``axis`` at 1, 2, 5 per decade, labelled as plain numbers.

    matplotlib's default labels (``10^k`` and labelled minor ticks) are typeset as math
    text, most of the cost of drawing a log-log figure; plain ``%g`` labels read as
    directly and draw several times faster.
    """
    from matplotlib.ticker import FormatStrFormatter, LogLocator, NullLocator

    axis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FormatStrFormatter("%g"))
    axis.set_minor_locator(NullLocator())


def sparse_ticks(*axes, nbins: int = 5) -> None:
    """At most ``nbins + 1`` major ticks on each linear axis of ``axes``, labelled ``%g``.

    matplotlib's default locator puts 7-12 ticks on the axes of these figures, and every
    tick is five artists (two marks, a grid line, two labels) made and laid out when the
    figure is drawn: with the labels, most of the drawing time. Four to six round values
    (steps of 1, 2, 2.5 or 5) read as well; ``%g`` labels need no offset or math text.
    Logarithmic axes are left as they are (see :func:`plain_log_axis`); minor ticks are
    switched off on the linear ones.
    """
    from matplotlib.ticker import FormatStrFormatter, MaxNLocator, NullLocator

    for ax in axes:
        for axis in (ax.xaxis, ax.yaxis):
            if axis.get_scale() != "linear":
                continue
            axis.set_major_locator(MaxNLocator(nbins=nbins, steps=(1, 2, 2.5, 5, 10)))
            axis.set_major_formatter(FormatStrFormatter("%g"))
            axis.set_minor_locator(NullLocator())
