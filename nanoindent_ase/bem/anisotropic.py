"""Influence coefficients of the refined (TD) contact problem on an anisotropic half-space.

From the surface Green's tensor ``G(phi)`` (:mod:`.green`) of a crystal face:

1. Real-space kernels. A function ``A(phi)/|k|`` of Fourier space is ``g(theta)/r`` in the
   plane. Even part (``A(phi + pi) = A(phi)``, the normal ``G_33``):
   ``g(theta) = A(theta + pi/2) / (2 pi)``. Odd imaginary part (``A = i a(phi)``,
   ``a(phi + pi) = -a(phi)``, the couplings ``G_13``, ``G_23``) with
   ``a = sum_n c_n exp(i n phi)`` (odd ``n``): ``g(theta) = -(1/4 pi^2) sum_n c_n J_n
   exp(i n theta)``, ``J_n = 2 pi (-1)^((|n| - 1)/2)``. The series come from an FFT of
   ``G`` on equispaced angles (refined until its tail is below 1e-13); the kernels are
   tabulated on a fine periodic grid of angles and read by four-point Lagrange
   interpolation (error about 1e-15 of the kernel for ordinary crystals).
2. Exact cell integrals. The integral of ``g(theta)/r`` over ``[0, x] x [0, y]`` is
   ``F = sgn(x) sgn(y) int_quadrant g(theta) rho_max(theta) dtheta``; split at the corner's
   direction, each piece becomes, with ``psi = gd(s) = atan(sinh s)``,
   ``|x| int_0^asinh(|y|/|x|) g(theta(psi(s))) ds`` (and the same with ``x``, ``y``
   exchanged), whose integrand is smooth and bounded: Gauss-Legendre in ``s`` is exact
   for the isotropic normal kernel and converges exponentially otherwise. A cell's
   coefficient is the double difference of ``F`` at its corners, as in :mod:`.kernels`.

Scaling. The kernels are divided by ``lambda_M = 1 / (pi M)``, ``M = 2 / <G_33>`` the
Vlassak-Nix indentation modulus, so that the dimensionless problem of eq. 15 keeps its
form with ``lambda = 1/(pi M)`` (for an isotropic solid ``M = E/(1 - nu^2)`` and the normal
table equals :func:`~.kernels.cell_kernels`' exactly). The tangential tables are signed as
the operator uses them, ``u_alpha / h = -(tangential_alpha * U)``, so for an isotropic solid
they are ``eps = (1 - 2 nu)/(2 (1 - nu))`` times the Boussinesq tables, and the TD
coupling vector is ``(h/L) grad0 f0`` (the strength ``eps`` lives in the tables).

:class:`AnisotropicKernels` holds one crystal face and tip orientation; it caches the
tables and FFT spectra of every grid size it has served in the object (``clear_cache``):
a user holds it and passes it to the operators; nothing is cached at module level.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..validation import as_int
from .green import SurfaceGreen
from .kernels import CellKernels
from .spectra import padded_spectra, periodic_inverse_spectrum

__all__ = ["AnisotropicKernels", "angular_series", "corner_integrals"]

_SERIES_TAIL = 1e-13
_MAX_N_PHI = 4096


def angular_series(green: SurfaceGreen, n_phi: int = 128) -> tuple[np.ndarray, int, float]:
    """Fourier coefficients of the real-space kernels (normal, coupling x, coupling y)
    over ``theta``, normalised by ``lambda_M = 1/(pi M)``.

    Returns ``(coefficients (3, n_phi) in numpy's FFT order, n_phi, M in GPa)``; ``n_phi``
    is doubled until the upper half of the spectrum is below 1e-13 of its largest term.
    """
    n_phi = as_int(n_phi, "n_phi", minimum=16)
    while True:
        half = 2.0 * np.pi * np.arange(n_phi // 2) / n_phi  # [0, pi)
        G_half = green(half)
        G = np.concatenate([G_half, np.conj(G_half)])  # G(phi + pi) = conj G(phi)
        normal = G[:, 2, 2].real
        odd = np.stack([G[:, 0, 2].imag, G[:, 1, 2].imag])
        modulus = 2.0 / normal.mean()
        n = np.fft.fftfreq(n_phi, 1.0 / n_phi).round().astype(int)
        c_normal = np.fft.fft(normal) / n_phi * np.exp(0.5j * np.pi * n) / (2 * np.pi)
        J = np.where(n % 2 == 1, 2 * np.pi * (-1.0) ** ((np.abs(n) - 1) // 2), 0.0)
        c_odd = -np.fft.fft(odd, axis=1) / n_phi * J / (4 * np.pi**2)
        coefficients = np.pi * modulus * np.vstack([c_normal[None], c_odd])
        tail = np.abs(coefficients[:, np.abs(n) >= n_phi // 4]).max()
        if tail <= _SERIES_TAIL * np.abs(coefficients).max() or n_phi >= _MAX_N_PHI:
            return coefficients, n_phi, float(modulus)
        n_phi *= 2


def _harmonics(coefficients: np.ndarray, tol: float = 1e-16) -> np.ndarray:
    """Coefficients ``c_k`` for ``k = 0 ... K`` (3, K + 1), cut where every kernel's
    later terms are below ``tol`` of the largest (the ``c_-k`` are their conjugates)."""
    n_phi = coefficients.shape[1]
    positive = coefficients[:, : n_phi // 2]
    significant = np.nonzero(np.abs(positive).max(axis=0) > tol * np.abs(positive).max())[0]
    return positive[:, : max(int(significant.max()), 1) + 1]


def evaluate_series(coefficients: np.ndarray, theta: Any) -> np.ndarray:
    """The real kernels ``sum_k c_k exp(i k theta)`` at ``theta``, shape (3,) + theta's."""
    harmonics = _harmonics(coefficients)
    theta = np.asarray(theta, dtype=float)
    k = np.arange(harmonics.shape[1])
    phases = np.exp(1j * theta[..., None] * k)
    values = 2.0 * (phases @ harmonics.T).real - harmonics[:, 0].real
    return np.moveaxis(values, -1, 0)


def corner_integrals(coefficients: np.ndarray, ax: np.ndarray, ay: np.ndarray) -> np.ndarray:
    """Corner function ``F(x, y) = int_0^x int_0^y g(theta)/r dA`` of the kernels given by
    their Fourier coefficients, for ``x = ax > 0`` and ``y = +-ay`` (``ay > 0``).

    Returns shape (3, 2) + broadcast shape: kernel, sign of ``y`` (+, -).

    The two pieces of the quadrant integral, ``|x| int_0^psi1 g(s psi)/cos psi dpsi`` with
    ``tan psi1 = |y|/|x|`` and ``|y| int_0^chi2 g(s (pi/2 - chi))/cos chi dchi`` with
    ``tan chi2 = |x|/|y|``, are sums ``c_k E_(+-k)`` of the moments
    ``E_k(psi) = int_0^psi exp(i k t)/cos t dt``, which obey
    ``E_(k+1) + E_(k-1) = 2 int_0^psi exp(i k t) dt`` from ``E_0 = asinh(tan psi)`` and
    ``E_1 = psi - i ln cos psi`` (a neutrally stable recurrence), so the cell integrals are
    exact up to the series' truncation and round-off.
    """
    ax, ay = np.broadcast_arrays(np.asarray(ax, float), np.asarray(ay, float))
    harmonics = _harmonics(coefficients)
    K = harmonics.shape[1] - 1
    k = np.arange(K + 1)
    signs = np.array([1.0, -1.0])
    # piece p = 0: angle psi1 = atan(ay/ax), theta = s psi; p = 1: chi2 = atan(ax/ay),
    # theta = s (pi/2 - chi).
    ratio = np.stack([ay / ax, ax / ay])
    angle = np.arctan(ratio)
    # Re(c E_sk) = Re c A - s Im c B (piece 0); Re(d E_-sk) = Re d A + s Im d B with
    # d = c (i s)^k (piece 1); A, B = Re E_k, Im E_k. Shapes (piece, kernel, sign, k).
    c = harmonics[:, None, :]
    d = harmonics[:, None, :] * (1j * signs[:, None]) ** k
    coef_a = np.stack([np.broadcast_to(c.real, d.shape), d.real])
    coef_b = np.stack([-signs[:, None] * c.imag, signs[:, None] * d.imag])
    weight = np.where(k == 0, 1.0, 2.0)
    coef_a = (coef_a * weight).reshape(2, 6, K + 1)
    coef_b = (coef_b * weight).reshape(2, 6, K + 1)
    flat_ratio = ratio.reshape(2, -1)
    flat_angle = angle.reshape(2, -1)
    out = np.zeros((2, 6, flat_ratio.shape[1]))
    # The moments E_k, a block of k at a time (bounded memory), contracted with the
    # coefficients by matrix products.
    block = max(1, min(K + 1, int(1e6 // flat_ratio.size)))
    moments = np.empty((block,) + flat_ratio.shape, dtype=complex)
    e_prev = np.arcsinh(flat_ratio).astype(complex)  # E_0
    e_curr = flat_angle + 0.5j * np.log1p(flat_ratio * flat_ratio)  # E_1
    unit = np.exp(1j * flat_angle)
    power = unit.copy()  # exp(i j angle) for j = 1
    for start in range(0, K + 1, block):
        stop = min(start + block, K + 1)
        for j in range(start, stop):
            if j == 0:
                moments[0] = e_prev
                continue
            moments[j - start] = e_curr
            # E_(j+1) = 2 int_0^angle exp(i j t) dt - E_(j-1)
            e_prev, e_curr = e_curr, 2.0 * (power - 1.0) / (1j * j) - e_prev
            power = power * unit
        used = moments[: stop - start]
        for piece in range(2):
            out[piece] += coef_a[piece, :, start:stop] @ used[:, piece].real
            out[piece] += coef_b[piece, :, start:stop] @ used[:, piece].imag
    pieces = out.reshape((2, 3, 2) + ax.shape)
    scale = np.stack([ax, ay])[:, None, None]
    return (scale * pieces).sum(axis=0) * signs.reshape((1, 2) + (1,) * ax.ndim)


@dataclass(frozen=True)
class AnisotropicKernels:
    """Cell influence tables of one crystal face and tip orientation, for the BEM operators.

    Parameters
    ----------
    green : SurfaceGreen
        The crystal's surface Green's tensor in the grid's frame.
    n_phi : int
        Starting number of angles of the Fourier series (refined automatically).

    Attributes
    ----------
    modulus_GPa : float
        Vlassak-Nix indentation modulus ``M = 2/<G_33>``: the kernels are scaled by
        ``pi M``, so the load is eq. 17 with ``1/lambda = pi M``.
    coefficients : ndarray (3, n_phi)
        Fourier coefficients of the normalised normal and coupling kernels.

    Notes
    -----
    ``tables(n)``, ``spectra(n)`` and ``periodic_inverse(n)`` are cached in the object
    (about 2 MB per grid size at 128 cells); :meth:`clear_cache` drops them.
    """

    green: SurfaceGreen
    n_phi: int = 128
    modulus_GPa: float = field(init=False)
    coefficients: np.ndarray = field(init=False, repr=False, compare=False)
    _cache: dict = field(init=False, repr=False, compare=False, default_factory=dict)

    def __post_init__(self):
        coefficients, n_phi, modulus = angular_series(self.green, self.n_phi)
        object.__setattr__(self, "n_phi", n_phi)
        object.__setattr__(self, "modulus_GPa", modulus)
        object.__setattr__(self, "coefficients", coefficients)

    @classmethod
    def create(cls, voigt_GPa: Any, surface_normal: Any = (0.0, 0.0, 1.0),
               azimuth_deg: float = 0.0) -> AnisotropicKernels:
        """Kernels of the crystal ``voigt_GPa`` (6x6, GPa, crystal frame) on the face with
        outward normal ``surface_normal``, the grid turned by ``azimuth_deg`` (see
        :mod:`.green` for the convention)."""
        return cls(SurfaceGreen(voigt_GPa, surface_normal, azimuth_deg))

    def __reduce__(self):
        return (AnisotropicKernels, (self.green, self.n_phi))

    def kernel(self, theta: Any) -> np.ndarray:
        """The normalised angular kernels ``(g_n, -g_x, -g_y) pi M`` at ``theta``, shape
        (3,) + theta's: the operator's signs (``u_alpha/h = -(g_alpha * U)``)."""
        values = evaluate_series(self.coefficients, theta)
        values[1:] *= -1.0
        return values

    def clear_cache(self) -> None:
        """Forget the tables and spectra of the grid sizes served so far."""
        self._cache.clear()

    def tables(self, n: int) -> CellKernels:
        """Unit-cell tables for an ``n x n`` grid (multiply by the cell width), with the
        layout of :func:`~.kernels.cell_kernels`."""
        key = ("tables", int(n))
        if key not in self._cache:
            self._cache[key] = self._assemble(as_int(n, "cells", minimum=1))
        return self._cache[key]

    def spectra(self, n: int) -> tuple:
        """Zero-padded real FFTs of the tables (what :class:`~.operators.FFTOperator`
        convolves with)."""
        key = ("spectra", int(n))
        if key not in self._cache:
            self._cache[key] = padded_spectra(self.tables(n))
        return self._cache[key]

    def periodic_inverse(self, n: int) -> np.ndarray:
        """The preconditioner's reciprocal spectrum of the wrapped normal table."""
        key = ("inverse", int(n))
        if key not in self._cache:
            self._cache[key] = periodic_inverse_spectrum(self.tables(n).normal, n)
        return self._cache[key]

    def _assemble(self, n: int) -> CellKernels:
        edges = np.arange(-n, n, dtype=float) + 0.5  # 2n corner coordinates
        positive = edges[n:]
        # Half the corners: F(-x, -y) = F(x, y) for the even normal kernel and -F for the
        # odd couplings.
        quadrants = corner_integrals(self.coefficients, positive[:, None], positive[None, :])
        half = np.concatenate([quadrants[:, 1, :, ::-1], quadrants[:, 0]], axis=2)
        parity = np.array([1.0, -1.0, -1.0])[:, None, None]
        mirrored = parity * half[:, ::-1, ::-1]
        F = np.concatenate([mirrored, half], axis=1)
        cells = F[:, 1:, 1:] - F[:, :-1, 1:] - F[:, 1:, :-1] + F[:, :-1, :-1]
        cells[1:] *= -1.0  # the operator's sign of the tangential tables
        for table in cells:
            table.setflags(write=False)
        return CellKernels(n=n, normal=cells[0], tangential_x=cells[1],
                           tangential_y=cells[2])
