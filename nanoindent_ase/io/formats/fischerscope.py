"""Helmut Fischer FISCHERSCOPE (WIN-HCU) text exports.

Tab-separated, decimal commas (or points), Latin-1 with CR LF. The file starts with the test
parameters (``F = ESP n 300.000mN/120s/37s``, ``R = 10% 8 Cycles``), then per indent a
result block (``Block : 1   Value : 3``, ``EIT/(1-vs^2) [GPa]``, ``HIT [N/mm²]``, ...)
followed by an ``F<TAB>h<TAB>t`` table: force in mN, depth in µm, time in s (the
program's fixed units; the table header carries none). A test may load and unload
several times (the ``R = ... Cycles`` parameter); segments are detected from the data.

Truncated exports (a file cut short, e.g. a copy that stopped) are refused curve by
curve, from what the export states about each indent; the complete indents of the
same file are still read. The evidence used:

- The last row has no line end: the program ends every row with one, so the file
  may have been cut inside that row, possibly in the middle of a number. Padding
  after the last line (blank lines, spaces, a form feed, Ctrl-Z) is not a row, nor is
  a footer or header line without its line end.
- The ``HM  F/t/tc= value`` line written before each block (ISO 14577 designation:
  maximum force in N, loading time and creep time in s, measured by the instrument
  over the whole indent): the table must reach that force (within one sample's force
  step: without a creep hold the peak falls between two samples) and last at least
  the loading plus creep time.
- The unloading fit range (``20.95%  -  95.33% Fmax``, data-derived bounds of the
  power-law fit of the unloading) and, for cyclic tests, ``R = 10% 8 Cycles`` (each
  cycle unloads to that fraction of its peak): the unloading after the peak must
  come down that far.
- The statistics of each block (``1<TAB>Number of block``, its values, then
  ``10<TAB>n<TAB>Statistics of block``; the first block's at the top of the file)
  count its indents: a file holding fewer indents of a block than counted reports
  the missing ones as failures (compared by count: an indent taken out leaves the
  others their value numbers).

The times of the ``F = ESP n 300.000mN/120s/37s`` parameter are not used: in cyclic
(ESP) tests they do not add up to the recorded schedule (the sample's 120 s table
has no 37 s hold), so they cannot tell a complete curve from a cut one.

Broken rows: the program writes each table as one unbroken run of ``F<TAB>h<TAB>t``
rows (exactly three numbers; no empty line, no text, no row with a field missing or
two rows run together) up to the next indent's header (file name and date, ``HM``
line, ``Block`` line), the next block's statistics, or the end of the file. A line
that is not such a row ends the table only if no further row follows before the next
``Block`` line, ``Number of block`` line or table header, and the line does not look
like a damaged row (fields holding digits only); otherwise the indent is refused,
naming the line, instead of being read as a curve that silently stops there or, for
two merged rows, as one row with the next row's force run into its time. A line of
words in place of the very last row of a table cannot be told from a header line of
the next indent.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..curves import CurveReadError, MeasuredCurve
from ..info import InstrumentInfo
from ..registry import ReaderOptions, ReadResult
from .base import (
    collect_tests,
    decode_text,
    read_text,
    split_lines,
    text_lines,
    unterminated_last_row,
)

__all__ = ["read_fischerscope", "sniff_fischerscope"]

_BLOCK = re.compile(r"^\s*Block\s*:\s*(\d+)\s+Value\s*:\s*(\d+)", re.IGNORECASE)
_TABLE_HEADER = re.compile(r"^\s*F\s*\t\s*h\s*\t\s*t\s*$")
_PARAMETER = re.compile(r"^\s*([A-Z])\s*=\s*(.*?)\s*$")
# A value as the program writes it (%g): decimal comma or point, an exponent below
# 1e-4 or from 1e6 on ("5,2e-05" or "5.2e-05").
_NUMBER = re.compile(r"^[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?$")
# Fixed units of the F / h / t columns: mN, µm, s.
_UNITS = {"load": ("mN", 1.0), "depth": ("um", 1e3), "time": ("s", 1.0)}
_DECIMAL = r"\d+(?:[.,]\d+)?"
# "HM  0.299995/    117.0/      0.0=   3928.6": force (N) / loading time / creep time (s).
_HM = re.compile(rf"^\s*HM\s+(?P<force>{_DECIMAL})\s*/\s*(?P<load>{_DECIMAL})\s*/\s*"
                 rf"(?P<creep>{_DECIMAL})\s*=")
# "20.95%  -  95.33% Fmax     Epsilon = 0.750": the unloading fit's force range.
_FIT_RANGE = re.compile(rf"^\s*(?P<low>{_DECIMAL})\s*%\s*-\s*(?P<high>{_DECIMAL})\s*%\s*Fmax",
                        re.IGNORECASE)
# "R = 10% 8 Cycles": each cycle unloads to 10 % of its peak force.
_CYCLES = re.compile(rf"^\s*(?P<percent>{_DECIMAL})\s*%\s+(?P<cycles>\d+)\s+Cycles?\b",
                     re.IGNORECASE)
_BLOCK_NUMBER = re.compile(r"^\s*(\d+)\s*\t\s*Number of block\s*$", re.IGNORECASE)
_VALUE_COUNT = re.compile(r"^\s*(\d+)\s*\t\s*n\s*\t\s*Statistics of block\s*$",
                          re.IGNORECASE)
# Tolerances of the truncation checks, as fractions of the peak force. Force control
# holds the peak to 1e-4 and the cycles unload to R within 0.3 % in the sample; the
# margins are far wider, so only a curve missing a real part of its schedule is refused.
_PEAK_TOLERANCE = 0.01
_FIT_BOTTOM_TOLERANCE = 0.01
_CYCLE_BOTTOM_TOLERANCE = 0.02


def sniff_fischerscope(path: Path, head: bytes) -> bool:
    """A ``Block : n Value : m`` line and an ``F<TAB>h<TAB>t`` table header near the top."""
    if b"\x00" in head[:4096]:
        return False
    lines = split_lines(decode_text(head))[:400]
    return any(_BLOCK.match(line) for line in lines) and any(
        _TABLE_HEADER.match(line) for line in lines
    )


def _number(text: str) -> float | None:
    text = text.strip()
    return float(text.replace(",", ".")) if _NUMBER.match(text) else None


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


def _table(lines: list[str], start: int) -> tuple[np.ndarray, int]:
    """The rows from line `start` on, up to the first line that is not a row."""
    values: list[list[float]] = []
    number = start
    while number < len(lines):
        row = _row(lines[number])
        if row is None:
            break
        values.append(row)
        number += 1
    return np.array(values, dtype=float).reshape(-1, 3), number


_NOT_FINITE = {"nan", "-nan", "inf", "+inf", "-inf", "infinity", "-infinity"}


def _fields(line: str) -> list[str]:
    """The tab fields of `line`, without empty fields after the third."""
    fields = line.split("\t")
    while len(fields) > 3 and not fields[-1].strip():
        fields.pop()
    return fields


def _row(line: str) -> list[float] | None:
    """F, h, t of a table row (exactly three numbers), or None.

    Exactly three: a line end lost between two rows makes one line of five fields
    (``0,64<TAB>0,0397<TAB>10,668<TAB>0,0409<TAB>1,1``) whose first three look like a
    row, with the next row's force run into the time.
    """
    fields = _fields(line)
    if len(fields) != 3:
        return None
    parsed = [_number(field) for field in fields]
    return None if None in parsed else parsed  # type: ignore[return-value]


def _damaged_row(line: str) -> bool:
    """A line that is a table row with a field missing, spoilt or too many, not a
    header line.

    At least one field a number, and every field empty, holding a digit, or a
    not-a-number token: ``29,99<TAB><TAB>120``, ``29,99<TAB>120``,
    ``29,9x9<TAB>0,89<TAB>120``, ``29,99<TAB>NaN<TAB>120``, two rows run together. The
    lines that follow a table (``FS1.hap   26.05.2020  15:20:59``,
    ``HM  0.29/117.0/0.0= 3928.6``) are one field that is not a number; result lines
    (``Wt<TAB>[µJ]<TAB>0.1``) and a block's value rows (``3928,59<TAB>44,652<TAB>6,01398
    <TAB>HM<TAB>x<TAB>y``) hold words.
    """
    fields = [field.strip() for field in _fields(line)]
    return (any(_number(field) is not None for field in fields)
            and all(not field or field.lower() in _NOT_FINITE
                    or any(c.isdigit() for c in field) for field in fields))


def _why_not_a_row(line: str) -> str:
    """What keeps `line` from being an ``F<TAB>h<TAB>t`` row, as a predicate."""
    fields = _fields(line)
    if not line.strip():
        return "is empty"
    if len(fields) != 3:
        return f"has {len(fields)} field{'s' if len(fields) > 1 else ''}, not the three F, h, t"
    bad = next((field.strip() for field in fields if _number(field) is None), "")
    return f"has {bad[:20]!r} where a number belongs" if bad else "has an empty field"


def _broken_row(lines: list[str], stop: int, end: int) -> str | None:
    """Why the table that stops at line `stop` (0-based) was broken there, or None.

    `end` is the next indent's ``Block`` line (or the end of the file): the table may
    only be followed by that indent's header lines (or nothing). A row that comes
    after `stop` before `end`, or a `stop` line that is itself a damaged row, means
    the table was broken in the middle rather than finished. The table's region ends
    at a block's statistics (``2<TAB>Number of block``, whose value rows come next) or
    another table header, too: rows after those are not this table's.
    """
    if stop >= end:
        return None
    region = next((number for number in range(stop, end)
                   if _BLOCK_NUMBER.match(lines[number]) or _TABLE_HEADER.match(lines[number])),
                  end)
    resumed = next((number for number in range(stop + 1, region) if _row(lines[number])), None)
    if resumed is None and not _damaged_row(lines[stop]):
        return None  # the header of the next indent, or a footer
    text = lines[stop].strip()
    shown = f"{text[:40]!r}" + ("..." if len(text) > 40 else "")
    if resumed is None:
        where = "it is the last row of the table, damaged"
    else:
        after = sum(1 for number in range(resumed, region) if _row(lines[number]))
        where = (f"the table goes on at line {resumed + 1} ({after} more row"
                 f"{'s' if after > 1 else ''}), which would be dropped from the curve")
    return f"line {stop + 1} ({shown}) {_why_not_a_row(lines[stop])}; {where}"


def _float(text: str) -> float:
    return float(text.replace(",", "."))


def _designation(lines: list[str], block: int) -> re.Match[str] | None:
    """The ``HM F/t/tc=`` line of the indent whose ``Block`` line is `block`.

    The program writes it just above the ``Block : b Value : v`` line (after the file
    name and date); look back over those few lines only, not into the previous table.
    """
    for number in range(block - 1, max(block - 8, -1), -1):
        line = lines[number]
        if _BLOCK.match(line) or _TABLE_HEADER.match(line) or len(line.split("\t")) >= 3:
            return None
        match = _HM.match(line)
        if match:
            return match
    return None


def _elapsed(time_s: np.ndarray) -> float:
    """Time the table spans, counting across a reset of the clock (one step per reset)."""
    if time_s.size < 2:
        return float(time_s[0]) if time_s.size else 0.0
    steps = np.diff(time_s)
    forward = steps[steps > 0]
    step = float(np.median(forward)) if forward.size else 0.0
    return float(time_s[0] + forward.sum() + step * np.count_nonzero(steps <= 0))


def _truncation(
    table: np.ndarray, lines: list[str], block: int, header: int, parameters: dict[str, str],
) -> str | None:
    """Why the table of one indent stops before the schedule its block declares, or None.

    `table` holds F (mN), h, t (s) rows; `block` and `header` are the line indices of
    the ``Block`` line and of the ``F h t`` header.
    """
    load, time = table[:, 0], table[:, 2]
    peak_at = int(np.argmax(load))
    peak = float(load[peak_at])
    end = f"ends at t = {time[-1]:g} s, F = {load[-1]:g} mN"
    designation = _designation(lines, block)
    if designation is not None:
        force_mN = 1e3 * _float(designation.group("force"))
        loading, creep = _float(designation.group("load")), _float(designation.group("creep"))
        stated = "'" + " ".join(designation.group(0).rstrip("= ").split()) + "'"
        # A sharp peak (no creep hold) falls between two samples: the highest sample
        # may be up to one sample's force step below HM's force.
        steps = np.abs(np.diff(load[max(peak_at - 1, 0):peak_at + 2]))
        step_mN = float(steps.max()) if steps.size else 0.0
        if peak + step_mN < force_mN * (1 - _PEAK_TOLERANCE):
            return (f"the table {end} and never reaches the maximum force of the block's "
                    f"{stated} ({force_mN:g} mN; highest in the table {peak:g} mN, force "
                    f"steps there {step_mN:.3g} mN)")
        step = float(np.median(np.abs(np.diff(time)))) if time.size > 1 else 0.0
        needed = (loading + creep) * (1 - _PEAK_TOLERANCE) - 2 * step
        if _elapsed(time) < needed:
            return (f"the table spans {_elapsed(time):g} s but the block's {stated} declares "
                    f"{loading:g} s of loading and {creep:g} s of creep ({end})")
    bottoms = []
    for line in lines[block:header]:
        fit = _FIT_RANGE.match(line)
        if fit:
            low = _float(fit.group("low")) / 100
            bottoms.append((low + _FIT_BOTTOM_TOLERANCE,
                            f"down to {100 * low:g} % of Fmax (the block's unloading fit "
                            f"range {fit.group(0).strip()!r})"))
            break
    cycles = _CYCLES.match(parameters.get("R", ""))
    if cycles:
        fraction = _float(cycles.group("percent")) / 100
        bottoms.append((fraction + _CYCLE_BOTTOM_TOLERANCE,
                        f"down to {100 * fraction:g} % of Fmax (R = {parameters['R']})"))
    if bottoms:
        bottom, reason = min(bottoms)
        lowest = float(load[peak_at:].min())
        if lowest > bottom * peak:
            return (f"the unloading stops at {lowest:g} mN ({100 * lowest / peak:.3g} % of the "
                    f"peak {peak:g} mN; the table {end}) but should come {reason}")
    return None


def _declared_values(lines: list[str]) -> dict[int, tuple[int, int]]:
    """Block number -> (number of values, line index of that count), from the block
    statistics (``1<TAB>Number of block`` ... ``10<TAB>n<TAB>Statistics of block``).

    The first block's come at the top of the file; those of a later block may come
    between indents, so the whole file is searched (table rows are numbers only).
    """
    declared: dict[int, tuple[int, int]] = {}
    block = None
    for index, line in enumerate(lines):
        number = _BLOCK_NUMBER.match(line)
        if number:
            block = int(number.group(1))
            continue
        count = _VALUE_COUNT.match(line)
        if count and block is not None and block not in declared:
            declared[block] = (int(count.group(1)), index)
    return declared


def read_fischerscope(path: Path, options: ReaderOptions) -> ReadResult:
    """One curve per indent (``Block b Value v``)."""
    lines, ended = text_lines(read_text(path))
    # The program ends every row with CR LF: no line end means the last row was cut.
    cut_row = None if ended else len(lines) - 1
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
            table, stop = _table(lines, header + 1)
            # The file's last line has no line end and is this table's last row (read,
            # or damaged where the table stops; not a footer or the next header): leave
            # it out (its numbers may be cut), and let the declared schedule decide
            # whether more than that row is missing.
            cut = cut_row if cut_row is not None and header < cut_row <= stop else None
            if cut == stop and not _damaged_row(lines[stop]):
                cut = None
            if cut is not None and cut < stop:
                table = table[:-1]
            broken = None if cut == stop else _broken_row(lines, stop, end)
            if broken is not None:
                raise CurveReadError(f"{source}: broken row in the F/h/t table: {broken}")
            if table.shape[0] == 0:
                raise CurveReadError(f"{source}: the table after line {header + 1} is empty")
            reason = _truncation(table, lines, begin, header, parameters)
            if reason is not None:
                unended = "" if cut is None else f"; its last row (line {cut + 1}) has no line end"
                raise CurveReadError(
                    f"{source}: truncated: {reason}{unended}; the export was cut short "
                    f"(table lines {header + 2}..{header + 1 + len(table)})")
            notes = (() if cut is None
                     else (unterminated_last_row(source, cut + 1, lines[cut]),))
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
                    notes=notes,
                )
            except ValueError as exc:
                raise CurveReadError(f"{source}: {exc}") from None

        attempts.append((source, name, attempt))
    attempts.extend(_missing_values(path, lines, block_at))
    return collect_tests(path, attempts, options)


def _missing_values(path: Path, lines: list[str], block_at: list[int]):
    """Attempts that fail for the indents the statistics count but the file lacks.

    Compared by count: an export may hold fewer indents than the statistics count
    (cut short, or an indent deleted), never more. The missing ones are named by the
    highest value numbers up to the count that the file lacks (a cut loses the last
    indents).
    """
    found: dict[int, list[int]] = {}
    for begin in block_at:
        match = _BLOCK.match(lines[begin])
        found.setdefault(int(match.group(1)), []).append(int(match.group(2)))  # type: ignore[union-attr]
    for block, (count, at) in _declared_values(lines).items():
        values = found.get(block, [])
        lacking = count - len(values)
        if lacking <= 0:
            continue
        numbers = [value for value in range(1, count + 1) if value not in values][-lacking:]
        top = max([count, *values])  # value numbers repeated: name further ones
        numbers += range(top + 1, top + 1 + lacking - len(numbers))
        last = (f"the last 'Block {block} Value {values[-1]}'" if values
                else "none of that block")
        for value in numbers:
            name = f"Block {block} Value {value}"
            source = f"{path.name}#{name}"
            message = (f"{source}: missing: the statistics count {count} values in block "
                       f"{block} (line {at + 1}, {' '.join(lines[at].split())!r}) but the "
                       f"file holds {len(values)} indents of that block, {last}; the export "
                       f"was cut short or an indent taken out")

            def attempt(message=message) -> MeasuredCurve:
                raise CurveReadError(message)

            yield source, name, attempt
