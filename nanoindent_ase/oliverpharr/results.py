"""Result objects of the Oliver-Pharr analysis: one row per cycle, CSM profiles, the whole run."""

from __future__ import annotations

import csv
import json
import math
from dataclasses import asdict, dataclass, field, fields

import numpy as np

from ._files import write_atomically

__all__ = ["CsmProfile", "CycleResult", "OliverPharrResult"]

_NAN = float("nan")
#: The quantities :meth:`OliverPharrResult.summary` averages over the cycles.
SUMMARY_QUANTITIES = ("E_GPa", "H_GPa", "E_gamma1_GPa", "E_hbp_GPa", "E_refined_GPa", "hc_nm")


@dataclass(frozen=True)
class CycleResult:
    """One unloading cycle analysed (or the reason it could not be).

    Depths in nm, loads in mN, stiffness in mN/nm, areas in nm^2, moduli and hardness in
    GPa. ``E_gamma1_GPa``, ``E_hbp_GPa`` and ``E_refined_GPa`` are the sample modulus with
    gamma = 1, Hay-Bolshakov-Pharr's and the refined model's; ``E_GPa`` uses ``gamma``.
    ``flags`` name what to look at (``creep``, ``outlier_hmax``, ``m_at_bound``,
    ``fit_rms_high``, ``partial_fit_range``, ``outside_calibration``,
    ``gamma_extrapolated``, ``ideal_area``, ``area_turns_down_below_hc``); ``error`` is
    set when the cycle failed.

    The ``*_err`` values are standard errors from the unloading fit's covariance (S moves
    hc and A with it) and the area function's covariance; the frame compliance's own
    error and the test-to-test scatter are not in them (see
    :meth:`OliverPharrResult.summary` for the scatter).
    """

    file: str
    test: str
    cycle: int = 0
    Pmax_mN: float = _NAN
    hmax_nm: float = _NAN
    hc_nm: float = _NAN
    S_mN_per_nm: float = _NAN
    S_err_mN_per_nm: float = _NAN
    S_measured_mN_per_nm: float = _NAN
    m: float = _NAN
    m_err: float = _NAN
    final_depth_nm: float = _NAN
    epsilon: float = _NAN
    fit_low: float = _NAN
    fit_high: float = _NAN
    fit_points: int = 0
    fit_rms_relative: float = _NAN
    area_nm2: float = _NAN
    area_err_nm2: float = _NAN
    Er_GPa: float = _NAN
    Er_err_GPa: float = _NAN
    E_GPa: float = _NAN
    E_err_GPa: float = _NAN
    H_GPa: float = _NAN
    H_err_GPa: float = _NAN
    gamma: float = _NAN
    gamma_hbp: float = _NAN
    gamma_refined: float = _NAN
    E_gamma1_GPa: float = _NAN
    E_hbp_GPa: float = _NAN
    E_refined_GPa: float = _NAN
    frame_compliance_nm_per_mN: float = _NAN
    creep_term_nm_per_mN: float = _NAN
    creep_rate_nm_per_s: float = _NAN
    creep_corrected: bool = False
    area_source: str = ""
    depth_zero: str = ""
    flags: tuple[str, ...] = ()
    error: str | None = None

    @property
    def ok(self) -> bool:
        """True when the cycle was analysed."""
        return self.error is None

    def to_dict(self) -> dict:
        """Plain-type dictionary (JSON-ready; NaN stays float NaN)."""
        out = asdict(self)
        out["flags"] = list(self.flags)
        return out

    @classmethod
    def from_dict(cls, data) -> CycleResult:
        """Inverse of :meth:`to_dict` (a row written before the rename, with ``hf_nm``, is
        read too)."""
        names = {f.name for f in fields(cls)}
        data = dict(data)
        if "hf_nm" in data:
            data.setdefault("final_depth_nm", data.pop("hf_nm"))
        values = {k: v for k, v in data.items() if k in names}
        values["flags"] = tuple(values.get("flags", ()))
        for key, value in list(values.items()):
            if value is None and key not in ("error",):
                values[key] = _NAN
        return cls(**values)


@dataclass(frozen=True, eq=False)
class CsmProfile:
    """E(h) and H(h) of one test from its harmonic contact stiffness (CSM)."""

    file: str
    test: str
    depth_nm: np.ndarray
    load_mN: np.ndarray
    hc_nm: np.ndarray
    S_mN_per_nm: np.ndarray
    area_nm2: np.ndarray
    Er_GPa: np.ndarray
    E_GPa: np.ndarray
    H_GPa: np.ndarray
    E_gamma1_GPa: np.ndarray
    E_hbp_GPa: np.ndarray
    E_refined_GPa: np.ndarray
    instrument_E_GPa: np.ndarray | None = None
    instrument_H_GPa: np.ndarray | None = None
    frame_compliance_nm_per_mN: float = 0.0
    notes: tuple[str, ...] = ()

    _ARRAYS = (
        "depth_nm",
        "load_mN",
        "hc_nm",
        "S_mN_per_nm",
        "area_nm2",
        "Er_GPa",
        "E_GPa",
        "H_GPa",
        "E_gamma1_GPa",
        "E_hbp_GPa",
        "E_refined_GPa",
        "instrument_E_GPa",
        "instrument_H_GPa",
    )

    def median_in(self, hc_low_nm: float, hc_high_nm: float, what: str = "E_GPa") -> float:
        """Median of ``what`` over ``hc_low <= hc <= hc_high`` (NaN if no point)."""
        values = getattr(self, what)
        mask = (self.hc_nm >= hc_low_nm) & (self.hc_nm <= hc_high_nm) & np.isfinite(values)
        return float(np.median(values[mask])) if np.any(mask) else _NAN

    def to_dict(self) -> dict:
        """Plain-type dictionary (JSON-ready)."""
        out: dict = {
            "file": self.file,
            "test": self.test,
            "frame_compliance_nm_per_mN": self.frame_compliance_nm_per_mN,
            "notes": list(self.notes),
        }
        for name in self._ARRAYS:
            value = getattr(self, name)
            out[name] = None if value is None else np.asarray(value).tolist()
        return out

    @classmethod
    def from_dict(cls, data) -> CsmProfile:
        """Inverse of :meth:`to_dict`."""
        values = dict(data)
        for name in cls._ARRAYS:
            if values.get(name) is not None:
                values[name] = np.asarray(values[name], dtype=float)
        values["notes"] = tuple(values.get("notes", ()))
        return cls(**values)


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON-serialisable: {type(value).__name__}")


def _clean(value):
    """NaN and inf as None for strict JSON."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


@dataclass(frozen=True, eq=False)
class OliverPharrResult:
    """Rows of every cycle, CSM profiles where the files have them, warnings and settings."""

    cycles: tuple[CycleResult, ...]
    warnings: tuple[str, ...] = ()
    profiles: tuple[CsmProfile, ...] = ()
    settings: dict = field(default_factory=dict)

    @property
    def ok_cycles(self) -> tuple[CycleResult, ...]:
        """The rows without an error."""
        return tuple(c for c in self.cycles if c.ok)

    def summary(self) -> dict:
        """Counts, and the mean, test-to-test standard deviation, standard error and number
        of E and H over the good rows, as a flat dict: ``E_GPa_mean``, ``E_GPa_std``,
        ``E_GPa_sem``, ``E_GPa_n``, the same for ``H_GPa``, ``E_gamma1_GPa``,
        ``E_hbp_GPa``, ``E_refined_GPa`` and ``hc_nm`` (left out where no row has one)."""
        rows = self.ok_cycles
        out: dict = {
            "cycles": len(self.cycles),
            "analysed": len(rows),
            "failed": len(self.cycles) - len(rows),
        }
        for key in SUMMARY_QUANTITIES:
            values = np.array([getattr(r, key) for r in rows], dtype=float)
            values = values[np.isfinite(values)]
            if values.size:
                std = float(values.std(ddof=1)) if values.size > 1 else 0.0
                out[f"{key}_mean"] = float(values.mean())
                out[f"{key}_std"] = std
                out[f"{key}_sem"] = std / math.sqrt(values.size)
                out[f"{key}_n"] = int(values.size)
        return out

    def report(self) -> str:
        """The summary, the warnings and the failed cycles as lines of text (what
        ``nanoindent op`` prints)."""
        summary = self.summary()
        lines = [f"{summary['cycles']} cycles, {summary['analysed']} analysed, "
                 f"{summary['failed']} failed"]
        for key in SUMMARY_QUANTITIES[:-1]:
            if f"{key}_mean" in summary:
                lines.append(f"  {key:14s} {summary[key + '_mean']:.4g} +- "
                             f"{summary[key + '_std']:.2g} (n = {summary[key + '_n']})")
        lines += [f"  warning: {w}" for w in self.warnings]
        lines += [f"  failed: {c.file}#{c.test} cycle {c.cycle}: {c.error}"
                  for c in self.cycles if not c.ok]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()

    def to_dict(self) -> dict:
        """Plain-type dictionary (JSON-ready)."""
        return {
            "cycles": [c.to_dict() for c in self.cycles],
            "warnings": list(self.warnings),
            "profiles": [p.to_dict() for p in self.profiles],
            "settings": self.settings,
            "summary": self.summary(),
        }

    @classmethod
    def from_dict(cls, data) -> OliverPharrResult:
        """Inverse of :meth:`to_dict`."""
        return cls(
            tuple(CycleResult.from_dict(c) for c in data.get("cycles", [])),
            tuple(data.get("warnings", ())),
            tuple(CsmProfile.from_dict(p) for p in data.get("profiles", [])),
            dict(data.get("settings", {})),
        )

    def to_json(self, path) -> None:
        """Write :meth:`to_dict` as strict JSON (NaN as null)."""
        data = _clean(self.to_dict())
        write_atomically(path, lambda handle: json.dump(data, handle, indent=1,
                                                        default=_json_default),
                         what="JSON file")

    def to_csv(self, path) -> None:
        """One row per cycle (flags joined by ``;``)."""
        names = [f.name for f in fields(CycleResult)]

        def write(handle) -> None:
            writer = csv.writer(handle)
            writer.writerow(names)
            for row in self.cycles:
                values = row.to_dict()
                values["flags"] = ";".join(row.flags)
                writer.writerow(["" if values[n] is None else values[n] for n in names])

        write_atomically(path, write, what="CSV file", newline="")

    def profiles_to_csv(self, path) -> None:
        """CSM profiles in long form: one row per point of every test."""
        # The profile's own arrays; the instrument's optional channels are not exported.
        columns = [name for name in CsmProfile._ARRAYS if not name.startswith("instrument_")]
        def write(handle) -> None:
            writer = csv.writer(handle)
            writer.writerow(["file", "test", *columns])
            for p in self.profiles:
                data = np.column_stack([getattr(p, c) for c in columns])
                for line in data:
                    writer.writerow([p.file, p.test, *(f"{v:.6g}" for v in line)])

        write_atomically(path, write, what="CSV file", newline="")
