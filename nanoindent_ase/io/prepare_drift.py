"""Thermal drift: measured on a hold, removed only when asked, never twice, never wildly.

``drift="auto"`` follows the file's own flag (``curve.info.drift_correction``, KLA/Agilent's
"Perform Drift Correction" / "Drift Correction" post-test input). A flag that is on means
the instrument has already removed its own rate from the exported depth (the rate it
applied is in the file's results): "auto" then leaves the depth alone and reports the
residual rate measured on the data; a flag that is off, or no flag, means the rate is
measured and reported but not removed. ``True`` removes the measured rate, ``False``
leaves the depth alone. Whatever is done, the :class:`DriftCorrection` says so: the rate,
where it came from, and the depth shift it makes at the peak load.

A hold is only the load plateau inside it: the file's "Thermal Drift" segment of
Agilent/KLA exports runs on into the final unload, whose falling depth would otherwise be
read as a drift of several nm/s. A rate faster than ``max_rate_nm_per_s`` or whose shift
at the peak load exceeds ``max_shift_fraction`` of the loaded depth is not a thermal drift
(creep at the peak, recovery, a hold that is no plateau): it is not applied, with a
:class:`DriftWarning`, unless the limits are lifted (``None``).
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import asdict, dataclass
from typing import SupportsFloat, cast

import numpy as np

from ..validation import check_drift
from .curves import MIN_POINTS, MeasuredCurve
from .prepare_surface import load_noise

__all__ = ["DRIFT_SEGMENTS", "DriftCorrection", "DriftWarning", "MAX_RATE_NM_PER_S",
           "MAX_SHIFT_FRACTION",
           "correct_thermal_drift", "file_drift_flag"]

DRIFT_SEGMENTS = ("auto", "post-unload hold", "hold at max load", "drift segment")
#: Largest plausible drift shift at the peak load, as a fraction of the loaded depth (a
#: thermal drift of 0.05 nm/s, the KLA default "Allowable Drift Rate", over a 30-200 s
#: loading moves 1.5-10 nm; the tungsten tests shift by at most 6 % of their depth).
MAX_SHIFT_FRACTION = 0.1
#: Largest plausible thermal drift rate (nm/s): indenters in their enclosure drift by
#: 0.01-0.1 nm/s (KLA waits for its "Allowable Drift Rate", 0.05 nm/s by default, before a
#: test); a faster "drift" on a hold at the peak load is creep.
MAX_RATE_NM_PER_S = 1.0


class DriftWarning(UserWarning):
    """A measured drift rate that was not applied because its shift is implausible."""


@dataclass(frozen=True)
class DriftCorrection:
    """What the drift step found and did.

    Attributes
    ----------
    applied : bool
        True when the depth was corrected.
    requested : str
        ``"auto"``, ``"on"`` or ``"off"``.
    rate_nm_per_s, rate_err_nm_per_s : float or None
        Measured drift rate and its standard error (None without a hold).
    source : str
        Where the rate came from (segment and rows), or why there is none.
    file_flag : bool or None
        The file's own drift-correction flag.
    file_rate_nm_per_s : float or None
        The rate the instrument reported, for comparison.
    reference_time_s : float or None
        Time of zero correction (the surface).
    shift_nm : float
        Depth change the correction made at the peak load (0 when not applied).
    shift_if_applied_nm : float or None
        The shift the measured rate would make (whether applied or not).
    note : str
    plausible : bool or None
        False when that shift exceeds the plausible limit (then never applied); None
        without a rate.
    """

    applied: bool
    requested: str
    rate_nm_per_s: float | None
    rate_err_nm_per_s: float | None
    source: str
    file_flag: bool | None
    file_rate_nm_per_s: float | None
    reference_time_s: float | None
    shift_nm: float
    shift_if_applied_nm: float | None
    note: str
    plausible: bool | None = None

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> DriftCorrection:
        return cls(**data)


def _as_flag(value) -> bool | None:
    if isinstance(value, bool):
        return value
    if isinstance(value, (int, float)) and value in (0, 1):
        return bool(value)
    if isinstance(value, str) and value.strip().lower() in ("1", "y", "yes", "on", "true"):
        return True
    if isinstance(value, str) and value.strip().lower() in ("0", "n", "no", "off", "false"):
        return False
    return None


def file_drift_flag(curve: MeasuredCurve) -> bool | None:
    """The file's drift-correction flag: ``curve.info.drift_correction`` when the reader
    sets it, else a ``...Drift...`` yes/no input among the file's metadata, else None."""
    info = getattr(curve, "info", None)
    flag = getattr(info, "drift_correction", None)
    if flag is not None:
        return bool(flag)
    for group in curve.metadata.values():
        if not isinstance(group, dict):
            continue
        for key, value in group.items():
            name = str(key).lower()
            if "drift" in name and ("measure" in name or "correct" in name):
                found = _as_flag(value)
                if found is not None:
                    return found
    return None


def _file_rate(curve: MeasuredCurve) -> float | None:
    """The rate the instrument measured (and applied, when its flag is on), if written."""
    typed = getattr(getattr(curve, "info", None), "drift_rate_nm_per_s", None)
    if typed is not None:
        return float(typed)
    value = curve.metadata.get("reported_drift_rate_nm_per_s")
    results = curve.metadata.get("Results")
    if value is None and isinstance(results, dict):
        value = next((v for k, v in results.items() if "drift rate" in str(k).lower()), None)
    try:
        # Any value the file gives: float() itself decides, its errors mean "no rate".
        return None if value is None else float(cast(SupportsFloat, value))
    except (TypeError, ValueError):
        return None


def _plateaus(time, load, *, rate_tolerance: float, smoothing_s: float):
    """(start, stop) row ranges where the load rate stays below `rate_tolerance` (mN/s)."""
    if time.size < MIN_POINTS:
        return []
    step = float(np.median(np.diff(time)))
    lag = max(1, int(round(smoothing_s / step))) if step > 0 else 1
    if time.size <= lag:
        return []
    rate = np.abs(load[lag:] - load[:-lag]) / np.maximum(time[lag:] - time[:-lag], 1e-12)
    flat = np.zeros(time.size, dtype=bool)
    flat[:-lag] = rate < rate_tolerance
    edges = np.flatnonzero(np.diff(np.concatenate(([0], flat.astype(np.int8), [0]))))
    return [(int(a), int(b) + lag) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def _plateau_run(load: np.ndarray, start: int, stop: int) -> tuple[int, int] | None:
    """The longest run of rows in ``start:stop`` whose load stays at the segment's level.

    The level is the median load of the segment; a row belongs to the plateau within
    ``max(1 %, 5 noise levels)`` of it. A file's drift segment that runs on into the final
    unload (Agilent/KLA) is cut where the load leaves the plateau. None when the run is
    shorter than ``MIN_POINTS``.
    """
    part = load[start:stop]
    if part.size < MIN_POINTS:
        return None
    level = float(np.median(part))
    tolerance = max(0.01 * abs(level), 5.0 * load_noise(part), 1e-9)
    inside = np.abs(part - level) <= tolerance
    edges = np.flatnonzero(np.diff(np.concatenate(([0], inside.astype(np.int8), [0]))))
    runs = list(zip(edges[::2], edges[1::2], strict=True))
    if not runs:
        return None
    a, b = max(runs, key=lambda run: run[1] - run[0])
    if b - a < MIN_POINTS:
        return None
    return start + int(a), start + int(b)


def _find_holds(curve: MeasuredCurve, *, min_duration_s: float) -> dict:
    """Hold row ranges: 'drift segment' (the file's), 'hold at max load', 'post-unload hold'."""
    time, load = curve.time_s, curve.load_mN
    assert time is not None, "correct_thermal_drift returns before holds on a curve without time"
    holds: dict[str, tuple[int, int]] = {}
    for segment in getattr(curve, "segments", ()) or ():
        if segment.kind == "drift" and getattr(segment, "source", "") == "file" \
                and "drift segment" not in holds:
            run = _plateau_run(load, int(segment.start), int(segment.stop))
            if run is not None:
                holds["drift segment"] = run
    end_loading = curve.marker("End Of Loading Index", "End Of Loading")
    end_hold = curve.marker("End Of Hold At Load Index")
    if end_loading is not None and end_hold is not None and end_hold - end_loading >= MIN_POINTS:
        run = _plateau_run(load, int(end_loading), int(end_hold) + 1)
        if run is not None:
            holds["hold at max load"] = run
    peak = int(np.argmax(load))
    loading_rate = float(load[peak]) / max(float(time[peak] - time[0]), 1e-12)
    for a, b in _plateaus(time, load, rate_tolerance=0.05 * loading_rate, smoothing_s=1.0):
        b = min(b, load.size)
        if float(time[b - 1] - time[a]) < min_duration_s or b - a < MIN_POINTS:
            continue
        level = float(np.median(load[a:b]))
        if a <= peak < b and "hold at max load" not in holds:
            holds["hold at max load"] = (a, b)
        elif a > peak and 0.02 * load[peak] < level < 0.5 * load[peak]:
            best = holds.get("post-unload hold")
            if best is None or b - a > best[1] - best[0]:
                holds["post-unload hold"] = (a, b)
    return holds


def _rate(time, depth):
    """Slope of depth against time and its standard error."""
    A = np.column_stack([time - time.mean(), np.ones(time.size)])
    coef, *_ = np.linalg.lstsq(A, depth, rcond=None)
    resid = depth - A @ coef
    dof = max(time.size - 2, 1)
    err = np.sqrt(float(resid @ resid) / dof / float(np.sum((time - time.mean()) ** 2)))
    return float(coef[0]), float(err)


def correct_thermal_drift(curve: MeasuredCurve, drift: bool | str = True, *, segment: str = "auto",
                          discard_fraction: float = 0.2, min_duration_s: float = 2.0,
                          reference_time_s: float | None = None,
                          max_shift_fraction: float | None = MAX_SHIFT_FRACTION,
                          max_rate_nm_per_s: float | None = MAX_RATE_NM_PER_S
                          ) -> MeasuredCurve:
    """Measure a linear-in-time thermal drift on a hold and (if asked) remove it.

    The rate is the slope of depth against time over the load plateau of a hold, its
    first `discard_fraction` dropped (creep or recovery transients). Preferred: the file's
    own drift segment, then the post-unload hold (low load, little creep), then the hold
    at maximum load, then a Hysitron pre-test drift section. The depth is corrected as
    ``depth - rate (time - reference_time)``, the reference the surface (the first row
    unless given).

    Parameters
    ----------
    curve : MeasuredCurve
        A whole test, with ``time_s``.
    drift : {"auto", True, False}
        True (the default of this function) removes the drift; "auto" follows the
        file's flag: on means the instrument has already corrected the exported depth, so
        it is left alone and the residual rate reported; off or no flag: measured, not
        removed. False only measures it. (Numpy booleans are accepted; strings other than
        "auto" are refused: :func:`nanoindent_ase.validation.check_drift`.)
    segment : {"auto", "post-unload hold", "hold at max load", "drift segment"}
    discard_fraction : float
        Leading fraction of the hold ignored in the fit.
    min_duration_s : float
        Shortest load plateau accepted as a hold.
    reference_time_s : float, optional
        Time of zero correction.
    max_shift_fraction : float or None
        Largest plausible shift at the peak load over the loaded depth (peak depth minus
        the depth at the reference time); a rate beyond it is measured and reported but
        not applied, with a :class:`DriftWarning`. None lifts the limit.
    max_rate_nm_per_s : float or None
        Largest plausible rate; a faster one is treated the same way. None lifts it.

    Returns
    -------
    MeasuredCurve
        With ``metadata["drift"]`` the :class:`DriftCorrection` and, for older callers,
        ``metadata["drift_rate_nm_per_s"]`` (None when not applied), ``"drift_correction"``
        (a note) and ``"drift_segment"``.

    Warns
    -----
    DriftWarning
        When ``drift`` asks for the correction but the rate's shift is implausible.
    """
    # The record's spelling of the request (DriftCorrection.requested).
    requested = {True: "on", False: "off", "auto": "auto"}[check_drift(drift)]
    if segment not in DRIFT_SEGMENTS:
        raise ValueError(f"unknown drift segment {segment!r}; choose one of "
                         f"{', '.join(DRIFT_SEGMENTS)}")
    if not 0.0 <= discard_fraction < 1.0:
        raise ValueError(f"discard_fraction must be in [0, 1), got {discard_fraction}")
    for name, value in (("max_shift_fraction", max_shift_fraction),
                        ("max_rate_nm_per_s", max_rate_nm_per_s)):
        if value is not None and not (isinstance(value, (int, float))
                                      and not isinstance(value, bool) and value > 0):
            raise ValueError(f"{name} must be positive or None, got {value!r}")
    flag = file_drift_flag(curve)
    file_rate = _file_rate(curve)
    segment_name = None

    def result(applied, rate, err, source, note, ref=None, shift_if=None, depth=None,
               plausible=None):
        record = DriftCorrection(
            applied, requested, rate, err, source, flag, file_rate, ref,
            float(shift_if) if applied and shift_if is not None else 0.0,
            None if shift_if is None else float(shift_if), note, plausible)
        metadata = {**curve.metadata, "drift": record,
                    "drift_rate_nm_per_s": rate if applied else None,
                    "drift_correction": note, "drift_segment": segment_name}
        new_depth = curve.depth_nm if depth is None else depth
        return dataclasses.replace(curve, depth_nm=new_depth, metadata=metadata)

    if curve.time_s is None:
        return result(False, None, None, "no time data", "not applied: the curve has no time "
                      "data")
    holds = _find_holds(curve, min_duration_s=min_duration_s)
    order = (["drift segment", "post-unload hold", "hold at max load"] if segment == "auto"
             else [segment])
    chosen = next((name for name in order if name in holds), None)
    if chosen is not None:
        a, b = holds[chosen]
        segment_name = chosen
        a += int(discard_fraction * (b - a))
        fit_time, fit_depth = curve.time_s[a:b], curve.depth_nm[a:b]
        described = f"{chosen} rows {a}..{b - 1}"
    elif segment == "auto" and isinstance(section := curve.metadata.get("drift_section"), dict):
        fit_time = np.asarray(section["time_s"], dtype=float)
        fit_depth = np.asarray(section["depth_nm"], dtype=float)
        chosen = described = segment_name = "pre-test drift section"
    else:
        return result(False, None, None, "no hold", "not applied: no hold segment found")
    if fit_time.size < MIN_POINTS or np.ptp(fit_time) <= 0:
        return result(False, None, None, described, f"not applied: {described} too short")
    rate, err = _rate(fit_time, fit_depth)
    if reference_time_s is None:
        surface = curve.marker("Surface Index")
        reference_time_s = float(curve.time_s[0 if surface is None else surface])
    peak = int(np.argmax(curve.load_mN))
    shift = -rate * (float(curve.time_s[peak]) - reference_time_s)  # depth change at the peak
    reference_row = int(np.argmin(np.abs(curve.time_s - reference_time_s)))
    loaded = abs(float(curve.depth_nm[peak]) - float(curve.depth_nm[reference_row]))
    limit = None if max_shift_fraction is None else max_shift_fraction * loaded
    too_large = limit is not None and abs(shift) > limit
    too_fast = max_rate_nm_per_s is not None and abs(rate) > max_rate_nm_per_s
    plausible = not (too_large or too_fast)
    measured = (f"measured {rate:.4g} nm/s from {described}, {shift:+.3g} nm at the peak "
                "load if removed")
    already = ("the file's depth is already drift-corrected by the instrument"
               + ("" if file_rate is None else f" (its rate {file_rate:.4g} nm/s)"))
    if requested == "off" or (requested == "auto" and flag is not True and plausible):
        why = ("drift=False" if requested == "off" else
               "the file's drift flag is off" if flag is False else "the file has no drift flag")
        return result(False, rate, err, described, f"not applied ({why}): {measured}",
                      reference_time_s, shift, plausible=plausible)
    if requested == "auto" and flag is True and plausible:
        return result(False, rate, err, described,
                      f"not applied again ({already}): residual {measured}",
                      reference_time_s, shift, plausible=plausible)
    if not plausible:
        limits = []
        if too_fast:
            limits.append(f"faster than the plausible {max_rate_nm_per_s:g} nm/s")
        if too_large and max_shift_fraction is not None:
            limits.append(f"{100 * abs(shift) / max(loaded, 1e-12):.3g} % of the loaded depth "
                          f"{loaded:.4g} nm (plausible up to {100 * max_shift_fraction:g} %)")
        why = (f"not applied: {measured}, {' and '.join(limits)}: not a thermal drift "
               "(creep or recovery on the hold?)" + (f"; {already}" if flag is True else "")
               + "; max_shift_fraction=None, max_rate_nm_per_s=None apply it anyway")
        if requested == "on":
            warnings.warn(f"{curve.source or curve.name or 'curve'}: drift {why}", DriftWarning,
                          stacklevel=2)
        return result(False, rate, err, described, why, reference_time_s, shift,
                      plausible=False)
    corrected = curve.depth_nm - rate * (curve.time_s - reference_time_s)
    return result(True, rate, err, described,
                  f"linear drift {rate:.4g} nm/s from {described}, removed relative to "
                  f"t = {reference_time_s:g} s ({shift:+.3g} nm at the peak load)"
                  + (f"; {already}: this removes the residual" if flag is True else ""),
                  reference_time_s, shift, corrected, plausible=True)
