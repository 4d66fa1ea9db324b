"""The CLI's explicit command list, the rule for commands still being written, --debug."""

import sys

import pytest

from nanoindent_ase.cli import app, build_parser, main
from nanoindent_ase.cli.output import emit
from nanoindent_ase.commands.solve import TIP_HELP


def _commands(parser):
    sub = next(a for a in parser._actions if a.dest == "command")
    return list(sub.choices)


def test_every_listed_command_is_registered_in_order():
    assert app.COMMANDS == ("solve", "table1", "curve", "modulus", "fit", "op", "calibrate",
                            "screen", "build-table", "reproduce")
    assert _commands(build_parser()) == list(app.COMMANDS)
    assert [name for name, _ in app.command_modules()] == list(app.COMMANDS)


def test_a_broken_command_module_is_an_import_error_not_a_missing_command(monkeypatch):
    import nanoindent_ase.commands as commands

    monkeypatch.setitem(sys.modules, "nanoindent_ase.commands.op", None)  # import fails
    monkeypatch.delattr(commands, "op", raising=False)
    with pytest.raises(ImportError):
        build_parser()


def test_a_register_that_adds_the_wrong_command_is_an_error(monkeypatch):
    class Wrong:
        __name__ = "wrong"

        @staticmethod
        def register(subparsers):
            subparsers.add_parser("something-else")

    monkeypatch.setattr(app, "command_modules", lambda: (("solve", Wrong),))
    with pytest.raises(RuntimeError, match="did not add the command 'solve'"):
        build_parser()


def test_tip_help_names_every_tip():
    from nanoindent_ase.tips import TIP_NAMES

    for name in TIP_NAMES:
        assert name in TIP_HELP, name


def test_help_exits_zero(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for name in ("solve", "curve", "reproduce", "--debug"):
        assert name in out
    assert main(["curve", "--help"]) == 0
    assert "--n-points" in capsys.readouterr().out


def test_debug_shows_the_traceback(capsys):
    argv = ["solve", "--poisson", "0.3", "--tip", "spoon"]
    assert main(argv) == 2
    assert "unknown tip" in capsys.readouterr().err
    for debug in (["--debug", *argv], [*argv, "--debug"]):
        with pytest.raises(ValueError, match="unknown tip"):
            main(debug)


def test_unexpected_errors_keep_their_traceback(monkeypatch):
    from nanoindent_ase.commands import modulus

    def bug(args):
        raise AttributeError("a bug, not a user error")

    monkeypatch.setattr(modulus, "run", bug)
    with pytest.raises(AttributeError, match="a bug"):
        main(["modulus", "--material", "LiF"])


def test_emit(capsys):
    import numpy as np

    from nanoindent_ase import cli

    assert not hasattr(cli, "_emit")  # command modules use cli.output.emit
    emit({"a": np.float64(1.5), "b": np.array([1, 2]), "c": float("nan"), "d": (np.True_,)},
         True)
    assert capsys.readouterr().out.strip() == '{"a": 1.5, "b": [1, 2], "c": null, "d": [true]}'
    emit({"x": 1}, False, "text")
    assert capsys.readouterr().out == "text\n"


def test_building_the_parser_loads_no_heavy_package():
    """``nanoindent --help`` stays fast: command modules import the API inside ``func``."""
    import subprocess

    code = ("import sys\n"
            "from nanoindent_ase.cli import build_parser\n"
            "build_parser().format_help()\n"
            "heavy = [m for m in ('scipy', 'ase', 'pymatgen', 'matplotlib', 'pandas')\n"
            "         if m in sys.modules]\n"
            "assert not heavy, heavy\n")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_console_script():
    import shutil
    import subprocess

    script = shutil.which("nanoindent")
    if script is None:
        pytest.skip("the nanoindent console script is not installed")
    done = subprocess.run([script, "modulus", "--material", "Unobtainium"],
                          capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stderr.startswith("nanoindent modulus: error: ")
    assert len(done.stderr.strip().splitlines()) == 1
