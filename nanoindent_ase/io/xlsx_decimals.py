"""Plain decimal numbers of worksheet cells to floats, vectorised and exactly rounded.

Instrument exports write numbers as plain decimals such as ``0.0109493000000001`` or
``-145.3706478``: at most 15-17 significant digits, no exponent. For such a text the
digits form an integer ``M`` and the point a power of ten ``10**k``; when ``M <= 2**53``
and ``k <= 22`` both are exact doubles, so the one IEEE division ``M / 10**k`` is the
correctly rounded value, the same double ``float(text)`` gives (Clinger's fast path,
W. D. Clinger, "How to read floating point numbers accurately", PLDI 1990). Every
other text (an exponent, more digits, spaces, ``inf``) is left to numpy's own parser.
"""

from __future__ import annotations

import numpy as np

__all__ = ["parse_decimals"]

# 10**k is an exact double up to k = 22; an integer up to 2**53 is one too.
_EXACT_POWERS = 10.0 ** np.arange(23)
_EXACT_INTEGER = 2.0**53
_ZERO, _NINE, _POINT, _MINUS = 48, 57, 46, 45


def parse_decimals(chars: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Floats of the plain decimals among ``(n, width)`` zero-padded text fields.

    Parameters
    ----------
    chars : ndarray of uint8, shape (n, width)
        One field per row, zero bytes after its end.

    Returns
    -------
    values : ndarray of float, shape (n,)
        The value of every field on the fast path (exactly ``float(text)``), NaN
        elsewhere.
    fast : ndarray of bool, shape (n,)
        Which fields were on the fast path; the others need a general parser.
    """
    n, width = chars.shape
    values = np.full(n, np.nan)
    if width == 0 or n == 0:
        return values, np.zeros(n, dtype=bool)
    # Column-major: every step below is one vectorised pass over the n fields.
    columns = np.ascontiguousarray(chars.T)
    digit_values = columns - np.uint8(_ZERO)  # wraps below "0", so > 9 for non-digits
    digit = digit_values <= 9
    point = columns == _POINT
    used = columns != 0
    minus = columns[0] == _MINUS
    digits = np.add.reduce(digit, axis=0, dtype=np.int16)
    points = np.add.reduce(point, axis=0, dtype=np.int16)
    length = np.add.reduce(used, axis=0, dtype=np.int16)
    # Only digits, at most one point and a minus sign in front; nothing after the end.
    fast = (length == digits + points + minus) & (points <= 1) & (digits >= 1)
    if width > 1:
        fast &= np.all(used[:-1] | ~used[1:], axis=0)
    # Horner in floats: exact while the integer stays below 2**53 (checked after).
    mantissa = np.zeros(n)
    for column in range(width):
        mantissa = np.where(digit[column], mantissa * 10.0 + digit_values[column], mantissa)
    # In a plain text every character after the point is a digit.
    after_point = np.where(points == 1, length - 1 - np.argmax(point, axis=0), 0)
    fast &= (mantissa < _EXACT_INTEGER) & (after_point < _EXACT_POWERS.size)
    scale = _EXACT_POWERS[np.where(fast, after_point, 0)]
    values[fast] = mantissa[fast] / scale[fast]
    values[fast & minus] *= -1.0
    return values, fast
