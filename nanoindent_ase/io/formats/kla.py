"""KLA/Keysight/Agilent/MTS workbooks (``.xlsx`` and legacy ``.xls``): the shared parts.

One ``Test N`` sheet per indent (row 1 column names, row 2 units; a ``Markers`` column
with ``Surface Index`` ..., or a ``Segment`` column with ``Load Segment Type``,
``Hold Segment Type``, ``Unload From Peak Segment Type``, ``Thermal Drift Hold
Segment``, ``Cycle Begin Marker k`` ...), plus per-test summary sheets (``Results``,
``Required Inputs``, ``Pre-Test Inputs``, ``Post-Test Inputs``, ``Inputs Editable Post
Test``) from which the typed :class:`InstrumentInfo` is taken.
"""

from __future__ import annotations

import re
from collections.abc import Mapping

from ..info import InstrumentInfo

__all__ = [
    "SUMMARY_SHEETS",
    "TEST_SHEET",
    "info_for_test",
    "metadata_for_test",
    "per_test_table",
]

TEST_SHEET = re.compile(r"^\s*test\s*0*(\d+)\s*$", re.IGNORECASE)
#: Sheets with one row per test that describe the tests.
SUMMARY_SHEETS = (
    "Required Inputs", "Pre-Test Inputs", "Inputs Editable Post Test", "Post-Test Inputs",
    "Results",
)


def _key(text: str) -> str:
    return " ".join(re.sub(r"[^0-9a-z]+", " ", text.lower()).split())


def _test_number(value: object) -> int | None:
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)) and float(value).is_integer():
        return int(value)
    if isinstance(value, str) and value.strip().isdigit():
        return int(value.strip())
    return None


def per_test_table(rows: Mapping[int, Mapping[int, object]]) -> dict[int, dict[str, object]]:
    """A summary sheet (row 1 names, row 2 units, one row per test) as {test: {key: value}}.

    Keys are ``"Name [unit]"`` (or just the name without a unit). Rows whose test
    column is not a whole number (averages, per-cycle rows ``1-2``) are left out.
    """
    if not rows:
        return {}
    first = min(rows)
    names = {column: str(value).strip() for column, value in rows[first].items()}
    units = {column: str(value).strip() for column, value in rows.get(first + 1, {}).items()}
    test_column = next((column for column, name in names.items() if name.lower() == "test"), None)
    table: dict[int, dict[str, object]] = {}
    if test_column is None:
        return table
    for row_number, cells in rows.items():
        if row_number <= first + 1:
            continue
        number = _test_number(cells.get(test_column))
        if number is None or number in table:
            continue
        entry: dict[str, object] = {}
        for column, name in names.items():
            if column == test_column or not name or column not in cells:
                continue
            unit = units.get(column, "")
            unit = "" if unit.lower() in ("", "none") else unit.replace("Âµ", "µ")
            entry[f"{name} [{unit}]" if unit else name] = cells[column]
        table[number] = entry
    return table


def metadata_for_test(
    summaries: Mapping[str, Mapping[int, Mapping[str, object]]],
    test_number: int | None,
    fmt: str,
) -> dict[str, object]:
    """Raw summary entries of one test, keyed by sheet name."""
    metadata: dict[str, object] = {"format": fmt}
    if test_number is None:
        return metadata
    for sheet, table in summaries.items():
        if test_number in table:
            metadata[sheet] = dict(table[test_number])
    for sheet in SUMMARY_SHEETS:
        for key, value in dict(metadata.get(sheet, {})).items():  # type: ignore[call-overload]
            if _key(key).startswith("poissons ratio"):
                metadata["poissons_ratio"] = value
    return metadata


def _number(value: object) -> float | None:
    if isinstance(value, bool) or value is None:
        return None
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return number if abs(number) < 1e300 else None


def _split_key(key: str) -> tuple[str, str]:
    match = re.match(r"^(.*?)\s*\[([^\]]*)\]$", key)
    return (_key(match.group(1)), match.group(2).strip().lower()) if match else (_key(key), "")


def info_for_test(metadata: Mapping[str, object], instrument: str) -> InstrumentInfo:
    """Typed facts from the summary entries of one test (see :class:`InstrumentInfo`)."""
    found: dict[str, object] = {}
    coefficients: dict[int, float] = {}
    for sheet in SUMMARY_SHEETS:  # later sheets (post-test, results) take precedence
        entries = metadata.get(sheet)
        if not isinstance(entries, Mapping):
            continue
        for key, value in entries.items():
            name, unit = _split_key(str(key))
            number = _number(value)
            if number is None:
                continue
            if name.startswith("poissons ratio") and -1 < number <= 0.5:
                found["sample_poisson"] = number
            elif "drift correction" in name and unit != "nm/s" or name.startswith(
                    "measure drift rate"):
                if number in (0.0, 1.0) and "drift correction" in name:
                    found["drift_correction"] = bool(number)
            if unit == "nm/s" and name in ("drift rate", "drift correction", "drift"):
                found["drift_rate_nm_per_s"] = number
            elif name == "frame stiffness correction" and unit in ("n/m", ""):
                if number > 0:
                    found["frame_stiffness_mN_per_nm"] = number * 1e-6
                    found["frame_compliance_nm_per_mN"] = 1.0 / (number * 1e-6)
            elif unit == "gpa" and (name in ("e it", "e", "avg e") or name.startswith(
                    ("e average", "avg modulus", "modulus"))):
                found.setdefault("instrument_modulus_GPa", number)
            elif unit == "gpa" and (name in ("h it", "h", "avg h") or name.startswith(
                    ("h average", "avg hardness", "hardness"))):
                found.setdefault("instrument_hardness_GPa", number)
            match = re.match(r"^area coefficient (\d+)$", name)
            if match:
                coefficients[int(match.group(1))] = number
    if coefficients:
        ordered = [coefficients.get(i, 0.0) for i in range(1, max(coefficients) + 1)]
        found["area_coefficients_nm"] = tuple(ordered)
    return InstrumentInfo(depth_relative_to_surface=True, instrument=instrument,
                          **found)  # type: ignore[arg-type]
