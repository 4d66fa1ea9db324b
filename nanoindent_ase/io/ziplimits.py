"""Bounded reading of zip members (xlsx parts, Micromaterials text files).

A zip member is refused before it is read if its declared size or compression ratio is
beyond the limits, and while it is read if the bytes actually produced go beyond them
(declared sizes can lie). Members are read in chunks, never whole, where the caller
can stream them. The limits are module defaults that a caller can override per call.
"""

from __future__ import annotations

import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

from .curves import CurveReadError

__all__ = ["DEFAULT_LIMITS", "ZipLimits", "LimitedStream", "read_member_limited"]

BROKEN_ARCHIVE_ERRORS = (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError)
_CHUNK = 1 << 20


@dataclass(frozen=True)
class ZipLimits:
    """Limits on one zip member.

    Attributes
    ----------
    max_bytes : int
        Largest decompressed size of a data part (a worksheet, a text file).
    max_strings_bytes : int
        Largest decompressed size of the shared-strings table.
    max_ratio : float
        Largest decompressed / compressed ratio, checked once past `ratio_grace` bytes
        (instrument XML compresses 4-20x; zip bombs 1000x and more).
    ratio_grace : int
        Bytes below which the ratio is not checked (tiny parts compress very well).
    """

    max_bytes: int = 1 << 30
    max_strings_bytes: int = 64 << 20
    max_ratio: float = 200.0
    ratio_grace: int = 8 << 20


DEFAULT_LIMITS = ZipLimits()


def _where(path: Path | str, member: str) -> str:
    return f"{path}: part {member!r}"


def check_declared(info: zipfile.ZipInfo, path: Path | str, limit: int,
                   limits: ZipLimits = DEFAULT_LIMITS) -> None:
    """Refuse a member whose declared size or ratio is beyond the limits."""
    size, packed = info.file_size, max(info.compress_size, 1)
    if size > limit:
        raise CurveReadError(
            f"{_where(path, info.filename)} declares {size / 2**20:.0f} MB decompressed, more "
            f"than the {limit / 2**20:.0f} MB limit; refused (a zip bomb or not an instrument "
            f"export)"
        )
    if size > limits.ratio_grace and size / packed > limits.max_ratio:
        raise CurveReadError(
            f"{_where(path, info.filename)} declares a compression ratio of {size / packed:.0f}"
            f" (limit {limits.max_ratio:.0f}); refused as a likely zip bomb"
        )


class LimitedStream:
    """A read-only stream over one member that counts what it produces and stops early."""

    def __init__(self, archive: zipfile.ZipFile, info: zipfile.ZipInfo, path: Path | str,
                 limit: int, limits: ZipLimits = DEFAULT_LIMITS):
        check_declared(info, path, limit, limits)
        self._info, self._path, self._limit, self._limits = info, path, limit, limits
        try:
            self._stream = archive.open(info)
        except BROKEN_ARCHIVE_ERRORS as exc:
            raise CurveReadError(f"{_where(path, info.filename)} is damaged or truncated "
                                 f"({exc})") from None
        self.produced = 0

    def read(self, size: int = _CHUNK) -> bytes:
        """Up to `size` bytes (a chunk at most, whatever `size` asks for)."""
        size = _CHUNK if size is None or size < 0 or size > _CHUNK else size
        try:
            data = self._stream.read(size)
        except BROKEN_ARCHIVE_ERRORS as exc:
            raise CurveReadError(f"{_where(self._path, self._info.filename)} is damaged or "
                                 f"truncated after {self.produced} bytes ({exc})") from None
        self.produced += len(data)
        if self.produced > self._limit:
            raise CurveReadError(
                f"{_where(self._path, self._info.filename)} decompresses beyond the "
                f"{self._limit / 2**20:.0f} MB limit; refused (a zip bomb or not an instrument "
                f"export)"
            )
        packed = max(self._info.compress_size, 1)
        if self.produced > self._limits.ratio_grace and \
                self.produced / packed > self._limits.max_ratio:
            raise CurveReadError(
                f"{_where(self._path, self._info.filename)} decompresses more than "
                f"{self._limits.max_ratio:.0f} times its compressed size; refused as a likely "
                f"zip bomb"
            )
        return data

    def close(self) -> None:
        """Close the member stream."""
        self._stream.close()

    def __enter__(self) -> LimitedStream:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()


def read_member_limited(archive: zipfile.ZipFile, info: zipfile.ZipInfo, path: Path | str,
                        limits: ZipLimits = DEFAULT_LIMITS) -> bytes:
    """One whole member (for small parts), within the limits."""
    chunks = []
    with LimitedStream(archive, info, path, limits.max_bytes, limits) as stream:
        while True:
            chunk = stream.read()
            if not chunk:
                break
            chunks.append(chunk)
    return b"".join(chunks)
