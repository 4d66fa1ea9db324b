"""Argument types of the CLI: text to numbers checked by :mod:`nanoindent_ase.validation`.

Every number-like option is converted here, so a bad value is refused by argparse with
the option's name before any work starts (``--n-points 100000000`` meets the cap, not a
hang). The validation module (numpy) is imported only when a value is converted, so
``nanoindent --help`` stays fast.

Each factory returns a callable for ``add_argument(type=...)``.
"""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Callable
from typing import Any

__all__ = ["number", "integer", "poisson", "length_nm", "modulus_GPa", "tol", "n_points",
           "grid", "parse_number"]

# Plain decimal numbers: no "1_000", no hex, no "infinity" (those are mistakes on a
# command line, and Python's float() would accept them).
_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")


def parse_number(text: str, option: str) -> float:
    """``text`` as a finite float, or an ``ArgumentTypeError`` naming ``option``."""
    stripped = str(text).strip()
    if not _NUMBER.match(stripped):
        raise argparse.ArgumentTypeError(f"{option} must be a number, got {text!r}")
    value = float(stripped)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{option} must be finite, got {text!r}")
    return value


def _checked(option: str, check: Callable[[float, str], Any], kind: str) -> Callable:
    def convert(text: str):
        value = parse_number(text, option)
        try:
            return check(value, option)
        except ValueError as error:
            raise argparse.ArgumentTypeError(str(error)) from None

    convert.__name__ = kind  # argparse names the type in some messages
    return convert


def number(option: str, *, minimum: float | None = None, maximum: float | None = None,
           positive: bool = False) -> Callable:
    """A finite float, optionally ``> 0`` or within ``[minimum, maximum]``."""
    def check(value: float, name: str) -> float:
        if positive and not value > 0:
            raise ValueError(f"{name} must be positive, got {value:g}")
        if minimum is not None and value < minimum:
            raise ValueError(f"{name} must be at least {minimum:g}, got {value:g}")
        if maximum is not None and value > maximum:
            raise ValueError(f"{name} must be at most {maximum:g}, got {value:g}")
        return value

    return _checked(option, check, "number")


def integer(option: str, *, minimum: int | None = None, maximum: int | None = None) -> Callable:
    """A whole number (``2.5`` refused, ``1e3`` accepted as 1000) within the bounds."""
    def check(value: float, name: str) -> int:
        from ..validation import as_int

        return as_int(value, name, minimum=minimum, maximum=maximum)

    return _checked(option, check, "integer")


def poisson(option: str = "--poisson") -> Callable:
    """A Poisson ratio in (-1, 0.5]."""
    def check(value: float, name: str) -> float:
        from ..validation import check_poisson

        return check_poisson(value, name)

    return _checked(option, check, "poisson")


def length_nm(option: str, *, allow_zero: bool = False) -> Callable:
    """A positive length in nm; values that look like metres are refused."""
    def check(value: float, name: str) -> float:
        from ..validation import check_length_nm

        length = check_length_nm(value, name, allow_zero=allow_zero)
        assert length is not None  # allow_none is off
        return length

    return _checked(option, check, "length")


def modulus_GPa(option: str) -> Callable:
    """A positive modulus in GPa below the physical bound (else "looks like Pa")."""
    def check(value: float, name: str) -> float:
        from ..validation import check_modulus_GPa

        return check_modulus_GPa(value, name)

    return _checked(option, check, "modulus")


def tol(option: str = "--tol") -> Callable:
    """A relative tolerance in (0, 1)."""
    def check(value: float, name: str) -> float:
        from ..validation import check_tol

        return check_tol(value, name)

    return _checked(option, check, "tol")


def n_points(option: str = "--n-points", *, minimum: int = 2) -> Callable:
    """A number of points in ``[minimum, validation.MAX_POINTS]``."""
    def check(value: float, name: str) -> int:
        from ..validation import check_n_points

        return check_n_points(value, name, minimum=minimum)

    return _checked(option, check, "n_points")


def grid(option: str = "--grid") -> Callable:
    """``auto``, ``paper`` or a number of cells per side (capped, with an estimate)."""
    def convert(text: str):
        key = str(text).strip().lower()
        if key in ("auto", "paper"):
            return key
        value = parse_number(key, option)
        try:
            from ..validation import check_grid_cells

            return check_grid_cells(value, option)
        except ValueError as error:
            raise argparse.ArgumentTypeError(
                f"{error} (or give auto or paper)") from None

    convert.__name__ = "grid"
    return convert
