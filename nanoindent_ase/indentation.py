"""From a crystal to its indentation: the public physical API in nm, mN and GPa.

This module joins the materials layer (elastic constants, indenter, anisotropic
indentation modulus) to the model layer (load curves, stiffness, bias). The TD term uses
the isotropic (Voigt-Reuss-Hill) Poisson ratio of the crystal even when the reduced
modulus comes from the anisotropic indentation modulus: the refined model of the paper is
isotropic, and only the leading normal term is corrected for anisotropy.

With ``anisotropic=True``, :func:`load_curve` solves the refined model on the crystal face
itself (:class:`~nanoindent_ase.model.Substrate`: normal and TD kernels from the crystal's
surface Green's tensor, load scale the Vlassak-Nix modulus ``M``) and reports the model
error of the isotropic approximation (``M`` plus the VRH Poisson ratio in the TD term).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from .materials import ElasticConstants, Indenter, plane_strain_modulus, resolve_material
from .model import (
    LoadCurve,
    ModelValidityWarning,
    P0Model,
    Substrate,
    load_and_stiffness,
    load_curve_from_modulus,
    solve_sweep,
)
from .model.curves import curve_depths
from .tips import BluntedBerkovich, Paraboloid, Sphere, Tip
from .validation import (
    as_bool,
    as_float,
    check_length_nm,
    check_lengths_nm,
    check_method,
    check_tol,
    check_vector3,
)

__all__ = ["resolve_material", "resolve_indenter", "SampleModuli", "sample_moduli", "load_curve",
           "AnisotropicLoadCurve"]

#: ``LoadCurve.method`` of a curve solved on the crystal's own kernels.
ANISOTROPIC_METHOD = "bem-anisotropic"
#: ``method`` of an anisotropic curve for which ``method="auto"`` kept the isotropic
#: approximation because its measured error bound meets ``tol``.
APPROXIMATION_METHOD = "isotropic-approximation"

#: Above this E_s/E_i the indenter's own tangential displacements are no longer negligible.
RIGID_TIP_RATIO = 0.25


def resolve_indenter(indenter: Any) -> Indenter:
    """An :class:`Indenter` from None (diamond), an Indenter, a preset name or its dict."""
    if indenter is None:
        return Indenter.diamond()
    if isinstance(indenter, Indenter):
        return indenter
    if isinstance(indenter, str):
        return Indenter.from_name(indenter)
    if isinstance(indenter, dict):
        return Indenter.from_dict(indenter)
    choices = ", ".join(Indenter.choices())
    raise ValueError(f"indenter must be an Indenter, a preset name ({choices}) or "
                     f"{{'name', 'E_GPa', 'poisson'}}, got {indenter!r}")


@dataclass(frozen=True)
class SampleModuli:
    """The moduli of a sample under an indenter, in GPa.

    ``indentation_modulus_GPa`` is Vlassak-Nix's M for ``surface_normal`` when one is given
    (else the isotropic ``E/(1 - nu^2)``); ``reduced_modulus_GPa`` includes the tip.
    """

    name: str | None
    E_GPa: float
    poisson: float
    indentation_modulus_GPa: float
    reduced_modulus_GPa: float
    surface_normal: tuple | None
    zener_ratio: float | None
    indenter: str

    def to_dict(self) -> dict:
        """Plain JSON types."""
        return {
            "name": self.name, "E_GPa": self.E_GPa, "poisson": self.poisson,
            "indentation_modulus_GPa": self.indentation_modulus_GPa,
            "reduced_modulus_GPa": self.reduced_modulus_GPa,
            "surface_normal": None if self.surface_normal is None else list(self.surface_normal),
            "zener_ratio": self.zener_ratio, "indenter": self.indenter,
        }


    @classmethod
    def from_dict(cls, data: dict) -> "SampleModuli":
        """Inverse of :meth:`to_dict`."""
        normal = data.get("surface_normal")
        return cls(data.get("name"), float(data["E_GPa"]), float(data["poisson"]),
                   float(data["indentation_modulus_GPa"]), float(data["reduced_modulus_GPa"]),
                   None if normal is None else tuple(float(c) for c in normal),
                   data.get("zener_ratio"), data["indenter"])


def sample_moduli(material: Any, *, indenter: Any = None,
                  surface_normal: Any = None) -> SampleModuli:
    """VRH E and nu, the indentation modulus and the reduced modulus of a sample.

    ``material``: anything :func:`resolve_material` takes. ``surface_normal``: the
    Vlassak-Nix indentation modulus of that surface; None uses the isotropic VRH
    ``E/(1 - nu^2)``.
    """
    constants = resolve_material(material)
    tip = resolve_indenter(indenter)
    bounds = constants.vrh
    E, nu = float(bounds.youngs), float(bounds.poisson)
    if surface_normal is None:
        M = plane_strain_modulus(E, nu)
        normal = None
    else:
        normal = tuple(float(c) for c in check_vector3(surface_normal, "surface_normal"))
        M = constants.indentation_modulus(normal)
    reduced = tip.reduced_modulus_from_plane_strain(M)
    return SampleModuli(constants.name, float(E), float(nu), float(M), float(reduced), normal,
                        constants.zener_ratio, tip.name)


def load_curve(
    material: Any,
    *,
    bluntness_nm: float | None,
    depth_nm: Any,
    indenter: Any = None,
    tangential: bool = True,
    method: str = "auto",
    tip: Tip | None = None,
    tol: float = 1e-4,
    n_points: int = 50,
    surface_normal: Any = None,
    progress: bool = False,
    anisotropic: bool = False,
    tip_azimuth_deg: float = 0.0,
) -> LoadCurve:
    """Elastic loading curve of a crystal under a blunted Berkovich (or other) tip.

    Parameters
    ----------
    material : str, ElasticConstants, ElasticTensor, Structure, Atoms or MP document
        The sample (names are looked up in ``data/materials.json``, e.g. ``"LiF"``,
        ``"LiF-paper"``).
    bluntness_nm : float
        Tip bluntness ``d`` in nm.
    depth_nm : float or array
        Maximum depth in nm (then ``n_points`` depths) or the depths themselves.
    indenter : Indenter or str, optional
        Default diamond (1141 GPa, 0.07); ``"paper"`` is the paper's 1143 GPa / 0.072.
    tangential : bool
        Refined model with tangential displacements (True) or without.
    method : {"auto", "table", "formula", "bem", "paper"}
        How P0 is computed; "auto" picks the cheapest that meets ``tol``.
    surface_normal : 3-vector, optional
        Use the anisotropic indentation modulus for this surface; default the isotropic
        VRH ``E/(1 - nu^2)`` (with ``anisotropic=True`` the default face is (001)).
    anisotropic : bool
        Solve the refined model on the crystal face itself (kernels from the crystal's
        surface Green's tensor; ``method`` must be "auto" or "bem"). Needs the elastic
        constants of a crystal: an isotropic preset such as ``"LiF-paper"`` is refused.
    tip_azimuth_deg : float
        The tip's azimuth on the face, in degrees (anisotropic only; the convention is in
        :mod:`nanoindent_ase.model.substrate`: at 0 the first Berkovich face normal points
        along [100] on (001) and (011)).

    Returns
    -------
    LoadCurve
        ``depth_nm``, ``load_mN``, ``stiffness_mN_per_nm``, the method and error estimate;
        with ``anisotropic=True`` an :class:`AnisotropicLoadCurve` (method
        ``"bem-anisotropic"``) that also carries ``model_error``.
    """
    _reject_unit_confusion(bluntness_nm, depth_nm)
    if as_bool(anisotropic, "anisotropic"):
        return _anisotropic_curve(
            material, bluntness_nm=bluntness_nm, depth_nm=depth_nm, indenter=indenter,
            tangential=tangential, method=method, tip=tip, tol=tol, n_points=n_points,
            surface_normal=(0.0, 0.0, 1.0) if surface_normal is None else surface_normal,
            tip_azimuth_deg=tip_azimuth_deg)
    if as_float(tip_azimuth_deg, "tip_azimuth_deg") != 0.0:
        raise ValueError(f"tip_azimuth_deg={tip_azimuth_deg!r} needs anisotropic=True (the "
                         "isotropic model does not see the tip's orientation)")
    moduli = sample_moduli(material, indenter=indenter, surface_normal=surface_normal)
    _warn_stiff_sample(moduli.E_GPa, resolve_indenter(indenter), stacklevel=3)
    return load_curve_from_modulus(
        moduli.reduced_modulus_GPa, moduli.poisson, bluntness_nm=bluntness_nm,
        depth_nm=depth_nm, tip=tip or BluntedBerkovich(), tangential=tangential, method=method,
        tol=tol, n_points=n_points, material=moduli.name, indenter=moduli.indenter,
        progress=progress,
    )


def _reject_unit_confusion(bluntness_nm: Any, depth_nm: Any) -> None:
    """Catch lengths given in metres where nm are expected, and strings for numbers."""
    check_length_nm(bluntness_nm, "bluntness_nm", allow_none=True)
    check_lengths_nm(depth_nm, "depth_nm", allow_zero=True)


def _warn_stiff_sample(E_GPa: float, indenter: Indenter, stacklevel: int) -> None:
    if math.isfinite(indenter.E_GPa) and E_GPa / indenter.E_GPa > RIGID_TIP_RATIO:
        warnings.warn(
            f"E_s/E_i = {E_GPa / indenter.E_GPa:.2f} is not small: the model neglects "
            "the indenter's own tangential displacements", ModelValidityWarning,
            stacklevel=stacklevel)


@dataclass(frozen=True)
class AnisotropicLoadCurve(LoadCurve):
    """A :class:`LoadCurve` solved on a crystal face, with the isotropic approximation's error.

    ``P0`` and ``load_mN`` share the scale of eq. 17 with ``E*`` from the face's
    Vlassak-Nix modulus (``reduced_modulus_GPa``); ``poisson`` is the VRH one of the
    isotropic approximation.

    Attributes
    ----------
    model_error : float
        ``P0_crystal / P0_isotropic - 1`` at the deepest depth: the relative load error of
        the isotropic approximation (the VN modulus ``M`` plus the isotropic refined model at
        the VRH Poisson ratio), from this curve's own sweep against the isotropic P0 model
        (``method="auto"``, same ``tol``) at the same ``h/d``.
    modulus_GPa : float
        Vlassak-Nix indentation modulus ``M`` of the face.
    surface_normal : tuple of 3 floats
    tip_azimuth_deg : float
    """

    model_error: float = float("nan")
    modulus_GPa: float = float("nan")
    surface_normal: tuple = (0.0, 0.0, 1.0)
    tip_azimuth_deg: float = 0.0

    def to_dict(self) -> dict:
        out = super().to_dict()
        out["surface_normal"] = list(self.surface_normal)
        return out

    @classmethod
    def from_dict(cls, data: dict) -> AnisotropicLoadCurve:
        curve = super().from_dict(data)
        assert isinstance(curve, AnisotropicLoadCurve)
        normal = tuple(float(c) for c in check_vector3(curve.surface_normal, "surface_normal"))
        object.__setattr__(curve, "surface_normal", normal)
        return curve


def crystal_constants(material: Any) -> ElasticConstants:
    """The elastic constants of a crystal, refusing an isotropic preset (no crystal tensor)."""
    constants = resolve_material(material)
    if constants.is_isotropic():
        label = constants.name or (material if isinstance(material, str) else "the material")
        raise ValueError(f"anisotropic=True needs a crystal's elastic constants, but {label!r} "
                         "is isotropic (a preset with E and nu only, e.g. 'LiF-paper': give "
                         "the crystal, e.g. 'LiF', or use anisotropic=False)")
    return constants


def _anisotropic_curve(material: Any, *, bluntness_nm: float | None, depth_nm: Any,
                       indenter: Any, tangential: bool, method: str, tip: Tip | None,
                       tol: float, n_points: int, surface_normal: Any,
                       tip_azimuth_deg: Any) -> AnisotropicLoadCurve:
    """``load_curve(..., anisotropic=True)``: eq. 17 on the crystal's kernels."""
    if check_method(method) not in ("auto", "bem"):
        raise ValueError(f"method={method!r} cannot solve on a crystal: anisotropic=True "
                         "needs method 'auto' or 'bem'")
    tol = check_tol(tol)
    tangential = as_bool(tangential, "tangential")
    constants = crystal_constants(material)
    indenter_obj = resolve_indenter(indenter)
    tip_obj = tip or BluntedBerkovich()
    depth, h_over_d, notes = curve_depths(tip_obj, depth_nm, n_points, bluntness_nm,
                                          stacklevel=5)
    bounds = constants.vrh
    _warn_stiff_sample(float(bounds.youngs), indenter_obj, stacklevel=4)
    substrate = Substrate.anisotropic(constants.voigt_GPa, surface_normal, tip_azimuth_deg)
    M = float(substrate.modulus_GPa or 0.0)
    reduced = indenter_obj.reduced_modulus_from_plane_strain(M)
    nu = float(bounds.poisson)
    deepest = float(h_over_d.max())
    isotropic = P0Model.create(tip_obj, nu, tangential=tangential, method="auto", tol=tol,
                               h_over_d_max=deepest, h_over_d_min=float(h_over_d.min()))
    bound = _isotropic_error_bound(tip_obj, constants.zener_ratio)
    curve_method = ANISOTROPIC_METHOD
    if method == "auto" and bound is not None and bound <= tol:
        # The measured bound of the isotropic approximation meets tol: keep it (cheap).
        evaluation = isotropic.evaluate(h_over_d)
        P0, error = np.asarray(evaluation.P0, dtype=float), float(evaluation.error_estimate)
        load, stiffness = load_and_stiffness(tip_obj, depth, bluntness_nm, reduced, evaluation)
        model_error, curve_method = bound, APPROXIMATION_METHOD
        notes.append(f"isotropic approximation (VN modulus {M:.4g} GPa + VRH nu {nu:.3f}) "
                     f"kept: its measured error bound {bound:.1e} for a Zener ratio of "
                     f"{constants.zener_ratio:.3f} meets tol = {tol:g}")
    else:
        P0, dP0, error = _substrate_sweep(tip_obj, h_over_d, substrate, tangential, tol)
        load, stiffness = load_and_stiffness(tip_obj, depth, bluntness_nm, reduced, (P0, dP0))
        P0_iso = float(np.asarray(isotropic(np.array([deepest])))[0])
        model_error = float(P0[int(np.argmax(h_over_d))]) / P0_iso - 1.0
        notes.append(f"model error of the isotropic approximation (VN modulus {M:.4g} GPa + "
                     f"VRH nu {nu:.3f}{' TD' if tangential else ''}) at h/d = {deepest:.3g}: "
                     f"{100 * model_error:+.3f} % of the load")
    for array in (depth, load, stiffness, P0):
        array.setflags(write=False)
    return AnisotropicLoadCurve(
        depth_nm=depth, load_mN=load, stiffness_mN_per_nm=stiffness, P0=P0,
        reduced_modulus_GPa=float(reduced), poisson=nu,
        bluntness_nm=None if bluntness_nm is None else float(bluntness_nm),
        tip=tip_obj.label(), tangential=tangential, method=curve_method,
        error_estimate=error, material=constants.name, indenter=indenter_obj.name,
        warnings=tuple(notes), model_error=model_error, modulus_GPa=M,
        surface_normal=substrate.surface_normal, tip_azimuth_deg=substrate.tip_azimuth_deg)


def _isotropic_error_bound(tip: Tip, zener_ratio: float | None) -> float | None:
    """Measured bound of |P0_crystal / P0_isotropic - 1| for a cubic crystal, or None.

    From ``benchmarks/anisotropy_effect.py`` (8 cubic crystals, Zener ratios 0.37-3.2, on
    (001), (011), (111), h/d <= 1): ``0.011 |ln A|`` for the paraboloid (and the sphere,
    its small-depth limit) and ``0.0025 |ln A|`` for the blunted Berkovich. Other tips and
    non-cubic crystals have no measured bound.
    """
    if zener_ratio is None or not np.isfinite(zener_ratio) or zener_ratio <= 0:
        return None
    if isinstance(tip, BluntedBerkovich):
        slope = 0.0025
    elif isinstance(tip, (Paraboloid, Sphere)):
        slope = 0.011
    else:
        return None
    return slope * abs(float(np.log(zener_ratio)))


def _substrate_sweep(tip: Tip, h_over_d: np.ndarray, substrate: Substrate, tangential: bool,
                     tol: float, nodes: int = 9) -> tuple[np.ndarray, np.ndarray, float]:
    """``(P0, dP0/d(h/d), error_estimate)``: the sweep of
    :func:`~nanoindent_ase.model.substrate_P0` (geometric nodes, cubic spline in
    ``ln(h/d)``), keeping the sweep's largest error estimate."""
    from scipy.interpolate import CubicSpline

    lo, hi = float(h_over_d.min()), float(h_over_d.max())
    if hi <= lo * (1 + 1e-9):
        nodes_h = np.array([lo / 1.01, lo, lo * 1.01])
    else:
        nodes_h = np.geomspace(lo, hi, nodes)
    sweep = solve_sweep(tip, nodes_h, tangential=tangential, tol=tol, substrate=substrate)
    spline = CubicSpline(np.log(nodes_h), sweep.P0)
    log_h = np.log(h_over_d)
    return (np.asarray(spline(log_h), dtype=float),
            np.asarray(spline(log_h, 1), dtype=float) / h_over_d,
            float(np.max(sweep.error_estimate)))
