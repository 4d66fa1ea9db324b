"""Micromaterials NanoTest exports: a zip of text files, one per indent.

Each member is a headerless three-column table: time (s), depth (nm), load (mN), as
exported by the NanoTest software (the column order and units micromechanics reads).
Members are read one at a time with size and ratio limits (see :mod:`..xlsx`).

Truncation: a cut archive cannot be opened, or its members fail their CRC (both
reported). Inside a member nothing declares the number of rows, so a member that
was itself cut shows only in its last row: fewer than three numbers (the member is
refused, the others are read), or three numbers without a line end (the NanoTest
software ends every row with CR LF): the last number may be cut, or only the line end
lost, so that row is left out with a warning kept in the curve's ``notes``. A member
cut exactly at a line end leaves no evidence.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from ..curves import CurveReadError, MeasuredCurve
from ..info import InstrumentInfo
from ..registry import ReaderOptions, ReadResult
from ..tables import is_number
from ..ziplimits import read_member_limited
from .base import (
    EMPTY_ZIP_MAGIC,
    ZIP_MAGIC,
    collect_tests,
    decode_text,
    split_lines,
    text_lines,
    unterminated_last_row,
)

__all__ = ["read_micromaterials", "sniff_micromaterials"]


def _text_members(archive: zipfile.ZipFile) -> list[zipfile.ZipInfo]:
    return [info for info in archive.infolist()
            if not info.is_dir() and info.filename.lower().endswith(".txt")
            and not info.filename.startswith("__MACOSX")]


def sniff_micromaterials(path: Path, head: bytes) -> bool:
    """A zip archive of ``.txt`` files (and no spreadsheet parts)."""
    if not head.startswith((ZIP_MAGIC, EMPTY_ZIP_MAGIC)):
        return False
    try:
        with zipfile.ZipFile(path) as archive:
            names = archive.namelist()
            members = _text_members(archive)
            if not members or any(name.endswith((".xml", ".rels")) for name in names):
                return False
            with archive.open(members[0]) as stream:
                first = split_lines(decode_text(stream.read(4096)))[:5]
    except (zipfile.BadZipFile, OSError, ValueError):
        return False
    # The first lines hold three numbers each (time, depth, load).
    return any(len(line.split()) >= 3 and all(is_number(f) for f in line.split()[:3])
               for line in first)


def _parse(text: str, source: str, notes: list[str]) -> np.ndarray:
    """The (time, depth, load) rows of a member; a note on a left-out row goes to `notes`."""
    rows: list[list[float]] = []
    lines, ended = text_lines(text)  # padding after the last row (Ctrl-Z) dropped
    for number, line in enumerate(lines, 1):
        fields = line.split()
        if not fields:
            continue
        last = number == len(lines)
        if len(fields) < 3 or not all(is_number(field) for field in fields[:3]):
            if not rows:
                continue  # a header line, if a version writes one
            # Fewer than three numbers at the very end: the start of a cut row (words
            # there are a footer, refused without calling the member cut).
            cut = (" (the member ends inside this row: truncated)"
                   if last and all(is_number(field) for field in fields) else "")
            raise CurveReadError(f"{source}: line {number} is not three numbers: "
                                 f"{line.strip()[:60]!r}{cut}")
        if last and not ended:
            # Three numbers there: at most the last one is cut (or only the final line
            # end is missing). Left out, with a warning kept in the curve's notes.
            notes.append(unterminated_last_row(source, number, line))
            continue
        rows.append([float(field) for field in fields[:3]])
    return np.array(rows, dtype=float).reshape(-1, 3)


def read_micromaterials(path: Path, options: ReaderOptions) -> ReadResult:
    """One curve per text member, in the archive's order."""
    try:
        archive = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError, ValueError) as exc:
        raise CurveReadError(f"{path}: not a readable zip archive ({exc})") from None
    with archive:
        members = _text_members(archive)
        if not members:
            raise CurveReadError(f"{path}: the zip archive holds no .txt indentation files")

        def attempt(info: zipfile.ZipInfo):
            def read() -> MeasuredCurve:
                source = f"{path.name}#{info.filename}"
                data = read_member_limited(archive, info, path)
                notes: list[str] = []
                table = _parse(decode_text(data), source, notes)
                try:
                    return MeasuredCurve(
                        time_s=table[:, 0], depth_nm=table[:, 1], load_mN=table[:, 2],
                        metadata={"format": "micromaterials-zip", "member": info.filename,
                                  "columns": {"time": 1, "depth": 2, "load": 3},
                                  "units_in_file": {"time": "s", "depth": "nm", "load": "mN"}},
                        source=source, name=Path(info.filename).stem,
                        info=InstrumentInfo(instrument="Micromaterials NanoTest"),
                        notes=tuple(notes),
                    )
                except ValueError as exc:
                    raise CurveReadError(f"{source}: {exc}") from None

            return read

        return collect_tests(
            path, [(f"{path.name}#{m.filename}", Path(m.filename).stem, attempt(m))
                   for m in members], options)
