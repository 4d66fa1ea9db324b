"""The KLA/Agilent multi-sheet layout, for any workbook reader (xlsx or xls).

A workbook is read through two callables: the sheet names in order, and the rows of
one sheet as ``{row_number: {column_index: value}}`` (1-based rows, 0-based columns).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from ..curves import CurveReadError, MeasuredCurve
from ..registry import ReaderOptions, ReadResult
from ..tables import curve_from_columns, curve_from_rows, resolve_columns
from ..xlsx import column_index_to_letters
from .base import collect_tests, without_file
from .kla import SUMMARY_SHEETS, TEST_SHEET, info_for_test, metadata_for_test, per_test_table

__all__ = ["curve_from_table", "read_kla_workbook", "sheet_curve"]

Rows = Mapping[int, Mapping[int, object]]


def sheet_curve(
    rows: Rows, *, source: str, name: str, sheet: str, options: ReaderOptions,
    metadata: Mapping[str, object], **curve_options,
) -> MeasuredCurve:
    """One KLA-style sheet: names in the first row, units in the second if it holds text."""
    row_numbers = sorted(rows)
    if not row_numbers:
        raise CurveReadError(f"{source}: the sheet is empty; expected a header row and data")
    header_row = row_numbers[0]
    width = max((max(cells) + 1 for cells in rows.values() if cells), default=0)

    def dense(cells: Mapping[int, object]) -> list[object]:
        return [cells.get(column) for column in range(width)]

    names = dense(rows[header_row])
    data_start = 1
    units = None
    if len(row_numbers) > 1:
        second = rows[row_numbers[1]]
        if second and all(isinstance(value, str) for value in second.values()):
            units = dense(second)
            data_start = 2
    columns = resolve_columns(
        names, units, source=source, units_override=options.units,
        locate_column=lambda column: f"sheet {sheet!r} column {column_index_to_letters(column)}",
    )
    data = ((number, dense(rows[number])) for number in row_numbers[data_start:])
    return curve_from_rows(
        columns, data, source=source, name=name, metadata=metadata,
        locate=lambda row, column: f"sheet {sheet!r} cell {column_index_to_letters(column)}{row}",
        **curve_options,
    )


def curve_from_table(table, *, source: str, name: str, sheet: str,
                     metadata: Mapping[str, object], **curve_options) -> MeasuredCurve:
    """The curve of one sheet's ``(columns, numbers, texts, row_ids)`` (column-wise)."""
    columns, numbers, texts, row_ids = table
    return curve_from_columns(
        columns, numbers, texts, row_ids, source=source, name=name, metadata=metadata,
        locate=lambda row, column: f"sheet {sheet!r} cell {column_index_to_letters(column)}{row}",
        **curve_options,
    )


def _summaries(names: Sequence[str], rows_of: Callable[[str], Rows]):
    summaries: dict[str, dict[int, dict[str, object]]] = {}
    for sheet in SUMMARY_SHEETS:
        if sheet in names:
            try:
                summaries[sheet] = per_test_table(rows_of(sheet))
            except CurveReadError as exc:
                warnings.warn(f"ignoring metadata sheet: {exc}", stacklevel=5)
    return summaries


def read_kla_workbook(
    path: Path,
    options: ReaderOptions,
    *,
    sheet_names: Sequence[str],
    rows_of: Callable[[str], Rows],
    fmt: str,
    curve_of: Callable[..., MeasuredCurve] | None = None,
) -> ReadResult:
    """Every ``Test N`` sheet (or, without any, every sheet with depth and load columns)."""
    curve_of = curve_of or (lambda sheet, **kw: sheet_curve(rows_of(sheet), sheet=sheet, **kw))
    seen: set[str] = set()
    for name in sheet_names:
        if name in seen:
            raise CurveReadError(
                f"{path}: two sheets are named {name!r}; sheet names must be unique (rename "
                f"one in the workbook)"
            )
        seen.add(name)
    test_sheets = [name for name in sheet_names if TEST_SHEET.match(name)]
    summaries = _summaries(sheet_names, rows_of) if test_sheets else {}

    def attempt(sheet: str) -> Callable[[], MeasuredCurve]:
        def read() -> MeasuredCurve:
            match = TEST_SHEET.match(sheet)
            metadata = metadata_for_test(summaries, int(match.group(1)) if match else None, fmt)
            return curve_of(
                sheet, source=f"{path.name}#{sheet}", name=sheet, options=options,
                metadata=metadata, info=info_for_test(metadata, "KLA/Agilent"),
            )

        return read

    if test_sheets:
        return collect_tests(path, [(f"{path.name}#{s}", s, attempt(s)) for s in test_sheets],
                             options)
    curves, reasons = [], []
    for sheet in sheet_names:
        try:
            curves.append(attempt(sheet)())
        except CurveReadError as exc:  # named by its sheet: the message names the path once
            reasons.append(f"{sheet}: {without_file(str(exc), path, f'{path.name}#{sheet}')}")
    if not curves:
        raise CurveReadError(
            f"{path}: no 'Test N' sheet and no sheet with depth and load columns "
            f"({'; '.join(reasons)})"
        )
    return ReadResult(tuple(curves))
