import numpy as np
import pytest

from nanoindent_ase.bem import ConvergenceError, DenseOperator, FFTOperator, Grid, solve_contact
from nanoindent_ase.bem.reference import fixed_point_contact


def _hertz_problem(n=24, hw=1.0):
    grid = Grid(n, hw)
    x, y = grid.mesh()
    return grid, 1.0 - (x * x + y * y)


def test_solution_satisfies_complementarity():
    grid, rhs = _hertz_problem()
    op = FFTOperator(grid)
    v, report = solve_contact(op, rhs)
    # The inner tolerance (1e-8) bounds the 2-norm of the residual relative to |rhs|_2;
    # the reported residual is a max-norm relative to max |rhs|, so it may be a bit larger.
    assert report.converged and report.residual < 1e-7
    pressure = np.maximum(v, 0)
    displacement = op.apply(pressure)
    contact = pressure > 0
    # In contact the surface follows the tip; outside, the gap is open.
    assert np.allclose(displacement[contact], rhs[contact], atol=1e-8)
    assert np.all(displacement[~contact] >= rhs[~contact] - 1e-8)


@pytest.mark.parametrize("inner", ["direct", "cg"])
def test_direct_and_krylov_agree(inner):
    grid, rhs = _hertz_problem(20)
    op = DenseOperator(grid)
    reference, _ = solve_contact(FFTOperator(grid), rhs, inner="gmres")
    v, _ = solve_contact(op, rhs, inner=inner)
    # Same contact, same load; gaps agree to the Newton tolerance (1e-6 of max |rhs|).
    assert np.array_equal(v > 0, reference > 0)
    assert np.maximum(v, 0).sum() == pytest.approx(np.maximum(reference, 0).sum(), rel=1e-6)
    assert np.allclose(v, reference, atol=1e-5)


def test_cg_refused_for_nonsymmetric_operator():
    grid, rhs = _hertz_problem(12)
    x, y = grid.mesh()
    op = FFTOperator(grid, (0.2 * x, 0.2 * y))
    with pytest.raises(ValueError, match="symmetric"):
        solve_contact(op, rhs, inner="cg")


def test_unconverged_solver_raises_with_diagnostics():
    grid, rhs = _hertz_problem(16)
    with pytest.raises(ConvergenceError) as info:
        solve_contact(FFTOperator(grid), rhs, max_iterations=1)
    assert info.value.report is not None
    assert info.value.report.iterations == 1
    assert not info.value.report.converged


def test_fixed_point_agrees_with_newton_for_weak_coupling():
    grid, rhs = _hertz_problem(16)
    x, y = grid.mesh()
    coupling = (0.05 * x, 0.05 * y)
    full = FFTOperator(grid, coupling)
    newton, _ = solve_contact(full, rhs)
    fixed, report = fixed_point_contact(FFTOperator(grid), full, rhs)
    assert report.converged
    assert np.allclose(newton, fixed, atol=1e-7)


def test_polonsky_keer_matches_newton_without_td():
    from nanoindent_ase.bem.reference import polonsky_keer

    grid, rhs = _hertz_problem(24)
    op = FFTOperator(grid)
    newton, _ = solve_contact(op, rhs)
    pk, report = polonsky_keer(op, rhs)
    assert report.converged
    assert np.allclose(np.maximum(pk, 0), np.maximum(newton, 0), atol=1e-6)


def test_polonsky_keer_refuses_td_operator():
    from nanoindent_ase.bem.reference import polonsky_keer

    grid, rhs = _hertz_problem(12)
    x, y = grid.mesh()
    with pytest.raises(ValueError, match="symmetric"):
        polonsky_keer(FFTOperator(grid, (0.2 * x, 0.2 * y)), rhs)


def test_fixed_point_that_stalls_raises():
    grid, rhs = _hertz_problem(16)
    x, y = grid.mesh()
    full = FFTOperator(grid, (0.8 * x, 0.8 * y))
    with pytest.raises(ConvergenceError, match="fixed-point"):
        fixed_point_contact(FFTOperator(grid), full, rhs, max_iterations=2)


def test_coarse_to_fine_equals_direct_solve():
    from nanoindent_ase.bem.reference import solve_coarse_to_fine

    def build(g):
        x, y = g.mesh()
        return FFTOperator(g), 1.0 - (x * x + y * y)

    grid, rhs = _hertz_problem(64)
    direct, _ = solve_contact(FFTOperator(grid), rhs)
    staged, report = solve_coarse_to_fine(grid, build, levels=2)
    assert report.converged
    assert np.allclose(staged, direct, atol=1e-5)


def test_warm_start_from_a_neighbouring_solution_takes_one_iteration():
    # The neighbour's active set holds for a slightly deeper indent: with warm_start the
    # first inner solve is the tight one and the Newton iteration ends there; without,
    # a loose solve comes first.
    grid, rhs = _hertz_problem()
    op = FFTOperator(grid)
    v, _ = solve_contact(op, rhs)
    _, warm = solve_contact(op, rhs * 1.001, initial=v, warm_start=True)
    _, cold = solve_contact(op, rhs * 1.001, initial=v)
    assert warm.converged and warm.iterations == 1
    assert cold.iterations == 2


def test_fortran_ordered_input_is_solved_like_c_ordered():
    grid, rhs = _hertz_problem()
    op = FFTOperator(grid)
    v, _ = solve_contact(op, rhs)
    w, report = solve_contact(op, np.asfortranarray(rhs))
    assert report.converged and np.allclose(w, v, atol=1e-10)


def test_newton_tightens_an_inner_tolerance_too_loose_for_its_own_tol():
    # An inner 2-norm tolerance of 1e-6 left this max-norm residual at 2.4e-6: with
    # tol=2e-6 the Newton iteration must tighten the inner solve, not stall on a settled
    # active set (it did, for 60 iterations, before). The refinement's 96 -> 128 step.
    from nanoindent_ase import BluntedBerkovich
    from nanoindent_ase.bem.operators import transfer
    from nanoindent_ase.model import ContactProblem

    problem = ContactProblem(BluntedBerkovich(), 0.5, eps=0.5)
    half_width = 5.404930093048536
    v = previous = None
    for cells in (96, 128):
        grid = Grid(cells, half_width)
        rhs, gradient = problem.tip_fields(grid)
        op = FFTOperator(grid, problem.coupling(grid, gradient))
        initial = None if v is None else transfer(v, previous, grid)
        v, report = solve_contact(op, rhs, initial=initial, inner_rtol=1e-6, tol=2e-6,
                                  max_iterations=15)
        previous = grid
    assert report.converged and report.residual < 2e-6


def test_newton_does_not_stall_where_backtracking_on_every_rise_did():
    # Paraboloid with TD (h/R = 0.3, nu = 0), 192 -> 320 -> 384 cells: the full step
    # raises the residual's max-norm once cells cross the contact edge, and backtracking
    # on every rise crept along in steps of 1e-3 for 60 iterations. Damping now acts
    # only on a cycle (a full step back to a visited active set).
    from nanoindent_ase import Paraboloid
    from nanoindent_ase.bem.operators import transfer
    from nanoindent_ase.model import ContactProblem

    problem = ContactProblem(Paraboloid(), 0.3, eps=0.5)
    v = previous = None
    for cells in (192, 320, 384):
        grid = Grid(cells, 0.966)
        rhs, gradient = problem.tip_fields(grid)
        op = FFTOperator(grid, problem.coupling(grid, gradient))
        initial = None if v is None else transfer(v, previous, grid)
        v, report = solve_contact(op, rhs, initial=initial, max_iterations=15)
        previous = grid
    assert report.converged
