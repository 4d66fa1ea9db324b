"""Reading instrument files into :class:`MeasuredCurve` and preparing them for fitting.

Public units: depth in nm, load in mN, time in s.
"""

from .curves import CurveReadError, MeasuredCurve
from .info import InstrumentInfo
from .prepare import (
    PopIn,
    correct_thermal_drift,
    elastic_window,
    estimate_contact_point,
    find_pop_in,
)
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
