"""Hostile inputs on the surfaces of the speed round: read_curves(tests=...), screening's SQL
row writer, ``nanoindent reproduce``'s flags and the profile-interval end search.

Every bad input gets one clear line naming the value or the path; batch work records each
failure and goes on, with nothing lost or written twice.
"""

from __future__ import annotations

import math
import os
import sqlite3
import subprocess
import warnings
from contextlib import contextmanager
from pathlib import Path

import ase.db
import numpy as np
import pytest
from ase import Atoms
from ase.build import bulk
from one_line_errors import cli_fails_in_one_line, raises_one_line

from nanoindent_ase.fitting import fit_bluntness, fit_modulus, uncertainty
from nanoindent_ase.indentation import load_curve
from nanoindent_ase.io import read_curves
from nanoindent_ase.io.curves import CurveReadError
from nanoindent_ase.screening import ScreenStore, screen

ROOT = Path(__file__).resolve().parents[1]
TUNGSTEN = ROOT / "data" / "tungsten" / "Tungsten_TipRadius.xlsx"
INSTRUMENTS = ROOT.parent / "shared" / "data" / "instruments"
FISCHERSCOPE = INSTRUMENTS / "fischerscope" / "FS1.txt"
MICROMATERIALS = INSTRUMENTS / "micromaterials" / "multipleIndentations.zip"
HYSITRON = INSTRUMENTS / "hysitron" / "experiment_c.hld"


def _quiet(call):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return call()


def _names(curves):
    return [curve.name for curve in curves]


# ---------------------------------------------------------------- read_curves(tests=...)
def test_tests_as_generator_set_tuple_and_dict_keys_select_the_same_curve():
    for tests in ((name for name in ["Test 3"]), {"Test 3"}, ("Test 3",), {"Test 3": 1}):
        assert _names(read_curves(TUNGSTEN, tests=tests)) == ["Test 3"]


@pytest.mark.parametrize("tests", ["test 3", "TEST 3", "  Test 3\t", ["Test 3", "test 3"],
                                   "Test 3\u00a0"])
@pytest.mark.parametrize("errors", ["collect", "raise"])
def test_case_surrounding_whitespace_and_duplicates_give_the_test_once(tests, errors):
    result = read_curves(TUNGSTEN, tests=tests, errors=errors)
    curves = result[0] if errors == "collect" else result
    assert _names(curves) == ["Test 3"]
    if errors == "collect":
        assert result[1] == []


@pytest.mark.parametrize("tests, fragment", [
    (b"Test 1", "b'Test 1'"), ([b"Test 1"], "b'Test 1'"), ([], "[]"), (5, "5"),
    (["Test 1", None], "None"), ("   ", "'   '"),
])
def test_tests_that_are_no_names_are_refused_naming_the_value(tests, fragment):
    raises_one_line(lambda: read_curves(TUNGSTEN, tests=tests), fragment)


@pytest.mark.parametrize("name", ["Tëst ①", "Test\u00a0 1", "Test 01", "Test 15"])
@pytest.mark.parametrize("errors", ["collect", "raise", "warn"])
def test_a_name_the_file_lacks_is_one_line_naming_it_and_the_names_held(name, errors):
    message = raises_one_line(lambda: read_curves(TUNGSTEN, tests=name, errors=errors),
                              repr(name))
    assert "'Test 1', 'Test 2'" in message and str(TUNGSTEN) in message


@pytest.mark.skipif(not INSTRUMENTS.is_dir(), reason="shared instrument files not present")
@pytest.mark.parametrize("path", [FISCHERSCOPE, MICROMATERIALS, HYSITRON])
def test_every_kind_of_file_selects_by_name_in_any_case(path):
    first = _quiet(lambda: read_curves(path))[0].name
    chosen = _quiet(lambda: read_curves(path, tests=[first.upper(), f" {first} "]))
    assert _names(chosen) == [first]
    raises_one_line(lambda: read_curves(path, tests="no such test"), "'no such test'")


def _broken_workbook(tmp_path):
    """The tungsten workbook with one data cell of Test 2 (sheet9.xml) turned into text."""
    import re
    import zipfile

    member = "xl/worksheets/sheet9.xml"
    with zipfile.ZipFile(TUNGSTEN) as book:
        assert re.search(r'<sheet name="Test 2"[^>]*r:id="rId9"',
                         book.read("xl/workbook.xml").decode())
        parts = {info: book.read(info.filename) for info in book.infolist()}
    path = tmp_path / "broken.xlsx"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as out:
        for info, data in parts.items():
            if info.filename == member:
                text, n = re.subn(r'<c r="C10" s="0"><v>[^<]*</v></c>',
                                  '<c r="C10" s="0" t="inlineStr"><is><t>garbage</t></is></c>',
                                  data.decode("utf-8-sig"))
                assert n == 1
                data = text.encode()
            out.writestr(info, data)
    return path


@pytest.fixture(scope="module")
def broken_workbook(tmp_path_factory):
    return _broken_workbook(tmp_path_factory.mktemp("broken"))


def test_a_broken_test_is_recorded_and_the_others_read(broken_workbook):
    curves, failures = _quiet(lambda: read_curves(broken_workbook, tests=["Test 1", "Test 2",
                                                                          "Test 3"],
                                                  errors="collect"))
    assert _names(curves) == ["Test 1", "Test 3"]
    assert len(failures) == 1 and "Test 2" in failures[0].source
    # not asked for: not read, so not a failure either
    curves, failures = read_curves(broken_workbook, tests="Test 1", errors="collect")
    assert _names(curves) == ["Test 1"] and failures == []
    raises_one_line(lambda: read_curves(broken_workbook, tests=["Test 1", "Test 2"],
                                        errors="raise"), "Test 2", CurveReadError)
    # the one test asked for is broken: one line naming the file, warn or collect
    raises_one_line(lambda: read_curves(broken_workbook, tests="Test 2"), "broken.xlsx",
                    CurveReadError)
    curves, failures = _quiet(lambda: read_curves(broken_workbook, tests="Test 2",
                                                  errors="collect"))
    assert curves == [] and len(failures) == 1


@pytest.mark.parametrize("fraction", [0.5, 0.999])
@pytest.mark.parametrize("errors", ["collect", "raise"])
def test_a_truncated_workbook_is_one_line_naming_it(tmp_path, fraction, errors):
    data = TUNGSTEN.read_bytes()
    path = tmp_path / "cut.xlsx"
    path.write_bytes(data[:int(len(data) * fraction)])
    raises_one_line(lambda: read_curves(path, tests="Test 1", errors=errors), str(path),
                    CurveReadError)


@pytest.mark.skipif(not INSTRUMENTS.is_dir(), reason="shared instrument files not present")
def test_a_truncated_hld_is_one_line_naming_it(tmp_path):
    data = HYSITRON.read_bytes()
    path = tmp_path / "cut.hld"
    path.write_bytes(data[:len(data) // 2])
    raises_one_line(lambda: read_curves(path, tests="cut", errors="collect"), "truncated",
                    CurveReadError)


# ---------------------------------------------------------------- screening rows
D, DEPTHS = 20.0, (10.0, 20.0)
SCREEN = dict(bluntness_nm=D, depth_nm=DEPTHS, progress=False)


def _rows_of(path):
    db = ase.db.connect(str(path))
    return {row.screen_key: row for row in db.select()}, db.count()


def _hostile_rows(start=0, n=6):
    values = [float("nan"), float("inf"), np.float32(1.5), np.int64(7), np.bool_(True), False,
              "é" * 20000, "Wolfram ① 钨", np.str_("abc"), 2 ** 70, np.uint8(200)]
    rows = []
    for i in range(start, start + n):
        kv = {"screen_key": f"k{i}", "status": "ok", "x": values[i % len(values)],
              "y": values[(i + 3) % len(values)]}
        data = {"a": np.array([np.nan, np.inf, i]), "s": "ü" * 50}
        rows.append((kv["screen_key"], None, kv, data, "ok"))
    return rows


def _kv(row):
    # NaN != NaN: compare the reprs
    return {k: repr(v) for k, v in row.key_value_pairs.items()}


def test_hostile_values_stored_as_ase_db_write_stores_them(tmp_path):
    rows = _hostile_rows(n=22)
    store = ScreenStore(tmp_path / "s.db").open()
    assert store.write(rows) == [True] * 22
    ref = ase.db.connect(str(tmp_path / "ref.db"))
    for _, _, kv, data, _ in rows:
        ref.write(Atoms(), key_value_pairs=kv, data=data)
    got, n = _rows_of(tmp_path / "s.db")
    want, n_ref = _rows_of(tmp_path / "ref.db")
    assert n == n_ref == 22
    for key, row in want.items():
        assert _kv(got[key]) == _kv(row)
        assert repr(got[key].data["a"].tolist()) == repr(row.data["a"].tolist())
    # the key tables: a query on each kind of value finds the same rows
    for query in ("x>1", "y=abc", "x=False"):
        assert sorted(r.screen_key for r in ase.db.connect(str(tmp_path / "s.db"))
                      .select(query)) == sorted(r.screen_key for r in ref.select(query))


@pytest.mark.parametrize("kv, data, fragment", [
    ({"x": None}, {}, "Bad value for 'x'"),
    ({"x": "1.5"}, {}, "1.5"),
    ({"bad key": 1.0}, {}, "bad key"),
    ({"id": 3}, {}, "id"),
    ({"clé": 1.0}, {}, "clé"),
    ({"x": 1j}, {}, "1j"),
    ({"x": 1.0}, {"a": object()}, "object"),
])
def test_an_unstorable_row_is_one_line_naming_the_row_and_nothing_is_half_written(
        tmp_path, kv, data, fragment):
    store = ScreenStore(tmp_path / "s.db").open()
    good = [(f"g{i}", None, {"screen_key": f"g{i}", "x": float(i)}, {}, "ok") for i in range(6)]
    assert store.write(good[:1]) == [True]  # the SQL writer's template row
    bad = good[1:3] + [("bad", None, dict(kv, screen_key="bad"), data, "ok")] + good[3:]
    message = raises_one_line(lambda: store.write(bad), fragment)
    assert "'bad'" in message and str(tmp_path / "s.db") in message
    # the batch was rolled back whole; its good rows are written by the next call, once
    assert store.write(good) == [False] + [True] * 5
    rows, n = _rows_of(tmp_path / "s.db")
    assert n == 6 and sorted(rows) == [f"g{i}" for i in range(6)]
    con = sqlite3.connect(str(tmp_path / "s.db"))
    try:
        assert con.execute("SELECT COUNT(*) FROM number_key_values").fetchone()[0] == 6
        assert con.execute("SELECT COUNT(*) FROM nanoindent_screen_keys").fetchone()[0] == 6
    finally:
        con.close()


def test_screen_into_a_database_written_by_plain_ase_db_with_atoms(tmp_path):
    path = tmp_path / "old.db"
    old = ase.db.connect(str(path))
    old.write(bulk("Cu"), foo=1.0)
    old.write(Atoms("H2", positions=[[0, 0, 0], [0, 0, 0.7]]), note="hydrogen")
    summary = screen(["Cu", "W", "Unobtainium"], db=path, **SCREEN)
    assert (summary.n_done, summary.n_failed) == (2, 1)
    again = screen(["Cu", "W", "Unobtainium"], db=path, **SCREEN)
    assert (again.n_done, again.n_skipped, again.n_failed) == (0, 2, 1)
    db = ase.db.connect(str(path))
    assert db.count() == 5 and db.get(foo=1.0).natoms == 1 and db.get(note="hydrogen")
    assert sorted(r.name for r in db.select("screen_key")) == ["Cu", "Unobtainium", "W"]


def test_hostile_item_names_become_failure_rows_with_their_names(tmp_path):
    names = ["nan", "x" * 5000, "١٢", "Wolfram ①", "True", "1.5", "a\x00b"]
    summary = screen(["Cu", *names], db=tmp_path / "h.db", **SCREEN)
    assert (summary.n_done, summary.n_failed) == (1, len(names))
    rows, n = _rows_of(tmp_path / "h.db")
    assert n == 1 + len(names)
    stored = sorted(row.name.lstrip("'") for row in rows.values() if row.status == "failed")
    assert stored == sorted(names)


@pytest.mark.parametrize("where, error, fragment", [
    ("folder", ValueError, "is a folder"),
    ("missing parent", FileNotFoundError, "does not exist"),
    ("text file", ValueError, "is not an SQLite ase.db"),
    ("corrupt", ValueError, "is not an SQLite ase.db"),
])
def test_bad_database_paths_are_one_line_naming_the_path(tmp_path, where, error, fragment):
    path = {"folder": tmp_path, "missing parent": tmp_path / "nope" / "s.db",
            "text file": tmp_path / "t.db", "corrupt": tmp_path / "c.db"}[where]
    if where == "text file":
        path.write_text("hello")
    if where == "corrupt":
        path.write_bytes(b"SQLite format 3\x00" + b"\xff" * 2000)
    message = raises_one_line(lambda: screen(["W"], db=path, **SCREEN), str(path), error)
    assert fragment in message


@contextmanager
def _read_only(path):
    """``path`` (a file or a folder) unwritable: no write bits, and for root (whom modes do
    not stop) immutable."""
    writable = 0o755 if path.is_dir() else 0o644
    path.chmod(writable & 0o555)
    immutable = hasattr(os, "geteuid") and os.geteuid() == 0
    if immutable:
        done = subprocess.run(["chattr", "+i", str(path)], capture_output=True, check=False)
        if done.returncode != 0:
            path.chmod(writable)
            pytest.skip("root, and chattr +i is not available here")
    try:
        yield path
    finally:
        if immutable:
            subprocess.run(["chattr", "-i", str(path)], check=False)
        path.chmod(writable)


def test_a_read_only_database_is_one_line_naming_it_before_any_work(tmp_path):
    # SQLite opens an unwritable file read-only without a word; the first INSERT then
    # failed as a bare sqlite3.OperationalError naming no file.
    path = tmp_path / "ro.db"
    screen(["Cu"], db=path, **SCREEN)
    with _read_only(path):
        message = raises_one_line(lambda: screen(["W"], db=path, **SCREEN), str(path),
                                  OSError)
        assert "cannot write" in message
        # reading it still works
        from nanoindent_ase.screening import to_csv

        to_csv(path, tmp_path / "out.csv")
        assert (tmp_path / "out.csv").read_text().count("\n") == 2
    assert _rows_of(path)[1] == 1


def test_a_database_in_a_read_only_folder_is_one_line_naming_it(tmp_path):
    # the rollback journal cannot be created next to the file: SQLite's own message, which
    # names no file, came at the first INSERT
    folder = tmp_path / "locked"
    folder.mkdir()
    screen(["Cu"], db=folder / "s.db", **SCREEN)
    with _read_only(folder):
        for path in (folder / "s.db", folder / "new.db"):
            message = raises_one_line(lambda path=path: screen(["W"], db=path, **SCREEN),
                                      str(path), OSError)
            assert "cannot write" in message
    assert _rows_of(folder / "s.db")[1] == 1 and not (folder / "new.db").exists()


def test_a_database_made_read_only_mid_run_is_one_line_naming_it(tmp_path):
    path = tmp_path / "mid.db"
    store = ScreenStore(path).open()
    assert store.write(_hostile_rows(n=3)) == [True] * 3
    with _read_only(path):
        message = raises_one_line(lambda: store.write(_hostile_rows(start=3, n=3)), str(path),
                                  OSError)
        assert "cannot write" in message
    assert _rows_of(path)[1] == 3
    assert store.write(_hostile_rows(start=0, n=6)) == [False] * 3 + [True] * 3
    assert _rows_of(path)[1] == 6


def test_two_stores_on_one_file_interleaved_and_a_key_twice_in_a_batch(tmp_path):
    path = tmp_path / "s.db"

    def rows(keys, status="ok"):
        return [(k, None, {"screen_key": k, "status": status, "tag": status,
                           "x": 1.0 if status == "ok" else 0.0}, {}, status) for k in keys]

    a, b = ScreenStore(path).open(), ScreenStore(path).open()
    assert a.write(rows([f"k{i}" for i in range(1, 6)])) == [True] * 5
    assert b.write(rows([f"k{i}" for i in range(3, 9)])) == [False] * 3 + [True] * 3
    assert a.write(rows([f"k{i}" for i in range(6, 11)])) == [False] * 3 + [True] * 2
    # failed, then ok (rewritten in place), then failed again (an ok row is kept)
    assert a.write(rows(["d1"], "failed") + rows(["d1"]) + rows(["d1"], "failed")) == [
        True, True, False]
    assert a.write([]) == []
    db = ase.db.connect(str(path))
    keys = [row.screen_key for row in db.select()]
    assert db.count() == len(set(keys)) == 11
    assert db.get(screen_key="d1").status == "ok" and db.count(tag="failed") == 0
    assert db.count("x>0.5") == 11
    con = sqlite3.connect(str(path))
    try:
        counts = [con.execute(f"SELECT COUNT(*) FROM {t}").fetchone()[0]
                  for t in ("keys", "text_key_values", "number_key_values")]
    finally:
        con.close()
    assert counts == [4 * 11, 3 * 11, 11]  # no stale entry of d1's failed row


def test_two_screens_into_one_file_write_each_key_once(tmp_path):
    from nanoindent_ase.materials import list_materials

    names = list_materials()
    path = tmp_path / "two.db"
    first = screen(names[:10], db=path, **SCREEN)
    second = screen(names[5:], db=path, **SCREEN)
    assert first.n_done == 10 and (second.n_done, second.n_skipped) == (len(names) - 10, 5)
    rows, n = _rows_of(path)
    assert n == len(rows) == len(names)


def test_a_run_interrupted_by_an_item_resumes_with_nothing_lost_or_twice(tmp_path):
    from nanoindent_ase.materials import list_materials

    names = list_materials()

    def items():
        for i, name in enumerate(names):
            if i == 7:
                raise RuntimeError("item 7 blew up")
            yield name

    path = tmp_path / "i.db"
    with pytest.raises(RuntimeError, match="item 7"):
        screen(items(), db=path, chunk_size=3, **SCREEN)
    kept, n_kept = _rows_of(path)
    assert n_kept == 6 and len(kept) == 6  # two whole chunks committed, the third not
    resumed = screen(names, db=path, chunk_size=3, **SCREEN)
    assert (resumed.n_done, resumed.n_skipped) == (len(names) - 6, 6)
    rows, n = _rows_of(path)
    assert n == len(rows) == len(names)
    assert {rows[key].id for key in kept} == {row.id for row in kept.values()}


def test_a_run_interrupted_in_a_callback_resumes(tmp_path):
    from nanoindent_ase.materials import list_materials

    names, calls = list_materials(), []

    def stop_on_second(n):
        calls.append(n)
        if len(calls) == 2:
            raise KeyboardInterrupt

    path = tmp_path / "k.db"
    with pytest.raises(KeyboardInterrupt):
        screen(names, db=path, chunk_size=3, on_chunk=stop_on_second, **SCREEN)
    assert _rows_of(path)[1] == 6
    screen(names, db=path, chunk_size=3, **SCREEN)
    rows, n = _rows_of(path)
    assert n == len(rows) == len(names)


# ---------------------------------------------------------------- nanoindent reproduce
def test_reproduce_figures_flags_parse_and_conflict(capsys):
    from nanoindent_ase.cli.app import build_parser

    parser = build_parser()
    assert parser.parse_args(["reproduce", "--quick", "--figures"]).figures is True
    assert parser.parse_args(["reproduce", "--quick", "--no-figures"]).figures is False
    assert parser.parse_args(["reproduce", "--quick"]).figures is None
    cli_fails_in_one_line(capsys, ["reproduce", "--figures", "--no-figures"], "--no-figures",
                          "--figures")


def test_reproduce_out_that_is_a_file_is_refused(tmp_path, capsys):
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    cli_fails_in_one_line(capsys, ["reproduce", "--quick", "--out", blocker], str(blocker),
                          "not a folder")
    cli_fails_in_one_line(capsys, ["reproduce", "--quick", "--out", blocker / "sub"],
                          str(blocker), "not a folder")


def test_reproduce_out_that_cannot_be_created_is_refused(capsys):
    cli_fails_in_one_line(capsys, ["reproduce", "--quick", "--out", "/proc/nanoindent_x"],
                          "/proc/nanoindent_x", "cannot create")


def test_reproduce_out_in_a_read_only_folder_is_refused(tmp_path, capsys, monkeypatch):
    locked = tmp_path / "locked"
    locked.mkdir()
    real_access = os.access
    # chmod does not stop root: the check's own question is answered "no" for this folder
    monkeypatch.setattr(os, "access", lambda p, mode, **kw: Path(p) != locked and
                        real_access(p, mode, **kw))
    cli_fails_in_one_line(capsys, ["reproduce", "--quick", "--out", locked], str(locked),
                          "cannot write")
    assert list(locked.iterdir()) == []


def test_reproduce_out_empty_is_refused_not_the_current_folder(tmp_path, capsys, monkeypatch):
    # `--out "$UNSET"`: argparse's Path("") is ".", which silently wrote into the cwd
    monkeypatch.chdir(tmp_path)
    cli_fails_in_one_line(capsys, ["reproduce", "--quick", "--out", ""], "--out", "empty")
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- fits and their intervals
LIF_E = 107.62631643383926  # LiF-paper against the paper's indenter, E* in GPa


def _model_curve(d=20.0, hmax=18.0, n=300):
    h = np.linspace(0.05, hmax, n)
    return h, _quiet(lambda: load_curve("LiF-paper", bluntness_nm=d, depth_nm=h,
                                        indenter="paper").load_mN)


def test_noise_free_curve_gives_the_model_value_and_a_closed_round_off_interval():
    h, P = _model_curve()
    fit = fit_bluntness((h, P), "LiF-paper", indenter="paper", contact_nm=0.0)
    assert fit.d_nm == pytest.approx(20.0, rel=1e-9) and fit.reliable
    lo, hi = fit.d_ci95_nm
    assert lo <= fit.d_nm <= hi and hi - lo < 1e-6
    # the fit's own model as data: residuals exactly zero, s^2 = 0, the threshold zero
    exact = fit.load_mN - fit.residuals_mN
    with warnings.catch_warnings():
        # the interval search divided by the zero threshold (numpy's RuntimeWarning)
        warnings.simplefilter("error", RuntimeWarning)
        again = fit_bluntness((fit.depth_nm, exact), "LiF-paper", indenter="paper",
                              contact_nm=0.0, d_guess_nm=fit.d_nm)
        assert np.all(again.residuals_mN == 0.0)
        assert again.d_ci95_nm == (pytest.approx(again.d_nm, rel=1e-15),) * 2
        exact_modulus = fit_modulus((fit.depth_nm, exact), again.d_nm, "LiF-paper",
                                    indenter="paper", contact_nm=0.0,
                                    modulus_guess_GPa=again.reduced_modulus_GPa)
        assert np.all(exact_modulus.residuals_mN == 0.0)
        assert exact_modulus.reduced_modulus_ci95_GPa == (
            pytest.approx(exact_modulus.reduced_modulus_GPa, rel=1e-15),) * 2
    modulus = fit_modulus((h, P), 20.0, "LiF-paper", indenter="paper", contact_nm=0.0)
    assert modulus.reduced_modulus_GPa == pytest.approx(LIF_E, rel=1e-9)
    lo, hi = modulus.reduced_modulus_ci95_GPa
    assert lo <= modulus.reduced_modulus_GPa <= hi and hi - lo < 1e-6


@pytest.mark.parametrize("fit", ["bluntness", "modulus"])
@pytest.mark.parametrize("case, fragment", [
    ("constant load", "no elastic points"),
    ("zero load", "no positive load"),
    ("two points", "at least 3 points, got 2"),
    ("NaN depth", "depth_nm has a non-finite value at index 100"),
    ("inf depth", "depth_nm has a non-finite value at index 299"),
    ("NaN load", "load_mN has a non-finite value at index 100"),
])
def test_curves_no_fit_can_use_are_one_line_errors(fit, case, fragment):
    h, P = _model_curve()
    depth, load = {
        "constant load": (np.linspace(0, 20, 200), np.full(200, 0.5)),
        "zero load": (np.linspace(0, 20, 200), np.zeros(200)),
        "two points": (np.array([5.0, 10.0]), np.array([0.1, 0.3])),
        "NaN depth": (np.where(np.arange(h.size) == 100, np.nan, h), P),
        "inf depth": (np.where(np.arange(h.size) == 299, np.inf, h), P),
        "NaN load": (h, np.where(np.arange(h.size) == 100, np.nan, P)),
    }[case]
    if fit == "bluntness":
        call = lambda: fit_bluntness((depth, load), "LiF-paper", indenter="paper")  # noqa: E731
    else:
        call = lambda: fit_modulus((depth, load), 20.0, "LiF-paper",  # noqa: E731
                                   indenter="paper")
    raises_one_line(call, fragment)


def _beyond_messages(call):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fit = call()
    return fit, [str(w.message) for w in caught if "beyond the P0 model" in str(w.message)]


def _past_the_tables():
    """d = 2 nm, the exact tip's model (its table reaches h/d = 50) to h = 100 nm, then a
    cone's P ~ h^2 on to 150 nm: a window past both shipped tables (paper tip h/d = 4, exact
    tip 50) without a BEM solve."""
    h = np.linspace(0.5, 100.0, 200)
    P = load_curve("LiF-paper", bluntness_nm=2.0, tip="berkovich-exact", depth_nm=h,
                   indenter="paper").load_mN
    deeper = np.linspace(101.0, 150.0, 50)
    return (np.concatenate([h, deeper]),
            np.concatenate([P, P[-1] * (deeper / h[-1]) ** 2]))


@pytest.mark.parametrize("tip", [None, "berkovich-exact"])
def test_a_window_past_a_shipped_table_is_flagged_and_the_advice_is_one_that_works(tip):
    # A shipped table is the model whatever max_h_over_d says: raising it changed nothing,
    # yet the warning sent the user there; fit_modulus said "P0 extrapolated" where
    # p0_and_slope holds P0 at its last value.
    depth, load = _past_the_tables()
    kwargs = {} if tip is None else {"tip": tip}
    fits = []
    for extra in ({}, {"max_h_over_d": 200.0}):
        fit, messages = _beyond_messages(lambda extra=extra: fit_bluntness(
            (depth, load), "LiF-paper", indenter="paper", contact_nm=0.0, **kwargs, **extra))
        assert "beyond model" in fit.flags and not fit.reliable
        assert len(messages) == 1 and "held at its last value" in messages[0]
        assert "raise max_h_over_d" not in messages[0] and "max_depth_nm" in messages[0]
        fits.append(fit.d_nm)
    assert fits[0] == fits[1]  # max_h_over_d does not reach a table
    if tip is not None:
        assert fits[0] > 2.5  # true d = 2: P0 held past h/d = 50 makes d wrong, hence the flag
    modulus, messages = _beyond_messages(lambda: fit_modulus(
        (depth, load), 2.0, "LiF-paper", indenter="paper", contact_nm=0.0, **kwargs))
    assert "beyond model" in modulus.flags and not modulus.reliable
    assert len(messages) == 1 and "held at its last value" in messages[0]
    assert "extrapolated" not in messages[0] and "max_depth_nm" in messages[0]


def test_beyond_model_advice_for_a_spline_is_max_h_over_d():
    from types import SimpleNamespace

    from nanoindent_ase.fitting.bluntness import beyond_model_warning

    spline = SimpleNamespace(method="spline", h_over_d_range=(1e-3, 3.0))
    table = SimpleNamespace(method="table", h_over_d_range=(1e-3, 50.0))
    assert beyond_model_warning(4.2, spline) == (
        "h/d reaches 4.2, beyond the P0 model (3): P0 held at its last value; raise "
        "max_h_over_d (or the h_over_d_max of the p0_model given)")
    assert beyond_model_warning(51.5, table).startswith(
        "h/d reaches 51.5, beyond the P0 model (50): P0 held at its last value; the table of "
        "this tip ends there whatever max_h_over_d says: shorten the window (max_depth_nm)")


def _quadratic(v):
    return (v - 2.0) ** 2 - 1.0  # ends at 1 and 3


@pytest.mark.parametrize("guess", [float("nan"), 0.0, -1.0, float("inf")])
def test_profile_end_search_refuses_a_guess_that_is_no_width(guess):
    # NaN was reported as a NaN profile at nan ("the inner fit failed there"), 0 spent 60
    # evaluations at the centre and then raised RuntimeError, inf with no finite bound
    # returned an infinite end as closed
    raises_one_line(lambda: uncertainty._crossing(_quadratic, 2.0, 1.0, math.inf, guess),
                    repr(guess))


def test_profile_end_search_with_an_infinite_guess_starts_at_a_finite_bound():
    assert uncertainty._crossing(_quadratic, 2.0, 1.0, 50.0, math.inf) == (
        pytest.approx(3.0, abs=1e-9), False)


@pytest.mark.parametrize("sign, bound, expected", [(1.0, 50.0, (3.0, False)),
                                                   (-1.0, -50.0, (1.0, False)),
                                                   (1.0, 2.0, (2.0, True)),
                                                   (1.0, math.inf, (3.0, False))])
def test_profile_end_search_on_a_quadratic_and_at_a_bound(sign, bound, expected):
    value, is_open = uncertainty._crossing(_quadratic, 2.0, sign, bound, 0.5)
    assert (value, is_open) == (pytest.approx(expected[0], abs=1e-12), expected[1])


def test_profile_end_search_on_a_flat_profile_is_open():
    assert uncertainty._crossing(lambda v: -1.0, 2.0, 1.0, 100.0, 0.5) == (100.0, True)
    assert uncertainty._crossing(lambda v: -1.0, 2.0, 1.0, math.inf, 0.5) == (math.inf, True)
    # a jump to infinity is the end
    value, is_open = uncertainty._crossing(lambda v: math.inf if v > 2.3 else -0.9, 2.0, 1.0,
                                           100.0, 0.5)
    assert value == pytest.approx(2.3, abs=1e-6) and not is_open


def test_profile_end_search_names_the_point_of_a_nan_profile():
    raises_one_line(lambda: uncertainty._crossing(lambda v: math.nan, 2.0, 1.0, 100.0, 0.5),
                    "2.5")


# ---------------------------------------------------------------------- empty output folders
def test_build_table_out_dir_empty_is_refused_not_the_package_data(capsys):
    # `--out-dir ""` was falsy, so the table went to the package's own data folder
    cli_fails_in_one_line(capsys, ["build-table", "cone:70.3", "--out-dir", ""],
                          "--out-dir", "empty")


@pytest.mark.parametrize("bad", ["", "   ", None, 3])
def test_reproduce_api_refuses_an_empty_or_odd_folder(bad):
    from nanoindent_ase.reproduce.run import reproduce

    raises_one_line(lambda: reproduce(bad, quick=True, progress=False), "out_dir must be")


def test_reproduce_api_refuses_a_file_and_an_uncreatable_folder(tmp_path):
    from nanoindent_ase.reproduce.run import reproduce

    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    raises_one_line(lambda: reproduce(blocker, quick=True, progress=False), "is a file")
    raises_one_line(lambda: reproduce(blocker / "sub", quick=True, progress=False),
                    "cannot create the output folder", OSError)


def test_a_truncated_micromaterials_zip_is_not_called_an_xlsx(shared_data, tmp_path):
    whole = (shared_data / "instruments" / "micromaterials" / "multipleIndentations.zip")
    cut = tmp_path / "cut.zip"
    cut.write_bytes(whole.read_bytes()[:30000])
    raises_one_line(lambda: read_curves(cut), "zip archive that is broken or truncated",
                    CurveReadError)
