"""Segments detected from the load signal of a curve (no file information).

A robust noise estimate (second differences, MAD); the contact where the load leaves
its pre-contact level for good, with an approach only where the load stays flat next
to the contact response after it, and a lift-off where the test starts under a preload
that falls to that level; after contact, turning points of the (block-averaged,
smoothed) load with a hysteresis well above the noise give loading / unloading /
reloading, and plateaus where the load stays within a small band give holds (a
plateau late and below half the peak: the thermal-drift hold).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .segments import Segment, _runs

if TYPE_CHECKING:  # pragma: no cover
    from .curves import MeasuredCurve

__all__ = ["detect_from_data"]

# Detection works on at most this many (block-averaged) points.
_MAX_WORK_POINTS = 20000
# Fewer pre-contact rows than this are not called an approach.
_MIN_APPROACH_ROWS = 5
# Load rise (fraction of the peak) that is contact even when the noise is tinier.
_REL_THRESHOLD = 1e-3
# A fall of the load over fewer (work) points than this is a transient, not an unloading.
_MIN_UNLOADING_POINTS = 4
# A hold changes its load at most this fraction as fast as the ramps beside it.
_HOLD_RATE_FRACTION = 0.2
# Segment kinds found after contact, by label code (0: not labelled yet).
_KINDS = ("", "loading", "reloading", "unloading", "hold", "drift")
_CODE = {kind: code for code, kind in enumerate(_KINDS) if kind}


@dataclass(frozen=True)
class _Contact:
    liftoff_stop: int  # 0 when there is no lift-off
    contact: int  # first row of the loading
    noise: float
    floor: float


def _robust_sigma(values: np.ndarray) -> float:
    """Point-to-point noise of a signal from its second differences (MAD).

    Second differences of a ramp or a smooth curve are nearly zero, so only the noise
    (and the rare step) remains; the MAD ignores the steps.
    """
    if values.size < 4:
        return 0.0
    second = np.diff(values, 2)
    mad = np.median(np.abs(second - np.median(second)))
    return float(1.4826 * mad / np.sqrt(6.0))


def _block_means(values: np.ndarray, factor: int) -> np.ndarray:
    if factor == 1:
        return values
    usable = values.size // factor * factor
    head = values[:usable].reshape(-1, factor).mean(axis=1)
    if usable < values.size:
        head = np.append(head, values[usable:].mean())
    return head


def _smooth(values: np.ndarray, width: int) -> np.ndarray:
    """Running mean over `width` points (odd), edges padded with the edge values."""
    if width <= 1 or values.size < width:
        return values.copy()
    half = width // 2
    padded = np.concatenate([np.full(half, values[0]), values, np.full(half, values[-1])])
    kernel = np.ones(width) / width
    return np.convolve(padded, kernel, mode="valid")


def _flat_before(load: np.ndarray, depth: np.ndarray, contact: int) -> bool:
    """Whether rows ``0:contact`` are flat next to the contact response after them.

    The rise of the load over the candidate approach is compared with the rise over
    the same depth (or, if the depth does not advance, the same number of rows) after
    the contact: an approach rises by noise only, a convex loading curve that started
    in contact rises by a third or more of what follows.
    """
    start_level = float(np.median(load[: max(3, contact // 5)]))
    rise = float(load[contact]) - start_level
    span_nm = float(depth[contact] - depth[0])
    if span_nm > 0:
        after = int(np.searchsorted(np.maximum.accumulate(depth[contact:]),
                                    depth[contact] + span_nm))
    else:
        after = contact
    after = min(contact + max(after, contact), load.size - 1)
    response = float(np.max(load[contact: after + 1])) - float(load[contact])
    return rise <= 0.1 * response


def _find_contact(load: np.ndarray, depth: np.ndarray) -> _Contact:
    """Rows before contact: a lift-off (load falling from a preload) and an approach."""
    n = load.size
    peak = int(np.argmax(load))
    sigma = _robust_sigma(load)
    pre = load[: peak + 1]
    floor = float(np.min(_smooth(pre, 5))) if pre.size > 1 else float(load[0])
    span = float(load[peak]) - floor
    threshold = floor + max(5.0 * sigma, _REL_THRESHOLD * span)
    below = np.flatnonzero(pre <= threshold)
    liftoff_stop = 0
    if below.size == 0:
        return _Contact(0, 0, sigma, floor)
    # A lift-off: the test starts under a preload well above the floor, then drops to it.
    if load[0] > floor + max(10.0 * sigma, 0.005 * span) and below[0] > 0:
        first_low = int(below[0])
        # The tip is furthest from the surface where the depth is smallest before contact.
        last_low = int(below[-1])
        liftoff_stop = first_low + int(np.argmin(depth[first_low: last_low + 1]))
        liftoff_stop = max(liftoff_stop, first_low)
    # Contact: the last pre-contact-level row before the sustained rise to the peak.
    rising_from = int(below[-1])
    level = floor + max(2.0 * sigma, 0.2 * _REL_THRESHOLD * span)
    candidates = np.flatnonzero(pre[: rising_from + 1] <= level)
    contact = int(candidates[-1]) if candidates.size else rising_from
    contact = max(contact, liftoff_stop)
    if contact - liftoff_stop < _MIN_APPROACH_ROWS:
        contact = liftoff_stop
    elif liftoff_stop == 0 and not _flat_before(load, depth, contact):
        contact = 0  # the load rises from the first row: the test began in contact
    return _Contact(liftoff_stop, min(contact, n - 1), sigma, floor)


def _first_turn(values: np.ndarray, start: int, hysteresis: float, upwards: bool):
    """``(extreme, confirm)`` of the phase that begins at `start`, or None if unconfirmed.

    Upwards, the extreme is the (first) maximum from `start` on, confirmed at the first
    index where the signal has fallen `hysteresis` below the maximum so far; downwards
    the same with minima. The search window doubles until the turn is found, so a phase
    costs time in proportion to its own length.
    """
    window = 1024
    while True:
        part = values[start: start + window]
        if upwards:
            moved = np.maximum.accumulate(part) - part
        else:
            moved = part - np.minimum.accumulate(part)
        confirmed = np.flatnonzero(moved >= hysteresis)
        if confirmed.size:
            confirm = int(confirmed[0])
            head = part[:confirm]
            extreme = int(np.argmax(head) if upwards else np.argmin(head))
            return start + extreme, start + confirm
        if start + window >= values.size:
            return None
        window *= 2


def _turning_points(values: np.ndarray, hysteresis: float) -> list[int]:
    """Indices of alternating maxima/minima (starting upwards), then the last index.

    An extreme is confirmed once the signal has moved back by `hysteresis` from it; the
    next phase starts at the confirming index.
    """
    points: list[int] = []
    start, upwards = 0, True
    while start < values.size - 1:
        turn = _first_turn(values, start, hysteresis, upwards)
        if turn is None:
            break
        extreme, start = turn
        points.append(extreme)
        upwards = not upwards
    points.append(values.size - 1)
    return points


def _plateaus(values: np.ndarray, band: float, min_points: int) -> list[tuple[int, int]]:
    """Stretches of at least `min_points` where `values` stay within `band` of each other."""
    if values.size < min_points or min_points < 2:
        return []
    windows = np.lib.stride_tricks.sliding_window_view(values, min_points)
    flat = (windows.max(axis=1) - windows.min(axis=1)) <= band
    covered = np.zeros(values.size, dtype=bool)
    for start, stop in _runs(flat):
        covered[start: stop - 1 + min_points] = True
    return _runs(covered)


def _is_unloading(depth: np.ndarray, depth_noise: float, rise_points: int) -> bool:
    """Whether a fall of the load over these (work) points is an unloading.

    An unloading is sustained (more than :data:`_MIN_UNLOADING_POINTS` points, or half
    the `rise_points` of the rise before it on a very short curve) and the depth
    recovers with the load: it ends below its start by more than the noise and by more
    than the tip ever sank below its start on the way. At a burst (pop-in) the load
    drops for a moment while the tip sinks in; a displacement controller may pull it
    back afterwards, but not by more than it sank.
    """
    if depth.size <= min(_MIN_UNLOADING_POINTS, max(rise_points // 2, 1)):
        return False
    recovered = float(depth[0] - depth[-1])
    sank = float(np.max(depth) - depth[0])
    return recovered > max(depth_noise, sank)


def _ramp_pauses(work: np.ndarray, a: int, b: int, width: int) -> bool:
    """Whether the load over ``a:b`` changes much more slowly than on the ramps beside it.

    A hold is a pause between ramps: its net rate of change is below
    :data:`_HOLD_RATE_FRACTION` of the faster neighbouring ramp's. A slow part of one
    ramp (the foot of a Hertz curve) changes about as fast as the ramp next to it.
    """
    def rate(start: int, stop: int) -> float:
        start, stop = max(start, 0), min(stop, work.size)
        if stop - start < 2:
            return 0.0
        return abs(float(work[stop - 1] - work[start])) / (stop - 1 - start)

    inner = rate(a + width // 2, b - width // 2)
    beside = max(rate(a - width, a + 1), rate(b - 1, b + width))
    return inner <= _HOLD_RATE_FRACTION * beside


def _detect_after_contact(load: np.ndarray, depth: np.ndarray, contact: int,
                          sigma: float) -> list[Segment]:
    """Loading / hold / unloading / reloading / drift segments from the contact on."""
    n = load.size
    factor = max(1, -(-(n - contact) // _MAX_WORK_POINTS))
    work = _smooth(_block_means(load[contact:], factor), 5)
    if work.size < 3:
        return [Segment("loading", contact, n)]
    noise = sigma / np.sqrt(factor * 5.0)
    peak = float(work.max())
    span = peak - float(work.min())
    if span <= 0:
        return [Segment("loading", contact, n)]
    hysteresis = max(8.0 * noise, 0.02 * span)
    turns = _turning_points(work, hysteresis)
    # Monotone pieces between turning points: up = (re)loading, down = unloading.
    pieces: list[tuple[str, int, int]] = []
    begin = 0
    for turn in turns:
        if turn <= begin:
            continue
        kind = "up" if work[turn] >= work[begin] else "down"
        pieces.append((kind, begin, turn))
        begin = turn
    if begin < work.size - 1:
        pieces.append(("down" if work[-1] < work[begin] else "up", begin, work.size - 1))
    work_depth = _block_means(depth[contact:], factor)
    depth_noise = 3.0 * _robust_sigma(work_depth)
    # One kind code per work point (index into _KINDS; 0, unset, counts as loading).
    labels = np.zeros(work.size, dtype=np.int8)
    unloaded = False
    rise_points = 0
    for kind, a, b in pieces:
        if kind == "up":
            labels[a: b + 1] = _CODE["reloading" if unloaded else "loading"]
            rise_points = b - a + 1
        elif _is_unloading(work_depth[a: b + 1], depth_noise, rise_points):
            labels[a + 1: b + 1] = _CODE["unloading"]
            unloaded = True
        else:
            # A transient drop at a burst (pop-in): part of the loading.
            labels[a + 1: b + 1] = labels[a] or _CODE["loading"]
    # Holds: the load stays within a small band for a while, above the contact level.
    min_points = max(5, int(0.01 * work.size))
    band = max(6.0 * noise, 0.004 * span)
    peak_index = int(np.argmax(work))
    turn_rows = np.array(turns)
    for a, b in _plateaus(work, band, min_points):
        at_turn = bool(np.any((turn_rows >= a - min_points) & (turn_rows <= b + min_points)))
        if b - a < (2 if at_turn else 3) * min_points:
            continue  # a sharp turn or a short pause in a ramp is not a hold
        if not _ramp_pauses(work, a, b, min_points):
            continue  # a slow stretch of a ramp (e.g. the foot of a Hertz curve)
        level = float(np.median(work[a:b]))
        if level < 0.02 * span + float(work.min()):
            if a > peak_index and b >= work.size - 1:
                labels[a:b] = _CODE["drift"]  # a hold near zero load at the very end
            continue
        after_peak = a > peak_index and level < 0.5 * peak
        labels[a:b] = _CODE["drift" if after_peak else "hold"]
    # Collapse runs of one kind to segments in full-resolution rows.
    labels[labels == 0] = _CODE["loading"]
    bounds = [0, *(np.flatnonzero(np.diff(labels)) + 1).tolist(), work.size]
    return [
        Segment(_KINDS[labels[first]], contact + first * factor,
                n if stop == work.size else contact + stop * factor)
        for first, stop in zip(bounds, bounds[1:])
    ]


def _time_or_rows(curve: MeasuredCurve) -> np.ndarray:
    return curve.time_s if curve.time_s is not None else np.arange(len(curve), dtype=float)


def detect_from_data(curve: MeasuredCurve) -> tuple[Segment, ...]:
    """Segments of `curve` detected from its load and depth alone (``source="detected"``).

    Parameters
    ----------
    curve : MeasuredCurve
        A whole test.

    Returns
    -------
    tuple of Segment
        Contiguous, covering every row from the first to the last.
    """
    load = np.asarray(curve.load_mN, dtype=float)
    depth = np.asarray(curve.depth_nm, dtype=float)
    found = _find_contact(load, depth)
    segments: list[Segment] = []
    if found.liftoff_stop > 0:
        segments.append(Segment("liftoff", 0, found.liftoff_stop))
    if found.contact > found.liftoff_stop:
        segments.append(Segment("approach", found.liftoff_stop, found.contact))
    segments.extend(_detect_after_contact(load, depth, found.contact, found.noise))
    return tuple(segments)
