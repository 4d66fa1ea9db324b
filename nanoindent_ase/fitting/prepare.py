"""From a measured curve (or two arrays) to the elastic window a model is fitted to.

Steps, all from :mod:`nanoindent_ase.io.prepare`: thermal drift (``drift="auto"`` follows
the file's flag), the surface (contact point), every pop-in, and the window from the
surface to just before the first real pop-in (or a load or depth limit; for a sphere,
``elastic_limit="hertz"`` also ends it where the load falls below the Hertz law). What was
done is recorded in the :class:`PreparedCurve` (``window["end_reason"]`` says what ended
the window, ``window["hertz_limit"]`` the Hertz test's steps).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import cast

import numpy as np

from ..io import MeasuredCurve
from ..io.prepare import (
    HERTZ_TOLERANCE,
    DriftCorrection,
    HertzLimit,
    PopIn,
    Surface,
    correct_thermal_drift,
    elastic_window,
    find_surface,
    first_loading_stop,
)
from ..validation import check_drift
from .quality import PLASTIC_FRACTION, plastic_fraction

__all__ = ["PreparedCurve", "as_measured_curve", "prepare_curve", "MIN_FIT_POINTS"]

#: Fewest points a fit accepts.
MIN_FIT_POINTS = 5
#: Loads below -this fraction of the maximum are not noise around zero.
NEGATIVE_LOAD_FRACTION = 0.05


@dataclass(frozen=True)
class PreparedCurve:
    """The elastic window of one curve, in the file's depth (not yet shifted by h0).

    Attributes
    ----------
    depth_nm, load_mN : ndarray
        The window.
    contact_guess_nm : float
        First guess of the contact depth ``h0`` (the surface found, or the user's).
    surface : Surface
    pop_in : PopIn or None
        The first pop-in (the window ends before it).
    pop_ins : tuple of PopIn
        Every burst on the first loading.
    drift : DriftCorrection or None
        None for plain arrays.
    window : dict
        Rows and depth/load limits of the window.
    plastic_fraction : float or None
        Unloading-vs-loading depth gap at a tenth of the peak load over the loaded depth.
    not_elastic : bool
        Nothing closes the window (no pop-in, load limit or end of the Hertzian range) and
        ``plastic_fraction`` exceeds the limit.
    notes : tuple of str
    name, source : str
    """

    depth_nm: np.ndarray
    load_mN: np.ndarray
    contact_guess_nm: float
    surface: Surface
    pop_in: PopIn | None
    pop_ins: tuple
    drift: DriftCorrection | None
    window: dict
    plastic_fraction: float | None
    not_elastic: bool
    notes: tuple
    name: str = ""
    source: str = ""
    time_s: np.ndarray | None = field(default=None, repr=False)

    @property
    def drift_rate_nm_per_s(self) -> float | None:
        """The drift rate removed (None when not applied)."""
        return self.drift.rate_nm_per_s if self.drift is not None and self.drift.applied \
            else None

    def to_dict(self) -> dict:
        return {
            "name": self.name, "source": self.source, "points": int(self.depth_nm.size),
            "contact_guess_nm": self.contact_guess_nm, "surface": self.surface.to_dict(),
            "pop_in": None if self.pop_in is None else self.pop_in.to_dict(),
            "pop_ins": [p.to_dict() for p in self.pop_ins],
            "drift": None if self.drift is None else self.drift.to_dict(),
            "window": dict(self.window), "plastic_fraction": self.plastic_fraction,
            "not_elastic": self.not_elastic, "notes": list(self.notes),
        }


def check_fit_options(curve, *, p0_model=None, modulus_guess_GPa=None) -> None:
    """Refuse bad arguments of the fits before any work, each naming the argument.

    Shared by :func:`~nanoindent_ase.fitting.fit_bluntness` and
    :func:`~nanoindent_ase.fitting.fit_modulus`; the depths of ``curve`` get the metres trap
    that every other length has. The preparation and window options (drift, depth and
    load limits, ``max_h_over_d``) are checked by
    :class:`~nanoindent_ase.fitting.CurveOptions`.
    """
    from ..model import P0Model
    from ..validation import check_modulus_GPa
    from .p0 import P0Lookup

    if p0_model is not None and not isinstance(p0_model, (P0Model, P0Lookup)):
        raise ValueError(f"p0_model must be a nanoindent_ase.model.P0Model (e.g. from "
                         f"fit_p0_model) or its P0Lookup (p0_lookup), got {p0_model!r}")
    if modulus_guess_GPa is not None:
        check_modulus_GPa(modulus_guess_GPa, "modulus_guess_GPa")
    depth = as_measured_curve(curve).depth_nm
    deepest = float(np.max(np.abs(depth))) if depth.size else 0.0
    if 0 < deepest < 1e-3:
        raise ValueError(f"the curve's depths reach only {deepest:g}: that looks like metres; "
                         "give depth_nm in nm")


def as_measured_curve(curve) -> MeasuredCurve:
    """A MeasuredCurve from a MeasuredCurve, a (depth_nm, load_mN) pair or a 2 x N array."""
    if isinstance(curve, MeasuredCurve):
        return curve
    if hasattr(curve, "depth_nm") and hasattr(curve, "load_mN"):  # e.g. a model LoadCurve
        return MeasuredCurve(curve.depth_nm, curve.load_mN, name="curve")
    try:
        depth, load = curve
    except (TypeError, ValueError):
        raise ValueError(
            "curve must be a MeasuredCurve or a pair of arrays (depth_nm, load_mN)") from None
    depth = np.asarray(depth, dtype=float)
    load = np.asarray(load, dtype=float)
    if depth.shape != load.shape:
        raise ValueError(f"depth_nm and load_mN differ in shape: {depth.shape} vs {load.shape}")
    if depth.ndim != 1 or depth.size == 0:
        raise ValueError("depth_nm and load_mN must be non-empty 1-D arrays")
    return MeasuredCurve(depth, load, name="arrays")


def _check_loads(load: np.ndarray, where: str) -> None:
    peak = float(np.max(load)) if load.size else 0.0
    if peak <= 0:
        raise ValueError(f"{where}: no positive load (max {peak:g} mN); loads are in mN, "
                         "positive into the sample")
    low = float(np.min(load))
    if low < -NEGATIVE_LOAD_FRACTION * peak:
        raise ValueError(
            f"{where}: negative loads down to {low:.4g} mN ({100 * low / peak:.0f} % of the "
            "maximum); check the sign and the load offset")


def prepare_curve(curve, *, drift="auto", surface_method: str = "auto",
                  surface_depth_nm: float | None = None, surface_index: int | None = None,
                  end_fraction_before_pop_in: float = 0.95, max_load_mN: float | None = None,
                  min_load_mN: float = 0.0, start_depth_nm: float | None = None,
                  contact_nm: float | None = None, elastic_limit: str = "pop-in",
                  hertz_tolerance: float = HERTZ_TOLERANCE,
                  **pop_in_options) -> PreparedCurve:
    """Drift, surface, pop-ins and the elastic window of a curve.

    Parameters
    ----------
    curve : MeasuredCurve or (depth_nm, load_mN)
    drift : {"auto", True, False}
        ``"auto"`` follows the file's flag (see :func:`~nanoindent_ase.io.correct_thermal_drift`).
    surface_method : str
        Method of :func:`~nanoindent_ase.io.find_surface`.
    surface_depth_nm, surface_index : optional
        The user's surface (overrides the method).
    end_fraction_before_pop_in : float
        The window ends at this fraction of the first pop-in's load.
    max_load_mN : float, optional
        Also end the window at this load.
    min_load_mN : float
        Drop points below this load.
    start_depth_nm : float, optional
        Start the window this far past the surface.
    contact_nm : float, optional
        Known contact depth h0 (the fits keep it fixed); also the surface unless given.
    elastic_limit : {"pop-in", "hertz"}
        ``"hertz"`` (spheres, paraboloids) also ends the window at the end of the Hertzian
        range (:func:`~nanoindent_ase.io.prepare.find_hertz_limit`) if that comes before
        ``max_load_mN`` and the first pop-in.
    hertz_tolerance : float
        Relative departure from the Hertz law that ends the range (beyond the noise).
    **pop_in_options
        ``min_jump_nm``, ``jump_factor``, ``noise_factor``, ``baseline_window`` of
        :func:`~nanoindent_ase.io.find_pop_ins`.
    """
    drift = check_drift(drift)
    measured = as_measured_curve(curve)
    where = measured.source or measured.name or "curve"
    _check_loads(measured.load_mN, where)
    notes = []
    record: DriftCorrection | None = None
    if measured.time_s is not None:
        measured = correct_thermal_drift(measured, drift)
        # correct_thermal_drift always records its DriftCorrection under "drift".
        record = cast(DriftCorrection, measured.metadata["drift"])
        notes.append(f"drift: {record.note}")
    elif drift is True:
        notes.append("drift: not applied, the curve has no time data")
    if contact_nm is not None and surface_depth_nm is None and surface_index is None:
        surface_depth_nm = contact_nm
    surface = find_surface(measured, surface_method, surface_depth_nm=surface_depth_nm,
                           surface_index=surface_index)
    notes += [f"surface: {n}" for n in surface.notes]
    try:
        window = elastic_window(measured, end_fraction_before_pop_in=end_fraction_before_pop_in,
                                min_load_mN=min_load_mN, max_load_mN=max_load_mN,
                                start_depth_nm=start_depth_nm, surface=surface,
                                elastic_limit=elastic_limit,
                                hertz_tolerance=hertz_tolerance, **pop_in_options)
    except ValueError as error:
        raise ValueError(f"{where}: no elastic points to fit before the pop-in ({error})") \
            from None
    # elastic_window records what it found under these keys (typed as in its docstring).
    pop_ins = cast("tuple[PopIn, ...]", window.metadata["pop_ins"])
    pop_in = cast("PopIn | None", window.metadata["pop_in"])
    info = cast(dict, window.metadata["window"])
    hertz = cast("HertzLimit | None", window.metadata["hertz_limit"])
    if hertz is not None:
        ended = info.get("end_reason") == "hertz departure"
        notes.append(("window ends at the elastic limit: " if ended else "Hertz test: ")
                     + hertz.describe())
    if pop_in is not None:
        ends = (f"window ends at {end_fraction_before_pop_in:g} of its load"
                if info.get("end_reason") == "pop-in" else "the window ends before it")
        notes.append(f"{len(pop_ins)} pop-in(s); the first at {pop_in.depth_nm:.4g} nm, "
                     f"{pop_in.load_mN:.4g} mN (burst {pop_in.jump_nm:.3g} nm); {ends}")
    elif info.get("end_reason") == "end of loading":
        notes.append("no pop-in found: the window is the whole loading"
                     + ("" if max_load_mN else "; give max_load_mN if it turns plastic"))
    depth, load = np.asarray(window.depth_nm), np.asarray(window.load_mN)
    if np.count_nonzero(load > 0) < MIN_FIT_POINTS:
        raise ValueError(f"{where}: the elastic window is empty ({np.count_nonzero(load > 0)} "
                         f"points with positive load, need {MIN_FIT_POINTS})")
    stop = first_loading_stop(measured)
    fraction = plastic_fraction(measured.depth_nm, measured.load_mN, surface.depth_nm, stop)
    # A window closed by a pop-in, a load limit or the end of the Hertzian range holds the
    # elastic start of an elastic-plastic curve; only an open one is "not elastic".
    bounded = pop_in is not None or max_load_mN is not None \
        or info.get("end_reason") == "hertz departure"
    not_elastic = bool(not bounded and fraction is not None and fraction > PLASTIC_FRACTION)
    guess = float(surface.depth_nm if contact_nm is None else contact_nm)
    if not np.isfinite(guess) or guess >= float(depth.max()):
        if contact_nm is not None:
            raise ValueError(f"contact_nm = {contact_nm!r} is not below the window's depths")
        guess = float(depth[np.argmax(load > 0)])
    return PreparedCurve(depth, load, guess, surface, pop_in, tuple(pop_ins), record, info,
                         fraction, not_elastic, tuple(notes), measured.name, measured.source,
                         None if window.time_s is None else np.asarray(window.time_s))
