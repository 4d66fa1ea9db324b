"""Figures in the style of the paper, as matplotlib ``Figure`` objects.

Every ``plot_*`` function returns a :class:`matplotlib.figure.Figure` built without
pyplot (no global backend, no window); :func:`save_figure` writes one to a file whole.
matplotlib is imported only when a figure is made: ``import nanoindent_ase.plotting``
and :mod:`nanoindent_ase.plotting.save` stay light.

Examples
--------
>>> from nanoindent_ase import load_curve                                  # doctest: +SKIP
>>> from nanoindent_ase.plotting import plot_load_curves, save_figure      # doctest: +SKIP
>>> fig = plot_load_curves([load_curve("LiF-paper", bluntness_nm=31.7, depth_nm=30)])
>>> save_figure(fig, "lif.png")                                            # doctest: +SKIP
"""

from __future__ import annotations

import importlib
from typing import Any

from .save import atomic_output, figure_format, figure_formats, save_figure

#: Public name -> submodule that defines it (imported on first use).
_LAZY = {
    "plot_load_curves": "curves", "plot_bluntness_vs_depth": "curves",
    "plot_p0_vs_h_over_d": "curves",
    "plot_p0_and_deviation": "paper", "plot_deformed_surface": "paper",
    "plot_paper_curves": "paper", "plot_measured_fits": "measured",
    "td_style": "style", "new_figure": "style", "COLORS": "style", "MARKERS": "style",
    "PAPER_STYLE": "style", "plain_log_axis": "style", "sparse_ticks": "style",
}

__all__ = ["save_figure", "atomic_output", "figure_format", "figure_formats", *_LAZY]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
