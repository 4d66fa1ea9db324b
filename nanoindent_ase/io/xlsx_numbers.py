"""Vectorised reading of worksheet XML bytes: tag offsets, fields and integers.

The fast worksheet scan (:mod:`nanoindent_ase.io.xlsx_scan`) finds every tag of a
chunk from the offsets of its ``<`` bytes, classified by the two bytes after each, and
reads the fields between them with numpy, without a Python object per cell.
"""

from __future__ import annotations

import numpy as np

__all__ = ["PADDING", "Tags", "fields", "integers_until_quote"]

#: Zero bytes appended to a chunk so that a field window never runs past its end.
PADDING = 64


class Tags:
    """Offsets of the tags of one chunk, classified by their first bytes.

    Parameters
    ----------
    buffer : ndarray of uint8
        The chunk followed by :data:`PADDING` zero bytes.
    """

    def __init__(self, buffer: np.ndarray):
        self.buffer = buffer
        self.opening = np.flatnonzero(buffer == 60)  # every "<"
        self.second = buffer[self.opening + 1]
        self.third = buffer[self.opening + 2]

    def starting(self, pattern: bytes, among: np.ndarray | None = None) -> np.ndarray:
        """Indices into :attr:`opening` of the tags that start with `pattern` (``b"<c "``)."""
        index = np.flatnonzero((self.second == pattern[1]) & (self.third == pattern[2])) \
            if among is None else among
        for offset in range(3, len(pattern)):
            index = index[self.buffer[self.opening[index] + offset] == pattern[offset]]
        return index

    def all_start_with(self, index: np.ndarray, pattern: bytes) -> bool:
        """Whether every tag of `index` starts with `pattern`."""
        at = self.opening[index]
        return all(bool(np.all(self.buffer[at + offset] == pattern[offset]))
                   for offset in range(1, len(pattern)))


def fields(buffer: np.ndarray, starts: np.ndarray, widths: np.ndarray, width: int) -> np.ndarray:
    """``(n, width)`` bytes of each field, zero beyond its own width.

    `buffer` must hold at least `width` bytes after every start (see :data:`PADDING`).
    """
    windows = np.lib.stride_tricks.sliding_window_view(buffer, width)
    chars = windows[starts]
    chars *= np.arange(width)[None, :] < widths[:, None]
    return chars


def integers_until_quote(buffer: np.ndarray, starts: np.ndarray) -> np.ndarray | None:
    """The digits from each start up to the closing ``"`` as integers; None if any is not."""
    chars = fields(buffer, starts, np.full(starts.size, 10), 10)
    quote = np.argmax(chars == 34, axis=1)
    if starts.size == 0 or np.any(quote == 0):
        return None
    digits = chars - np.uint8(48)  # wraps for bytes below "0"
    inside = np.arange(10)[None, :] < quote[:, None]
    if np.any(inside & (digits > 9)):
        return None
    value = np.zeros(starts.size, dtype=np.int64)
    for k in range(int(quote.max())):
        step = inside[:, k]
        value = np.where(step, value * 10 + digits[:, k], value)
    return value
