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
from .p0 import P0Evaluation, P0Model

__all__ = ["load_and_stiffness", "NM2_GPA_TO_MN"]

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
    tip = as_tip(tip)
    depth = _numbers(depth_nm, "depth_nm")
    if depth.size == 0 or not np.all(np.isfinite(depth)) or not np.all(depth > 0):
        raise ValueError(f"depth_nm must be positive, finite depths in nm, got {depth_nm!r}")
    bluntness_nm = check_length_nm(bluntness_nm, "bluntness_nm", allow_none=True)
    modulus = _numbers(reduced_modulus_GPa, "reduced_modulus_GPa")
    _check_moduli(modulus)
    h_over_d = tip.h_over_d(depth, bluntness_nm)
    if isinstance(p0, P0Model):
        if p0.tip != tip:
            raise ValueError(f"p0 is the P0 model of tip {p0.tip.label()}, not of "
                             f"{tip.label()}; create it with P0Model.create(tip, poisson)")
        p0 = p0.evaluate(h_over_d.ravel())
    if isinstance(p0, P0Evaluation):
        P0 = np.reshape(p0.P0, depth.shape)
        dP0 = None if p0.dP0_dh_over_d is None else np.reshape(p0.dP0_dh_over_d, depth.shape)
    else:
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
            if not np.all(np.isfinite(values)):
                raise ValueError(f"{name} must be finite, got {values.ravel()[:3]!r}...")
            try:
                np.broadcast_shapes(values.shape, depth.shape, modulus.shape)
            except ValueError:
                raise ValueError(
                    f"{name} of shape {values.shape} does not match the depths "
                    f"{depth.shape} and moduli {modulus.shape}") from None
    length = depth / tip.depth_over_length(h_over_d)  # tip.length_scale_nm, h/d known
    # The products in place where the shapes allow (a large batch allocates less); the
    # order of the factors is that of P = ((((pi E*) h) L) P0) * 1e-6.
    load = _times(_times(_times(np.pi * modulus * depth, length), P0), NM2_GPA_TO_MN)
    if dP0 is None:
        return load, np.gradient(load, depth, axis=-1)
    if tip.length_exponent is not None:
        d_hl = (1.0 + tip.length_exponent) * length  # L ~ h^k: d(h L)/dh = (1 + k) L
    else:
        # d/dh [h L(h)] by central differences of the tip's (vectorised) length scale.
        step = 1e-6 * depth
        upper, lower = depth + step, depth - step
        d_hl = (upper * tip.length_scale_nm(upper, bluntness_nm)
                - lower * tip.length_scale_nm(lower, bluntness_nm)) / (2 * step)
    # S = pi E* 1e-6 (d(h L)/dh P0 + h L dP0/d(h/d) (h/d)/h)
    dP0_dh = _times(h_over_d / depth, np.asarray(dP0, dtype=float))
    slope = _plus(_times(d_hl, P0), _times(depth * length, dP0_dh))
    stiffness = _times(slope, np.pi * modulus * NM2_GPA_TO_MN, left=False)
    return load, stiffness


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


def _times(a: np.ndarray, b: Any, *, left: bool = True) -> np.ndarray:
    """``a * b`` (``b * a`` with ``left=False``), written into ``a`` when ``a`` is a
    temporary of the full broadcast shape (same numbers: multiplication commutes)."""
    a = np.asarray(a)
    if not a.ndim or np.broadcast_shapes(a.shape, np.shape(b)) != a.shape:
        return a * b if left else b * a
    a *= b
    return a


def _plus(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    if np.broadcast_shapes(a.shape, b.shape) != a.shape:
        return a + b
    a += b
    return a
