"""Fitting the refined model to measured curves: tip bluntness ``d`` and modulus ``E*``.

``fit_bluntness(curve, material, tangential=True, method="pointwise"|"global")`` and
``fit_modulus(curve, bluntness_nm, ...)``; see :mod:`.bluntness` and :mod:`.modulus`;
the preparation and window options both share in :class:`CurveOptions` (:mod:`.options`);
batches over files and folders in :mod:`.batch`.
"""

from .bluntness import (
    BluntnessFit,
    PointwiseBluntness,
    fit_bluntness,
    limit_displacement,
    pointwise_bluntness,
)
from .core import HertzFit, fit_hertz
from .modulus import ModulusFit, fit_modulus
from .options import CurveOptions
from .p0 import fit_p0_model
from .prepare import PreparedCurve, prepare_curve
from .quality import FitQualityWarning
from .results import FitResult

__all__ = ["BluntnessFit", "PointwiseBluntness", "fit_bluntness", "limit_displacement",
           "pointwise_bluntness", "HertzFit", "fit_hertz", "ModulusFit", "fit_modulus",
           "CurveOptions", "FitResult", "fit_p0_model", "PreparedCurve", "prepare_curve",
           "FitQualityWarning"]
