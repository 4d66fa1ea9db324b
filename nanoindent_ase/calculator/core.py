"""The ASE calculator class; see :class:`IndentationCalculator`."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
from ase.calculators.calculator import Calculator, PropertyNotImplementedError, all_changes

from ..indentation import AnisotropicLoadCurve, SampleModuli, load_curve, sample_moduli
from ..materials import ElasticConstants, resolve_material
from ..model import LoadCurve, ModulusBias, modulus_bias
from ..tips import BluntedBerkovich, Tip
from .params import DEFAULT_PARAMETERS, check_parameters, plain, resolve_indenter, resolve_tip
from .units import GPA_TO_ASE, MN_PER_NM_TO_ASE, MN_TO_ASE, NM_TO_ASE

__all__ = ["IndentationCalculator", "UnknownPropertyError"]

_MODULUS_PROPERTIES = ("reduced_modulus", "indentation_modulus", "youngs_modulus", "poisson")
_CURVE_PROPERTIES = ("load_curve", "depths", "loads", "stiffness")
# Changes of the atoms that no result depends on unless the constants come from an
# interatomic calculator (finite strain of the actual positions).
_POSITION_CHANGES = ("positions", "initial_magmoms", "initial_charges")
# atoms.info keys the resolver reads elastic data from (resolve._DATA_KEYS).
_INFO_KEYS = ("voigt_GPa", "elastic_constants", "elastic_tensor")


class UnknownPropertyError(PropertyNotImplementedError, ValueError):
    """A property this calculator does not have (ASE's PropertyNotImplementedError, and a
    ValueError for callers that catch bad input)."""


def _info_fingerprint(atoms: Any) -> str | None:
    if atoms is None:
        return None
    return repr([(key, np.asarray(atoms.info[key], dtype=object).tolist()
                  if isinstance(atoms.info.get(key), (list, tuple, np.ndarray))
                  else repr(atoms.info.get(key))) for key in _INFO_KEYS if key in atoms.info])


class IndentationCalculator(Calculator):
    """Elastic nanoindentation of the attached crystal (an ASE calculator).

    The properties are those of an indentation experiment on the crystal: the reduced and
    indentation moduli, the elastic loading curve ``P(h)`` of the refined (TD) model
    (eq. 17), the contact stiffness, the modulus bias of eq. 11 and the TD correction
    ``gamma`` of the stiffness.

    Parameters
    ----------
    bluntness_nm : float or None
        Tip bluntness ``d`` (nm), needed for the load curve of tips with a length
        parameter (the paper's 31.7 nm for LiF, 31.5 nm for KCl). The moduli do not need it.
    max_depth_nm : float
        Deepest point of the curve (nm); ``n_points`` equally spaced depths up to it.
    n_points : int
    final_depth_nm : float
        Residual depth ``h_f`` after unloading, for the bias of eq. 11 (default 0).
    indenter : str, Indenter or dict
        ``"diamond"`` (1141 GPa, 0.07), ``"paper"`` (1143 GPa, 0.072), ``"rigid"``, ...,
        an :class:`Indenter` or its ``to_dict()``. Moduli above 2000 GPa are refused.
    tangential : bool
        Refined model with tangential displacements (True) or the classical one.
    surface_normal : 3-vector or None
        Indented surface; the Vlassak-Nix indentation modulus is used for it. None uses
        the isotropic (VRH) ``E/(1 - nu^2)``.
    elastic : anything :func:`nanoindent_ase.materials.resolve_material` takes, or None
        A name (``"LiF"``, ``"LiF-paper"``), ElasticConstants or its dict, a 6x6 Voigt
        matrix in GPa, ``{"E_GPa", "poisson"}``, a pymatgen ElasticTensor or Structure,
        a Materials Project document. None: from the atoms (below).
    elastic_calculator : ASE calculator with ``stress``, or None
        With ``elastic=None``: finite-strain constants of this potential on a copy of the
        atoms. Not serialisable (see ``todict``).
    tip : str, Tip or dict
        A tip name (``"berkovich"``, ``"cone:70.3"``, ``"sphere:250"``), a Tip, or the
        full spec ``todict`` writes for tips without a name.
    method : {"auto", "table", "formula", "bem", "paper"}
    tol : float
        Relative tolerance of P0.
    anisotropic : bool
        Solve the refined model on the crystal face itself (kernels from the crystal's
        surface Green's tensor; ``surface_normal`` defaults to (001) then), see
        :func:`~nanoindent_ase.indentation.load_curve`. The curve then carries the model
        error of the isotropic approximation (:meth:`get_model_error`). Needs a crystal's
        elastic constants (an isotropic preset such as ``"LiF-paper"`` is refused).
    tip_azimuth_deg : float
        The tip's azimuth on the face in degrees (anisotropic only).

    Notes
    -----
    **Units.**
    ``calc.results`` and ``get_property`` follow ASE: moduli in eV/Å^3 (``ase.units.GPa``
    per GPa), depths in Å, loads in eV/Å and stiffness in eV/Å^2 (factors in
    :mod:`nanoindent_ase.calculator.units`). The getters return the package's units and
    say so in their names: ``get_reduced_modulus_GPa()``, ``get_stiffness_mN_per_nm()``;
    ``get_load_curve()`` returns a :class:`LoadCurve` with ``depth_nm`` and ``load_mN``.
    The unit-less names of earlier versions (``get_reduced_modulus()``, ...) still return
    GPa with a DeprecationWarning. Parameters are given in nm (their names say so).

    **Where the elastic constants come from.**
    ``elastic=`` when given (then the atoms do not matter at all). Otherwise the atoms
    through :func:`resolve_material` on a *copy* (``atoms.calc`` is this calculator, which
    has no stress): with ``elastic_calculator`` attached to the copy, finite-strain
    constants; else elastic data in ``atoms.info`` (``"voigt_GPa"``, ...); else the
    reduced formula looked up in the shipped database, which the constants' ``source``
    records (``get_sample_moduli``/``get_elastic_constants``).

    **When results are recomputed.**
    ``check_state`` reports changes of cell, numbers, pbc and the elastic data in
    ``atoms.info``; positions (and initial magnetic moments and charges) are ignored
    unless the constants come from ``elastic_calculator``, so rattling the atoms does not
    trigger a new solve. With ``elastic=`` no change of the atoms triggers one.

    **Keeping results through ASE's writers.**
    ``.traj``, ``.extxyz`` and ase.db keep only ASE's standard properties of a
    calculator. :func:`~nanoindent_ase.calculator.store_results` copies the scalar results
    (names with units: ``indentation_reduced_modulus_GPa``, ``indentation_max_load_mN``, ...)
    into ``atoms.info``, which .traj and .extxyz write; for ase.db pass
    ``key_value_pairs=calc.key_value_pairs()`` to ``db.write``.
    :func:`~nanoindent_ase.calculator.read_results` reads them back from atoms or a row.

    **Serialisation.**
    ``IndentationCalculator(**calc.todict())`` rebuilds every setting (tips and indenters
    by name or full spec, elastic constants by name or Voigt matrix), except
    ``elastic_calculator``: an interatomic potential is not serialisable; ``todict`` writes
    a descriptor of it and giving that back raises a ValueError asking for the object.
    """

    implemented_properties = [*_MODULUS_PROPERTIES, *_CURVE_PROPERTIES, "modulus_bias",
                              "td_correction"]
    nolabel = True
    discard_results_on_any_change = True
    default_parameters = dict(DEFAULT_PARAMETERS)

    def __init__(self, **kwargs: Any) -> None:
        self._constants: ElasticConstants | None = None
        self._moduli: SampleModuli | None = None
        self._curve: LoadCurve | None = None
        self._bias: ModulusBias | None = None
        self._fingerprint: str | None = None
        self._last_atoms: Any = None
        Calculator.__init__(self, **kwargs)

    # -- parameters ------------------------------------------------------------------

    def set(self, **kwargs: Any) -> dict:
        """Set parameters; unknown keywords and invalid values raise before anything
        changes, and any change discards the results."""
        check_parameters(kwargs)
        merged = {**getattr(self, "parameters", {}), **kwargs}
        final, deepest = merged.get("final_depth_nm") or 0.0, merged.get("max_depth_nm")
        if deepest is not None and final >= deepest:
            raise ValueError(f"final_depth_nm = {final:g} must be below max_depth_nm = "
                             f"{deepest:g} (the unloading ends above the deepest point)")
        return Calculator.set(self, **kwargs)

    def reset(self) -> None:
        """Discard the results (the getters fall back on the last atoms)."""
        if self.atoms is not None:
            self._last_atoms = self.atoms
        Calculator.reset(self)
        self._constants = self._moduli = self._curve = self._bias = None

    def todict(self, skip_default: bool = True) -> dict:
        """Parameters as plain JSON types; ``IndentationCalculator(**calc.todict())``
        rebuilds the calculator (see the class docstring for ``elastic_calculator``)."""
        defaults = self.get_default_parameters()
        out = {}
        for key, value in self.parameters.items():
            clean = plain(value, key)
            if skip_default and key in defaults and clean == plain(defaults[key], key):
                continue
            out[key] = clean
        return out

    def check_state(self, atoms: Any, tol: float = 1e-15) -> list[str]:
        """ASE's changes of ``atoms`` against the last calculation, keeping only those a
        result depends on (see "When results are recomputed")."""
        changes = Calculator.check_state(self, atoms, tol)
        if self.parameters["elastic"] is not None:
            return []
        if self.parameters["elastic_calculator"] is None:
            changes = [change for change in changes if change not in _POSITION_CHANGES]
        if self.atoms is not None and _info_fingerprint(atoms) != self._fingerprint:
            changes.append("info")
        return changes

    # -- the calculation -------------------------------------------------------------

    def calculate(self, atoms: Any = None, properties: Any = ("reduced_modulus",),
                  system_changes: Any = all_changes) -> None:
        """Compute ``properties`` (and what they need) into ``self.results``."""
        if isinstance(properties, str):
            properties = [properties]
        properties = list(properties) if properties is not None else ["reduced_modulus"]
        bad = [name for name in properties if name not in self.implemented_properties]
        if bad:
            raise UnknownPropertyError(f"unknown properties {bad}; this calculator has "
                                       f"{', '.join(self.implemented_properties)}")
        Calculator.calculate(self, atoms, properties, system_changes)
        if system_changes:
            self.reset()
            if atoms is not None:
                self.atoms = atoms.copy()
        if self._moduli is None or "reduced_modulus" not in self.results:
            self._constants = self._elastic_constants(self.atoms)
            self._fingerprint = _info_fingerprint(self.atoms)
            p = self.parameters
            self._moduli = sample_moduli(self._constants, indenter=resolve_indenter(
                p["indenter"]), surface_normal=self._surface_normal())
            m = self._moduli
            self.results.update(
                reduced_modulus=m.reduced_modulus_GPa * GPA_TO_ASE,
                indentation_modulus=m.indentation_modulus_GPa * GPA_TO_ASE,
                youngs_modulus=m.E_GPa * GPA_TO_ASE, poisson=m.poisson)
        wanted = set(properties)
        if wanted & {*_CURVE_PROPERTIES, "td_correction"} and "load_curve" not in self.results:
            self._curve = self._load_curve(bool(self.parameters["tangential"]))
            c = self._curve
            depths = np.asarray(c.depth_nm) * NM_TO_ASE
            loads = np.asarray(c.load_mN) * MN_TO_ASE
            self.results.update(
                depths=depths, loads=loads, load_curve=np.column_stack([depths, loads]),
                stiffness=np.asarray(c.stiffness_mN_per_nm) * MN_PER_NM_TO_ASE)
        if "modulus_bias" in wanted and "modulus_bias" not in self.results:
            self._bias = self._modulus_bias()
            self.results["modulus_bias"] = self._bias.ratio_bem
        if "td_correction" in wanted and "td_correction" not in self.results:
            self.results["td_correction"] = self._td_correction()

    def _elastic_constants(self, atoms: Any) -> ElasticConstants:
        elastic = self.parameters["elastic"]
        if elastic is not None:
            return resolve_material(elastic)
        if atoms is None:
            raise ValueError("no elastic constants: attach the calculator to bulk Atoms or "
                             "give elastic= (a material name, ElasticConstants, ...)")
        probe = atoms.copy()  # no calculator: never ask this calculator for a stress
        probe.calc = self.parameters["elastic_calculator"]
        return resolve_material(probe)

    def _tip(self) -> Tip:
        return resolve_tip(self.parameters["tip"])

    def _load_curve(self, tangential: bool, depth_nm: Any = None) -> LoadCurve:
        p = self.parameters
        tip = self._tip()
        if tip.has_length_parameter and p["bluntness_nm"] is None \
                and tip.characteristic_length_nm(None) is None:
            raise ValueError(f"bluntness_nm is required for the load curve of tip "
                             f"{tip.label()!r} (the paper found 31.7 nm with LiF)")
        return load_curve(
            self._constants, bluntness_nm=p["bluntness_nm"],
            depth_nm=float(p["max_depth_nm"]) if depth_nm is None else depth_nm,
            indenter=resolve_indenter(p["indenter"]), tangential=tangential,
            method=p["method"], tip=tip, tol=p["tol"], n_points=int(p["n_points"]),
            surface_normal=self._surface_normal(), anisotropic=bool(p["anisotropic"]),
            tip_azimuth_deg=float(p["tip_azimuth_deg"]))

    def _surface_normal(self) -> Any:
        """The face: ``surface_normal``, or (001) when ``anisotropic`` and none is given."""
        p = self.parameters
        if p["surface_normal"] is None and p["anisotropic"]:
            return (0.0, 0.0, 1.0)
        return p["surface_normal"]

    def _modulus_bias(self) -> ModulusBias:
        p = self.parameters
        tip = self._tip()
        if not (isinstance(tip, BluntedBerkovich) and tip == BluntedBerkovich()):
            raise ValueError("the modulus bias (eqs. 11-12) is defined for the paper's "
                             f"blunted Berkovich tip, not {tip.label()!r}")
        if p["bluntness_nm"] is None:
            raise ValueError("bluntness_nm is required for the modulus bias")
        d = float(p["bluntness_nm"])
        hmax, hf = float(p["max_depth_nm"]), float(p["final_depth_nm"])
        if hf >= hmax:
            raise ValueError(f"final_depth_nm ({hf:g}) must be below max_depth_nm ({hmax:g})")
        # modulus_bias solves at the single depth h_max - h_f; the BEM path cannot take the
        # stiffness of a one-point curve, so the bias always uses the converged table.
        method = p["method"] if p["method"] in ("table", "formula") else "auto"
        assert self._moduli is not None
        return modulus_bias(self._moduli.poisson, hmax / d, hf / d, method=method,
                            tol=p["tol"])

    def _td_correction(self) -> float:
        """gamma = S_TD / S_noTD at max_depth_nm, both from the model layer's curves."""
        assert self._curve is not None
        other = self._load_curve(not self._curve.tangential, np.asarray(self._curve.depth_nm))
        td, no_td = (self._curve, other) if self._curve.tangential else (other, self._curve)
        return float(td.stiffness_mN_per_nm[-1] / no_td.stiffness_mN_per_nm[-1])

    # -- getters in nm, mN, GPa ------------------------------------------------------

    def _get(self, name: str, atoms: Any) -> Any:
        if atoms is None and self.atoms is None:
            atoms = self._last_atoms
        return self.get_property(name, atoms)

    def get_reduced_modulus_GPa(self, atoms: Any = None) -> float:
        """Reduced modulus ``E*`` (GPa), the indenter's compliance included."""
        return float(self._get("reduced_modulus", atoms) / GPA_TO_ASE)

    def get_indentation_modulus_GPa(self, atoms: Any = None) -> float:
        """Sample indentation modulus ``M`` (GPa): Vlassak-Nix for ``surface_normal``,
        else the isotropic ``E/(1 - nu^2)``."""
        return float(self._get("indentation_modulus", atoms) / GPA_TO_ASE)

    def get_youngs_modulus_GPa(self, atoms: Any = None) -> float:
        """VRH Young's modulus of the sample (GPa)."""
        return float(self._get("youngs_modulus", atoms) / GPA_TO_ASE)

    def get_poisson(self, atoms: Any = None) -> float:
        """VRH Poisson ratio of the sample (the one in the TD term)."""
        return float(self._get("poisson", atoms))

    def get_sample_moduli(self, atoms: Any = None) -> SampleModuli:
        """All moduli as a :class:`~nanoindent_ase.indentation.SampleModuli` (GPa)."""
        self._get("reduced_modulus", atoms)
        assert self._moduli is not None
        return self._moduli

    def get_elastic_constants(self, atoms: Any = None) -> ElasticConstants:
        """The elastic constants used (GPa); ``source`` says where they came from."""
        self._get("reduced_modulus", atoms)
        assert self._constants is not None
        return self._constants

    def get_load_curve(self, atoms: Any = None) -> LoadCurve:
        """The loading curve in nm and mN (a :class:`LoadCurve`)."""
        self._get("load_curve", atoms)
        assert self._curve is not None
        return self._curve

    def get_stiffness_mN_per_nm(self, atoms: Any = None) -> np.ndarray:
        """Contact stiffness ``dP/dh`` (mN/nm) at the depths of :meth:`get_load_curve`."""
        return np.array(self.get_load_curve(atoms).stiffness_mN_per_nm)

    def get_modulus_bias(self, atoms: Any = None) -> ModulusBias:
        """``E_TD / E_noTD`` by eqs. 11, 12 and from the curves (a :class:`ModulusBias`)."""
        self._get("modulus_bias", atoms)
        assert self._bias is not None
        return self._bias

    def get_td_correction(self, atoms: Any = None) -> float:
        """The TD correction ``gamma`` of the stiffness: with TD over without, at
        ``max_depth_nm``, for this crystal's Poisson ratio and this tip (model layer)."""
        return float(self._get("td_correction", atoms))

    def get_model_error(self, atoms: Any = None) -> float:
        """The model error of the isotropic approximation at ``max_depth_nm`` (relative load
        difference, crystal over isotropic minus 1); needs ``anisotropic=True``."""
        if not self.parameters["anisotropic"]:
            raise ValueError("get_model_error needs anisotropic=True (the model error is the "
                             "crystal's refined model against the isotropic approximation)")
        curve = self.get_load_curve(atoms)
        assert isinstance(curve, AnisotropicLoadCurve)
        return float(curve.model_error)

    def key_value_pairs(self, atoms: Any = None) -> dict[str, Any]:
        """Scalar results for ``ase.db``'s ``db.write(atoms, key_value_pairs=...)``."""
        from .storage import scalar_results

        return scalar_results(self, atoms)

    # -- deprecated unit-less names (they return GPa / mN/nm, unlike ``results``) -----

    def _warn_deprecated(self, old: str, new: str) -> None:
        warnings.warn(f"IndentationCalculator.{old}() is deprecated: use {new}() (the "
                      "results dict holds ASE units)", DeprecationWarning, stacklevel=3)

    def get_reduced_modulus(self, atoms: Any = None) -> float:
        """Deprecated: :meth:`get_reduced_modulus_GPa`."""
        self._warn_deprecated("get_reduced_modulus", "get_reduced_modulus_GPa")
        return self.get_reduced_modulus_GPa(atoms)

    def get_indentation_modulus(self, atoms: Any = None) -> float:
        """Deprecated: :meth:`get_indentation_modulus_GPa`."""
        self._warn_deprecated("get_indentation_modulus", "get_indentation_modulus_GPa")
        return self.get_indentation_modulus_GPa(atoms)

    def get_youngs_modulus(self, atoms: Any = None) -> float:
        """Deprecated: :meth:`get_youngs_modulus_GPa`."""
        self._warn_deprecated("get_youngs_modulus", "get_youngs_modulus_GPa")
        return self.get_youngs_modulus_GPa(atoms)

    def get_stiffness(self, atoms: Any = None) -> np.ndarray:
        """Deprecated: :meth:`get_stiffness_mN_per_nm`."""
        self._warn_deprecated("get_stiffness", "get_stiffness_mN_per_nm")
        return self.get_stiffness_mN_per_nm(atoms)
