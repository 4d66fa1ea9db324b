"""Preparation of measured curves: surface, pop-ins, thermal drift and the elastic window.

One implementation, used by the fits and by Oliver-Pharr:

- :func:`find_surface` -> :class:`Surface` (:mod:`.prepare_surface`),
- :func:`find_pop_ins` -> tuple of :class:`PopIn` (:mod:`.prepare_popins`),
- :func:`correct_thermal_drift` with ``drift="auto" | True | False`` -> the curve with a
  :class:`DriftCorrection` in its metadata (:mod:`.prepare_drift`),
- :func:`find_hertz_limit` -> :class:`HertzLimit`, the end of a sphere's Hertzian range
  (:mod:`.prepare_hertz`),
- :func:`elastic_window`: from the surface to just before the first real pop-in, or (with
  ``elastic_limit="hertz"``) to the end of the Hertzian range if that comes first.

All functions are pure: they return new objects and never modify the input.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .curves import MIN_POINTS, MeasuredCurve
from .prepare_drift import DriftCorrection, DriftWarning, correct_thermal_drift, file_drift_flag
from .prepare_hertz import HERTZ_TOLERANCE, HertzLimit, find_hertz_limit
from .prepare_popins import PopIn, find_pop_ins
from .prepare_surface import SURFACE_METHODS, Surface, find_surface, first_loading_stop

__all__ = [
    "DriftCorrection",
    "DriftWarning",
    "ELASTIC_LIMITS",
    "HERTZ_TOLERANCE",
    "HertzLimit",
    "PopIn",
    "SURFACE_METHODS",
    "Surface",
    "correct_thermal_drift",
    "elastic_window",
    "estimate_contact_point",
    "file_drift_flag",
    "find_hertz_limit",
    "find_pop_in",
    "find_pop_ins",
    "find_surface",
    "first_loading_stop",
]

_POP_IN_OPTIONS = ("min_jump_nm", "jump_factor", "noise_factor", "baseline_window",
                   "min_load_mN")
#: How the elastic window ends: at the first pop-in only, or also at the end of the
#: Hertzian range (spheres and paraboloids, whose yield may come without a burst).
ELASTIC_LIMITS = ("pop-in", "hertz")


def find_pop_in(curve: MeasuredCurve, **options) -> PopIn | None:
    """The first pop-in of :func:`find_pop_ins` (same options), or None."""
    found = find_pop_ins(curve, **options)
    return found[0] if found else None


def estimate_contact_point(curve: MeasuredCurve, *, method: str = "extrapolate",
                           noise_factor: float = 5.0) -> float:
    """The surface depth (nm) of :func:`find_surface` by `method`.

    ``"extrapolate"`` back-extrapolates the early loading, ``"threshold"`` is the first
    point above the noise band, ``"marker"`` the file's ``Surface Index``.
    """
    if method not in SURFACE_METHODS:
        raise ValueError(f"unknown method {method!r}")
    return find_surface(curve, method, noise_factor=noise_factor).depth_nm


def elastic_window(curve: MeasuredCurve, *, end_fraction_before_pop_in: float = 0.95,
                   min_load_mN: float = 0.0, max_load_mN: float | None = None,
                   start_depth_nm: float | None = None, surface: Surface | None = None,
                   elastic_limit: str = "pop-in", hertz_tolerance: float = HERTZ_TOLERANCE,
                   **pop_in_options) -> MeasuredCurve:
    """The first loading from the surface to before the first pop-in (or the yield).

    Parameters
    ----------
    curve : MeasuredCurve
        A whole test.
    end_fraction_before_pop_in : float
        Keep points up to this fraction of the first pop-in's load (the incipient
        plasticity just before a burst is left out).
    min_load_mN : float
        Drop leading points below this load.
    max_load_mN : float, optional
        Also end the window at this load (curves without pop-in that turn plastic); the
        window ends at whichever of the limits comes first.
    start_depth_nm : float, optional
        Start the window this far past the surface (nm).
    surface : Surface, optional
        Default :func:`find_surface` of the curve.
    elastic_limit : {"pop-in", "hertz"}
        ``"hertz"`` also ends the window where the load falls below the Hertz law
        ``P ~ (h - h0)^1.5`` (:func:`find_hertz_limit`), if that comes before the first
        pop-in: the elastic limit of a sphere that yields without a burst.
    hertz_tolerance : float
        Relative departure from Hertz that counts (beyond the noise).
    **pop_in_options
        Passed to :func:`find_pop_ins` (``min_jump_nm``, ``jump_factor``, ``noise_factor``,
        ``baseline_window``, ``min_load_mN``).

    Returns
    -------
    MeasuredCurve
        With ``metadata["surface"]``, ``["pop_ins"]`` (all bursts), ``["pop_in"]`` (the
        first or None), ``["hertz_limit"]`` (a :class:`HertzLimit` or None) and
        ``["window"]`` (the rows and limits used, ``end_reason`` saying what ended it:
        ``"pop-in"``, ``"hertz departure"``, ``"max_load_mN"`` or ``"end of loading"``).
    """
    if not 0.0 < end_fraction_before_pop_in <= 1.0:
        raise ValueError(
            f"end_fraction_before_pop_in must be in (0, 1], got {end_fraction_before_pop_in}")
    unknown = set(pop_in_options) - set(_POP_IN_OPTIONS)
    if unknown:
        raise ValueError(f"unknown pop-in option(s) {', '.join(sorted(unknown))}")
    if max_load_mN is not None and not (np.isfinite(max_load_mN) and max_load_mN > 0):
        raise ValueError(f"max_load_mN must be positive, got {max_load_mN!r}")
    if start_depth_nm is not None and not np.isfinite(start_depth_nm):
        raise ValueError(f"start_depth_nm must be finite, got {start_depth_nm!r}")
    if elastic_limit not in ELASTIC_LIMITS:
        raise ValueError(f"elastic_limit must be one of {', '.join(ELASTIC_LIMITS)}, got "
                         f"{elastic_limit!r}")
    where = curve.source or curve.name or "curve"
    surface = find_surface(curve) if surface is None else surface
    stop = first_loading_stop(curve)
    pop_ins = find_pop_ins(curve, surface=surface, **pop_in_options)
    load, depth = curve.load_mN, curve.depth_nm
    begin = surface.index
    end = stop
    notes = []
    end_reason = "end of loading"
    if pop_ins:
        first = pop_ins[0]
        limit = end_fraction_before_pop_in * first.load_mN
        beyond = np.flatnonzero(load[begin:first.index + 1] > limit)
        end = begin + int(beyond[0]) if beyond.size else first.index + 1
        end_reason = "pop-in"
        notes.append(f"cut at {end_fraction_before_pop_in:g} x the first pop-in's load "
                     f"{first.load_mN:.4g} mN")
    else:
        notes.append("no pop-in found: whole loading segment kept")
    hertz = None
    if elastic_limit == "hertz":
        # Test the law up to the first pop-in itself (the cut before it is kept as is).
        hertz = find_hertz_limit(curve, surface=surface, tolerance=hertz_tolerance,
                                 stop=pop_ins[0].index + 1 if pop_ins else stop)
        notes.append(hertz.describe())
        if hertz.reason == "departure" and hertz.stop < end:
            end = hertz.stop
            end_reason = "hertz departure"
    if max_load_mN is not None:
        beyond = np.flatnonzero(load[begin:end] > max_load_mN)
        if beyond.size:
            end = begin + int(beyond[0])
            end_reason = "max_load_mN"
        notes.append(f"ends at {max_load_mN:g} mN")
    rows = np.arange(begin, end)
    keep = load[begin:end] >= min_load_mN
    if start_depth_nm is not None:
        keep &= depth[begin:end] - surface.depth_nm >= start_depth_nm
    if keep.any():
        begin = int(rows[np.argmax(keep)])
    else:
        begin = end
    if end - begin < MIN_POINTS:
        first_load = pop_ins[0].load_mN if pop_ins else None
        raise ValueError(
            f"elastic window of {where} keeps only {max(end - begin, 0)} points (surface at "
            f"{surface.depth_nm:.4g} nm, first pop-in at {first_load} mN, min_load_mN="
            f"{min_load_mN}, start_depth_nm={start_depth_nm}); lower the limits or check the "
            "pop-in threshold")
    window = curve.take(begin, end, note="elastic window: " + "; ".join(notes))
    info = {"start_index": int(begin), "stop_index": int(end),
            "start_depth_nm": float(depth[begin]), "end_depth_nm": float(depth[end - 1]),
            "end_load_mN": float(load[end - 1]), "end_reason": end_reason,
            "hertz_limit": None if hertz is None else hertz.to_dict(), "notes": notes}
    metadata = {**window.metadata, "surface": surface, "pop_ins": pop_ins,
                "pop_in": pop_ins[0] if pop_ins else None, "hertz_limit": hertz,
                "window": info}
    return dataclasses.replace(window, metadata=metadata)
