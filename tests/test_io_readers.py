"""read_curves on the real tungsten workbook, the instrument fixtures and every error path."""

from __future__ import annotations

import dataclasses
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from nanoindent_ase.io import CurveReadError, MeasuredCurve, detect_format, read_curves
from nanoindent_ase.io.readers import split_name_and_unit

DATA = Path(__file__).resolve().parents[1] / "data" / "tungsten"
TUNGSTEN = DATA / "Tungsten_TipRadius.xlsx"
FIXTURES = Path(__file__).resolve().parent / "fixtures"


@pytest.fixture(scope="module")
def tungsten():
    """The 14 tungsten curves, parsed once for the module (about 3 s)."""
    return read_curves(TUNGSTEN)


# ---------------------------------------------------------------------- tungsten
def test_tungsten_readme_sits_beside_the_data():
    assert "MIT" in (DATA / "README.md").read_text(encoding="utf-8")


def test_tungsten_has_fourteen_tests_in_order(tungsten):
    assert [c.name for c in tungsten] == [f"Test {i}" for i in range(1, 15)]
    assert all(c.source == f"Tungsten_TipRadius.xlsx#{c.name}" for c in tungsten)


def test_tungsten_units_are_nm_mN_s(tungsten):
    for curve in tungsten:
        # Protocol: 3 mN target reached after 30 s of loading; depths of 60-220 nm.
        assert curve.load_mN.max() == pytest.approx(3.0, abs=0.01), curve.name
        assert 60 < curve.depth_nm.max() < 220, curve.name
        loading = curve.loading_segment()
        assert loading.time_s[-1] - loading.time_s[0] == pytest.approx(30.0, abs=1.5)
        assert curve.metadata["units_in_file"] == {"depth": "nm", "load": "mN", "time": "s"}


def test_tungsten_loading_is_monotone_within_noise(tungsten):
    for curve in tungsten:
        loading = curve.loading_segment()
        load = loading.load_mN
        # Load-controlled: never more than 0.01 mN below its running maximum (pop-ins
        # dip by ~0.007 mN), ending at the maximum.
        assert np.max(np.maximum.accumulate(load) - load) < 0.01, curve.name
        assert load[-1] == pytest.approx(load.max(), abs=0.01)
        # From the contact (not from the approach before it): 40-160 nm of loading.
        assert loading.depth_nm[-1] > loading.depth_nm[0] + 35


def test_tungsten_markers_and_metadata(tungsten):
    for curve in tungsten:
        assert curve.markers["Surface Index"] == 0
        end_of_loading = curve.markers["End Of Loading Index"]
        end_of_hold = curve.markers["End Of Hold At Load Index"]
        inputs = curve.metadata["Pre-Test Inputs"]
        assert inputs["Target Load [mN]"] == 3.0
        assert inputs["Dwell Time [s]"] == 5.0
        # the markers follow the protocol: loading ends at the target load, and the
        # hold at load lasts the dwell time
        assert curve.load_mN[end_of_loading] == pytest.approx(inputs["Target Load [mN]"],
                                                              rel=0.01)
        assert curve.time_s[end_of_hold] - curve.time_s[end_of_loading] == pytest.approx(
            inputs["Dwell Time [s]"], abs=0.1)
        assert curve.metadata["poissons_ratio"] == 0.3
        assert inputs["Surface Approach Distance [nm]"] == 2000.0
        assert curve.metadata["Results"]["Pmax [mN]"] == pytest.approx(3.0, abs=0.01)


def test_tungsten_arrays_are_read_only(tungsten):
    with pytest.raises(ValueError):
        tungsten[0].depth_nm[0] = 1.0


# ---------------------------------------------------------------------- fixtures
def test_hysitron_hld(tmp_path):
    path = FIXTURES / "hysitron_indent.hld"
    assert detect_format(path) == "hld"
    (curve,) = read_curves(path)
    assert len(curve) == 61
    assert curve.metadata["units_in_file"]["load"] == "uN"
    assert curve.load_mN.max() == pytest.approx(0.5, abs=0.001)  # 500 µN
    assert curve.depth_nm.max() == pytest.approx(40.4, abs=0.2)
    assert curve.time_s[-1] == pytest.approx(12.0)
    # Segment begin times give the loading end (t < 5 s) and the hold end (t < 7 s).
    assert curve.markers == {"End Of Loading Index": 24, "End Of Hold At Load Index": 34}
    assert curve.metadata["reported_drift_rate_nm_per_s"] == 0.05
    assert len(curve.metadata["segments"]) == 3
    assert curve.metadata["drift_section"]["time_s"].size == 5
    # The depth column is Disp_nm, not PiezoDisp_nm (which includes LoadCell_nm).
    assert curve.metadata["columns"]["depth"] == "Disp_nm"
    # Moved to another extension, the content still identifies it.
    renamed = tmp_path / "indent.txt"
    renamed.write_bytes(path.read_bytes())
    assert detect_format(renamed) == "hld"


def test_hld_truncated_section(tmp_path):
    lines = (FIXTURES / "hysitron_indent.hld").read_text().splitlines()
    path = tmp_path / "cut.hld"
    path.write_text("\n".join(lines[:-10]) + "\n")
    with pytest.raises(CurveReadError, match=r"cut\.hld.*truncated.*61 rows"):
        read_curves(path)


def test_triboscan_cr_latin1():
    path = FIXTURES / "triboscan_indent.txt"
    raw = path.read_bytes()
    assert b"\r" in raw and b"\n" not in raw and b"\xb5N" in raw  # CR endings, Latin-1 µ
    assert detect_format(path) == "triboscan"
    (curve,) = read_curves(path)
    assert len(curve) == 17
    assert curve.load_mN.max() == pytest.approx(0.4)  # 400 µN
    assert curve.metadata["date"] == "3/8/2023 2:21:07 PM"
    assert "preload_mN" not in curve.metadata


@pytest.mark.parametrize("add_preload", [True, False])
def test_triboscan_preload(add_preload):
    (plain,) = read_curves(FIXTURES / "triboscan_indent.txt")
    (curve,) = read_curves(FIXTURES / "triboscan_preload.txt", add_preload=add_preload)
    assert curve.metadata["preload_mN"] == pytest.approx(0.002)
    assert curve.metadata["preload_added"] is add_preload
    offset = 0.002 if add_preload else 0.0
    np.testing.assert_allclose(curve.load_mN, plain.load_mN + offset)


def test_triboscan_point_count_mismatch(tmp_path):
    text = (FIXTURES / "triboscan_indent.txt").read_bytes().decode("latin-1")
    path = tmp_path / "short.txt"
    path.write_bytes("\r".join(text.split("\r")[:-4]).encode("latin-1"))
    with pytest.raises(CurveReadError, match=r"short\.txt.*Number of Points = 17.*14"):
        read_curves(path)


def test_unit_conversion_um_and_uN():
    (reference,) = read_curves(FIXTURES / "triboscan_indent.txt")  # nm, µN
    (converted,) = read_curves(FIXTURES / "curve_um_uN.csv")  # µm, µN, comment line
    np.testing.assert_allclose(converted.depth_nm, reference.depth_nm, atol=1e-4)
    np.testing.assert_allclose(converted.load_mN, reference.load_mN)
    assert converted.metadata["units_in_file"]["depth"] == "um"


def test_two_row_header_text():
    (reference,) = read_curves(FIXTURES / "triboscan_indent.txt")
    (curve,) = read_curves(FIXTURES / "curve_two_row_header.txt")
    np.testing.assert_allclose(curve.depth_nm, reference.depth_nm, atol=1e-4)
    np.testing.assert_allclose(curve.load_mN, reference.load_mN, atol=1e-6)


@pytest.mark.parametrize(
    ("header", "scale_depth", "scale_load"),
    [
        ("Depth (nm),Load (mN)", 1.0, 1.0),
        ("depth [um],load [uN]", 1e3, 1e-3),
        ("Depth (mm);Force [N]", 1e6, 1e3),
        ("depth_m\tload_mN", 1e9, 1.0),
        ("h (µm)\tP (µN)", 1e3, 1e-3),
    ],
)
def test_units_from_header(tmp_path, header, scale_depth, scale_load):
    delimiter = next(d for d in ",;\t" if d in header)
    rows = [header] + [f"{d}{delimiter}{p}" for d, p in [(0.0, 0.0), (1.0, 2.0), (2.0, 5.0)]]
    path = tmp_path / "curve.csv"
    path.write_text("\n".join(rows), encoding="utf-8")
    (curve,) = read_curves(path)
    np.testing.assert_allclose(curve.depth_nm, np.array([0.0, 1.0, 2.0]) * scale_depth)
    np.testing.assert_allclose(curve.load_mN, np.array([0.0, 2.0, 5.0]) * scale_load)


@pytest.mark.parametrize(
    ("header", "expected"),
    [
        ("Depth (nm)", ("Depth", "nm")),
        ("depth [um]", ("depth", "um")),
        ("Load (µN)", ("Load", "µN")),
        ("load_mN", ("load", "mN")),
        ("Force [N]", ("Force", "N")),
        ("Disp_nm", ("Disp", "nm")),
        ("Load On Sample", ("Load On Sample", None)),
        ("Time_s", ("Time", "s")),
    ],
)
def test_split_name_and_unit(header, expected):
    assert split_name_and_unit(header) == expected


# ---------------------------------------------------------------------- error paths
def test_unitless_header_names_the_column_and_the_expectation():
    path = FIXTURES / "curve_no_units.tsv"
    with pytest.raises(CurveReadError) as info:
        read_curves(path)
    message = str(info.value)
    assert "curve_no_units.tsv" in message and "'Depth'" in message and "no unit" in message
    assert "nm" in message and "units=" in message
    (curve,) = read_curves(path, units={"depth": "nm", "load": "mN"})
    assert curve.load_mN.max() == pytest.approx(0.4)


@pytest.mark.parametrize(
    ("units", "scale_depth", "scale_load"),
    [
        ({"depth": "um", "load": "mN"}, 1e3, 1.0),  # roles
        ({"DEPTH": "nm", "force": "uN"}, 1.0, 1e-3),  # any case; a name the load goes by
        ({"Displacement Into Surface": "um", "Load On Sample": "N"}, 1e3, 1e3),  # columns
        ({"displacement into surface": "nm", "depth": "um", "load": "mN"}, 1.0, 1.0),
        ({"Time On Sample": "s", "depth": "nm", "load": "mN"}, 1.0, 1.0),
    ],
)
def test_units_keys_are_roles_or_column_names(tmp_path, units, scale_depth, scale_load):
    path = tmp_path / "bare.csv"
    path.write_text("Time On Sample,Displacement Into Surface,Load On Sample\n"
                    "0,0,0\n1,1,2\n2,2,5\n", encoding="utf-8")
    (curve,) = read_curves(path, units=units)
    # a column name is more specific than a role: it wins where both are given
    np.testing.assert_allclose(curve.depth_nm, np.array([0.0, 1.0, 2.0]) * scale_depth)
    np.testing.assert_allclose(curve.load_mN, np.array([0.0, 2.0, 5.0]) * scale_load)


def test_units_key_that_is_neither_role_nor_column(tmp_path):
    path = tmp_path / "bare.csv"
    path.write_text("depth,load\n0,0\n1,2\n2,5\n", encoding="utf-8")
    with pytest.raises(ValueError, match=r"unknown key 'Depth \(nm\)x'.*depth, load, time"):
        read_curves(path, units={"Depth (nm)x": "nm", "load": "mN"})
    # 'markers' is a column role without a unit: a key for it is no unit key
    with pytest.raises(ValueError, match="unknown key 'markers'"):
        read_curves(path, units={"markers": "nm", "depth": "nm", "load": "mN"})


def test_only_load_lacks_units(tmp_path):
    path = tmp_path / "half.csv"
    path.write_text("Depth (nm),Load\n0,0\n1,1\n2,3\n")
    with pytest.raises(CurveReadError, match=r"half\.csv.*'Load'.*no unit.*mN"):
        read_curves(path)


def test_unknown_unit(tmp_path):
    path = tmp_path / "odd.csv"
    path.write_text("Depth (furlong),Load (mN)\n0,0\n1,1\n2,3\n")
    with pytest.raises(CurveReadError, match=r"odd\.csv.*'furlong'.*not a depth unit"):
        read_curves(path)


def test_non_numeric_cell_names_line_and_column(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("Depth (nm),Load (mN)\n0,0\n1,oops\n2,3\n")
    with pytest.raises(CurveReadError, match=r"bad\.csv.*'oops'.*line 3, field 2.*Load"):
        read_curves(path)


def test_missing_column(tmp_path):
    path = tmp_path / "cols.csv"
    path.write_text("Depth (nm),Stiffness (N/m)\n0,0\n1,1\n2,3\n")
    with pytest.raises(CurveReadError, match=r"cols\.csv.*no load column.*Stiffness"):
        read_curves(path)


def test_too_few_rows(tmp_path):
    path = tmp_path / "two.csv"
    path.write_text("Depth (nm),Load (mN)\n0,0\n1,1\n")
    with pytest.raises(CurveReadError, match=r"two\.csv.*only 2 data rows"):
        read_curves(path)


def test_unreadable_binary(tmp_path):
    path = tmp_path / "blob.xlsx"
    path.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(CurveReadError, match=r"blob\.xlsx.*not a known format"):
        read_curves(path)


def test_empty_and_missing_files(tmp_path):
    empty = tmp_path / "empty.csv"
    empty.write_bytes(b"")
    with pytest.raises(CurveReadError, match=r"empty\.csv.*empty"):
        read_curves(empty)
    with pytest.raises(CurveReadError, match=r"nothere\.csv.*no such file"):
        read_curves(tmp_path / "nothere.csv")


def test_text_without_a_table(tmp_path):
    path = tmp_path / "prose.txt"
    path.write_text("just a sentence\n")
    with pytest.raises(CurveReadError, match=r"prose\.txt.*not a known format"):
        read_curves(path)


def test_xls_needs_the_optional_extra(tmp_path, monkeypatch):
    path = tmp_path / "legacy.xls"
    path.write_bytes(bytes.fromhex("D0CF11E0A1B11AE1") + b"\x00" * 504)
    assert detect_format(path) == "xls"
    monkeypatch.setitem(sys.modules, "python_calamine", None)  # import -> ImportError
    with pytest.raises(ImportError, match=r"legacy\.xls.*pip install 'nanoindent_ase\[xls\]'"):
        read_curves(path)


def test_bad_arguments():
    with pytest.raises(ValueError, match="format"):
        read_curves(FIXTURES / "curve_um_uN.csv", format="pdf")
    with pytest.raises(ValueError, match="errors"):
        read_curves(FIXTURES / "curve_um_uN.csv", errors="ignore")


# ---------------------------------------------------------------------- MeasuredCurve
def test_curve_validation():
    MeasuredCurve(depth_nm=[0, 1, 2], load_mN=[0, 1, 4])
    with pytest.raises(ValueError, match="same length"):
        MeasuredCurve(depth_nm=[0, 1, 2], load_mN=[0, 1])
    with pytest.raises(ValueError, match="at least 3"):
        MeasuredCurve(depth_nm=[0, 1], load_mN=[0, 1])
    with pytest.raises(ValueError, match="non-finite.*index 1"):
        MeasuredCurve(depth_nm=[0, np.nan, 2], load_mN=[0, 1, 2])
    with pytest.raises(ValueError, match="time_s"):
        MeasuredCurve(depth_nm=[0, 1, 2], load_mN=[0, 1, 2], time_s=[0, 1])
    with pytest.raises(ValueError, match="marker 'X'"):
        MeasuredCurve(depth_nm=[0, 1, 2], load_mN=[0, 1, 2], markers={"X": 5})
    with pytest.raises(ValueError, match="numeric"):
        MeasuredCurve(depth_nm=["a", "b", "c"], load_mN=[0, 1, 2])


def test_curve_copies_its_input():
    depth = np.array([0.0, 1.0, 2.0])
    curve = MeasuredCurve(depth_nm=depth, load_mN=[0, 1, 2])
    depth[0] = 99.0
    assert curve.depth_nm[0] == 0.0
    with pytest.raises(ValueError):
        curve.load_mN[0] = 1.0


def test_loading_segment_shift_and_window():
    depth = [5, 6, 8, 11, 15, 14, 12, 10]
    load = [0, 0.1, 0.5, 1.0, 2.0, 1.5, 0.7, 0.1]
    curve = MeasuredCurve(depth_nm=depth, load_mN=load)
    loading = curve.loading_segment()  # no markers: up to the maximum load
    np.testing.assert_array_equal(loading.depth_nm, [5, 6, 8, 11, 15])
    marked = MeasuredCurve(depth_nm=depth, load_mN=load,
                           markers={"Surface Index": 1, "End Of Loading Index": 3})
    np.testing.assert_array_equal(marked.loading_segment().depth_nm, [6, 8, 11])
    assert marked.loading_segment().markers == {"Surface Index": 0, "End Of Loading Index": 2}
    shifted = curve.shifted(5).shifted(1)
    np.testing.assert_array_equal(shifted.depth_nm[:2], [-1, 0])
    assert shifted.metadata["depth_offset_nm"] == 6
    # window is a prefix: the unloading points below the limit are not picked up again
    np.testing.assert_array_equal(curve.window(max_load_mN=1.0).depth_nm, [5, 6, 8, 11])
    np.testing.assert_array_equal(curve.window(max_depth_nm=9).depth_nm, [5, 6, 8])
    with pytest.raises(ValueError, match="keeps only"):
        curve.window(max_depth_nm=5.5)


def test_legacy_xls_through_the_optional_extra():
    """A legacy Agilent/MTS .xls (same Test N layout), read by content with xlrd."""
    pytest.importorskip("python_calamine")
    path = Path(__file__).parent / "fixtures" / "legacy_mts.xls"
    curves = read_curves(path)
    assert [c.source.split("#")[1] for c in curves] == ["Test 1", "Test 2"]
    first = curves[0]
    assert first.depth_nm[1] == pytest.approx(0.5)
    assert first.load_mN[-1] == pytest.approx(0.002 * 19.5**1.5)
    assert first.markers["End Of Loading Index"] == 39


# ---------------------------------------------------------------------- tests=
def _same(a, b) -> bool:
    """Equal field by field (arrays with NaN where NaN, nested dataclasses)."""
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b, equal_nan=a.dtype.kind in "fc")
    if isinstance(a, (tuple, list)) and a and dataclasses.is_dataclass(a[0]):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=False))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        return all(_same(getattr(a, f.name), getattr(b, f.name))
                   for f in dataclasses.fields(a))
    return bool(a == b)


def test_tests_reads_the_named_tests_as_a_full_read_does(tungsten):
    chosen = read_curves(TUNGSTEN, tests=["test 3", " Test 1 "])
    # the file's order, not the request's; any case and surrounding blanks
    assert [c.name for c in chosen] == ["Test 1", "Test 3"]
    assert _same(chosen[0], tungsten[0]) and _same(chosen[1], tungsten[2])
    assert [c.name for c in read_curves(TUNGSTEN, tests="Test 14")] == ["Test 14"]


def test_tests_naming_a_test_the_file_lacks_lists_what_it_holds():
    with pytest.raises(ValueError, match=r"no test named 'Test 99'; the file holds 'Test 1', "
                                         r"'Test 2'.*'Test 14'$"):
        read_curves(TUNGSTEN, tests=["Test 1", "Test 99"])


@pytest.mark.parametrize("bad", [[], [1], ["Test 1", None], [" "], 5])
def test_tests_must_be_names(bad):
    with pytest.raises(ValueError, match="tests must be"):
        read_curves(TUNGSTEN, tests=bad)


@pytest.mark.parametrize("name, test", [("fischerscope/FS1.txt", "Block 1 Value 3"),
                                        ("micromaterials/multipleIndentations.zip", None),
                                        ("hysitron/experiment_c.hld", "experiment_c"),
                                        ("agilent/FQ.xls", "Test 004")])
def test_tests_on_every_multi_and_single_test_format(shared_data, name, test):
    path = shared_data / "instruments" / name
    if name.endswith(".xls"):
        pytest.importorskip("python_calamine")
    with warnings.catch_warnings():  # some of these files warn about their own content
        warnings.simplefilter("ignore")
        everything = read_curves(path)
        test = test or everything[7].name
        chosen = read_curves(path, tests=[test])
    assert [c.name for c in chosen] == [test]
    assert _same(chosen[0], next(c for c in everything if c.name == test))
    with pytest.raises(ValueError, match=f"{path}: no test named 'nope'"):
        read_curves(path, tests="nope")


def test_tests_with_collect_returns_the_tuple():
    curves, failures = read_curves(TUNGSTEN, tests=["Test 2"], errors="collect")
    assert [c.name for c in curves] == ["Test 2"] and failures == []
