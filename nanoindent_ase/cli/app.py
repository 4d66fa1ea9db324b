"""The ``nanoindent`` parser, its explicit list of commands, and ``main``.

Every command lives in a module of :mod:`nanoindent_ase.commands` with
``register(subparsers)``, which adds one subcommand and sets ``func``. The modules are
imported explicitly (a missing or broken one is an import error, never skipped) and
registered in the order of :data:`COMMANDS`. Command modules import their heavy
dependencies inside ``func``, so building the parser (and ``nanoindent --help``) loads
neither scipy, ase, pymatgen nor matplotlib.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from types import ModuleType

from .errors import EXIT_ERROR, EXIT_INTERRUPTED, is_expected, one_line

__all__ = ["COMMANDS", "build_parser", "main", "command_modules", "run"]

#: The commands in the order of ``nanoindent --help``; module names use underscores.
COMMANDS = ("solve", "table1", "curve", "modulus", "fit", "op", "calibrate", "screen",
            "build-table", "reproduce")


class _Parser(argparse.ArgumentParser):
    """argparse with one-line usage errors (``nanoindent CMD: error: ... (see --help)``)."""

    def error(self, message: str):  # type: ignore[override]
        # "argument --poisson: --poisson must be ..." says the name twice.
        head, sep, rest = message.partition(": ")
        if sep and head.startswith("argument ") and rest.startswith(head[len("argument "):]):
            message = rest
        self.exit(EXIT_ERROR, f"{self.prog}: error: {' '.join(message.split())} "
                              f"(see {self.prog} --help)\n")


def command_modules() -> tuple[tuple[str, ModuleType], ...]:
    """``(command, module)`` for every command, in :data:`COMMANDS` order."""
    from ..commands import (
        build_table,
        calibrate,
        curve,
        fit,
        modulus,
        op,
        reproduce,
        screen,
        solve,
        table1,
    )

    modules: dict[str, ModuleType] = {
        "solve": solve, "table1": table1, "curve": curve, "modulus": modulus, "fit": fit,
        "op": op, "calibrate": calibrate, "screen": screen, "build-table": build_table,
        "reproduce": reproduce,
    }
    return tuple((name, modules[name]) for name in COMMANDS)


def build_parser() -> argparse.ArgumentParser:
    """The ``nanoindent`` argument parser with every available command registered."""
    parser = _Parser(
        prog="nanoindent",
        description="Elastic nanoindentation with tangential surface displacements (BEM).",
        epilog="Every command takes --json (one JSON value on stdout) and --debug (show the "
               "traceback of an error).",
    )
    parser.add_argument("--debug", action="store_true",
                        help="show the full traceback of an error")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, module in command_modules():
        before = set(sub.choices)
        module.register(sub)
        added = set(sub.choices) - before
        if name not in added:
            raise RuntimeError(f"{module.__name__}.register did not add the command {name!r}")
    for command in sub.choices.values():
        # --debug after the command as well; SUPPRESS keeps the top-level value otherwise.
        if not any("--debug" in action.option_strings for action in command._actions):
            command.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                                 help="show the full traceback of an error")
    return parser


def run(args: argparse.Namespace) -> int:
    """Run the parsed command behind the error boundary; the exit code."""
    try:
        with warnings.catch_warnings():
            if getattr(args, "json", False):
                # stdout stays pure JSON; warnings go to stderr.
                warnings.simplefilter("default")
            args.func(args)
    except BaseException as error:  # noqa: B036 -- the one boundary, re-raises the rest
        if getattr(args, "debug", False) or not is_expected(error):
            raise
        print(one_line(args.command, error, args), file=sys.stderr)
        return EXIT_INTERRUPTED if isinstance(error, KeyboardInterrupt) else EXIT_ERROR
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``nanoindent`` console script; returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:  # --help (0) or a usage error (2), already printed
        code = stop.code
        return code if isinstance(code, int) else (0 if code is None else EXIT_ERROR)
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
