"""Helmut Fischer FISCHERSCOPE (WIN-HCU) text exports.

Tab-separated, decimal commas, Latin-1 with CR LF. The file starts with the test
parameters (``F = ESP n 300.000mN/120s/37s``, ``R = 10% 8 Cycles``), then per indent a
result block (``Block : 1   Value : 3``, ``EIT/(1-vs^2) [GPa]``, ``HIT [N/mm²]``, ...)
followed by an ``F<TAB>h<TAB>t`` table: force in mN, depth in µm, time in s (the
program's fixed units; the table header carries none). A test may load and unload
several times (the ``R = ... Cycles`` parameter); segments are detected from the data.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..curves import CurveReadError, MeasuredCurve
from ..info import InstrumentInfo
from ..registry import ReaderOptions, ReadResult
from .base import collect_tests, decode_text, read_text

__all__ = ["read_fischerscope", "sniff_fischerscope"]

_BLOCK = re.compile(r"^\s*Block\s*:\s*(\d+)\s+Value\s*:\s*(\d+)", re.IGNORECASE)
_TABLE_HEADER = re.compile(r"^\s*F\s*\t\s*h\s*\t\s*t\s*$")
_PARAMETER = re.compile(r"^\s*([A-Z])\s*=\s*(.*?)\s*$")
_DECIMAL_COMMA = re.compile(r"^[+-]?\d+(,\d+)?([eE][+-]?\d+)?$")
# Fixed units of the F / h / t columns: mN, µm, s.
_UNITS = {"load": ("mN", 1.0), "depth": ("um", 1e3), "time": ("s", 1.0)}


def sniff_fischerscope(path: Path, head: bytes) -> bool:
    """A ``Block : n Value : m`` line and an ``F<TAB>h<TAB>t`` table header near the top."""
    if b"\x00" in head[:4096]:
        return False
    lines = decode_text(head).splitlines()[:400]
    return any(_BLOCK.match(line) for line in lines) and any(
        _TABLE_HEADER.match(line) for line in lines
    )


def _number(text: str) -> float | None:
    text = text.strip()
    if not _DECIMAL_COMMA.match(text) and not re.match(r"^[+-]?\d*\.\d+$", text):
        return None
    return float(text.replace(",", "."))


def _results(lines: list[str]) -> dict[str, object]:
    """``Name<TAB>[unit]<TAB>value`` lines of a result block."""
    results: dict[str, object] = {}
    for line in lines:
        fields = [field.strip() for field in line.split("\t")]
        if len(fields) >= 3 and fields[1].startswith("[") and fields[1].endswith("]"):
            value = _number(fields[2])
            if value is not None:
                results[f"{fields[0]} {fields[1]}"] = value
    return results


def _info(results: dict[str, object]) -> InstrumentInfo:
    modulus = results.get("EIT/(1-vs^2) [GPa]")
    hardness = results.get("HIT [N/mm²]")
    return InstrumentInfo(
        instrument_modulus_GPa=modulus,  # type: ignore[arg-type]
        instrument_hardness_GPa=None if hardness is None else float(hardness) * 1e-3,  # type: ignore[arg-type]
        instrument="Fischer FISCHERSCOPE",
    )


def _table(lines: list[str], start: int, source: str) -> tuple[np.ndarray, int]:
    """Numeric rows from line `start` on, until the first line that is not three numbers."""
    values: list[list[float | None]] = []
    number = start
    while number < len(lines):
        fields = lines[number].split("\t")
        if len(fields) < 3 or not lines[number].strip():
            break
        parsed = [_number(field) for field in fields[:3]]
        if None in parsed:
            if values:
                break
            raise CurveReadError(
                f"{source}: line {number + 1} is not three numbers after the 'F h t' header: "
                f"{lines[number].strip()[:60]!r}"
            )
        values.append(parsed)
        number += 1
    return np.array(values, dtype=float).reshape(-1, 3), number


def read_fischerscope(path: Path, options: ReaderOptions) -> ReadResult:
    """One curve per indent (``Block b Value v``)."""
    lines = read_text(path).splitlines()
    parameters: dict[str, str] = {}
    for line in lines[:40]:
        match = _PARAMETER.match(line)
        if match:
            parameters[match.group(1)] = match.group(2)
    attempts = []
    block_at = [i for i, line in enumerate(lines) if _BLOCK.match(line)]
    if not block_at:
        raise CurveReadError(f"{path}: no 'Block : n Value : m' section; not a FISCHERSCOPE "
                             f"export with curves")
    for order, begin in enumerate(block_at):
        end = block_at[order + 1] if order + 1 < len(block_at) else len(lines)
        match = _BLOCK.match(lines[begin])
        name = f"Block {match.group(1)} Value {match.group(2)}"  # type: ignore[union-attr]
        source = f"{path.name}#{name}"

        def attempt(begin=begin, end=end, name=name, source=source) -> MeasuredCurve:
            header = next((i for i in range(begin, end) if _TABLE_HEADER.match(lines[i])), None)
            if header is None:
                raise CurveReadError(f"{source}: no 'F<TAB>h<TAB>t' table after line {begin + 1}")
            table, _ = _table(lines, header + 1, source)
            if table.shape[0] == 0:
                raise CurveReadError(f"{source}: the table after line {header + 1} is empty")
            results = _results(lines[begin:header])
            metadata = {"format": "fischerscope-txt", "parameters": dict(parameters),
                        "results": results, "block": lines[begin].strip(),
                        "columns": {"load": "F", "depth": "h", "time": "t"},
                        "units_in_file": {role: unit for role, (unit, _) in _UNITS.items()}}
            try:
                return MeasuredCurve(
                    depth_nm=table[:, 1] * _UNITS["depth"][1],
                    load_mN=table[:, 0] * _UNITS["load"][1],
                    time_s=table[:, 2] * _UNITS["time"][1],
                    metadata=metadata, source=source, name=name, info=_info(results),
                )
            except ValueError as exc:
                raise CurveReadError(f"{source}: {exc}") from None

        attempts.append((source, name, attempt))
    return collect_tests(path, attempts, options)
