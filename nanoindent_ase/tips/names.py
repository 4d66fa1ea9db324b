"""Tips by name: the CLI's names and the one resolver every entry point uses."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from .base import Tip
from .blunted import BluntedBerkovich, Paraboloid
from .cone import Cone
from .pyramid import Pyramid
from .sphere import Sphere

__all__ = ["TIP_NAMES", "tip_from_name", "as_tip"]

#: The names ``tip_from_name`` understands (``X`` a number).
TIP_NAMES = ("berkovich", "berkovich-exact", "berkovich-ideal", "vickers", "cube-corner",
             "cone:HALF_ANGLE_DEG", "sphere", "sphere:R_nm", "paraboloid", "paraboloid:R_nm")


def _number(key: str, value: str, what: str) -> float:
    try:
        number = float(value)
    except ValueError:
        raise ValueError(f"tip {key!r}: {what} must be a number, got {value!r}") from None
    return number


def tip_from_name(name: str) -> Tip:
    """Parse a CLI tip name.

    ``berkovich`` (the paper's paraboloid cap, eq. 5; the default), ``berkovich-exact``
    (arcs of eq. 4 joined to the faces, any depth), ``berkovich-ideal`` (sharp 65.3 deg
    pyramid), ``vickers``, ``cube-corner``, ``cone:70.3`` (half-angle in degrees),
    ``sphere`` / ``sphere:R_nm`` (exact cap), ``paraboloid`` / ``paraboloid:R_nm``.
    """
    key = str(name).strip().lower()
    head, colon, arg = key.partition(":")
    head = head.strip()
    arg = arg.strip()
    choices = ", ".join(TIP_NAMES)
    try:
        if colon and not arg:  # "sphere:" was read as plain "sphere", its radius dropped
            example = {"cone": "70.3", "sphere": "250", "paraboloid": "250", "hertz": "250"}
            if head in example:
                raise ValueError(f"tip {key!r}: nothing after ':'; give the parameter, e.g. "
                                 f"{head}:{example[head]}")
            raise ValueError(f"tip {key!r}: nothing after ':', and {head!r} takes no "
                             f"parameter" if head else f"tip {key!r}: no tip name")
        if not arg:
            simple: dict[str, Callable[[], Tip]] = {
                "berkovich": BluntedBerkovich, "blunted-berkovich": BluntedBerkovich,
                "berkovich-exact": lambda: BluntedBerkovich(shape="exact"),
                "berkovich-ideal": Pyramid.berkovich, "vickers": Pyramid.vickers,
                "cube-corner": Pyramid.cube_corner, "cubecorner": Pyramid.cube_corner,
                "paraboloid": Paraboloid, "hertz": Paraboloid, "sphere": Sphere,
            }
            if head in simple:
                return simple[head]()
            if head == "cone":
                raise ValueError("tip 'cone' needs a half-angle in degrees, e.g. cone:70.3")
        elif head == "cone":
            return Cone(_number(key, arg, "the half-angle (deg)"))
        elif head == "sphere":
            return Sphere(_number(key, arg, "the radius (nm)"))
        elif head in ("paraboloid", "hertz"):
            return Paraboloid(_number(key, arg, "the radius (nm)"))
    except ValueError as error:
        raise ValueError(f"{error}; choose one of: {choices}") from None
    raise ValueError(f"unknown tip {name!r}; choose one of: {choices}")


def as_tip(value: Any, name: str = "tip", *, default: Tip | None = None) -> Tip:
    """A :class:`Tip` from a Tip instance or a tip name (``"cone:70.3"``, ``"sphere:250"``).

    ``None`` gives ``default`` when one is given (e.g. ``BluntedBerkovich()``); anything
    else is refused with a one-line ValueError naming ``name``.
    """
    if isinstance(value, Tip):
        return value
    if value is None and default is not None:
        return default
    if isinstance(value, str):
        return tip_from_name(value)
    raise ValueError(f"{name} must be a Tip (e.g. BluntedBerkovich()) or a tip name such as "
                     f"'cone:70.3', got {value!r}")
