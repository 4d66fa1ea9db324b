"""Keeping the calculator's results through ASE's writers, and registration with ASE.

ASE's writers (``.traj``, ``.extxyz``, ``ase.db``) store only ASE's standard calculator
properties (energy, forces, stress, ...), so ``reduced_modulus`` and the curve would
vanish. The scalar results are kept instead as plain values whose names carry the
package's units, under the prefix :data:`PREFIX`:

``indentation_reduced_modulus_GPa``, ``indentation_indentation_modulus_GPa``,
``indentation_youngs_modulus_GPa``, ``indentation_poisson``, ``indentation_max_depth_nm``,
``indentation_max_load_mN``, ``indentation_max_stiffness_mN_per_nm``,
``indentation_modulus_bias``, ``indentation_td_correction``, ``indentation_method``,
``indentation_error_estimate`` (those computed so far; the curve ones once a curve was),
and ``indentation_model_error`` for an anisotropic curve.

- ``store_results(atoms)`` puts them into ``atoms.info``: ``.traj`` and ``.extxyz`` write
  ``info``, so ``ase.io.read`` gives them back.
- ``db.write(atoms, key_value_pairs=calc.key_value_pairs())`` stores them as ase.db
  key-value pairs (searchable: ``db.select("indentation_reduced_modulus_GPa>100")``).
- ``read_results(atoms_or_row)`` returns them without the prefix.
"""

from __future__ import annotations

from typing import Any

__all__ = ["PREFIX", "scalar_results", "store_results", "read_results", "register_with_ase",
           "ASE_NAME"]

#: Prefix of the keys in ``atoms.info`` and ase.db key-value pairs.
PREFIX = "indentation_"

#: Name under which :func:`register_with_ase` registers the calculator.
ASE_NAME = "indentation"


def scalar_results(calc: Any, atoms: Any = None) -> dict[str, Any]:
    """The scalar results computed so far, with unit-carrying names and :data:`PREFIX`.

    Computes the moduli if nothing was computed yet (so ``atoms`` or ``elastic=`` must
    give the constants); the curve, bias and TD correction appear once computed.
    """
    if "reduced_modulus" not in calc.results:
        calc.get_reduced_modulus_GPa(atoms)
    m = calc.get_sample_moduli(atoms)
    out: dict[str, Any] = {
        "reduced_modulus_GPa": float(m.reduced_modulus_GPa),
        "indentation_modulus_GPa": float(m.indentation_modulus_GPa),
        "youngs_modulus_GPa": float(m.E_GPa),
        "poisson": float(m.poisson),
    }
    curve = calc._curve
    if curve is not None and "load_curve" in calc.results:
        out.update(max_depth_nm=float(curve.depth_nm[-1]), max_load_mN=float(curve.load_mN[-1]),
                   max_stiffness_mN_per_nm=float(curve.stiffness_mN_per_nm[-1]),
                   method=str(curve.method), error_estimate=float(curve.error_estimate))
        if getattr(curve, "model_error", None) is not None:
            out["model_error"] = float(curve.model_error)
    for name in ("modulus_bias", "td_correction"):
        if name in calc.results:
            out[name] = float(calc.results[name])
    return {PREFIX + key: value for key, value in out.items()}


def store_results(atoms: Any, calc: Any = None) -> dict[str, Any]:
    """Copy the scalar results of ``calc`` (default ``atoms.calc``) into ``atoms.info``.

    Returns the stored dict. Writers that keep ``info`` (``.traj``, ``.extxyz``) then keep
    the results.
    """
    from .core import IndentationCalculator

    calc = atoms.calc if calc is None else calc
    if not isinstance(calc, IndentationCalculator):
        raise ValueError(f"store_results needs an IndentationCalculator, got "
                         f"{type(calc).__name__}")
    values = scalar_results(calc, atoms)
    atoms.info.update(values)
    return values


def read_results(source: Any) -> dict[str, Any]:
    """The stored scalar results (without the prefix) from atoms (``info``) or an ase.db
    row (key-value pairs)."""
    mapping = getattr(source, "info", None)
    if mapping is None:
        mapping = getattr(source, "key_value_pairs", None)
    if mapping is None:
        raise ValueError(f"read_results needs ASE Atoms or an ase.db row, got "
                         f"{type(source).__name__}")
    return {key[len(PREFIX):]: value for key, value in mapping.items()
            if key.startswith(PREFIX)}


def register_with_ase(name: str = ASE_NAME) -> type:
    """Make ``ase.calculators.calculator.get_calculator_class(name)`` return
    :class:`IndentationCalculator`, through ASE's public ``register_calculator_class``.

    ASE (3.22-3.30) does not read the ``ase.calculators`` entry-point group: its
    ``get_calculator_class`` knows a fixed list, ``ase.calculators.<name>`` modules and
    classes registered this way. Idempotent; a ValueError if ``name`` already means
    another calculator.
    """
    from ase.calculators.calculator import get_calculator_class, register_calculator_class

    from .core import IndentationCalculator

    try:
        existing = get_calculator_class(name)
    except (ImportError, AttributeError):
        existing = None
    if existing is IndentationCalculator:
        return IndentationCalculator
    if existing is not None:
        raise ValueError(f"ASE already has a calculator called {name!r} ({existing!r})")
    register_calculator_class(name, IndentationCalculator)
    return IndentationCalculator
