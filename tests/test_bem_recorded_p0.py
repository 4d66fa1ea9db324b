"""P0 unchanged by the speed work of issue 15 (carried parts, pruned transforms, FFTW):
values recorded from the implementation before it (commit e3aa36e), kept here."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from nanoindent_ase import BluntedBerkovich, solve
from nanoindent_ase.bem import FFTOperator, Grid, make_operator
from nanoindent_ase.model import ContactProblem, solve_sweep
from nanoindent_ase.model.substrate import Substrate
from nanoindent_ase.tips import Paraboloid

#: P0 recorded from e3aa36e (numpy transforms, field recomputed at each depth).
RECORDED = {
    "td_1_0": 1.351062541993672,
    "td_03_03": 1.3068333072175253,
    "notd_1_05": 1.2878258326793457,
    "exact_3_02": 1.3889086845751006,
    "paraboloid_nu_neg": 0.3329072045202206,
    "grid64": 1.3264585900010437,
    "dense_paper": 1.351550047955479,
    "crystal_111": 1.3178957323551357,
}
SWEEP_DEPTHS = np.linspace(0.05, 1.0, 8)
SWEEP_RECORDED = [1.2955232574024782, 1.302748506857232, 1.3075274857850092,
                  1.3113969894147246, 1.314745914703858, 1.3177449888109665,
                  1.3204873913259614, 1.3230346136882178]
EXACT_SWEEP_DEPTHS = np.linspace(0.5, 2.0, 6)
EXACT_SWEEP_RECORDED = [1.3203060427279838, 1.3282794673676728, 1.3346902706719528,
                        1.3401622854668613, 1.3451241916997492, 1.3504835024778823]


def _cubic(c11, c12, c44):
    voigt = np.zeros((6, 6))
    voigt[:3, :3] = c12
    voigt[[0, 1, 2], [0, 1, 2]] = c11
    voigt[[3, 4, 5], [3, 4, 5]] = c44
    return voigt


def _case(name, fft_backend="numpy"):
    tip = BluntedBerkovich()
    options = {"fft_backend": fft_backend}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if name == "td_1_0":
            return solve(tip, 1.0, 0.0, tol=1e-4, **options)
        if name == "td_03_03":
            return solve(tip, 0.3, 0.3, tol=1e-4, **options)
        if name == "notd_1_05":
            return solve(tip, 1.0, 0.5, tangential=False, tol=1e-4, **options)
        if name == "exact_3_02":
            return solve(BluntedBerkovich(shape="exact"), 3.0, 0.2, tol=1e-4, **options)
        if name == "paraboloid_nu_neg":
            return solve(Paraboloid(), 0.1, -0.5, tol=1e-4, **options)
        if name == "grid64":
            return solve(tip, 0.5, 0.1, grid=64, **options)
        if name == "dense_paper":
            return solve(tip, 1.0, 0.0, grid="paper", operator="dense")
        substrate = Substrate.anisotropic(_cubic(168.4, 121.4, 75.4), surface_normal=(1, 1, 1))
        return solve(tip, 1.0, tol=1e-4, substrate=substrate, **options)


@pytest.mark.parametrize("name", sorted(RECORDED))
def test_P0_as_recorded_before_the_speed_work(name):
    assert _case(name).P0 == pytest.approx(RECORDED[name], rel=1e-6)


def test_sweep_with_carried_parts_as_recorded():
    sweep = solve_sweep(BluntedBerkovich(), SWEEP_DEPTHS, 0.3, tol=1e-4)
    assert sweep.grids == (64, 96, 128, 160)
    np.testing.assert_allclose(sweep.P0, SWEEP_RECORDED, rtol=1e-6)


@pytest.mark.slow
def test_sweep_of_the_exact_tip_as_recorded():
    # The exact cap's gap changes with depth: fields and coupling are rebuilt per depth,
    # the carried convolutions still serve.
    sweep = solve_sweep(BluntedBerkovich(shape="exact"), EXACT_SWEEP_DEPTHS, 0.25, tol=1e-4)
    np.testing.assert_allclose(sweep.P0, EXACT_SWEEP_RECORDED, rtol=1e-6)


def test_operator_parts_combine_and_columns_agree_with_apply():
    grid = Grid(20, 2.0)
    problem = ContactProblem.create(BluntedBerkovich(), 0.7, 0.1)
    operator = FFTOperator(grid, problem.coupling(grid))
    rng = np.random.default_rng(3)
    u = rng.random((20, 20))
    dense = make_operator(grid, problem.coupling(grid), "dense")
    np.testing.assert_allclose(operator.apply(u), dense.apply(u), rtol=0, atol=1e-12)
    np.testing.assert_allclose(operator.combine(operator.parts(u)), dense.apply(u), atol=1e-12)
    cells = np.array([0, 37, 211, 399])
    sparse = np.zeros(400)
    sparse[cells] = [0.5, -1.0, 2.0, 0.25]
    by_columns = operator.parts_columns(cells, sparse[cells])
    by_fft = operator.parts(sparse.reshape(20, 20))
    assert len(by_columns) == 3
    for a, b in zip(by_columns, by_fft):
        np.testing.assert_allclose(a, b, atol=1e-12)


def test_unknown_fft_backend_is_a_one_line_error_naming_it():
    with pytest.raises(ValueError, match="fft_backend.*'fftw3'") as caught:
        FFTOperator(Grid(8, 1.0), fft_backend="fftw3")
    assert "\n" not in str(caught.value)
    with pytest.raises(ValueError, match="fft_backend"):
        solve(BluntedBerkovich(), 1.0, 0.0, fft_backend=None)


def test_results_summarise_as_dict_and_report_as_text():
    solution = _case("td_1_0")
    assert isinstance(solution.summary(), dict)
    text = solution.report()
    assert isinstance(text, str) and "P0 = 1.3510625" in text and "with TD" in text
    sweep = solve_sweep(BluntedBerkovich(), [0.5, 1.0], 0.0, tol=1e-3)
    assert sweep.summary()["depths"] == 2
    assert "2 depths" in sweep.report()


@pytest.mark.parametrize("backend", ["pyfftw", "pyfftw-measure"])
def test_fftw_backend_gives_numpy_numbers(backend):
    pytest.importorskip("pyfftw")
    grid = Grid(24, 2.0)
    problem = ContactProblem.create(BluntedBerkovich(), 0.7, 0.1)
    u = np.random.default_rng(5).random((24, 24))
    numpy_op = FFTOperator(grid, problem.coupling(grid))
    fftw_op = FFTOperator(grid, problem.coupling(grid), fft_backend=backend)
    for a, b in zip(numpy_op.parts(u), fftw_op.parts(u)):
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-13)
    inverse = numpy_op.approximate_inverse(u)
    np.testing.assert_allclose(fftw_op.approximate_inverse(u), inverse, rtol=0,
                               atol=1e-13 * np.abs(inverse).max())
    # A second operator on the same grid reuses the thread's plans: same numbers again.
    again = FFTOperator(grid, problem.coupling(grid), fft_backend=backend)
    np.testing.assert_allclose(again.apply(u), numpy_op.apply(u), rtol=0, atol=1e-13)


def test_fftw_solve_gives_the_recorded_P0():
    pytest.importorskip("pyfftw")
    for name in ("td_1_0", "crystal_111"):
        assert _case(name, "pyfftw").P0 == pytest.approx(RECORDED[name], rel=1e-6)
