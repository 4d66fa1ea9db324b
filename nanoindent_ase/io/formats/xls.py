"""Legacy binary ``.xls`` (BIFF8/OLE2) workbooks of Agilent/MTS Nanoindenter XP/G200.

Read with python-calamine (Rust, about 13x faster than xlrd on these files; the
optional extra ``nanoindent_ase[xls]``).
"""

from __future__ import annotations

import datetime
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..curves import CurveReadError
from ..registry import ReaderOptions, ReadResult
from ..tables import resolve_columns, to_float
from ..xlsx import column_index_to_letters
from .base import OLE2_MAGIC
from .workbook import curve_from_table, read_kla_workbook

__all__ = ["XLS_EXTRA_MESSAGE", "read_xls", "sniff_xls"]

XLS_EXTRA_MESSAGE = (
    "reading .xls needs the optional extra: pip install 'nanoindent_ase[xls]' (python-calamine)"
)


def sniff_xls(path: Path, head: bytes) -> bool:
    """An OLE2 compound file."""
    return head.startswith(OLE2_MAGIC)


def _cell(value: object) -> object:
    if isinstance(value, (datetime.date, datetime.time, datetime.timedelta)):
        return value.isoformat() if hasattr(value, "isoformat") else str(value)
    return value


def _is_empty(value: object) -> bool:
    return value is None or (isinstance(value, str) and not value.strip())


def _column(data: Sequence[Sequence[object]], column: int) -> tuple[np.ndarray, dict[int, str]]:
    """One column of the data rows: floats (NaN for empty) and its text cells by position.

    Cells are taken as :func:`~nanoindent_ase.io.tables.curve_from_rows` takes them:
    numbers, and text that is a plain number, are numbers; blank text is empty; other
    text, booleans and dates are text (an error in a depth or load column).
    """
    values = [row[column] if column < len(row) else None for row in data]
    numbers = np.array([value if type(value) is float else math.nan for value in values])
    texts: dict[int, str] = {}
    for position in np.flatnonzero(np.isnan(numbers)).tolist():
        value = values[position]
        if type(value) is float or _is_empty(value):
            continue
        value = _cell(value)
        try:
            number = to_float(value)
        except ValueError:
            texts[position] = str(value).strip() if isinstance(value, str) else str(value)
            continue
        if number is not None:
            numbers[position] = number
    return numbers, texts


def _sheet_table(table: Sequence[Sequence[object]], *, source: str, sheet: str,
                 options: ReaderOptions):
    """``(columns, numbers, texts, row_ids)`` of a sheet given as calamine's rows.

    Names in the first non-empty row, units in the next if it holds only text; only
    the columns the curve uses are converted, column by column.
    """
    filled = (index for index, row in enumerate(table)
              if any(not _is_empty(value) for value in row))
    header = next(filled, None)
    if header is None:
        raise CurveReadError(f"{source}: the sheet is empty; expected a header row and data")
    second = next(filled, None)
    names = [None if _is_empty(value) else _cell(value) for value in table[header]]
    units = None
    first_data = header + 1
    if second is not None:
        row = [None if _is_empty(value) else _cell(value) for value in table[second]]
        if all(isinstance(value, str) for value in row if value is not None):
            units, first_data = row, second + 1
    columns = resolve_columns(
        names, units, source=source, units_override=options.units,
        locate_column=lambda column: f"sheet {sheet!r} column {column_index_to_letters(column)}",
    )
    data = table[first_data:]
    numbers: dict[int, np.ndarray] = {}
    texts: dict[int, dict[int, str]] = {}
    for column in set(columns.index.values()):
        numbers[column], column_texts = _column(data, column)
        if column_texts:
            texts[column] = column_texts
    row_ids = np.arange(first_data + 1, len(table) + 1)  # 1-based row numbers
    return columns, numbers, texts, row_ids


def read_xls(path: Path, options: ReaderOptions) -> ReadResult:
    """Every test of an Agilent/MTS workbook."""
    try:
        import python_calamine  # optional extra, only needed for legacy binary workbooks
    except ImportError:
        raise ImportError(f"{path}: {XLS_EXTRA_MESSAGE}") from None
    try:
        book = python_calamine.CalamineWorkbook.from_path(str(path))
        names = list(book.sheet_names)
    except Exception as exc:  # calamine raises its own error types for broken files
        raise CurveReadError(f"{path}: not a readable .xls workbook ({exc})") from None

    def table_of(sheet: str) -> Sequence[Sequence[object]]:
        try:
            return book.get_sheet_by_name(sheet).to_python(skip_empty_area=False)
        except Exception as exc:
            raise CurveReadError(f"{path}: sheet {sheet!r} cannot be read ({exc})") from None

    def rows_of(sheet: str) -> dict[int, dict[int, object]]:
        table = table_of(sheet)
        rows: dict[int, dict[int, object]] = {}
        for row_index, row in enumerate(table):
            cells = {column: _cell(value) for column, value in enumerate(row)
                     if value not in ("", None)}
            if cells:
                rows[row_index + 1] = cells
        return rows

    try:
        return read_kla_workbook(
            path, options, sheet_names=names, rows_of=rows_of, fmt="kla-xls",
            curve_of=lambda sheet, *, source, options, **kw: curve_from_table(
                _sheet_table(table_of(sheet), source=source, sheet=sheet, options=options),
                source=source, sheet=sheet, **kw),
        )
    finally:
        close = getattr(book, "close", None)
        if close is not None:
            close()
