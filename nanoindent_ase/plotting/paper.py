"""The figures of ``nanoindent reproduce``: the paper's Figs. 2, 3 and 4/6.

Each function takes results already computed (tables, solutions, curves) and returns a
:class:`matplotlib.figure.Figure`; nothing is solved here and nothing is saved. The
reproduce run draws them inside ``matplotlib.rc_context(PAPER_STYLE)``. Their margins are
fixed (no layout pass while saving, which would draw every label twice) and chosen for
the labels they carry at the style's font size.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np

from .style import COLORS, new_figure, plain_log_axis, sparse_ticks

__all__ = ["plot_p0_and_deviation", "plot_deformed_surface", "plot_paper_curves"]

#: Margins of the two-panel figures (fractions of the 11 x 4.5 inch figure).
_TWO_PANELS = {"left": 0.07, "right": 0.985, "bottom": 0.12, "top": 0.9, "wspace": 0.2}


def plot_p0_and_deviation(h_over_d: Sequence[float], P0_by_poisson: Mapping[float, Sequence],
                          P0_half: float, *,
                          points: Mapping[float, tuple[Sequence, Sequence]] | None = None):
    """Fig. 2: (a) P0 against h/d per Poisson ratio, (b) the load deviation of eq. 8.

    Parameters
    ----------
    h_over_d : sequence of float
        Depths of the lines.
    P0_by_poisson : mapping of Poisson ratio to P0 at ``h_over_d``
        The lines (e.g. the universal table).
    P0_half : float
        P0 without TD; the deviation is ``(P0 - P0_half) / P0``.
    points : mapping of Poisson ratio to ``(h_over_d, P0)``, optional
        BEM points drawn as markers in (a), in the colour of their line.

    Returns
    -------
    matplotlib.figure.Figure
    """
    h = np.asarray(h_over_d, dtype=float)
    fig, (ax_a, ax_b) = new_figure((11, 4.5), margins={**_TWO_PANELS, "top": 0.93}, ncols=2)
    for nu, values in P0_by_poisson.items():
        p0 = np.asarray(values, dtype=float)
        (line,) = ax_a.plot(h, p0, label=f"ν = {nu:.1f}")
        ax_b.plot(h, 100 * (p0 - P0_half) / p0, color=line.get_color(), label=f"ν = {nu:.1f}")
        if points and nu in points:
            ax_a.plot(*points[nu], "o", color=line.get_color(), ms=5)
    ax_a.set_xlabel("h / d")
    ax_a.set_ylabel("dimensionless load P0")
    ax_a.set_title("(a) P0 against depth (lines: table, points: BEM)")
    ax_a.legend(fontsize=9, loc="upper left")  # a fixed place: "best" searches the lines
    ax_b.set_xlabel("h / d")
    ax_b.set_ylabel("relative deviation dev (%)  (eq. 8)")
    ax_b.set_title("(b) load deviation when TD is neglected (ν as in (a))")
    sparse_ticks(ax_a, ax_b)
    return fig


def plot_deformed_surface(td, no_td, gap: Callable, *, h_over_d: float = 1.0,
                          poisson: float = 0.0):
    """Fig. 3: sections of the deformed surface with and without TD, and the tip.

    Parameters
    ----------
    td, no_td : ContactSolution
        Solutions with and without TD at the same depth (their ``profiles["x1"]`` and
        ``profiles["x2"]`` are drawn).
    gap : callable ``gap(x1, x2, h_over_d)``
        The tip's gap f0 (e.g. ``BluntedBerkovich().gap``).
    h_over_d, poisson : float
        For the title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = new_figure((11, 4.5), margins={**_TWO_PANELS, "top": 0.86, "wspace": 0.06},
                           ncols=2, sharey=True)
    for ax, axis, title in zip(axes, ("x1", "x2"), ("(a) section through Ox1 (face)",
                                                     "(b) section through Ox2")):
        for solution, style, label in ((td, "o-", "with TD"), (no_td, "o--", "without TD")):
            prof = solution.profiles[axis]
            face = "k" if solution.tangential else "none"
            ax.plot(prof.deformed_position, -prof.surface_depth, style, color="k", ms=3,
                    mfc=face, lw=0.8, label=f"surface, {label}")
        x = td.profiles[axis].coordinate
        section = (x, 0 * x) if axis == "x1" else (0 * x, x)
        ax.plot(x, -(1 - gap(*section, h_over_d)), color="tab:red", lw=1.5, label="tip")
        ax.axhline(0.0, color="grey", ls=":", lw=1, label="surface before deformation")
        ax.set_xlabel(f"{axis} / sqrt(2hd)")
        ax.set_title(title)
        ax.set_ylim(-1.2, 0.3)
    axes[0].set_ylabel("height / h")
    axes[0].legend(fontsize=8, loc="lower right")
    sparse_ticks(*axes)
    depth = "h = d" if h_over_d == 1.0 else f"h/d = {h_over_d:g}"
    fig.suptitle(f"Deformed surface at {depth}, ν = {poisson:g} (paper's Fig. 3)")
    return fig


def plot_paper_curves(pairs: Mapping[str, tuple]):
    """Figs. 4 and 6: log-log loading curves with and without TD and their deviation.

    The samples share one panel, one colour each (their loads differ by their moduli, so
    the curves stay apart on the log scale), and one right-hand axis for the deviations:
    two axes in all, where a panel per sample drew four (each axis's ticks and labels
    are most of the drawing).

    Parameters
    ----------
    pairs : mapping of sample name to ``(curve with TD, curve without TD)``
        LoadCurve objects (``depth_nm``, ``load_mN``, ``bluntness_nm``) at the same depths.

    Returns
    -------
    matplotlib.figure.Figure
        Axes in the order: loads, deviations (the twin).
    """
    fig, ax = new_figure((8, 5), margins={"left": 0.1, "right": 0.9, "bottom": 0.11,
                                          "top": 0.9})
    twin = ax.twinx()
    names = []
    for k, (sample, (td, no_td)) in enumerate(pairs.items()):
        color = COLORS[k % len(COLORS)]
        ax.loglog(td.depth_nm, td.load_mN, "o", color=color, ms=4,
                  label=f"{sample}, d = {td.bluntness_nm:g} nm, with TD")
        ax.loglog(no_td.depth_nm, no_td.load_mN, "o", color=color, mfc="none", ms=6,
                  label="without TD")
        dev = 100 * (td.load_mN - no_td.load_mN) / td.load_mN
        twin.semilogx(td.depth_nm, dev, "--", color=color, label=f"deviation, {sample}")
        names.append(sample)
    ax.set_xlabel("displacement h (nm)")
    ax.set_ylabel("load P (mN)")
    twin.set_ylabel("relative deviation (P - P_noTD)/P (%)")
    twin.set_ylim(0, 2.0 * twin.get_ylim()[1])  # the dashed curves below the markers
    twin.grid(False)
    sparse_ticks(twin)
    handles, labels = ax.get_legend_handles_labels()
    extra_handles, extra_labels = twin.get_legend_handles_labels()
    ax.legend(handles + extra_handles, labels + extra_labels, loc="upper left", fontsize=9)
    plain_log_axis(ax.xaxis)  # after every scale change: they reset the tickers
    plain_log_axis(ax.yaxis)
    fig.suptitle(f"Simulated loading curves of {' and '.join(names)} with the paper's "
                 "presets (paper's Figs. 4 and 6)")
    return fig
