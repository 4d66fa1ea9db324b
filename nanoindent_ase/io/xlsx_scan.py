"""A fast scan of worksheet XML into arrays: numbers vectorised, other cells one by one.

Worksheets of instrument exports are mostly numeric cells written as
``<c r="B3" s="1"><v>0.0109</v></c>``. Those are found with one regular expression per
chunk and converted by numpy; typed cells (shared strings, inline strings, booleans,
errors, formula strings) by a second expression; self-closing empty cells by a third.
If these three do not account for every ``<c`` tag of a chunk (another attribute order,
namespace prefixes) the caller falls back to the ElementTree parser, so nothing is
ever dropped silently.
"""

from __future__ import annotations

import html
import re
from dataclasses import dataclass

import numpy as np

__all__ = ["ScanFallback", "SheetCells", "scan_sheet"]

_NUMERIC = re.compile(rb'<c r="([A-Z]{1,3})([0-9]+)"(?: s="[0-9]+")?>(?:<f>[^<]*</f>)?'
                      rb'<v>([^<]*)</v></c>')
_TYPED = re.compile(rb'<c r="([A-Z]{1,3})([0-9]+)"(?: s="[0-9]+")? t="([A-Za-z]+)"'
                    rb'(?: s="[0-9]+")?>(.*?)</c>', re.S)
_EMPTY = re.compile(rb'<c r="[A-Z]{1,3}[0-9]+"(?: s="[0-9]+")?(?: t="[A-Za-z]+")?'
                    rb'(?: s="[0-9]+")?/>')
_VALUE = re.compile(rb"<v>([^<]*)</v>")
_REFERENCE = re.compile(rb'<c r="([A-Z]{1,3})([0-9]+)"')
_INLINE_TEXT = re.compile(rb"<t(?:\s[^>]*)?>([^<]*)</t>")
_PHONETIC = re.compile(rb"<rPh\b.*?</rPh>", re.S)
_CHUNK = 4 << 20
_MAX_CARRY = 64 << 20


class ScanFallback(Exception):
    """The chunk has cells the fast expressions do not cover: use the XML parser."""


@dataclass
class SheetCells:
    """Cells of one sheet: numeric ones as arrays, the others as a list.

    Attributes
    ----------
    rows, columns : ndarray of int
        1-based row numbers and 0-based column indices of the numeric cells.
    values : ndarray of float
    typed : list of (row, column, type, payload)
        ``type`` is the cell's ``t`` attribute (``"s"`` with the shared-string index as
        payload, ``"inlineStr"``/``"str"``/``"e"``/``"d"`` with text, ``"b"`` with 0/1,
        ``"n"`` with the number text).
    """

    rows: np.ndarray
    columns: np.ndarray
    values: np.ndarray
    typed: list[tuple[int, int, str, str]]


def _column_index(letters: bytes) -> int:
    index = 0
    for letter in letters:
        index = index * 26 + (letter - 64)
    return index - 1


def _typed_cells(text: bytes) -> list[tuple[bytes, bytes, bytes, bytes]]:
    """Cells with a ``t`` attribute, found from the (few) ``' t="'`` in the chunk."""
    found: list[tuple[bytes, bytes, bytes, bytes]] = []
    position = text.find(b' t="')
    while position >= 0:
        start = text.rfind(b"<c ", 0, position)
        match = _TYPED.match(text, start) if start >= 0 else None
        if match is not None and match.start(3) - 4 == position:
            key, row, kind, content = match.groups()
            found.append((key, row, kind, content))
            position = text.find(b' t="', match.end())
        else:
            position = text.find(b' t="', position + 1)
    return found


def _is_float(text: bytes) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def column_index(index: int) -> str:
    """0 -> "A" (local copy: this module does not import the workbook module)."""
    letters = ""
    index += 1
    while index:
        index, remainder = divmod(index - 1, 26)
        letters = chr(65 + remainder) + letters
    return letters


def _as_floats(references, value_text) -> np.ndarray:
    try:
        return np.array(value_text).astype(float)
    except ValueError:
        for (key, row), value in zip(references, value_text):
            try:
                float(value)
            except ValueError:
                raise ValueError(f"{key.decode()}{row.decode()}",
                                 value.decode("utf-8", "replace")) from None
        raise


def _columns_of(letters) -> np.ndarray:
    unique, inverse = np.unique(np.array(letters), return_inverse=True)
    lookup = np.array([_column_index(key) for key in unique], dtype=np.int32)
    return lookup[inverse.reshape(-1)]


def _positions(buffer: np.ndarray, candidates: np.ndarray, pattern: bytes) -> np.ndarray:
    """Offsets among `candidates` (offsets of pattern[0]) where `pattern` starts."""
    found = candidates[candidates <= buffer.size - len(pattern)]
    for offset in range(1, len(pattern)):
        found = found[buffer[found + offset] == pattern[offset]]
    return found


def _gather(buffer: np.ndarray, starts: np.ndarray, widths: np.ndarray, width: int):
    offsets = np.arange(width, dtype=np.int32)
    index = starts.astype(np.int32)[:, None] + offsets
    np.minimum(index, buffer.size - 1, out=index)
    chars = buffer[index]
    chars[offsets >= widths[:, None]] = 0
    return chars


def _aligned(text: bytes, total: int):
    """Rows, columns and value texts of every cell, without a Python object per cell.

    Only for chunks where each of the `total` cells starts ``<c r="`` and has one
    ``<v>``; returns None otherwise (or for odd references / values).
    """
    buffer = np.frombuffer(text, dtype=np.uint8)
    opening = np.flatnonzero(buffer == 60)  # every "<"
    starts = _positions(buffer, opening, b'<c r="') + 6
    v_starts = _positions(buffer, opening, b"<v>") + 3
    v_ends = _positions(buffer, opening, b"</v>")
    if not (starts.size == v_starts.size == v_ends.size == total) or total == 0:
        return None
    widths = v_ends - v_starts
    if widths.min() < 0 or widths.max() > 40 or np.any(v_starts < starts):
        return None
    following = buffer[np.minimum(starts + 1, buffer.size - 1)]
    first = buffer[starts].astype(np.int64)
    if np.all((following >= 48) & (following <= 57)) and np.all((first >= 65) & (first <= 90)):
        # Single-letter columns (A..Z, every instrument export): rows from the <row> tags.
        column = first - 64
        row_starts = _positions(buffer, opening, b'<row r="') + 8
        if row_starts.size == 0:
            return None
        row_numbers = _parse_integers(buffer, row_starts)
        if row_numbers is None:
            return None
        owner = np.searchsorted(row_starts, starts) - 1
        if owner.min() < 0:
            return None
        row = row_numbers[owner]
    else:
        parsed = _references(buffer, starts, total)
        if parsed is None:
            return None
        row, column = parsed
    width = max(int(widths.max()), 1)
    value_text = _gather(buffer, v_starts, widths, width).view(f"S{width}").reshape(-1)
    return row, (column - 1).astype(np.int32), value_text


def _parse_integers(buffer: np.ndarray, starts: np.ndarray) -> np.ndarray | None:
    """Digits from each start up to the closing quote, as integers (None if not digits)."""
    chars = _gather(buffer, starts, np.full(starts.size, 10), 10)
    quote = np.argmax(chars == 34, axis=1)
    if np.any(quote == 0):
        return None
    value = np.zeros(starts.size, dtype=np.int64)
    for k in range(10):
        code = chars[:, k].astype(np.int64)
        inside = k < quote
        if np.any(inside & ((code < 48) | (code > 57))):
            return None
        value = np.where(inside, value * 10 + (code - 48), value)
    return value


def _references(buffer: np.ndarray, starts: np.ndarray, total: int):
    """(row, 1-based column) of every ``r="AB12"`` reference, or None."""
    references = _gather(buffer, starts, np.full(total, 10), 10)
    letters = (references >= 65) & (references <= 90)
    count = np.argmin(letters, axis=1)
    quote = np.argmax(references == 34, axis=1)
    if count.min() < 1 or count.max() > 3 or np.any(quote <= count):
        return None
    column = np.zeros(total, dtype=np.int64)
    row = np.zeros(total, dtype=np.int64)
    for k in range(10):
        code = references[:, k].astype(np.int64)
        column = np.where(k < count, column * 26 + (code - 64), column)
        in_row = (k >= count) & (k < quote)
        if np.any(in_row & ((code < 48) | (code > 57))):
            return None
        row = np.where(in_row, row * 10 + (code - 48), row)
    return row, column


def _scan_chunk(text: bytes, rows, columns, values, typed) -> None:
    total = text.count(b"<c ") + text.count(b"<c>")
    typed_cells = _typed_cells(text)
    aligned = _aligned(text, total) if b"<is>" not in text else None
    if aligned is not None:
        row_numbers, column_numbers, value_text = aligned
        keep = np.ones(total, dtype=bool)
        if typed_cells:
            typed_keys = [int(r) * 20000 + _column_index(k) for k, r, _, _ in typed_cells]
            keep = ~np.isin(row_numbers * 20000 + column_numbers, typed_keys)
        value_text = value_text[keep]
        try:
            numbers = value_text.astype(float)
        except ValueError:
            bad = next(i for i, v in enumerate(value_text) if not _is_float(v))
            reference = f"{column_index(int(column_numbers[keep][bad]))}" \
                f"{int(row_numbers[keep][bad])}"
            raise ValueError(reference, value_text[bad].decode("utf-8", "replace")) from None
        rows.append(row_numbers[keep].astype(np.int32))
        columns.append(column_numbers[keep])
        values.append(numbers)
    else:
        numeric = _NUMERIC.findall(text)
        empties = len(_EMPTY.findall(text))
        if len(numeric) + len(typed_cells) + empties != total:
            raise ScanFallback
        if numeric:
            letters, row_text, value_text = zip(*numeric)
            columns.append(_columns_of(letters))
            rows.append(np.array(row_text).astype(np.int32))
            values.append(_as_floats(list(zip(letters, row_text)), value_text))
    for key, row, kind, content in typed_cells:
        kind_text = kind.decode("ascii")
        if kind_text == "inlineStr":
            payload = "".join(html.unescape(part.decode("utf-8"))
                              for part in _INLINE_TEXT.findall(_PHONETIC.sub(b"", content)))
        else:
            match = _VALUE.search(content)
            if match is None:
                continue
            payload = html.unescape(match.group(1).decode("utf-8"))
        typed.append((int(row), _column_index(key), kind_text, payload))


def scan_sheet(stream) -> SheetCells:
    """Scan a worksheet part from a stream with ``read(n)``.

    Raises
    ------
    ScanFallback
        If a chunk holds cells the fast path does not cover.
    ValueError
        ``("B12", "text")`` for a numeric cell whose value is no number.
    """
    rows: list[np.ndarray] = []
    columns: list[np.ndarray] = []
    values: list[np.ndarray] = []
    typed: list[tuple[int, int, str, str]] = []
    carry = b""
    first = True
    while True:
        chunk = stream.read(_CHUNK)
        data = carry + chunk
        if first:
            if b":sheetData" in data[:65536]:
                raise ScanFallback  # namespace prefixes: the XML parser handles them
            first = False
        if not chunk:
            if data:
                _scan_chunk(data, rows, columns, values, typed)
            break
        cut = data.rfind(b"</row>")
        if cut < 0:
            if len(data) > _MAX_CARRY:
                raise ScanFallback
            carry = data
            continue
        cut += len(b"</row>")
        _scan_chunk(data[:cut], rows, columns, values, typed)
        carry = data[cut:]
    if rows:
        return SheetCells(np.concatenate(rows), np.concatenate(columns),
                          np.concatenate(values), typed)
    empty = np.zeros(0, dtype=np.int32)
    return SheetCells(empty, empty.astype(np.int32), np.zeros(0), typed)
