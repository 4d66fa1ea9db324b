"""The ``nanoindent`` command line: a thin layer over the Python API.

Every command prints a human-readable summary, or one JSON value with ``--json``. An
expected failure (bad value, bad file or path, database, convergence) ends the program
with one line naming the value or path and exit code 2; ``--debug`` shows the traceback.

- :mod:`nanoindent_ase.cli.app`: the parser, the explicit command list, ``main``;
- :mod:`nanoindent_ase.cli.output`: ``emit``, ``jsonable``, ``check_output_path``,
  ``atomic_output`` for command modules;
- :mod:`nanoindent_ase.cli.options`: argument types checked by the validation module;
- :mod:`nanoindent_ase.cli.errors`: the error boundary.
"""

from __future__ import annotations

from .app import COMMANDS, build_parser, main

__all__ = ["main", "build_parser", "COMMANDS"]
