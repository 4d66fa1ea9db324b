"""Columns of instrument tables: which column is depth, load, time, ... and in which unit.

Every format reader resolves its table's columns here: by name (the unit in the header
or in a units row), the optional marker/segment text column and the CSM channels
(harmonic contact stiffness, modulus, hardness), with the factors into package units.
Errors name the file and the place (sheet, cell, line).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from .curves import CurveReadError

__all__ = [
    "CHANNELS",
    "ROLE_NAMES",
    "Columns",
    "is_number",
    "resolve_columns",
    "role_of",
    "split_name_and_unit",
    "to_float",
    "unit_factor",
    "units_by_role",
]

# Conversion factors into package units, keyed by normalised unit text.
_UNIT_FACTORS: dict[str, dict[str, float]] = {
    "depth": {"nm": 1.0, "um": 1e3, "mm": 1e6, "m": 1e9},
    "load": {"mn": 1.0, "un": 1e-3, "nn": 1e-6, "n": 1e3},
    "time": {"s": 1.0, "sec": 1.0, "ms": 1e-3, "min": 60.0},
    "stiffness": {"n/m": 1e-6, "mn/nm": 1.0, "un/nm": 1e-3, "n/nm": 1e3, "mn/um": 1e-3},
    "modulus": {"gpa": 1.0, "mpa": 1e-3, "pa": 1e-9},
    "hardness": {"gpa": 1.0, "mpa": 1e-3, "pa": 1e-9},
}
_UNIT_NAMES = {
    "depth": "nm, um/µm, mm, m", "load": "mN, uN/µN, N", "time": "s, ms, min",
    "stiffness": "N/m, mN/nm, uN/nm", "modulus": "GPa, MPa", "hardness": "GPa, MPa",
}
_PACKAGE_UNITS = {"depth": "nm", "load": "mN", "time": "s"}
#: Per-point channels kept on the curve: role -> channel name.
CHANNELS = {
    "stiffness": "harmonic_stiffness_mN_per_nm",
    "modulus": "modulus_GPa",
    "hardness": "hardness_GPa",
}

#: Column names (unit removed, lower case, punctuation as spaces) recognised per role.
#: Exact names rather than substrings, so e.g. Hysitron's "PiezoDisp_nm" is not taken
#: for the depth column "Disp_nm".
ROLE_NAMES = {
    "depth": {
        "depth", "displacement", "disp", "h", "displacement into surface", "indentation depth",
        "penetration", "penetration depth", "indenter depth",
    },
    "load": {"load", "force", "p", "f", "load on sample", "normal load", "indentation load"},
    "time": {"time", "t", "time on sample"},
    "markers": {"markers", "marker", "segment"},
    "stiffness": {"harmonic contact stiffness", "harmonic stiffness", "contact stiffness csm"},
    "modulus": {"modulus", "csm modulus", "modulus csm"},
    "hardness": {"hardness", "csm hardness", "hardness csm"},
}

_UNIT_IN_BRACKETS = re.compile(r"^(?P<name>.*?)\s*[\(\[\{]\s*(?P<unit>[^\)\]\}]*?)\s*[\)\]\}]\s*$")
_UNIT_AFTER_SEPARATOR = re.compile(r"^(?P<name>.*?[A-Za-z].*?)[_\s/]+(?P<unit>[^\s_/]+)$")
# A plain decimal number: no digit-group underscores, no hex, no "infinity".
_PLAIN_NUMBER = re.compile(r"^\s*[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?\s*$")


def _normalise_unit(unit: str) -> str:
    """Lower-case unit text with micro signs spelled ``u``.

    ``Âµ`` is how a UTF-8 ``µ`` looks when a program decoded it as Latin-1; KLA
    exports contain it in their shared strings.
    """
    unit = unit.strip().replace("Âµ", "u").replace("µ", "u").replace("μ", "u")
    return unit.replace(" ", "").lower()


def unit_factor(role: str, unit: str) -> float | None:
    """Factor converting `unit` into package units for `role` (depth/load/time), or None."""
    return _UNIT_FACTORS[role].get(_normalise_unit(unit))


def _is_known_unit(text: str) -> bool:
    normalised = _normalise_unit(text)
    return any(normalised in table for table in _UNIT_FACTORS.values())


def split_name_and_unit(header: str) -> tuple[str, str | None]:
    """Split a column header into its name and unit.

    Examples
    --------
    >>> split_name_and_unit("Depth (nm)")
    ('Depth', 'nm')
    >>> split_name_and_unit("depth [um]")
    ('depth', 'um')
    >>> split_name_and_unit("load_mN")
    ('load', 'mN')
    >>> split_name_and_unit("Load On Sample")
    ('Load On Sample', None)
    """
    header = str(header).strip()
    match = _UNIT_IN_BRACKETS.match(header)
    if match and match.group("name"):
        return match.group("name").strip(), match.group("unit").strip() or None
    match = _UNIT_AFTER_SEPARATOR.match(header)
    if match and _is_known_unit(match.group("unit")):
        return match.group("name").strip(), match.group("unit")
    return header, None


def role_of(name: str) -> str | None:
    """The role ("depth", "load", "time", "markers", ...) a column name plays, or None."""
    key = " ".join(re.sub(r"[^0-9a-z]+", " ", name.lower()).split())
    for role, names in ROLE_NAMES.items():
        if key in names:
            return role
    return None


def is_number(text: str) -> bool:
    """Whether `text` is a plain decimal number (``1_000``, ``0x10``, ``inf`` are not)."""
    return bool(_PLAIN_NUMBER.match(text))


def to_float(value: object) -> float | None:
    """A cell as float; None for empty; ValueError for text that is no plain number."""
    if value is None:
        return None
    if isinstance(value, bool):
        raise ValueError(value)
    if isinstance(value, (int, float)):
        return float(value)
    text = str(value).strip()
    if text == "":
        return None
    if not _PLAIN_NUMBER.match(text):
        if text.lower() in ("nan", "-nan"):
            return math.nan
        raise ValueError(text)
    return float(text)


def _name_key(text: str) -> str:
    return " ".join(re.sub(r"[^0-9a-zµ]+", " ", text.lower()).split())


def units_by_role(
    units_override: Mapping[str, str] | None,
    columns: Sequence[tuple[str, str | None]],
    *,
    source: str,
) -> dict[str, str]:
    """The ``units=`` mapping of :func:`~nanoindent_ase.io.read_curves` keyed by role.

    A key is a role (``"depth"``, ``"load"``, ``"time"``, ``"stiffness"``, ``"modulus"``,
    ``"hardness"``, or a column name a role is recognised by, such as ``"force"``) or the
    name of one of the table's columns (with or without its unit, any case). A column
    name is more specific than a role and wins over it.

    Parameters
    ----------
    columns : sequence of (header, role or None)
        The table's column headers and the role each plays.

    Raises
    ------
    ValueError
        For a key that is neither, naming it, the roles and the table's columns.
    """
    by_role: dict[str, str] = {}
    by_column: dict[str, str] = {}
    for key, unit in (units_override or {}).items():
        wanted = _name_key(str(key))
        role = wanted if wanted in _UNIT_FACTORS else role_of(str(key))
        matches = [(header, column_role) for header, column_role in columns
                   if wanted in (_name_key(header), _name_key(split_name_and_unit(header)[0]))]
        if matches:
            column_role = matches[0][1]
            if column_role is not None:
                by_column[column_role] = unit
        elif role is not None and role != "markers":
            by_role.setdefault(role, unit)
        else:
            headers = [header for header, _ in columns]
            raise ValueError(
                f"units: unknown key {key!r} for {source}; expected a column role "
                f"({', '.join(_UNIT_FACTORS)}) or a column name of the file {headers}"
            )
    return {**by_role, **by_column}


@dataclass(frozen=True)
class Columns:
    """Where depth/load/time/markers/channels sit in a table and how to convert them."""

    index: Mapping[str, int]
    factor: Mapping[str, float]
    label: Mapping[str, str]
    unit: Mapping[str, str]


def resolve_columns(
    names: Sequence[object],
    units: Sequence[object] | None,
    *,
    source: str,
    units_override: Mapping[str, str] | None,
    locate_column: Callable[[int], str],
) -> Columns:
    """Find the depth/load (time, markers, CSM channels) columns by name and their units."""
    index: dict[str, int] = {}
    unit_of: dict[str, str | None] = {}
    label: dict[str, str] = {}
    for position, raw_name in enumerate(names):
        if raw_name is None or str(raw_name).strip() == "":
            continue
        name, unit = split_name_and_unit(str(raw_name))
        role = role_of(name)
        if role is None or role in index:  # first matching column wins
            continue
        if unit is None and units is not None and position < len(units):
            unit_cell = units[position]
            unit = str(unit_cell).strip() if unit_cell not in (None, "") else None
        index[role] = position
        unit_of[role] = unit
        label[role] = str(raw_name).strip()
    found = [str(name).strip() for name in names if name not in (None, "")]
    for role, examples in (
        ("depth", "'Depth (nm)', 'DEPTH', 'Displacement Into Surface' or 'Disp_nm'"),
        ("load", "'Load (mN)', 'LOAD', 'Load On Sample' or 'Force_uN'"),
    ):
        if role not in index:
            raise CurveReadError(
                f"{source}: no {role} column; found columns {found}; expected one named like "
                f"{examples}"
            )
    headers = [(str(name).strip(), role_of(split_name_and_unit(str(name))[0]))
               for name in names if name is not None and str(name).strip()]
    overrides = units_by_role(units_override, headers, source=source)
    factor: dict[str, float] = {}
    unit_used: dict[str, str] = {}
    for role in ("depth", "load", "time", *CHANNELS):
        if role not in index:
            continue
        unit = unit_of[role] or overrides.get(role)
        where = f"{source}: column {label[role]!r} ({locate_column(index[role])})"
        if unit is None and role in CHANNELS:
            del index[role]  # an unnamed-unit extra column is left out, not guessed
            continue
        if unit is None:
            if role == "time":
                unit = "s"  # time is auxiliary; seconds is what every exporter writes
            else:
                raise CurveReadError(
                    f"{where} has no unit; expected the {role} unit in the header, e.g. "
                    f"'{role.capitalize()} ({_PACKAGE_UNITS[role]})' with one of "
                    f"{_UNIT_NAMES[role]}, or pass units={{'{role}': '{_PACKAGE_UNITS[role]}'}}"
                )
        value = unit_factor(role, unit)
        if value is None:
            if role in CHANNELS:
                del index[role]
                continue
            raise CurveReadError(
                f"{where} has unit {unit!r}, which is not a {role} unit; expected one of "
                f"{_UNIT_NAMES[role]}"
            )
        factor[role] = value
        unit_used[role] = unit
    return Columns(index=index, factor=factor, label=label, unit=unit_used)
