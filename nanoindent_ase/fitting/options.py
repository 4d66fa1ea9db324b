"""The curve-preparation and window options the fits share, in one frozen object.

``fit_bluntness``, ``fit_modulus``, ``fit_batch`` and ``nanoindent fit`` prepare a measured
curve the same way (drift, surface, pop-ins, the elastic window, the range of a P0
spline). :class:`CurveOptions` holds those options once, checked on construction, so a
batch passes one object to every fit::

    options = CurveOptions(drift=False, max_load_mN=0.5)
    fit_bluntness(curve, "W", options=options)
    fit_bluntness(curve, "W", options=options, surface_depth_nm=12.0)   # one override

Each fit also takes the field names as keywords (``fit_bluntness(curve, "W",
max_load_mN=0.5, drift=False)``); :func:`resolve_curve_options` merges them into the object
and refuses an unknown name with a one-line TypeError listing the valid ones.
"""

from __future__ import annotations

import warnings
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..io.prepare import ELASTIC_LIMITS, SURFACE_METHODS
from ..io.prepare_hertz import HERTZ_TOLERANCE
from ..validation import (
    OptionsMixin,
    as_bool,
    as_float,
    as_int,
    check_drift,
    check_length_nm,
    resolve_options,
)
from .core import check_model

__all__ = ["CurveOptions", "resolve_curve_options", "check_tangential"]


@dataclass(frozen=True)
class CurveOptions(OptionsMixin):
    """How a measured curve is prepared for a fit and which window is fitted.

    Attributes
    ----------
    drift : {"auto", True, False}
        Thermal drift: ``"auto"`` follows the file's flag (none: measured, not removed).
    surface_method : str
        Method of :func:`nanoindent_ase.io.find_surface` (``"auto"``, ``"threshold"``,
        ``"gradient"``, ``"extrapolate"``, ``"marker"``).
    surface_depth_nm, surface_index : optional
        The user's surface (depth in the file's zero, or row): overrides the method.
    min_depth_nm, max_depth_nm : float, optional
        Window in depth past the contact point.
    max_load_mN : float, optional
        End the window at this load, or earlier where ``elastic_limit`` ends it.
    start_depth_nm : float, optional
        Start the window this far past the surface.
    end_fraction_before_pop_in : float
        The window ends at this fraction, in (0, 1], of the first pop-in's load.
    pop_in_noise_factor : float
        Local noise levels a burst step exceeds to count as a pop-in.
    pop_in_min_jump_nm : float
        Smallest pop-in step (nm).
    max_h_over_d : float, optional
        Range of a BEM spline of P0 (tips without a table; default 8, for a sphere the
        window's depth with a margin).
    elastic_limit : {None, "pop-in", "hertz"}
        What ends the elastic window besides the limits above: the first pop-in, or also
        the end of the Hertzian range (the load falling below ``P ~ h^1.5`` by more than
        the noise and ``hertz_tolerance``, :func:`nanoindent_ase.io.find_hertz_limit`),
        which finds yield on a sphere curve without a pop-in. None: ``"hertz"`` for a tip
        whose loading is Hertzian up to yield (``Tip.hertzian_throughout``: a sphere or
        paraboloid), ``"pop-in"`` otherwise.
    hertz_tolerance : float
        Relative shortfall of the load below the Hertz law that ends the Hertzian range.

    Raises
    ------
    ValueError
        On construction, for a value out of its range, naming the field and the value.
    """

    drift: bool | str = "auto"
    surface_method: str = "auto"
    surface_depth_nm: float | None = None
    surface_index: int | None = None
    min_depth_nm: float | None = None
    max_depth_nm: float | None = None
    max_load_mN: float | None = None
    start_depth_nm: float | None = None
    end_fraction_before_pop_in: float = 0.95
    pop_in_noise_factor: float = 10.0
    pop_in_min_jump_nm: float = 1.0
    max_h_over_d: float | None = None
    elastic_limit: str | None = None
    hertz_tolerance: float = HERTZ_TOLERANCE

    def __post_init__(self) -> None:
        for name, value in _checked(self).items():
            object.__setattr__(self, name, value)

    def elastic_limit_for(self, tip: Any = None) -> str:
        """The elastic limit used with ``tip``: the field, or by the tip when it is None."""
        if self.elastic_limit is not None:
            return self.elastic_limit
        return "hertz" if tip is not None and tip.hertzian_throughout else "pop-in"

    def preparation_keywords(self, tip: Any = None) -> dict:
        """Keywords of :func:`~nanoindent_ase.fitting.prepare_curve` from these options
        (``tip`` chooses the elastic limit when the field is None)."""
        return dict(drift=self.drift, surface_method=self.surface_method,
                    elastic_limit=self.elastic_limit_for(tip),
                    hertz_tolerance=self.hertz_tolerance,
                    surface_depth_nm=self.surface_depth_nm, surface_index=self.surface_index,
                    start_depth_nm=self.start_depth_nm, max_load_mN=self.max_load_mN,
                    end_fraction_before_pop_in=self.end_fraction_before_pop_in,
                    noise_factor=self.pop_in_noise_factor, min_jump_nm=self.pop_in_min_jump_nm)

    def to_dict(self) -> dict:
        """Plain values (JSON-ready), every field (:meth:`from_dict` reads them back)."""
        return asdict(self)


def _optional(value, check):
    return None if value is None else check(value)


def _positive(name: str, what: str):
    def check(value):
        number = as_float(value, name)
        if not number > 0:
            raise ValueError(f"{name} must be positive, got {value!r} ({what})")
        return number
    return check


def _checked(options: CurveOptions) -> dict:
    """Every field converted to its plain type, or a ValueError naming it."""
    if options.surface_method not in SURFACE_METHODS:
        raise ValueError(f"unknown surface_method {options.surface_method!r}; choose one of "
                         f"{', '.join(SURFACE_METHODS)}")
    surface_depth = options.surface_depth_nm
    if surface_depth is not None:
        surface_depth = as_float(surface_depth, "surface_depth_nm", finite=False)
        if not np.isfinite(surface_depth):
            raise ValueError(f"surface_depth_nm = {options.surface_depth_nm!r} is not a finite "
                             "depth in nm")
    if surface_depth is not None and options.surface_index is not None:
        raise ValueError("give surface_depth_nm or surface_index, not both")
    fraction = as_float(options.end_fraction_before_pop_in, "end_fraction_before_pop_in")
    if not 0.0 < fraction <= 1.0:
        raise ValueError("end_fraction_before_pop_in must be in (0, 1], got "
                         f"{options.end_fraction_before_pop_in!r}")

    def depth(name):
        return check_length_nm(getattr(options, name), name, allow_zero=True, allow_none=True)

    low, high = depth("min_depth_nm"), depth("max_depth_nm")
    if low is not None and high is not None and not low < high:
        raise ValueError(f"min_depth_nm = {options.min_depth_nm!r} must be below max_depth_nm = "
                         f"{options.max_depth_nm!r} (the window would be empty)")
    return {
        "drift": check_drift(options.drift),
        "surface_depth_nm": surface_depth,
        "surface_index": _optional(options.surface_index,
                                   lambda v: as_int(v, "surface_index", minimum=0)),
        "min_depth_nm": low,
        "max_depth_nm": high,
        "start_depth_nm": depth("start_depth_nm"),
        "max_load_mN": _optional(options.max_load_mN,
                                 _positive("max_load_mN", "a load in mN")),
        "end_fraction_before_pop_in": fraction,
        "pop_in_noise_factor": _positive("pop_in_noise_factor", "noise levels")(
            options.pop_in_noise_factor),
        "pop_in_min_jump_nm": check_length_nm(options.pop_in_min_jump_nm, "pop_in_min_jump_nm",
                                              allow_zero=True),
        "max_h_over_d": _optional(options.max_h_over_d,
                                  _positive("max_h_over_d", "a depth ratio h/d")),
        "elastic_limit": _elastic_limit(options.elastic_limit),
        "hertz_tolerance": _tolerance(options.hertz_tolerance),
    }


def _elastic_limit(value):
    if value is None or value in ELASTIC_LIMITS:
        return value
    raise ValueError(f"elastic_limit must be None, 'pop-in' or 'hertz', got {value!r}")


def _tolerance(value):
    number = as_float(value, "hertz_tolerance")
    if not 0.0 < number < 0.5:
        raise ValueError(f"hertz_tolerance must be in (0, 0.5) (a fraction of the load), "
                         f"got {value!r}")
    return number


def resolve_curve_options(options: CurveOptions | None, overrides: dict, where: str,
                          own: tuple[str, ...] = ()) -> CurveOptions:
    """:func:`resolve_options` for :class:`CurveOptions` (what the fits call)."""
    return resolve_options(CurveOptions, options, overrides, where, own)


def check_tangential(tangential: Any, model: Any = None, where: str = "fit") -> bool:
    """``tangential`` as a bool, or the deprecated ``model="td"|"no-td"`` when given.

    ``model`` is the fits' spelling before issue 14; it still works, with a
    DeprecationWarning, so that callers can move to ``tangential=`` at their pace.

    Raises
    ------
    ValueError
        ``tangential`` not a bool, an unknown model label, or the two disagreeing.
    """
    tangential = as_bool(tangential, "tangential")
    if model is None:
        return tangential
    from_model = check_model(model)
    warnings.warn(f"{where}(model={model!r}) is deprecated: give tangential={from_model}",
                  DeprecationWarning, stacklevel=3)
    if not tangential and from_model:
        raise ValueError(f"model={model!r} contradicts tangential=False; give tangential only")
    return from_model
