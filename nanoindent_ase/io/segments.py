"""Segments (approach, loading, hold, unloading, ...) and load cycles of a measured curve.

A :class:`Segment` is a half-open row range ``start:stop`` of one kind. Segments come
from the file where the instrument wrote them (KLA/Agilent segment markers, Hysitron
header segments) and are detected from the load signal elsewhere; file segments are
checked against the data (see :func:`resolve_segments`).

Detection from the data lives in :mod:`nanoindent_ase.io.detection`.
"""

from __future__ import annotations

import re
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
    "segments_from_labels",
]

#: Kinds a :class:`Segment` can have.
SEGMENT_KINDS = ("approach", "loading", "hold", "unloading", "reloading", "drift", "liftoff")
_SOURCES = ("file", "detected")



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


# ---------------------------------------------------------------------- helpers
def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Half-open ``(start, stop)`` ranges where `mask` is True."""
    padded = np.concatenate([[False], mask, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2])]


def _relabel_reloading(segments: list[Segment]) -> list[Segment]:
    """A (re)loading after an unloading is "reloading"; before any unloading "loading"."""
    out: list[Segment] = []
    unloaded = False
    for segment in segments:
        kind = segment.kind
        if kind in ("loading", "reloading"):
            kind = "reloading" if unloaded else "loading"
        elif kind == "unloading":
            unloaded = True
        if kind != segment.kind:
            segment = Segment(kind, segment.start, segment.stop, segment.source, segment.label)
        out.append(segment)
    return out


def detect_segments(curve: MeasuredCurve) -> tuple[Segment, ...]:
    """Segments of `curve` detected from its load and depth alone (``source="detected"``).

    See :mod:`nanoindent_ase.io.detection` for the method.

    Returns
    -------
    tuple of Segment
        Contiguous, covering every row from the first to the last.
    """
    from .detection import detect_from_data

    return tuple(_relabel_reloading(list(detect_from_data(curve))))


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
    """A file segment whose tail the data show to be another kind is split in two.

    A file (re)loading that ends in a detected hold becomes loading + hold; a file hold
    or thermal-drift hold that ends in a detected unloading (Agilent labels the drift
    hold but not the final unloading after it) becomes hold + unloading.
    """
    out: list[Segment] = []
    holds = [s for s in detected if s.kind == "hold"]
    unloadings = [s for s in detected if s.kind == "unloading"]
    for segment in segments:
        if segment.kind in ("hold", "drift") and segment.source == "file":
            tails = [u for u in unloadings if segment.start < u.start < segment.stop
                     and u.stop >= segment.stop and segment.stop - u.start >= 3
                     and u.start - segment.start >= 3
                     and segment.stop - u.start >= 0.5 * len(u)]  # not the next one's
            if tails:
                cut = tails[0].start
                out.append(Segment(segment.kind, segment.start, cut, "file", segment.label))
                out.append(Segment("unloading", cut, segment.stop, "detected",
                                   f"unloading after the file's {segment.label or segment.kind}"))
                continue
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


def _label_kind(label: str) -> str | None:
    key = " ".join(re.sub(r"[^0-9a-z]+", " ", label.lower()).split())
    if "index" in key or "marker" in key and "cycle" not in key and "surface" not in key \
            and "unload" not in key:
        return None  # KLA point markers ("End Of Loading Index") are not segment starts
    if key == "end":
        return "end"
    if "drift" in key:
        return "drift"
    if "unload" in key:
        return "unloading"
    if "hold" in key:
        return "hold"
    if "load" in key or "cycle begin" in key or key.startswith("surface"):
        return "loading"
    return None


def segments_from_labels(rows: Sequence[tuple[int, str]], count: int) -> list[Segment]:
    """Segments from Agilent segment labels: each label starts a segment up to the next.

    `rows` are ``(row position in the curve, label)``; unknown labels (and KLA markers
    such as ``Surface Index``, handled from the markers) are skipped; ``END`` ends the
    last segment.
    """
    starts = [(position, _label_kind(label), label) for position, label in rows]
    starts = [item for item in starts if item[1] is not None]
    out: list[Segment] = []
    for index, (position, kind, label) in enumerate(starts):
        stop = starts[index + 1][0] if index + 1 < len(starts) else count
        if kind == "end" or stop <= position or position >= count:
            continue
        out.append(Segment(kind, position, min(stop, count), "file", label))  # type: ignore[arg-type]
    return out
