"""Hostile and broken files: bombs, bad indices, duplicate sheets, garbage, truncation.

Every failure is one CurveReadError naming the path (never a zipfile, XML or numpy
traceback). Bombs are made on the fly and kept small.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

from nanoindent_ase.io import (
    CurveReadError,
    Cycle,
    InstrumentInfo,
    MeasuredCurve,
    Segment,
    detect_format,
    detect_segments,
    read_curves,
)
from nanoindent_ase.io.readers import register_reader, registered_readers, unregister_reader
from nanoindent_ase.io.xlsx import XlsxWorkbook
from nanoindent_ase.io.ziplimits import ZipLimits

MAIN = "http://schemas.openxmlformats.org/spreadsheetml/2006/main"
REL = "http://schemas.openxmlformats.org/officeDocument/2006/relationships"
PKG = "http://schemas.openxmlformats.org/package/2006/relationships"


def _workbook(path: Path, sheets: list[tuple[str, str]], strings: bytes | None = None) -> Path:
    """An xlsx with the given (name, sheetData XML) sheets and raw shared-strings XML."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("_rels/.rels", f'<?xml version="1.0"?><Relationships xmlns="{PKG}">'
                         f'<Relationship Id="rId1" Type="{REL}/officeDocument" '
                         f'Target="xl/workbook.xml"/></Relationships>')
        entries = "".join(f'<sheet name="{n}" sheetId="{i}" r:id="rId{i}"/>'
                          for i, (n, _) in enumerate(sheets, 1))
        archive.writestr("xl/workbook.xml", f'<?xml version="1.0"?><workbook xmlns="{MAIN}" '
                         f'xmlns:r="{REL}"><sheets>{entries}</sheets></workbook>')
        rels = "".join(f'<Relationship Id="rId{i}" Type="{REL}/worksheet" '
                       f'Target="worksheets/sheet{i}.xml"/>' for i in range(1, len(sheets) + 1))
        archive.writestr("xl/_rels/workbook.xml.rels",
                         f'<?xml version="1.0"?><Relationships xmlns="{PKG}">{rels}'
                         f'</Relationships>')
        for i, (_, data) in enumerate(sheets, 1):
            archive.writestr(f"xl/worksheets/sheet{i}.xml",
                             f'<?xml version="1.0"?><worksheet xmlns="{MAIN}"><sheetData>'
                             f'{data}</sheetData></worksheet>')
        if strings is not None:
            with archive.open("xl/sharedStrings.xml", "w") as stream:
                stream.write(strings)
    return path


def _test_sheet(rows: int = 5, header_index: str = "0") -> str:
    cells = [f'<row r="1"><c r="A1" t="s"><v>{header_index}</v></c>'
             f'<c r="B1" t="s"><v>1</v></c></row>']
    cells += [f'<row r="{r}"><c r="A{r}"><v>{r}</v></c><c r="B{r}"><v>{r * r}</v></c></row>'
              for r in range(2, rows + 2)]
    return "".join(cells)


_STRINGS = f'<sst xmlns="{MAIN}"><si><t>Depth (nm)</t></si><si><t>Load (mN)</t></si></sst>'


def test_a_plain_sheet_reads(tmp_path):
    (curve,) = read_curves(_workbook(tmp_path / "ok.xlsx", [("Test 1", _test_sheet())],
                                     _STRINGS.encode()))
    np.testing.assert_array_equal(curve.depth_nm, [2, 3, 4, 5, 6])
    np.testing.assert_array_equal(curve.load_mN, [4, 9, 16, 25, 36])


def test_shared_strings_bomb_is_refused_quickly(tmp_path):
    # 16 MB of one repeated string compress about 1000x: refused by the ratio limit.
    body = b"<si><t>" + b"a" * (16 << 20) + b"</t></si>"
    bomb = _workbook(tmp_path / "bomb.xlsx", [("Test 1", _test_sheet())],
                     f'<sst xmlns="{MAIN}">'.encode() + body + b"</sst>")
    assert bomb.stat().st_size < 100_000
    with pytest.raises(CurveReadError, match=r"bomb\.xlsx.*sharedStrings\.xml.*(bomb|limit)"):
        read_curves(bomb)


def test_shared_strings_size_limit(tmp_path):
    body = b"".join(b"<si><t>%d</t></si>" % i for i in range(200_000))
    path = _workbook(tmp_path / "big.xlsx", [("Test 1", _test_sheet())],
                     f'<sst xmlns="{MAIN}">'.encode() + body + b"</sst>")
    with pytest.raises(CurveReadError, match=r"big\.xlsx.*sharedStrings.*MB limit"):
        XlsxWorkbook(path, limits=ZipLimits(max_strings_bytes=1 << 20))
    with XlsxWorkbook(path) as workbook:  # within the default limits
        assert workbook.sheet_names == ("Test 1",)


def test_negative_shared_string_index_is_an_error(tmp_path):
    path = _workbook(tmp_path / "neg.xlsx", [("Test 1", _test_sheet(header_index="-1"))],
                     _STRINGS.encode())
    with pytest.raises(CurveReadError, match=r"neg\.xlsx.*cell A1.*shared-string index '-1'"):
        read_curves(path, errors="raise")


def test_two_sheets_of_one_name_are_an_error(tmp_path):
    path = _workbook(tmp_path / "dupe.xlsx", [("Test 1", _test_sheet()),
                                              ("Test 1", _test_sheet(3))], _STRINGS.encode())
    with pytest.raises(CurveReadError, match=r"dupe\.xlsx.*two sheets are named 'Test 1'"):
        read_curves(path)


def test_other_cell_layouts_fall_back_to_the_xml_parser(tmp_path):
    # attribute order s before r, and a namespaced copy: same numbers either way
    rows = "".join(f'<row r="{r}"><c s="0" r="A{r}"><v>{r}</v></c><c r="B{r}" s="1">'
                   f'<v>{2 * r}</v></c></row>' for r in range(2, 7))
    header = '<row r="1"><c r="A1" t="s"><v>0</v></c><c r="B1" t="s"><v>1</v></c></row>'
    (curve,) = read_curves(_workbook(tmp_path / "order.xlsx", [("Test 1", header + rows)],
                                     _STRINGS.encode()))
    np.testing.assert_array_equal(curve.load_mN, 2 * curve.depth_nm)


def test_text_refuses_digit_group_underscores(tmp_path):
    path = tmp_path / "under.csv"
    path.write_text("Depth (nm),Load (mN)\n0,0\n1_000,1\n2,3\n")
    with pytest.raises(CurveReadError, match=r"under\.csv.*'1_000'.*line 3"):
        read_curves(path)


@pytest.mark.parametrize("name", ["agilent/Popin.xls", "micromaterials/multipleIndentations.zip",
                                  "hysitron/experiment_c.hld", "fischerscope/FS1.txt",
                                  "triboscan/grain1_6um_indent01_HL_QS_LC.txt"])
@pytest.mark.parametrize("damage", ["truncate", "garble"])
def test_damaged_real_files_fail_in_one_line(shared_data, tmp_path, name, damage):
    data = (shared_data / "instruments" / name).read_bytes()
    path = tmp_path / Path(name).name
    if damage == "truncate":
        path.write_bytes(data[: len(data) // 3])
    else:  # keep the first 600 bytes (the format is still recognised), then noise
        noise = np.random.default_rng(0).integers(0, 256, len(data) - 600, dtype=np.uint8)
        path.write_bytes(data[:600] + noise.tobytes())
    try:
        curves = read_curves(path, errors="collect")[0]
    except CurveReadError as exc:
        assert path.name in str(exc) and "\n" not in str(exc)
    else:  # some tests of a multi-test file may survive; the rest are reported
        assert all(isinstance(curve, MeasuredCurve) for curve in curves)


def test_garbage_with_magic_bytes(tmp_path):
    for name, magic in (("fake.xls", bytes.fromhex("D0CF11E0A1B11AE1")),
                        ("fake.xlsx", b"PK\x03\x04")):
        path = tmp_path / name
        path.write_bytes(magic + bytes(range(256)) * 8)
        with pytest.raises(CurveReadError, match=name.replace(".", r"\.")):
            read_curves(path)


def test_directory_is_refused(tmp_path):
    with pytest.raises(CurveReadError, match="is a directory"):
        read_curves(tmp_path)


def test_user_registered_reader(tmp_path):
    path = tmp_path / "curve.myfmt"
    path.write_bytes(b"MYFMT\n0 0\n1 1\n2 4\n3 9\n")

    def sniff(p, head):
        return head.startswith(b"MYFMT")

    def read(p, options):
        table = np.loadtxt(p, skiprows=1)
        return [MeasuredCurve(depth_nm=table[:, 0], load_mN=table[:, 1], source=p.name)]

    register_reader("myfmt", sniff, read)
    try:
        assert registered_readers()[0] == "myfmt"
        assert detect_format(path) == "myfmt"
        (curve,) = read_curves(path)
        np.testing.assert_array_equal(curve.load_mN, [0, 1, 4, 9])
        (again,) = read_curves(path, format="myfmt")
        assert again.source == "curve.myfmt"
    finally:
        unregister_reader("myfmt")
    assert "myfmt" not in registered_readers()
    assert detect_format(path) == "text"  # back to the built-in guess
    with pytest.raises(ValueError, match="reader name"):
        register_reader("auto", sniff, read)


# ---------------------------------------------------------------------- segments
def _protocol_curve(noise=0.0005, seed=1):
    """Approach at zero load, load to 1 mN, hold, unload to 0.3, reload to 2, hold, unload,
    drift hold at 0.2 mN, final unload (load vs time, Hertz-like depth)."""
    pieces = [np.zeros(60), np.linspace(0, 1, 200), np.ones(80), np.linspace(1, 0.3, 100),
              np.linspace(0.3, 2, 200), np.full(80, 2.0), np.linspace(2, 0.2, 150),
              np.full(300, 0.2), np.linspace(0.2, 0.0, 40)]
    load = np.concatenate(pieces)
    load = load + np.random.default_rng(seed).normal(0, noise, load.size)
    depth = 50 * np.clip(load, 0, None) ** (2 / 3)
    depth[:60] = np.linspace(-30, 0, 60)
    return MeasuredCurve(depth_nm=depth, load_mN=load, time_s=np.arange(load.size) * 0.1)


def test_detected_segments_of_a_protocol():
    curve = _protocol_curve()
    kinds = [s.kind for s in curve.segments]
    assert kinds == ["approach", "loading", "hold", "unloading", "reloading", "hold",
                     "unloading", "drift", "unloading"]
    bounds = [s.start for s in curve.segments]
    expected = [0, 60, 260, 340, 440, 640, 720, 870, 1170]
    assert np.all(np.abs(np.array(bounds) - expected) <= 12), bounds
    assert len(curve.cycles) == 2  # the final unload out of the drift hold is no cycle
    assert curve.loading_segment().load_mN[0] < 0.01
    assert all(s.source == "detected" for s in detect_segments(curve))


def test_a_surface_marker_in_the_approach_is_overridden():
    curve = _protocol_curve()
    marked = MeasuredCurve(depth_nm=curve.depth_nm, load_mN=curve.load_mN, time_s=curve.time_s,
                           markers={"Surface Index": 0, "End Of Loading Index": 259},
                           source="marked.xlsx#Test 1")
    assert marked.segments[0].kind == "approach"
    loading = marked.segments[1]
    assert loading.kind == "loading" and loading.source == "file" and 50 <= loading.start <= 62
    assert len(marked.notes) == 1 and "before the contact" in marked.notes[0]
    assert "marked.xlsx#Test 1" in marked.notes[0]


def test_segments_survive_take_and_round_trip():
    curve = _protocol_curve()
    part = curve.take(100, 500)
    assert part.segments[0].start == 0 and part.segments[-1].stop == 400
    assert [s.kind for s in part.segments] == ["loading", "hold", "unloading", "reloading"]
    for segment in curve.segments:
        assert Segment.from_dict(segment.to_dict()) == segment
    for cycle in curve.cycles:
        assert Cycle.from_dict(cycle.to_dict()) == cycle
    info = InstrumentInfo(area_coefficients_nm=(24.5, 100.0), sample_poisson=0.3,
                          drift_correction=False)
    assert InstrumentInfo.from_dict(info.to_dict()) == info
    assert info.area_nm2(10.0) == pytest.approx(24.5 * 100 + 100 * 10)
    with pytest.raises(ValueError, match="kind"):
        Segment("press", 0, 3)
    with pytest.raises(ValueError, match="start < stop"):
        Segment("hold", 5, 5)


def test_multi_letter_columns_and_rows_without_numbers(tmp_path):
    header = '<row r="1"><c r="Z1" t="s"><v>0</v></c><c r="AB1" t="s"><v>1</v></c></row>'
    rows = "".join(f'<row r="{r}"><c r="Z{r}"><v>{r}</v></c><c r="AB{r}"><v>{3 * r}</v></c>'
                   f"</row>" for r in range(2, 7))
    (curve,) = read_curves(_workbook(tmp_path / "wide.xlsx", [("Test 1", header + rows)],
                                     _STRINGS.encode()))
    np.testing.assert_array_equal(curve.load_mN, 3 * curve.depth_nm)
    plain = "".join(f'<row><c r="A{r}"><v>{r}</v></c><c r="B{r}"><v>{r + 1}</v></c></row>'
                    for r in range(2, 7))
    header = '<row><c r="A1" t="s"><v>0</v></c><c r="B1" t="s"><v>1</v></c></row>'
    (curve,) = read_curves(_workbook(tmp_path / "norow.xlsx", [("Test 1", header + plain)],
                                     _STRINGS.encode()))
    np.testing.assert_array_equal(curve.load_mN, curve.depth_nm + 1)


def test_a_load_drop_at_a_burst_is_not_an_unloading():
    # displacement control: the load falls by 10 % at a pop-in while the depth jumps on
    depth = np.concatenate([np.linspace(0, 40, 200), np.linspace(40.2, 60, 20),
                            np.linspace(60, 120, 300), np.full(100, 120.0),
                            np.linspace(120, 90, 200)])
    load = np.concatenate([np.linspace(0, 1.0, 200), np.linspace(1.0, 0.9, 20),
                           np.linspace(0.9, 3.0, 300), np.full(100, 3.0),
                           np.linspace(3.0, 0.0, 200)])
    curve = MeasuredCurve(depth_nm=depth, load_mN=load)
    assert [s.kind for s in curve.segments] == ["loading", "hold", "unloading"]
    assert len(curve.loading_segment()) >= 500
