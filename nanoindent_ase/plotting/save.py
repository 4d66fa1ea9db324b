"""Writing figures (and the files beside them) whole: a temporary sibling, then a rename.

A run that fails half-way through writing, or a figure that cannot be rendered, leaves
the destination as it was: either the complete new file or nothing new. Nothing here
imports matplotlib at module level; :func:`save_figure` takes a Figure made elsewhere.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["figure_formats", "atomic_output", "figure_format", "save_figure", "unique_name"]


def figure_formats() -> tuple[str, ...]:
    """The file formats the installed matplotlib writes (imports matplotlib.figure)."""
    from matplotlib.backend_bases import FigureCanvasBase

    return tuple(sorted(FigureCanvasBase.get_supported_filetypes()))


def figure_format(path) -> str:
    """The figure format named by ``path``'s suffix, or a ValueError naming the path."""
    suffix = Path(path).suffix.lower().lstrip(".")
    formats = figure_formats()
    if suffix not in formats:
        raise ValueError(f"{path}: unknown figure format {suffix!r} (give a file ending in "
                         f".png, .pdf or .svg; matplotlib writes {', '.join(formats)})")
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
    # Created with open(..., "x") (not mkstemp, whose files are private: 0600), so the
    # result gets the permissions of any other file the user writes (the umask's).
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.part")
    try:
        with open(tmp, "xb"):
            pass
    except OSError as error:  # name the path asked for, not the hidden temporary file
        raise OSError(error.errno, error.strerror, str(path)) from None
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


def unique_name(name: str, used: set[str], suffix: str = ".png") -> str:
    """``name + suffix``, numbered (``name_2``, ...) where a file of the batch already has
    that name, which is then added to ``used``: two files' "Test 1" (or "Test 1" and
    "Test_1" once made safe) must not overwrite each other's figure. Compared in lower
    case, for case-insensitive file systems."""
    candidate, number = name, 2
    while candidate.lower() in used:
        candidate, number = f"{name}_{number}", number + 1
    used.add(candidate.lower())
    return candidate + suffix


def save_figure(fig, path, *, dpi: float = 150, bbox_inches: str | None = "tight",
                png_compress_level: int | None = None) -> Path:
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
    png_compress_level : int, optional
        zlib level 0-9 of a PNG (Pillow's ``compress_level``; None: its default, 6).
        Level 1 writes the figures of ``nanoindent reproduce`` in a third of the time,
        about 7 % larger: line plots compress well at any level.

    Returns
    -------
    Path
        The written file.
    """
    path = Path(path)
    fmt = figure_format(path)
    extra = {}
    if png_compress_level is not None and fmt == "png":
        extra["pil_kwargs"] = {"compress_level": check_compress_level(png_compress_level)}
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format=fmt, dpi=dpi, bbox_inches=bbox_inches, **extra)
    return path


def check_compress_level(level) -> int:
    """``level`` if it is a zlib level (an int 0-9), else a ValueError naming it."""
    if isinstance(level, bool) or not isinstance(level, int) or not 0 <= level <= 9:
        raise ValueError(f"png_compress_level must be an integer 0-9, got {level!r}")
    return level
