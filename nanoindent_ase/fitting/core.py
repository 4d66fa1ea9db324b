"""Shared pieces of the fits: moduli from a material, the model load, least squares, Hertz.

Model (eq. 17 for any tip, from the model layer's ``load_and_stiffness``):
``P = pi E* h L P0(h/d)`` with ``L`` the tip's own length scale, ``h = depth - h0``.
Inside a fit the same equation is evaluated by :class:`FitModel`, which checks the tip
and the P0 model once and then does array arithmetic only.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import least_squares

from ..model import NM2_GPA_TO_MN, P0Model, load_and_stiffness
from ..model.load import eq17_into
from ..tips import BluntedBerkovich, Tip
from .p0 import P0Lookup, p0_and_slope, p0_lookup
from .uncertainty import gauss_newton, pinv_small

__all__ = ["Moduli", "resolve_moduli", "model_load", "model_load_and_stiffness", "HertzFit",
           "fit_hertz", "MODELS", "check_model", "FitModel"]

MODELS = ("td", "no-td")


def check_model(model: str) -> bool:
    """True for the TD model, False for the model without TD."""
    key = str(model).strip().lower().replace("_", "-")
    if key not in MODELS:
        raise ValueError(f"unknown model {model!r}; choose td or no-td")
    return key == "td"


@dataclass(frozen=True)
class Moduli:
    """E* and nu of a fit, with where they came from."""

    reduced_modulus_GPa: float | None
    poisson: float
    material: str | None
    indenter: str | None
    indenter_E_GPa: float | None = None
    indenter_poisson: float | None = None


def resolve_moduli(material=None, *, reduced_modulus_GPa=None, poisson=None, indenter=None,
                   need_modulus: bool = True) -> Moduli:
    """E* and nu from a material (anything ``resolve_material`` accepts) and/or explicit
    values; explicit values win."""
    from ..indentation import resolve_indenter, sample_moduli
    from ..validation import check_modulus_GPa, check_poisson

    tip = resolve_indenter(indenter)
    name = None
    E, nu = reduced_modulus_GPa, poisson
    if material is not None:
        moduli = sample_moduli(material, indenter=tip)
        name = moduli.name
        E = moduli.reduced_modulus_GPa if E is None else E
        nu = moduli.poisson if nu is None else nu
    if nu is None:
        raise ValueError("give a material or the sample's poisson ratio (it sets the TD term)")
    nu = check_poisson(nu, "poisson")
    if E is None and need_modulus:
        raise ValueError("give a material or reduced_modulus_GPa")
    if E is not None:
        E = check_modulus_GPa(E, "reduced_modulus_GPa")
    return Moduli(E, nu, name, tip.name, float(tip.E_GPa), float(tip.poisson))


def model_load_and_stiffness(h_rel, d_nm, E_GPa, p0, tip) -> tuple[np.ndarray, np.ndarray]:
    """``(load_mN, stiffness_mN_per_nm)`` of eq. 17 (``load_and_stiffness``), zero where
    ``h <= 0``, P0 clipped into its model's range."""
    h = np.asarray(h_rel, dtype=float)
    load = np.zeros(h.shape)
    stiffness = np.zeros(h.shape)
    positive = h > 0
    if np.any(positive):
        depth = h[positive]
        x = tip.h_over_d(depth, d_nm)
        values = p0_and_slope(p0, x)
        load[positive], stiffness[positive] = load_and_stiffness(tip, depth, d_nm, E_GPa,
                                                                 values)
    return load, stiffness


def model_load(h_rel, d_nm, E_GPa, p0, *, tip=None) -> np.ndarray:
    """``pi E* h L(h, d) P0(h/d)`` in mN (eq. 17), zero where ``h <= 0``.

    ``p0`` is a :class:`~nanoindent_ase.model.P0Model`; ``tip`` the tip (default the
    paper's, ``L = sqrt(2 h d)``).
    """
    return model_load_and_stiffness(h_rel, d_nm, E_GPa, p0, tip or BluntedBerkovich())[0]


@dataclass(frozen=True)
class FitModel:
    """Eq. 17 of one tip and one P0 model for the inner loop of a fit.

    :func:`model_load_and_stiffness` checks its arguments and looks P0 up in the model at
    every call; a fit calls it dozens of times with the same tip and model. This object
    is built once per fit (:meth:`create`: one evaluation of the model at the nodes of a
    :class:`~.p0.P0Lookup`) and evaluates the load and the stiffness with the model
    layer's unchecked kernel :func:`~nanoindent_ase.model.load.eq17_into` (the one of
    ``load_and_stiffness``; P0 clipped into its range by the lookup).

    Attributes
    ----------
    tip : Tip
    p0 : P0Lookup
    """

    tip: Tip
    p0: P0Lookup

    @classmethod
    def create(cls, p0: P0Model | P0Lookup, tip: Tip) -> FitModel:
        """The model of ``tip`` with P0 from ``p0`` (a model, or a lookup built before)."""
        return cls(tip, p0 if isinstance(p0, P0Lookup) else p0_lookup(p0))

    def load_and_stiffness(self, h_rel: np.ndarray, d_nm: float,
                           E_GPa: float) -> tuple[np.ndarray, np.ndarray]:
        """``(load_mN, stiffness_mN_per_nm)`` at depths ``h_rel`` past the contact (zero
        where ``h <= 0``), bluntness ``d_nm`` and reduced modulus ``E_GPa``."""
        load, stiffness = self._eq17(h_rel, d_nm, E_GPa, True)
        assert stiffness is not None
        return load, stiffness

    def load(self, h_rel: np.ndarray, d_nm: float, E_GPa: float) -> np.ndarray:
        """The load alone (mN), as :meth:`load_and_stiffness` gives it."""
        return self._eq17(h_rel, d_nm, E_GPa, False)[0]

    def _eq17(self, h_rel, d_nm: float, E_GPa: float,
              with_stiffness: bool) -> tuple[np.ndarray, np.ndarray | None]:
        h = np.asarray(h_rel, dtype=float)
        positive = h > 0
        whole = bool(positive.all())
        if not whole and not positive.any():
            return np.zeros(h.shape), np.zeros(h.shape) if with_stiffness else None
        depth = h if whole else h[positive]
        tip = self.tip
        if tip.length_exponent is None:
            x = tip.h_over_d(depth, d_nm)
        elif tip.has_length_parameter:
            x = depth / tip.characteristic_length_nm(d_nm)
        else:
            x = np.ones(depth.shape)
        load = np.empty(depth.shape)
        stiffness: np.ndarray | None = None
        if with_stiffness:
            P0, dP0 = self.p0.value_and_slope(x)
            stiffness = np.empty(depth.shape)
        else:
            P0, dP0 = self.p0.value(x), None
        eq17_into(tip, depth, d_nm, x, np.pi * E_GPa, P0, dP0, load, stiffness)
        if whole:
            return load, stiffness
        full_load = np.zeros(h.shape)
        full_load[positive] = load
        if stiffness is None:
            return full_load, None
        full_stiffness = np.zeros(h.shape)
        full_stiffness[positive] = stiffness
        return full_load, full_stiffness


@dataclass(frozen=True)
class HertzFit:
    """``P = (4/3) E* sqrt(R) (depth - h0)^(3/2)``: the radius other tools report.

    Attributes
    ----------
    radius_nm, radius_err_nm : float
        Hertz-equivalent radius at ``reduced_modulus_GPa``.
    er_sqrt_r_GPa_nm05 : float
        ``E* sqrt(R)`` in GPa nm^(1/2) (independent of the modulus assumed).
    er_sqrt_r_GPa_um05 : float
        The same in GPa um^(1/2) (with h in um, P in mN).
    reduced_modulus_GPa : float
        E* assumed (or, with a known radius, fitted).
    contact_nm : float
        The Hertz fit's own contact point (fitted unless fixed).
    rms_residual_mN : float
    """

    radius_nm: float
    radius_err_nm: float
    er_sqrt_r_GPa_nm05: float
    er_sqrt_r_GPa_um05: float
    reduced_modulus_GPa: float
    contact_nm: float
    rms_residual_mN: float

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> HertzFit:
        return cls(**data)


def fit_hertz(depth, load, reduced_modulus_GPa=None, *, h0, fit_contact=True,
              radius_nm: float | None = None) -> HertzFit:
    """Hertz fit over the window: ``C = E* sqrt(R)`` (and ``h0``) by least squares.

    With ``radius_nm`` the modulus is the result (``E* = C / sqrt(R)``); otherwise the
    radius at ``reduced_modulus_GPa``.
    """
    depth = np.asarray(depth, dtype=float)
    load = np.asarray(load, dtype=float)
    k = 4.0 / 3.0 * NM2_GPA_TO_MN
    scale = float(np.max(np.abs(load))) or 1.0

    def residual(x):
        c = x[1] if fit_contact else h0
        return (k * x[0] * np.clip(depth - c, 0, None) ** 1.5 - load) / scale

    def jacobian(x):
        # dP/dC = k z^1.5, dP/dh0 = -1.5 k C z^0.5 with z = depth - h0 (0 before contact).
        root = np.sqrt(np.clip(depth - (x[1] if fit_contact else h0), 0, None))
        J = np.empty((depth.size, x.size))
        J[:, 0] = k * root ** 3 / scale
        if fit_contact:
            J[:, 1] = -1.5 * k * x[0] * root / scale
        return J

    z = np.clip(depth - h0, 0, None) ** 1.5
    c0 = max(float(load @ z / (k * z @ z)) if z @ z > 0 else 1.0, 1e-6)
    start = [c0, h0] if fit_contact else [c0]
    hi = [np.inf, float(depth.max()) - 1e-3] if fit_contact else [np.inf]
    lo = [0.0] + ([-np.inf] if fit_contact else [])
    x0 = np.minimum(start, np.array(hi) - 1e-6)
    # From the linear fit at the surface found the minimum is near: Gauss-Newton, or the
    # trust region where it does not converge.
    x, fun, _, converged = gauss_newton(residual, jacobian, x0, np.array(lo), np.array(hi),
                                        decrease_tol=1e-16, polish=True)
    jac = jacobian(x)
    if not converged:
        result = least_squares(residual, x0, jac=jacobian, bounds=(lo, hi), x_scale="jac",
                               xtol=1e-12, ftol=1e-12)
        x, fun, jac = result.x, result.fun, result.jac
    C = float(x[0])
    dof = max(depth.size - x.size, 1)
    cov = pinv_small(jac.T @ jac) * float(fun @ fun) / dof
    C_err = float(np.sqrt(max(cov[0, 0], 0.0))) * scale / scale
    contact = float(x[1]) if fit_contact else float(h0)
    rms = float(np.sqrt(np.mean((fun * scale) ** 2)))
    if radius_nm is not None:
        E = C / np.sqrt(radius_nm)
        return HertzFit(float(radius_nm), 0.0, C, C / np.sqrt(1e3), float(E), contact, rms)
    R = (C / reduced_modulus_GPa) ** 2
    return HertzFit(float(R), float(2.0 * R * C_err / C) if C > 0 else np.inf, C,
                    C / np.sqrt(1e3), float(reduced_modulus_GPa), contact, rms)
