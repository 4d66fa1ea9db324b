"""KLA/Keysight G200/iNano ``.xlsx`` exports (and plain workbooks with depth/load sheets).

Test sheets are read column-wise from a fast scan of the sheet XML (see
:mod:`nanoindent_ase.io.xlsx_scan`): a 1e6-row sheet stays a few arrays, never a
million Python rows.
"""

from __future__ import annotations

import zipfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..curves import CurveReadError, MeasuredCurve
from ..registry import ReaderOptions, ReadResult
from ..tables import resolve_columns
from ..xlsx import XlsxWorkbook, column_index_to_letters
from ..xlsx_scan import SheetCells
from .base import EMPTY_ZIP_MAGIC, ZIP_MAGIC
from .workbook import curve_from_table, read_kla_workbook

__all__ = ["read_xlsx", "sheet_curve_from_cells", "sniff_xlsx"]


def sniff_xlsx(path: Path, head: bytes) -> bool:
    """A zip archive (broken ones too: the reader reports them, naming the path)."""
    return head.startswith((ZIP_MAGIC, EMPTY_ZIP_MAGIC))


def sheet_curve_from_cells(
    cells: SheetCells, *, source: str, name: str, sheet: str, options: ReaderOptions,
    metadata: Mapping[str, object], **curve_options,
) -> MeasuredCurve:
    """One sheet: names in the first row, units in the second if it holds only text."""
    return curve_from_table(_sheet_table(cells, source=source, sheet=sheet, options=options),
                  source=source, name=name, sheet=sheet, metadata=metadata, **curve_options)


def _sheet_table(cells: SheetCells, *, source: str, sheet: str, options: ReaderOptions):
    """``(columns, numbers, texts, row_ids)`` of one sheet's cells (see curve_from_columns)."""
    text_rows = np.array([row for row, *_ in cells.typed], dtype=np.int64)
    if cells.rows.size + text_rows.size == 0:
        raise CurveReadError(f"{source}: the sheet is empty; expected a header row and data")
    header_row = int(min(cells.rows.min(initial=2**31 - 1), text_rows.min(initial=2**31 - 1)))
    later = [int(part[part > header_row].min()) for part in (cells.rows, text_rows)
             if np.any(part > header_row)]
    second_row = min(later) if later else None
    width = int(max(cells.columns.max(initial=-1),
                    max((column for _, column, *_ in cells.typed), default=-1))) + 1
    names: list[object] = [None] * width
    second: dict[int, object] = {}
    for row, column, _, value in cells.typed:
        if row == header_row:
            names[column] = value
        elif row == second_row:
            second[column] = value
    for column, value in zip(
                                  cells.columns[cells.rows == header_row],
                                  cells.values[cells.rows == header_row]):
        names[int(column)] = f"{value:g}"
    numbers_in_second = second_row is not None and bool(np.any(cells.rows == second_row))
    units = None
    first_data = header_row + 1
    if second and not numbers_in_second and all(isinstance(v, str) for v in second.values()):
        units = [second.get(column) for column in range(width)]
        first_data = second_row + 1  # type: ignore[operator]
    columns = resolve_columns(
        names, units, source=source, units_override=options.units,
        locate_column=lambda column: f"sheet {sheet!r} column {column_index_to_letters(column)}",
    )
    last_row = int(max(cells.rows.max(initial=0), text_rows.max(initial=0)))
    size = max(last_row - first_data + 1, 0)
    row_ids = np.arange(first_data, first_data + size)
    wanted = set(columns.index.values())
    numbers: dict[int, np.ndarray] = {}
    data = cells.rows >= first_data
    for column in wanted:
        array = np.full(size, np.nan)
        mask = data & (cells.columns == column)
        array[cells.rows[mask] - first_data] = cells.values[mask]
        numbers[column] = array
    texts: dict[int, dict[int, str]] = {}
    for row, column, _, value in cells.typed:
        if row >= first_data and column in wanted:
            texts.setdefault(column, {})[row - first_data] = str(value)
    return columns, numbers, texts, row_ids


def read_xlsx(path: Path, options: ReaderOptions) -> ReadResult:
    """Every test of a KLA workbook."""
    try:
        workbook = XlsxWorkbook(path)
    except zipfile.LargeZipFile as exc:  # pragma: no cover - zip64 is supported
        raise CurveReadError(f"{path}: {exc}") from None
    with workbook:
        return read_kla_workbook(
            path, options, sheet_names=workbook.sheet_names, rows_of=workbook.read_sheet,
            fmt="kla-xlsx",
            # The sheet's cells are freed once its columns are taken out, before the
            # curve is built (a 1e6-row sheet: 48 MB less at the peak).
            curve_of=lambda sheet, *, source, options, **kw: curve_from_table(
                _sheet_table(workbook.read_cells(sheet), source=source, sheet=sheet,
                             options=options),
                source=source, sheet=sheet, **kw),
        )
