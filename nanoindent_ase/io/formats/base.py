"""Helpers shared by the format readers: decoding text, multi-test files, header lines."""

from __future__ import annotations

import re
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path

from ..curves import CurveReadError, MeasuredCurve
from ..registry import ReaderOptions, ReadFailure, ReadResult

__all__ = [
    "EMPTY_ZIP_MAGIC",
    "OLE2_MAGIC",
    "ZIP_MAGIC",
    "collect_tests",
    "decode_text",
    "leading_number",
    "parse_key_value",
    "read_text",
    "split_lines",
    "text_lines",
    "unterminated_last_row",
    "without_file",
]

ZIP_MAGIC = b"PK\x03\x04"
EMPTY_ZIP_MAGIC = b"PK\x05\x06"
OLE2_MAGIC = bytes.fromhex("D0CF11E0A1B11AE1")
#: Text files larger than this are refused (instrument exports are a few MB).
MAX_TEXT_BYTES = 512 * 1024 * 1024

_LINE_END = re.compile(r"\r\n|\r|\n")
#: Not whitespace to ``str.isspace`` but left after a file's last line all the same:
#: DOS end-of-file (Ctrl-Z) and NUL padding.
_PADDING = "\x1a\x00"
_NUMBER_AT_START = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")


def decode_text(data: bytes) -> str:
    """UTF-8 (with or without BOM), else Latin-1 (Windows instrument software, µ = 0xB5)."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def read_text(path: Path) -> str:
    """The file as text, size-checked; OSError becomes a CurveReadError naming the path."""
    try:
        size = path.stat().st_size
        if size > MAX_TEXT_BYTES:
            raise CurveReadError(
                f"{path}: {size / 2**20:.0f} MB is more than the {MAX_TEXT_BYTES / 2**20:.0f} MB "
                f"a text export can have; not read"
            )
        return decode_text(path.read_bytes())
    except OSError as exc:
        raise CurveReadError(f"{path}: cannot read ({exc.strerror or exc})") from None


def split_lines(text: str) -> list[str]:
    """The lines of `text`, split at CR LF, CR and LF only (the exports' line ends).

    Unlike ``str.splitlines``, which also splits at VT, FF, the file/group/record
    separators, NEL (byte 0x85 read as Latin-1, the ellipsis of Windows code page 1252)
    and U+2028/U+2029: those are content (or damage) inside a line, not a line end.
    """
    lines = _LINE_END.split(text)
    if lines[-1] == "":
        lines.pop()  # the text ends with a line end (or is empty): no line after it
    return lines


def text_lines(text: str) -> tuple[list[str], bool]:
    """The lines of `text` up to its last non-blank one, and whether that one ends
    in a line end (CR, LF or CR LF).

    Blank lines, whitespace, NUL and DOS end-of-file (Ctrl-Z) characters after the
    last line are not rows: copy tools and editors add them (a stray space, a form
    feed, Ctrl-Z), so they are dropped first, and only the last line that holds
    something is judged. Instrument software writes every row with its line end, so a
    last row without one may have been cut inside, possibly in the middle of a
    number; only the formats whose writers are known to end every row use the flag
    (not generic text), and only when that last line is a row of their table.
    """
    body = text
    while True:
        stripped = body.rstrip().rstrip(_PADDING)
        if stripped == body:
            break
        body = stripped
    tail = text[len(body):]
    return split_lines(body), not body or "\n" in tail or "\r" in tail


def unterminated_last_row(source: str, line_number: int, line: str) -> str:
    """Warn that the last row of `source` is left out because it has no line end, and
    return the warning's text (for the curve's ``notes``).

    Used where everything the export declares (row counts, schedule) still holds: the
    file may only have lost its final line end (an editor, a copy tool), or been cut
    inside that one row, possibly in the middle of a number. One row left out costs
    nothing; a complete file refused, or a cut number kept, would.
    """
    text = (f"{source}: the last row (line {line_number}, {line.strip()[:40]!r}) has no line "
            f"end, so the file may have been cut inside it; that row is left out")
    warnings.warn(text, UserWarning, stacklevel=3)
    return text


def leading_number(text: str) -> float | None:
    """The number at the start of `text` ("0.05 nm/s" -> 0.05), or None."""
    match = _NUMBER_AT_START.match(text.strip())
    return float(match.group(0)) if match else None


def number_and_rest(text: str) -> tuple[float | None, str]:
    """``"2.0 uN"`` -> ``(2.0, "uN")``."""
    match = _NUMBER_AT_START.match(text.strip())
    if not match:
        return None, text.strip()
    return float(match.group(0)), text.strip()[match.end():].strip()


def parse_key_value(line: str) -> tuple[str, str] | None:
    """``"Key: value"`` or ``"Key = value"`` -> ``(key, value)``, else None."""
    for separator in (":", "="):
        if separator in line:
            key, value = line.split(separator, 1)
            if key.strip():
                return key.strip(), value.strip()
    return None


def without_file(message: str, path: Path, source: str = "") -> str:
    """`message` without the leading ``file#test: `` or ``file: `` that names the file.

    Per-test messages start with their place (``FS1.txt#Block 1 Value 3: ...``, or the
    full path for a damaged zip member); a line that already names the file once (a
    warning about that test, the summary of all failed tests) shows only the rest.
    """
    for prefix in (source, str(path), path.name):
        if prefix and message.startswith(prefix + ": "):
            return message[len(prefix) + 2:]
    return message


def collect_tests(
    path: Path,
    attempts: Iterable[tuple[str, str, Callable[[], MeasuredCurve]]],
    options: ReaderOptions,
) -> ReadResult:
    """Run per-test readers ``(source, name, read)``; skip (and report) the ones that fail
    unless errors='raise'. Tests that ``options.tests`` does not name are not read."""
    curves: list[MeasuredCurve] = []
    failures: list[ReadFailure] = []
    offered: list[str] = []
    reasons: list[tuple[str, str]] = []
    for source, name, attempt in attempts:
        offered.append(name)
        if not options.wants(name):
            continue
        try:
            curves.append(attempt())
        except CurveReadError as exc:
            if options.errors == "raise":
                raise
            failures.append(ReadFailure(source=source, message=str(exc)))
            place = source.split("#", 1)[1] if "#" in source else name  # member, sheet
            reasons.append((place, without_file(str(exc), path, source)))
            warnings.warn(f"skipping {source}: {reasons[-1][1]}", stacklevel=4)
    if not curves and options.errors != "collect" and (failures or options.tests is None):
        # The path once, then each test by its name (their messages named the file too).
        details = "; ".join(f"{place}: {reason}" for place, reason in reasons) or "no test found"
        raise CurveReadError(f"{path}: no curve could be read ({details})")
    return ReadResult(tuple(curves), tuple(failures), tuple(offered))
