"""Segments (approach, loading, hold, unloading, ...) and load cycles of a measured curve.

A :class:`Segment` is a half-open row range ``start:stop`` of one kind. Segments come
from the file where the instrument wrote them (KLA/Agilent segment markers, Hysitron
header segments) and are detected from the load signal elsewhere; file segments are
checked against the data (see :func:`resolve_segments`).

Detection works on the load against time (or row number): a robust noise estimate,
the contact point where the load leaves its pre-contact level, plateaus where the load
stays within a small band for a while (holds), and turning points of the load with a
hysteresis well above the noise (loading / unloading / reloading).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from .curves import MeasuredCurve

__all__ = [
    "SEGMENT_KINDS",
    "Cycle",
    "Segment",
    "cycles_from_segments",
    "detect_segments",
    "resolve_segments",
]

#: Kinds a :class:`Segment` can have.
SEGMENT_KINDS = ("approach", "loading", "hold", "unloading", "reloading", "drift", "liftoff")
_SOURCES = ("file", "detected")

# Detection works on at most this many (block-averaged) points.
_MAX_WORK_POINTS = 20000
# Fewer pre-contact rows than this are not called an approach.
_MIN_APPROACH_ROWS = 5


@dataclass(frozen=True)
class Segment:
    """One part of a test: rows ``start:stop`` (``stop`` exclusive) of one kind.

    Parameters
    ----------
    kind : str
        One of :data:`SEGMENT_KINDS`.
    start, stop : int
        Row range, ``0 <= start < stop``.
    source : {"file", "detected"}
        Whether the instrument file said so or the data were analysed.
    label : str
        The file's own name for it (e.g. ``"Hold Segment Type"``) or a short description.
    """

    kind: str
    start: int
    stop: int
    source: str = "detected"
    label: str = ""

    def __post_init__(self) -> None:
        if self.kind not in SEGMENT_KINDS:
            raise ValueError(f"segment kind must be one of {SEGMENT_KINDS}, got {self.kind!r}")
        if self.source not in _SOURCES:
            raise ValueError(f"segment source must be 'file' or 'detected', got {self.source!r}")
        start, stop = int(self.start), int(self.stop)
        if not 0 <= start < stop:
            raise ValueError(f"segment rows must satisfy 0 <= start < stop, got {start}:{stop}")
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "stop", stop)

    def __len__(self) -> int:
        return self.stop - self.start

    @property
    def slice(self) -> slice:
        """``slice(start, stop)`` for indexing the curve's arrays."""
        return slice(self.start, self.stop)

    def to_dict(self) -> dict[str, object]:
        """Plain-type dictionary (JSON-ready)."""
        return {
            "kind": self.kind, "start": self.start, "stop": self.stop,
            "source": self.source, "label": self.label,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, object]) -> Segment:
        """Inverse of :meth:`to_dict`."""
        return cls(
            kind=str(data["kind"]), start=int(data["start"]),  # type: ignore[call-overload]
            stop=int(data["stop"]),  # type: ignore[call-overload]
            source=str(data.get("source", "detected")), label=str(data.get("label", "")),
        )


@dataclass(frozen=True)
class Cycle:
    """One load cycle: a loading (or reloading), an optional hold and the unloading after it.

    A final unloading out of a thermal-drift hold is not a cycle.
    """

    index: int
    loading: Segment
    hold: Segment | None
    unloading: Segment

    def to_dict(self) -> dict[str, object]:
        """Plain-type dictionary (JSON-ready)."""
        return {
            "index": self.index,
            "loading": self.loading.to_dict(),
            "hold": None if self.hold is None else self.hold.to_dict(),
            "unloading": self.unloading.to_dict(),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, object]) -> Cycle:
        """Inverse of :meth:`to_dict`."""
        hold = data.get("hold")
        return cls(
            index=int(data["index"]),  # type: ignore[call-overload]
            loading=Segment.from_dict(data["loading"]),  # type: ignore[arg-type]
            hold=None if hold is None else Segment.from_dict(hold),  # type: ignore[arg-type]
            unloading=Segment.from_dict(data["unloading"]),  # type: ignore[arg-type]
        )


def cycles_from_segments(segments: Sequence[Segment]) -> tuple[Cycle, ...]:
    """Group segments into cycles: (re)loading, optional hold(s), unloading.

    Approach, lift-off and drift segments end a pending cycle without closing it.
    """
    cycles: list[Cycle] = []
    loading: Segment | None = None
    hold: Segment | None = None
    for segment in segments:
        if segment.kind in ("loading", "reloading"):
            loading, hold = segment, None
        elif segment.kind == "hold" and loading is not None:
            hold = hold or segment
        elif segment.kind == "unloading" and loading is not None:
            cycles.append(Cycle(len(cycles), loading, hold, segment))
            loading, hold = None, None
        elif segment.kind in ("drift", "approach", "liftoff"):
            loading, hold = None, None
    return tuple(cycles)


# ---------------------------------------------------------------------- detection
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


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Half-open ``(start, stop)`` ranges where `mask` is True."""
    padded = np.concatenate([[False], mask, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2])]


@dataclass(frozen=True)
class _Contact:
    liftoff_stop: int  # 0 when there is no lift-off
    contact: int  # first row of the loading
    noise: float
    floor: float


def _find_contact(load: np.ndarray, depth: np.ndarray) -> _Contact:
    """Rows before contact: a lift-off (load falling from a preload) and an approach."""
    n = load.size
    peak = int(np.argmax(load))
    sigma = _robust_sigma(load)
    pre = load[: peak + 1]
    floor = float(np.min(_smooth(pre, 5))) if pre.size > 1 else float(load[0])
    span = float(load[peak]) - floor
    threshold = floor + max(5.0 * sigma, 0.005 * span)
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
    level = floor + max(2.0 * sigma, 0.001 * span)
    candidates = np.flatnonzero(pre[: rising_from + 1] <= level)
    contact = int(candidates[-1]) if candidates.size else rising_from
    contact = max(contact, liftoff_stop)
    approach = load[liftoff_stop:contact]
    if approach.size >= _MIN_APPROACH_ROWS:
        # A true approach is flat: no trend beyond the noise. Otherwise the test began
        # already in contact (the load rises from the first row).
        rows = np.arange(approach.size)
        slope = np.polyfit(rows, approach, 1)[0]
        if abs(slope) * approach.size > max(4.0 * sigma, 0.002 * span) and liftoff_stop == 0:
            contact = 0
    elif liftoff_stop == 0:
        contact = 0
    return _Contact(liftoff_stop, min(contact, n - 1), sigma, floor)


def _turning_points(values: np.ndarray, hysteresis: float) -> list[int]:
    """Indices of alternating maxima/minima (starting upwards), then the last index.

    An extreme is confirmed once the signal has moved back by `hysteresis` from it.
    """
    points: list[int] = []
    direction = 1
    extreme = 0
    for index in range(1, values.size):
        value = values[index]
        if direction > 0:
            if value > values[extreme]:
                extreme = index
            elif values[extreme] - value >= hysteresis:
                points.append(extreme)
                direction, extreme = -1, index
        else:
            if value < values[extreme]:
                extreme = index
            elif value - values[extreme] >= hysteresis:
                points.append(extreme)
                direction, extreme = 1, index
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


def _detect_after_contact(load: np.ndarray, contact: int, sigma: float) -> list[Segment]:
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
    labels = np.empty(work.size, dtype=object)
    seen_loading = False
    for kind, a, b in pieces:
        if kind == "up":
            labels[a: b + 1] = "reloading" if seen_loading else "loading"
            seen_loading = True
        else:
            labels[a + 1: b + 1] = "unloading"
    if labels[0] is None:
        labels[0] = "loading"
    # Holds: the load stays within a small band for a while, above the contact level.
    min_points = max(5, int(0.01 * work.size))
    band = max(6.0 * noise, 0.004 * span)
    peak_index = int(np.argmax(work))
    for a, b in _plateaus(work, band, min_points):
        level = float(np.median(work[a:b]))
        if level < 0.02 * span + float(work.min()):
            if a > peak_index and b >= work.size - 1:
                labels[a:b] = "drift"  # a hold near zero load at the very end
            continue
        after_peak = a > peak_index and level < 0.5 * peak
        labels[a:b] = "drift" if after_peak else "hold"
    # Collapse to segments in full-resolution rows.
    segments: list[Segment] = []
    start = 0
    for index in range(1, work.size + 1):
        if index == work.size or labels[index] != labels[start]:
            kind = labels[start] or "loading"
            row_start = contact + start * factor
            row_stop = n if index == work.size else contact + index * factor
            if row_stop > row_start:
                if segments and segments[-1].kind == kind:
                    previous = segments.pop()
                    row_start = previous.start
                segments.append(Segment(kind, row_start, row_stop))
            start = index
    return segments


def _relabel_reloading(segments: list[Segment]) -> list[Segment]:
    """The first (re)loading after contact is "loading"; later ones "reloading"."""
    out: list[Segment] = []
    seen = False
    for segment in segments:
        kind = segment.kind
        if kind in ("loading", "reloading"):
            kind = "reloading" if seen else "loading"
            seen = True
        if kind != segment.kind:
            segment = Segment(kind, segment.start, segment.stop, segment.source, segment.label)
        out.append(segment)
    return out


def _time_or_rows(curve: MeasuredCurve) -> np.ndarray:
    return curve.time_s if curve.time_s is not None else np.arange(len(curve), dtype=float)


def detect_segments(curve: MeasuredCurve) -> tuple[Segment, ...]:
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
    segments.extend(_detect_after_contact(load, found.contact, found.noise))
    return tuple(_relabel_reloading(segments))


# ---------------------------------------------------------------------- file segments
def _fill(
    file_segments: Sequence[Segment], detected: Sequence[Segment], n: int
) -> list[Segment]:
    """File segments where given, detected ones clipped into the gaps between them."""
    ordered = sorted(file_segments, key=lambda s: s.start)
    covered = np.zeros(n, dtype=bool)
    for segment in ordered:
        covered[segment.start: segment.stop] = True
    pieces: list[Segment] = []
    for segment in detected:
        for a, b in _runs(~covered[segment.start: segment.stop]):
            pieces.append(Segment(segment.kind, segment.start + a, segment.start + b,
                                  segment.source, segment.label))
    # A detected boundary a few rows off a file boundary leaves a sliver: it joins the
    # detected piece after it (or before it, at the end).
    sliver = max(3, n // 200)
    pieces.sort(key=lambda s: s.start)
    kept: list[Segment] = []
    for index, piece in enumerate(pieces):
        if len(piece) < sliver:
            following = pieces[index + 1] if index + 1 < len(pieces) else None
            if following is not None and following.start == piece.stop:
                pieces[index + 1] = Segment(following.kind, piece.start, following.stop,
                                            following.source, following.label)
                continue
            if kept and kept[-1].stop == piece.start:
                previous = kept.pop()
                kept.append(Segment(previous.kind, previous.start, piece.stop,
                                    previous.source, previous.label))
                continue
        kept.append(piece)
    # Rows before the file's first loading are pre-contact, whatever detection said.
    first_loading = next((s.start for s in ordered if s.kind == "loading"), None)
    if first_loading is not None:
        kept = [
            Segment("approach", s.start, s.stop, s.source, "before the file's loading start")
            if s.stop <= first_loading and s.kind in ("loading", "reloading", "hold") else s
            for s in kept
        ]
    return sorted([*ordered, *kept], key=lambda s: s.start)


def _split_tail_holds(segments: Sequence[Segment], detected: Sequence[Segment]) -> list[Segment]:
    """A file (re)loading that ends in a detected hold is split into loading + hold."""
    out: list[Segment] = []
    holds = [s for s in detected if s.kind == "hold"]
    for segment in segments:
        if segment.kind in ("loading", "reloading") and segment.source == "file":
            inside = [h for h in holds if segment.start < h.start < segment.stop
                      and h.stop >= segment.stop - max(2, len(segment) // 50)
                      and segment.stop - h.start >= max(5, len(segment) // 20)]
            if inside:
                cut = inside[0].start
                out.append(Segment(segment.kind, segment.start, cut, "file", segment.label))
                out.append(Segment("hold", cut, segment.stop, "detected", "hold at peak load"))
                continue
        out.append(segment)
    return out


def resolve_segments(
    curve: MeasuredCurve, file_segments: Sequence[Segment] = ()
) -> tuple[tuple[Segment, ...], tuple[str, ...]]:
    """The segments of `curve`: the file's, checked against the data, else detected ones.

    A file segment that contradicts the data is overridden and reported: a loading
    that begins well before the contact found in the load (a surface marker in the
    approach) starts at the contact instead, the rows before it become an approach.

    Returns
    -------
    segments : tuple of Segment
    notes : tuple of str
        One line per override.
    """
    detected = detect_segments(curve)
    if not file_segments:
        return detected, ()
    n = len(curve)
    notes: list[str] = []
    contact = next((s.start for s in detected if s.kind in ("loading", "reloading")), 0)
    segments: list[Segment] = []
    loading_seen = False
    for segment in sorted(file_segments, key=lambda s: s.start):
        if segment.stop > n:
            segment = Segment(segment.kind, segment.start, n, segment.source, segment.label)
        if segment.kind == "loading" and not loading_seen:
            loading_seen = True
            gap = contact - segment.start
            if gap > 0 and segment.start < contact < segment.stop:
                depth_gap = float(curve.depth_nm[contact] - curve.depth_nm[segment.start])
                load_gap = float(curve.load_mN[contact] - curve.load_mN[segment.start])
                if depth_gap > 1.0 and gap >= 3:
                    notes.append(
                        f"{curve.source or curve.name}: the file's loading start "
                        f"({segment.label or 'marker'}, row {segment.start}) lies "
                        f"{depth_gap:.3g} nm before the contact found in the load (row "
                        f"{contact}, load rise {load_gap:.3g} mN); using the contact"
                    )
                    segments.append(Segment("approach", segment.start, contact, "detected",
                                            "approach before contact"))
                    segment = Segment("loading", contact, segment.stop, "file", segment.label)
        segments.append(segment)
    merged = _split_tail_holds(_fill(segments, detected, n), detected)
    return tuple(_relabel_reloading(merged)), tuple(notes)
