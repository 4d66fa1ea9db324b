"""What every command shares for its output: JSON or text on stdout, files written whole.

Command modules use these public helpers (not private functions of each other):

- :func:`emit` prints a result as one JSON value (``--json``) or as text;
- :func:`jsonable` turns numpy values, tuples and non-finite floats into JSON types;
- :func:`check_output_path` checks (and prepares) an output path *before* the work, so a
  bad ``--csv``/``--plot``/``--out`` fails in a second with its path, not after minutes;
- :func:`atomic_output` writes through a temporary sibling, so a failure never leaves a
  half-written file.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from ..plotting.save import atomic_output, figure_format

__all__ = ["emit", "emit_json", "jsonable", "check_output_path", "atomic_output"]


def jsonable(value: Any) -> Any:
    """``value`` with numpy scalars and arrays, tuples and paths made JSON types.

    Non-finite floats become ``None`` (JSON has no NaN or infinity).
    """
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, float):
        return value if value == value and abs(value) != float("inf") else None
    module = type(value).__module__
    if module == "numpy":
        import numpy as np

        if isinstance(value, np.ndarray):
            return jsonable(value.tolist())
        if isinstance(value, np.floating):
            return jsonable(float(value))
        if isinstance(value, np.integer):
            return int(value)
        if isinstance(value, np.bool_):
            return bool(value)
    return value


def emit_json(obj: Any) -> None:
    """Print ``obj`` as one line of JSON on stdout."""
    print(json.dumps(jsonable(obj), indent=None))


def emit(obj: Any, as_json: bool, text: str | None = None) -> None:
    """Print ``obj`` as one JSON line (``as_json``), else ``text`` (or indented JSON)."""
    if as_json:
        emit_json(obj)
    else:
        print(text if text is not None else json.dumps(jsonable(obj), indent=2))


def check_output_path(path, option: str, *, folder: bool = False,
                      figure: bool = False, suffixes: tuple[str, ...] | None = None) -> Path:
    """Check an output path before the work, creating its parent folder.

    Parameters
    ----------
    path : str or Path
        The file (or, with ``folder=True``, the folder) to be written.
    option : str
        The option's name for the message, e.g. ``"--csv"``.
    folder : bool
        ``path`` is an output folder: created if missing, refused if it is a file.
    figure : bool
        ``path`` is a figure: its suffix must be a format matplotlib writes (this imports
        matplotlib, which the figure needs anyway).
    suffixes : tuple of str, optional
        Accepted suffixes (e.g. ``(".csv",)``), case-insensitive.

    Returns
    -------
    Path

    Raises
    ------
    ValueError
        A folder where a file is expected (or the reverse), or a wrong suffix.
    OSError
        The folder cannot be created or written (its path in the message).
    """
    text = os.fspath(path)
    if not text.strip():
        raise ValueError(f"{option}: empty path")
    path = Path(text).expanduser()
    if folder:
        if path.exists() and not path.is_dir():
            raise ValueError(f"{option} {path}: exists and is not a folder")
        _make_folder(path, option, path)
        target_dir = path
    else:
        if path.is_dir() or text.endswith(("/", os.sep)):
            raise ValueError(f"{option} {path}: is a folder; give a file name")
        if figure:
            try:
                figure_format(path)
            except ValueError as error:
                raise ValueError(f"{option} {error}") from None
        if suffixes and path.suffix.lower() not in {s.lower() for s in suffixes}:
            raise ValueError(f"{option} {path}: expected a file ending in "
                             f"{' or '.join(suffixes)}")
        target_dir = path.parent
        _make_folder(target_dir, option, path)
        if path.exists() and not os.access(path, os.W_OK):
            raise PermissionError(13, f"{option}: cannot write", str(path))
    if not os.access(target_dir, os.W_OK | os.X_OK):
        raise PermissionError(13, f"{option}: cannot write into the folder", str(target_dir))
    return path


def _make_folder(folder: Path, option: str, path: Path) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        blocker = next((p for p in (folder, *folder.parents) if p.exists() and not p.is_dir()),
                       folder)
        raise ValueError(f"{option} {path}: {blocker} is a file, not a folder") from None
    except OSError as error:
        # The folder is named once, as the error's filename: the path it was asked for
        # contains it (naming both repeated it).
        raise OSError(error.errno, f"{option}: cannot create the folder ({error.strerror})",
                      str(folder)) from None
