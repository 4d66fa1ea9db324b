"""The end of the Hertzian range of a sphere's loading: where ``P ~ (h - h0)^1.5`` stops.

A sphere (or a paraboloid) in elastic contact loads as ``P = A (h - h0)^1.5`` (Hertz,
``A = 4/3 E* sqrt(R)``). Where the material yields without a burst (no pop-in), the load
falls below that law; where the near-surface response is softer than the bulk (a damaged
or contaminated layer, roughness) it rises above it. Either way the window of an elastic
fit must end there. The test is the one the field uses, a progressively extended window:

1. fit ``A`` and ``h0`` to the loading from the surface up to a load ``P_k`` (the first
   ``P_0`` is a tenth of the candidate range, so the reference is well determined);
2. compare the next segment, ``P_k < P <= step P_k``, with that fit's extrapolation: the
   mean departure of its loads from Hertz;
3. the window grows while the departure stays within
   ``max(noise_factor x noise / sqrt(n_segment), tolerance x P)``, the noise of a segment
   mean and a relative tolerance (the law holds to ``tolerance`` of the load); the
   Hertzian range ends at ``P_k`` when ``persistence`` consecutive segments depart (one
   stick or stall of the actuator is not the elastic limit).

By default only a departure *below* the law ends the range (``departures="below"``):
yielding always lowers the load under the elastic curve, while a load rising above it is
still elastic (a compliant surface layer, roughness) and is recorded in the steps, not
taken for the elastic limit; ``departures="both"`` ends the range on either.

:class:`HertzLimit` records the range found, the departure that ended it and every step,
so the window used and why are in the result.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.optimize import minimize_scalar

from .curves import MIN_POINTS, MeasuredCurve
from .prepare_surface import Surface, find_surface, first_loading_stop

__all__ = ["HERTZ_TOLERANCE", "HertzLimit", "find_hertz_limit", "hertz_fit"]

#: Default relative departure from Hertz that ends the Hertzian range (2 % of the load).
HERTZ_TOLERANCE = 0.02
#: First reference window, as a fraction of the candidate range's load.
FIRST_WINDOW_FRACTION = 0.1


@dataclass(frozen=True)
class HertzLimit:
    """Where the loading stops following ``P = A (h - h0)^1.5``.

    Attributes
    ----------
    stop : int
        Exclusive stop row (of the curve) of the Hertzian range.
    load_mN, depth_nm : float
        Load (above the approach baseline) and depth of the last row kept.
    reason : str
        ``"departure"`` (the load left the Hertz law), ``"end of range"`` (it held to the
        end of the candidate range: the first pop-in or the end of the loading) or
        ``"too short"`` (too few points to test).
    contact_nm : float
        ``h0`` of the Hertz fit of the range kept.
    coefficient_mN_per_nm15 : float
        ``A`` of that fit (mN/nm^1.5); ``E* = 3 A / (4 sqrt(R))``.
    departure_percent : float or None
        Mean departure of the first rejected segment from the extrapolated fit, in % of
        its load (negative: below Hertz, yielding; positive: stiffer than Hertz).
    threshold_percent : float or None
        The threshold it exceeded, in % of the load.
    noise_mN : float
        Point-to-point load noise used.
    tolerance : float
        Relative tolerance of the test.
    steps : tuple of (float, float, float)
        Every segment tested: ``(end load of the window, departure %, threshold %)``.
    """

    stop: int
    load_mN: float
    depth_nm: float
    reason: str
    contact_nm: float
    coefficient_mN_per_nm15: float
    departure_percent: float | None
    threshold_percent: float | None
    noise_mN: float
    tolerance: float
    steps: tuple = field(default=())

    def describe(self) -> str:
        """One line: where the Hertzian range ends and why."""
        if self.reason == "departure":
            direction = "below" if (self.departure_percent or 0.0) < 0 else "above"
            return (f"Hertzian range ends at {self.load_mN:.4g} mN ({self.depth_nm:.4g} nm): "
                    f"the next loads depart {abs(self.departure_percent or 0.0):.2g} % "
                    f"{direction} the Hertz fit P ~ (h - h0)^1.5 (threshold "
                    f"{self.threshold_percent:.2g} %: the noise or "
                    f"{100 * self.tolerance:g} % of the load)")
        if self.reason == "end of range":
            above = [dep for _, dep, thr in self.steps if dep > thr]
            return (f"no yield before {self.load_mN:.4g} mN, the end of the candidate range "
                    f"(the load never fell {100 * self.tolerance:g} % below the Hertz fit)"
                    + (f"; it rose above it by up to {max(above):.2g} % (stiffer than Hertz "
                       "with depth: a compliant surface layer or roughness, not a yield)"
                       if above else ""))
        return "too few points to test the Hertz law: range not shortened"

    def to_dict(self) -> dict:
        out = asdict(self)
        out["steps"] = [list(step) for step in self.steps]
        return out

    @classmethod
    def from_dict(cls, data: dict) -> HertzLimit:
        values = dict(data)
        values["steps"] = tuple(tuple(step) for step in values.get("steps", ()))
        return cls(**values)


def hertz_fit(depth_nm, load_mN, h0_bounds: tuple[float, float]) -> tuple[float, float]:
    """``(A, h0)`` of ``P = A (h - h0)^1.5`` by least squares (``A`` in closed form,
    ``h0`` bounded)."""
    depth = np.asarray(depth_nm, dtype=float)
    load = np.asarray(load_mN, dtype=float)

    def coefficient(h0: float) -> tuple[float, np.ndarray]:
        u = np.clip(depth - h0, 0.0, None) ** 1.5
        return float(u @ load) / max(float(u @ u), 1e-300), u

    def rss(h0: float) -> float:
        A, u = coefficient(h0)
        return float(np.sum((load - A * u) ** 2))

    low, high = h0_bounds
    found = minimize_scalar(rss, bounds=(low, high), method="bounded",
                            options={"xatol": 1e-3 * max(high - low, 1e-9)})
    h0 = float(found.x)
    return coefficient(h0)[0], h0


def find_hertz_limit(curve: MeasuredCurve, *, surface: Surface | None = None,
                     stop: int | None = None, tolerance: float = HERTZ_TOLERANCE,
                     noise_factor: float = 5.0, step: float = 1.15,
                     persistence: int = 2, departures: str = "below") -> HertzLimit:
    """The end of the Hertzian range of the first loading (module notes).

    Parameters
    ----------
    curve : MeasuredCurve
        A whole test.
    surface : Surface, optional
        Start of the range and the load noise (default :func:`find_surface`).
    stop : int, optional
        Exclusive end row of the candidate range (default the end of the first loading;
        give the first pop-in's row to test only before it).
    tolerance : float
        Relative departure from Hertz that counts (beyond the noise).
    noise_factor : float
        Noise levels of a segment mean that a departure must also exceed.
    step : float
        Load ratio from one window end to the next (> 1).
    persistence : int
        Consecutive departing segments that end the range.
    departures : {"below", "both"}
        Which departures end the range: below the law only (yield), or either way.

    Returns
    -------
    HertzLimit
    """
    if not (np.isfinite(tolerance) and 0.0 < tolerance < 1.0):
        raise ValueError(f"tolerance must be in (0, 1), got {tolerance!r}")
    if not (np.isfinite(noise_factor) and noise_factor >= 0):
        raise ValueError(f"noise_factor must be non-negative, got {noise_factor!r}")
    if not (np.isfinite(step) and 1.0 < step <= 2.0):
        raise ValueError(f"step must be in (1, 2], got {step!r}")
    if int(persistence) < 1:
        raise ValueError(f"persistence must be at least 1, got {persistence!r}")
    if departures not in ("below", "both"):
        raise ValueError(f"departures must be 'below' or 'both', got {departures!r}")
    surface = find_surface(curve) if surface is None else surface
    begin = int(surface.index)
    end = int(first_loading_stop(curve) if stop is None else stop)
    depth = curve.depth_nm[begin:end]
    load = curve.load_mN[begin:end] - surface.baseline_mN
    noise = float(surface.noise_mN)
    span = float(np.ptp(depth)) if depth.size else 0.0
    bounds = (float(surface.depth_nm) - 0.5 * span - 1.0, float(surface.depth_nm))

    def result(stop_row, reason, A, h0, departure=None, threshold=None, steps=()):
        last = max(stop_row - 1, begin)
        return HertzLimit(int(stop_row), float(curve.load_mN[last] - surface.baseline_mN),
                          float(curve.depth_nm[last]), reason, float(h0), float(A),
                          departure, threshold, noise, float(tolerance), tuple(steps))

    if depth.size < 4 * MIN_POINTS or float(np.max(load)) <= 0:
        return result(end, "too short", float("nan"), float(surface.depth_nm))
    # Rows up to each load (the running maximum: a stall does not reopen the window).
    peak_so_far = np.maximum.accumulate(load)
    top = float(peak_so_far[-1])
    window_end = max(FIRST_WINDOW_FRACTION * top, 20.0 * noise)
    steps = []
    accepted = None
    departing = 0
    first_departure = None
    while window_end < top:
        inside = int(np.searchsorted(peak_so_far, window_end, side="right"))
        following = int(np.searchsorted(peak_so_far, min(step * window_end, top), side="right"))
        if inside < 2 * MIN_POINTS:
            window_end *= step
            continue
        if following - inside < 3:
            window_end = float(peak_so_far[min(inside + 3, depth.size - 1)])
            continue
        high = min(bounds[1], float(depth[:inside].min()) + 0.3 * float(np.ptp(depth[:inside])))
        A, h0 = hertz_fit(depth[:inside], load[:inside], (bounds[0], max(high, bounds[0] + 1e-6)))
        segment = slice(inside, following)
        predicted = A * np.clip(depth[segment] - h0, 0.0, None) ** 1.5
        level = float(np.mean(load[segment]))
        departure = float(np.mean(load[segment] - predicted))
        n = following - inside
        threshold = max(noise_factor * noise / np.sqrt(n), tolerance * level)
        steps.append((float(window_end), 100 * departure / level, 100 * threshold / level))
        if (-departure if departures == "below" else abs(departure)) > threshold:
            if departing == 0:
                first_departure = (inside, A, h0, steps[-1][1], steps[-1][2])
            departing += 1
            if departing >= int(persistence):
                assert first_departure is not None  # set on the first departing segment
                row, A0, h00, dep, thr = first_departure
                return result(begin + row, "departure", A0, h00, dep, thr, steps)
        else:
            departing = 0
            accepted = (A, h0)
        window_end = min(step * window_end, top) if window_end < top else top
        if following >= depth.size:
            break
    A, h0 = accepted if accepted is not None else hertz_fit(depth, load, bounds)
    if departing and first_departure is not None:  # departed at the very end
        row, A0, h00, dep, thr = first_departure
        return result(begin + row, "departure", A0, h00, dep, thr, steps)
    return result(end, "end of range", A, h0, steps=steps)
