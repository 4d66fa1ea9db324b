"""Truncated instrument exports are refused, not read as shorter curves; a last row
that only lacks its line end (everything the export declares still holding) is left
out with a warning, kept in the curve's notes, rather than refusing a complete file.

Every truncated file is a copy of a real sample file cut in tmp_path (the data files are
never edited). The facts asserted were read from the files: FS1.txt holds 10 indents
("10<TAB>n<TAB>Statistics of block"), each a 1200-row F/h/t table from t = 0.1 s to
120 s in 0.1 s steps, peaking at ~300 mN at t = 117.0 s ("HM 0.2999../117.0/0.0") and
unloading to 10 % ("R = 10% 8 Cycles"); the TriboScan, .hld and NanoTest exports end
every row with a line end.
"""

from __future__ import annotations

import io
import warnings
import zipfile

import pytest

from nanoindent_ase.io import read_curves
from nanoindent_ase.io.curves import CurveReadError

FS1 = "fischerscope/FS1.txt"
LAST = "Block 1 Value 10"


@pytest.fixture(scope="module")
def instruments(shared_data):
    return shared_data / "instruments"


def _quiet(call):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return call()


def _fs1(instruments) -> bytes:
    return (instruments / FS1).read_bytes()


def _row_end_after(data: bytes, time_field: bytes) -> int:
    """Byte offset just past the row of the last block whose time field is `time_field`."""
    block = data.rindex(b"Block : 1   Value : 10")
    row = data.index(b"\t" + time_field + b"\r\n", block)
    return row + len(time_field) + 3


def _check_only_last_refused(path, complete):
    curves, failures = _quiet(lambda: read_curves(path, errors="collect"))
    assert [c.name for c in curves] == [f"Block 1 Value {v}" for v in range(1, 10)]
    assert all(len(c) == 1200 for c in curves)  # the complete indents are untouched
    for curve, whole in zip(curves, complete):
        assert (curve.load_mN == whole.load_mN).all() and (curve.depth_nm == whole.depth_nm).all()
    (failure,) = failures
    assert failure.source == f"{path.name}#{LAST}"
    assert "\n" not in failure.message
    return failure.message


@pytest.fixture(scope="module")
def fs1_complete(instruments):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return read_curves(instruments / FS1)


def test_complete_fischerscope_reads_without_a_warning(fs1_complete):
    assert len(fs1_complete) == 10
    assert all(len(c) == 1200 and c.time_s[-1] == 120.0 for c in fs1_complete)


def test_complete_fischerscope_with_lf_line_ends_is_not_flagged(instruments, tmp_path):
    # A copy whose line ends were converted (CR LF -> LF) is still complete.
    path = tmp_path / "lf.txt"
    path.write_bytes(_fs1(instruments).replace(b"\r\n", b"\n"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert [len(c) for c in read_curves(path)] == [1200] * 10


def test_fischerscope_cut_mid_row_refuses_the_last_indent(instruments, tmp_path, fs1_complete):
    # `head -c N` cutting the last table inside a number: the brief's 1156-of-1200 case.
    data = _fs1(instruments)
    end = _row_end_after(data, b"115,6")
    path = tmp_path / "cut.txt"
    path.write_bytes(data[: end - 4])  # "...\t115" with the ",6\r\n" gone
    message = _check_only_last_refused(path, fs1_complete)
    assert "truncated" in message and "no line end" in message
    with pytest.raises(CurveReadError, match=rf"^cut\.txt#{LAST}: truncated"):
        read_curves(path, errors="raise")
    with pytest.warns(UserWarning, match=rf"skipping cut\.txt#{LAST}: .*truncated"):
        assert len(read_curves(path)) == 9


@pytest.mark.parametrize("last_time, expected", [
    (b"60,1", "never reaches the maximum force"),   # mid-schedule, 5th cycle
    (b"115,6", "never reaches the maximum force"),  # last loading, 1156 rows
    (b"117,1", "unloading stops"),                  # just past the peak
    (b"119,4", "unloading stops"),                  # at 21 % of Fmax, above R = 10 %
])
def test_fischerscope_cut_at_a_row_end_refuses_the_last_indent(
        instruments, tmp_path, fs1_complete, last_time, expected):
    # Whole rows only (no cut number): the block's own HM line and R tell it is short.
    data = _fs1(instruments)
    path = tmp_path / "cut.txt"
    path.write_bytes(data[: _row_end_after(data, last_time)])
    message = _check_only_last_refused(path, fs1_complete)
    assert "truncated" in message and expected in message, message


def test_fischerscope_cut_before_the_last_block_reports_it_missing(
        instruments, tmp_path, fs1_complete):
    data = _fs1(instruments)
    path = tmp_path / "cut.txt"
    path.write_bytes(data[: data.rindex(b"Block : 1   Value : 10")])
    message = _check_only_last_refused(path, fs1_complete)
    assert "missing" in message and "10 values" in message
    curves, failures = _quiet(lambda: read_curves(path, errors="collect", tests=[LAST]))
    assert curves == [] and [f.source for f in failures] == [f"cut.txt#{LAST}"]


def _cut_last_number(data: bytes, keep_end: int) -> bytes:
    """`data` without its final line end and the last `keep_end` characters before it."""
    body = data.rstrip(b"\r\n")
    return body[: len(body) - keep_end]


def _left_out(path, whole, **read):
    """Read `path` (a copy of `whole`'s file without its last row's end): one warning
    naming the row, the same curve without that row, and the warning in its notes."""
    with pytest.warns(UserWarning, match=r"has no line end, so the file may have been cut "
                                         r"inside it; that row is left out") as caught:
        (curve,) = read_curves(path, **read)
    assert len(caught) == 1 and "\n" not in str(caught[0].message)
    assert len(curve) == len(whole) - 1
    assert (curve.load_mN == whole.load_mN[:-1]).all()
    assert (curve.depth_nm == whole.depth_nm[:-1]).all()
    assert str(caught[0].message) in curve.notes
    return str(caught[0].message)


@pytest.mark.parametrize("name", ["triboscan/grain1_6um_indent01_HL_QS_LC.txt",
                                  "hysitron/RobinSteel0000LC.txt"])
@pytest.mark.parametrize("keep_end", [0, 2])
def test_triboscan_last_row_without_its_line_end_is_left_out_with_a_warning(
        instruments, tmp_path, name, keep_end):
    # The row count still matches "Number of Points": only the missing line end tells,
    # and it cannot tell a cut last number (keep_end=2) from a lost line end (0).
    complete = instruments / name
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        (whole,) = read_curves(complete)
    assert whole.metadata["Number of Points"]
    path = tmp_path / "cut.txt"
    path.write_bytes(_cut_last_number(complete.read_bytes(), keep_end))
    assert _left_out(path, whole).startswith("cut.txt: the last row (line ")


def test_complete_fischerscope_without_its_final_line_end_keeps_every_indent(
        instruments, tmp_path, fs1_complete):
    # Everything the export declares still holds (peak, schedule, unloading to R): only
    # the last row is in doubt.
    path = tmp_path / "noend.txt"
    path.write_bytes(_fs1(instruments).rstrip(b"\r\n"))
    with pytest.warns(UserWarning, match=rf"noend\.txt#{LAST}: the last row .* left out"):
        curves = read_curves(path)
    assert [len(c) for c in curves] == [1200] * 9 + [1199]
    assert (curves[-1].load_mN == fs1_complete[-1].load_mN[:-1]).all()
    assert len(curves[-1].notes) == 1 and not any(c.notes for c in curves[:-1])


def test_generic_text_last_row_shorter_than_the_others_is_refused(instruments, tmp_path):
    # RobinSteel's five columns read as generic text; the cut leaves the last row four
    # fields, all the used ones (depth, load, time) still there.
    data = (instruments / "hysitron/RobinSteel0000LC.txt").read_bytes()
    last = data.rstrip(b"\n").rsplit(b"\n", 1)[1]
    fourth_tab = [i for i, c in enumerate(last) if c == 9][3]
    path = tmp_path / "cut.txt"
    path.write_bytes(data[: len(data) - 1 - len(last) + fourth_tab])
    with pytest.raises(CurveReadError, match=r"^cut\.txt: truncated: the last row .* 4 fields, "
                                             r"the table's rows 5"):
        read_curves(path, format="text")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(read_curves(instruments / "hysitron/RobinSteel0000LC.txt",
                               format="text")[0]) == 5304


def test_hld_cut_inside_the_last_row_is_refused(instruments, tmp_path):
    # experiment_c's test section is the file's end and declares 2604 rows: cut inside
    # the last row, the count still holds; the row's missing fields tell.
    complete = instruments / "hysitron/experiment_c.hld"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(read_curves(complete)[0]) == 2604
    path = tmp_path / "cut.hld"
    path.write_bytes(_cut_last_number(complete.read_bytes(), 14))
    with pytest.raises(CurveReadError, match=r"^cut\.hld: truncated: the last row .*fields"):
        read_curves(path)


@pytest.mark.parametrize("keep_end", [0, 3])
def test_hld_last_row_without_its_line_end_is_left_out_with_a_warning(
        instruments, tmp_path, keep_end):
    complete = instruments / "hysitron/experiment_c.hld"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        (whole,) = read_curves(complete)
    path = tmp_path / "cut.hld"
    path.write_bytes(_cut_last_number(complete.read_bytes(), keep_end))
    _left_out(path, whole)


def _rezipped(source, number, change):
    buffer = io.BytesIO()
    with zipfile.ZipFile(source) as archive, zipfile.ZipFile(buffer, "w") as out:
        members = [info for info in archive.infolist() if info.filename.endswith(".txt")]
        for index, info in enumerate(members):
            data = archive.read(info)
            out.writestr(info.filename, change(data) if index == number else data)
    return buffer.getvalue(), members


def test_micromaterials_member_cut_inside_its_last_row_is_refused_alone(instruments, tmp_path):
    # Cut into the last row's fields: fewer than three numbers, that member refused.
    source = instruments / "micromaterials/multipleIndentations.zip"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(read_curves(source)) == 39

    def cut_fields(data):
        body = data.rstrip(b"\r\n")
        return body[: body.rindex(b"\t") if b"\t" in body[-40:] else body.rindex(b" ")]

    path = tmp_path / "cut.zip"
    data, members = _rezipped(source, 5, cut_fields)
    path.write_bytes(data)
    curves, failures = _quiet(lambda: read_curves(path, errors="collect"))
    assert len(curves) == 38
    (failure,) = failures
    assert failure.source == f"cut.zip#{members[5].filename}"
    assert "not three numbers" in failure.message and "truncated" in failure.message


def test_micromaterials_member_without_its_last_line_end_loses_that_row_only(
        instruments, tmp_path):
    source = instruments / "micromaterials/multipleIndentations.zip"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        wholes = read_curves(source)
    path = tmp_path / "cut.zip"
    data, members = _rezipped(source, 5, lambda data: _cut_last_number(data, 2))
    path.write_bytes(data)
    with pytest.warns(UserWarning, match=r"that row is left out") as caught:
        curves = read_curves(path)
    assert len(caught) == 1 and members[5].filename in str(caught[0].message)
    assert [len(c) for c in curves] == [len(w) - (i == 5) for i, w in enumerate(wholes)]
    assert curves[5].notes == (str(caught[0].message),)


# ------------------------------------------- complete files the checks once refused
def _fs1_lines(instruments) -> list[bytes]:
    return _fs1(instruments).splitlines(keepends=True)


def _indent_starts(lines: list[bytes]) -> list[int]:
    """Line index of each indent's first header line ("FS1.hap   26.05.2020  15:17:54",
    three lines above its "Block : 1   Value : v" line)."""
    starts = [i - 3 for i, line in enumerate(lines) if line.startswith(b"Block : ")]
    assert all(lines[i].startswith(b"FS1.hap   ") for i in starts)
    return starts


def _without_indent(instruments, value: int, count: bytes) -> bytes:
    """FS1.txt without indent `value` (its header and table), the statistics' n set to
    `count` ("10<TAB>n<TAB>Statistics of block" in the file)."""
    lines = _fs1_lines(instruments)
    starts = _indent_starts(lines) + [len(lines)]
    kept = lines[:starts[value - 1]] + lines[starts[value]:]
    data = b"".join(kept)
    old = b"\n10\tn\tStatistics of block"
    assert data.count(old) == 1
    return data.replace(old, b"\n" + count + old[3:])


def test_fischerscope_with_an_indent_deleted_and_counted_reads_the_others(
        instruments, tmp_path, fs1_complete):
    # Statistics n = 9 and nine indents (values 1, 2, 4..10 keep their numbers): nothing
    # is missing. The old check compared value numbers ("missing ... count 9 values ...
    # but the file holds 9") and reported Value 3 missing.
    path = tmp_path / "nine.txt"
    path.write_bytes(_without_indent(instruments, 3, b"9"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        curves = read_curves(path)
    assert [c.name for c in curves] == [f"Block 1 Value {v}" for v in (1, 2, *range(4, 11))]
    for curve, whole in zip(curves, fs1_complete[:2] + fs1_complete[3:]):
        assert (curve.load_mN == whole.load_mN).all() and (curve.depth_nm == whole.depth_nm).all()


def test_fischerscope_with_an_indent_deleted_but_counted_reports_that_one(instruments, tmp_path):
    path = tmp_path / "edited.txt"
    path.write_bytes(_without_indent(instruments, 3, b"10"))
    curves, failures = _quiet(lambda: read_curves(path, errors="collect"))
    assert len(curves) == 9
    (failure,) = failures
    assert failure.source == "edited.txt#Block 1 Value 3"
    assert "missing" in failure.message and "10 values in block 1" in failure.message
    assert "holds 9" in failure.message, failure.message


SHARP = b"0.100000/     20.5/      0.0"  # HM: 0.1 N, 20.5 s loading, no creep
_FS_HEAD_CHANGES = [(b"F = ESP n 300.000mN/120s/37s", b"F = 100.000mN/20s/0s"),
                    (b"R = 10% 8 Cycles", b"R = ---")]


def _fischerscope(instruments, tables, designation: bytes) -> bytes:
    """A FISCHERSCOPE export with FS1.txt's head and indent headers (its HM line set to
    `designation`, e.g. b"0.100000/ 20.5/ 0.0") and the given F (mN), h (um), t (s)
    tables, written as the program does (%g, decimal commas, CR LF)."""
    lines = _fs1_lines(instruments)
    starts = _indent_starts(lines)
    head = b"".join(lines[:starts[0]])
    for old, new in _FS_HEAD_CHANGES + [(b"\n10\tn\tStatistics", b"\n%d\tn\tStatistics"
                                         % len(tables))]:
        assert head.count(old) == 1
        head = head.replace(old, new)
    header = lines[starts[0]:next(i for i in range(starts[0], len(lines))
                                  if lines[i] == b"F\th\tt\r\n") + 1]
    out = [head]
    for value, rows in enumerate(tables, 1):
        for line in header:
            if line.startswith(b"HM  "):
                line = b"HM  " + designation + b"=   3928.6\n"
            out.append(line.replace(b"Value : 1", b"Value : %d" % value))
        out += [b"\t".join(b"%g" % x for x in row).replace(b".", b",") + b"\r\n"
                for row in rows]
    return b"".join(out)


def _sharp_peak(until_s: float = 40.0):
    """Load to 100 mN in 20.5 s, no hold, unload in 20 s; sampled each second."""
    rows = []
    for t in range(1, int(until_s) + 1):
        force = 100 * t / 20.5 if t <= 20.5 else 100 - 99.6 * (t - 20.5) / 20
        rows.append((max(force, 0.4), 1.5 * (max(force, 0.4) / 100) ** 0.5, float(t)))
    return rows


def test_fischerscope_coarse_samples_around_a_sharp_peak_are_complete(instruments, tmp_path):
    # Sampled each second, the highest sample is 97.56 mN (t = 20 s) of the 100 mN peak
    # at 20.5 s: one sample's force step (4.88 mN) short, not a cut. The old check
    # (highest sample within 1 % of HM's force) refused both complete indents.
    path = tmp_path / "coarse.txt"
    path.write_bytes(_fischerscope(instruments, [_sharp_peak()] * 2, SHARP))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        curves = read_curves(path)
    assert [len(c) for c in curves] == [40, 40]
    assert max(curves[0].load_mN) == pytest.approx(97.561, abs=1e-3)


@pytest.mark.parametrize("until_s, expected", [(15, "never reaches the maximum force"),
                                               (20, "unloading stops")])
def test_fischerscope_coarse_table_cut_near_its_peak_is_still_refused(
        instruments, tmp_path, until_s, expected):
    tables = [_sharp_peak(), _sharp_peak(until_s)]
    path = tmp_path / "coarse.txt"
    path.write_bytes(_fischerscope(instruments, tables, SHARP))
    curves, failures = _quiet(lambda: read_curves(path, errors="collect"))
    assert [len(c) for c in curves] == [40]
    (failure,) = failures
    assert failure.source == "coarse.txt#Block 1 Value 2"
    assert "truncated" in failure.message and expected in failure.message, failure.message


def _generic(tmp_path, text: str):
    path = tmp_path / "table.txt"
    path.write_bytes(text.encode())
    return path


def test_generic_text_marker_on_some_rows_is_not_a_cut(tmp_path):
    # A marker field (" *") on row 39 of 40: the last row has the header's 3 fields, one
    # fewer than the row before it. The old check called the file cut inside its last row.
    rows = "\n".join(f"{i * 0.1:.3f} {i * 1.5:.3f} {i * 0.01:.4f}" + (" *" if i == 39 else "")
                     for i in range(1, 41))
    path = _generic(tmp_path, f"Time(s) Depth(nm) Load(mN)\n{rows}\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        (curve,) = read_curves(path, format="text")
    assert len(curve) == 40 and curve.depth_nm[-1] == 60.0 and curve.load_mN[-1] == 0.4


def test_generic_text_footer_is_refused_without_calling_the_file_cut(tmp_path):
    rows = "\n".join(f"{i * 0.1:.3f}\t{i * 1.5:.3f}\t{i * 0.01:.4f}" for i in range(1, 41))
    path = _generic(tmp_path, f"Time (s)\tDepth (nm)\tLoad (mN)\n{rows}\nEND\n")
    with pytest.raises(CurveReadError, match=r"^table\.txt: line 42 ") as error:
        read_curves(path, format="text")
    assert "truncated" not in str(error.value) and "cut" not in str(error.value)


def test_generic_text_cut_inside_the_last_row_is_still_refused(tmp_path):
    rows = "\n".join(f"{i * 0.1:.3f}\t{i * 1.5:.3f}\t{i * 0.01:.4f}" for i in range(1, 41))
    path = _generic(tmp_path, f"Time (s)\tDepth (nm)\tLoad (mN)\n{rows}"[:-7])
    with pytest.raises(CurveReadError, match=r"^table\.txt: truncated: the last row \(line 41\) "
                                             r"has 2 fields"):
        read_curves(path, format="text")


# Left after a complete file's last line end by editors and copy tools: not a row.
PADDING = [b" ", b"\t", b"\x0c", b"\x0b", b"\x1a", b"\x00", b"\x1c", b"\r\n\x1a", b" \r\n \x1a"]


@pytest.mark.parametrize("padding", PADDING)
@pytest.mark.parametrize("name", ["triboscan/grain1_6um_indent01_HL_QS_LC.txt",
                                  "hysitron/RobinSteel0000LC.txt", "hysitron/experiment_c.hld"])
def test_padding_after_the_last_row_keeps_every_row(instruments, tmp_path, name, padding):
    # The old TriboScan reader dropped the complete last row with a warning quoting an
    # empty line (or, for Ctrl-Z, called the file cut inside its last row).
    complete = instruments / name
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        (whole,) = read_curves(complete)
        path = tmp_path / ("padded" + complete.suffix)
        path.write_bytes(complete.read_bytes() + padding)
        (curve,) = read_curves(path)
    assert len(curve) == len(whole)
    assert (curve.depth_nm == whole.depth_nm).all() and (curve.load_mN == whole.load_mN).all()


@pytest.mark.parametrize("padding", PADDING + [b"End of report", b"\r\nEnd of report"])
def test_padding_or_a_footer_after_the_last_fischerscope_row_keeps_every_indent(
        instruments, tmp_path, fs1_complete, padding):
    # The old reader took the padding (or the unended footer) for a cut last row and
    # warned that it was left out.
    path = tmp_path / "padded.txt"
    path.write_bytes(_fs1(instruments) + padding)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        curves = read_curves(path)
    assert [len(c) for c in curves] == [1200] * 10
    assert (curves[-1].load_mN == fs1_complete[-1].load_mN).all()


@pytest.mark.parametrize("padding", [b"\x1a", b"\r\n\x1a", b" ", b"\x0c"])
def test_padding_after_a_nanotest_member_keeps_every_row(instruments, tmp_path, padding):
    # Ctrl-Z after the last row was "not three numbers ... (truncated)" before.
    source = instruments / "micromaterials/multipleIndentations.zip"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        wholes = read_curves(source)
        path = tmp_path / "padded.zip"
        data, _ = _rezipped(source, 5, lambda data: data + padding)
        path.write_bytes(data)
        curves = read_curves(path)
    assert [len(c) for c in curves] == [len(w) for w in wholes]
    assert (curves[5].depth_nm == wholes[5].depth_nm).all()


def test_unended_last_row_before_padding_is_still_left_out(instruments, tmp_path):
    # The last row's line end is gone and a Ctrl-Z follows: the row may still be cut.
    complete = instruments / "triboscan/grain1_6um_indent01_HL_QS_LC.txt"
    (whole,) = _quiet(lambda: read_curves(complete))
    path = tmp_path / "cut.txt"
    path.write_bytes(_cut_last_number(complete.read_bytes(), 2) + b"\x1a")
    assert "'424.401623\\t2113.936634\\t84.5745'" in _left_out(path, whole)


@pytest.mark.parametrize("name, column", [
    ("triboscan/grain1_6um_indent01_HL_QS_LC.txt", 0),  # Depth (nm), Load (uN), Time (s)
    ("hysitron/RobinSteel0000LC.txt", 0),
    ("hysitron/experiment_c.hld", 1),                   # Time_s, Disp_nm, Force_uN, ...
    ("hysitron/Exp-50mN_0000.hld", 1),
])
def test_complete_files_keep_their_last_row(instruments, name, column):
    # The depth of the file's last line (read here by splitting it) ends the curve.
    path = instruments / name
    last = path.read_bytes().rstrip(b"\r\n").replace(b"\r", b"\n").rsplit(b"\n", 1)[1]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        (curve,) = read_curves(path)
    assert curve.depth_nm[-1] == float(last.split(b"\t")[column])
