"""The measured load-depth curve shared by the readers and the preparation steps.

Units are fixed at the boundary of the package: depth in nm, load in mN, time in s.
Readers convert whatever the instrument wrote into these units, so nothing downstream
has to carry unit information around.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import InitVar, dataclass, field

import numpy as np

from .info import InstrumentInfo
from .segments import Cycle, Segment, cycles_from_segments, resolve_segments

__all__ = ["MIN_POINTS", "CurveReadError", "MeasuredCurve"]

#: Fewer points than this cannot describe a loading curve (and usually mean a parse went wrong).
MIN_POINTS = 3

# Marker names as written by KLA/Keysight exports; matched case-insensitively.
_SURFACE_MARKERS = ("surface index",)
_END_OF_LOADING_MARKERS = ("end of loading index", "end of loading")
_END_OF_HOLD_MARKERS = ("end of hold at load index", "end of hold index")


class CurveReadError(ValueError):
    """A file could not be turned into curves; the message names the file and the place."""


def _as_readonly_float_array(values, label: str) -> np.ndarray:
    try:
        array = np.array(values, dtype=float, copy=True)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{label} must be numeric: {exc}") from None
    if array.ndim != 1:
        raise ValueError(f"{label} must be one-dimensional, got shape {array.shape}")
    array.setflags(write=False)
    return array


def _readonly_channel(values, label: str, size: int) -> np.ndarray:
    array = np.array(values, copy=True)
    if array.dtype.kind not in "biufUSO":
        raise ValueError(f"channel {label} must hold numbers or labels, got dtype {array.dtype}")
    if array.shape != (size,):
        raise ValueError(f"channel {label} must have one value per point ({size}), got shape "
                         f"{array.shape}")
    array.setflags(write=False)
    return array


def _marker_segments(curve: MeasuredCurve) -> list[Segment]:
    """KLA-style markers as file segments: surface..end of loading, then the hold."""
    start = curve.marker(*_SURFACE_MARKERS)
    end = curve.marker(*_END_OF_LOADING_MARKERS)
    if end is None or (start is not None and end <= start):
        return []
    start = 0 if start is None else start
    segments = [Segment("loading", start, end + 1, "file", "Surface Index..End Of Loading Index")]
    hold_end = curve.marker(*_END_OF_HOLD_MARKERS)
    if hold_end is not None and hold_end > end + 1:
        segments.append(Segment("hold", end + 1, hold_end + 1, "file",
                                "End Of Loading Index..End Of Hold At Load Index"))
    return segments


@dataclass(frozen=True, eq=False)
class MeasuredCurve:
    """One indentation curve in package units.

    Parameters
    ----------
    depth_nm, load_mN : array_like
        Indenter displacement into the surface (nm) and load on the sample (mN), equal
        length, finite, at least :data:`MIN_POINTS` points. Stored as read-only copies.
    time_s : array_like, optional
        Time of each point (s), same length.
    markers : dict of str to int, optional
        Named row indices into the arrays, e.g. ``{"Surface Index": 0,
        "End Of Loading Index": 2845}`` as flagged by the instrument.
    metadata : dict, optional
        Free-form facts from the file (instrument inputs, preload, drift rate, notes).
    source : str
        Where the curve came from, e.g. ``"Tungsten_TipRadius.xlsx#Test 3"``.
    name : str
        Short label, e.g. ``"Test 3"``.
    segments : tuple of Segment, optional
        Approach, loading, holds, unloadings... covering the rows. When not given they
        are resolved on construction: from `file_segments` and the KLA markers where
        present (checked against the data), detected from the load otherwise. Given
        segments that do not fit the arrays are resolved again.
    info : InstrumentInfo
        Typed facts from the file (area function, Poisson ratio, frame stiffness,
        drift flag, the instrument's own E and H).
    channels : dict of str to array
        Further per-point columns, e.g. ``"harmonic_stiffness_mN_per_nm"``,
        ``"modulus_GPa"``, ``"hardness_GPa"``, ``"segment"`` (labels). Read-only copies.
    notes : tuple of str
        What the reader or the segment check had to report (e.g. a surface marker
        overridden because it contradicts the data).
    file_segments : sequence of Segment, init only
        Segments the file states (``source="file"``), to check and complete.

    Raises
    ------
    ValueError
        If the arrays differ in length, contain NaN/inf, are too short, or a marker
        points outside the arrays.
    """

    depth_nm: np.ndarray
    load_mN: np.ndarray
    time_s: np.ndarray | None = None
    markers: Mapping[str, int] = field(default_factory=dict)
    metadata: Mapping[str, object] = field(default_factory=dict)
    source: str = ""
    name: str = ""
    segments: tuple[Segment, ...] | None = None
    info: InstrumentInfo = field(default_factory=InstrumentInfo)
    channels: Mapping[str, np.ndarray] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    file_segments: InitVar[Sequence[Segment]] = ()

    def __post_init__(self, file_segments: Sequence[Segment] = ()) -> None:
        where = f" ({self.source})" if self.source else ""
        depth = _as_readonly_float_array(self.depth_nm, "depth_nm" + where)
        load = _as_readonly_float_array(self.load_mN, "load_mN" + where)
        if depth.shape != load.shape:
            raise ValueError(
                f"depth_nm and load_mN must have the same length{where}: "
                f"{depth.size} != {load.size}"
            )
        if depth.size < MIN_POINTS:
            raise ValueError(
                f"a curve needs at least {MIN_POINTS} points{where}, got {depth.size}"
            )
        for label, array in (("depth_nm", depth), ("load_mN", load)):
            if not np.all(np.isfinite(array)):
                first_bad = int(np.flatnonzero(~np.isfinite(array))[0])
                raise ValueError(f"{label} has a non-finite value at index {first_bad}{where}")
        time = None
        if self.time_s is not None:
            time = _as_readonly_float_array(self.time_s, "time_s" + where)
            if time.shape != depth.shape:
                raise ValueError(
                    f"time_s must have the same length as depth_nm{where}: "
                    f"{time.size} != {depth.size}"
                )
            if not np.all(np.isfinite(time)):
                raise ValueError(f"time_s has a non-finite value{where}")
        markers = {str(key): int(value) for key, value in dict(self.markers).items()}
        for key, index in markers.items():
            if not 0 <= index < depth.size:
                raise ValueError(
                    f"marker {key!r} points at row {index}, outside 0..{depth.size - 1}{where}"
                )
        # Frozen dataclass: bypass __setattr__ once, to store the validated copies.
        object.__setattr__(self, "depth_nm", depth)
        object.__setattr__(self, "load_mN", load)
        object.__setattr__(self, "time_s", time)
        object.__setattr__(self, "markers", markers)
        object.__setattr__(self, "metadata", dict(self.metadata))
        if not isinstance(self.info, InstrumentInfo):
            raise ValueError(f"info must be an InstrumentInfo{where}, got {type(self.info)}")
        channels = {
            str(key): _readonly_channel(value, f"{key!r}{where}", depth.size)
            for key, value in dict(self.channels).items()
        }
        object.__setattr__(self, "channels", channels)
        object.__setattr__(self, "notes", tuple(str(note) for note in self.notes))
        segments = None if self.segments is None else tuple(self.segments)
        if segments is not None and not all(
            isinstance(s, Segment) and s.stop <= depth.size for s in segments
        ):
            segments = None  # e.g. arrays replaced by shorter ones: resolve again
        if segments is None:
            given = [*file_segments, *(() if file_segments else _marker_segments(self))]
            segments, notes = resolve_segments(self, given)
            object.__setattr__(self, "notes", self.notes + notes)
        object.__setattr__(self, "segments", segments)

    def __len__(self) -> int:
        return int(self.depth_nm.size)

    def __repr__(self) -> str:
        return (
            f"MeasuredCurve(name={self.name!r}, points={len(self)}, "
            f"max_depth_nm={self.depth_nm.max():.4g}, max_load_mN={self.load_mN.max():.4g}, "
            f"source={self.source!r})"
        )

    # ------------------------------------------------------------------ helpers
    def marker(self, *candidates: str) -> int | None:
        """Row index of the first marker whose name matches one of `candidates`.

        Matching ignores case and surrounding spaces. Returns None if none is present.
        """
        normalised = {key.strip().lower(): index for key, index in self.markers.items()}
        for candidate in candidates:
            index = normalised.get(candidate.strip().lower())
            if index is not None:
                return index
        return None

    @property
    def cycles(self) -> tuple[Cycle, ...]:
        """Load cycles (loading, optional hold, unloading) from :attr:`segments`."""
        return cycles_from_segments(self.segments or ())

    def segments_of(self, kind: str) -> tuple[Segment, ...]:
        """The segments of one kind ("loading", "hold", ...), in order."""
        return tuple(s for s in self.segments or () if s.kind == kind)

    def take(self, start: int, stop: int, *, note: str | None = None) -> MeasuredCurve:
        """Rows ``start:stop`` as a new curve, markers, segments and channels re-indexed."""
        start, stop, _ = slice(start, stop).indices(len(self))
        markers = {
            key: index - start for key, index in self.markers.items() if start <= index < stop
        }
        segments = tuple(
            Segment(s.kind, max(s.start, start) - start, min(s.stop, stop) - start,
                    s.source, s.label)
            for s in self.segments or ()
            if s.start < stop and s.stop > start
        )
        metadata = dict(self.metadata)
        if note:
            history = metadata.get("history", [])
            metadata["history"] = [*(history if isinstance(history, list) else []), note]
        return dataclasses.replace(
            self,
            depth_nm=self.depth_nm[start:stop],
            load_mN=self.load_mN[start:stop],
            time_s=None if self.time_s is None else self.time_s[start:stop],
            markers=markers,
            metadata=metadata,
            segments=segments or None,
            channels={key: value[start:stop] for key, value in self.channels.items()},
        )

    # ------------------------------------------------------------------ public API
    def loading_segment(self) -> MeasuredCurve:
        """The first loading segment, from the contact to the end of loading.

        Taken from :attr:`segments` (the file's surface / end-of-loading markers where
        they agree with the data, else detected), so an approach before contact and
        later unload-reload cycles are left out.
        """
        loading = next((s for s in self.segments or () if s.kind == "loading"), None)
        if loading is None:
            peak = int(np.argmax(self.load_mN))
            loading = Segment("loading", 0, peak + 1)
        start, end = loading.start, loading.stop - 1
        return self.take(start, end + 1, note=f"loading segment rows {start}..{end}")

    def shifted(self, h0_nm: float) -> MeasuredCurve:
        """The curve with depth measured from `h0_nm` (``depth - h0_nm``).

        The accumulated offset is kept in ``metadata["depth_offset_nm"]``.
        """
        h0_nm = float(h0_nm)
        if not np.isfinite(h0_nm):
            raise ValueError(f"h0_nm must be finite, got {h0_nm}")
        metadata = dict(self.metadata)
        offset = metadata.get("depth_offset_nm", 0.0)
        metadata["depth_offset_nm"] = float(offset) + h0_nm  # type: ignore[arg-type]
        return dataclasses.replace(self, depth_nm=self.depth_nm - h0_nm, metadata=metadata)

    def window(
        self, max_depth_nm: float | None = None, max_load_mN: float | None = None
    ) -> MeasuredCurve:
        """The leading part of the curve up to the first point beyond either limit.

        A prefix rather than a mask, so points on the unloading branch that happen to
        fall below the limits again are not picked up.
        """
        within = np.ones(len(self), dtype=bool)
        if max_depth_nm is not None:
            within &= self.depth_nm <= max_depth_nm
        if max_load_mN is not None:
            within &= self.load_mN <= max_load_mN
        outside = np.flatnonzero(~within)
        stop = int(outside[0]) if outside.size else len(self)
        if stop < MIN_POINTS:
            raise ValueError(
                f"window(max_depth_nm={max_depth_nm}, max_load_mN={max_load_mN}) keeps only "
                f"{stop} points of {self.source or self.name or 'the curve'}"
            )
        return self.take(
            0, stop, note=f"window max_depth_nm={max_depth_nm} max_load_mN={max_load_mN}"
        )
