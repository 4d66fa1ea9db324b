"""Oliver-Pharr analysis of measured unloadings and CSM stiffness, with calibration of the
frame compliance and the tip-area function, and the refined model's TD correction gamma.

Units: nm, mN, GPa, s. Entry points: :func:`oliver_pharr`, :func:`calibrate`,
:class:`OliverPharrOptions` (the choices both share), :class:`Calibration`,
:class:`OliverPharrResult`.
"""

from .analysis import oliver_pharr
from .area import BERKOVICH_C0, AreaFunction, fit_area_function, ideal_area_function
from .calibration import Calibration
from .calibration_fit import calibrate
from .gamma import GammaModel, hbp_gamma
from .options import OliverPharrOptions
from .results import CsmProfile, CycleResult, OliverPharrResult
from .unloading import DEFAULT_FIT_RANGE, UnloadingFit, epsilon_from_m, fit_unloading

__all__ = [
    "BERKOVICH_C0",
    "DEFAULT_FIT_RANGE",
    "AreaFunction",
    "Calibration",
    "CsmProfile",
    "CycleResult",
    "GammaModel",
    "OliverPharrOptions",
    "OliverPharrResult",
    "UnloadingFit",
    "calibrate",
    "epsilon_from_m",
    "fit_area_function",
    "fit_unloading",
    "hbp_gamma",
    "ideal_area_function",
    "oliver_pharr",
]
