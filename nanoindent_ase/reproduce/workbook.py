"""The first tests of a KLA workbook, read without scanning the sheets of the others.

``nanoindent reproduce --quick`` fits 3 of the 14 tungsten tests; reading all 14 sheets
(:func:`nanoindent_ase.io.read_curves`) is most of its computing time. :func:`read_first_tests`
gives the same curves as ``read_curves(path)[:count]`` for a workbook of ``Test N`` sheets
(the summary sheets that describe the tests are kept), reading only their sheets.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["read_first_tests"]


def read_first_tests(path, count: int) -> list:
    """The first ``count`` ``Test N`` sheets of the KLA ``.xlsx`` workbook at ``path``.

    Parameters
    ----------
    path : str or Path
        A KLA/Keysight ``.xlsx`` export with ``Test N`` sheets.
    count : int
        How many tests, in the workbook's order (all if it holds fewer).

    Returns
    -------
    list of MeasuredCurve
        As :func:`nanoindent_ase.io.read_curves` reads them (bad tests skipped with a
        warning).
    """
    from ..io.formats.kla import TEST_SHEET
    from ..io.formats.workbook import read_kla_workbook
    from ..io.formats.xlsx import sheet_curve_from_cells
    from ..io.registry import ReaderOptions
    from ..io.xlsx import XlsxWorkbook

    path = Path(path)
    with XlsxWorkbook(path) as workbook:
        names = workbook.sheet_names
        tests = [name for name in names if TEST_SHEET.match(name)][:count]
        kept = [name for name in names if name in tests or not TEST_SHEET.match(name)]
        result = read_kla_workbook(
            path, ReaderOptions(), sheet_names=kept, rows_of=workbook.read_sheet,
            fmt="kla-xlsx",
            curve_of=lambda sheet, *, source, options, **kw: sheet_curve_from_cells(
                workbook.read_cells(sheet), source=source, sheet=sheet, options=options,
                **kw))
    return list(result.curves)
