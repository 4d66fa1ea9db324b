"""The CLI under hostile input: bad values, bad files made on the fly, bad output paths.

Every case must end with one line on stderr that names the value or path, exit code 2,
no traceback, and nothing written half (no output file, no temporary file left).
"""

import os
import sqlite3
import zipfile
from argparse import Namespace
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import pytest
from one_line_errors import cli_fails_in_one_line

from nanoindent_ase.cli import main
from nanoindent_ase.cli.errors import is_expected, one_line

ROOT = Path(__file__).resolve().parents[1]
WORKBOOK = ROOT / "data" / "tungsten" / "Tungsten_TipRadius.xlsx"
CURVE = ["curve", "--material", "LiF-paper", "--bluntness-nm", "31.7", "--max-depth-nm", "30",
         "--n-points", "5"]
SOLVE = ["solve", "--poisson", "0.3", "--grid", "paper"]


_fails = cli_fails_in_one_line


def _no_leftovers(folder: Path):
    assert not [p for p in folder.rglob("*") if p.name.endswith(".part")]


# -- bad values: refused with the option's name, before any work -------------------------

@pytest.mark.parametrize("argv, fragments", [
    ([*SOLVE[:1], "--poisson", "abc"], ["--poisson must be a number", "'abc'"]),
    ([*SOLVE[:1], "--poisson", "nan"], ["--poisson must be a number"]),
    ([*SOLVE[:1], "--poisson", "1_0"], ["--poisson must be a number", "1_0"]),
    ([*SOLVE[:1], "--poisson", "0.7"], ["--poisson", "0.7"]),
    ([*SOLVE, "--tol", "0"], ["--tol must be a relative tolerance", "0"]),
    ([*SOLVE, "--tol", "1e-3x"], ["--tol must be a number"]),
    (["solve", "--poisson", "0.3", "--grid", "4096"], ["--grid = 4096", "cap of 1024", "GB"]),
    (["solve", "--poisson", "0.3", "--grid", "2.5"], ["--grid must be a whole number"]),
    (["solve", "--poisson", "0.3", "--grid", "huge"], ["--grid must be a number", "huge"]),
    (["solve", "--poisson", "0.3", "--h-over-d", "inf"], ["--h-over-d must be a number"]),
    ([*CURVE, "--n-points", "100000000"], ["--n-points must be at most 10000000"]),
    ([*CURVE, "--n-points", "2.5"], ["--n-points must be a whole number"]),
    ([*CURVE, "--max-depth-nm", "-5"], ["--max-depth-nm", "-5"]),
    ([*CURVE, "--max-depth-nm", "3e-8"], ["--max-depth-nm", "looks like metres"]),
    ([*CURVE, "--normal", "a", "b", "c"], ["--normal must be a number", "'a'"]),
    ([*CURVE, "--normal", "0", "0", "0"], ["--normal", "non-zero"]),
    ([*CURVE, "--method", "fast"], ["--method", "invalid choice"]),
    (["table1", "--h-over-d", "0", "--grid", "16"], ["--h-over-d must be positive"]),
    (["curve", "--material", "LiF"], ["--max-depth-nm"]),
    (["frobnicate"], ["invalid choice", "frobnicate"]),
])
def test_bad_values(capsys, argv, fragments):
    _fails(capsys, argv, *fragments)


def test_the_point_cap_is_met_before_any_work(capsys, monkeypatch):
    import nanoindent_ase.indentation as indentation

    def never(*args, **kwargs):
        raise AssertionError("the curve must not be computed")

    monkeypatch.setattr(indentation, "load_curve", never)
    _fails(capsys, [*CURVE, "--n-points", "100000000"], "at most")


# -- bad files made on the fly -------------------------------------------------------------

def _garbage(path: Path, size: int = 4096) -> Path:
    path.write_bytes(os.urandom(size))
    return path


@pytest.fixture
def bad_files(tmp_path):
    files = {
        "garbage.json": _garbage(tmp_path / "garbage.json"),
        "truncated.json": tmp_path / "truncated.json",
        "empty.json": tmp_path / "empty.json",
        "folder.json": tmp_path / "folder.json",
        "latin1.json": tmp_path / "latin1.json",
    }
    files["truncated.json"].write_text('{"material_id": "mp-1", "elastic_tensor": {"raw": [[1')
    files["empty.json"].write_text("")
    files["folder.json"].mkdir()
    files["latin1.json"].write_bytes('{"formula_pretty": "Caf\xe9"}'.encode("latin-1"))
    return files


@pytest.mark.parametrize("name", ["garbage.json", "truncated.json", "empty.json",
                                  "folder.json", "latin1.json"])
def test_bad_material_files(capsys, bad_files, name):
    path = bad_files[name]
    _fails(capsys, ["modulus", "--material", path], path.name)


def test_missing_material_file(capsys, tmp_path):
    _fails(capsys, ["modulus", "--material", tmp_path / "nothing.json"], "nothing.json")


def _truncated_workbook(path: Path) -> Path:
    path.write_bytes(WORKBOOK.read_bytes()[:5000])
    return path


@pytest.mark.parametrize("make", [
    lambda d: _garbage(d / "garbage.xlsx"),
    lambda d: _truncated_workbook(d / "truncated.xlsx"),
    lambda d: _garbage(d / "garbage.txt"),
    lambda d: (d / "empty.csv").write_text("") and d / "empty.csv" or d / "empty.csv",
    lambda d: (d / "adir.xlsx").mkdir() or d / "adir.xlsx",
    lambda d: d / "missing.xlsx",
], ids=["garbage-xlsx", "truncated-xlsx", "garbage-txt", "empty-csv", "folder", "missing"])
def test_bad_instrument_files(capsys, tmp_path, make):
    path = make(tmp_path)
    _fails(capsys, ["fit", path, "--material", "W"], path.name)


def test_a_zip_that_is_no_workbook(capsys, tmp_path):
    path = tmp_path / "not_a_workbook.xlsx"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("hello.txt", "no sheets here")
    _fails(capsys, ["fit", path, "--material", "W"], path.name)


# -- bad output paths: refused before the work, nothing written half ----------------------

def test_csv_under_a_file_is_refused(capsys, tmp_path):
    blocker = tmp_path / "blocker"
    blocker.write_text("x")
    _fails(capsys, [*CURVE, "--csv", blocker / "out.csv"], "--csv", blocker / "out.csv",
           f"{blocker} is a file, not a folder")
    assert blocker.read_text() == "x"


def test_csv_that_is_a_folder_is_refused(capsys, tmp_path):
    _fails(capsys, [*CURVE, "--csv", tmp_path], "--csv", "is a folder")


def test_bad_plot_format_is_refused_before_the_csv_is_written(capsys, tmp_path):
    csv = tmp_path / "c.csv"
    _fails(capsys, [*CURVE, "--csv", csv, "--plot", tmp_path / "c.xyz"], "--plot",
           "unknown figure format")
    assert not csv.exists()


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0,
                    reason="root writes into read-only folders")
def test_read_only_folder_is_refused(capsys, tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        _fails(capsys, [*CURVE, "--csv", folder / "c.csv"], "--csv", "ro")
    finally:
        folder.chmod(0o755)


def test_missing_folders_are_created(capsys, tmp_path):
    csv, png = tmp_path / "a" / "b" / "c.csv", tmp_path / "d" / "e.png"
    assert main([*map(str, CURVE), "--csv", str(csv), "--plot", str(png)]) == 0
    assert csv.is_file() and png.stat().st_size > 1000
    _no_leftovers(tmp_path)


def test_a_failed_csv_write_leaves_nothing(capsys, tmp_path, monkeypatch):
    from nanoindent_ase.model import LoadCurve

    def disk_full(self, path):
        Path(path).write_text("depth_nm,load_")
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setattr(LoadCurve, "to_csv", disk_full)
    target = tmp_path / "c.csv"
    _fails(capsys, [*CURVE, "--csv", target], "No space left on device", target)
    assert not target.exists()
    _no_leftovers(tmp_path)


def test_a_failed_figure_leaves_nothing_and_keeps_the_old_file(capsys, tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    target = tmp_path / "c.png"
    target.write_bytes(b"old figure")

    def broken(self, fname, **kwargs):
        Path(fname).write_bytes(b"\x89PNG half")
        raise OSError(5, "Input/output error", str(fname))

    monkeypatch.setattr(Figure, "savefig", broken)
    _fails(capsys, [*CURVE, "--plot", target], "Input/output error", target)
    assert target.read_bytes() == b"old figure"
    _no_leftovers(tmp_path)


def test_screen_refuses_bad_inputs_and_outputs_before_the_work(capsys, tmp_path):
    garbage = _garbage(tmp_path / "garbage.db")
    _fails(capsys, ["screen", "all", "--db", garbage, "--workers", "0"], "garbage.db")
    _fails(capsys, ["screen", tmp_path / "missing.json", "--db", tmp_path / "s.db"],
           "missing.json")
    blocker = tmp_path / "blocker"
    blocker.write_text("x")
    _fails(capsys, ["screen", "all", "--db", tmp_path / "s.db", "--csv", blocker / "x.csv"],
           "--csv", "is a file, not a folder")
    assert not (tmp_path / "s.db").exists()  # refused before the database was made


# -- the boundary itself: every expected kind of error, one line with its context ---------

def test_boundary_messages_name_the_input(tmp_path):
    db = tmp_path / "screen.db"
    db.write_bytes(b"not a database")
    args = Namespace(db=str(db), input="all")
    cases = [
        (sqlite3.DatabaseError("file is not a database"), "screen.db"),
        (sqlite3.OperationalError("database is locked"), "database is locked"),
        (BrokenProcessPool("A process in the process pool was terminated abruptly"),
         "screen.db"),
        (UnicodeDecodeError("utf-8", b"\xff", 0, 1, "invalid start byte"), "screen.db"),
        (PermissionError(13, "Permission denied", "/root/x.csv"), "Permission denied: /root/x.csv"),
        (IsADirectoryError(21, "Is a directory", "out"), "Is a directory: out"),
        (KeyError("unknown material 'X'"), "unknown material 'X'"),
        (ValueError("two\nlines"), "two lines"),
        (MemoryError(), "out of memory"),
    ]
    for error, fragment in cases:
        assert is_expected(error), error
        line = one_line("screen", error, args)
        assert line.startswith("nanoindent screen: error: ") and "\n" not in line
        assert fragment in line, (fragment, line)


def test_missing_optional_package_is_one_line_other_imports_are_bugs(capsys, monkeypatch):
    from nanoindent_ase.commands import solve

    missing = ModuleNotFoundError("No module named 'matplotlib'", name="matplotlib")
    assert is_expected(missing)
    assert "pip install matplotlib" in one_line("curve", missing)
    assert not is_expected(ModuleNotFoundError("No module named 'nanoindent_ase.oops'",
                                               name="nanoindent_ase.oops"))

    def needs_dask(args):
        raise ModuleNotFoundError("No module named 'dask'", name="dask")

    monkeypatch.setattr(solve, "run", needs_dask)
    _fails(capsys, SOLVE, "optional package dask", "nanoindent_ase[dask]")


def test_boundary_type_errors():
    import numpy as np

    try:
        np.add(np.array(["a"]), 1)
    except TypeError as error:
        assert is_expected(error)
    try:
        raise TypeError("our own bug")
    except TypeError as error:
        assert not is_expected(error)
    assert not is_expected(AttributeError("bug"))
    assert not is_expected(ZeroDivisionError())


def test_convergence_error_is_one_line(capsys, monkeypatch):
    from nanoindent_ase.bem import ConvergenceError
    from nanoindent_ase.commands import solve

    def diverge(args):
        raise ConvergenceError("Newton did not converge in 50 iterations on 128 x 128 cells")

    monkeypatch.setattr(solve, "run", diverge)
    _fails(capsys, SOLVE, "Newton did not converge")


def test_interrupt_exits_130(capsys, monkeypatch):
    from nanoindent_ase.commands import solve

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(solve, "run", interrupted)
    assert main(SOLVE) == 130
    assert capsys.readouterr().err.strip() == "nanoindent solve: error: interrupted"


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc")
def test_an_output_folder_that_cannot_be_created_is_named_once():
    # /proc refuses new folders even to root (a read-only folder would not stop root).
    from nanoindent_ase.cli.output import check_output_path

    with pytest.raises(OSError) as caught:
        check_output_path("/proc/nanoindent_no_such/sub/curve.csv", "--csv")
    text = one_line("curve", caught.value)
    assert "\n" not in text and "--csv" in text
    assert text.count("/proc/nanoindent_no_such") == 1
