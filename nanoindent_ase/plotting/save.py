"""Writing figures (and the files beside them) whole: a temporary sibling, then a rename.

A run that fails half-way through writing, or a figure that cannot be rendered, leaves
the destination as it was: either the complete new file or nothing new. Nothing here
imports matplotlib; :func:`save_figure` takes a Figure made elsewhere.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["FIGURE_FORMATS", "atomic_output", "figure_format", "save_figure"]

#: File suffixes matplotlib can write without extra packages (``savefig`` formats).
FIGURE_FORMATS = ("eps", "jpeg", "jpg", "pdf", "pgf", "png", "ps", "raw", "rgba", "svg",
                  "svgz", "tif", "tiff", "webp")


def figure_format(path) -> str:
    """The figure format named by ``path``'s suffix, or a ValueError naming the path."""
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in FIGURE_FORMATS:
        raise ValueError(f"{path}: unknown figure format {suffix!r} (give a file ending in "
                         f".png, .pdf or .svg; matplotlib writes {', '.join(FIGURE_FORMATS)})")
    return suffix


@contextmanager
def atomic_output(path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``.

    The parent folder must exist. On any exception the temporary file is removed and
    ``path`` is left untouched; an OSError on the temporary file is raised naming
    ``path``.

    Examples
    --------
    >>> with atomic_output("curve.csv") as tmp:          # doctest: +SKIP
    ...     curve.to_csv(tmp)
    """
    path = Path(path)
    handle, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    os.close(handle)
    tmp = Path(name)
    try:
        try:
            yield tmp
            os.replace(tmp, path)
        except OSError as error:
            if error.filename is None or Path(error.filename) != tmp:
                raise
            # name the destination, not the temporary file, in the message
            raise OSError(error.errno, error.strerror, str(path)) from error
    finally:
        if tmp.exists():
            tmp.unlink()


def save_figure(fig, path, *, dpi: float = 150, bbox_inches: str | None = "tight") -> Path:
    """Save a matplotlib ``Figure`` to ``path`` whole (format from the suffix).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        Built by the functions of :mod:`nanoindent_ase.plotting` (or any Figure).
    path : str or Path
        Output file; its folder is created if missing.
    dpi : float
        Resolution of raster formats.
    bbox_inches : str or None
        ``"tight"`` trims the white margin (matplotlib's ``savefig`` option).

    Returns
    -------
    Path
        The written file.
    """
    path = Path(path)
    fmt = figure_format(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format=fmt, dpi=dpi, bbox_inches=bbox_inches)
    return path
