import numpy as np
import pytest

from nanoindent_ase.bem import DenseOperator, FFTOperator, Grid


def _coupling(grid, strength=0.3):
    x, y = grid.mesh()
    return strength * x / 10, strength * y / 12


@pytest.mark.parametrize("with_td", [False, True])
def test_dense_and_fft_agree_to_round_off(with_td):
    grid = Grid(20, 3.0)
    coupling = _coupling(grid) if with_td else None
    rng = np.random.default_rng(1)
    u = rng.random((20, 20))
    fft = FFTOperator(grid, coupling).apply(u)
    dense = DenseOperator(grid, coupling).apply(u)
    assert np.max(np.abs(fft - dense)) / np.max(np.abs(dense)) < 1e-10


@pytest.mark.parametrize("with_td", [False, True])
def test_columns_of_the_operator_match_its_application(with_td):
    # apply_columns sums table slices; it must be K applied to the sparse field.
    grid = Grid(24, 3.0)
    coupling = _coupling(grid) if with_td else None
    rng = np.random.default_rng(2)
    index = rng.choice(24 * 24, size=6, replace=False)
    values = rng.normal(size=6)
    u = np.zeros(24 * 24)
    u[index] = values
    u = u.reshape(24, 24)
    for operator in (FFTOperator(grid, coupling), DenseOperator(grid, coupling)):
        expected = operator.apply(u)
        assert np.max(np.abs(operator.apply_columns(index, values) - expected)) < 1e-12


def test_fft_operator_results_survive_later_applications():
    # The transforms write into buffers shared per thread and grid size: what apply and
    # convolutions return must be the caller's own arrays.
    grid = Grid(16, 2.0)
    first, second = FFTOperator(grid, _coupling(grid)), FFTOperator(grid)
    rng = np.random.default_rng(3)
    u, w = rng.random((16, 16)), rng.random((16, 16))
    a = first.apply(u)
    kept = a.copy()
    parts = second.convolutions(w)
    parts_kept = [p.copy() for p in parts]
    first.apply(w)
    second.approximate_inverse(u)
    first.convolutions(u)
    assert np.array_equal(a, kept)
    assert all(np.array_equal(p, q) for p, q in zip(parts, parts_kept))


def test_td_operator_is_not_symmetric_but_normal_one_is():
    grid = Grid(10, 2.0)
    normal = DenseOperator(grid).matrix
    td = DenseOperator(grid, _coupling(grid)).matrix
    assert np.allclose(normal, normal.T, atol=1e-13)
    assert not np.allclose(td, td.T, atol=1e-6)
    assert np.all(np.linalg.eigvalsh(normal) > 0)


def test_zero_coupling_is_the_normal_operator():
    grid = Grid(8, 1.0)
    zeros = np.zeros((8, 8))
    assert FFTOperator(grid, (zeros, zeros)).symmetric


def test_grid_and_coupling_validation():
    with pytest.raises(ValueError, match="cells"):
        Grid(1, 1.0)
    with pytest.raises(ValueError, match="half-width"):
        Grid(8, -1.0)
    with pytest.raises(ValueError, match="shape"):
        FFTOperator(Grid(8, 1.0), (np.zeros((4, 4)), np.zeros((4, 4))))
    with pytest.raises(ValueError, match="dense operator"):
        DenseOperator(Grid(100, 1.0))


def test_operator_scales_with_cell_width():
    u = np.ones((16, 16))
    small = FFTOperator(Grid(16, 1.0)).apply(u)
    large = FFTOperator(Grid(16, 2.0)).apply(u)
    assert np.allclose(large, 2 * small, rtol=1e-12)
