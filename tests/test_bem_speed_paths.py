"""The faster forms of issue 15 against the forms they replaced (kept here as references):
the separable bilinear transfer, the trigonometry-free arc factor, the truncated periodic
preconditioner and its gather of the active cells."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.fft
import scipy.ndimage

from nanoindent_ase.bem import FFTOperator, Grid, transfer
from nanoindent_ase.bem.kernels import cell_kernels
from nanoindent_ase.bem.spectra import periodic_inverse_spectrum, preconditioner_period
from nanoindent_ase.tips import BluntedBerkovich


def _map_coordinates_transfer(values, source, target):
    """The transfer before issue 15: scipy.ndimage's bilinear interpolation."""
    index = (target.centres - source.centres[0]) / source.spacing
    ix, iy = np.meshgrid(index, index, indexing="ij")
    return scipy.ndimage.map_coordinates(values, [ix, iy], order=1, mode="nearest")


@pytest.mark.parametrize("source, target", [((24, 1.0), (32, 1.3)), ((96, 2.0), (128, 2.0)),
                                             ((160, 2.0), (64, 2.0)), ((32, 1.5), (48, 1.2))])
def test_transfer_is_scipys_bilinear_interpolation(source, target):
    source, target = Grid(*source), Grid(*target)
    values = np.random.default_rng(3).standard_normal((source.cells, source.cells))
    np.testing.assert_allclose(transfer(values, source, target),
                               _map_coordinates_transfer(values, source, target),
                               rtol=0, atol=2e-15)


def _arctangent_arc_factor(tip, x0, y0):
    """s(M) as eq. 1 writes it (the form before issue 15)."""
    phi = np.arctan2(y0, x0) - np.radians(tip.orientation)
    sector = 2.0 * np.pi / 3.0
    dphi = (phi + sector / 2.0) % sector - sector / 2.0
    gamma = np.arctan(np.tan(np.radians(tip.face_angle)) / np.cos(dphi))
    return np.sin(gamma) / (1.0 - np.sin(gamma))


@pytest.mark.parametrize("orientation", [0.0, 17.0, 60.0, -95.0])
def test_arc_factor_is_eq_1(orientation):
    tip = BluntedBerkovich(orientation=orientation)
    rng = np.random.default_rng(5)
    x0, y0 = rng.standard_normal((2, 5000)) * np.logspace(-6, 3, 5000)
    np.testing.assert_allclose(tip.arc_factor(x0, y0), _arctangent_arc_factor(tip, x0, y0),
                               rtol=1e-14)
    # the origin takes the azimuth 0, as arctan2(0, 0)
    assert tip.arc_factor(0.0, 0.0) == pytest.approx(_arctangent_arc_factor(tip, 1.0, 0.0),
                                                     rel=1e-14)


@pytest.mark.parametrize("n", [4, 7, 24, 128])
def test_preconditioner_spectrum_is_positive_on_its_short_period(n):
    size = preconditioner_period(n)
    assert size >= 1.25 * n and scipy.fft.next_fast_len(size, real=True) == size
    inverse = periodic_inverse_spectrum(cell_kernels(n).normal, n)
    assert inverse.shape == (size, size // 2 + 1)
    # the reciprocal of the truncated single-layer table: positive and finite, its
    # largest value that of the highest frequency, about 1/0.57 (as for the table wrapped
    # onto 2 n, see spectra.periodic_inverse_spectrum)
    assert np.all(np.isfinite(inverse)) and inverse.min() > 0
    if n >= 24:
        assert 0.55 < 1.0 / inverse.max() < 0.6


def test_preconditioner_gathers_the_cells_it_is_asked_for():
    grid = Grid(32, 1.5)
    operator = FFTOperator(grid)
    r = np.random.default_rng(7).standard_normal((32, 32))
    index = np.flatnonzero(np.random.default_rng(8).random(32 * 32) < 0.4)
    cells = np.unravel_index(index, r.shape)
    np.testing.assert_array_equal(operator.approximate_inverse(r, cells),
                                  operator.approximate_inverse(r).ravel()[index])
