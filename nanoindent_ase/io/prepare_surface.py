"""The surface (contact point) of a measured test: one implementation for fits and Oliver-Pharr.

Three methods the field uses, each on the first loading of the test (approach included):

- ``"threshold"``: the first point after which the load stays above the approach's baseline
  plus ``noise_factor`` times its measured noise;
- ``"gradient"``: the first point after which the stiffness ``dP/dh`` of a
  Savitzky-Golay-filtered signal stays above the approach's stiffness noise (needs an
  approach);
- ``"extrapolate"``: ``depth = h0 + c (P - P_base)^m`` fitted over the early loading (the
  exponent ``m`` chosen by least squares between 1/2, a cone, and 1, a flat punch; 2/3 is
  a sphere) and continued back to the baseline load.

``"auto"`` (default) takes the extrapolation when it lands where the load leaves the noise
(between the last point inside the noise band and the threshold point), otherwise the
threshold. ``"marker"`` takes the file's own mark (``Surface Index``). The user may give
``surface_depth_nm`` or ``surface_index`` instead. A file mark that contradicts the data
(a ``Surface Index`` tens of nanometres before the load rises) is reported in the notes.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import TypedDict

import numpy as np

from .curves import MIN_POINTS, MeasuredCurve

__all__ = ["SURFACE_METHODS", "Surface", "find_surface", "first_loading_stop", "load_noise"]

SURFACE_METHODS = ("auto", "threshold", "gradient", "extrapolate", "marker")
#: Fewest approach points (load inside the noise band) to measure noise from.
MIN_APPROACH_POINTS = 20
_SURFACE_MARKERS = ("Surface Index",)
_END_OF_LOADING_MARKERS = ("End Of Loading Index", "End Of Loading")


class _Band(TypedDict):
    """The fields every :class:`Surface` of one curve shares (noise band and file mark)."""

    baseline_mN: float
    noise_mN: float
    threshold_mN: float
    file_depth_nm: float | None


@dataclass(frozen=True)
class Surface:
    """Where the tip met the surface.

    Attributes
    ----------
    index : int
        First row at or past the surface (row of the whole curve).
    depth_nm : float
        Depth of the surface in the file's depth (the fits' first ``h0``; Oliver-Pharr's zero).
    load_mN : float
        Load at ``index``.
    method : str
        ``threshold``, ``gradient``, ``extrapolate``, ``marker``, ``segments`` or ``user``.
    baseline_mN, noise_mN, threshold_mN : float
        Approach load level, its noise (robust standard deviation) and the force threshold
        (baseline + noise_factor x noise).
    exponent : float or None
        ``1/m`` of the back-extrapolation (1.5 for a sphere, 2 for a cone), when used.
    file_depth_nm : float or None
        Depth at the file's own surface mark, when it has one.
    notes : tuple of str
    """

    index: int
    depth_nm: float
    load_mN: float
    method: str
    baseline_mN: float
    noise_mN: float
    threshold_mN: float
    exponent: float | None = None
    file_depth_nm: float | None = None
    notes: tuple = field(default=())

    def to_dict(self) -> dict:
        out = asdict(self)
        out["notes"] = list(self.notes)
        return out

    @classmethod
    def from_dict(cls, data: dict) -> Surface:
        values = dict(data)
        values["notes"] = tuple(values.get("notes", ()))
        return cls(**values)



def savgol_slope(values: np.ndarray, window: int) -> np.ndarray:
    """Slope per row of a Savitzky-Golay quadratic over ``window`` rows (odd, >= 3).

    The same numbers as ``scipy.signal.savgol_filter(values, window, 2, deriv=1)`` (mode
    "interp"), written with numpy because scipy.signal costs 0.5 s of import (it loads
    scipy.stats) for this one filter: inside, a quadratic's least-squares slope at the
    centre is the linear one, ``sum(k y[i+k]) / sum(k^2)``; the first and last ``window // 2``
    rows take the slope of the quadratic fitted to the first and last ``window`` rows.
    """
    y = np.asarray(values, dtype=float)
    half = window // 2
    k = np.arange(-half, half + 1, dtype=float)
    slope = np.empty_like(y)
    slope[half:y.size - half] = np.correlate(y, k / (k @ k), mode="valid")
    x = np.arange(window, dtype=float)
    a, b, _ = np.polyfit(x, y[:window], 2)
    slope[:half] = 2.0 * a * x[:half] + b
    a, b, _ = np.polyfit(x, y[-window:], 2)
    slope[y.size - half:] = 2.0 * a * x[window - half:] + b
    return slope

def _segments(curve: MeasuredCurve, kind: str) -> list:
    return [s for s in getattr(curve, "segments", ()) or () if getattr(s, "kind", None) == kind]


def first_loading_stop(curve: MeasuredCurve) -> int:
    """Exclusive stop row of the first loading (the row of its peak load, plus one).

    From the file's own loading segment or end-of-loading mark where present; else the
    peak before the first real unload, where the load falls a fifth below its running
    maximum *and* the depth recedes (a pop-in under displacement control drops the load
    too, but the depth runs ahead), else the maximum load.
    """
    load, depth = curve.load_mN, curve.depth_nm
    loading = [s for s in _segments(curve, "loading") if getattr(s, "source", "") == "file"]
    if loading:
        return int(min(max(loading[0].stop, MIN_POINTS), len(curve)))
    end = curve.marker(*_END_OF_LOADING_MARKERS)
    if end is not None and end >= MIN_POINTS:
        return int(end) + 1
    peak = float(load.max())
    running_load = np.maximum.accumulate(load)
    running_depth = np.maximum.accumulate(depth)
    recede = max(2.0, 0.02 * float(np.ptp(depth)))
    unloading = np.flatnonzero((running_load > 0.2 * peak) & (load < 0.8 * running_load)
                               & (depth < running_depth - recede))
    stop = int(unloading[0]) if unloading.size else load.size
    return int(np.argmax(load[:stop])) + 1


def load_noise(load: np.ndarray) -> float:
    """Robust standard deviation of point-to-point load noise (second differences, MAD)."""
    if load.size < 4:
        return 0.0
    second = np.diff(load, 2)
    return float(1.4826 * np.median(np.abs(second - np.median(second))) / np.sqrt(6.0))


def _noise_band(load: np.ndarray, noise_factor: float) -> tuple[float, float, float]:
    """(baseline, noise, threshold) of the rows before the load rises.

    The noise is the robust spread of second differences (blind to a smooth trend) over
    the rows before the load first exceeds 2 % of its peak; the baseline is the median of
    those rows within six noise levels of their lowest value (the approach, not a preload
    the tip lifts off from).
    """
    peak = float(load.max())
    rise = int(np.argmax(load > 0.02 * peak))
    head = load[: max(rise, MIN_APPROACH_POINTS)]
    noise = max(load_noise(head), 1e-6 * peak)
    low = head[head <= float(head.min()) + 6.0 * noise]
    baseline = float(np.median(low)) if low.size else float(head.min())
    return baseline, noise, baseline + noise_factor * noise


def _threshold_index(load: np.ndarray, threshold: float) -> int:
    """First row after the last one (before the rise to 10 % of the peak) inside the band."""
    peak = float(load.max())
    rise = int(np.argmax(load > max(0.1 * peak, threshold)))
    below = np.flatnonzero(load[:rise] <= threshold)
    return int(below[-1]) + 1 if below.size else 0


def _gradient_index(depth, load, approach, threshold_index) -> int | None:
    """Stiffness threshold: first row after the last one whose filtered dP/dh is noise."""
    n_approach = int(np.count_nonzero(approach[:threshold_index]))
    if n_approach < MIN_APPROACH_POINTS:
        return None
    window = max(7, (len(depth) // 100) | 1)
    window = min(window, (len(depth) - 1) | 1 if len(depth) % 2 == 0 else len(depth))
    if window < 5 or window >= len(depth):
        return None
    dP = savgol_slope(load, window)
    dh = savgol_slope(depth, window)
    with np.errstate(divide="ignore", invalid="ignore"):
        stiffness = np.where(np.abs(dh) > 0, dP / dh, 0.0)
    before = np.flatnonzero(approach[:threshold_index])
    level = np.median(stiffness[before])
    spread = 1.4826 * np.median(np.abs(stiffness[before] - level))
    if not np.isfinite(spread) or spread <= 0:
        return None
    rise = int(np.argmax(load > 0.1 * float(load.max())))
    quiet = np.flatnonzero(np.abs(stiffness[:rise] - level) <= 5.0 * spread)
    return int(quiet[-1]) + 1 if quiet.size else None


def _extrapolated_depth(depth, load, baseline, noise, start, stop, upper_fraction=0.3):
    """``(h0, exponent)`` of ``depth = h0 + c (P - baseline)^m`` over the early loading."""
    rel = load[start:stop] - baseline
    if rel.size < 2 * MIN_POINTS:
        return None
    peak = float(rel.max())
    # The early loading only: up to 3 % of the peak load (deep Berkovich loading follows
    # h^2, which would pull the intercept), widened until it holds ten points.
    use = None
    for fraction in (0.03, 0.1, upper_fraction):
        use = (rel > 0.001 * peak) & (rel < fraction * peak) & (rel > 3.0 * noise)
        if np.count_nonzero(use) >= 10:
            break
    if np.count_nonzero(use) < 2 * MIN_POINTS:
        return None
    x, y = rel[use], depth[start:stop][use]
    # The straight line y = a + b x^m for the 11 exponents m at once (centred normal
    # equations); the smallest residual sum of squares with b > 0 wins (the first on a tie).
    exponents = np.linspace(0.5, 1.0, 11)
    powers = x[None, :] ** exponents[:, None]
    mean_power = powers.mean(axis=1)
    centred = powers - mean_power[:, None]
    y_mean = float(y.mean())
    y_centred = y - y_mean
    spread = np.einsum("ij,ij->i", centred, centred)
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.where(spread > 0, centred @ y_centred / spread, 0.0)
    residual = y_centred[None, :] - slope[:, None] * centred
    rss = np.einsum("ij,ij->i", residual, residual)
    rising = np.flatnonzero(slope > 0)
    if not rising.size:
        return None
    best = int(rising[np.argmin(rss[rising])])
    return (y_mean - float(slope[best]) * float(mean_power[best]), 1.0 / float(exponents[best]),
            float(np.ptp(y)))


def find_surface(curve: MeasuredCurve, method: str = "auto", *,
                 surface_depth_nm: float | None = None, surface_index: int | None = None,
                 noise_factor: float = 5.0) -> Surface:
    """The surface (contact point) of a test.

    Parameters
    ----------
    curve : MeasuredCurve
        A whole test: its first loading (approach included) is searched.
    method : {"auto", "threshold", "gradient", "extrapolate", "marker"}
        See the module notes.
    surface_depth_nm, surface_index : optional
        The user's own surface (depth in the file's depth, or a row); overrides `method`.
    noise_factor : float
        The force threshold in units of the measured load noise.

    Returns
    -------
    Surface

    Raises
    ------
    ValueError
        Unknown method, a surface given both ways or outside the curve, no positive load,
        or ``method="marker"`` on a file without a surface mark.
    """
    if method not in SURFACE_METHODS:
        raise ValueError(f"unknown surface method {method!r}; choose one of "
                         f"{', '.join(SURFACE_METHODS)}")
    if surface_depth_nm is not None and surface_index is not None:
        raise ValueError("give surface_depth_nm or surface_index, not both")
    if not (np.isfinite(noise_factor) and noise_factor > 0):
        raise ValueError(f"noise_factor must be positive, got {noise_factor!r}")
    where = curve.source or curve.name or "curve"
    stop = first_loading_stop(curve)
    depth, load = curve.depth_nm[:stop], curve.load_mN[:stop]
    if float(load.max()) <= 0:
        raise ValueError(f"{where}: no positive load on the loading (max "
                         f"{float(load.max()):g} mN); loads are in mN, positive into the sample")
    baseline, noise, threshold = _noise_band(load, noise_factor)
    t_index = _threshold_index(load, threshold)
    marker = curve.marker(*_SURFACE_MARKERS)
    approaches = [s for s in _segments(curve, "approach") if getattr(s, "source", "") == "file"]
    file_index = marker if marker is not None else (
        int(approaches[0].stop) if approaches and approaches[0].stop < stop else None)
    file_depth = None if file_index is None else float(curve.depth_nm[file_index])
    common: _Band = {"baseline_mN": baseline, "noise_mN": noise, "threshold_mN": threshold,
                     "file_depth_nm": file_depth}

    def at_depth(h: float, name: str, notes=(), exponent=None) -> Surface:
        # Walk from the threshold row to the first row at or past `h` (never back into a
        # preload or lift-off before the approach).
        index = min(t_index, stop - 1)
        while index > 0 and depth[index - 1] >= h:
            index -= 1
        while index < stop - 1 and depth[index] < h:
            index += 1
        return Surface(index, float(h), float(curve.load_mN[index]), name, exponent=exponent,
                       notes=tuple(notes), **common)

    def at_index(i: int, name: str, notes=()) -> Surface:
        return Surface(int(i), float(curve.depth_nm[i]), float(curve.load_mN[i]), name,
                       notes=tuple(notes), **common)

    if surface_index is not None:
        i = int(surface_index)
        if not 0 <= i < len(curve):
            raise ValueError(f"surface_index {surface_index} outside 0..{len(curve) - 1} of "
                             f"{where}")
        return at_index(i, "user", ("surface given by the user",))
    if surface_depth_nm is not None:
        h = float(surface_depth_nm)
        if not (np.isfinite(h) and h < float(depth.max())):
            raise ValueError(f"surface_depth_nm = {surface_depth_nm!r} is not below the "
                             f"deepest loading point of {where} ({float(depth.max()):.4g} nm)")
        return at_depth(h, "user", ("surface given by the user",))
    if method == "marker":
        if file_index is None:
            raise ValueError(f"{where} has no 'Surface Index' mark or approach segment")
        return at_index(file_index, "marker" if marker is not None else "segments")

    notes = []
    found = None
    if method in ("auto", "extrapolate"):
        extrapolated = _extrapolated_depth(depth, load, baseline, noise, max(t_index - 1, 0),
                                           stop)
        if extrapolated is not None:
            h0, exponent, span = extrapolated
            lower = float(depth[max(t_index - 1, 0)])
            upper = float(depth[min(t_index, stop - 1)])
            near = depth[max(t_index - 10, 0): t_index + 10]
            tolerance = max(1.0, 3.0 * load_noise(near) if near.size >= 4 else 0.0,
                            0.25 * (upper - lower))
            # The threshold point is deep by construction (the load is finite there), so
            # the intercept may lie well before it, but not deeper; an exponent at the
            # ends of the scan (1 or 2) means the power law did not describe the data.
            inside = 1.0 + 1e-9 < exponent < 2.0 - 1e-9
            if method == "extrapolate" or (
                    inside and lower - max(tolerance, 0.3 * span) <= h0 <= upper + tolerance):
                found = at_depth(h0, "extrapolate", exponent=exponent)
            else:
                notes.append(f"back-extrapolation gave {h0:.4g} nm, outside where the load "
                             "leaves the noise: threshold used")
        elif method == "extrapolate":
            notes.append("too few early loading points to extrapolate: threshold used")
    if found is None and method == "gradient":
        g_index = _gradient_index(depth, load, load <= threshold, t_index)
        if g_index is None:
            notes.append("no approach to measure the stiffness noise on: threshold used")
        else:
            found = at_index(g_index, "gradient")
    if found is None:
        found = at_index(t_index, "threshold")
    if file_depth is not None:
        tolerance = max(5.0 * float(np.median(np.abs(np.diff(depth)))) + 1.0,
                        0.02 * float(np.ptp(depth[found.index:])))
        if abs(file_depth - found.depth_nm) > tolerance:
            notes.append(f"the file's surface mark at {file_depth:.4g} nm contradicts the data "
                         f"(load leaves the noise at {found.depth_nm:.4g} nm): overridden")
    return Surface(found.index, found.depth_nm, found.load_mN, found.method,
                   exponent=found.exponent, notes=tuple(notes) + found.notes, **common)
