"""The CLI's one error boundary: an expected failure becomes one line and exit code 2.

Expected failures are those a user can cause and fix: bad values, missing, unreadable or
garbled files, folders where files belong, full or read-only disks, locked or broken
databases, dead worker processes, a solver that does not converge. They print
``nanoindent COMMAND: error: MESSAGE`` on one line, naming the path or value; anything
else is a bug and keeps its traceback. ``--debug`` re-raises every error.

Exception classes of modules that are not imported cannot have been raised, so they are
looked up in ``sys.modules`` instead of being imported here (the CLI starts fast).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

__all__ = ["EXIT_ERROR", "EXIT_INTERRUPTED", "is_expected", "one_line"]

#: Exit code of an expected failure (and of a usage error, as argparse does).
EXIT_ERROR = 2
#: Exit code after Ctrl-C (128 + SIGINT).
EXIT_INTERRUPTED = 130

# (module, class) pairs looked up only if the module has been imported.
_BY_MODULE = (
    ("sqlite3", "Error"),
    ("concurrent.futures.process", "BrokenProcessPool"),
    ("zipfile", "BadZipFile"),
    ("zipfile", "LargeZipFile"),
    ("xml.etree.ElementTree", "ParseError"),
    ("nanoindent_ase.bem", "ConvergenceError"),
)
# Errors whose message does not name the file they came from: the command's inputs are
# added to the line.
_NAMELESS = (("sqlite3", "Error"), ("concurrent.futures.process", "BrokenProcessPool"),
             ("zipfile", "BadZipFile"), ("xml.etree.ElementTree", "ParseError"),
             ("json", "JSONDecodeError"), ("builtins", "UnicodeError"),
             ("builtins", "EOFError"))
#: Optional packages a command may need -> how to get them. A ModuleNotFoundError for one
#: of these is the user's missing install, reported in one line; any other missing module
#: is a bug and keeps its traceback.
OPTIONAL_PACKAGES = {
    "matplotlib": "pip install matplotlib (figures: --plot, reproduce)",
    "dask": "pip install 'nanoindent_ase[dask]' (--scheduler)",
    "distributed": "pip install 'nanoindent_ase[dask]' (--scheduler)",
    "xlrd": "pip install 'nanoindent_ase[xls]' (legacy .xls files)",
    "pyfftw": "pip install pyfftw (the FFTW backend)",
    "tqdm": "pip install tqdm (progress bars)",
}
# Attributes of the parsed arguments that name input files or databases.
_INPUT_OPTIONS = ("file", "input", "files", "sources", "db", "material", "calibration")


def _classes(pairs) -> tuple[type, ...]:
    found = []
    for module_name, name in pairs:
        module = sys.modules.get(module_name)
        cls = getattr(module, name, None) if module is not None else None
        if isinstance(cls, type):
            found.append(cls)
    return tuple(found)


def _raised_in_numerics(error: BaseException) -> bool:
    """A TypeError raised by numpy or scipy (a bad value that reached them).

    Either its class is numpy's or scipy's (numpy's ufunc errors, raised in C) or the
    innermost frame of its traceback is in their code; a TypeError of our own code is a
    bug and keeps its traceback.
    """
    if type(error).__module__.split(".")[0] in ("numpy", "scipy"):
        return True
    tb = error.__traceback__
    last = None
    while tb is not None:
        last = tb
        tb = tb.tb_next
    if last is None:
        return False
    parts = Path(last.tb_frame.f_code.co_filename).parts
    return "numpy" in parts or "scipy" in parts


def _missing_optional(error: BaseException) -> str | None:
    if isinstance(error, ModuleNotFoundError) and error.name:
        return OPTIONAL_PACKAGES.get(error.name.split(".")[0])
    return None


def is_expected(error: BaseException) -> bool:
    """Whether ``error`` is a user-caused failure to report in one line."""
    if _missing_optional(error) is not None:
        return True
    if isinstance(error, (OSError, ValueError, KeyError, EOFError, MemoryError,
                          KeyboardInterrupt)):
        return True
    if isinstance(error, TypeError):
        return _raised_in_numerics(error)
    return isinstance(error, _classes(_BY_MODULE))


def _input_paths(args: Any) -> list[str]:
    paths = []
    for option in _INPUT_OPTIONS:
        values = getattr(args, option, None)
        for value in values if isinstance(values, (list, tuple)) else [values]:
            if isinstance(value, (str, os.PathLike)) and os.path.exists(value):
                paths.append(os.fspath(value))
    return paths


def _message(error: BaseException) -> str:
    if isinstance(error, KeyboardInterrupt):
        return "interrupted"
    hint = _missing_optional(error)
    if hint is not None:
        return f"this needs the optional package {error.name}: {hint}"  # type: ignore[attr-defined]
    if isinstance(error, MemoryError):
        return "out of memory; use a smaller grid, fewer points or fewer workers"
    if isinstance(error, OSError) and error.filename is not None:
        text = f"{error.strerror or type(error).__name__}: {error.filename}"
        if error.filename2 is not None:
            text += f" -> {error.filename2}"
        return text
    if isinstance(error, KeyError) and error.args:
        return str(error.args[0])
    text = str(error) or type(error).__name__
    name = type(error).__name__
    if isinstance(error, _classes(_BY_MODULE)) and name not in text:
        text = f"{name}: {text}"
    elif isinstance(error, (UnicodeError, EOFError, TypeError)):
        text = f"{name}: {text}"
    return text


def one_line(command: str, error: BaseException, args: Any = None) -> str:
    """The one-line message for ``error`` raised by ``nanoindent COMMAND``."""
    text = _message(error)
    if isinstance(error, _classes(_NAMELESS)) and args is not None:
        missing = [p for p in _input_paths(args) if p not in text]
        if missing:
            text += f" (input: {', '.join(missing)})"
    text = " ".join(text.split())  # one line, whatever the message held
    return f"nanoindent {command}: error: {text}"
