"""Starts of a load-curve sweep (``model/sweep.py``): the least-squares start from the
known depths' pressures must carry the exact field of the pressure it returns, and never
start worse than the linear extrapolation it contains."""

from __future__ import annotations

import numpy as np
import pytest

from nanoindent_ase.bem import Grid
from nanoindent_ase.model import ContactProblem
from nanoindent_ase.model.sweep import least_squares_start, predict
from nanoindent_ase.tips import BluntedBerkovich


def _known_depths(depths, cells=48, poisson=0.3):
    problem = ContactProblem.create(BluntedBerkovich(), depths[0], poisson)
    grid = Grid(cells, 2.0)
    known, v = [], None
    for depth in depths:
        solution = problem.at_depth(depth).solve_on(grid, v, tol=1e-6)
        known.append((depth, solution.v, solution.parts))
        v = solution.v
    return problem, grid, known


def _inner_residual(operator, rhs, start):
    """``|rhs - K max(start, 0)|_2`` on the start's contact, over ``|rhs|_2`` there."""
    active = start > 0
    field = operator.apply(np.maximum(start, 0.0))
    return np.linalg.norm((rhs - field)[active]) / np.linalg.norm(rhs[active])


# 0.02: no cell outside the contact; 0.1: known pressures outside it; 0.2: also cells
# of the contact where the combination is negative, which leave it.
@pytest.mark.parametrize("step", [0.02, 0.1, 0.2])
def test_least_squares_start_carries_the_field_of_its_own_pressure(step):
    depths = [1.0, 1.0 - step, 1.0 - 2 * step]
    problem, grid, known = _known_depths(depths[:2])
    target = problem.at_depth(depths[2])
    rhs, gradient = target.tip_fields(grid)
    operator = target.operator_on(grid, gradient)
    initial = predict(known, depths[2])
    fitted = least_squares_start(operator, known, initial, rhs)
    assert fitted is not None
    start, parts = fitted
    # The contact of the extrapolation it was fitted on, less the cells it leaves.
    assert not np.any((start > 0) & ~(initial > 0))
    if step == 0.2:
        assert np.count_nonzero((initial > 0) & ~(start > 0)) > 0
    for carried, fresh in zip(parts, operator.parts(np.maximum(start, 0.0))):
        np.testing.assert_allclose(carried, fresh, rtol=0, atol=1e-12)
    # Never worse than the linear extrapolation on the same contact (a shrinking
    # contact: the known pressures reach outside it, which the start must not).
    assert _inner_residual(operator, rhs, start) <= _inner_residual(operator, rhs, initial)


def test_least_squares_start_needs_two_known_depths():
    problem, grid, known = _known_depths([1.0])
    target = problem.at_depth(0.95)
    rhs, gradient = target.tip_fields(grid)
    operator = target.operator_on(grid, gradient)
    assert least_squares_start(operator, known, predict(known, 0.95), rhs) is None


def test_least_squares_start_is_refused_by_an_operator_without_reusable_parts():
    problem, grid, known = _known_depths([1.0, 0.97])
    dense = ContactProblem.create(BluntedBerkovich(), 0.94, 0.3, operator="dense")
    rhs, gradient = dense.tip_fields(grid)
    operator = dense.operator_on(grid, gradient)
    assert least_squares_start(operator, known, predict(known, 0.94), rhs) is None


def test_least_squares_coefficients_are_numpys_and_dependent_columns_give_none():
    from nanoindent_ase.model.sweep import _least_squares

    rng = np.random.default_rng(7)
    a = rng.random(500)
    # Nearly parallel columns, as consecutive depths give.
    columns = [a, a + 1e-4 * rng.random(500)]
    target = 0.3 * columns[0] + 0.7 * columns[1] + 1e-6 * rng.random(500)
    reference = np.linalg.lstsq(np.stack(columns, axis=1), target, rcond=None)[0]
    np.testing.assert_allclose(_least_squares(columns, target), reference, rtol=1e-7)
    assert _least_squares([a, 2.0 * a], target) is None


def test_columns_added_into_given_parts_equal_new_columns_added():
    problem, grid, known = _known_depths([1.0])
    operator = problem.operator_on(grid)
    parts = known[0][2]
    cells, values = np.array([5, 400, 1000]), np.array([0.5, -1.0, 0.25])
    fresh = operator.parts_columns(cells, values)
    copies = tuple(part.copy() for part in parts)
    added = operator.parts_columns(cells, values, into=copies)
    assert all(a is c for a, c in zip(added, copies))
    for total, part, column in zip(added, parts, fresh):
        np.testing.assert_allclose(total, part + column, rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="into must hold 3 parts"):
        operator.parts_columns(cells, values, into=copies[:1])
