"""Delimited text tables and Bruker/Hysitron TriboScan ``.txt`` exports.

- Generic CSV/TSV/whitespace text with a header naming the columns and their units
  (optionally a second header row of units, KLA-style), ``#``/``%`` comment lines.
- TriboScan: date line, ``Number of Points = N``, a tab-separated table with units in
  the header (``Depth (nm)``, ``Load (µN)``), often CR line endings and Latin-1.

Truncated files (cut short, e.g. by a copy that stopped) are refused, as far as the
format gives evidence:

- Any table: a last data row of numbers only, with fewer fields than both the header
  names and the table's usual row, was cut inside (a cut that leaves the field count
  whole, in the middle of the last number, or one exactly at a line end leaves no
  trace in generic text: nothing declares the number of rows, and text written by hand
  or by scripts often lacks a final line end). A last row of words is a footer, refused
  as any row that is not numbers, not called a cut.
- TriboScan: the header declares ``Number of Points``, which must match the rows; the
  software ends every row with a line end, so a last row without one may have been cut,
  maybe in the middle of a number (which the count alone cannot see). With the count
  holding, at most that row is damaged (or only the final line end was lost, as an
  editor may do): it is left out with a warning, kept in the curve's ``notes``.
"""

from __future__ import annotations

import dataclasses
import re
from collections import Counter
from collections.abc import Mapping
from pathlib import Path

from ..curves import CurveReadError, MeasuredCurve
from ..info import InstrumentInfo
from ..registry import ReaderOptions
from ..tables import (
    curve_from_rows,
    is_number,
    resolve_columns,
    split_name_and_unit,
    unit_factor,
)
from .base import (
    decode_text,
    leading_number,
    number_and_rest,
    parse_key_value,
    read_text,
    split_lines,
    text_lines,
    unterminated_last_row,
)

__all__ = ["read_delimited", "read_triboscan", "sniff_text", "sniff_triboscan", "split_fields"]

_COMMENT = ("#", "%")


def split_fields(line: str, delimiter: str | None = None) -> list[str]:
    """Fields of one line; whitespace-delimited when no tab, semicolon or comma."""
    if delimiter is None:
        delimiter = guess_delimiter(line)
    if delimiter == " ":
        return line.split()
    return [field.strip() for field in line.split(delimiter)]


def unpadded(line: str, delimiter: str) -> str:
    """`line` without surrounding whitespace, except the delimiter itself: stripping the
    tabs of a tab-separated row drops its empty first or last fields and shifts the rest
    one column left (a row with no time read its depth as the time)."""
    return line.strip(" \r\n\x0b\x0c\x00\x1a") if delimiter == "\t" else line.strip()


def guess_delimiter(line: str) -> str:
    """Tab, semicolon, comma, else whitespace."""
    for candidate in ("\t", ";", ","):
        if candidate in line:
            return candidate
    return " "


def _split_header(line: str, delimiter: str, width: int) -> list[str]:
    """Header fields; for whitespace tables allow names with single spaces ('Depth (nm)')."""
    if delimiter != " ":
        return split_fields(line, delimiter)
    fields = [field for field in re.split(r"\t|\s{2,}", line.strip()) if field]
    return fields if len(fields) == width else line.split()


def _numeric_row(fields: list[str]) -> bool:
    return len(fields) >= 2 and all(is_number(field) for field in fields if field)


def _head_lines(head: bytes) -> list[str]:
    return [line.strip() for line in split_lines(decode_text(head[:20000]))[:80]]


def sniff_text(path: Path, head: bytes) -> bool:
    """A text file with at least one row of two or more numbers."""
    if b"\x00" in head[:4096] or not head:
        return False
    return any(_numeric_row(split_fields(line)) for line in _head_lines(head) if line)


def sniff_triboscan(path: Path, head: bytes) -> bool:
    """``Number of Points`` near the top and a ``Depth (`` column header."""
    if b"\x00" in head[:4096]:
        return False
    lines = _head_lines(head)
    return any(line.lower().startswith("number of points") for line in lines[:12]) and any(
        "depth (" in line.lower() for line in lines[:20]
    )


def parse_delimited(
    path: Path,
    text: str,
    *,
    units_override: Mapping[str, str] | None,
    metadata: Mapping[str, object] | None = None,
    name: str | None = None,
    source: str | None = None,
    line_offset: int = 0,
) -> MeasuredCurve:
    """One table from `text` (lines numbered from ``line_offset + 1`` in messages)."""
    lines = text_lines(text)[0]
    source = source or path.name
    header_metadata: dict[str, object] = dict(metadata or {"format": "text"})
    header_at = None
    delimiter = " "
    for number, line in enumerate(lines):
        stripped = line.strip()
        if not stripped or stripped.startswith(_COMMENT):
            continue
        delimiter = guess_delimiter(stripped)
        fields = split_fields(stripped, delimiter)
        if _numeric_row(fields):
            break
        header_at = number if len(fields) >= 2 else header_at
    else:
        raise CurveReadError(f"{path}: no numeric data rows found; expected a header and numbers")
    first_data = number
    if header_at is None:
        raise CurveReadError(
            f"{path}: line {first_data + 1 + line_offset} starts numeric data but no header "
            f"line names the columns; expected e.g. "
            f"'Depth (nm){delimiter.strip() or ' '}Load (mN)'"
        )
    width = len(split_fields(unpadded(lines[first_data], delimiter), delimiter))
    names: list[object] = list(_split_header(lines[header_at], delimiter, width))
    units: list[object] | None = None
    previous = [
        index for index in range(header_at)
        if lines[index].strip() and not lines[index].strip().startswith(_COMMENT)
    ]
    if previous and previous[-1] == header_at - 1:
        above = _split_header(lines[header_at - 1], delimiter, width)
        if len(above) == width and len(names) == width and all(
            split_name_and_unit(str(name))[1] is None for name in above
        ) and all(unit_factor_known(str(unit)) for unit in names if unit):
            names, units = list(above), names
            header_at -= 1
    for index in range(header_at):
        pair = parse_key_value(lines[index].strip())
        if pair:
            header_metadata[pair[0]] = pair[1]
    columns = resolve_columns(
        names,
        units,
        source=source,
        units_override=units_override,
        locate_column=lambda column: f"line {header_at + 1 + line_offset} field {column + 1}",
    )
    last_needed = max(columns.index.values())
    data_at = [index for index in range(first_data, len(lines))
               if lines[index].strip() and not lines[index].strip().startswith(_COMMENT)]

    def data_rows():
        widths: Counter[int] = Counter()
        for index in data_at:
            fields = split_fields(unpadded(lines[index], delimiter), delimiter)
            if index == data_at[-1] and widths:
                # The rows of a table are as wide as its header (an optional field,
                # such as a marker, may follow on some): a last row narrower than
                # both the header and the usual row, with numbers only (a cut keeps
                # the start of a row; a footer is words), was cut inside.
                width = min(len(names), widths.most_common(1)[0][0])
                if len(fields) < width and all(is_number(field) for field in fields if field):
                    raise CurveReadError(
                        f"{source}: truncated: the last row (line {index + 1 + line_offset}) "
                        f"has {len(fields)} fields, the table's rows {width}; the file ends "
                        f"inside that row (cut short)"
                    )
            widths[len(fields)] += 1
            if len(fields) < len(names) and len(fields) <= last_needed:
                raise CurveReadError(
                    f"{source}: line {index + 1 + line_offset} has {len(fields)} fields, "
                    f"expected {len(names)} as in the header on line "
                    f"{header_at + 1 + line_offset}"
                )
            yield index + 1 + line_offset, fields

    return curve_from_rows(
        columns,
        data_rows(),
        source=source,
        name=name or path.stem,
        locate=lambda line, column: f"line {line}, field {column + 1}",
        metadata=header_metadata,
    )


def unit_factor_known(text: str) -> bool:
    """Whether `text` is a unit of depth, load or time."""
    return any(unit_factor(role, text) is not None for role in ("depth", "load", "time"))


def read_delimited(path: Path, options: ReaderOptions) -> list[MeasuredCurve]:
    """A generic text table: one curve."""
    return [parse_delimited(path, read_text(path), units_override=options.units)]


def read_triboscan(path: Path, options: ReaderOptions) -> list[MeasuredCurve]:
    """A TriboScan export: one curve; a stated preload is added back (optionally)."""
    lines, ended = text_lines(read_text(path))
    header_at = next(
        (i for i, line in enumerate(lines)
         if "depth (" in line.lower() and "load (" in line.lower()),
        None,
    )
    if header_at is None:
        raise CurveReadError(
            f"{path.name}: TriboScan text without a column header; expected a line like "
            f"'Depth (nm)<TAB>Load (µN)<TAB>Time (s)'"
        )
    metadata: dict[str, object] = {"format": "triboscan-txt"}
    declared_points = None
    preload_mN = None
    for line in lines[:header_at]:
        stripped = line.strip()
        if not stripped:
            continue
        if "date" not in metadata and not stripped.lower().startswith("number of points"):
            # The export starts with the acquisition date/time, whose colons are not a
            # key-value separator.
            metadata["date"] = stripped
            continue
        pair = parse_key_value(stripped.replace("=", ":", 1) if "=" in stripped else stripped)
        if pair is None or leading_number(pair[1]) is None:
            continue
        key, value = pair
        metadata[key] = value
        number, trailing = number_and_rest(value)
        if key.lower().startswith("number of points"):
            declared_points = int(number or 0)
        elif "preload" in key.lower().replace("-", "").replace(" ", ""):
            # Unit in the key ("Preload (µN)") or after the value ("2.0 uN"); µN is the
            # TriboScan default when none is written.
            unit = split_name_and_unit(key)[1] or trailing or "uN"
            factor = unit_factor("load", unit)
            if factor is None:
                raise CurveReadError(
                    f"{path.name}: preload line {stripped!r} has unit {unit!r}; expected one of "
                    f"mN, uN/µN, N"
                )
            preload_mN = (number or 0.0) * factor
    curve = parse_delimited(
        path, "\n".join(lines[header_at:]), units_override=options.units, metadata=metadata,
        line_offset=header_at,
    )
    if declared_points is not None and declared_points != len(curve):
        raise CurveReadError(
            f"{path.name}: header declares Number of Points = {declared_points} but "
            f"{len(curve)} data rows follow (truncated or edited file)"
        )
    if not ended and not lines[-1].strip().startswith(_COMMENT):
        # The last line (the table's last row: a footer is refused above) has no line
        # end. The count holds, so at most that row is damaged: a cut inside it (maybe in
        # the middle of a number) or a lost final line end. It is left out, with a warning.
        note = unterminated_last_row(path.name, len(lines), lines[-1])
        curve = curve.take(0, len(curve) - 1)
        curve = dataclasses.replace(curve, notes=curve.notes + (note,))
    info = InstrumentInfo(instrument="Hysitron TriboScan")
    if preload_mN is not None:
        updated = dict(curve.metadata, preload_mN=preload_mN, preload_added=options.add_preload)
        load = curve.load_mN + preload_mN if options.add_preload else curve.load_mN
        return [dataclasses.replace(curve, load_mN=load, metadata=updated, info=info)]
    return [dataclasses.replace(curve, info=info)]
