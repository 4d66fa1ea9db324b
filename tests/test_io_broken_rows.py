"""A broken row in the middle of a data table is refused, not read as a shorter curve.

Every broken file is a copy of a real sample file corrupted in tmp_path (the data files
are never edited). Facts asserted were read from the files: FS1.txt holds 10 indents,
each a 1200-row F/h/t table (t = 0.1 ... 120 s, CR LF, decimal commas) followed by the
next indent's header ("FS1.hap   26.05.2020  15:20:59", "Indenter shape correction",
"HM ...") or the end of the file; block 1 value 3's table is lines 2538..3737 (its
60.1 s row is line 3138). experiment_c.hld's test section announces 2604 rows of 8
tab-separated fields (header on line 13, line 1001 the row at t = 5.973082 s).
RobinSteel0000LC.txt (TriboScan) separates its segments by empty lines (its 5304
points span 5312 lines).
"""

from __future__ import annotations

import re
import warnings
import zipfile
from pathlib import Path

import pytest

from nanoindent_ase.io import read_curves
from nanoindent_ase.io.curves import CurveReadError

FS1 = "fischerscope/FS1.txt"
HLD = "hysitron/experiment_c.hld"
VALUE3 = "Block 1 Value 3"

# Curves and point counts of the complete sample files, as read before this change
# (and by the format's own counts: FS1's 1200-row tables, the .hld "Test Data Points",
# TriboScan "Number of Points", one NanoTest member row per line).
COMPLETE = {
    "fischerscope/FS1.txt": [1200] * 10,
    "hysitron/Exp-50mN_0000.hld": [1068],
    "hysitron/experiment_c.hld": [2604],
    "hysitron/experiment_d.hld": [2798],
    "hysitron/experiment_e.hld": [2774],
    "hysitron/RobinSteel0000LC.txt": [5304],
    "triboscan/grain1_6um_indent01_HL_QS_LC.txt": [16390],
    "triboscan/grain2_6um_indent01_HL_QS_LC.txt": [16397],
    "triboscan/grain3_6um_indent02_HL_QS_LC.txt": [16386],
    "micromaterials/multipleIndentations.zip": [
        886, 890, 885, 887, 892, 893, 889, 901, 893, 891, 880, 889, 891, 896, 904, 911, 914,
        900, 900, 912, 912, 913, 908, 917, 809, 822, 821, 817, 815, 843, 854, 848, 863, 844,
        866, 857, 879, 866, 853],
    "agilent/Example.xls": [1220, 1211],
    "agilent/Popin.xls": [375, 384, 376, 379, 376, 375, 381, 377, 390, 375, 395, 380],
    "agilent/FQ.xls": [2980, 2980, 2979, 2980, 2980, 2980, 2979, 2981, 2981, 2979],
}
TUNGSTEN = [7706, 7705, 7696, 7710, 7702, 7700, 7703, 7703, 7718, 7723, 7763, 7708, 7718,
            7739]


@pytest.fixture(scope="module")
def instruments(shared_data):
    return shared_data / "instruments"


def _strict(path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a complete file reads without a skipped test
        return read_curves(path)


def _collect(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return read_curves(path, errors="collect")


# ------------------------------------------------------------ complete files unchanged
@pytest.mark.parametrize("name", sorted(COMPLETE))
def test_complete_sample_files_read_as_before(instruments, name):
    if name.endswith(".xls"):
        pytest.importorskip("python_calamine")
    assert [len(curve) for curve in _strict(instruments / name)] == COMPLETE[name]


def test_complete_tungsten_workbook_reads_as_before():
    path = Path(__file__).resolve().parents[1] / "data" / "tungsten" / "Tungsten_TipRadius.xlsx"
    assert [len(curve) for curve in _strict(path)] == TUNGSTEN


def test_complete_fischerscope_tables_keep_their_first_and_last_rows(instruments):
    curves = _strict(instruments / FS1)
    assert [c.name for c in curves] == [f"Block 1 Value {v}" for v in range(1, 11)]
    first = curves[0]  # "0,416459 0,031365 0,1" ... "29,9928 0,89375 120"
    assert (first.load_mN[0], first.depth_nm[0], first.time_s[0]) == (0.416459, 31.365, 0.1)
    assert (first.load_mN[-1], first.time_s[-1]) == (29.9928, 120.0)
    assert first.depth_nm[-1] == pytest.approx(893.75, rel=1e-12)


# ------------------------------------------------------------------- FischerScope
def _fs1(instruments) -> bytes:
    return (instruments / FS1).read_bytes()


def _row_span(data: bytes, value: int, time_field: bytes) -> tuple[int, int]:
    """Byte span of the row of indent `value` whose t field is `time_field` (with CR LF)."""
    block = data.index(f"Block : 1   Value : {value}\n".encode())  # LF: the program's own
    end = data.index(b"\t" + time_field + b"\r\n", block) + len(time_field) + 3
    return data.rindex(b"\r\n", 0, end - 2) + 2, end


def _fs1_with(instruments, tmp_path, value: int, time_field: bytes, new: bytes, *,
              keep: bool = False) -> Path:
    """FS1.txt with the row at `time_field` of indent `value` replaced by `new` (or, with
    `keep`, `new` inserted before it)."""
    data = _fs1(instruments)
    start, end = _row_span(data, value, time_field)
    path = tmp_path / "broken.txt"
    path.write_bytes(data[:start] + new + (data[start:end] if keep else b"") + data[end:])
    return path


def _only_refused(path, value: int = 3) -> str:
    """The message of the one refused indent; the nine others are read whole."""
    curves, failures = _collect(path)
    assert [c.name for c in curves] == [f"Block 1 Value {v}" for v in range(1, 11) if v != value]
    assert all(len(c) == 1200 for c in curves)
    (failure,) = failures
    assert failure.source == f"{path.name}#Block 1 Value {value}"
    assert "\n" not in failure.message
    return failure.message


@pytest.mark.parametrize("new, keep", [
    (b"59,9512\tabc\t60,1\r\n", False),   # a non-number
    (b"59,9512\t60,1\r\n", False),         # a field missing
    (b"\r\n", False),                       # an empty line instead of the row
    (b"hello world\r\n", True),             # a stray text line
    (b"\r\n", True),                        # an extra empty line
])
def test_fischerscope_broken_row_mid_table_refuses_that_indent(instruments, tmp_path, new, keep):
    path = _fs1_with(instruments, tmp_path, 3, b"60,1", new, keep=keep)
    message = _only_refused(path)
    # Named: the file and indent, the line, its text (the old reader stopped the table
    # there and reported the export "cut short": it never reaches the 300 mN of its HM).
    shown = repr(new.decode().strip())
    assert message.startswith(f"broken.txt#{VALUE3}: broken row in the F/h/t table: "
                              f"line 3138 ({shown})"), message
    assert f"goes on at line 3139 ({600 if keep else 599} more rows)" in message
    with pytest.raises(CurveReadError, match=rf"^broken\.txt#{VALUE3}: broken row"):
        read_curves(path, errors="raise", tests=[VALUE3])


def test_fischerscope_broken_row_late_in_the_unloading_is_named(instruments, tmp_path):
    # The old reader stopped the table at 119.8 s and called the whole file cut short
    # ("the unloading stops at 39.6079 mN"); the row that broke it is what is wrong.
    path = _fs1_with(instruments, tmp_path, 3, b"119,9", b"34,6477\t\t119,9\r\n")
    message = _only_refused(path)
    assert "line 3736 ('34,6477\\t\\t119,9') has an empty field; the table goes on at " \
           "line 3737 (1 more row)" in message


@pytest.mark.parametrize("value, line", [(3, 3737), (10, 12319)])
def test_fischerscope_damaged_last_row_of_a_table_is_refused(instruments, tmp_path, value, line):
    # The last row of indent 3 (before indent 4's header) and of the file (with its
    # line end, so not a cut): "29,99<TAB>NaN<TAB>120" is a damaged row, not a header.
    # The old reader took the 1199 rows before it as the whole curve, without a word.
    path = _fs1_with(instruments, tmp_path, value, b"120", b"29,99\tNaN\t120\r\n")
    message = _only_refused(path, value)
    assert (f"line {line} ('29,99\\tNaN\\t120') has 'NaN' where a number belongs; it is "
            f"the last row of the table") in message


def test_fischerscope_lines_after_a_table_still_end_it(instruments, tmp_path):
    # Empty lines between a table and the next indent's header, and a footer with empty
    # lines at the end of the file, are not rows: every indent is read whole.
    data = _fs1(instruments)
    header = data.index(b"FS1.hap   26.05.2020  15:20:59")
    data = data[:header] + b"\r\n \r\n" + data[header:] + b"\r\nEnd of export\r\n\r\n"
    path = tmp_path / "trailer.txt"
    path.write_bytes(data)
    assert [len(curve) for curve in _strict(path)] == [1200] * 10


def _decimal_points(data: bytes) -> bytes:
    """FS1.txt as a decimal-point export: every decimal comma between digits a point."""
    return re.sub(rb"(\d),(\d)", rb"\1.\2", data)


@pytest.mark.parametrize("points", [True, False])
def test_fischerscope_exponent_values_are_numbers(instruments, tmp_path, points):
    # The program writes %g: a depth below 1e-4 um is "5.2e-05" in a decimal-point
    # export (the old reader refused that indent as a broken row) or "5,2e-05".
    data = _fs1(instruments)
    if points:
        data = _decimal_points(data)
    row = b"0.46198\t0.0331462\t0.3\r\n" if points else b"0,46198\t0,0331462\t0,3\r\n"
    assert data.count(row) == 1  # block 1 value 1, t = 0.3 s
    small = row.replace(b"0.0331462", b"5.2e-05").replace(b"0,0331462", b"5,2e-05")
    path = tmp_path / "exponent.txt"
    path.write_bytes(data.replace(row, small))
    curves = _strict(path)
    assert [len(c) for c in curves] == [1200] * 10
    assert curves[0].depth_nm[2] == pytest.approx(0.052, rel=1e-12)
    assert curves[0].load_mN[2] == 0.46198 and curves[0].time_s[2] == 0.3


def test_fischerscope_two_rows_run_together_refuse_that_indent(instruments, tmp_path):
    # A lost line end mid-table: "0,640628<TAB>0,0397353<TAB>1" and the next row merge
    # into five fields. The old reader took the first three (t = 10.668738 s, the next
    # row's force run into this row's time) and read 1199 rows without a word.
    data = _fs1(instruments)
    end = data.index(b"0,640628\t0,0397353\t1\r\n") + 20
    path = tmp_path / "merged.txt"
    path.write_bytes(data[:end] + data[end + 2:])
    message = _only_refused(path, 1)
    assert message.startswith("merged.txt#Block 1 Value 1: broken row in the F/h/t table: "
                              "line 95 ('0,640628\\t0,0397353\\t10,668738\\t0,0409019\\t1'...) "
                              "has 5 fields, not the three F, h, t; the table goes on at "
                              "line 96 (1189 more rows)"), message


def test_fischerscope_row_with_trailing_empty_fields_is_a_row(instruments, tmp_path):
    data = _fs1(instruments)
    row = b"0,640628\t0,0397353\t1\r\n"
    path = tmp_path / "trailing.txt"
    path.write_bytes(data.replace(row, row[:-2] + b"\t\t\r\n"))
    assert [len(c) for c in _strict(path)] == [1200] * 10


def _two_blocks(instruments) -> bytes:
    """FS1.txt as a two-block export: values 1-5 are block 1, values 6-10 block 2 (as
    its values 1-5), each block's statistics (n = 5) before its first indent; the
    second block's come between indents, after block 1's last table."""
    lines = _fs1(instruments).splitlines(keepends=True)
    starts = [i - 3 for i, line in enumerate(lines) if line.startswith(b"Block : ")]
    statistics = lines[6:38]  # "1<TAB>Number of block", its 10 values, its statistics
    assert statistics[0] == b"1\tNumber of block\r\n"
    assert b"Statistics of block" in statistics[-1]
    assert statistics[13] == b"10\tn\tStatistics of block\r\n"
    statistics[13] = b"5\tn\tStatistics of block\r\n"
    del statistics[6:11]  # five values
    second = [statistics[0].replace(b"1\t", b"2\t")] + statistics[1:]
    rest = b"".join(lines[starts[5]:])
    for value in range(6, 11):
        rest = rest.replace(b"Block : 1   Value : %d\n" % value,
                            b"Block : 2   Value : %d\n" % (value - 5))
    return (b"".join(lines[:6] + statistics + lines[38:starts[5]] + second) + rest)


def test_fischerscope_next_blocks_statistics_between_indents_end_the_table(instruments,
                                                                         tmp_path):
    # Block 2's value rows ("3928,59<TAB>44,652<TAB>6,01398<TAB>HM<TAB>x<TAB>y") after
    # block 1's last table are not rows of that table: the old reader refused
    # Block 1 Value 5 as broken at the "2<TAB>Number of block" line.
    path = tmp_path / "twoblocks.txt"
    path.write_bytes(_two_blocks(instruments))
    curves = _strict(path)
    assert [c.name for c in curves] == ([f"Block 1 Value {v}" for v in range(1, 6)]
                                        + [f"Block 2 Value {v}" for v in range(1, 6)])
    assert [len(c) for c in curves] == [1200] * 10


def test_fischerscope_second_block_short_of_its_count_reports_the_missing_indent(
        instruments, tmp_path):
    # Block 2's own statistics (between indents) count its indents too.
    data = _two_blocks(instruments)
    path = tmp_path / "twoblocks.txt"
    path.write_bytes(data[:data.rindex(b"FS1.hap   ")])
    curves, failures = _collect(path)
    assert len(curves) == 9
    (failure,) = failures
    assert failure.source == "twoblocks.txt#Block 2 Value 5"
    assert "5 values in block 2" in failure.message and "holds 4" in failure.message


# ------------------------------------------------------------------- Hysitron .hld
def _hld_with(instruments, tmp_path, new: bytes | None) -> Path:
    """experiment_c.hld with line 1001 (a test-section row) replaced by `new`."""
    lines = (instruments / HLD).read_bytes().split(b"\n")
    row = lines[1000]
    assert row.startswith(b"5.973082\t1294.334522\t2722.868146\t")
    fields = row.rstrip(b"\r").split(b"\t")
    lines[1000] = new if new is not None else b"\t".join(fields[:2] + fields[3:]) + b"\r"
    path = tmp_path / "broken.hld"
    path.write_bytes(b"\n".join(lines))
    return path


@pytest.mark.parametrize("new, expected", [
    # The old reader skipped a row short of its depth and load (2603 points) ...
    (b"5.973082\r", r"line 1001 \('5\.973082'\) of section 'Test Data Points' has 1 of the "
                    r"8 fields of its header \(line 13\)"),
    # ... and read a row with a field lost shifted: LoadCell_nm as Force_uN.
    (None, r"line 1001 \('5\.973082\\t1294\.334522\\t3485\.248930.*'\.\.\.\) of section "
           r"'Test Data Points' has 7 of the 8 fields"),
    # An empty line was called a cut ("announces 2604 rows but only 987 follow").
    (b"\r", r"line 1001, row 988 of the 2604 that section 'Test Data Points' \(line 12\) "
            r"announces, is empty"),
])
def test_hld_broken_row_in_the_test_section_is_refused(instruments, tmp_path, new, expected):
    path = _hld_with(instruments, tmp_path, new)
    with pytest.raises(CurveReadError, match=rf"^broken\.hld: broken row: {expected}"):
        read_curves(path)


def test_hld_row_with_an_empty_first_field_is_not_shifted(instruments, tmp_path):
    # Stripping the line before splitting it moved every number one column left: the
    # old reader took the depth 1294.33 nm as the time of that row.
    lines = (instruments / HLD).read_bytes().split(b"\n")
    lines[1000] = b"\t" + lines[1000].split(b"\t", 1)[1]
    path = tmp_path / "broken.hld"
    path.write_bytes(b"\n".join(lines))
    with pytest.raises(CurveReadError, match=r"^broken\.hld: empty cell in line 1001, field 1 "
                                             r"\(column 'Time_s'\)"):
        read_curves(path)


# ------------------------------------------- formats that already refused (regressions)
def test_triboscan_non_number_mid_table_is_refused_and_its_empty_lines_are_kept(
        instruments, tmp_path):
    data = (instruments / "hysitron/RobinSteel0000LC.txt").read_bytes()
    lines = data.split(b"\n")
    assert lines[205] == b""  # an empty line the software writes between segments
    spoilt = list(lines)
    spoilt[1000] = spoilt[1000].replace(b"\t", b"\tx", 1)
    path = tmp_path / "broken.txt"
    path.write_bytes(b"\n".join(spoilt))
    with pytest.raises(CurveReadError, match=r"^broken\.txt: non-numeric value '.*' in line "
                                             r"1001, field 2"):
        read_curves(path)
    # One more empty line in the data: all 5304 rows are still there and counted.
    path.write_bytes(b"\n".join(lines[:1000] + [b""] + lines[1000:]))
    assert [len(curve) for curve in _strict(path)] == [5304]


def test_generic_text_non_number_mid_table_is_refused(tmp_path):
    rows = "\n".join(f"{i},{i * i}" for i in range(20))
    path = tmp_path / "broken.csv"
    path.write_text(f"Depth (nm),Load (mN)\n{rows}\n".replace("\n10,100\n", "\n10,x100\n"))
    with pytest.raises(CurveReadError, match=r"^broken\.csv: non-numeric value 'x100' in line 12"):
        read_curves(path)


def test_micromaterials_broken_member_row_is_refused(instruments, tmp_path):
    source = instruments / "micromaterials/multipleIndentations.zip"
    path = tmp_path / "broken.zip"
    with zipfile.ZipFile(source) as archive, zipfile.ZipFile(path, "w") as out:
        first = archive.infolist()[0]
        for info in archive.infolist():
            data = archive.read(info)
            if info is first:
                lines = data.split(b"\n")
                lines[400] = b"12.5\t300.1\r"  # a field missing
                data = b"\n".join(lines)
            out.writestr(info, data)
    curves, failures = _collect(path)
    assert [len(c) for c in curves] == COMPLETE["micromaterials/multipleIndentations.zip"][1:]
    (failure,) = failures
    assert failure.message == (f"broken.zip#{first.filename}: line 401 is not three numbers: "
                               f"'12.5\\t300.1'")


# ------------------------------------------------------- messages name the path once
def test_no_curve_could_be_read_names_the_file_once(instruments, tmp_path):
    data = _fs1(instruments).replace(b"F\th\tt\r\n", b"F\th\tt\r\nabc\r\n")
    path = tmp_path / "allbroken.txt"
    path.write_bytes(data)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(CurveReadError) as error:
            read_curves(path)
    message = str(error.value)
    assert message.startswith(f"{path}: no curve could be read (Block 1 Value 1: broken row")
    assert message.count(path.name) == 1 and "\n" not in message
    assert "; Block 1 Value 10: broken row" in message
    assert len(caught) == 10
    for warning in caught:  # "skipping allbroken.txt#Block 1 Value n: broken row ..."
        text = str(warning.message)
        assert text.startswith("skipping allbroken.txt#Block 1 Value ") and \
            text.count(path.name) == 1, text


def test_workbook_without_usable_sheets_names_the_file_once(tmp_path):
    main = "http://schemas.openxmlformats.org/spreadsheetml/2006/main"
    rel = "http://schemas.openxmlformats.org/officeDocument/2006/relationships"
    pkg = "http://schemas.openxmlformats.org/package/2006/relationships"
    path = tmp_path / "nodata.xlsx"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("_rels/.rels", f'<Relationships xmlns="{pkg}"><Relationship Id="rId1" '
                         f'Type="{rel}/officeDocument" Target="xl/workbook.xml"/></Relationships>')
        archive.writestr("xl/workbook.xml", f'<workbook xmlns="{main}" xmlns:r="{rel}"><sheets>'
                         f'<sheet name="Notes" sheetId="1" r:id="rId1"/></sheets></workbook>')
        archive.writestr("xl/_rels/workbook.xml.rels", f'<Relationships xmlns="{pkg}">'
                         f'<Relationship Id="rId1" Type="{rel}/worksheet" '
                         f'Target="worksheets/sheet1.xml"/></Relationships>')
        archive.writestr("xl/worksheets/sheet1.xml", f'<worksheet xmlns="{main}"><sheetData>'
                         f'<row r="1"><c r="A1" t="inlineStr"><is><t>Depth (nm)</t></is></c>'
                         f'</row><row r="2"><c r="A2"><v>1</v></c></row>'
                         f'</sheetData></worksheet>')
    with pytest.raises(CurveReadError) as error:
        read_curves(path)
    message = str(error.value)
    assert message.startswith(f"{path}: no 'Test N' sheet and no sheet with depth and load "
                              f"columns (Notes: ")
    assert message.count(path.name) == 1 and "\n" not in message


def test_an_empty_first_field_of_a_tab_separated_row_is_not_shifted_left(tmp_path):
    # Stripping the row's tabs before splitting dropped its empty time field, and the
    # row's depth and load were read as time and depth: a silently wrong row.
    path = tmp_path / "shift.txt"
    path.write_text("Time (s)\tDepth (nm)\tLoad (mN)\tX\n0.1\t1.0\t0.01\t5\n"
                    "0.2\t2.0\t0.02\t5\n\t3.0\t0.03\t5\n0.4\t4.0\t0.04\t5\n")
    with pytest.raises(CurveReadError, match=r"^shift\.txt: empty cell in line 4, field 1 "
                                             r"\(column 'Time \(s\)'\)"):
        read_curves(path, format="text")


def test_an_empty_last_field_of_a_tab_separated_row_keeps_the_row():
    from nanoindent_ase.io.formats.text import split_fields, unpadded

    assert split_fields(unpadded("0.1\t1.0\t0.01\t\r", "\t"), "\t") == ["0.1", "1.0", "0.01", ""]
    assert split_fields(unpadded("  0.1  1.0  ", " "), " ") == ["0.1", "1.0"]
