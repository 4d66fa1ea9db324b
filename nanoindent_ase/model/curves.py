"""Load-displacement curves, contact stiffness and the modulus bias in physical units.

The model layer works with a reduced modulus ``E*`` and the sample's Poisson ratio; it
does not know where they come from (see :mod:`nanoindent_ase.indentation` for crystals).
Units: depth and bluntness in nm, load in mN, moduli in GPa (1 nm^2 GPa = 1e-6 mN).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Mapping
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from ..tips import BluntedBerkovich, Tip, as_tip
from ..validation import (
    METHODS,
    as_bool,
    as_float,
    check_length_nm,
    check_lengths_nm,
    check_modulus_GPa,
    check_n_points,
    check_poisson,
    check_tip_length,
)
from .load import NM2_GPA_TO_MN, load_and_stiffness, load_stiffness_and_P0
from .p0 import P0Evaluation, P0Model, evaluate_P0
from .problem import ModelValidityWarning
from .universal import formula_for

__all__ = [
    "LoadCurve", "P0Evaluation", "evaluate_P0", "load_curve_from_modulus", "ModulusBias",
    "modulus_bias", "RelativeDeviation", "relative_deviation", "stiffness_eq9", "METHODS",
    "NM2_GPA_TO_MN", "eq8_deviation", "eq11_bias",
]


@dataclass(frozen=True)
class LoadCurve:
    """An elastic loading curve P(h) (eq. 17) with its contact stiffness.

    Attributes
    ----------
    depth_nm, load_mN, stiffness_mN_per_nm, P0 : ndarray
    reduced_modulus_GPa : float
    poisson : float
        Poisson ratio of the sample used in the TD term.
    bluntness_nm : float or None
    tip : str
    tangential : bool
        Whether the refined (TD) model was used.
    method : str
        How P0 was obtained: ``table``, ``formula``, ``bem`` or ``paper``.
    error_estimate : float
        Relative error estimate of the loads.
    """

    depth_nm: np.ndarray
    load_mN: np.ndarray
    stiffness_mN_per_nm: np.ndarray
    P0: np.ndarray
    reduced_modulus_GPa: float
    poisson: float
    bluntness_nm: float | None
    tip: str
    tangential: bool
    method: str
    error_estimate: float
    material: str | None = None
    indenter: str | None = None
    warnings: tuple = field(default=())

    @property
    def model(self) -> str:
        return "td" if self.tangential else "no-td"

    def to_dict(self) -> dict:
        out = asdict(self)
        for key in ("depth_nm", "load_mN", "stiffness_mN_per_nm", "P0"):
            out[key] = np.asarray(out[key]).tolist()
        out["model"] = self.model
        out["warnings"] = list(self.warnings)
        return out

    @classmethod
    def from_dict(cls, data: dict) -> LoadCurve:
        """The inverse of :meth:`to_dict` (``model`` is derived, so it is ignored)."""
        if not isinstance(data, Mapping):
            raise ValueError(f"a LoadCurve dict is needed, got {type(data).__name__}")
        names = {f.name for f in fields(cls)}
        values = {k: v for k, v in data.items() if k in names}
        missing = [f.name for f in fields(cls) if f.name not in values
                   and f.default is MISSING and f.default_factory is MISSING]
        if missing:
            raise ValueError(f"not a LoadCurve dict: missing {', '.join(missing)}")
        for key in ("depth_nm", "load_mN", "stiffness_mN_per_nm", "P0"):
            try:
                array = np.asarray(values[key], dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"LoadCurve field {key} must be numbers, got "
                                 f"{values[key]!r:.60}") from None
            array.setflags(write=False)
            values[key] = array
        values["warnings"] = tuple(values.get("warnings", ()))
        return cls(**values)

    def to_csv(self, path) -> None:
        """Write the curve as CSV; the path is checked first (a file in an existing folder)."""
        if not isinstance(path, (str, os.PathLike)) or not os.fspath(path):
            raise ValueError(f"CSV path must be a file path, got {path!r}")
        target = Path(path)
        if target.is_dir():
            raise IsADirectoryError(f"CSV file {target} is a directory; give a file name")
        if not target.parent.is_dir():
            raise FileNotFoundError(f"CSV file {target}: the folder {target.parent} does not "
                                    "exist")
        header = "depth_nm,load_mN,stiffness_mN_per_nm,P0"
        data = np.column_stack([self.depth_nm, self.load_mN, self.stiffness_mN_per_nm, self.P0])
        np.savetxt(target, data, delimiter=",", header=header, comments="")


def curve_depths(tip: Tip, depth_nm, n_points, bluntness_nm, *,
                 stacklevel: int = 2) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """The depths of a load curve, their ``h/d`` for ``tip``, and the validity notes.

    A depth beyond the tip model's validity is warned (``ModelValidityWarning``, at the
    caller's ``stacklevel``) and its message returned in the notes the curve keeps.
    """
    depth = _depths(depth_nm, n_points)
    # A tip with its own radius ignores a different bluntness: refused, never dropped.
    check_tip_length(tip, check_length_nm(bluntness_nm, "bluntness_nm", allow_none=True))
    h_over_d = tip.h_over_d(depth, bluntness_nm)
    notes = []
    message = tip.validity_warning(float(h_over_d.max()))
    if message:
        warnings.warn(message, ModelValidityWarning, stacklevel=stacklevel)
        notes.append(message)
    return depth, h_over_d, notes


def _depths(depth_nm, n_points) -> np.ndarray:
    if np.ndim(depth_nm) == 0 and not isinstance(depth_nm, (list, tuple)):
        depth = check_length_nm(depth_nm, "depth_nm")
        n_points = check_n_points(n_points)
        assert depth is not None
        return np.linspace(depth / n_points, depth, n_points)
    if np.ndim(depth_nm) != 1:
        raise ValueError("depth_nm must be a positive number or a 1-D array of depths")
    return check_lengths_nm(depth_nm, "depth_nm")


def load_curve_from_modulus(
    reduced_modulus_GPa: float,
    poisson: float,
    *,
    bluntness_nm: float | None,
    depth_nm,
    tip: Tip | None = None,
    tangential: bool = True,
    method: str = "auto",
    tol: float = 1e-4,
    n_points: int = 50,
    material: str | None = None,
    indenter: str | None = None,
    progress: bool = False,
) -> LoadCurve:
    """P(h) = pi E* h L(h) P0 (eq. 17; ``L = sqrt(2 h d)`` for the blunted Berkovich).

    Parameters
    ----------
    reduced_modulus_GPa : float
        ``E*`` with the indenter's compliance included.
    poisson : float
        Sample Poisson ratio (enters the TD term).
    bluntness_nm : float
        Tip bluntness ``d`` (or radius for spheres/paraboloids; None for self-similar tips).
    depth_nm : float or array
        Maximum depth (then ``n_points`` equally spaced depths) or the depths themselves.
    """
    tip = as_tip(tip, default=BluntedBerkovich())
    reduced_modulus_GPa = check_modulus_GPa(reduced_modulus_GPa, "reduced_modulus_GPa")
    nu = check_poisson(poisson)
    depth, h_over_d, notes = curve_depths(tip, depth_nm, n_points, bluntness_nm, stacklevel=4)
    model = P0Model.create(tip, nu, tangential=tangential, method=method, tol=tol,
                           h_over_d_max=float(h_over_d.max()),
                           h_over_d_min=float(h_over_d.min()))
    if model.method == "table":
        # One check of the depths, then P0, its derivative and eq. 17 in blocks
        load, stiffness, P0 = load_stiffness_and_P0(tip, depth, bluntness_nm,
                                                    reduced_modulus_GPa, model)
        method, error = model.method, model.error_estimate
    else:
        evaluation = model.evaluate(h_over_d, progress=progress)
        load, stiffness, P0 = load_stiffness_and_P0(tip, depth, bluntness_nm,
                                                    reduced_modulus_GPa, evaluation)
        method, error = evaluation.method, evaluation.error_estimate
    for array in (depth, load, stiffness):
        array.setflags(write=False)
    return LoadCurve(
        depth_nm=depth, load_mN=load, stiffness_mN_per_nm=stiffness, P0=P0,
        reduced_modulus_GPa=float(reduced_modulus_GPa), poisson=nu,
        bluntness_nm=None if bluntness_nm is None else float(bluntness_nm), tip=tip.label(),
        tangential=bool(tangential), method=method, error_estimate=float(error),
        material=material, indenter=indenter, warnings=tuple(notes),
    )


def _table1_b(poisson: float, tip: Tip | None = None) -> tuple[float, float, float]:
    formula = formula_for(tip or BluntedBerkovich())
    if formula is None:
        raise ValueError("eqs. 9-12 need the Table-1 fit of the paper's tip")
    b, chi = formula.coefficients(poisson)
    return b, chi, formula.P0_half


def stiffness_eq9(reduced_modulus_GPa, poisson, *, bluntness_nm, depth_nm, tangential=True):
    """Contact stiffness of eq. 9 (TD) or eq. 10 (no TD), in mN/nm.

    ``S = pi E* (3/2 sqrt(2 d) P0 h^(1/2) + 2 sqrt(2) b h)``, the derivative of eq. 7.
    (The paper prints the prefactor as ``sqrt(2 pi) E*``; the derivative of its eq. 7 with
    ``1/lambda = pi E*`` gives ``sqrt(2) pi E*``, which is used here.)
    """
    reduced_modulus_GPa = check_modulus_GPa(reduced_modulus_GPa, "reduced_modulus_GPa")
    b, _, P0_half = _table1_b(check_poisson(poisson))
    d = check_length_nm(bluntness_nm, "bluntness_nm")
    h = check_lengths_nm(depth_nm, "depth_nm")
    if np.ndim(depth_nm) == 0:
        h = h[0]
    td = 2.0 * np.sqrt(2.0) * b * h if as_bool(tangential, "tangential") else 0.0
    return np.pi * reduced_modulus_GPa * NM2_GPA_TO_MN * (
        1.5 * np.sqrt(2.0 * d) * P0_half * np.sqrt(h) + td)


@dataclass(frozen=True)
class ModulusBias:
    """``E_TD / E_noTD``: how much a model without TD overestimates the modulus.

    Attributes
    ----------
    poisson : float
    max_depth_over_d, final_depth_over_d : float
        ``h_max/d`` and ``h_f/d``: the maximum and the final (residual) depth over the
        bluntness.
    ratio_eq11 : float
        ``1 - b sqrt((h_max - h_f)/d)``, eq. 11.
    ratio_eq11_unexpanded : float
        The first form of eq. 11, before ``4/3 b/P0 ~ b`` is used.
    ratio_eq12 : float
        ``1 - b``, eq. 12 (shallow indentation, ``h_max ~ d``, ``h_f << h_max``).
    ratio_bem : float
        The same ratio from the stiffness of the converged curves, ``S_noTD / S_TD``.
    b : float
        ``b(nu)`` from the Table-1 fit.
    """

    poisson: float
    max_depth_over_d: float
    final_depth_over_d: float
    ratio_eq11: float
    ratio_eq11_unexpanded: float
    ratio_eq12: float
    ratio_bem: float
    b: float
    method: str

    @property
    def overestimate_percent(self) -> float:
        """How much the no-TD modulus exceeds the TD one, in per cent (from the BEM)."""
        return 100.0 * (1.0 / self.ratio_bem - 1.0)

    def to_dict(self) -> dict:
        out = asdict(self)
        out["overestimate_percent"] = self.overestimate_percent
        return out


def eq8_deviation(b, P0_half, h_over_d):
    """Relative load deviation of eq. 8, ``b sqrt(x) / (P0(0.5) + b sqrt(x))``, vectorised.

    ``b`` and ``P0_half`` are the Table-1 fit of the tip (eq. 7); ``h_over_d`` may be an
    array (and ``b`` an array of the same shape, one per crystal).
    """
    root = np.sqrt(np.asarray(h_over_d, dtype=float))
    return b * root / (P0_half + b * root)


def eq11_bias(b, x):
    """E_TD / E_noTD of eq. 11, ``1 - b sqrt(x)`` with ``x = (h_max - h_f)/d``, vectorised.

    Eq. 12 is its value at ``x = 1``, ``1 - b``.
    """
    return 1.0 - b * np.sqrt(np.asarray(x, dtype=float))


def modulus_bias(poisson: float, max_depth_over_d: float, final_depth_over_d: float = 0.0, *,
                 method: str = "auto", tol: float = 1e-4) -> ModulusBias:
    """E_TD/E_noTD by eqs. 11 and 12 and from the curves' stiffness directly.

    Parameters
    ----------
    poisson : float
    max_depth_over_d, final_depth_over_d : float
        The maximum depth ``h_max`` and the final (residual) depth ``h_f`` after
        unloading, over the bluntness ``d``.

    The stiffness is compared at ``h = h_max - h_f`` as in the paper. Since both models
    share ``E*``, a measured stiffness gives ``E*_TD / E*_noTD = S_noTD / S_TD`` per unit
    modulus.
    """
    nu = check_poisson(poisson)
    for name, value in (("max_depth_over_d", max_depth_over_d),
                        ("final_depth_over_d", final_depth_over_d)):
        if as_float(value, name) < 0:
            raise ValueError(f"{name} must be non-negative, got {value!r}")
    x = float(max_depth_over_d) - float(final_depth_over_d)
    if x <= 0:
        raise ValueError(f"max_depth_over_d ({max_depth_over_d}) must exceed "
                         f"final_depth_over_d ({final_depth_over_d})")
    b, _, P0_half = _table1_b(nu)
    unexpanded = (1.5 * P0_half * np.sqrt(x)) / (1.5 * P0_half * np.sqrt(x) + 2.0 * b * x)
    tip = BluntedBerkovich()
    message = tip.validity_warning(x)
    if message:
        warnings.warn(message, ModelValidityWarning, stacklevel=2)
    stiffness, methods = {}, {}
    for tangential in (True, False):
        # Per unit modulus and bluntness (d = 1 nm, E* = 1 GPa): the ratio is dimensionless.
        model = P0Model.create(tip, nu, tangential=tangential, method=method, tol=tol,
                               h_over_d_max=x, h_over_d_min=x)
        evaluation = model.evaluate(np.array([x]))
        stiffness[tangential] = load_and_stiffness(tip, np.array([x]), 1.0, 1.0, evaluation)[1]
        methods[tangential] = evaluation.method
    ratio_bem = float(stiffness[False][0] / stiffness[True][0])
    return ModulusBias(nu, float(max_depth_over_d), float(final_depth_over_d),
                       float(eq11_bias(b, x)), float(unexpanded), float(eq11_bias(b, 1.0)),
                       ratio_bem, b, methods[True])


@dataclass(frozen=True)
class RelativeDeviation:
    """``dev = (P - P_noTD) / P`` (eq. 8), from the converged model and from eq. 8's formula."""

    poisson: float
    h_over_d: np.ndarray
    dev_model: np.ndarray
    dev_formula: np.ndarray
    method: str
    error_estimate: float


def relative_deviation(poisson: float, h_over_d, *, method="auto", tol=1e-4) -> RelativeDeviation:
    """Relative load deviation of eq. 8 at ``h_over_d`` for the paper's tip."""
    tip = BluntedBerkovich()
    nu = check_poisson(poisson)
    values = np.asarray(h_over_d)
    if values.dtype.kind not in "iuf":
        raise ValueError(f"h_over_d must be numbers, got {h_over_d!r}")
    h = np.atleast_1d(values.astype(float))
    if h.ndim != 1 or h.size == 0 or not np.all(np.isfinite(h) & (h > 0)):
        raise ValueError(f"h_over_d must be a non-empty 1-D array of positive, finite "
                         f"ratios, got {h_over_d!r}")
    td = evaluate_P0(tip, h, nu, tangential=True, method=method, tol=tol)
    no_td = evaluate_P0(tip, h, nu, tangential=False, method=method, tol=tol)
    dev = (td.P0 - no_td.P0) / td.P0
    b, _, P0_half = _table1_b(nu)
    formula = eq8_deviation(b, P0_half, h)
    return RelativeDeviation(nu, h, dev, formula, td.method,
                             2 * max(td.error_estimate, no_td.error_estimate))
