"""Anisotropic kernels (bem.anisotropic): isotropic limit, quadrature, symmetry, operators."""

import numpy as np
import pytest
from scipy import integrate

from nanoindent_ase.bem import FFTOperator, Grid, cell_kernels
from nanoindent_ase.bem.anisotropic import AnisotropicKernels, corner_integrals
from nanoindent_ase.bem.operators import DenseOperator


def isotropic_voigt(E, nu):
    lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    voigt = np.zeros((6, 6))
    voigt[:3, :3] = lam
    voigt[[0, 1, 2], [0, 1, 2]] = lam + 2 * mu
    voigt[[3, 4, 5], [3, 4, 5]] = mu
    return voigt


def cubic_voigt(c11, c12, c44):
    voigt = np.zeros((6, 6))
    voigt[:3, :3] = c12
    voigt[[0, 1, 2], [0, 1, 2]] = c11
    voigt[[3, 4, 5], [3, 4, 5]] = c44
    return voigt


LIF = cubic_voigt(111.2, 42.0, 62.8)  # Zener ratio 1.8


@pytest.mark.parametrize("nu", [0.0, 0.3])
def test_isotropic_tables_equal_the_boussinesq_ones(nu):
    n = 64
    kernels = AnisotropicKernels.create(isotropic_voigt(70.0, nu), (1, 2, 3), 25.0)
    assert kernels.modulus_GPa == pytest.approx(70.0 / (1 - nu**2), rel=1e-13)
    eps = (1 - 2 * nu) / (2 * (1 - nu))
    ours, ref = kernels.tables(n), cell_kernels(n)
    np.testing.assert_allclose(ours.normal, ref.normal, rtol=0, atol=1e-10)
    np.testing.assert_allclose(ours.tangential_x, eps * ref.tangential_x, rtol=0, atol=1e-10)
    np.testing.assert_allclose(ours.tangential_y, eps * ref.tangential_y, rtol=0, atol=1e-10)


def test_corner_function_against_adaptive_quadrature():
    kernels = AnisotropicKernels.create(LIF, (0, 1, 1), 10.0)

    def reference(x, y):
        # sgn(x) sgn(y) times the integral over the quadrant of (x, y) of g rho_max dtheta
        theta_c = np.arctan2(y, x)
        edge = np.arctan2(0.0, x)  # the quadrant runs from the x axis to the y axis
        other = np.arctan2(y, 0.0)
        out = []
        for i in range(3):
            def f(t, i=i):
                g = kernels.kernel(t)[i] * (1 if i == 0 else -1)
                return g * min(abs(x / np.cos(t)), abs(y / np.sin(t)))
            total = 0.0
            for a, b in ((edge, theta_c), (theta_c, other)):
                lo, hi = sorted((a, b))
                total += integrate.quad(f, lo, hi, epsabs=1e-13, epsrel=1e-13)[0]
            out.append(np.sign(x) * np.sign(y) * total)
        return np.array(out)

    ax, ay = np.array([0.5, 3.5, 2.5]), np.array([1.5, 0.5, 7.5])
    ours = corner_integrals(kernels.coefficients, ax, ay)
    for i in range(3):
        np.testing.assert_allclose(ours[:, 0, i], reference(ax[i], ay[i]), atol=1e-10)
        np.testing.assert_allclose(ours[:, 1, i], reference(ax[i], -ay[i]), atol=1e-10)


def test_far_cells_against_gauss_quadrature():
    kernels = AnisotropicKernels.create(LIF, (1, 1, 1), 0.0)
    n = 16
    tables = kernels.tables(n)
    t, w = np.polynomial.legendre.leggauss(24)
    for ox, oy in ((5, 3), (-7, 2), (0, -9), (12, -12)):
        a = ox + 0.5 * t[:, None] + 0 * t[None, :]
        b = oy + 0.5 * t[None, :] + 0 * t[:, None]
        values = kernels.kernel(np.arctan2(b, a)) / np.hypot(a, b)
        expected = np.einsum("kij,i,j->k", values, w, w) / 4.0
        got = [tab[ox + n - 1, oy + n - 1] for tab in
               (tables.normal, tables.tangential_x, tables.tangential_y)]
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-13)


def test_symmetry_of_the_tables():
    t = AnisotropicKernels.create(LIF, (0, 0, 1), 0.0).tables(12)
    np.testing.assert_allclose(t.normal, t.normal[::-1, ::-1], atol=1e-13)  # even
    np.testing.assert_allclose(t.tangential_x, -t.tangential_x[::-1, ::-1], atol=1e-13)
    np.testing.assert_allclose(t.normal, t.normal.T, atol=1e-13)  # four-fold on (001)
    np.testing.assert_allclose(t.tangential_y, t.tangential_x.T, atol=1e-13)
    assert t.tangential_x[11, 11] == pytest.approx(0.0, abs=1e-14)  # odd self cell
    iso = cell_kernels(12).normal
    assert np.abs(t.normal - iso).max() > 1e-3  # anisotropic indeed


def test_operators_take_the_kernels_and_agree():
    kernels = AnisotropicKernels.create(LIF, (0, 1, 1), 30.0)
    grid = Grid(12, 1.5)
    rng = np.random.default_rng(1)
    coupling = (rng.normal(size=(12, 12)), rng.normal(size=(12, 12)))
    u = rng.random((12, 12))
    fft = FFTOperator(grid, coupling, kernels)
    dense = DenseOperator(grid, coupling, kernels)
    np.testing.assert_allclose(fft.apply(u), dense.apply(u), atol=1e-12)
    idx = np.array([3, 70])
    np.testing.assert_allclose(fft.apply_columns(idx, [1.0, 2.0]),
                               dense.apply_columns(idx, [1.0, 2.0]), atol=1e-12)
    assert kernels.spectra(12) is kernels.spectra(12)  # cached in the object
    kernels.clear_cache()
    assert ("spectra", 12) not in kernels._cache
