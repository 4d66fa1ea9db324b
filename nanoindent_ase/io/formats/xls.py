"""Legacy binary ``.xls`` (BIFF8/OLE2) workbooks of Agilent/MTS Nanoindenter XP/G200.

Read with python-calamine (Rust, about 13x faster than xlrd on these files; the
optional extra ``nanoindent_ase[xls]``).
"""

from __future__ import annotations

import datetime
from pathlib import Path

from ..curves import CurveReadError
from ..registry import ReaderOptions, ReadResult
from .base import OLE2_MAGIC
from .workbook import read_kla_workbook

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

    def rows_of(sheet: str) -> dict[int, dict[int, object]]:
        try:
            table = book.get_sheet_by_name(sheet).to_python(skip_empty_area=False)
        except Exception as exc:
            raise CurveReadError(f"{path}: sheet {sheet!r} cannot be read ({exc})") from None
        rows: dict[int, dict[int, object]] = {}
        for row_index, row in enumerate(table):
            cells = {column: _cell(value) for column, value in enumerate(row)
                     if value not in ("", None)}
            if cells:
                rows[row_index + 1] = cells
        return rows

    try:
        return read_kla_workbook(path, options, sheet_names=names, rows_of=rows_of,
                                 fmt="kla-xls")
    finally:
        close = getattr(book, "close", None)
        if close is not None:
            close()
