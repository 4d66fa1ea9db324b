"""The inner solve on the active set (``bem/krylov.py``): GMRES's bounds on the true
residual, checked against the operator applied afresh."""

from __future__ import annotations

import numpy as np
import pytest

from nanoindent_ase.bem import FFTOperator, Grid
from nanoindent_ase.bem.krylov import restricted_solve
from nanoindent_ase.model import ContactProblem
from nanoindent_ase.tips import BluntedBerkovich


def _td_problem(cells=48):
    problem = ContactProblem.create(BluntedBerkovich(), 0.8, 0.2)
    grid = Grid(cells, 2.2)
    rhs, gradient = problem.tip_fields(grid)
    operator = FFTOperator(grid, problem.coupling(grid, gradient))
    # The active set of the undeformed overlap, shrunk: a Newton step's typical set.
    active = rhs > 0.35
    return operator, rhs, active


def _true_residual(operator, rhs, active, p):
    pressure = np.zeros_like(rhs)
    pressure[active] = p
    return (rhs - operator.apply(pressure))[active]


@pytest.mark.parametrize("share", [1e-3, 1e-5])
def test_gmres_holds_the_largest_residual_entry_as_well_as_the_2_norm(share):
    operator, rhs, active = _td_problem()
    b = rhs[active]
    rtol = 1e-3
    bound = share * float(np.abs(b).max())
    p, parts, _ = restricted_solve(operator, active, rhs, None, "gmres", rtol,
                                   max_residual=bound)
    residual = _true_residual(operator, rhs, active, p)
    assert np.linalg.norm(residual) <= rtol * np.linalg.norm(b) * (1 + 1e-9)
    assert np.abs(residual).max() <= bound * (1 + 1e-6)
    # The field returned is that of the solution (what the Newton step uses).
    pressure = np.zeros_like(rhs)
    pressure[active] = p
    np.testing.assert_allclose(operator.combine(parts), operator.apply(pressure),
                               rtol=0, atol=1e-12)


def test_the_max_norm_bound_is_what_makes_the_difference():
    # With the 2-norm bound alone the largest entry stays above the max-norm bound used
    # above: so the bound is doing the work, and the test above can fail.
    operator, rhs, active = _td_problem()
    b = rhs[active]
    p, _, loose_iterations = restricted_solve(operator, active, rhs, None, "gmres", 1e-3)
    residual = _true_residual(operator, rhs, active, p)
    assert np.abs(residual).max() > 1e-5 * np.abs(b).max()
    _, _, tight_iterations = restricted_solve(operator, active, rhs, None, "gmres", 1e-3,
                                              max_residual=1e-5 * float(np.abs(b).max()))
    assert tight_iterations > loose_iterations


def test_a_bound_already_met_takes_no_iteration():
    operator, rhs, active = _td_problem(32)
    p, parts, _ = restricted_solve(operator, active, rhs, None, "gmres", 1e-10)
    guess = np.zeros_like(rhs)
    guess[active] = p
    again, _, iterations = restricted_solve(operator, active, rhs, guess, "gmres", 1e-6,
                                            guess_parts=parts,
                                            max_residual=1e-6 * float(np.abs(rhs).max()))
    assert iterations == 0
    np.testing.assert_array_equal(again, p)


def test_a_newton_tolerance_below_round_off_returns_unconverged_when_asked_to():
    # The tight inner solve's max-norm bound then cannot be met; that must not turn into
    # an inner ConvergenceError escaping raise_on_failure=False (found in review).
    from nanoindent_ase.bem import solve_contact

    operator, rhs, _ = _td_problem()
    v, report = solve_contact(operator, rhs, tol=1e-16, inner_rtol=1e-14,
                              raise_on_failure=False, max_iterations=8)
    assert not report.converged and report.iterations == 8
    assert np.all(np.isfinite(v)) and report.residual < 1e-12
