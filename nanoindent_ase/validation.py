"""One place for the checks every public entry point makes on its arguments.

The API, the ASE calculator's ``set()``, screening and the CLI all validate through these
functions, so a bad value gets the same one-line message wherever it enters. The module
sits at the bottom of the layers (it imports only numpy) so that tips, the BEM core and
the model may use it too.

Every function returns the value converted to a plain Python (or numpy) type, or raises
:class:`ValueError` naming the parameter and the value. Strings are refused where a number
is expected (the CLI converts its own arguments before calling the API), and so are
booleans: ``tol=True`` is a mistake, not ``1.0``.
"""

from __future__ import annotations

import dataclasses
import math
import os
from numbers import Integral, Real
from typing import Any, TypeVar

import numpy as np

__all__ = [
    "METHODS",
    "MAX_MODULUS_GPA",
    "MAX_GRID_CELLS",
    "MAX_POINTS",
    "as_float",
    "as_int",
    "as_bool",
    "check_poisson",
    "check_length_nm",
    "check_lengths_nm",
    "check_modulus_GPa",
    "check_method",
    "check_tol",
    "check_grid_cells",
    "check_n_points",
    "check_vector3",
    "check_workers",
    "max_workers",
    "refuse_non_numbers",
    "check_drift",
    "check_tip_length",
    "refuse_unknown",
    "resolve_options",
    "OptionsMixin",
]

#: Ways of computing P0, cheapest first; ``auto`` picks the cheapest that meets ``tol``.
METHODS = ("auto", "table", "formula", "bem", "paper")

#: Stiffer than any known solid (diamond: C11 = 1079 GPa, E = 1141 GPa) by a margin; a
#: modulus above this was almost certainly given in Pa or MPa.
MAX_MODULUS_GPA = 2000.0

#: Largest BEM grid (cells per side) accepted. 1024^2 cells take about 0.7 GB and tens of
#: seconds per solve on a 2-core machine; beyond that a mistake is likelier than a need.
MAX_GRID_CELLS = 1024

#: Most depth points accepted in one load curve.
MAX_POINTS = 10_000_000

# A length below this many nm was almost certainly given in metres (1 nm = 1e-9 m; the
# smallest physical tip radius or depth of interest is well above 1e-3 nm).
_METRES_BELOW_NM = 1e-3


def _is_number(value: Any) -> bool:
    return isinstance(value, (Real, np.floating, np.integer)) and not isinstance(
        value, (bool, np.bool_))


def as_float(value: Any, name: str, *, finite: bool = True) -> float:
    """``value`` as a float, or a ValueError naming ``name``.

    Accepts Python and numpy real numbers (and 0-d arrays of them); refuses strings,
    booleans, None and non-finite values (unless ``finite=False``).
    """
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if not _is_number(value):
        raise ValueError(f"{name} must be a number, got {value!r}")
    result = float(value)
    if finite and not math.isfinite(result):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return result


def as_int(value: Any, name: str, *, minimum: int | None = None,
           maximum: int | None = None) -> int:
    """``value`` as an int within ``[minimum, maximum]``; floats such as 2.5 are refused."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (Integral, np.integer)):
        if _is_number(value) and float(value).is_integer():
            value = int(value)
        else:
            raise ValueError(f"{name} must be a whole number, got {value!r}")
    result = int(value)
    if minimum is not None and result < minimum:
        raise ValueError(f"{name} must be at least {minimum}, got {result}")
    if maximum is not None and result > maximum:
        raise ValueError(f"{name} must be at most {maximum}, got {result}")
    return result


def as_bool(value: Any, name: str) -> bool:
    """``value`` if it is True or False (Python or numpy), else a ValueError."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def check_poisson(value: Any, name: str = "poisson", *, allow_half: bool = True) -> float:
    """A Poisson ratio of a stable isotropic solid: ``-1 < nu <= 0.5``.

    ``allow_half=False`` excludes the incompressible 0.5, where the stiffness tensor has
    no finite form (needed when building elastic constants from E and nu).
    """
    nu = as_float(value, name)
    upper_ok = nu <= 0.5 if allow_half else nu < 0.5
    if not (-1.0 < nu and upper_ok):
        bound = "0.5]" if allow_half else "0.5)"
        raise ValueError(f"{name} must be in (-1, {bound} for a stable isotropic solid, "
                         f"got {value!r}")
    return nu


def _metres_message(name: str, value: float) -> str:
    return (f"{name} = {value:g} looks like metres; give lengths in nm "
            f"(e.g. {name}=30 for 30 nm)")


def check_length_nm(value: Any, name: str, *, allow_zero: bool = False,
                    allow_none: bool = False) -> float | None:
    """A positive length in nm, refusing values that look like metres (< 1e-3 nm)."""
    if value is None:
        if allow_none:
            return None
        raise ValueError(f"{name} is required (a length in nm)")
    length = as_float(value, name)
    if length < 0 or (length == 0 and not allow_zero):
        raise ValueError(f"{name} must be a positive length in nm, got {value!r}")
    if 0 < length < _METRES_BELOW_NM:
        raise ValueError(_metres_message(name, length))
    return length


def refuse_non_numbers(values: Any, name: str) -> None:
    """Refuse text and booleans inside a list or array, which ``np.asarray(dtype=float)``
    would take as numbers (``"10"`` as 10, True as 1): the scalar checks refuse them too."""
    if isinstance(values, np.ndarray):
        if values.dtype.kind == "O":
            values = values.ravel()
        elif values.dtype.kind in "bUS":
            kind = {"b": "boolean", "U": "text", "S": "bytes"}[values.dtype.kind]
            raise ValueError(f"{name} must hold numbers, got {kind} entries")
        else:
            return
    elif not isinstance(values, (list, tuple)):
        return
    stack = list(values)
    # A flat list of plain numbers, the common case, by its set of types (in C: the walk
    # below took 35 times numpy's own conversion of a 200 000-depth list).
    if all(issubclass(kind, Real) and not issubclass(kind, bool)
           for kind in set(map(type, stack))):
        return
    while stack:  # nested lists too, without building an array of them
        entry = stack.pop()
        if isinstance(entry, (list, tuple, np.ndarray)) and np.ndim(entry) > 0:
            if isinstance(entry, np.ndarray) and entry.dtype.kind not in "bUSO":
                continue
            stack.extend(entry.ravel() if isinstance(entry, np.ndarray) else entry)
        elif isinstance(entry, (str, bytes, bool, np.bool_, np.str_, np.bytes_)):
            raise ValueError(f"{name} must hold numbers, got {entry!r} among them")


def check_lengths_nm(values: Any, name: str, *, allow_zero: bool = False) -> np.ndarray:
    """A non-empty 1-D array of positive, finite lengths in nm (the metres trap applies)."""
    if isinstance(values, (str, bytes)):
        raise ValueError(f"{name} must be numbers of nm, got {values!r}")
    refuse_non_numbers(values, name)
    try:
        array = np.array(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numbers of nm, got {values!r}") from None
    array = np.atleast_1d(array)
    if array.ndim != 1 or array.size == 0:
        raise ValueError(f"{name} must be a number or a 1-D array of lengths in nm")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {array[~np.isfinite(array)][0]!r}")
    low = float(array.min())
    if low < 0 or (low == 0 and not allow_zero):
        raise ValueError(f"{name} must be positive lengths in nm, got min {low!r}")
    high = float(array.max())
    if 0 < high < _METRES_BELOW_NM:
        raise ValueError(_metres_message(name, high))
    return array


def check_modulus_GPa(value: Any, name: str, *, allow_inf: bool = False,
                      allow_zero: bool = False) -> float:
    """A modulus in GPa: positive, and below :data:`MAX_MODULUS_GPA` (else "looks like Pa").

    ``allow_inf`` admits ``inf`` (a rigid indenter).
    """
    modulus = as_float(value, name, finite=False)
    if math.isnan(modulus) or (math.isinf(modulus) and not (allow_inf and modulus > 0)):
        raise ValueError(f"{name} must be a finite modulus in GPa, got {value!r}")
    if modulus < 0 or (modulus == 0 and not allow_zero):
        raise ValueError(f"{name} must be a positive modulus in GPa, got {value!r}")
    if math.isfinite(modulus) and modulus > MAX_MODULUS_GPA:
        unit = "Pa" if modulus > 1e8 else "MPa"
        raise ValueError(
            f"{name} = {modulus:g} GPa is stiffer than any solid (> {MAX_MODULUS_GPA:g} GPa): "
            f"it looks like {unit}; give moduli in GPa")
    return modulus


def check_method(value: Any, name: str = "method") -> str:
    """One of :data:`METHODS`."""
    if not isinstance(value, str) or value not in METHODS:
        raise ValueError(f"unknown {name} {value!r}; choose one of {', '.join(METHODS)}")
    return value


def check_tol(value: Any, name: str = "tol") -> float:
    """A relative tolerance in (0, 1)."""
    tol = as_float(value, name)
    if not 0 < tol < 1:
        raise ValueError(f"{name} must be a relative tolerance in (0, 1), got {value!r}")
    return tol


def check_grid_cells(value: Any, name: str = "grid") -> int:
    """Cells per side of a BEM grid, capped at :data:`MAX_GRID_CELLS` with an estimate."""
    cells = as_int(value, name, minimum=4)
    if cells > MAX_GRID_CELLS:
        # Transforms on the padded 2n x 2n grid: about 20 arrays of (2n)^2 doubles.
        memory_gb = 20 * (2 * cells) ** 2 * 8 / 1e9
        raise ValueError(
            f"{name} = {cells} cells per side is beyond the cap of {MAX_GRID_CELLS}: it would "
            f"need about {memory_gb:.1f} GB and minutes per solve; the error estimate of "
            f"grid='auto' reaches 1e-5 well below that")
    return cells


def max_workers() -> int:
    """Most local worker processes accepted: 8 per CPU, at least 64. Each is a Python
    process with numpy loaded; a million of them is a typo, not a plan, and would hang."""
    return max(64, 8 * (os.cpu_count() or 1))


def check_workers(value: Any, name: str = "workers") -> int:
    """A number of local worker processes in ``[0, max_workers()]`` (0: the main one)."""
    return as_int(value, name, minimum=0, maximum=max_workers())


def check_n_points(value: Any, name: str = "n_points", *, minimum: int = 2) -> int:
    """A number of points in ``[minimum, MAX_POINTS]``."""
    return as_int(value, name, minimum=minimum, maximum=MAX_POINTS)


def check_vector3(value: Any, name: str) -> np.ndarray:
    """A finite, non-zero 3-vector (e.g. a surface normal), returned as floats."""
    if isinstance(value, (str, bytes)) or (
            isinstance(value, (list, tuple)) and any(isinstance(v, (str, bytes)) for v in value)):
        raise ValueError(f"{name} must be a non-zero 3-vector of numbers, got {value!r}")
    refuse_non_numbers(value, name)
    try:
        vector = np.asarray(value, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a non-zero 3-vector, got {value!r}") from None
    if vector.size != 3 or not np.all(np.isfinite(vector)) or not np.any(vector):
        raise ValueError(f"{name} must be a non-zero 3-vector, got {value!r}")
    with np.errstate(over="ignore", under="ignore"):
        length = float(np.linalg.norm(vector))
    if not (math.isfinite(length) and length > 0.0 and math.isfinite(1.0 / length)):
        # Every user normalises by this length: an overflow or underflow there would turn
        # the direction into zeros or NaN.
        shown = tuple(float(c) for c in vector)
        raise ValueError(f"{name} = {shown} has a length that over- or underflows; give the "
                         f"direction at an ordinary scale, e.g. Miller indices (1, 1, 1)")
    return vector


def check_drift(value: Any, name: str = "drift") -> bool | str:
    """A thermal-drift choice: ``"auto"``, True or False (numpy booleans too).

    The one check of ``drift`` for the fits' ``CurveOptions``, ``prepare_curve``,
    ``correct_thermal_drift`` and ``OliverPharrOptions``. The CLI's ``--drift on|off`` is
    mapped to True/False by the CLI; the strings ``"on"``/``"off"`` are refused here like any
    other string, so that every Python entry point takes the same three values.
    """
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, str) and value == "auto":
        return "auto"
    raise ValueError(f"{name} must be 'auto', True or False, got {value!r}")


def check_tip_length(tip: Any, bluntness_nm: float | None,
                     name: str = "bluntness_nm") -> float | None:
    """``bluntness_nm`` (already checked as a length) against a tip that carries its own.

    A tip with its radius (``"sphere:500"``) has its length: a different ``bluntness_nm``
    would be ignored by the model while recorded with the results, so it is refused.

    Returns
    -------
    float or None
        The tip's own length when it has one, else ``bluntness_nm``.
    """
    own = tip.characteristic_length_nm(None)
    if own is None or bluntness_nm is None:
        return bluntness_nm if own is None else float(own)
    if not math.isclose(float(bluntness_nm), float(own), rel_tol=1e-9):
        raise ValueError(f"{name}={bluntness_nm!r} contradicts tip {tip.label()}, which carries "
                         f"its own length {own:g} nm; give {name}=None or {own:g}")
    return float(own)


# ------------------------------------------------------------------ option objects
def refuse_unknown(names: Any, valid: Any, where: str, also: tuple[str, ...] = ()) -> None:
    """One-line TypeError naming the keywords in ``names`` that are neither in ``valid``
    nor in ``also``, listing every valid name (what an option object's keyword overrides,
    ``replace`` and ``from_dict`` say about a misspelt name)."""
    valid = tuple(valid)
    # repr of a name that is not a string (a dict key such as 1 or None), not a join error
    unknown = sorted(n if isinstance(n, str) else repr(n)
                     for n in set(names) - set(valid) - set(also))
    if unknown:
        listed = ", ".join(sorted((*also, *valid)))
        raise TypeError(f"{where}() got unexpected keyword argument(s) {', '.join(unknown)}; "
                        f"valid names: {listed}")


def resolve_options(cls: type, options: Any, overrides: dict, where: str,
                    own: tuple[str, ...] = ()) -> Any:
    """``options`` (default ``cls()``) with the keyword ``overrides`` applied.

    The one merge of a frozen option dataclass with a function's keyword overrides, shared
    by the fits' ``CurveOptions`` and Oliver-Pharr's ``OliverPharrOptions``.

    Parameters
    ----------
    cls : type
        The frozen option dataclass (its ``__post_init__`` checks the merged values).
    options : cls or None
    overrides : dict
        Keywords the function received beyond its own; each must be a field of ``cls``.
    where : str
        The function's name, for the errors.
    own : tuple of str
        The function's own keywords, listed with the option names in the error.

    Raises
    ------
    TypeError
        An unknown keyword (one line listing the valid names), or ``options`` that is not
        a ``cls``.
    """
    if options is None:
        options = cls()
    elif not isinstance(options, cls):
        article = "an" if cls.__name__[0] in "AEIOU" else "a"
        raise TypeError(f"{where}() options must be {article} {cls.__name__}, got {options!r}")
    refuse_unknown(overrides, (f.name for f in dataclasses.fields(cls)), where, own)
    return dataclasses.replace(options, **overrides) if overrides else options


_Options = TypeVar("_Options", bound="OptionsMixin")


class OptionsMixin:
    """``field_names``, ``replace`` and ``from_dict`` of a frozen option dataclass.

    Shared by the fits' ``CurveOptions`` and Oliver-Pharr's ``OliverPharrOptions``: the
    dataclass's ``__post_init__`` checks the values, so ``replace`` and ``from_dict`` check
    them too; a misspelt name is a one-line TypeError listing the valid ones
    (:func:`refuse_unknown`).
    """

    __slots__ = ()

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The option names, in their order (also the keywords the functions accept)."""
        return tuple(f.name for f in dataclasses.fields(cls))  # type: ignore[arg-type]

    def replace(self: _Options, **overrides: Any) -> _Options:
        """A copy with some fields changed (checked like the constructor's)."""
        refuse_unknown(overrides, self.field_names(), f"{type(self).__name__}.replace")
        return dataclasses.replace(self, **overrides)  # type: ignore[type-var]

    @classmethod
    def from_dict(cls: type[_Options], data: Any) -> _Options:
        """Inverse of ``to_dict``; missing fields take their defaults."""
        if not isinstance(data, dict):
            raise ValueError(f"{cls.__name__}.from_dict needs a dict of its fields, got "
                             f"{type(data).__name__}")
        refuse_unknown(data, cls.field_names(), f"{cls.__name__}.from_dict")
        return cls(**data)
