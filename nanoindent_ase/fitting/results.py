"""Result records of the fits (frozen, with to_dict/from_dict), shared by both fits.

:class:`FitResult` holds what every fit reports (model, tip, contact point, E*, the window
and its residuals, the Hertz comparison, the preparation, flags, warnings) with its
serialisation, headline numbers (:meth:`~FitResult.summary`, a flat JSON-able dict) and
text (:meth:`~FitResult.report`) written once; :class:`BluntnessFit` and
:class:`ModulusFit` add their own fields, numbers and lines.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar, TypeVar

import numpy as np

from ..io.prepare import DriftCorrection, PopIn, Surface
from .core import HertzFit, check_model
from .pointwise import PointwiseBluntness
from .quality import SERIOUS_FLAGS

__all__ = ["BluntnessFit", "FitResult", "ModulusFit", "PreparationRecord", "model_label"]

_Result = TypeVar("_Result", bound="FitResult")
_ARRAYS = ("depth_nm", "load_mN", "residuals_mN", "pointwise_depth_nm", "pointwise_modulus_GPa")


def model_label(tangential: bool) -> str:
    """``"td"`` or ``"no-td"``: the label of the CLI's ``--model`` and the table columns."""
    return "td" if tangential else "no-td"


def _plain(value: Any) -> Any:
    """A JSON-able scalar: numpy numbers as Python ones, NaN and infinities as None."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def _interval(values: tuple | None, index: int) -> float | None:
    return None if values is None else _plain(values[index])


@dataclass(frozen=True)
class PreparationRecord:
    """What the preparation found: surface, pop-ins, drift, window, plasticity."""

    surface: Surface
    pop_ins: tuple
    drift: DriftCorrection | None
    window: dict
    plastic_fraction: float | None

    def to_dict(self) -> dict:
        return {"surface": self.surface.to_dict(), "pop_ins": [p.to_dict() for p in self.pop_ins],
                "drift": None if self.drift is None else self.drift.to_dict(),
                "window": dict(self.window), "plastic_fraction": self.plastic_fraction}

    @classmethod
    def from_dict(cls, data: dict) -> PreparationRecord:
        drift = data.get("drift")
        return cls(Surface.from_dict(data["surface"]),
                   tuple(PopIn.from_dict(p) for p in data.get("pop_ins", ())),
                   None if drift is None else DriftCorrection.from_dict(drift),
                   dict(data.get("window", {})), data.get("plastic_fraction"))


@dataclass(frozen=True, kw_only=True)
class FitResult:
    """What every fit reports; see :class:`BluntnessFit` and :class:`ModulusFit`.

    Attributes
    ----------
    tangential : bool
        The refined model with tangential displacements (True) or without.
    tip : str
        The tip label.
    poisson : float
    contact_nm, contact_err_nm : float
        Contact point ``h0`` in the file's depth (error None when fixed).
    reduced_modulus_GPa, reduced_modulus_err_GPa, reduced_modulus_ci95_GPa
        ``E*`` used or fitted (errors None when fixed).
    depth_nm, load_mN, residuals_mN : ndarray
        The window (depth relative to ``h0``) and measured minus model loads.
    rms_residual_mN, rms_relative : float
    max_h_over_d : float
    hertz : HertzFit
    hertz_exponent : float
        Free exponent of ``P ~ (h - h0)^n`` over the window.
    flags : tuple of str
        Quality flags (see :mod:`.quality`); ``reliable`` is False for the serious ones.
    error_method : str
    preparation : PreparationRecord
        Surface, pop-ins, drift (rate, source, shift), window.
    curve, source : str
    pop_in_depth_nm, pop_in_load_mN : float or None
        The first pop-in (the window ends before it).
    warnings, notes : tuple of str
    """

    tangential: bool
    tip: str
    poisson: float
    contact_nm: float
    contact_err_nm: float | None
    reduced_modulus_GPa: float
    reduced_modulus_err_GPa: float | None
    reduced_modulus_ci95_GPa: tuple | None
    depth_nm: np.ndarray
    load_mN: np.ndarray
    residuals_mN: np.ndarray
    rms_residual_mN: float
    rms_relative: float
    max_h_over_d: float
    hertz: HertzFit
    hertz_exponent: float
    flags: tuple
    error_method: str
    preparation: PreparationRecord
    curve: str = ""
    source: str = ""
    pop_in_depth_nm: float | None = None
    pop_in_load_mN: float | None = None
    warnings: tuple = field(default=())
    notes: tuple = field(default=())

    #: Nested records and the classes :meth:`from_dict` rebuilds them with.
    _NESTED: ClassVar[dict] = {"hertz": HertzFit, "preparation": PreparationRecord}

    @property
    def reliable(self) -> bool:
        """False when a serious quality flag is set."""
        return not any(f in SERIOUS_FLAGS for f in self.flags)

    def to_dict(self, arrays: bool = True) -> dict:
        """Every field as plain types (arrays as lists unless ``arrays=False``), and
        ``reliable``."""
        out: dict = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in _ARRAYS:
                if arrays:
                    out[f.name] = np.asarray(value).tolist()
            elif hasattr(value, "to_dict"):
                out[f.name] = value.to_dict()
            elif isinstance(value, tuple):
                out[f.name] = list(value)
            elif isinstance(value, dict):
                out[f.name] = dict(value)
            else:
                out[f.name] = value
        out["reliable"] = self.reliable
        return out

    @classmethod
    def from_dict(cls: type[_Result], data: dict) -> _Result:
        """Inverse of :meth:`to_dict` (also reads the ``"model": "td"|"no-td"`` of records
        written before ``tangential``)."""
        values: dict = {}
        if "tangential" not in data and "model" in data:
            values["tangential"] = check_model(data["model"])
        for f in fields(cls):
            if f.name not in data:
                continue
            value = data[f.name]
            if f.name in cls._NESTED and value is not None:
                value = cls._NESTED[f.name].from_dict(value)
            elif f.name in _ARRAYS:
                value = np.asarray(value, dtype=float)
            elif isinstance(value, list):
                value = tuple(value)
            values[f.name] = value
        return cls(**values)

    def summary(self) -> dict:
        """Headline numbers, flat and JSON-able (units in the keys; NaN as None)."""
        prep = self.preparation
        drift = prep.drift
        out = {
            "curve": self.curve, "source": self.source, "tangential": self.tangential,
            "tip": self.tip, **self._headline(),
            "contact_nm": self.contact_nm, "contact_err_nm": self.contact_err_nm,
            "reduced_modulus_GPa": self.reduced_modulus_GPa,
            "reduced_modulus_err_GPa": self.reduced_modulus_err_GPa,
            "reduced_modulus_ci95_low_GPa": _interval(self.reduced_modulus_ci95_GPa, 0),
            "reduced_modulus_ci95_high_GPa": _interval(self.reduced_modulus_ci95_GPa, 1),
            "poisson": self.poisson, "max_h_over_d": self.max_h_over_d,
            "points": int(np.asarray(self.depth_nm).size),
            "rms_residual_mN": self.rms_residual_mN, "rms_relative": self.rms_relative,
            "hertz_radius_nm": self.hertz.radius_nm,
            "hertz_er_sqrt_r_GPa_um05": self.hertz.er_sqrt_r_GPa_um05,
            "hertz_exponent": self.hertz_exponent,
            "surface_depth_nm": prep.surface.depth_nm, "surface_method": prep.surface.method,
            "window_start_nm": prep.window.get("start_depth_nm"),
            "window_end_nm": prep.window.get("end_depth_nm"),
            "pop_ins": len(prep.pop_ins), "pop_in_depth_nm": self.pop_in_depth_nm,
            "pop_in_load_mN": self.pop_in_load_mN,
            "drift_applied": None if drift is None else drift.applied,
            "drift_rate_nm_per_s": None if drift is None else drift.rate_nm_per_s,
            "drift_shift_nm": None if drift is None else drift.shift_nm,
            "drift_source": None if drift is None else drift.source,
            "flags": list(self.flags), "reliable": self.reliable,
            "error_method": self.error_method,
        }
        return {key: value if key == "flags" else _plain(value) for key, value in out.items()}

    def report(self) -> str:
        """The result as text, one finding per line."""
        prep = self.preparation
        drift = prep.drift
        lines = [f"{self.curve or 'curve'}: {model_label(self.tangential)} model, {self.tip} "
                 f"tip, {self._kind()}", *self._lines(),
                 f"  surface {prep.surface.depth_nm:.4g} nm ({prep.surface.method}); window "
                 f"{prep.window.get('start_depth_nm', float('nan')):.4g}..."
                 f"{prep.window.get('end_depth_nm', float('nan')):.4g} nm; "
                 f"{len(prep.pop_ins)} pop-in(s)" + (
                     f", first at {self.pop_in_load_mN:.4g} mN" if self.pop_in_load_mN else ""),
                 "  drift: " + ("none (no time data)" if drift is None else drift.note),
                 f"  rms residual {self.rms_residual_mN:.3g} mN ({100 * self.rms_relative:.2f} % "
                 f"of max load), {np.asarray(self.depth_nm).size} points; free exponent "
                 f"{self.hertz_exponent:.3g}",
                 f"  Hertz: R = {self.hertz.radius_nm:.4g} nm at E* = "
                 f"{self.hertz.reduced_modulus_GPa:.4g} GPa, Er sqrt(R) = "
                 f"{self.hertz.er_sqrt_r_GPa_um05:.4g} GPa um^0.5",
                 f"  flags: {', '.join(self.flags) or 'none'}; errors: {self.error_method}"]
        lines += [f"  warning: {w}" for w in self.warnings]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()

    def _kind(self) -> str:
        return "fit"

    def _headline(self) -> dict:
        """The fit's own headline numbers, first in :meth:`summary`."""
        return {}

    def _lines(self) -> list[str]:
        """The fit's own lines, after the title of :meth:`report`."""
        return []


@dataclass(frozen=True, kw_only=True)
class BluntnessFit(FitResult):
    """Result of :func:`~nanoindent_ase.fitting.fit_bluntness`.

    Attributes
    ----------
    d_nm, d_err_nm : float
        Bluntness and its 1-sigma-equivalent error (half the 95 % profile interval over
        1.96 for ``method="global"``; the plateau's standard error for "pointwise").
    d_ci95_nm : tuple
        The 95 % profile-likelihood interval of the global fit (see ``error_method``).
    method : str
        ``pointwise`` or ``global``.
    global_d_nm, global_d_err_nm, pointwise_d_nm : float
        Both estimates, whatever the method.
    pointwise : PointwiseBluntness
    limit_displacement_nm : float
    p0_source, p0_error
        Where P0 came from and its relative error.
    correlation, inflation : dict
        Parameter correlations ("d/h0", "d/E*", ...) and variance factors of correlated
        residuals.
    degenerate : bool, er_sqrt_d : float or None, er_sqrt_d_rel_err : float or None
        d and E* fitted together: only ``E* sqrt(d)`` (GPa nm^0.5) determined.
    material : str or None
    Other attributes as :class:`FitResult`.
    """

    d_nm: float
    d_err_nm: float
    d_ci95_nm: tuple | None
    method: str
    global_d_nm: float
    global_d_err_nm: float
    pointwise_d_nm: float
    pointwise: PointwiseBluntness
    limit_displacement_nm: float
    p0_source: str
    p0_error: float
    correlation: dict
    inflation: dict
    degenerate: bool
    er_sqrt_d: float | None
    er_sqrt_d_rel_err: float | None
    material: str | None = None

    _NESTED: ClassVar[dict] = {**FitResult._NESTED, "pointwise": PointwiseBluntness}

    def _kind(self) -> str:
        return f"{self.method} fit"

    def _headline(self) -> dict:
        return {"method": self.method, "d_nm": self.d_nm, "d_err_nm": self.d_err_nm,
                "d_ci95_low_nm": _interval(self.d_ci95_nm, 0),
                "d_ci95_high_nm": _interval(self.d_ci95_nm, 1),
                "global_d_nm": self.global_d_nm, "global_d_err_nm": self.global_d_err_nm,
                "pointwise_d_nm": self.pointwise_d_nm,
                "limit_displacement_nm": self.limit_displacement_nm,
                "plateau_trend_per_nm": self.pointwise.trend_per_nm,
                "degenerate": self.degenerate, "er_sqrt_d_GPa_nm05": self.er_sqrt_d,
                "er_sqrt_d_rel_err": self.er_sqrt_d_rel_err, "p0_source": self.p0_source,
                "p0_error": self.p0_error, "material": self.material}

    def _lines(self) -> list[str]:
        err = "" if self.contact_err_nm is None else f" +- {self.contact_err_nm:.2g}"
        ci = "" if self.d_ci95_nm is None else (
            f", 95 % [{self.d_ci95_nm[0]:.3f}, {self.d_ci95_nm[1]:.3f}]")
        return [f"  d = {self.d_nm:.3f} +- {self.d_err_nm:.2g} nm{ci} (global "
                f"{self.global_d_nm:.3f}, pointwise plateau {self.pointwise_d_nm:.3f})",
                f"  h0 = {self.contact_nm:.3f}{err} nm, E* = {self.reduced_modulus_GPa:.4g} "
                f"GPa, nu = {self.poisson:.3g}, h/d up to {self.max_h_over_d:.3g}",
                f"  limit displacement {self.pointwise.limit_displacement_nm:.3g} nm, plateau "
                f"trend {100 * self.pointwise.trend_per_nm:+.3f} %/nm"]


@dataclass(frozen=True, kw_only=True)
class ModulusFit(FitResult):
    """Result of :func:`~nanoindent_ase.fitting.fit_modulus`.

    Attributes
    ----------
    reduced_modulus_GPa, reduced_modulus_err_GPa, reduced_modulus_ci95_GPa
        ``E*``, its 1-sigma-equivalent error and 95 % profile interval.
    sample_modulus_GPa : float or None
        The sample's Young's modulus, the indenter's compliance removed.
    bluntness_nm : float
        ``d`` (or the sphere's radius) used.
    pointwise_depth_nm, pointwise_modulus_GPa : ndarray
        ``E*_i = P_i / (pi h_i L_i P0_i)`` at each depth of the window.
    hertz : HertzFit
        Plain Hertz fit of the same window (its ``reduced_modulus_GPa`` is fitted with the
        tip's radius for a sphere).
    Other attributes as :class:`FitResult`.
    """

    sample_modulus_GPa: float | None
    bluntness_nm: float
    pointwise_depth_nm: np.ndarray
    pointwise_modulus_GPa: np.ndarray

    def _kind(self) -> str:
        return "E* fit"

    def _headline(self) -> dict:
        return {"bluntness_nm": self.bluntness_nm, "sample_modulus_GPa": self.sample_modulus_GPa}

    def _lines(self) -> list[str]:
        err = "" if self.contact_err_nm is None else f" +- {self.contact_err_nm:.2g}"
        E_err = "" if self.reduced_modulus_err_GPa is None else \
            f" +- {self.reduced_modulus_err_GPa:.3g}"
        ci = "" if self.reduced_modulus_ci95_GPa is None else (
            f", 95 % [{self.reduced_modulus_ci95_GPa[0]:.4g}, "
            f"{self.reduced_modulus_ci95_GPa[1]:.4g}]")
        sample = "" if self.sample_modulus_GPa is None else \
            f"; sample E = {self.sample_modulus_GPa:.4g} GPa"
        return [f"  E* = {self.reduced_modulus_GPa:.4g}{E_err} GPa{ci}{sample}",
                f"  h0 = {self.contact_nm:.3f}{err} nm at d = {self.bluntness_nm:.4g} nm, "
                f"nu = {self.poisson:.3g}, h/d up to {self.max_h_over_d:.3g}"]
