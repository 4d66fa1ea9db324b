"""Pop-ins: displacement bursts on the first loading, every one of them, none in the approach.

A step between consecutive points is a burst when it exceeds the local sampling step (the
median of the preceding steps) by ``noise_factor`` local noise levels (the robust spread of
those steps) and by ``jump_factor`` sampling steps, and is at least ``min_jump_nm``; the
burst goes on while the steps stay above a quarter of that threshold. Only rows in contact
(from the surface on, load above the surface's force threshold) are searched, so an
approach at zero load, where the tip steps freely, is never taken for a pop-in.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .curves import MIN_POINTS, MeasuredCurve
from .prepare_surface import Surface, find_surface, first_loading_stop

__all__ = ["PopIn", "find_pop_ins"]


@dataclass(frozen=True)
class PopIn:
    """One displacement burst of a load-controlled test.

    Attributes
    ----------
    index : int
        Row (of the curve passed in) of the last point before the burst.
    end_index : int
        Row at which the burst ends (depth increments are back to normal).
    depth_nm, load_mN : float
        Depth and load at `index`, where the elastic branch ends.
    jump_nm : float
        Depth gained during the burst (the burst size), ``depth[end_index] - depth[index]``.
    end_load_mN : float
        Load at `end_index` (below `load_mN` under displacement control).
    threshold_nm : float
        The step threshold the burst exceeded (local sampling step and noise).
    """

    index: int
    end_index: int
    depth_nm: float
    load_mN: float
    jump_nm: float
    end_load_mN: float = float("nan")
    threshold_nm: float = float("nan")

    @property
    def burst_nm(self) -> float:
        """The burst size (same as ``jump_nm``)."""
        return self.jump_nm

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> PopIn:
        return cls(**data)


def _trailing_stats(steps: np.ndarray, window: int) -> tuple[np.ndarray, np.ndarray]:
    """Median and robust spread (1.4826 MAD) of the `window` steps before each one (the
    first `window` positions use the first window)."""
    n = steps.size
    if n <= window:
        median = np.full(n, np.median(steps))
        return median, np.full(n, 1.4826 * np.median(np.abs(steps - median[0])))
    # scipy.ndimage costs ~0.1 s of import and only this fallback uses it: imported here.
    from scipy.ndimage import median_filter

    # On the steps shifted by one, a window ending at each position (origin moves the
    # filter's window back) covers the `window` steps before it.
    origin = window - 1 - window // 2
    shifted = np.concatenate([steps[:1], steps[:-1]])
    median = median_filter(shifted, size=window, origin=origin, mode="nearest")
    spread = 1.4826 * median_filter(np.abs(shifted - median), size=window, origin=origin,
                                    mode="nearest")
    head = np.median(steps[:window])
    median[:window] = head
    spread[:window] = 1.4826 * np.median(np.abs(steps[:window] - head))
    return median, spread


def _trailing_stats_at(steps: np.ndarray, window: int,
                       positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_trailing_stats` at `positions` only (the same values: the filters' upper
    median of each window, rank ``window // 2``, with the first step repeated before the
    curve as ``mode="nearest"`` does), for the few steps that could be bursts."""
    n = steps.size
    if n <= window or positions.size == 0:
        median, spread = _trailing_stats(steps, window)
        return median[positions], spread[positions]
    head = np.median(steps[:window])
    head_spread = 1.4826 * np.median(np.abs(steps[:window] - head))
    shifted = np.concatenate([steps[:1], steps[:-1]])
    padded = np.concatenate([np.full(window - 1, steps[0]), shifted])
    windows = np.lib.stride_tricks.sliding_window_view(padded, window)  # row j ends at j
    rank = window // 2
    late = positions[positions >= window]
    # The medians at every position the late windows cover, then the spread's median.
    covered = late[:, None] + np.arange(1 - window, 1)[None, :]
    rows = np.unique(covered)
    row_median = np.partition(windows[rows], rank, axis=1)[:, rank]
    deviation = np.abs(shifted[covered] - row_median[np.searchsorted(rows, covered)])
    median = np.full(positions.size, head)
    spread = np.full(positions.size, head_spread)
    is_late = positions >= window
    median[is_late] = row_median[np.searchsorted(rows, late)]
    spread[is_late] = 1.4826 * np.partition(deviation, rank, axis=1)[:, rank]
    return median, spread


def find_pop_ins(curve: MeasuredCurve, *, surface: Surface | None = None,
                 min_jump_nm: float = 1.0, jump_factor: float = 20.0,
                 noise_factor: float = 10.0, baseline_window: int = 50,
                 min_load_mN: float = 0.0, start: int | None = None,
                 stop: int | None = None) -> tuple[PopIn, ...]:
    """Every displacement burst on the first loading, in order.

    Parameters
    ----------
    curve : MeasuredCurve
        A whole test (its first loading is searched from the surface on) or a loading
        segment.
    surface : Surface, optional
        Where the search starts (default :func:`find_surface`); bursts at loads inside its
        noise band are ignored.
    min_jump_nm : float
        Smallest step that can count as a burst (nm).
    jump_factor : float
        How many local sampling steps (median of the preceding steps) a burst step exceeds.
    noise_factor : float
        How many local noise levels (robust spread of the preceding steps) it exceeds.
    baseline_window : int
        Preceding steps that define the local step and noise.
    min_load_mN : float
        Ignore bursts below this load.
    start, stop : int, optional
        Rows searched (default: the surface to the end of the first loading).

    Returns
    -------
    tuple of PopIn
    """
    for name, value in (("min_jump_nm", min_jump_nm), ("jump_factor", jump_factor),
                        ("noise_factor", noise_factor)):
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be non-negative, got {value!r}")
    if int(baseline_window) < 3:
        raise ValueError(f"baseline_window must be at least 3, got {baseline_window!r}")
    if start is not None:
        begin = int(start)
    else:
        if surface is None:
            surface = find_surface(curve)
        begin = int(surface.index)
    end = int(first_loading_stop(curve) if stop is None else stop)
    depth = curve.depth_nm[begin:end]
    load = curve.load_mN[begin:end]
    if depth.size < MIN_POINTS + 1:
        return ()
    # Bursts count only well out of the noise band (20 noise levels above the baseline).
    floor = float(min_load_mN)
    if surface is not None:
        floor = max(floor, surface.baseline_mN + 20.0 * surface.noise_mN)
    steps = np.diff(depth)
    # A burst step exceeds min_jump_nm: the local statistics only where one does.
    possible = np.flatnonzero((steps > float(min_jump_nm)) & (load[:-1] > floor))
    median, spread = _trailing_stats_at(steps, int(baseline_window), possible)
    threshold = np.full(steps.size, np.inf)
    threshold[possible] = np.maximum.reduce([
        np.full(possible.size, float(min_jump_nm)),
        float(jump_factor) * np.abs(median),
        median + float(noise_factor) * spread,
    ])
    candidates = np.flatnonzero(steps > threshold)
    found = []
    last_end = -1
    for first in candidates:
        if first < last_end:
            continue
        continuation = 0.25 * threshold[first]
        last = first
        while last + 1 < steps.size and steps[last + 1] > continuation:
            last += 1
        jump = float(depth[last + 1] - depth[first])
        after = depth[last + 1: last + 6]
        if jump <= 0 or float(after.min()) - float(depth[first]) < 0.5 * jump:
            continue  # a spike that springs back: noise, not a burst
        found.append(PopIn(
            index=begin + int(first), end_index=begin + int(last) + 1,
            depth_nm=float(depth[first]), load_mN=float(load[first]),
            jump_nm=jump, end_load_mN=float(load[last + 1]),
            threshold_nm=float(threshold[first])))
        last_end = last + 1
    return tuple(found)
