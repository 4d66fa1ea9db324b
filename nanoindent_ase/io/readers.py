"""Read indentation curves from instrument files into :class:`MeasuredCurve` objects.

Built-in formats (detected from the content, not the extension; one module each in
:mod:`nanoindent_ase.io.formats`):

- ``xlsx``: KLA/Keysight G200/iNano exports, one ``Test N`` sheet per indent.
- ``xls``: legacy Agilent/MTS XP/G200 workbooks (optional extra, python-calamine).
- ``hld``: Bruker/Hysitron ``.hld`` (header with segments and tip area, data sections).
- ``triboscan``: Bruker/Hysitron TriboScan ``.txt`` exports.
- ``fischerscope``: Fischer FISCHERSCOPE text (decimal commas, several cycles).
- ``micromaterials``: Micromaterials NanoTest zips, one text file per indent.
- ``text``: generic CSV/TSV/whitespace text with a header naming columns and units.

Further formats: :func:`register_reader`. Every error names the file and the place in
it (sheet, cell, line); a bad test inside a multi-test file is skipped with a warning
rather than aborting the whole file.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from pathlib import Path

from .curves import CurveReadError, MeasuredCurve
from .registry import (
    HEAD_BYTES,
    ReaderOptions,
    ReadFailure,
    ReadResult,
    reader_for,
    register_reader,
    registered_readers,
    sniff_format,
    unregister_reader,
)
from .tables import split_name_and_unit, unit_factor

__all__ = [
    "FORMATS",
    "ReadFailure",
    "ReadResult",
    "ReaderOptions",
    "detect_format",
    "read_curves",
    "register_reader",
    "registered_readers",
    "split_name_and_unit",
    "unit_factor",
    "unregister_reader",
]

#: Built-in values of ``read_curves(format=...)`` (registered readers add theirs).
FORMATS = ("auto", "xlsx", "xls", "hld", "triboscan", "fischerscope", "micromaterials", "text")

_KNOWN = (
    ".xlsx, .xls, Hysitron .hld, TriboScan .txt, FISCHERSCOPE .txt, Micromaterials .zip "
    "or delimited text with a header"
)


def _head(path: Path) -> bytes:
    try:
        with path.open("rb") as handle:
            return handle.read(HEAD_BYTES)
    except OSError as exc:
        raise CurveReadError(f"{path}: cannot open ({exc.strerror or exc})") from None


def detect_format(path: str | Path) -> str:
    """Format name of `path` from its content (the first registered sniffer that accepts it).

    Raises
    ------
    CurveReadError
        If the file is missing, empty, binary of an unknown kind, or text without a
        table.
    """
    path = Path(path)
    if path.is_dir():
        raise CurveReadError(f"{path}: is a directory; expected an instrument file")
    head = _head(path)
    if not head:
        raise CurveReadError(f"{path}: the file is empty; expected indentation data")
    kind = sniff_format(path, head)
    if kind is None:
        what = "binary content" if b"\x00" in head[:4096] else "no table of columns found"
        raise CurveReadError(f"{path}: unreadable, not a known format ({what}); expected {_KNOWN}")
    return kind


def _check_units(units: Mapping[str, str] | None) -> None:
    """Refuse a ``units=`` mapping whose keys or units are not strings (keys are column
    roles or column names, matched by the readers)."""
    if units is None:
        return
    if not isinstance(units, Mapping):
        raise ValueError(f"units must be a mapping like {{'depth': 'nm', 'load': 'mN'}}, "
                         f"got {units!r}")
    for key, unit in units.items():
        if not isinstance(key, str):
            raise ValueError(f"units: keys must be column roles or names, got {key!r}")
        if not isinstance(unit, str):
            raise ValueError(f"units[{key!r}] must be a unit name such as 'nm', got {unit!r}")


def _requested_tests(tests) -> tuple[str, ...] | None:
    """The test names of read_curves' ``tests``, stripped (None: all)."""
    if tests is None:
        return None
    names = (tests,) if isinstance(tests, str) else tests
    try:
        names = tuple(names)
    except TypeError:
        raise ValueError(f"tests must be a test name or names (str), got {tests!r}") from None
    if not names or not all(isinstance(name, str) and name.strip() for name in names):
        raise ValueError(f"tests must be non-empty test names (str), e.g. 'Test 1'; "
                         f"got {tests!r}")
    return tuple(name.strip() for name in names)


def read_curves(
    path: str | Path,
    *,
    format: str = "auto",  # noqa: A002 - the natural keyword for callers
    units: Mapping[str, str] | None = None,
    errors: str = "warn",
    add_preload: bool = True,
    tests: str | Iterable[str] | None = None,
):
    """Read the indentation curves in a file (every one, or the tests named).

    Parameters
    ----------
    path : str or Path
        The instrument file.
    format : str
        ``"auto"`` detects the format from the content (so a wrong extension does not
        matter); otherwise a name of :func:`registered_readers` (``"xlsx"``, ``"xls"``,
        ``"hld"``, ``"triboscan"``, ``"fischerscope"``, ``"micromaterials"``,
        ``"text"`` or a registered one).
    units : dict, optional
        Units to assume for columns whose header has none, e.g.
        ``{"depth": "nm", "load": "mN"}``. Keys are column roles (``"depth"``,
        ``"load"``, ``"time"``, ``"stiffness"``, ``"modulus"``, ``"hardness"``, or a name a
        role goes by, such as ``"force"``) or the file's own column names (any case, with
        or without the unit; a column name wins over its role). Units written in the
        file take precedence.
    errors : {"warn", "raise", "collect"}
        What to do with a bad test inside a multi-test file: ``"warn"`` skips it with a
        warning, ``"raise"`` re-raises, ``"collect"`` also skips (with a warning) and
        returns ``(curves, failures)``.
    add_preload : bool
        TriboScan exports measure load from a preload; add it back (the amount is kept
        in ``metadata["preload_mN"]`` either way).
    tests : str or iterable of str, optional
        Read only the tests with these names (``curve.name``, any case), e.g.
        ``["Test 1", "Test 3"]`` of a KLA workbook; multi-test readers skip the other tests
        before parsing them. A name the file does not hold is a ValueError listing the
        names it does.

    Returns
    -------
    list of MeasuredCurve
        Depth in nm, load in mN, time in s, with segments, cycles, typed ``info`` and
        extra ``channels``. With ``errors="collect"`` a tuple ``(curves, failures)``
        with failures a list of :class:`ReadFailure`.

    Raises
    ------
    CurveReadError
        The file is unreadable, truncated, too large or a zip bomb, lacks depth/load
        columns, has unit-less headers, or has non-numeric cells (single-test formats);
        the message names the file and the place.
    ValueError
        For bad arguments, among them a ``units`` key that is neither a role nor a
        column of the file (the message names the key, the roles and the columns).
    ImportError
        For ``.xls`` when the optional ``xls`` extra (python-calamine) is missing.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise ValueError(f"path must be a file path (str or Path), got {path!r}")
    path = Path(path)
    _check_units(units)
    if not isinstance(format, str) or (format != "auto" and format not in registered_readers()):
        raise ValueError(
            f"format must be 'auto' or one of {registered_readers()}, got {format!r}"
        )
    if errors not in ("warn", "raise", "collect"):
        raise ValueError(f"errors must be 'warn', 'raise' or 'collect', got {errors!r}")
    if not path.exists():
        raise CurveReadError(f"{path}: no such file")
    kind = detect_format(path) if format == "auto" else format
    if path.is_dir():
        raise CurveReadError(f"{path}: is a directory; expected an instrument file")
    requested = _requested_tests(tests)
    wanted = None if requested is None else frozenset(name.lower() for name in requested)
    options = ReaderOptions(units=units, errors=errors, add_preload=bool(add_preload),
                            tests=wanted)
    result = reader_for(kind).read(path, options)
    if isinstance(result, ReadResult):
        curves, failures = list(result.curves), list(result.failures)
        offered = list(result.offered)
    else:
        curves, failures, offered = list(result), [], []
    if requested is not None:
        offered = offered or [curve.name for curve in curves]
        held = {name.strip().lower() for name in offered}
        missing = [name for name in requested if name.lower() not in held]
        if missing:
            raise ValueError(f"{path}: no test named {', '.join(map(repr, missing))}; "
                             f"the file holds {', '.join(map(repr, offered)) or 'none'}")
        curves = [curve for curve in curves if options.wants(curve.name)]
    for curve in curves:
        if not isinstance(curve, MeasuredCurve):
            raise TypeError(f"reader {kind!r} returned {type(curve).__name__} for {path}, "
                            f"expected MeasuredCurve objects")
    if errors == "collect":
        return curves, failures
    return curves
