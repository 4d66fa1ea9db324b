"""The fit engine's shortcuts against what they replace (issue 15).

References are the replaced computations written out here (numpy's general solver, the
full HAC fit) or literals recorded from the previous implementation.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from conftest import TUNGSTEN_WORKBOOK

from nanoindent_ase.fitting import fit_bluntness, fit_modulus
from nanoindent_ase.fitting.batch import fit_batch
from nanoindent_ase.fitting.p0 import fit_p0_model, p0_lookup, resolve_tip
from nanoindent_ase.fitting.uncertainty import (
    _solve_normal,
    fit_with_profile,
    gauss_newton,
    pinv_small,
)


@pytest.mark.parametrize("size", [1, 2, 3])
def test_small_normal_equations_are_solved_as_numpy_solves_them(size):
    # Written out for one and two parameters (LU with partial pivoting as LAPACK's gesv):
    # bit for bit numpy's solve on the development machine; any BLAS agrees to rounding.
    rng = np.random.default_rng(size)
    worst = 0.0
    for _ in range(2000):
        J = rng.normal(size=(40, size)) * rng.lognormal(0.0, 3.0, size)
        r = rng.normal(size=40)
        normal, gradient = J.T @ J, J.T @ r
        got = _solve_normal(normal, gradient, J, r)
        expected = -np.linalg.solve(normal, gradient)
        worst = max(worst, float(np.max(np.abs(got - expected) / np.abs(expected))))
    assert worst < 1e-12


def test_a_singular_two_by_two_system_falls_back_to_least_squares():
    J = np.array([[1.0, 2.0], [2.0, 4.0], [3.0, 6.0]])  # dependent columns
    r = np.array([1.0, 0.5, -1.0])
    step = _solve_normal(J.T @ J, J.T @ r, J, r)
    assert np.allclose(step, -np.linalg.lstsq(J, r, rcond=None)[0], rtol=1e-12)


def _line():
    x = np.linspace(0.0, 1.0, 200)
    y = 2.0 + 3.0 * x + 0.01 * np.sin(40.0 * x)

    def residual(p):
        return p[0] + p[1] * x - y

    def jac(p):
        return np.stack([np.ones_like(x), x], axis=1)

    return residual, jac


def test_gauss_newton_with_some_parameters_free_keeps_the_others():
    residual, jac = _line()
    x, _, _, converged = gauss_newton(residual, jac, np.array([0.0, 3.0]),
                                      np.array([-10.0, -10.0]), np.array([10.0, 10.0]), [0])
    assert converged and x[1] == 3.0
    # With the slope held at 3 the intercept is the mean of y - 3 x.
    xs = np.linspace(0.0, 1.0, 200)
    assert x[0] == pytest.approx(np.mean(2.0 + 0.01 * np.sin(40.0 * xs)), rel=1e-12)


def test_gauss_newton_clips_its_steps_into_the_bounds():
    residual, jac = _line()
    x, _, _, _ = gauss_newton(residual, jac, np.array([0.0, 0.0]), np.array([-1.0, -1.0]),
                              np.array([1.0, 1.0]))
    assert np.all(x <= 1.0) and np.all(x >= -1.0)


def test_a_refit_without_errors_has_the_parameters_of_the_full_refit():
    residual, jac = _line()
    keywords = dict(jac=jac, near_start=True)
    full = fit_with_profile(residual, ["a", "b"], [2.0, 3.0], [-10, -10], [10, 10], **keywords)
    bare = fit_with_profile(residual, ["a", "b"], [2.0, 3.0], [-10, -10], [10, 10],
                            errors=False, **keywords)
    assert np.array_equal(bare.x, full.x) and bare.rss == full.rss
    assert np.all(np.isnan(bare.covariance)) and np.all(np.isnan(bare.inflation))
    with pytest.raises(ValueError, match="errors=True"):
        fit_with_profile(residual, ["a", "b"], [2.0, 3.0], [-10, -10], [10, 10], profile=["a"],
                         errors=False, **keywords)


def test_a_lookup_built_once_gives_the_fits_of_the_model_itself(tungsten_curves):
    # A workbook's fits share one P0 lookup (p0_model=p0_lookup(model)): every number as
    # when each fit builds its own from the model.
    tip = resolve_tip("berkovich-exact")
    model = fit_p0_model(tip, 0.28, tangential=True)
    shared = p0_lookup(model)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for curve in tungsten_curves[:2]:
            own = fit_bluntness(curve, reduced_modulus_GPa=309.1, poisson=0.28, tip=tip,
                                p0_model=model)
            reused = fit_bluntness(curve, reduced_modulus_GPa=309.1, poisson=0.28, tip=tip,
                                   p0_model=shared)
            assert (reused.d_nm, reused.d_ci95_nm, reused.pointwise_d_nm, reused.p0_source,
                    reused.p0_error) == (own.d_nm, own.d_ci95_nm, own.pointwise_d_nm,
                                         own.p0_source, own.p0_error)
        own = fit_modulus(tungsten_curves[0], 8.5, poisson=0.28, tip=tip, p0_model=model)
        reused = fit_modulus(tungsten_curves[0], 8.5, poisson=0.28, tip=tip, p0_model=shared)
    assert reused.reduced_modulus_ci95_GPa == own.reduced_modulus_ci95_GPa


def test_p0_model_refuses_what_is_neither_a_model_nor_its_lookup(tungsten_curves):
    with pytest.raises(ValueError, match="p0_model must be .*P0Lookup"):
        fit_bluntness(tungsten_curves[0], reduced_modulus_GPa=309.1, poisson=0.28,
                      p0_model="table")


def test_a_batch_row_is_the_fit_of_its_curve_with_the_batch_lookup(tungsten_curves):
    # fit_batch builds one P0 lookup per (TD, nu) and hands it to every fit: each row's
    # d is the plain fit's, to the last digit.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = fit_batch(TUNGSTEN_WORKBOOK, reduced_modulus_GPa=309.1, poisson=0.28,
                           tip="berkovich-exact", tangential=(True, False), tests=["Test 2"],
                           figures=False, progress=False)
        (row,) = result.rows
        td = fit_bluntness(tungsten_curves[1], reduced_modulus_GPa=309.1, poisson=0.28,
                           tip="berkovich-exact")
        no_td = fit_bluntness(tungsten_curves[1], reduced_modulus_GPa=309.1, poisson=0.28,
                              tip="berkovich-exact", tangential=False)
    assert (row.d_td_nm, row.d_no_td_nm) == (td.d_nm, no_td.d_nm)


@pytest.mark.parametrize("size", [1, 2, 3])
def test_the_small_pseudo_inverse_is_numpys(size):
    rng = np.random.default_rng(10 + size)
    for _ in range(500):
        J = rng.normal(size=(30, size)) * rng.lognormal(0.0, 4.0, size)
        normal = J.T @ J
        # numpy's own steps (the same SVD and products): the same bits on any machine
        assert np.array_equal(pinv_small(normal), np.linalg.pinv(normal))
    singular = np.array([[1.0, 2.0], [2.0, 4.0]])
    assert np.array_equal(pinv_small(singular), np.linalg.pinv(singular))


def test_the_batched_bisection_walk_finds_each_root_to_its_bracket():
    from nanoindent_ase.fitting.pointwise import _bisect

    roots = np.array([-1.3, 0.2, 2.7, 0.0])

    def f(t):
        return t - roots  # broadcast over the grid's rows

    a, b = np.full(4, -5.0), np.full(4, 5.0)
    lo, hi = _bisect(f, a, b, f(a), 30)
    assert np.all(lo <= roots) and np.all(roots <= hi) and np.all(hi - lo <= 10.0 / 2 ** 30)
