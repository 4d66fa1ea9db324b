"""Eq. 17 and its derivative, in one place: the load and the contact stiffness of a tip.

``P = pi E* h L(h) P0(h/d)`` (``lambda = 1/(pi E*)``; ``L = sqrt(2 h d)`` for the blunted
tips, ``h tan(theta)`` for self-similar ones, always ``tip.length_scale_nm``) and

    S = dP/dh = pi E* ( d(h L)/dh P0 + h L dP0/d(h/d) d(h/d)/dh ).

Units: depth and bluntness in nm, E* in GPa, load in mN, stiffness in mN/nm
(1 nm^2 GPa = 1e-6 mN).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..tips import Tip, as_tip
from ..validation import MAX_MODULUS_GPA, check_length_nm, check_modulus_GPa
from .p0 import BLOCK, P0Evaluation, P0Model

__all__ = ["load_and_stiffness", "load_stiffness_and_P0", "eq17_into", "NM2_GPA_TO_MN"]

#: nm^2 * GPa in mN.
NM2_GPA_TO_MN = 1e-6


def load_and_stiffness(tip: Tip, depth_nm: Any, bluntness_nm: float | None,
                       reduced_modulus_GPa: Any, p0: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(load_mN, stiffness_mN_per_nm)`` of eq. 17, broadcast over depth and modulus.

    Parameters
    ----------
    tip : Tip
    depth_nm : array_like
        Depths (any shape), positive and finite (the entry points apply the metres trap:
        an optimiser may put a few points a fraction of a nanometre past the contact).
    bluntness_nm : float or None
        The tip's length parameter ``d`` (None for self-similar tips or tips that carry
        their own radius).
    reduced_modulus_GPa : float or array_like
        ``E*``; broadcast against the depths (e.g. shape ``(n_crystals, 1)`` against
        ``(n_depths,)`` gives ``(n_crystals, n_depths)``).
    p0 : P0Model, P0Evaluation or (P0, dP0_dh_over_d)
        A model (evaluated here at the depths' ``h/d``), an evaluation at those depths, or
        the two arrays already evaluated (broadcastable to the result). A derivative of
        None gives the stiffness by finite differences of the load along the last axis.

    Returns
    -------
    load_mN, stiffness_mN_per_nm : ndarray
    """
    load, stiffness, _ = load_stiffness_and_P0(tip, depth_nm, bluntness_nm,
                                               reduced_modulus_GPa, p0)
    return load, stiffness


def load_stiffness_and_P0(tip: Tip, depth_nm: Any, bluntness_nm: float | None,
                          reduced_modulus_GPa: Any,
                          p0: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`load_and_stiffness` and the P0 it used, ``(load_mN, stiffness_mN_per_nm,
    P0)`` (the parameters are the same).

    One curve (1-D depths, one modulus) with a table model runs in blocks of
    :data:`~.p0.BLOCK` depths: the depths checked once (from their extremes), then per
    block ``h/d``, P0 and its derivative from one spline pass, and eq. 17 written into the
    results; no whole-array temporaries (each is fresh, page-faulted memory on a long
    curve) and the same numbers as the whole-array form.
    """
    tip = as_tip(tip)
    depth = _numbers(depth_nm, "depth_nm")
    # min/max: NaN fails both comparisons; no whole-array temporaries
    if depth.size == 0 or not (depth.min() > 0 and np.isfinite(depth.max())):
        raise ValueError(f"depth_nm must be positive, finite depths in nm, got {depth_nm!r}")
    bluntness_nm = check_length_nm(bluntness_nm, "bluntness_nm", allow_none=True)
    modulus = _numbers(reduced_modulus_GPa, "reduced_modulus_GPa")
    _check_moduli(modulus)
    one_curve = depth.ndim == 1 and modulus.size == 1 and modulus.ndim <= 1
    if isinstance(p0, P0Model):
        if p0.tip != tip:
            raise ValueError(f"p0 is the P0 model of tip {p0.tip.label()}, not of "
                             f"{tip.label()}; create it with P0Model.create(tip, poisson)")
        if one_curve and p0.method == "table":
            p0.check_depths(tip.h_over_d(np.array([depth.min(), depth.max()]), bluntness_nm))
            return _eq17_in_blocks(tip, depth, bluntness_nm, modulus, p0)
        p0 = p0.value_and_derivative(tip.h_over_d(depth, bluntness_nm))
    if isinstance(p0, P0Evaluation):
        P0 = np.reshape(p0.P0, depth.shape)
        dP0 = None if p0.dP0_dh_over_d is None else np.reshape(p0.dP0_dh_over_d, depth.shape)
    else:
        P0, dP0 = _checked_pair(p0, depth, modulus)
    if dP0 is not None and one_curve \
            and np.broadcast_shapes(np.shape(P0), np.shape(dP0), depth.shape) == depth.shape:
        return _eq17_in_blocks(tip, depth, bluntness_nm, modulus,
                               (np.broadcast_to(P0, depth.shape),
                                np.broadcast_to(np.asarray(dP0, dtype=float), depth.shape)))
    h_over_d = tip.h_over_d(depth, bluntness_nm)
    pi_modulus = np.pi * modulus
    shape = np.broadcast_shapes(depth.shape, pi_modulus.shape, np.shape(P0))
    load = np.empty(shape)
    if dP0 is None:
        eq17_into(tip, depth, bluntness_nm, h_over_d, pi_modulus, P0, None, load)
        return load, np.gradient(load, depth, axis=-1), P0
    dP0 = np.asarray(dP0, dtype=float)
    stiffness = np.empty(np.broadcast_shapes(shape, dP0.shape))
    eq17_into(tip, depth, bluntness_nm, h_over_d, pi_modulus, P0, dP0, load, stiffness)
    return load, stiffness, P0


def eq17_into(tip: Tip, depth: np.ndarray, bluntness_nm: float | None,
              h_over_d: np.ndarray, pi_modulus: Any, P0: Any, dP0: Any,
              load_out: np.ndarray, stiffness_out: np.ndarray | None = None) -> None:
    """Eq. 17 and its derivative written into ``load_out`` (and ``stiffness_out``),
    without checks: the one kernel of :func:`load_stiffness_and_P0`, its blocks and the
    fits' :class:`~nanoindent_ase.fitting.core.FitModel`.

    ``P = ((((pi E*) h) L) P0) 1e-6`` and
    ``S = (pi E* 1e-6) (d(h L)/dh P0 + (h/d) L dP0/d(h/d))`` (``(h/d)/h`` times ``h L``).

    Parameters
    ----------
    tip : Tip
    depth : ndarray
        Positive depths (nm).
    bluntness_nm : float or None
        ``d`` (used only by tips whose length scale is no power of the depth).
    h_over_d : ndarray
        ``tip.h_over_d(depth, bluntness_nm)`` (the depths' shape).
    pi_modulus : float or ndarray
        ``pi E*`` (GPa), broadcast against the depths.
    P0, dP0 : float or ndarray
        P0 and ``dP0/d(h/d)`` at the depths, broadcastable to the outputs (``dP0``
        unused without ``stiffness_out``). Not modified.
    load_out, stiffness_out : ndarray
        Outputs of the broadcast shape (mN, mN/nm); ``stiffness_out`` None skips it.
    """
    length = depth / tip.depth_over_length(h_over_d)  # tip.length_scale_nm, h/d known
    np.multiply(pi_modulus, depth, out=load_out)
    load_out *= length
    load_out *= P0
    load_out *= NM2_GPA_TO_MN
    if stiffness_out is None:
        return
    slope = _length_derivative(tip, depth, length, bluntness_nm)
    slope = _times(slope, P0)
    length *= h_over_d  # (h/d) L: dP0/dh = dP0/d(h/d) (h/d)/h, times h L
    slope = _plus(slope, _times(length, dP0))
    np.multiply(slope, pi_modulus * NM2_GPA_TO_MN, out=stiffness_out)


def _checked_pair(p0: Any, depth: np.ndarray,
                  modulus: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """``(P0, dP0/d(h/d))`` given as two arrays: numbers, finite, broadcastable."""
    if not isinstance(p0, (tuple, list)) or len(p0) != 2:
        raise ValueError("p0 must be a P0Model, a P0Evaluation or a pair of arrays "
                         f"(P0, dP0/d(h/d)), got {type(p0).__name__}")
    P0, dP0 = p0
    P0 = _numbers(P0, "P0")
    if dP0 is not None:
        dP0 = _numbers(dP0, "dP0/d(h/d)")
    for name, values in (("P0", P0), ("dP0/d(h/d)", dP0)):
        if values is None:
            continue
        if values.size and not (np.isfinite(values.min()) and np.isfinite(values.max())):
            raise ValueError(f"{name} must be finite, got {values.ravel()[:3]!r}...")
        try:
            np.broadcast_shapes(values.shape, depth.shape, modulus.shape)
        except ValueError:
            raise ValueError(
                f"{name} of shape {values.shape} does not match the depths "
                f"{depth.shape} and moduli {modulus.shape}") from None
    return P0, dP0


def _eq17_in_blocks(tip: Tip, depth: np.ndarray, bluntness_nm: float | None,
                    modulus: np.ndarray,
                    p0: P0Model | tuple[np.ndarray, np.ndarray],
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. 17 and its derivative for 1-D depths and one modulus, :data:`~.p0.BLOCK`
    depths at a time, with P0 from a checked model (:meth:`P0Model.check_depths` passed)
    or from a pair of arrays of the depths' shape: :func:`eq17_into` per block, as the
    whole-array form (the same numbers), a block's temporaries in cache."""
    load, stiffness = np.empty(depth.shape), np.empty(depth.shape)
    if isinstance(p0, P0Model):
        model: P0Model | None = p0
        P0, dP0 = np.empty(depth.shape), np.empty(0)  # dP0 unused: the model gives it
    else:
        model, (P0, dP0) = None, p0
    pi_modulus = np.pi * modulus.reshape(())
    for start in range(0, depth.size, BLOCK):
        part = slice(start, start + BLOCK)
        h = depth[part]
        h_over_d = tip.h_over_d(h, bluntness_nm)
        if model is not None:
            p0_part, dp0 = model.value_and_derivative_inside(h_over_d)
            P0[part] = p0_part
        else:
            p0_part, dp0 = P0[part], dP0[part]
        eq17_into(tip, h, bluntness_nm, h_over_d, pi_modulus, p0_part, dp0, load[part],
                  stiffness[part])
    return load, stiffness, P0


def _length_derivative(tip: Tip, depth: np.ndarray, length: np.ndarray,
                       bluntness_nm: float | None) -> np.ndarray:
    """``d(h L)/dh``: ``(1 + k) L`` for ``L ~ h^k``, else central differences of the
    tip's (vectorised) length scale. A new array."""
    if tip.length_exponent is not None:
        return (1.0 + tip.length_exponent) * length
    step = 1e-6 * depth
    upper, lower = depth + step, depth - step
    return (upper * tip.length_scale_nm(upper, bluntness_nm)
            - lower * tip.length_scale_nm(lower, bluntness_nm)) / (2 * step)


def _numbers(values: Any, name: str) -> np.ndarray:
    """``values`` as a float array; strings, booleans and objects refused with ``name``."""
    array = np.asarray(values)
    if array.dtype.kind not in "iuf":
        raise ValueError(f"{name} must be numbers, got {values!r}")
    return array.astype(float, copy=False)


def _check_moduli(modulus: np.ndarray) -> None:
    """Finite, non-negative moduli, none above MAX_MODULUS_GPA ("looks like Pa")."""
    if modulus.size == 0:
        raise ValueError("reduced_modulus_GPa is empty")
    bad = ~np.isfinite(modulus) | (modulus < 0) | (modulus > MAX_MODULUS_GPA * (1 + 1e-6))
    if np.any(bad):
        # The shared check gives the message (NaN, negative or "looks like Pa").
        check_modulus_GPa(float(modulus[bad].ravel()[0]), "reduced_modulus_GPa",
                          allow_zero=True)


def _times(a: np.ndarray, b: Any) -> np.ndarray:
    """``a * b``, written into ``a`` (a temporary) when ``b`` does not widen it (same
    numbers: multiplication commutes)."""
    if np.ndim(b) == 0 or np.shape(b) == a.shape:
        a *= b
        return a
    return a * b


def _plus(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a + b``, written into ``a`` (a temporary) for equal shapes."""
    if a.shape != b.shape:
        return a + b
    a += b
    return a
