"""What a screening run computes for every item: the validated, picklable settings.

Every argument is checked here, through :mod:`nanoindent_ase.validation`, before any
database is opened or any worker process started, so a bad value (``tol=0``, a zero
surface normal, depths in metres) fails at once with a one-line ``ValueError`` instead of
as one failed row per item. :class:`ScreenSettings` is the one object a run is described
by: ``screen(items, settings=make_settings(...))``, or the same names as keywords
(``screen(items, bluntness_nm=30, depth_nm=[10, 20])``), or an object with keyword
overrides (``screen(items, settings=s, tol=1e-3)``); :func:`resolve_settings` merges them.
"""

from __future__ import annotations

import hashlib
import json
import warnings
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
    check_tip_length,
    check_tol,
    check_vector3,
    refuse_unknown,
)

__all__ = ["SCHEMA_VERSION", "SETTING_NAMES", "ScreenSettings", "make_settings",
           "resolve_settings"]

#: Bumped when the meaning of a stored row or of its key changes; part of every key.
#: Version 2: the key holds the item's label as well as its tensor (distinct items that
#: share a tensor get their own rows), and bad items are keyed by their content.
SCHEMA_VERSION = 2


@dataclass(frozen=True)
class ScreenSettings:
    """What is computed for every item (picklable; sent to the workers with each chunk).

    Made by :func:`make_settings`, which checks every value.

    Attributes
    ----------
    bluntness_nm : float or None
        Tip bluntness ``d`` (None for self-similar tips).
    depths_nm : tuple of float
        The requested depths; the key-value pairs refer to the largest, ``hmax_nm``.
    curve_depths_nm : tuple of float
        ``depths_nm`` plus ``n_points`` equally spaced depths up to ``hmax`` and
        ``hmax - final_depth_nm``: the depths of the curves stored in ``data``.
    final_depth_nm : float
        Final (residual) depth of the unloading; the bias is evaluated at
        ``hmax - final_depth_nm``.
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
    n_points : int
        Equally spaced depths of the stored curves (part of ``curve_depths_nm``).
    """

    bluntness_nm: float | None
    depths_nm: tuple
    curve_depths_nm: tuple
    final_depth_nm: float
    tip: Tip
    indenter: Indenter
    method: str
    tol: float
    surface_normal: tuple | None
    anisotropic: bool = False
    tip_azimuth_deg: float = 0.0
    n_points: int = 12

    @cached_property
    def text(self) -> str:
        """The settings as canonical JSON (part of every item key)."""
        return json.dumps(self.fingerprint(), sort_keys=True)

    @cached_property
    def identifier(self) -> str:
        """Short id of the settings, the ``settings`` key-value pair of every row; the
        settings themselves (:meth:`to_dict`) are in the database metadata under
        ``screen_settings``."""
        return "s" + hashlib.sha1(self.text.encode()).hexdigest()[:10]

    @property
    def hmax_nm(self) -> float:
        """The largest requested depth (nm)."""
        return float(max(self.depths_nm))

    def fingerprint(self) -> dict:
        """What the item keys depend on, as the plain dict that is hashed into them.

        Its short names are those of schema version 2 and are never renamed (``hf`` is
        the final depth): renaming one would change every key, and a database written
        before would be screened again instead of resumed.
        """
        ind = self.indenter
        out = {
            "v": SCHEMA_VERSION, "d": self.bluntness_nm, "h": list(self.depths_nm),
            "curve": list(self.curve_depths_nm), "hf": self.final_depth_nm,
            "tip": self.tip.label(),
            "indenter": [ind.name, float(ind.E_GPa), float(ind.poisson)],
            "method": self.method, "tol": self.tol,
            "normal": None if self.surface_normal is None else list(self.surface_normal),
        }
        if self.anisotropic:  # only then: the keys of isotropic runs stay what they were
            out["anisotropic"] = [True, self.tip_azimuth_deg]
        return out

    def options(self) -> dict:
        """The keywords of :func:`make_settings` that give these settings back."""
        return {
            "bluntness_nm": self.bluntness_nm, "depth_nm": list(self.depths_nm),
            "tip": self.tip, "indenter": self.indenter, "method": self.method,
            "tol": self.tol, "n_points": self.n_points, "final_depth_nm": self.final_depth_nm,
            "surface_normal": self.surface_normal, "anisotropic": self.anisotropic,
            "tip_azimuth_deg": self.tip_azimuth_deg,
        }

    def replace(self, **overrides: Any) -> ScreenSettings:
        """These settings with some of :func:`make_settings`' keywords changed (checked)."""
        return resolve_settings(self, overrides, "ScreenSettings.replace")

    def to_dict(self) -> dict:
        """Plain values (JSON-ready) under :func:`make_settings`' names: the tip by its
        name, the indenter as its dict. What the database metadata records."""
        out = self.options()
        out["tip"] = self.tip.label()
        out["indenter"] = self.indenter.to_dict()
        if self.surface_normal is not None:
            out["surface_normal"] = list(self.surface_normal)
        return out

    @classmethod
    def from_dict(cls, data: Any) -> ScreenSettings:
        """Inverse of :meth:`to_dict`. Also reads the :meth:`fingerprint` form that
        databases written before the ``final_depth_nm`` rename hold in their metadata."""
        if not isinstance(data, dict):
            raise ValueError(f"screening settings must be a dict, got {type(data).__name__}")
        if "v" in data:
            return _from_fingerprint(data)
        return resolve_settings(None, dict(data), "ScreenSettings.from_dict")


def _from_fingerprint(data: dict) -> ScreenSettings:
    """Settings from a schema-2 fingerprint (``n_points`` recovered from its curve)."""
    if data.get("v") != SCHEMA_VERSION:
        raise ValueError(f"screening settings of schema version {data.get('v')!r}; this "
                         f"version reads {SCHEMA_VERSION}")
    missing = [key for key in ("d", "h", "curve", "hf", "tip", "indenter", "method", "tol",
                               "normal") if key not in data]
    if missing:
        raise ValueError(f"screening settings of schema version {SCHEMA_VERSION} lack "
                         f"{', '.join(missing)}")
    name, E, nu = data["indenter"]
    anisotropic, azimuth = data.get("anisotropic", [False, 0.0])
    common = dict(bluntness_nm=data["d"], depth_nm=data["h"], tip=data["tip"],
                  indenter=Indenter(name, E, nu), method=data["method"], tol=data["tol"],
                  final_depth_nm=data["hf"], surface_normal=data["normal"],
                  anisotropic=anisotropic, tip_azimuth_deg=azimuth)
    for n_points in range(3, len(data["curve"]) + 1):
        settings = make_settings(n_points=n_points, **common)
        if settings.fingerprint() == data:
            return settings
    raise ValueError("screening settings whose curve depths no n_points reproduces")


def _tip(tip: Any) -> Tip:
    if tip is None:
        return BluntedBerkovich()
    if isinstance(tip, str):
        return tip_from_name(tip)
    if not isinstance(tip, Tip):
        raise ValueError(f"tip must be a Tip or a tip name, got {tip!r}")
    return tip


def make_settings(*, bluntness_nm, depth_nm, tip=None, indenter=None, method="auto",
                  tol=1e-4, n_points=12, final_depth_nm=None, surface_normal=None,
                  anisotropic=False, tip_azimuth_deg=0.0, hf_nm=None) -> ScreenSettings:
    """Validate and normalise the screening settings.

    Parameters
    ----------
    bluntness_nm : float or None
        Tip bluntness d (nm); None for self-similar tips and for a tip that carries its
        radius (``"sphere:500"``: taken from the tip; a different value is refused).
    depth_nm : float or sequence of float
        The requested depths (nm); the largest is ``hmax``.
    tip : Tip or str, optional
        Default the paper's blunted Berkovich.
    indenter : Indenter, str or dict, optional
        Default diamond.
    method, tol
        As for ``load_curve``.
    n_points : int
        Equally spaced depths up to ``hmax`` in the stored curves.
    final_depth_nm : float, optional
        Final (residual) depth of the unloading (nm), ``0 <= final_depth_nm < hmax``; the
        modulus bias is evaluated at ``hmax - final_depth_nm``. Default 0.
    surface_normal : 3 floats, optional
        Surface normal for the Vlassak-Nix indentation modulus.
    anisotropic : bool
        The refined model on the crystal face (the BEM, one item per task).
    tip_azimuth_deg : float
        The tip's azimuth on the face (anisotropic only).
    hf_nm : float, optional
        The name of ``final_depth_nm`` before issue 14; accepted with a
        DeprecationWarning. Giving both is a TypeError.

    Returns
    -------
    ScreenSettings

    Raises
    ------
    ValueError
        For any bad value, naming the parameter and the value.
    TypeError
        Both ``final_depth_nm`` and its old name ``hf_nm``.
    """
    final_name = "final_depth_nm"
    if hf_nm is not None and final_depth_nm is not None:
        raise TypeError(f"make_settings() got final_depth_nm={final_depth_nm!r} and its old "
                        f"name hf_nm={hf_nm!r}; give final_depth_nm only")
    if final_depth_nm is None:
        final_depth_nm = 0.0
    if hf_nm is not None:
        warnings.warn("hf_nm is now final_depth_nm", DeprecationWarning, stacklevel=2)
        final_depth_nm, final_name = hf_nm, "hf_nm"
    tip = _tip(tip)
    depths = check_lengths_nm(depth_nm, "depth_nm")
    needs_d = getattr(tip, "has_length_parameter", True)
    bluntness = check_length_nm(bluntness_nm, "bluntness_nm",
                                allow_none=not needs_d or tip.characteristic_length_nm(None)
                                is not None)
    bluntness = check_tip_length(tip, bluntness)  # a sphere's radius, not a second d
    method = check_method(method)
    tol = check_tol(tol)
    n_points = check_n_points(n_points, minimum=3)
    hmax = float(depths.max())
    final = as_float(final_depth_nm, final_name)
    if not 0.0 <= final < hmax:
        raise ValueError(f"{final_name} must be in [0, hmax) = [0, {hmax:g}) nm, got "
                         f"{final_depth_nm!r}")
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
    curve = np.unique(np.round(np.concatenate([grid, depths, [hmax - final]]), 12))
    curve = curve[curve > 0]
    return ScreenSettings(bluntness, tuple(float(x) for x in depths),
                          tuple(float(x) for x in curve), final, tip,
                          resolve_indenter(indenter), method, tol, normal, anisotropic,
                          azimuth, n_points)


#: The keywords of :func:`make_settings` (``hf_nm`` is the deprecated ``final_depth_nm``).
SETTING_NAMES = ("bluntness_nm", "depth_nm", "tip", "indenter", "method", "tol", "n_points",
                 "final_depth_nm", "surface_normal", "anisotropic", "tip_azimuth_deg")


def resolve_settings(settings: ScreenSettings | None, overrides: dict, where: str,
                     own: tuple[str, ...] = ()) -> ScreenSettings:
    """``settings`` with the keyword ``overrides`` (names of :func:`make_settings`) applied.

    Parameters
    ----------
    settings : ScreenSettings or None
        None: the overrides must then name at least ``bluntness_nm`` and ``depth_nm``.
    overrides : dict
    where : str
        The calling function's name, for the errors.
    own : tuple of str
        The caller's own keywords, listed with the setting names in the error.

    Raises
    ------
    TypeError
        An unknown keyword, a missing required one, or ``settings`` that is not a
        ScreenSettings (one line, listing the valid names).
    ValueError
        A bad value (see :func:`make_settings`).
    """
    refuse_unknown({n for n in overrides if n != "hf_nm"}, SETTING_NAMES, where, own)
    if settings is None:
        missing = [n for n in ("bluntness_nm", "depth_nm") if n not in overrides]
        if missing:
            raise TypeError(f"{where}() needs settings= or the keyword(s) "
                            f"{' and '.join(missing)}")
        return make_settings(**overrides)
    if not isinstance(settings, ScreenSettings):
        raise TypeError(f"{where}() settings must be a ScreenSettings (make_settings(...)), "
                        f"got {settings!r}")
    if not overrides:
        return settings
    options = settings.options()
    if "hf_nm" in overrides:
        options.pop("final_depth_nm")
    return make_settings(**{**options, **overrides})
