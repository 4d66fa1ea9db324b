"""Bruker/Hysitron ``.hld``: a ``key: value`` header, then counted data sections.

The header holds the tip-area coefficients (``Tip C0`` ... ``Tip C5``), the drift rate
and the load-function segments (begin/end time and demand); the sections are the
sample approach, the drift measurement and the test (``Test Data Points: N`` followed
by a ``Time_s<TAB>Disp_nm<TAB>Force_uN ...`` header).

Truncated files are refused: each section declares its number of rows, and a cut
inside the last row (which the count cannot see) shows as a row with fewer fields
than its section's column header. A last row with every field but no line end (the
software ends every row with CR LF) may have lost the end of its last number, or only
the line end (an editor): it is left out with a warning, kept in the curve's ``notes``.

Broken rows inside a section are refused too, naming the line: the software writes
every row with all the header's fields and no empty line inside a section, so an
empty line there, or a row with fewer fields (a field lost, or a row split in two),
is damage. Without this a row short of its depth and load fields was skipped without
a word, and an empty line was reported as the section being cut short.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ..curves import CurveReadError, MeasuredCurve
from ..info import InstrumentInfo
from ..registry import ReaderOptions
from ..segments import Segment
from ..tables import curve_from_rows, resolve_columns, role_of, split_name_and_unit, unit_factor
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

__all__ = ["read_hld", "sniff_hld"]

_SECTION = re.compile(r"^\s*(?P<label>[^:]*data points)\s*:\s*(?P<count>\d+)\s*$", re.IGNORECASE)
_AREA_UNIT = re.compile(r"^(?P<area>[a-zµ]+)\^2\s*/\s*(?P<length>[a-zµ]+)(\^(?P<power>[\d.]+))?$",
                        re.IGNORECASE)


def sniff_hld(path: Path, head: bytes) -> bool:
    """``File Version: Hysitron`` first, or a ``... Data Points: N`` section with Time_s."""
    if b"\x00" in head[:4096]:
        return False
    lines = [line.strip() for line in split_lines(decode_text(head[:20000]))[:80]]
    if lines and lines[0].lower().startswith("file version: hysitron"):
        return True
    return any(_SECTION.match(line) for line in lines) and any(
        line.lower().startswith("time_s") for line in lines
    )


def _segments_in_header(header: Sequence[tuple[str, str]]) -> list[dict[str, str]]:
    """Group 'Segment ...' header lines into one dict per segment."""
    segments: list[dict[str, str]] = []
    for key, value in header:
        if not key.lower().startswith("segment"):
            continue
        # A key seen again in the current block means the next segment has begun.
        if not segments or key in segments[-1]:
            segments.append({})
        segments[-1][key] = value
    return segments


def _markers(segments: Sequence[Mapping[str, str]], time_s: np.ndarray) -> dict[str, int]:
    """End-of-loading / end-of-hold rows from the segment begin times and demands."""
    begin_values = [leading_number(s.get("Segment Begin Time", "")) for s in segments]
    end_values = [leading_number(s.get("Segment End Demand", "")) for s in segments]
    if not segments or None in begin_values or None in end_values:
        return {}
    begins = [float(value or 0.0) for value in begin_values]
    ends = [float(value or 0.0) for value in end_values]
    loading = int(np.argmax(ends))  # first segment that reaches the peak demand
    markers: dict[str, int] = {}

    def last_row_before(time: float) -> int:
        return max(int(np.searchsorted(time_s, time, side="left")) - 1, 0)

    if loading + 1 < len(segments):
        markers["End Of Loading Index"] = last_row_before(begins[loading + 1])
        hold = loading + 1
        begin_demand = leading_number(segments[hold].get("Segment Begin Demand", ""))
        if begin_demand is not None and math.isclose(begin_demand, ends[hold] or 0.0, rel_tol=1e-3):
            if hold + 1 < len(segments):
                markers["End Of Hold At Load Index"] = last_row_before(begins[hold + 1])
    return markers


def _pre_contact_kind(depth_nm: np.ndarray | None, start: int, stop: int) -> str:
    """A zero-demand segment before the loading: the tip lifts off or approaches.

    Hysitron load functions begin with segments of zero demand (lift the tip from the
    surface, come back to it); which one is which follows from the depth.
    """
    if depth_nm is None or stop - start < 2:
        return "approach"
    return "liftoff" if depth_nm[stop - 1] < depth_nm[start] else "approach"


def _file_segments(segments: Sequence[Mapping[str, str]], time_s: np.ndarray,
                   depth_nm: np.ndarray | None = None) -> list[Segment]:
    """The load function's segments as row ranges, kinds from the begin/end demands.

    Segments of zero demand before the first loading are pre-contact (lift-off or
    approach, from the depth), not holds.
    """
    parsed: list[list[float]] = []
    for segment in segments:
        values = [leading_number(segment.get(key, "")) for key in (
            "Segment Begin Time", "Segment End Time", "Segment Begin Demand",
            "Segment End Demand")]
        if None in values:
            return []
        parsed.append([float(value or 0.0) for value in values])
    if not parsed:
        return []
    peak = max(max(abs(v[2]), abs(v[3])) for v in parsed) or 1.0
    peak_index = int(np.argmax([v[3] for v in parsed]))
    out: list[Segment] = []
    for number, (begin, end, first, last) in enumerate(parsed):
        start = int(np.searchsorted(time_s, begin, side="left"))
        stop = int(np.searchsorted(time_s, end, side="left"))
        if number == len(parsed) - 1:
            stop = time_s.size
        if stop <= start:
            continue
        loaded = any(segment.kind == "loading" for segment in out)
        if math.isclose(first, last, rel_tol=1e-3, abs_tol=1e-3 * peak):
            low = abs(last) < 0.3 * peak
            if not loaded and abs(last) <= 1e-3 * peak:
                kind = _pre_contact_kind(depth_nm, start, stop)
            else:
                kind = "drift" if number > peak_index and low else "hold"
        else:
            kind = "loading" if last > first else "unloading"
        out.append(Segment(kind, start, stop, "file",
                           f"segment {number}: {first:g} -> {last:g} in {end - begin:g} s"))
    return out


def _area_coefficients(header: Mapping[str, str]) -> tuple[float, ...] | None:
    """``Tip C0`` ... in nm units (A in nm^2, hc in nm)."""
    coefficients = []
    for index in range(12):
        text = header.get(f"Tip C{index}")
        if text is None:
            break
        value, unit = number_and_rest(text)
        if value is None:
            return None
        match = _AREA_UNIT.match(unit.replace(" ", "")) if unit else None
        if match:
            area = unit_factor("depth", match.group("area")) or 1.0
            length = unit_factor("depth", match.group("length")) or 1.0
            value = value * area**2 / length ** float(match.group("power") or 1.0)
        coefficients.append(value)
    return tuple(coefficients) or None


def _sections(lines: list[str], source: str, terminated: bool = True):
    """The ``key: value`` header, the counted data sections and the notes on them.

    `terminated` tells whether the file's last line has its line end; a section whose
    rows run to a last line without one may have been cut inside that row, which is
    then left out (with a warning, and its note returned).
    """
    notes: list[str] = []
    header: list[tuple[str, str]] = []
    sections: list[tuple[str, int, list[str], list[tuple[int, list[str]]]]] = []
    number = 0
    while number < len(lines):
        stripped = lines[number].strip()
        section = _SECTION.match(stripped)
        if section:
            count = int(section.group("count"))
            if number + 1 >= len(lines):
                raise CurveReadError(
                    f"{source}: line {number + 1} announces {count} points but the file ends "
                    f"before the column header"
                )
            names = lines[number + 1].strip().split("\t")
            rows = []
            for offset in range(count):
                line_number = number + 2 + offset
                label = section.group("label")
                if line_number >= len(lines) or not lines[line_number].strip():
                    if any(line.strip() for line in lines[line_number + 1:number + 2 + count]):
                        raise CurveReadError(
                            f"{source}: broken row: line {line_number + 1}, row {offset + 1} "
                            f"of the {count} that section {label!r} (line {number + 1}) "
                            f"announces, is empty; the software writes none inside a section"
                        )
                    raise CurveReadError(
                        f"{source}: truncated: section {label!r} (line "
                        f"{number + 1}) announces {count} rows but only {offset} follow"
                    )
                # Split before stripping: an empty first or last field stays in its
                # column (stripping first shifted the row's numbers one column left).
                cells = [cell.strip() for cell in lines[line_number].split("\t")]
                last = line_number == len(lines) - 1
                if last and len(cells) < len(names):
                    raise CurveReadError(
                        f"{source}: truncated: the last row of section "
                        f"{section.group('label')!r} (line {line_number + 1}, "
                        f"{lines[line_number].strip()[:40]!r}) is cut: "
                        f"{len(cells)} of {len(names)} fields"
                        f"{'' if terminated else ', no line end'}; the file ends inside it"
                    )
                if last and not terminated:
                    # Every field there and the count met: at most this row's last
                    # number is cut (or only the final line end was lost). Left out.
                    notes.append(unterminated_last_row(source, line_number + 1,
                                                       lines[line_number]))
                    continue
                if len(cells) < len(names):
                    text = lines[line_number].strip()
                    raise CurveReadError(
                        f"{source}: broken row: line {line_number + 1} ("
                        f"{text[:40]!r}{'...' if len(text) > 40 else ''}) of section "
                        f"{label!r} has {len(cells)} of the {len(names)} fields of its "
                        f"header (line {number + 2})"
                    )
                rows.append((line_number + 1, cells))
            sections.append((section.group("label"), number + 1, names, rows))
            number += 2 + count
            continue
        pair = parse_key_value(stripped) if stripped else None
        if pair and not sections:
            header.append(pair)
        number += 1
    return header, sections, notes


def read_hld(path: Path, options: ReaderOptions) -> list[MeasuredCurve]:
    """One curve from the test section, with the header's segments and tip area."""
    # Blank lines and padding after the last row dropped: the last line is a row of
    # the last section, or lies outside every section (then the flag is not used).
    lines, ended = text_lines(read_text(path))
    source = path.name
    header, sections, notes = _sections(lines, source, ended)
    test = next(
        (s for s in sections if any(role_of(split_name_and_unit(n)[0]) == "load" for n in s[2])),
        None,
    )
    if test is None:
        raise CurveReadError(
            f"{source}: no data section with a load column; expected a 'Test Data Points: N' "
            f"section with a header like 'Time_s<TAB>Disp_nm<TAB>Force_uN'"
        )
    _, header_line, names, rows = test
    header_dict = dict(header)
    metadata: dict[str, object] = {"format": "hysitron-hld", "header": header_dict}
    segments = _segments_in_header(header)
    if segments:
        metadata["segments"] = segments
    drift_rate = leading_number(header_dict.get("Drift Rate", ""))
    if "Drift Rate" in header_dict:
        metadata["reported_drift_rate_nm_per_s"] = drift_rate
    for label, line, _, other_rows in sections:
        if "drift" in label.lower() and other_rows:
            try:
                table = np.array([[float(v) for v in row[:2]] for _, row in other_rows])
            except ValueError:
                raise CurveReadError(
                    f"{source}: section {label!r} (line {line}) has a non-numeric value"
                ) from None
            metadata["drift_section"] = {"time_s": table[:, 0], "depth_nm": table[:, 1]}
    columns = resolve_columns(
        names, None, source=source, units_override=options.units,
        locate_column=lambda column: f"line {header_line + 1} field {column + 1}",
    )
    info = InstrumentInfo(
        area_coefficients_nm=_area_coefficients(header_dict),
        drift_rate_nm_per_s=drift_rate,
        instrument="Hysitron",
    )
    time_rows = depth_rows = None
    if "time" in columns.index:
        try:
            time_rows = np.array([float(cells[columns.index["time"]]) for _, cells in rows])
        except (ValueError, IndexError):
            time_rows = None  # curve_from_rows reports the bad cell
        try:
            depth_rows = np.array([float(cells[columns.index["depth"]]) for _, cells in rows])
        except (KeyError, ValueError, IndexError):
            depth_rows = None  # only the direction of pre-contact segments needs it
    file_segments = (_file_segments(segments, time_rows, depth_rows)
                     if time_rows is not None else [])
    markers = _markers(segments, time_rows) if time_rows is not None and segments else {}
    curve = curve_from_rows(
        columns, rows, source=source, name=path.stem,
        locate=lambda line, column: f"line {line}, field {column + 1}",
        metadata=metadata, info=info, file_segments=file_segments,
    )
    if markers:
        curve = dataclasses.replace(curve, markers=markers)
    if notes:
        curve = dataclasses.replace(curve, notes=curve.notes + tuple(notes))
    return [curve]
