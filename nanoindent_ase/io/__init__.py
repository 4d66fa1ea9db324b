"""Reading instrument files into :class:`MeasuredCurve` and preparing them for fitting.

Public units: depth in nm, load in mN, time in s.

The preparation names (surface, pop-ins, drift, elastic window; they need scipy) are
imported on first use, so reading files loads neither scipy.ndimage.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_attributes
from .curves import CurveReadError, MeasuredCurve
from .info import InstrumentInfo
from .readers import (
    ReaderOptions,
    ReadFailure,
    ReadResult,
    detect_format,
    read_curves,
    register_reader,
    registered_readers,
    unregister_reader,
)
from .segments import SEGMENT_KINDS, Cycle, Segment, detect_segments

# Public name -> module that defines it (relative to this package), imported on first use.
_LAZY: dict[str, str] = {
    "PopIn": ".prepare",
    "correct_thermal_drift": ".prepare",
    "elastic_window": ".prepare",
    "estimate_contact_point": ".prepare",
    "find_pop_in": ".prepare",
}

__all__ = [
    "SEGMENT_KINDS",
    "CurveReadError",
    "Cycle",
    "InstrumentInfo",
    "Segment",
    "detect_segments",
    "MeasuredCurve",
    "PopIn",
    "ReadFailure",
    "ReadResult",
    "ReaderOptions",
    "correct_thermal_drift",
    "detect_format",
    "elastic_window",
    "estimate_contact_point",
    "find_pop_in",
    "read_curves",
    "register_reader",
    "registered_readers",
    "unregister_reader",
]


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, globals())


if TYPE_CHECKING:  # static type checkers and IDEs see the real objects
    from .prepare import (
        PopIn,
        correct_thermal_drift,
        elastic_window,
        estimate_contact_point,
        find_pop_in,
    )
