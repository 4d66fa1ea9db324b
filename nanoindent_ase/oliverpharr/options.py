"""The analysis choices that ``oliver_pharr`` and ``calibrate`` share, in one frozen object.

A calibration is only valid for analyses made with the choices it was made with (the tip,
gamma, beta, epsilon, the fitted part of the unloading, the indenter), so both functions
take them from one :class:`OliverPharrOptions`::

    options = OliverPharrOptions(gamma=1.0, beta=1.0)
    calibration = calibrate(reference, modulus_GPa=72.0, poisson=0.18, options=options)
    result = oliver_pharr(sample, poisson=0.3, calibration=calibration, options=options)
    result = oliver_pharr(sample, poisson=0.3, options=options, fit_range=(0.3, 0.9))

Each function also takes the field names as keywords (``oliver_pharr(curve, poisson=0.18,
gamma="hbp", bluntness_nm=30)``, the issue-13 contract); :func:`resolve_options` merges
them into the object and refuses an unknown name with a one-line TypeError listing the
valid ones.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..materials import Indenter
from ..tips import Tip, as_tip
from ..validation import (
    OptionsMixin,
    as_float,
    check_drift,
    check_length_nm,
    check_tip_length,
)
from ..validation import resolve_options as merge_options
from .gamma import check_gamma
from .unloading import DEFAULT_FIT_RANGE, check_fit_range

__all__ = ["OliverPharrOptions", "check_beta", "check_epsilon", "resolve_options"]

#: King's beta is refused outside this range (it is 1 to 1.07 for real tips).
BETA_RANGE = (0.8, 1.3)


def check_epsilon(epsilon: Any) -> float | str:
    """0.5 <= epsilon <= 1 (0.75 for a paraboloid), or ``"auto"`` (from the fitted m)."""
    if isinstance(epsilon, str):
        if epsilon.strip().lower() != "auto":
            raise ValueError(f"epsilon must be a number or 'auto' (from m), got {epsilon!r}")
        return "auto"
    value = as_float(epsilon, "epsilon")
    if not 0.5 <= value <= 1.0:
        raise ValueError(f"epsilon must be between 0.5 and 1 (0.75 for a paraboloid), "
                         f"got {value}")
    return value


def check_beta(beta: Any) -> float | None:
    """None (the tip's default) or King's beta within :data:`BETA_RANGE`."""
    if beta is None:
        return None
    value = as_float(beta, "beta")
    if not BETA_RANGE[0] <= value <= BETA_RANGE[1]:
        raise ValueError(f"beta must be between {BETA_RANGE[0]} and {BETA_RANGE[1]}, "
                         f"got {value}")
    return value


def _fractions(fit_range: Any) -> Any:
    """A pair's entries as numbers (strings and booleans refused, as everywhere); other
    shapes are left to :func:`check_fit_range`'s message."""
    if isinstance(fit_range, (tuple, list)) and len(fit_range) == 2:
        return tuple(as_float(value, "fit_range", finite=False) for value in fit_range)
    return fit_range


def _check_indenter(indenter: Any) -> Indenter:
    from ..indentation import resolve_indenter

    return resolve_indenter(indenter)


@dataclass(frozen=True)
class OliverPharrOptions(OptionsMixin):
    """How unloadings are turned into stiffness, contact depth and modulus.

    Checked on construction (a bad value is a one-line ValueError naming it).

    Attributes
    ----------
    gamma : {"refined", "hbp"} or float
        The factor used for ``E_GPa``: the refined model's for the actual tip at the
        measured hc (default), Hay-Bolshakov-Pharr's cone value, or a number (1: none).
    bluntness_nm : float or None
        Tip bluntness d: the refined gamma is then the exact blunted Berkovich's at hc/d
        (else the ideal pyramid's).
    tip : Tip, tip name or None
        The tip (default: ideal Berkovich pyramid, or the exact blunted Berkovich with
        ``bluntness_nm``).
    indenter : Indenter
        Tip material (a preset name or its dict is accepted; default diamond).
    beta : float or None
        Shape factor (default 1.034 for Berkovich, 1.012 Vickers, 1 axisymmetric tips).
    epsilon : float or "auto"
        0.75 (paraboloid), or ``"auto"``: Pharr-Bolshakov's from the fitted m.
    fit_range : (float, float)
        Fractions of Pmax bounding the fitted unloading (default 0.20, 0.95).
    drift : {False, "auto", True}
        Thermal drift: False takes the depths as the file gives them; ``"auto"`` or True
        run :func:`nanoindent_ase.io.prepare.correct_thermal_drift`.
    """

    gamma: float | str = "refined"
    bluntness_nm: float | None = None
    tip: Tip | None = None
    indenter: Indenter = Indenter.diamond()
    beta: float | None = None
    epsilon: float | str = 0.75
    fit_range: tuple[float, float] = DEFAULT_FIT_RANGE
    drift: bool | str = False

    def __post_init__(self) -> None:
        tip = None if self.tip is None else as_tip(self.tip)
        bluntness = check_length_nm(self.bluntness_nm, "bluntness_nm", allow_none=True)
        if tip is not None and bluntness is not None:
            check_tip_length(tip, bluntness)  # not one the gamma would silently ignore
        checked = {
            "gamma": check_gamma(self.gamma),
            "bluntness_nm": bluntness,
            "tip": tip,
            "indenter": _check_indenter(self.indenter),
            "beta": check_beta(self.beta),
            "epsilon": check_epsilon(self.epsilon),
            "fit_range": check_fit_range(_fractions(self.fit_range)),
            "drift": check_drift(self.drift),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    def to_dict(self) -> dict:
        """Plain values (JSON-ready): the tip by its name, the indenter as its dict
        (:meth:`from_dict` reads them back)."""
        return {
            "gamma": self.gamma,
            "bluntness_nm": self.bluntness_nm,
            "tip": None if self.tip is None else self.tip.label(),
            "indenter": self.indenter.to_dict(),
            "beta": self.beta,
            "epsilon": self.epsilon,
            "fit_range": list(self.fit_range),
            "drift": self.drift,
        }


def resolve_options(options: OliverPharrOptions | None, overrides: dict, where: str,
                    own: tuple[str, ...] = ()) -> OliverPharrOptions:
    """``options`` (default ``OliverPharrOptions()``) with the keyword ``overrides`` applied
    (:func:`nanoindent_ase.validation.resolve_options`; an unknown name is a one-line
    TypeError listing the valid ones)."""
    return merge_options(OliverPharrOptions, options, overrides, where, own)
