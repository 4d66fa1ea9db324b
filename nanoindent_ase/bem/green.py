"""Surface Green's tensor of an anisotropic elastic half-space (Barnett-Lothe integrals).

For a traction ``t(x)`` on the surface of a half-space the surface displacement is, in
Fourier space (``f_hat(k) = integral f(x) exp(-i k.x) dx``, ``k = |k| m(phi)``,
``m = (cos phi, sin phi, 0)`` in the surface frame),

    u_hat(k) = G(phi) t_hat(k) / |k|,

with ``G(phi)`` a 3x3 Hermitian matrix. Component 3 is the surface normal, counted
positive *into* the solid: a pressure ``p`` pushing on the surface is ``t_3 = p`` and the
indentation ``u_3 = w`` is positive. The real part holds the normal-normal and
tangential-tangential responses; the imaginary antisymmetric part ``G_alpha3`` is the
normal-to-tangential coupling that the refined (TD) model needs.

``G`` comes from the Barnett-Lothe integral formalism, which stays regular where the Stroh
eigenvector route breaks down (coincident eigenvalues: isotropic and nearly isotropic
media). In the sagittal plane ``(m, n)`` rotated by ``w`` in ``[0, pi)``,
``m_w = m cos w + n sin w``, ``n_w = -m sin w + n cos w``, ``(ab)_ik = a_j C_ijkl b_l``:

    S = (1/pi) int_0^pi -(n_w n_w)^-1 (n_w m_w) dw,   H = (1/pi) int_0^pi (n_w n_w)^-1 dw,
    G(phi) = [H^-1 (I + i S)]^-1.

The integrands are smooth and pi-periodic: the trapezoid rule converges exponentially.
The signs were fixed once against the isotropic closed forms, ``G_33 = 2 (1 - nu^2)/E``
and ``G_alpha3 = i (1 - 2 nu)(1 + nu)/E m_alpha`` (Boussinesq: the surface moves
radially toward the load); the elastic tensor is centrosymmetric, so which side of the
plane the solid occupies does not change ``G``.

Orientation convention (:func:`surface_frame`): the stiffness matrix is given in a
Cartesian crystal frame (for a cubic crystal the cube axes, so a surface normal equals its
Miller indices). The surface frame has ``e3 = n`` (the outward normal), ``e1`` the
projection onto the surface of the first of the crystal axes [100], [010], [001] that is
least aligned with ``n`` (ties: the first), normalised, and ``e2 = n x e1``; so ``e1`` is
[100] on (001) and (011), and [2 -1 -1] on (111). An azimuth ``a`` turns the frame by
``a`` counter-clockwise about ``n`` (seen from outside the solid, from the indenter): the
BEM grid's x1 axis is then ``cos a e1 + sin a e2``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..validation import as_float, as_int, check_vector3

__all__ = ["VOIGT_PAIRS", "voigt_to_tensor", "surface_frame", "rotate_tensor",
           "SurfaceGreen", "DEFAULT_N_OMEGA"]

#: Voigt index -> tensor index pair (order 11, 22, 33, 23, 13, 12).
VOIGT_PAIRS = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))
#: Trapezoid nodes of the Barnett-Lothe integrals on [0, pi).
DEFAULT_N_OMEGA = 64


def voigt_to_tensor(voigt_GPa: Any) -> np.ndarray:
    """The fourth-rank stiffness ``C_ijkl`` (GPa) from a symmetric positive definite 6x6
    Voigt matrix (order 11, 22, 33, 23, 13, 12)."""
    voigt = np.asarray(voigt_GPa, dtype=float)
    if voigt.shape != (6, 6):
        raise ValueError(f"voigt_GPa must be a 6x6 matrix, got shape {voigt.shape}")
    if not np.all(np.isfinite(voigt)):
        raise ValueError("voigt_GPa contains non-finite values")
    if not np.allclose(voigt, voigt.T, rtol=1e-8, atol=1e-10 * np.abs(voigt).max()):
        raise ValueError("voigt_GPa must be symmetric")
    if np.linalg.eigvalsh(0.5 * (voigt + voigt.T)).min() <= 0.0:
        raise ValueError("voigt_GPa must be positive definite (a stable crystal)")
    tensor = np.empty((3, 3, 3, 3))
    for I, (i, j) in enumerate(VOIGT_PAIRS):
        for J, (k, l) in enumerate(VOIGT_PAIRS):
            value = 0.5 * (voigt[I, J] + voigt[J, I])
            for a, b in ((i, j), (j, i)):
                for c, d in ((k, l), (l, k)):
                    tensor[a, b, c, d] = value
    return tensor


def surface_frame(surface_normal: Any = (0.0, 0.0, 1.0), azimuth_deg: Any = 0.0) -> np.ndarray:
    """Rows ``(x1, x2, n)`` of the grid's frame in crystal coordinates (see the module's
    orientation convention): a proper rotation matrix ``Q`` with ``v_grid = Q v_crystal``."""
    n = check_vector3(surface_normal, "surface_normal")
    n = n / np.linalg.norm(n)
    azimuth = np.deg2rad(as_float(azimuth_deg, "tip_azimuth_deg"))
    axis = int(np.argmin(np.round(np.abs(n), 12)))
    e1 = np.eye(3)[axis] - n[axis] * n
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    x1 = np.cos(azimuth) * e1 + np.sin(azimuth) * e2
    x2 = np.cross(n, x1)
    return np.array([x1, x2, n])


def rotate_tensor(tensor: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """``C'_ijkl = Q_ia Q_jb Q_kc Q_ld C_abcd``."""
    q = np.asarray(rotation, dtype=float)
    return np.einsum("ia,jb,kc,ld,abcd->ijkl", q, q, q, q, tensor, optimize=True)


@dataclass(frozen=True)
class SurfaceGreen:
    """``G(phi)`` of a crystal's surface in the grid's frame.

    Parameters
    ----------
    voigt_GPa : array_like (6, 6)
        Stiffness in the crystal frame, GPa.
    surface_normal : array_like (3,)
        Outward surface normal, Cartesian in the crystal frame.
    azimuth_deg : float
        Turn of the grid's x1 axis from the reference direction ``e1`` about the normal
        (see the module docstring).
    n_omega : int
        Trapezoid nodes of the S and H integrals on [0, pi).

    Attributes
    ----------
    tensor : ndarray (3, 3, 3, 3)
        ``C_ijkl`` in the grid's frame (GPa).
    """

    voigt_GPa: np.ndarray
    surface_normal: tuple = (0.0, 0.0, 1.0)
    azimuth_deg: float = 0.0
    n_omega: int = DEFAULT_N_OMEGA
    tensor: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        voigt = np.array(self.voigt_GPa, dtype=float)
        crystal = voigt_to_tensor(voigt)
        voigt.setflags(write=False)
        object.__setattr__(self, "voigt_GPa", voigt)
        normal = check_vector3(self.surface_normal, "surface_normal")
        object.__setattr__(self, "surface_normal", tuple(float(c) for c in normal))
        object.__setattr__(self, "azimuth_deg", as_float(self.azimuth_deg, "azimuth_deg"))
        object.__setattr__(self, "n_omega", as_int(self.n_omega, "n_omega", minimum=8))
        rotation = surface_frame(self.surface_normal, self.azimuth_deg)
        tensor = rotate_tensor(crystal, rotation)
        tensor.setflags(write=False)
        object.__setattr__(self, "tensor", tensor)

    def integrals(self, phi: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(S, H)`` of the in-plane directions ``phi`` (radians): arrays (..., 3, 3),
        H in 1/GPa."""
        phi = np.asarray(phi, dtype=float)
        omega = np.pi * np.arange(self.n_omega) / self.n_omega
        m = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=-1)[..., None, :]
        n = np.array([0.0, 0.0, 1.0])
        cw, sw = np.cos(omega)[:, None], np.sin(omega)[:, None]
        m_w = cw * m + sw * n  # (..., n_omega, 3)
        n_w = -sw * m + cw * n
        nn = np.einsum("...j,ijkl,...l->...ik", n_w, self.tensor, n_w, optimize=True)
        nm = np.einsum("...j,ijkl,...l->...ik", n_w, self.tensor, m_w, optimize=True)
        nn_inv = np.linalg.inv(nn)
        S = -(nn_inv @ nm).mean(axis=-3)
        H = nn_inv.mean(axis=-3)
        return S, 0.5 * (H + np.swapaxes(H, -1, -2))

    def __call__(self, phi: Any) -> np.ndarray:
        """``G(phi)`` (..., 3, 3) complex Hermitian, in 1/GPa."""
        S, H = self.integrals(phi)
        eye = np.eye(3)
        G = np.linalg.inv(np.linalg.solve(H, eye + 1j * S))
        return 0.5 * (G + np.conj(np.swapaxes(G, -1, -2)))

    def indentation_modulus_GPa(self, n_phi: int = 256) -> float:
        """Vlassak-Nix ``M = 2 / <G_33(phi)>_phi`` (GPa), trapezoid rule on [0, pi)."""
        phi = np.pi * np.arange(as_int(n_phi, "n_phi", minimum=8)) / n_phi
        return float(2.0 / self(phi)[..., 2, 2].real.mean())
