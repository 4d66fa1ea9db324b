"""Result records of the fits (frozen, with to_dict/from_dict), shared by both fits."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from ..io.prepare import DriftCorrection, PopIn, Surface
from .core import HertzFit
from .pointwise import PointwiseBluntness
from .quality import SERIOUS_FLAGS

__all__ = ["BluntnessFit", "ModulusFit", "PreparationRecord"]

_ARRAYS = ("depth_nm", "load_mN", "residuals_mN", "pointwise_depth_nm", "pointwise_modulus_GPa")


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


def _common_to_dict(obj, arrays: bool) -> dict:
    out = {}
    for f in fields(obj):
        value = getattr(obj, f.name)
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
    out["reliable"] = obj.reliable
    return out


def _common_from_dict(cls, data: dict, nested: dict):
    values = {}
    for f in fields(cls):
        if f.name not in data:
            continue
        value = data[f.name]
        if f.name in nested and value is not None:
            value = nested[f.name].from_dict(value)
        elif f.name in _ARRAYS:
            value = np.asarray(value, dtype=float)
        elif isinstance(value, list):
            value = tuple(value)
        values[f.name] = value
    return cls(**values)


@dataclass(frozen=True)
class BluntnessFit:
    """Result of :func:`~nanoindent_ase.fitting.fit_bluntness`.

    Attributes
    ----------
    d_nm, d_err_nm : float
        Bluntness and its 1-sigma-equivalent error (half the 95 % profile interval over
        1.96 for ``method="global"``; the plateau's standard error for "pointwise").
    d_ci95_nm : tuple
        The 95 % profile-likelihood interval of the global fit (see ``error_method``).
    method, model, tip : str
        ``pointwise``/``global``; ``td``/``no-td``; the tip label.
    global_d_nm, global_d_err_nm, pointwise_d_nm : float
        Both estimates, whatever the method.
    contact_nm, contact_err_nm : float
        Contact point ``h0`` in the file's depth (error None when fixed).
    reduced_modulus_GPa, reduced_modulus_err_GPa, reduced_modulus_ci95_GPa
        ``E*`` used or fitted (errors None when fixed).
    poisson : float
    pointwise : PointwiseBluntness
    limit_displacement_nm : float
    depth_nm, load_mN, residuals_mN : ndarray
        The window (depth relative to ``h0``) and measured minus model loads.
    rms_residual_mN, rms_relative : float
    max_h_over_d : float
    hertz : HertzFit
    hertz_exponent : float
        Free exponent of ``P ~ (h - h0)^n`` over the window.
    p0_source, p0_error
        Where P0 came from and its relative error.
    flags : tuple of str
        Quality flags (see :mod:`.quality`); ``reliable`` is False for the serious ones.
    correlation, inflation : dict
        Parameter correlations ("d/h0", "d/E*", ...) and variance factors of correlated
        residuals.
    degenerate : bool, er_sqrt_d : float or None, er_sqrt_d_rel_err : float or None
        d and E* fitted together: only ``E* sqrt(d)`` determined.
    error_method : str
    preparation : PreparationRecord
        Surface, pop-ins, drift (rate, source, shift), window.
    """

    d_nm: float
    d_err_nm: float
    d_ci95_nm: tuple | None
    method: str
    model: str
    tip: str
    global_d_nm: float
    global_d_err_nm: float
    pointwise_d_nm: float
    contact_nm: float
    contact_err_nm: float | None
    reduced_modulus_GPa: float
    reduced_modulus_err_GPa: float | None
    reduced_modulus_ci95_GPa: tuple | None
    poisson: float
    pointwise: PointwiseBluntness
    limit_displacement_nm: float
    depth_nm: np.ndarray
    load_mN: np.ndarray
    residuals_mN: np.ndarray
    rms_residual_mN: float
    rms_relative: float
    max_h_over_d: float
    hertz: HertzFit
    hertz_exponent: float
    p0_source: str
    p0_error: float
    flags: tuple
    correlation: dict
    inflation: dict
    degenerate: bool
    er_sqrt_d: float | None
    er_sqrt_d_rel_err: float | None
    error_method: str
    preparation: PreparationRecord
    material: str | None = None
    curve: str = ""
    source: str = ""
    pop_in_depth_nm: float | None = None
    pop_in_load_mN: float | None = None
    warnings: tuple = field(default=())
    notes: tuple = field(default=())

    @property
    def reliable(self) -> bool:
        """False when a serious quality flag is set."""
        return not any(f in SERIOUS_FLAGS for f in self.flags)

    def to_dict(self, arrays: bool = True) -> dict:
        return _common_to_dict(self, arrays)

    @classmethod
    def from_dict(cls, data: dict) -> BluntnessFit:
        return _common_from_dict(cls, data, {"pointwise": PointwiseBluntness, "hertz": HertzFit,
                                             "preparation": PreparationRecord})

    def summary(self) -> str:
        pw = self.pointwise
        prep = self.preparation
        err = "" if self.contact_err_nm is None else f" +- {self.contact_err_nm:.2g}"
        ci = "" if self.d_ci95_nm is None else (
            f", 95 % [{self.d_ci95_nm[0]:.3f}, {self.d_ci95_nm[1]:.3f}]")
        drift = prep.drift
        lines = [
            f"{self.curve or 'curve'}: {self.model} model, {self.tip} tip, {self.method} fit",
            f"  d = {self.d_nm:.3f} +- {self.d_err_nm:.2g} nm{ci} (global "
            f"{self.global_d_nm:.3f}, pointwise plateau {self.pointwise_d_nm:.3f})",
            f"  h0 = {self.contact_nm:.3f}{err} nm, E* = {self.reduced_modulus_GPa:.4g} GPa, "
            f"nu = {self.poisson:.3g}, h/d up to {self.max_h_over_d:.3g}",
            f"  surface {prep.surface.depth_nm:.4g} nm ({prep.surface.method}); window "
            f"{prep.window.get('start_depth_nm', float('nan')):.4g}..."
            f"{prep.window.get('end_depth_nm', float('nan')):.4g} nm; "
            f"{len(prep.pop_ins)} pop-in(s)" + (
                f", first at {self.pop_in_load_mN:.4g} mN" if self.pop_in_load_mN else ""),
            "  drift: " + ("none (no time data)" if drift is None else drift.note),
            f"  limit displacement {pw.limit_displacement_nm:.3g} nm, plateau trend "
            f"{100 * pw.trend_per_nm:+.3f} %/nm; free exponent {self.hertz_exponent:.3g}",
            f"  rms residual {self.rms_residual_mN:.3g} mN ({100 * self.rms_relative:.2f} % of "
            f"max load), {self.depth_nm.size} points",
            f"  Hertz: R = {self.hertz.radius_nm:.4g} nm at E* = "
            f"{self.hertz.reduced_modulus_GPa:.4g} GPa, Er sqrt(R) = "
            f"{self.hertz.er_sqrt_r_GPa_um05:.4g} GPa um^0.5",
            f"  flags: {', '.join(self.flags) or 'none'}; errors: {self.error_method}",
        ]
        lines += [f"  warning: {w}" for w in self.warnings]
        return "\n".join(lines)


@dataclass(frozen=True)
class ModulusFit:
    """Result of :func:`~nanoindent_ase.fitting.fit_modulus`.

    Attributes
    ----------
    reduced_modulus_GPa, reduced_modulus_err_GPa, reduced_modulus_ci95_GPa
        ``E*``, its 1-sigma-equivalent error and 95 % profile interval.
    sample_modulus_GPa : float or None
        The sample's Young's modulus, the indenter's compliance removed.
    bluntness_nm : float
        ``d`` (or the sphere's radius) used.
    hertz : HertzFit
        Plain Hertz fit of the same window (its ``reduced_modulus_GPa`` is fitted with the
        tip's radius for a sphere).
    Other attributes as :class:`BluntnessFit`.
    """

    reduced_modulus_GPa: float
    reduced_modulus_err_GPa: float
    reduced_modulus_ci95_GPa: tuple | None
    sample_modulus_GPa: float | None
    bluntness_nm: float
    poisson: float
    model: str
    tip: str
    contact_nm: float
    contact_err_nm: float | None
    pointwise_depth_nm: np.ndarray
    pointwise_modulus_GPa: np.ndarray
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

    @property
    def reliable(self) -> bool:
        """False when a serious quality flag is set."""
        return not any(f in SERIOUS_FLAGS for f in self.flags)

    def to_dict(self, arrays: bool = True) -> dict:
        return _common_to_dict(self, arrays)

    @classmethod
    def from_dict(cls, data: dict) -> ModulusFit:
        return _common_from_dict(cls, data, {"hertz": HertzFit,
                                             "preparation": PreparationRecord})
