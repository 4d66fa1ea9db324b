"""The vectorised worksheet scan (io/xlsx_scan.py, io/xlsx_numbers.py) on hand-written XML.

Each sheet is given as bytes and read through a stream that returns a few bytes at a
time, so chunk boundaries fall inside tags; the expected cells are written out here.
"""

from __future__ import annotations

import numpy as np
import pytest

from nanoindent_ase.io.xlsx_decimals import parse_decimals
from nanoindent_ase.io.xlsx_numbers import PADDING, Tags, integers_until_quote
from nanoindent_ase.io.xlsx_scan import ScanFallback, scan_sheet

HEAD = b'<worksheet xmlns="http://schemas.openxmlformats.org/spreadsheetml/2006/main"><sheetData>'
TAIL = b"</sheetData></worksheet>"


class Stream:
    """`read(n)` returning at most `step` bytes (the scan must cope with short reads)."""

    def __init__(self, data: bytes, step: int):
        self.data, self.step, self.position = data, step, 0

    def read(self, size: int = -1) -> bytes:
        out = self.data[self.position:self.position + self.step]
        self.position += len(out)
        return out


def scan(body: bytes, step: int = 1 << 20):
    return scan_sheet(Stream(HEAD + body + TAIL, step))


NUMBERS = ["0", "-0", "1.5", "+3", ".25", "7.", "0.1000000000000000055511151231257827",
           "123.456789012345", "1.0000000000000001E-3", "-2.5e+10", "9007199254740993",
           "00012.500", "1e308"]


def _sheet(texts: list[str]) -> bytes:
    rows = []
    for number, text in enumerate(texts, 1):
        rows.append(f'<row r="{number}"><c r="A{number}" s="1"><v>{text}</v></c>'
                    f'<c r="B{number}"><v>{number}</v></c></row>')
    return "".join(rows).encode()


@pytest.mark.parametrize("step", [1 << 20, 7])
def test_numbers_are_read_exactly_as_float_does(step):
    cells = scan(_sheet(NUMBERS), step)
    order = np.lexsort((cells.columns, cells.rows))
    values = cells.values[order].reshape(-1, 2)
    expected = np.array([float(text) for text in NUMBERS])
    assert np.array_equal(values[:, 0].view(np.int64), expected.view(np.int64))
    assert values[:, 1].tolist() == list(range(1, len(NUMBERS) + 1))
    assert cells.rows[order].tolist() == [r for r in range(1, len(NUMBERS) + 1) for _ in "AB"]
    assert cells.columns[order].tolist() == [0, 1] * len(NUMBERS)


def test_a_numeric_cell_holding_text_names_the_cell():
    with pytest.raises(ValueError) as caught:
        scan(_sheet(["1", "2", "x7"]))
    assert caught.value.args == ("A3", "x7")


def test_multi_letter_columns_take_rows_from_the_references():
    body = b'<row r="4"><c r="AB4"><v>1</v></c><c r="C4"><v>2</v></c></row>'
    cells = scan(body)
    assert sorted(zip(cells.rows.tolist(), cells.columns.tolist(), cells.values.tolist())) == [
        (4, 2, 2.0), (4, 27, 1.0)]


def test_a_row_without_number_does_not_take_the_previous_row_number():
    # The cells of the untagged row say row 2; they must not land in row 1.
    body = b'<row r="1"><c r="A1"><v>1</v></c></row><row><c r="A2"><v>2</v></c></row>'
    cells = scan(body)
    assert cells.rows.tolist() == [1, 2]
    assert cells.values.tolist() == [1.0, 2.0]


def test_values_not_one_per_cell_go_to_the_xml_parser():
    # Two values in B1 and none in A1: pairing them in order would put 1 into A1.
    body = b'<row r="1"><c r="A1"></c><c r="B1"><v>1</v><v>2</v></c></row>'
    with pytest.raises(ScanFallback):
        scan(body)


def test_typed_cells_are_kept_apart_from_the_numbers():
    body = (b'<row r="1"><c r="A1" t="s"><v>0</v></c><c r="B1" t="s"><v>1</v></c></row>'
            b'<row r="2"><c r="A2"><v>2.5</v></c><c r="B2"><v>-1</v></c></row>')
    cells = scan(body)
    assert cells.rows.tolist() == [2, 2]
    assert cells.values.tolist() == [2.5, -1.0]
    assert cells.typed == [(1, 0, "s", "0"), (1, 1, "s", "1")]


def test_integers_until_quote_refuses_non_digits():
    text = b'<row r="12"><row r="3x"><row r="">'
    buffer = np.frombuffer(text + bytes(PADDING), dtype=np.uint8)
    tags = Tags(buffer)
    starts = tags.opening + 8
    assert integers_until_quote(buffer, starts[:1]).tolist() == [12]
    assert integers_until_quote(buffer, starts[:2]) is None
    assert integers_until_quote(buffer, starts[2:]) is None


def _fields(texts: list[bytes]) -> np.ndarray:
    width = max(max(len(text) for text in texts), 1)
    return np.array(texts, dtype=f"S{width}").view(np.uint8).reshape(len(texts), width).copy()


def test_plain_decimals_are_converted_as_float_does():
    # random decimals written as instruments and spreadsheets write them, and edge cases
    rng = np.random.default_rng(12)
    texts = []
    for _ in range(20000):
        x = rng.normal() * 10.0 ** int(rng.integers(-9, 9))
        digits = int(rng.integers(0, 18))
        texts += [repr(x).encode(), f"{x:.{digits}f}".encode(), f"{x:.15g}".encode()]
    texts += [b"0", b"-0", b"7.", b"-.5", b"00012.500", b"9007199254740991",
              b"9007199254740993", b"0.1000000000000000055511151231257827", b"1e5", b"+3",
              b" 1", b"1..2", b"--1", b"1-", b".", b"-", b"", b"inf", b"1\x002"]
    values, fast = parse_decimals(_fields(texts))
    for text, value, on_fast_path in zip(texts, values, fast):
        if on_fast_path:
            expected = float(text)
            assert value == expected and np.signbit(value) == np.signbit(expected), text
        else:
            assert np.isnan(value), text
    # 15 significant digits without an exponent (what KLA exports write) are never left out
    plain = [i for i, text in enumerate(texts[:60000]) if i % 3 == 2 and b"e" not in text]
    assert len(plain) > 10000 and fast[plain].all()
    # what the fast path must leave to a general parser
    rest = dict(zip(texts, fast))
    for text in (b"1e5", b"+3", b" 1", b"1..2", b"--1", b"1-", b".", b"-", b"", b"inf",
                 b"1\x002", b"9007199254740993"):
        assert not rest[text], text
    assert rest[b"9007199254740991"] and rest[b"-.5"] and rest[b"-0"]


def test_the_tungsten_sheets_agree_with_python_calamine(tungsten_curves):
    # an independent reader of the same workbook: every number the same double
    calamine = pytest.importorskip("python_calamine")
    from conftest import TUNGSTEN_WORKBOOK

    book = calamine.CalamineWorkbook.from_path(str(TUNGSTEN_WORKBOOK))
    for curve in tungsten_curves:
        rows = book.get_sheet_by_name(curve.name).to_python()
        names = [str(name).strip().upper() for name in rows[0]]
        table = [row for row in rows[2:] if row[names.index("DEPTH")] != ""]
        for name, array in (("DEPTH", curve.depth_nm), ("LOAD", curve.load_mN),
                            ("TIME", curve.time_s)):
            column = np.array([row[names.index(name)] for row in table], dtype=float)
            assert np.array_equal(column, array), (curve.name, name)


def test_an_inline_string_the_typed_expression_misses_is_not_dropped():
    # attributes in another order: not matched as a typed cell, and without a <v> it
    # breaks the one-value-per-cell alignment, so the XML parser reads the chunk
    body = (b'<row r="1"><c t="inlineStr" r="A1"><is><t>Depth</t></is></c>'
            b'<c r="B1"><v>2</v></c></row><row r="2"><c r="A2"><v>1.5</v></c>'
            b'<c r="B2"><v>3</v></c></row>')
    with pytest.raises(ScanFallback):
        scan(body)
