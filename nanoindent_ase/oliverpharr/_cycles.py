"""Sources to curves, curves to the unloading cycles Oliver-Pharr needs (private).

Segments and cycles come from :attr:`MeasuredCurve.cycles` (the readers' segmentation:
the file's own markers where present, detected from the data elsewhere). Depths the file
gives relative to the surface are used as they are; other curves are zeroed at the
surface found by :func:`nanoindent_ase.io.prepare.find_surface` where that exists.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..io import MeasuredCurve, read_curves

__all__ = ["CycleData", "SourceItem", "curve_cycles", "drift_corrected", "expand_sources",
           "zeroed_depth"]


@dataclass(frozen=True)
class SourceItem:
    """One test to analyse, or the reason it could not be read."""

    file: str
    test: str
    curve: MeasuredCurve | None
    error: str | None = None


@dataclass(frozen=True, eq=False)
class CycleData:
    """The arrays of one unloading cycle (depth already zeroed), rows of the whole test."""

    index: int
    unload_depth_nm: np.ndarray
    unload_load_mN: np.ndarray
    unload_time_s: np.ndarray | None
    hold_depth_nm: np.ndarray | None
    hold_time_s: np.ndarray | None
    source: str


def _file_label(curve: MeasuredCurve) -> str:
    return (curve.source or "").split("#")[0] or curve.name


def _real(path) -> str:
    """The file a path names (symbolic links and ``..`` resolved), to spot repeats."""
    try:
        return os.path.realpath(os.fspath(path))
    except (ValueError, OSError):  # e.g. a NUL byte: read_curves reports it
        return os.fspath(path)


def expand_sources(source) -> list[SourceItem]:
    """A path, a MeasuredCurve or a list of them as one flat list of tests.

    A file that cannot be read becomes one item with its error; a bad test inside a file
    (the reader's failures) an item of its own.
    """
    if isinstance(source, (str, os.PathLike, MeasuredCurve)):
        source = [source]
    if not isinstance(source, Iterable):
        raise ValueError(
            f"source must be a path, a MeasuredCurve or a list of them, got {type(source).__name__}"
        )
    entries = list(source)
    for entry in entries:
        if not isinstance(entry, (str, os.PathLike, MeasuredCurve)):
            raise ValueError(
                f"source entries must be paths or MeasuredCurve, got {type(entry).__name__}"
            )
    # A file given twice is analysed once (its cycles would count twice in the summary);
    # files of one name in different folders are labelled by their paths, not confused.
    given = {_real(e): os.fspath(e) for e in reversed(entries)
             if not isinstance(e, MeasuredCurve)}
    names = [os.path.basename(p) for p in given.values()]
    seen: set[str] = set()
    items: list[SourceItem] = []
    for entry in entries:
        if isinstance(entry, MeasuredCurve):
            items.append(SourceItem(_file_label(entry), entry.name, entry))
            continue
        path = os.fspath(entry)
        if _real(path) in seen:
            continue
        seen.add(_real(path))
        label = os.path.basename(path)
        if names.count(label) > 1:
            label = path
        try:
            curves, failures = read_curves(path, errors="collect")
        except (OSError, ValueError) as error:
            message = str(error)
            if message.startswith(f"{label}: "):  # the reader named the file by its name
                message = message[len(label) + 2:]
            items.append(SourceItem(label, "", None,
                                    message if path in message else f"{path}: {message}"))
            continue
        items.extend(SourceItem(label, c.name, c) for c in curves)
        for failure in failures:
            items.append(SourceItem(label, failure.source.split("#")[-1], None, failure.message))
        if not curves and not failures:
            items.append(SourceItem(label, "", None, f"{path}: no curves in the file"))
    return items


def drift_corrected(curve: MeasuredCurve, drift) -> tuple[MeasuredCurve, str]:
    """The curve after :func:`nanoindent_ase.io.prepare.correct_thermal_drift` with
    ``drift`` ("auto" follows the file's flag, True removes it), and what was done."""
    from ..io.prepare import correct_thermal_drift

    corrected = correct_thermal_drift(curve, drift=drift)
    record = corrected.metadata.get("drift")
    note = getattr(record, "note", None) or str(corrected.metadata.get("drift_correction", ""))
    return corrected, note


def zeroed_depth(curve: MeasuredCurve) -> tuple[np.ndarray, str]:
    """Depth measured from the surface, and how the zero was chosen."""
    info = getattr(curve, "info", None)
    if info is not None and getattr(info, "depth_relative_to_surface", False):
        return curve.depth_nm, "file (depth relative to the surface)"
    try:
        from ..io.prepare import find_surface
    except ImportError:
        return curve.depth_nm, "file depth as is (no surface finder available)"
    surface = find_surface(curve)
    return curve.depth_nm - float(
        surface.depth_nm
    ), f"surface {surface.method} at {surface.depth_nm:.4g} nm"


def curve_cycles(curve: MeasuredCurve, depth_nm: np.ndarray) -> list[CycleData]:
    """Every unloading cycle of a test (a final unload out of a drift hold is not one)."""
    load, time = curve.load_mN, curve.time_s
    out: list[CycleData] = []
    for cycle in curve.cycles:
        u, hold = cycle.unloading, cycle.hold
        start = u.start if hold is None else min(u.start, hold.stop - 1)
        out.append(
            CycleData(
                int(cycle.index),
                depth_nm[start : u.stop],
                load[start : u.stop],
                None if time is None else time[start : u.stop],
                None if hold is None else depth_nm[hold.slice],
                None if (hold is None or time is None) else time[hold.slice],
                u.source,
            )
        )
    return out
