"""Shared pieces of the analysis: settings, moduli from stiffness, indenter and area choice."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..materials import Indenter, sample_modulus_from_reduced
from ..tips import Cone, Paraboloid, Pyramid, Sphere, Tip
from .area import AreaFunction, ideal_area_function
from .gamma import GammaModel, hbp_gamma, sharp_tip
from .options import OliverPharrOptions, check_beta

__all__ = [
    "MN_PER_NM2_IN_GPA",
    "Settings",
    "choose_area",
    "choose_compliance",
    "default_beta",
    "plane_modulus",
    "reduced_modulus",
]

#: 1 mN/nm^2 in GPa.
MN_PER_NM2_IN_GPA = 1e6


def default_beta(tip: Tip) -> float:
    """King's beta: 1.034 for three-sided pyramids (Berkovich), 1.012 for Vickers, 1 for
    axisymmetric tips."""
    if isinstance(tip, (Cone, Paraboloid, Sphere)):
        return 1.0
    if isinstance(tip, Pyramid) and tip.faces == 4:
        return 1.012
    return 1.034


def reduced_modulus(stiffness, area, beta, gamma):
    """``Er = sqrt(pi) S / (2 beta gamma sqrt(A))`` in GPa (S in mN/nm, A in nm^2)."""
    return (
        np.sqrt(np.pi)
        * np.asarray(stiffness)
        / (2.0 * beta * np.asarray(gamma) * np.sqrt(np.asarray(area)))
        * MN_PER_NM2_IN_GPA
    )


def plane_modulus(er_GPa, poisson: float, indenter: Indenter):
    """Sample E from ``1/Er = (1 - nu^2)/E + (1 - nu_i^2)/E_i`` (inf where Er reaches the
    tip's): :func:`nanoindent_ase.materials.sample_modulus_from_reduced`."""
    return sample_modulus_from_reduced(er_GPa, poisson, indenter.compliance_term)


@dataclass(frozen=True, eq=False)
class Settings:
    """Everything the per-cycle and CSM analyses share (resolved once per call)."""

    poisson: float
    tip: Tip
    bluntness_nm: float | None
    indenter: Indenter
    beta: float
    epsilon: float | str  # 0.75-like float or "auto"
    gamma: float | str  # "refined", "hbp" or a float
    gamma_hbp: float
    gamma_model: GammaModel | None

    @classmethod
    def create(cls, poisson, options: OliverPharrOptions, *, beta=None,
               gamma_model=None) -> Settings:
        """Resolve ``options`` for a sample of Poisson ratio ``poisson``; ``beta`` is used
        where the options leave it to the default (a calibration's)."""
        from ..validation import check_poisson

        nu = check_poisson(poisson, "poisson")
        tip = sharp_tip(options.tip, options.bluntness_nm)
        if options.beta is not None:
            beta = options.beta
        beta = default_beta(tip) if beta is None else check_beta(beta)
        if gamma_model is not None and not isinstance(gamma_model, GammaModel):
            raise ValueError(f"gamma_model must be a GammaModel (GammaModel.create(...)), got "
                             f"{type(gamma_model).__name__} {gamma_model!r}")
        return cls(nu, tip, options.bluntness_nm, options.indenter, beta, options.epsilon,
                   options.gamma, hbp_gamma(tip, nu), gamma_model)

    def with_gamma_model(self, hc_max_nm: float) -> Settings:
        """These settings with a refined-gamma model covering ``hc_max_nm`` (built if missing)."""
        if self.gamma_model is not None:
            return self
        model = GammaModel.create(
            self.poisson, tip=self.tip, bluntness_nm=self.bluntness_nm, hc_max_nm=hc_max_nm
        )
        return Settings(
            self.poisson,
            self.tip,
            self.bluntness_nm,
            self.indenter,
            self.beta,
            self.epsilon,
            self.gamma,
            self.gamma_hbp,
            model,
        )

    def gammas(self, hc_nm, epsilon, area: AreaFunction):
        """(gamma used, gamma HBP, gamma refined) at ``hc_nm``."""
        hc = np.asarray(hc_nm, dtype=float)
        if self.gamma_model is None:
            raise ValueError("the refined gamma needs a GammaModel (see with_gamma_model)")
        refined = self.gamma_model.gamma(hc, epsilon=epsilon, area_log_slope=area.log_slope(hc))
        hbp = np.full(hc.shape, self.gamma_hbp)
        if self.gamma == "refined":
            used = refined
        elif self.gamma == "hbp":
            if not np.isfinite(self.gamma_hbp):
                raise ValueError(f"no Hay-Bolshakov-Pharr gamma for tip {self.tip.label()}")
            used = hbp
        else:
            used = np.full(hc.shape, float(self.gamma))
        return used, hbp, refined

    def to_dict(self) -> dict:
        """Plain-type summary (JSON-ready)."""
        return {
            "poisson": self.poisson,
            "tip": self.tip.label(),
            "bluntness_nm": self.bluntness_nm,
            "indenter": {
                "name": self.indenter.name,
                "E_GPa": self.indenter.E_GPa,
                "poisson": self.indenter.poisson,
            },
            "beta": self.beta,
            "epsilon": self.epsilon,
            "gamma": self.gamma,
            "gamma_hbp": self.gamma_hbp,
            "gamma_model": None
            if self.gamma_model is None
            else {
                "tip": self.gamma_model.tip,
                "method": self.gamma_model.method,
                "error_estimate": self.gamma_model.error_estimate,
                "constant": self.gamma_model.constant,
                "notes": list(self.gamma_model.notes),
            },
        }


def choose_area(area, calibration, curve, tip: Tip) -> tuple[AreaFunction, str | None]:
    """Area function by priority: ``area`` > calibration > the file's > the tip's ideal one.

    Returns the function and a warning when the ideal one had to be assumed.
    """
    if area is not None:
        return (
            area if isinstance(area, AreaFunction) else AreaFunction(tuple(area), source="user")
        ), None
    if calibration is not None:
        return calibration.area, None
    info = getattr(curve, "info", None)
    coefficients = getattr(info, "area_coefficients_nm", None) if info is not None else None
    if coefficients:
        return AreaFunction(tuple(coefficients), source="file"), None
    ideal = ideal_area_function(tip if not tip.has_length_parameter else None)
    if isinstance(tip, (Cone, Pyramid)):
        ideal = ideal_area_function(tip)
    return ideal, (
        f"no area function given or in the file: the ideal A = "
        f"{ideal.coefficients[0]:.4g} hc^2 is used"
    )


def choose_compliance(frame_compliance, calibration, curve) -> tuple[float, str]:
    """Frame compliance (nm/mN) by priority: argument > calibration > the file's (when its
    depths are not already corrected) > 0; with its source."""
    if frame_compliance is not None:
        from ..validation import as_float

        return as_float(frame_compliance, "frame_compliance_nm_per_mN"), "user"
    if calibration is not None:
        return float(calibration.frame_compliance_nm_per_mN), "calibration"
    info = getattr(curve, "info", None)
    if info is not None and not getattr(info, "frame_corrected", False):
        file_value = getattr(info, "frame_compliance_nm_per_mN", None)
        if file_value is not None and np.isfinite(file_value) and file_value > 0:
            return float(file_value), "file"
    return 0.0, "none"
