"""The public discretised problem: tip fields, coupling, a solve on one grid, the domain."""

import numpy as np
import pytest

from nanoindent_ase.bem import Grid
from nanoindent_ase.model import ContactProblem, solve, td_epsilon
from nanoindent_ase.tips import BluntedBerkovich, Paraboloid

HERTZ_P0 = 2 * np.sqrt(2) / (3 * np.pi)


def test_fields_and_coupling_are_the_tip_on_the_plane():
    tip, grid = BluntedBerkovich(), Grid(16, 2.0)
    problem = ContactProblem.create(tip, 0.5, 0.0)
    assert problem.eps == 0.5 == td_epsilon(0.0) and problem.tangential
    x, y = grid.mesh()
    rhs, (gx, gy) = problem.tip_fields(grid)
    np.testing.assert_array_equal(rhs, 1.0 - tip.gap(x, y, 0.5))
    np.testing.assert_array_equal(problem.rhs(grid), rhs)
    tx, ty = problem.coupling(grid)
    scale = 0.5 * np.sqrt(0.5 / 2.0)  # eps * h/L with L = sqrt(2 h d)
    np.testing.assert_allclose(tx, scale * gx, rtol=1e-15)
    np.testing.assert_allclose(ty, scale * gy, rtol=1e-15)
    # the paper's c(M) M0 of eq. 15: sqrt(2 h/d) eps M0 / s(M), with grad0 f0 = 2 M0 / s
    s = tip.arc_factor(x, y)
    np.testing.assert_allclose(tx, np.sqrt(2 * 0.5) * 0.5 * x / s, rtol=1e-14)
    no_td = ContactProblem.create(tip, 0.5, 0.3, tangential=False)
    assert no_td.coupling(grid) is None and no_td.tip_fields(grid)[1] is None


def test_solve_on_one_grid_is_hertz_and_matches_solve():
    problem = ContactProblem.create(Paraboloid(), 0.1, 0.5)
    half_width, coarse = problem.fitted_domain()
    assert not coarse.touches_edge() and coarse.half_extent() < half_width
    # Hertz: contact radius 1/sqrt(2) in units of sqrt(2 h R); the domain holds it
    assert 1 / np.sqrt(2) < half_width < 1.0
    grid = Grid(64, half_width)
    result = problem.solve_on(grid, coarse.transferred_to(grid))
    assert result.report.converged
    assert result.P0 == pytest.approx(HERTZ_P0, rel=2e-3)
    reference = solve(Paraboloid(), 0.1, 0.5, grid=64)
    assert reference.P0 == pytest.approx(result.P0, rel=1e-8)


def test_at_depth_changes_only_the_depth():
    problem = ContactProblem.create(BluntedBerkovich(), 0.5, 0.2)
    deeper = problem.at_depth(1.0)
    assert deeper.h_over_d == 1.0 and deeper.eps == problem.eps and deeper.tip == problem.tip


def test_bad_arguments_named():
    with pytest.raises(ValueError, match="h_over_d"):
        ContactProblem.create(BluntedBerkovich(), "0.5", 0.2)
    with pytest.raises(ValueError, match="poisson"):
        ContactProblem.create(BluntedBerkovich(), 0.5, 0.6)
    with pytest.raises(ValueError, match="tip"):
        ContactProblem.create(3.0, 0.5, 0.2)
