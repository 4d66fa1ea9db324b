"""A small read-only ``.xlsx`` reader built on :mod:`zipfile` and :mod:`xml.etree`.

Only what instrument exports need: sheet names, shared strings, and cell values of
types ``s`` (shared string), ``n`` (number), ``str`` (formula string), ``inlineStr``,
``b`` (boolean), ``e`` (error, returned as its text) and ``d`` (ISO date, as text).
Formulas are not evaluated; the cached value is returned. Sheets are parsed one at a
time with ``iterparse`` so a 3.5 MB workbook with 14 data sheets is never held as one
XML tree.
"""

from __future__ import annotations

import posixpath
import xml.etree.ElementTree as ElementTree
import zipfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from .curves import CurveReadError
from .xlsx_cells import (
    cell_reference_to_indices,
    column_index_to_letters,
    column_letters_to_index,
    local_name,
    string_item_text,
)
from .xlsx_scan import ScanFallback, SheetCells, scan_sheet
from .ziplimits import BROKEN_ARCHIVE_ERRORS, DEFAULT_LIMITS, LimitedStream, ZipLimits

__all__ = [
    "XlsxWorkbook",
    "cell_reference_to_indices",
    "column_letters_to_index",
    "column_index_to_letters",
]

_OFFICE_DOCUMENT_REL = "officeDocument"
# Member reads can fail in several ways when an archive is cut short.
_BROKEN_ARCHIVE_ERRORS = BROKEN_ARCHIVE_ERRORS
# Small parts (workbook, relationships) are read whole, up to this size.
_MAX_SMALL_PART = 16 << 20


class XlsxWorkbook:
    """Lazily read sheets of one ``.xlsx`` file.

    Use as a context manager; the archive stays open until exit.

    Parameters
    ----------
    path : str or Path
        The workbook.
    limits : ZipLimits, optional
        Size and compression-ratio limits for the parts (zip bombs are refused).

    Raises
    ------
    CurveReadError
        If the file is not a zip archive, is truncated, lacks the workbook parts, has
        two sheets of one name, or a part is beyond the limits.
    """

    def __init__(self, path: str | Path, *, limits: ZipLimits = DEFAULT_LIMITS):
        self.path = Path(path)
        self.limits = limits
        try:
            self._zip = zipfile.ZipFile(self.path)
        except _BROKEN_ARCHIVE_ERRORS as exc:
            raise CurveReadError(
                f"{self.path}: a zip archive that is broken or truncated ({exc}), so "
                f"neither an .xlsx workbook nor a Micromaterials export can be read from it"
            ) from None
        try:
            self._sheet_parts = self._read_sheet_parts()
            self._shared_strings = self._read_shared_strings()
        except BaseException:
            self._zip.close()
            raise

    # ------------------------------------------------------------------ context
    def __enter__(self) -> XlsxWorkbook:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def close(self) -> None:
        """Close the underlying archive."""
        self._zip.close()

    # ------------------------------------------------------------------ parts
    def _info(self, member: str) -> zipfile.ZipInfo:
        try:
            return self._zip.getinfo(member)
        except KeyError:
            raise CurveReadError(
                f"{self.path}: the .xlsx archive has no part {member!r}; expected a "
                f"spreadsheet written by Excel or an instrument export"
            ) from None

    def _open(self, member: str, limit: int) -> LimitedStream:
        return LimitedStream(self._zip, self._info(member), self.path, limit, self.limits)

    def _read_member(self, member: str) -> bytes:
        chunks: list[bytes] = []
        with self._open(member, _MAX_SMALL_PART) as stream:
            while True:
                chunk = stream.read()
                if not chunk:
                    return b"".join(chunks)
                chunks.append(chunk)

    def _parse_member(self, member: str) -> ElementTree.Element:
        data = self._read_member(member)
        try:
            return ElementTree.fromstring(data)
        except ElementTree.ParseError as exc:
            raise CurveReadError(f"{self.path}: part {member!r} is not valid XML ({exc})") from None

    def _workbook_member(self) -> str:
        # The package-level relationships say where the workbook lives; almost always
        # xl/workbook.xml, which is the fallback.
        if "_rels/.rels" in self._zip.namelist():
            for rel in self._parse_member("_rels/.rels"):
                if rel.get("Type", "").endswith("/" + _OFFICE_DOCUMENT_REL):
                    return rel.get("Target", "xl/workbook.xml").lstrip("/")
        return "xl/workbook.xml"

    def _read_sheet_parts(self) -> dict[str, str]:
        workbook_member = self._workbook_member()
        base = posixpath.dirname(workbook_member)
        rels_member = posixpath.join(base, "_rels", posixpath.basename(workbook_member) + ".rels")
        targets: dict[str, str] = {}
        for rel in self._parse_member(rels_member):
            target = rel.get("Target", "")
            # Targets are relative to the workbook part unless they start with "/".
            member = target.lstrip("/") if target.startswith("/") else posixpath.normpath(
                posixpath.join(base, target)
            )
            targets[rel.get("Id", "")] = member
        sheets: dict[str, str] = {}
        for element in self._parse_member(workbook_member).iter():
            if local_name(element.tag) != "sheet":
                continue
            rel_id = next(
                (value for key, value in element.attrib.items() if local_name(key) == "id"), None
            )
            name = element.get("name", "")
            if name in sheets:
                raise CurveReadError(
                    f"{self.path}: two sheets are named {name!r}; sheet names must be unique "
                    f"(Excel refuses such a workbook)"
                )
            if rel_id not in targets:
                raise CurveReadError(
                    f"{self.path}: sheet {name!r} refers to relationship {rel_id!r}, which "
                    f"{rels_member!r} does not define"
                )
            sheets[name] = targets[rel_id]
        return sheets

    def _read_shared_strings(self) -> list[str]:
        candidates = [name for name in self._zip.namelist() if name.lower().endswith(
            "sharedstrings.xml")]
        if not candidates:
            return []
        member = candidates[0]
        strings: list[str] = []
        with self._open(member, self.limits.max_strings_bytes) as stream:
            try:
                root = None
                for event, element in ElementTree.iterparse(stream, events=("start", "end")):
                    if event == "start":
                        root = root if root is not None else element
                        continue
                    if local_name(element.tag) == "si":
                        strings.append(string_item_text(element))
                        element.clear()
                        if root is not None and len(strings) % 1024 == 0:
                            root.clear()  # drop the cleared items the root still holds
            except ElementTree.ParseError as exc:
                raise CurveReadError(
                    f"{self.path}: part {member!r} is not valid XML ({exc})"
                ) from None
        return strings

    # ------------------------------------------------------------------ public API
    @property
    def sheet_names(self) -> tuple[str, ...]:
        """Sheet names in workbook order."""
        return tuple(self._sheet_parts)

    def iter_rows(self, sheet_name: str) -> Iterator[tuple[int, dict[int, object]]]:
        """Yield ``(row_number, {column_index: value})`` for the non-empty rows of a sheet.

        Row numbers are 1-based as shown in Excel; column indices are 0-based. Values are
        float, str or bool.

        Raises
        ------
        KeyError
            If the sheet does not exist.
        CurveReadError
            If the sheet part is damaged, or a cell holds a value its type cannot parse.
        """
        if sheet_name not in self._sheet_parts:
            raise KeyError(
                f"{self.path}: no sheet {sheet_name!r}; sheets are {list(self.sheet_names)}"
            )
        member = self._sheet_parts[sheet_name]
        if member not in self._zip.namelist():
            raise CurveReadError(
                f"{self.path}: sheet {sheet_name!r} has no part {member!r} in the archive"
            )
        with self._open(member, self.limits.max_bytes) as stream:
            yield from self._rows_from_stream(stream, sheet_name)

    def read_sheet(self, sheet_name: str) -> dict[int, dict[int, object]]:
        """All non-empty rows of one sheet as ``{row_number: {column_index: value}}``."""
        return dict(self.iter_rows(sheet_name))

    # ------------------------------------------------------------------ parsing
    def _rows_from_stream(self, stream, sheet_name: str):
        row_number = 0
        try:
            for _event, element in ElementTree.iterparse(stream, events=("end",)):
                if local_name(element.tag) != "row":
                    continue
                reference = element.get("r")
                row_number = int(reference) if reference else row_number + 1
                cells = self._cells_of_row(element, row_number, sheet_name)
                element.clear()  # keep memory flat on long sheets
                if cells:
                    yield row_number, cells
        except ElementTree.ParseError as exc:
            raise CurveReadError(
                f"{self.path}: sheet {sheet_name!r} is not valid XML after row {row_number} "
                f"({exc})"
            ) from None
        except _BROKEN_ARCHIVE_ERRORS as exc:
            raise CurveReadError(
                f"{self.path}: sheet {sheet_name!r} is damaged or truncated after row "
                f"{row_number} ({exc})"
            ) from None

    def _cells_of_row(self, row, row_number: int, sheet_name: str) -> dict[int, object]:
        cells: dict[int, object] = {}
        column = -1
        for cell in row:
            if local_name(cell.tag) != "c":
                continue
            reference = cell.get("r")
            if reference:
                try:
                    _, column = cell_reference_to_indices(reference)
                except ValueError:
                    raise CurveReadError(
                        f"{self.path}: sheet {sheet_name!r} row {row_number} has a cell with "
                        f"an invalid reference {reference!r}"
                    ) from None
            else:
                column += 1  # cells without "r" follow the previous one
            value = self._cell_value(cell, row_number, column, sheet_name)
            if value is not None and value != "":
                cells[column] = value
        return cells

    def _cell_value(self, cell, row_number: int, column: int, sheet_name: str):
        cell_type = cell.get("t", "n")
        raw = None
        inline = None
        for child in cell:
            name = local_name(child.tag)
            if name == "v":
                raw = child.text
            elif name == "is":
                inline = string_item_text(child)
        where = f"{self.path}#{sheet_name} cell {column_index_to_letters(column)}{row_number}"
        if cell_type == "inlineStr":
            return inline if inline is not None else raw
        if raw is None:
            return None
        if cell_type == "s":
            return self._shared_string(raw, where)
        if cell_type == "b":
            return raw.strip() in ("1", "true", "TRUE")
        if cell_type in ("str", "e", "d"):
            return raw
        try:
            return float(raw)
        except ValueError:
            raise CurveReadError(f"{where}: numeric cell holds {raw!r}") from None

    def _shared_string(self, raw: str, where: str) -> str:
        try:
            index = int(raw)
            if index < 0:
                raise IndexError(index)  # Python would count from the end
            return self._shared_strings[index]
        except (ValueError, IndexError):
            raise CurveReadError(
                f"{where}: shared-string index {raw!r} is outside the "
                f"{len(self._shared_strings)} shared strings"
            ) from None

    def read_cells(self, sheet_name: str) -> SheetCells:
        """All cells of a sheet: numeric ones as arrays, the others (text) as a list.

        Typed cells come back with their value resolved: ``"s"`` (shared string),
        ``"str"``, ``"inlineStr"``, ``"e"``, ``"d"`` as text, ``"b"`` as bool, and a ``"n"``
        with a type attribute as float. Falls back to the XML parser for layouts the
        fast scan does not cover.

        Raises
        ------
        KeyError
            If the sheet does not exist.
        CurveReadError
            If the part is damaged, beyond the limits, or a cell cannot be parsed.
        """
        if sheet_name not in self._sheet_parts:
            raise KeyError(
                f"{self.path}: no sheet {sheet_name!r}; sheets are {list(self.sheet_names)}"
            )
        member = self._sheet_parts[sheet_name]
        if member not in self._zip.namelist():
            raise CurveReadError(
                f"{self.path}: sheet {sheet_name!r} has no part {member!r} in the archive"
            )
        try:
            with self._open(member, self.limits.max_bytes) as stream:
                cells = scan_sheet(stream)
        except ScanFallback:
            return self._cells_by_parser(sheet_name)
        except ValueError as exc:
            reference, text = exc.args if len(exc.args) == 2 else ("?", exc)
            raise CurveReadError(
                f"{self.path}#{sheet_name} cell {reference}: numeric cell holds {text!r}"
            ) from None
        except ElementTree.ParseError as exc:  # pragma: no cover - scan does not parse XML
            raise CurveReadError(f"{self.path}: sheet {sheet_name!r} is not valid XML ({exc})"
                                 ) from None
        resolved = []
        for row, column, kind, payload in cells.typed:
            where = f"{self.path}#{sheet_name} cell {column_index_to_letters(column)}{row}"
            value: object
            if kind == "s":
                value = self._shared_string(payload, where)
            elif kind == "b":
                value = payload.strip() in ("1", "true", "TRUE")
            elif kind == "n":
                try:
                    value = float(payload)
                except ValueError:
                    raise CurveReadError(f"{where}: numeric cell holds {payload!r}") from None
            else:
                value = payload
            if value != "":
                resolved.append((row, column, kind, value))
        cells.typed = resolved  # type: ignore[assignment]
        return cells

    def _cells_by_parser(self, sheet_name: str) -> SheetCells:
        rows, columns, values, typed = [], [], [], []
        for row, cells in self.iter_rows(sheet_name):
            for column, value in cells.items():
                if isinstance(value, float):
                    rows.append(row)
                    columns.append(column)
                    values.append(value)
                else:
                    typed.append((row, column, "parsed", value))
        return SheetCells(np.array(rows, dtype=np.int64), np.array(columns, dtype=np.int32),
                          np.array(values, dtype=float), typed)  # type: ignore[arg-type]
