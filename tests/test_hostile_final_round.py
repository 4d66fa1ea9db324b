"""The last hostile-input pass: what the earlier batteries (tests/test_hostile_*.py) missed.

Units traps that gave a number (loads in uN as mN: E = inf, no flag), one file given twice
or two files of one name (cycles counted twice, figures overwritten), empty output paths
skipped or taken as the current folder, text and booleans inside lists taken as numbers,
surface normals whose length over- or underflows, a worker count that hangs, and names
files that are binary or empty. Each test failed before its fix.
"""

from __future__ import annotations

import json
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest
from one_line_errors import cli_fails_in_one_line, raises_one_line

from nanoindent_ase import load_curve, oliver_pharr, read_curves, resolve_material, screen
from nanoindent_ase.cli import main
from nanoindent_ase.fitting.batch import fit_batch
from nanoindent_ase.io import MeasuredCurve
from nanoindent_ase.validation import check_lengths_nm, check_vector3

TUNGSTEN = Path(__file__).resolve().parents[1] / "data" / "tungsten" / "Tungsten_TipRadius.xlsx"


def _cone_like_csv(path: Path, load_scale: float = 1.0) -> Path:
    """A loading P = 1e-4 h^2 to 100 nm and an unloading P = (h - 60)^1.5 / 40^1.5 mN."""
    h = np.linspace(0.0, 100.0, 200)
    hu = np.linspace(100.0, 60.0, 100)
    depth = np.r_[h, hu]
    load = np.r_[1e-4 * h ** 2, ((hu - 60.0) / 40.0) ** 1.5] * load_scale
    time = np.arange(depth.size) * 0.1
    rows = "".join(f"{d},{p},{t}\n" for d, p, t in zip(depth, load, time))
    path.write_text("Depth (nm),Load (mN),Time (s)\n" + rows)
    return path


def _quiet(call):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return call()


# -- Oliver-Pharr: a modulus no sample has is a failed row, not E = inf -------------------

@pytest.mark.parametrize("indenter, fragment", [
    ("diamond", "at or above the diamond indenter's own plane-strain modulus"),
    ("rigid", "stiffer than any solid"),
])
def test_loads_in_micronewtons_are_a_row_error_not_an_infinite_modulus(tmp_path, indenter,
                                                                       fragment):
    # The same curve with loads 1000x (uN written as mN): Er = 1000 x 76.75 GPa.
    path = _cone_like_csv(tmp_path / "uN.csv", load_scale=1000.0)
    result = _quiet(lambda: oliver_pharr(path, poisson=0.3, area=[24.5], indenter=indenter))
    (cycle,) = result.cycles
    assert not cycle.ok
    assert np.isnan(cycle.E_GPa)
    assert fragment in cycle.error and "uN" in cycle.error, cycle.error
    assert result.summary()["analysed"] == 0


def test_the_same_curve_in_mN_still_gives_its_modulus(tmp_path):
    # S = 1.5 / 40 mN/nm at hmax = 100 nm, hc about 80 nm, A = 24.5 hc^2: Er = sqrt(pi) S /
    # (2 beta gamma sqrt(A)) = 84 GPa / (beta gamma), some 70-80 GPa (the surface found
    # shifts the depths by a fraction of a nm).
    path = _cone_like_csv(tmp_path / "mN.csv")
    result = _quiet(lambda: oliver_pharr(path, poisson=0.3, area=[24.5]))
    (cycle,) = result.cycles
    assert cycle.ok and 70.0 < cycle.Er_GPa < 80.0 and np.isfinite(cycle.E_GPa)


# -- Oliver-Pharr: a file given twice once, files of one name told apart ------------------

def test_a_file_given_twice_is_analysed_once(tmp_path):
    path = _cone_like_csv(tmp_path / "a.csv")
    same = tmp_path / "sub" / ".." / "a.csv"
    (tmp_path / "sub").mkdir()
    result = _quiet(lambda: oliver_pharr([path, str(path), same], poisson=0.3, area=[24.5]))
    assert len(result.cycles) == 1
    assert result.summary()["E_GPa_n"] == 1


def test_files_of_one_name_in_two_folders_are_labelled_by_their_paths(tmp_path):
    (tmp_path / "x").mkdir()
    (tmp_path / "y").mkdir()
    first = _cone_like_csv(tmp_path / "x" / "run.csv")
    second = _cone_like_csv(tmp_path / "y" / "run.csv", load_scale=1.1)
    result = _quiet(lambda: oliver_pharr([first, second], poisson=0.3, area=[24.5]))
    assert [c.file for c in result.cycles] == [str(first), str(second)]


def test_op_plots_of_two_files_with_one_test_name_do_not_overwrite(tmp_path, capsys):
    (tmp_path / "x").mkdir()
    (tmp_path / "y").mkdir()
    first = _cone_like_csv(tmp_path / "x" / "run.csv")
    second = _cone_like_csv(tmp_path / "y" / "run.csv", load_scale=1.1)
    out = tmp_path / "out"
    assert main(["op", str(first), str(second), "--out", str(out), "--poisson", "0.3",
                 "--area", "24.5", "--plots", "--json"]) == 0
    written = json.loads(capsys.readouterr().out)["written"]
    figures = [w for w in written if Path(w).name.startswith("unloading_")]
    assert len(figures) == 2 and len(set(figures)) == 2, figures
    assert all(Path(f).is_file() for f in figures)


@pytest.mark.parametrize("command", [
    ["op", "--out", "{out}", "--poisson", "0.3"],
    ["calibrate", "--out", "{out}/c.json", "--poisson", "0.18", "--modulus-GPa", "72"],
])
def test_op_and_calibrate_name_a_folder_as_a_folder(tmp_path, capsys, command):
    argv = [a.format(out=tmp_path / "out") for a in command] + [str(tmp_path)]
    cli_fails_in_one_line(capsys, argv, f"FILE {tmp_path}: is a folder")


# -- fit_batch and nanoindent fit ---------------------------------------------------------

@pytest.fixture(scope="module")
def tungsten_copies(tmp_path_factory):
    """One workbook in two folders under one name (as two runs of an instrument are)."""
    root = tmp_path_factory.mktemp("tungsten")
    for folder in ("a", "b"):
        (root / folder).mkdir()
        shutil.copy(TUNGSTEN, root / folder / "t.xlsx")
    return root


def test_batch_figures_of_one_file_name_in_two_folders_do_not_overwrite(tungsten_copies,
                                                                        tmp_path):
    result = _quiet(lambda: fit_batch(
        [tungsten_copies / "a", tungsten_copies / "b"], material="W", tests=["Test 1"],
        out=tmp_path / "out", progress=False, tangential=True))
    figures = [row.figure for row in result.rows]
    assert len(figures) == 2 and len(set(figures)) == 2, figures
    assert all((tmp_path / "out" / f).is_file() for f in figures)


def test_fit_batch_takes_one_test_name_as_a_name_not_its_letters():
    result = _quiet(lambda: fit_batch(TUNGSTEN, material="W", tests="Test 1", progress=False,
                                      tangential=True))
    assert [row.test for row in result.rows] == ["Test 1"]


@pytest.mark.parametrize("tests", [[1], ["Test 1", None], [""]])
def test_fit_batch_refuses_tests_that_are_no_names(tests):
    raises_one_line(lambda: fit_batch(TUNGSTEN, material="W", tests=tests, progress=False),
                    "tests must be")


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(material="Unobtanium"), "unknown material 'Unobtanium'"),
    (dict(material="W", poisson=0.7), "poisson must be in (-1, 0.5]"),
    (dict(reduced_modulus_GPa=3e11, poisson=0.28), "looks like Pa"),
    (dict(material="W", indenter="glass"), "unknown indenter 'glass'"),
])
def test_fit_batch_checks_the_sample_before_reading_any_file(tmp_path, monkeypatch, kwargs,
                                                             fragment):
    import nanoindent_ase.io as io

    def no_reading(*args, **kw):
        raise AssertionError("a file was read before the settings were checked")

    monkeypatch.setattr(io, "read_curves", no_reading)
    raises_one_line(lambda: fit_batch(TUNGSTEN, progress=False, **kwargs), fragment)


def test_fit_batch_refuses_an_empty_out_not_the_current_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    raises_one_line(lambda: fit_batch(TUNGSTEN, material="W", tests=["Test 1"], out="",
                                      progress=False), "empty")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("option, value, fragment", [
    ("--poisson", "0.7", "--poisson must be in (-1, 0.5]"),
    ("--poisson", "nan", "--poisson must be a number"),
    ("--reduced-modulus", "3.1e11", "--reduced-modulus = 3.1e+11 GPa"),
    ("--reduced-modulus", "-3", "--reduced-modulus must be a positive modulus"),
])
def test_fit_cli_checks_sample_numbers_as_it_parses(capsys, option, value, fragment):
    cli_fails_in_one_line(capsys, ["fit", TUNGSTEN, "--material", "W", option, value],
                          fragment)


# -- empty output paths are refused, never skipped or taken as "." -----------------------

@pytest.mark.parametrize("argv, fragment", [
    (["curve", "--material", "LiF", "--bluntness-nm", "30", "--max-depth-nm", "20",
      "--csv", ""], "--csv: empty path"),
    (["curve", "--material", "LiF", "--bluntness-nm", "30", "--max-depth-nm", "20",
      "--plot", ""], "--plot: empty path"),
    (["fit", str(TUNGSTEN), "--material", "W", "--out", ""], "--out: empty path"),
    (["fit", str(TUNGSTEN), "--material", "W", "--plot", ""], "--plot: empty path"),
    (["screen", "all", "--db", "s.db", "--csv", ""], "--csv: empty path"),
])
def test_an_empty_output_path_is_refused(tmp_path, monkeypatch, capsys, argv, fragment):
    monkeypatch.chdir(tmp_path)
    cli_fails_in_one_line(capsys, argv, fragment)
    assert list(tmp_path.iterdir()) == []  # nothing written into the current folder


# -- text and booleans inside lists are not numbers ---------------------------------------

@pytest.mark.parametrize("depth", [[5, "10"], [True, 10], np.array([5, True], dtype=object),
                                   np.array(["5", "10"])])
def test_depth_lists_with_text_or_booleans_are_refused(depth):
    raises_one_line(lambda: load_curve("LiF", bluntness_nm=30, depth_nm=depth),
                    "depth_nm must hold numbers")


@pytest.mark.parametrize("normal", [(True, False, False), np.array([True, False, False]),
                                    [1, 0, np.True_]])
def test_a_surface_normal_of_booleans_is_refused(normal):
    raises_one_line(lambda: check_vector3(normal, "surface_normal"),
                    "surface_normal must hold numbers")


@pytest.mark.parametrize("normal", [(1e300, 1e300, 1.0), (1e-300, 0.0, 0.0),
                                    (1e154, 1e154, 1e154)])
def test_a_normal_whose_length_overflows_or_underflows_is_named(normal):
    message = raises_one_line(
        lambda: load_curve("LiF", bluntness_nm=30, depth_nm=20, n_points=3,
                           surface_normal=normal), "over- or underflows")
    assert "array(" not in message and "nan" not in message


def test_a_normal_at_an_odd_but_safe_scale_is_the_same_direction():
    small = load_curve("LiF", bluntness_nm=30, depth_nm=20, n_points=3,
                       surface_normal=(1e-100, 1e-100, 1e-100))
    plain = load_curve("LiF", bluntness_nm=30, depth_nm=20, n_points=3,
                       surface_normal=(1, 1, 1))
    np.testing.assert_allclose(small.load_mN, plain.load_mN, rtol=1e-12)


def test_lengths_keep_numpy_arrays_and_plain_numbers():
    np.testing.assert_array_equal(check_lengths_nm(np.array([5, 10]), "d"), [5.0, 10.0])
    np.testing.assert_array_equal(check_lengths_nm([np.int64(5), 10.0], "d"), [5.0, 10.0])


_CUBIC = [[100, 50, 50, 0, 0, 0], [50, 100, 50, 0, 0, 0], [50, 50, 100, 0, 0, 0],
          [0, 0, 0, 30, 0, 0], [0, 0, 0, 0, 30, 0], [0, 0, 0, 0, 0, 30]]


def _with(entry):
    matrix = [row[:] for row in _CUBIC]
    matrix[3][3] = entry
    return matrix


@pytest.mark.parametrize("entry", [True, "30", "30 GPa"])
def test_an_mp_document_with_text_or_booleans_in_its_tensor_is_refused(tmp_path, capsys,
                                                                      entry):
    # true would be C44 = 1 GPa, "30" 30 GPa: both silently, before.
    doc = tmp_path / "doc.json"
    doc.write_text(json.dumps({"formula_pretty": "X",
                               "elastic_tensor": {"ieee_format": _with(entry)}}))
    cli_fails_in_one_line(capsys, ["modulus", "--material", doc],
                          "'elastic_tensor.ieee_format'", f"got {entry!r} among them")


def test_a_nested_list_with_a_boolean_is_no_tensor():
    raises_one_line(lambda: resolve_material(_with(True)), "numbers, not 'True'")
    assert resolve_material(np.array(_with(30), dtype=float)).voigt_GPa[3, 3] == 30.0


# -- screening ---------------------------------------------------------------------------

def test_a_worker_count_that_would_hang_is_refused_before_the_database(tmp_path, capsys):
    db = tmp_path / "s.db"
    raises_one_line(lambda: screen(["LiF"], bluntness_nm=30, depth_nm=[20], db=db,
                                   workers=10 ** 6), "workers must be at most")
    assert not db.exists()
    cli_fails_in_one_line(capsys, ["screen", "all", "--db", db, "--workers", "1e6"],
                          "--workers must be at most")


@pytest.mark.parametrize("content, fragment", [
    (b"", "holds no material names"),
    (b"# only a comment\n\n   \n", "holds no material names"),
    (b"\xff\xfe\x00\x01binary", "is not a text file of material names"),
])
def test_a_names_file_that_is_empty_or_binary_is_one_line(tmp_path, capsys, content,
                                                          fragment):
    names = tmp_path / "names.txt"
    names.write_bytes(content)
    raises_one_line(lambda: screen(names, bluntness_nm=30, depth_nm=[20],
                                   db=tmp_path / "s.db", progress=False), fragment)
    line = cli_fails_in_one_line(capsys, ["screen", names, "--db", tmp_path / "t.db",
                                          "--json"], fragment)
    assert "UnicodeDecodeError" not in line


def test_a_binary_json_file_in_a_folder_is_one_failed_item(tmp_path):
    folder = tmp_path / "docs"
    folder.mkdir()
    (folder / "a.json").write_bytes(b"\xff\xfe\x00")
    (folder / "b.json").write_text(json.dumps({"formula_pretty": "X",
                                               "elastic_tensor": {"ieee_format": _CUBIC}}))
    summary = screen(folder, bluntness_nm=30, depth_nm=[20], db=tmp_path / "s.db",
                     progress=False)
    assert (summary.n_done, summary.n_failed) == (1, 1)
    assert "a.json is not a text JSON file" in summary.failures[0][1]


def test_read_curves_is_unchanged_for_the_good_curve(tmp_path):
    # The synthetic curve of these tests is read as one test of 300 rows in mN.
    (curve,) = read_curves(_cone_like_csv(tmp_path / "g.csv"))
    assert isinstance(curve, MeasuredCurve) and curve.load_mN.size == 300
    assert curve.load_mN.max() == pytest.approx(1.0)
