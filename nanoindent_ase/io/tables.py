"""Instrument tables into a :class:`MeasuredCurve`: rows or column arrays, resolved columns.

Every format reader ends here: with the columns resolved by
:mod:`nanoindent_ase.io.table_columns` (re-exported here), the cells are converted to
package units and the curve is built. Errors name the file and the place (sheet, cell,
line).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Mapping, Sequence

import numpy as np

from .curves import MIN_POINTS, CurveReadError, MeasuredCurve
from .info import InstrumentInfo
from .segments import Segment, segments_from_labels
from .table_columns import CHANNELS as _CHANNELS
from .table_columns import (
    ROLE_NAMES,
    Columns,
    is_number,
    resolve_columns,
    role_of,
    split_name_and_unit,
    to_float,
    unit_factor,
)

__all__ = [
    "ROLE_NAMES",
    "Columns",
    "build_curve",
    "curve_from_columns",
    "curve_from_rows",
    "is_number",
    "resolve_columns",
    "role_of",
    "split_name_and_unit",
    "to_float",
    "unit_factor",
]

# Exporters write the largest double for "no value" (KLA/Agilent CSM columns).
_MISSING_ABOVE = 1e300


def _is_segment_column(label: str) -> bool:
    return " ".join(re.sub(r"[^0-9a-z]+", " ", label.lower()).split()) == "segment"


def _channel_array(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    return np.where(np.abs(values) > _MISSING_ABOVE, np.nan, values)


def build_curve(
    columns: Columns,
    values: Mapping[str, np.ndarray],
    markers: Mapping[str, int],
    *,
    source: str,
    name: str,
    metadata: Mapping[str, object],
    info: InstrumentInfo | None = None,
    file_segments: Sequence[Segment] = (),
    notes: Sequence[str] = (),
    marker_rows: Sequence[tuple[int, str]] = (),
) -> MeasuredCurve:
    """The curve from converted column arrays (package units) and markers.

    `marker_rows` are all ``(row position, text)`` of the marker/segment column; from a
    ``Segment`` column they give the file's segments and the ``"segment"`` channel.
    """
    count = int(np.asarray(values["depth"]).size)
    if count < MIN_POINTS:
        raise CurveReadError(f"{source}: only {count} data rows; expected at least {MIN_POINTS}")
    full_metadata = dict(metadata)
    full_metadata["columns"] = {role: columns.label[role] for role in columns.index}
    full_metadata["units_in_file"] = {
        role: unit for role, unit in columns.unit.items() if role in ("depth", "load", "time")
    }
    channels: dict[str, np.ndarray] = {
        _CHANNELS[role]: _channel_array(values[role]) for role in _CHANNELS if role in values
    }
    if marker_rows and _is_segment_column(columns.label.get("markers", "")):
        # Agilent's Segment column: each label starts a segment; kept per point too.
        if not file_segments:
            file_segments = segments_from_labels(marker_rows, count)
        labels = np.empty(count, dtype=object)
        labels[:] = ""
        for position, label in marker_rows:
            labels[position:] = label
        channels["segment"] = labels.astype(str)
    try:
        return MeasuredCurve(
            depth_nm=values["depth"],
            load_mN=values["load"],
            time_s=values.get("time"),
            markers=markers,
            metadata=full_metadata,
            source=source,
            name=name,
            info=info or InstrumentInfo(),
            channels=channels,
            notes=tuple(notes),
            file_segments=tuple(file_segments),
        )
    except ValueError as exc:
        raise CurveReadError(f"{source}: {exc}") from None


def curve_from_rows(
    columns: Columns,
    rows: Iterable[tuple[object, Sequence[object]]],
    *,
    source: str,
    name: str,
    locate: Callable[[object, int], str],
    metadata: Mapping[str, object],
    **curve_options,
) -> MeasuredCurve:
    """Build a curve from ``(row_id, cells)`` pairs using resolved columns.

    Rows where depth and load are both empty are skipped (exports pad sheets with
    blank rows); a half-empty or non-numeric row is an error naming the cell. CSM
    channel cells may be empty (NaN).
    """
    roles = [role for role in ("depth", "load", "time", *_CHANNELS) if role in columns.index]
    required = [role for role in roles if role not in _CHANNELS]
    values: dict[str, list[float]] = {role: [] for role in roles}
    markers: dict[str, int] = {}
    marker_rows: list[tuple[int, str]] = []
    marker_column = columns.index.get("markers")
    for row_id, cells in rows:
        parsed: dict[str, float | None] = {}
        for role in roles:
            position = columns.index[role]
            cell = cells[position] if position < len(cells) else None
            try:
                parsed[role] = to_float(cell)
            except ValueError:
                if role in _CHANNELS:
                    parsed[role] = math.nan
                    continue
                raise CurveReadError(
                    f"{source}: non-numeric value {cell!r} in {locate(row_id, position)} "
                    f"(column {columns.label[role]!r}); expected a number"
                ) from None
        if parsed["depth"] is None and parsed["load"] is None:
            continue
        for role in required:
            if parsed[role] is None:
                position = columns.index[role]
                raise CurveReadError(
                    f"{source}: empty cell in {locate(row_id, position)} (column "
                    f"{columns.label[role]!r}) while other columns of the row have values; "
                    f"expected a number"
                )
        if marker_column is not None and marker_column < len(cells):
            flag = cells[marker_column]
            if isinstance(flag, str) and flag.strip():
                markers.setdefault(flag.strip(), len(values["depth"]))
                marker_rows.append((len(values["depth"]), flag.strip()))
        for role in roles:
            value = parsed[role]
            values[role].append(math.nan if value is None else value * columns.factor[role])
    arrays = {role: np.asarray(column, dtype=float) for role, column in values.items()}
    return build_curve(columns, arrays, markers, source=source, name=name, metadata=metadata,
                       marker_rows=marker_rows, **curve_options)


def curve_from_columns(
    columns: Columns,
    numbers: Mapping[int, np.ndarray],
    texts: Mapping[int, Mapping[int, str]],
    row_ids: np.ndarray,
    *,
    source: str,
    name: str,
    locate: Callable[[object, int], str],
    metadata: Mapping[str, object],
    **curve_options,
) -> MeasuredCurve:
    """Build a curve from numeric column arrays (NaN = empty) and text cells.

    `numbers` maps column index -> float array over the data rows, `texts` maps
    column index -> {data row position: text}, `row_ids` the file's row number of
    each data row (for messages). Same rules as :func:`curve_from_rows`.
    """
    roles = [role for role in ("depth", "load", "time", *_CHANNELS) if role in columns.index]
    size = row_ids.size
    raw = {role: numbers[columns.index[role]] if columns.index[role] in numbers
           else np.full(size, np.nan) for role in roles}
    for role in roles:
        if role in _CHANNELS:
            continue
        bad = texts.get(columns.index[role], {})
        if bad:
            position = min(bad)
            raise CurveReadError(
                f"{source}: non-numeric value {bad[position]!r} in "
                f"{locate(int(row_ids[position]), columns.index[role])} (column "
                f"{columns.label[role]!r}); expected a number"
            )
    keep = ~(np.isnan(raw["depth"]) & np.isnan(raw["load"]))
    for role in roles:
        if role in _CHANNELS:
            continue
        holes = np.flatnonzero(keep & np.isnan(raw[role]))
        if holes.size:
            raise CurveReadError(
                f"{source}: empty cell in {locate(int(row_ids[holes[0]]), columns.index[role])} "
                f"(column {columns.label[role]!r}) while other columns of the row have "
                f"values; expected a number"
            )
    markers: dict[str, int] = {}
    marker_rows: list[tuple[int, str]] = []
    marker_column = columns.index.get("markers")
    if marker_column is not None and texts.get(marker_column):
        positions = np.cumsum(keep) - 1  # data row -> curve point (only when needed)
        for position, flag in sorted(texts.get(marker_column, {}).items()):
            if keep[position] and flag.strip():
                markers.setdefault(flag.strip(), int(positions[position]))
                marker_rows.append((int(positions[position]), flag.strip()))
    values = {}
    for role in roles:  # one copy per column, scaled in place
        values[role] = raw[role][keep]
        if columns.factor[role] != 1.0:
            values[role] *= columns.factor[role]
    return build_curve(columns, values, markers, source=source, name=name, metadata=metadata,
                       marker_rows=marker_rows, **curve_options)
