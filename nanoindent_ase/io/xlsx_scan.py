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

from .xlsx_decimals import parse_decimals
from .xlsx_numbers import PADDING, Tags, fields, integers_until_quote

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


def _aligned(text: bytes):
    """Rows, columns and value texts/values of every cell, without a Python object per cell.

    Only for chunks where every cell starts ``<c r="`` and holds one ``<v>`` (the tag
    after which is its ``</v>``); returns None otherwise (or for odd references), and
    the caller takes the general path.

    Returns
    -------
    (row, column, chars) or None
        1-based rows, 0-based columns and the ``(n, width)`` value bytes (zero-padded).
    """
    buffer = np.frombuffer(text + bytes(PADDING), dtype=np.uint8)
    tags = Tags(buffer)
    second, third = tags.second, tags.third
    cell = np.flatnonzero((second == 99) & ((third == 32) | (third == 62)))  # "<c " "<c>"
    value = np.flatnonzero((second == 118) & (third == 62))  # "<v>"
    total = cell.size
    if total == 0 or value.size != total or value[-1] + 1 >= tags.opening.size:
        return None
    if np.count_nonzero((second == 47) & (third == 118)) != total:  # "</v"
        return None
    # Values hold no "<" (XML escapes it), so the tag after each <v> is its </v>; the
    # k-th value must lie inside the k-th cell.
    if not (tags.all_start_with(cell, b'<c r="') and tags.all_start_with(value + 1, b"</v>")):
        return None
    if np.any(value < cell) or np.any(value[:-1] > cell[1:]):
        return None
    starts = tags.opening[cell] + 6
    v_starts = tags.opening[value] + 3
    widths = tags.opening[value + 1] - v_starts
    if widths.max() > 40:
        return None
    following = buffer[starts + 1]
    first = buffer[starts].astype(np.int64)
    row_tags = np.flatnonzero((second == 114) & (third == 111))  # "<ro"
    if np.all((following >= 48) & (following <= 57)) and np.all((first >= 65) & (first <= 90)) \
            and row_tags.size and tags.all_start_with(row_tags, b'<row r="'):
        # Single-letter columns (A..Z, every instrument export): rows from the <row> tags.
        column = first - 64
        row_numbers = integers_until_quote(buffer, tags.opening[row_tags] + 8)
        if row_numbers is None:
            return None
        owner = np.searchsorted(row_tags, cell) - 1
        if owner[0] < 0:
            return None
        row = row_numbers[owner]
    else:
        parsed = _references(buffer, starts, total)
        if parsed is None:
            return None
        row, column = parsed
    width = max(int(widths.max()), 1)
    return row, (column - 1).astype(np.int32), fields(buffer, v_starts, widths, width)


def _references(buffer: np.ndarray, starts: np.ndarray, total: int):
    """(row, 1-based column) of every ``r="AB12"`` reference, or None."""
    references = fields(buffer, starts, np.full(total, 10), 10)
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


def _values(chars: np.ndarray, rows: np.ndarray, columns: np.ndarray) -> np.ndarray:
    """Floats of the ``(n, width)`` value fields; ValueError ``("B12", text)`` for no number.

    Plain decimals are converted vectorised (exactly as ``float`` would), the rest
    (exponents, long mantissas) by numpy's parser.
    """
    values, fast = parse_decimals(chars)
    if fast.all():
        return values
    others = np.flatnonzero(~fast)
    text = chars[others].view(f"S{chars.shape[1]}").reshape(-1)
    try:
        values[others] = text.astype(float)
    except ValueError:
        bad = next(i for i, v in enumerate(text) if not _is_float(v))
        row = others[bad]
        reference = f"{column_index(int(columns[row]))}{int(rows[row])}"
        raise ValueError(reference, text[bad].decode("utf-8", "replace")) from None
    return values


def _scan_chunk(text: bytes, rows, columns, values, typed) -> None:
    typed_cells = _typed_cells(text)
    # Inline strings hold no <v>: such a chunk takes the general path. (A cell with <is>
    # that the typed expression misses fails the aligned path's one-<v>-per-cell check.)
    inline = any(kind == b"inlineStr" for _, _, kind, _ in typed_cells)
    aligned = None if inline else _aligned(text)
    if aligned is not None:
        row_numbers, column_numbers, chars = aligned
        if typed_cells:
            typed_keys = [int(r) * 20000 + _column_index(k) for k, r, _, _ in typed_cells]
            keep = ~np.isin(row_numbers * 20000 + column_numbers, typed_keys)
            row_numbers, column_numbers = row_numbers[keep], column_numbers[keep]
            chars = chars[keep]
        rows.append(row_numbers.astype(np.int32))
        columns.append(column_numbers)
        values.append(_values(chars, row_numbers, column_numbers))
    else:
        total = text.count(b"<c ") + text.count(b"<c>")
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


def _join(parts: list[np.ndarray]) -> np.ndarray:
    joined = np.concatenate(parts)
    parts.clear()
    return joined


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
        # One list at a time, freed as it is joined: the peak holds one copy of one array.
        joined = [_join(parts) for parts in (rows, columns, values)]
        return SheetCells(joined[0], joined[1], joined[2], typed)
    empty = np.zeros(0, dtype=np.int32)
    return SheetCells(empty, empty.astype(np.int32), np.zeros(0), typed)
