"""Output files written whole or not at all, and paths checked before the writing."""

from __future__ import annotations

import os
import secrets
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

__all__ = ["output_path", "write_atomically"]


def output_path(path: Any, what: str = "output file") -> Path:
    """``path`` as a Path to a file whose folder exists; ValueError/OSError naming it.

    An int is refused (``open(5, "w")`` would write to file descriptor 5), and so is a
    directory or a file in a missing folder, before any work is written.
    """
    if isinstance(path, bytes):
        path = os.fsdecode(path)
    if not isinstance(path, (str, os.PathLike)) or not os.fspath(path):
        raise ValueError(f"{what} must be a file path, got {path!r}")
    target = Path(path)
    if target.is_dir():
        raise IsADirectoryError(f"{what} {target} is a directory; give a file name")
    folder = target.parent
    if not folder.is_dir():
        reason = "is not a folder" if folder.exists() else "does not exist"
        raise FileNotFoundError(f"{what} {target}: the folder {folder} {reason}")
    return target


def write_atomically(path: Any, write: Callable[[IO[str]], None], *, what: str = "output file",
                     newline: str | None = None) -> None:
    """Call ``write(handle)`` on a temporary file beside ``path``, then rename it to ``path``.

    A failure part way (a full disk, a value that cannot be written) leaves the previous
    file, if any, untouched and no half-written one.
    """
    target = output_path(path, what)
    # Opened with "x" (not mkstemp, whose files are private: 0600), so the result gets the
    # permissions of any other file the user writes (the umask's).
    tmp = target.with_name(f".{target.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    try:
        with open(tmp, "x", encoding="utf-8", newline=newline) as handle:
            write(handle)
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
