r"""Indentation modulus of an elastically anisotropic half-space.

Theory
------
For an axisymmetric indenter on an anisotropic half-space, Vlassak & Nix
[1, 2] showed that the isotropic contact formulas hold with E/(1-nu^2)
replaced by an indentation modulus M. With the in-plane Fourier transform of
the surface Green's function written as::

    u_3(k) = g_33(phi) p(k) / |k|,

phi being the direction of the wave vector k in the surface, M is

    M = 2 / <g_33>_phi .

For an isotropic solid, ``u_3(k) = 2(1-nu^2)/(E |k|) p(k)`` (the 2-D transform of
Boussinesq's (1-nu^2)/(pi E r)), so g_33 = 2(1-nu^2)/E and M = E/(1-nu^2).

g_33 from the Barnett-Lothe integral formalism
----------------------------------------------
A Fourier component exp(i k m.x) of the surface load, m the unit vector along
k, produces a field that is independent of the third direction t = m x n: a
generalised plane-strain problem in the plane (m, n). For that problem the
surface displacement under a line force f is

    u(s) = -(1/pi) ln|s| L^{-1} f + odd terms,

where L is the (real, symmetric, positive definite) Barnett-Lothe tensor of
the plane [3, 4]; since the 1-D transform of ``-(1/pi) ln|s|`` is ``1/|k|``,

    g_33(phi) = n . L(m(phi), n)^{-1} . n .

L is computed without the Stroh eigenproblem (which is degenerate at
isotropy) by Barnett & Lothe's angular integral, in Ting's notation [4]:

    L = (1/pi) \int_0^pi [Q(w) - R(w) T(w)^{-1} R(w)^T] dw,
    Q = (d1 d1), R = (d1 d2), T = (d2 d2), (ab)_jk = a_i C_ijkl b_l,
    d1 = cos w m + sin w n,  d2 = -sin w m + cos w n.

The integrand is smooth and pi-periodic, as is g_33(phi), so the trapezoid
rule on equispaced nodes converges exponentially in both angles. For an
isotropic solid L.n = mu/(1-nu) n, recovering g_33 = 2(1-nu^2)/E.

Batches
-------
:func:`indentation_moduli` (module :mod:`.anisotropic_batch`) evaluates many crystals
and/or normals in one vectorised (or numba-compiled) call; :func:`indentation_modulus`
is the batch of one, on the same nodes. :func:`surface_green_g33` keeps the direct
einsum/solve evaluation, the reference the tests compare the batch with.

References
----------
[1] J. J. Vlassak and W. D. Nix, Phil. Mag. A 67, 1045 (1993).
[2] J. J. Vlassak and W. D. Nix, J. Mech. Phys. Solids 42, 1223 (1994).
[3] D. M. Barnett and J. Lothe, Phys. Norv. 7, 13 (1973); J. Phys. F 4, 671 (1974).
[4] T. C. T. Ting, Anisotropic Elasticity (Oxford University Press, 1996), ch. 7-8.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..validation import as_int
from .anisotropic_batch import (
    DEFAULT_N_OMEGA,
    DEFAULT_N_PHI,
    _as_elastic_constants,
    _surface_basis,
    _unit_normal,
    indentation_moduli,
)
from .elastic import ElasticConstants

__all__ = ["indentation_modulus", "indentation_moduli", "surface_green_g33",
           "barnett_lothe_L"]



def _contract(tensor: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(ab)_jk = a_i C_ijkl b_l for batches of vectors a, b of shape (..., 3)."""
    return np.einsum("...i,ijkl,...l->...jk", a, tensor, b, optimize=True)


def barnett_lothe_L(
    elastic: ElasticConstants | Any,
    in_plane: Any,
    normal: Any,
    *,
    n_omega: int = DEFAULT_N_OMEGA,
) -> np.ndarray:
    """Barnett-Lothe tensor L of the plane spanned by ``in_plane`` and ``normal``.

    Parameters
    ----------
    elastic : ElasticConstants or array_like (6, 6)
        Stiffness in GPa.
    in_plane : array_like, shape (..., 3)
        Unit vector(s) m in the surface, perpendicular to ``normal``.
    normal : array_like, shape (3,)
        Surface normal n.
    n_omega : int
        Trapezoid nodes on [0, pi).

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        L in GPa (real symmetric positive definite).
    """
    tensor = _as_elastic_constants(elastic).tensor_GPa
    n = _unit_normal(normal)
    n_omega = as_int(n_omega, "n_omega", minimum=4)
    m = np.asarray(in_plane, dtype=float)
    omega = np.pi * np.arange(n_omega) / n_omega
    cos, sin = np.cos(omega)[:, None], np.sin(omega)[:, None]
    d1 = cos * m[..., None, :] + sin * n  # shape (..., n_omega, 3)
    d2 = -sin * m[..., None, :] + cos * n
    Q = _contract(tensor, d1, d1)
    R = _contract(tensor, d1, d2)
    T = _contract(tensor, d2, d2)
    integrand = Q - R @ np.linalg.solve(T, np.swapaxes(R, -1, -2))
    L = integrand.mean(axis=-3)
    return 0.5 * (L + np.swapaxes(L, -1, -2))


def surface_green_g33(
    elastic: ElasticConstants | Any,
    normal: Any = (0.0, 0.0, 1.0),
    phi: Any = 0.0,
    *,
    n_omega: int = DEFAULT_N_OMEGA,
) -> np.ndarray:
    """Normal-normal surface Green's function g_33(phi) in 1/GPa.

    Defined by ``u_3(k) = g_33(phi) p(k)/|k|`` for a normal pressure p on the
    surface with unit normal ``normal``; phi is the angle of k measured in the
    surface from a fixed in-plane axis (see ``_surface_basis``). For an
    isotropic solid g_33 = 2(1-nu^2)/E for every phi.

    Parameters
    ----------
    elastic : ElasticConstants or array_like (6, 6)
        Stiffness in GPa, in the same Cartesian frame as ``normal``.
    normal : array_like, shape (3,)
        Surface normal (Cartesian; for cubic crystals equal to the Miller indices).
    phi : float or array_like
        In-plane angle(s) in radians.
    n_omega : int
        Trapezoid nodes of the Barnett-Lothe integral.

    Returns
    -------
    numpy.ndarray
        g_33 with the shape of ``phi``.
    """
    n = _unit_normal(normal)
    phi = np.asarray(phi, dtype=float)
    first, second = _surface_basis(n)
    m = np.cos(phi)[..., None] * first + np.sin(phi)[..., None] * second
    L = barnett_lothe_L(elastic, m, n, n_omega=n_omega)
    return np.einsum("j,...jk,k->...", n, np.linalg.inv(L), n)


def indentation_modulus(
    elastic: ElasticConstants | Any,
    normal: Any = (0.0, 0.0, 1.0),
    *,
    n_phi: int = DEFAULT_N_PHI,
    n_omega: int = DEFAULT_N_OMEGA,
) -> float:
    """Vlassak-Nix indentation modulus M = 2/<g_33>_phi of a half-space, GPa.

    M replaces E/(1-nu^2) of the sample in axisymmetric contact formulas; the
    reduced modulus with an elastic indenter is then 1/E* = 1/M + (1-nu_i^2)/E_i.
    For many crystals or normals use :func:`indentation_moduli` (one vectorised call).

    Parameters
    ----------
    elastic : ElasticConstants or array_like (6, 6)
        Stiffness in GPa.
    normal : array_like, shape (3,)
        Surface normal, Cartesian in the frame of the stiffness matrix.
    n_phi, n_omega : int
        Trapezoid nodes on [0, pi) for the in-plane average and the
        Barnett-Lothe integral. The defaults give a relative error below 1e-9
        for cubic crystals up to Zener ratio ~3 (Cu); raise them for stronger
        anisotropy and check by doubling.

    Returns
    -------
    float
        M in GPa. For an exactly isotropic tensor, E/(1-nu^2) in closed form.
    """
    constants = _as_elastic_constants(elastic)
    normal = _unit_normal(normal)
    return float(indentation_moduli(constants, normal, n_phi=n_phi, n_omega=n_omega)[0])
