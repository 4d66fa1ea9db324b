"""What a screening run computes for every item: the validated, picklable settings.

Every argument is checked here, through :mod:`nanoindent_ase.validation`, before any
database is opened or any worker process started, so a bad value (``tol=0``, a zero
surface normal, depths in metres) fails at once with a one-line ``ValueError`` instead of
as one failed row per item.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from ..indentation import resolve_indenter
from ..materials import Indenter
from ..tips import BluntedBerkovich, Tip, tip_from_name
from ..validation import (
    as_bool,
    as_float,
    check_length_nm,
    check_lengths_nm,
    check_method,
    check_n_points,
    check_tol,
    check_vector3,
)

__all__ = ["SCHEMA_VERSION", "ScreenSettings", "make_settings"]

#: Bumped when the meaning of a stored row or of its key changes; part of every key.
#: Version 2: the key holds the item's label as well as its tensor (distinct items that
#: share a tensor get their own rows), and bad items are keyed by their content.
SCHEMA_VERSION = 2


@dataclass(frozen=True)
class ScreenSettings:
    """What is computed for every item (picklable; sent to the workers with each chunk).

    Attributes
    ----------
    bluntness_nm : float or None
        Tip bluntness ``d`` (None for self-similar tips).
    depths_nm : tuple of float
        The requested depths; the key-value pairs refer to the largest, ``hmax_nm``.
    curve_depths_nm : tuple of float
        ``depths_nm`` plus ``n_points`` equally spaced depths up to ``hmax`` and
        ``hmax - hf``: the depths of the curves stored in ``data``.
    hf_nm : float
        Final depth of the unloading; the bias is evaluated at ``hmax - hf``.
    tip : Tip
    indenter : Indenter
    method : str
        One of :data:`nanoindent_ase.validation.METHODS`.
    tol : float
        Relative tolerance on P0.
    surface_normal : tuple of float or None
        Surface normal for the anisotropic (Vlassak-Nix) indentation modulus.
    anisotropic : bool
        Solve the refined model on the crystal face itself (``load_curve(...,
        anisotropic=True)``); the rows then carry ``model_error``, the difference to the
        isotropic approximation. The face is ``surface_normal`` ((001) when None).
    tip_azimuth_deg : float
        The tip's azimuth on the face (anisotropic only).
    """

    bluntness_nm: float | None
    depths_nm: tuple
    curve_depths_nm: tuple
    hf_nm: float
    tip: Tip
    indenter: Indenter
    method: str
    tol: float
    surface_normal: tuple | None
    anisotropic: bool = False
    tip_azimuth_deg: float = 0.0

    @cached_property
    def text(self) -> str:
        """The settings as canonical JSON (part of every item key)."""
        return json.dumps(self.fingerprint(), sort_keys=True)

    @cached_property
    def identifier(self) -> str:
        """Short id of the settings, the ``settings`` key-value pair of every row; the full
        settings are in the database metadata under ``screen_settings``."""
        return "s" + hashlib.sha1(self.text.encode()).hexdigest()[:10]

    @property
    def hmax_nm(self) -> float:
        """The largest requested depth (nm)."""
        return float(max(self.depths_nm))

    def fingerprint(self) -> dict:
        """The settings as a plain JSON-able dict (what the key depends on)."""
        ind = self.indenter
        out = {
            "v": SCHEMA_VERSION, "d": self.bluntness_nm, "h": list(self.depths_nm),
            "curve": list(self.curve_depths_nm), "hf": self.hf_nm, "tip": self.tip.label(),
            "indenter": [ind.name, float(ind.E_GPa), float(ind.poisson)],
            "method": self.method, "tol": self.tol,
            "normal": None if self.surface_normal is None else list(self.surface_normal),
        }
        if self.anisotropic:  # only then: the keys of isotropic runs stay what they were
            out["anisotropic"] = [True, self.tip_azimuth_deg]
        return out


def _tip(tip: Any) -> Tip:
    if tip is None:
        return BluntedBerkovich()
    if isinstance(tip, str):
        return tip_from_name(tip)
    if not isinstance(tip, Tip):
        raise ValueError(f"tip must be a Tip or a tip name, got {tip!r}")
    return tip


def make_settings(*, bluntness_nm, depth_nm, tip=None, indenter=None, method="auto",
                  tol=1e-4, n_points=12, hf_nm=0.0, surface_normal=None, anisotropic=False,
                  tip_azimuth_deg=0.0) -> ScreenSettings:
    """Validate and normalise the screening settings.

    Parameters are those of :func:`nanoindent_ase.screening.screen`.

    Returns
    -------
    ScreenSettings

    Raises
    ------
    ValueError
        For any bad value, naming the parameter and the value.
    """
    tip = _tip(tip)
    depths = check_lengths_nm(depth_nm, "depth_nm")
    needs_d = getattr(tip, "has_length_parameter", True)
    bluntness = check_length_nm(bluntness_nm, "bluntness_nm", allow_none=not needs_d)
    method = check_method(method)
    tol = check_tol(tol)
    n_points = check_n_points(n_points, minimum=3)
    hmax = float(depths.max())
    hf = as_float(hf_nm, "hf_nm")
    if not 0.0 <= hf < hmax:
        raise ValueError(f"hf_nm must be in [0, hmax) = [0, {hmax:g}) nm, got {hf_nm!r}")
    anisotropic = as_bool(anisotropic, "anisotropic")
    azimuth = as_float(tip_azimuth_deg, "tip_azimuth_deg")
    if anisotropic and method not in ("auto", "bem"):
        raise ValueError(f"method={method!r} cannot solve on a crystal: anisotropic=True "
                         "needs method 'auto' or 'bem'")
    if not anisotropic and azimuth != 0.0:
        raise ValueError(f"tip_azimuth_deg={tip_azimuth_deg!r} needs anisotropic=True")
    if anisotropic and surface_normal is None:
        surface_normal = (0.0, 0.0, 1.0)
    normal = None
    if surface_normal is not None:
        normal = tuple(float(c) for c in check_vector3(surface_normal, "surface_normal"))
    grid = np.linspace(hmax / n_points, hmax, n_points)
    curve = np.unique(np.round(np.concatenate([grid, depths, [hmax - hf]]), 12))
    curve = curve[curve > 0]
    return ScreenSettings(bluntness, tuple(float(x) for x in depths),
                          tuple(float(x) for x in curve), hf, tip,
                          resolve_indenter(indenter), method, tol, normal, anisotropic,
                          azimuth)
