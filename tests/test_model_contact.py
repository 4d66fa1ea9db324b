"""The dimensionless problem (eq. 15): Hertz, the paper's numbers, invariances, bad input."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nanoindent_ase import BluntedBerkovich, ConvergenceError, Paraboloid, solve
from nanoindent_ase.bem import Grid
from nanoindent_ase.model.table1 import PAPER_TABLE1, table1

HERTZ_P0 = 2 * np.sqrt(2) / (3 * np.pi)  # 0.30011


@pytest.fixture(autouse=True)
def _quiet_validity():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def test_hertz_load():
    s = solve(Paraboloid(), 0.1, 0.5)
    assert s.P0 == pytest.approx(HERTZ_P0, rel=2e-3)
    assert abs(s.P0 - HERTZ_P0) / HERTZ_P0 <= max(3 * s.error_estimate, 1e-4)


def test_hertz_pressure_profile():
    s = solve(Paraboloid(), 0.1, 0.5, grid=96)
    a = np.sqrt(0.5)  # contact radius in units of sqrt(2 h R)
    p0 = 3 * HERTZ_P0 / (2 * np.pi * a * a)
    x, y = np.meshgrid(s.x, s.y, indexing="ij")
    r = np.hypot(x, y)
    inner = r < 0.8 * a
    hertz = p0 * np.sqrt(1 - (r[inner] / a) ** 2)
    assert np.max(np.abs(s.pressure[inner] - hertz)) < 0.02 * p0
    assert s.contact_radius == pytest.approx(a, rel=0.02)


def test_incompressible_td_equals_no_td_and_is_depth_independent():
    tip = BluntedBerkovich()
    with_td = [solve(tip, h, 0.5, grid=48).P0 for h in (0.1, 0.5, 1.0)]
    without = solve(tip, 0.3, 0.5, tangential=False, grid=48).P0
    assert np.allclose(with_td, without, rtol=1e-12)


def test_paper_grid_near_paper_value():
    s = solve(BluntedBerkovich(), 0.5, 0.5, grid="paper")
    assert s.cells == 32 and s.half_width == 6.0
    assert s.P0 == pytest.approx(1.277, rel=0.015)


def test_converged_incompressible_value_and_estimate():
    s = solve(BluntedBerkovich(), 0.5, 0.5, tol=1e-4)
    assert s.error_estimate <= 1e-4
    # The converged value differs from the paper's 1.277 by about 0.85 % (see README).
    assert s.P0 == pytest.approx(1.2879, rel=5e-4)


def test_table1_against_paper():
    rows = table1(h_over_d=(0.1, 0.3, 0.5, 0.7, 1.0), grid=64)
    for row in rows:
        b, _, chi, _ = PAPER_TABLE1[row.poisson]
        assert row.b == pytest.approx(b, rel=0.08), row
        assert abs(row.chi - chi) < 0.05, row


def test_tangential_displacement_and_deviation_at_h_equals_d():
    tip = BluntedBerkovich()
    td = solve(tip, 1.0, 0.0)
    no_td = solve(tip, 1.0, 0.0, tangential=False)
    assert td.max_tangential_over_h == pytest.approx(0.21, abs=0.015)
    deviation = (td.P0 - no_td.P0) / td.P0  # eq. 8
    assert 0.04 <= deviation <= 0.05
    # TD removes most of the strain incompatibility of the model without it (Fig. 3).
    assert td.max_interpenetration < 0.5 * no_td.max_interpenetration


def test_dense_and_fft_solutions_agree():
    tip = BluntedBerkovich()
    a = solve(tip, 0.7, 0.2, grid=Grid(32, 5.5), operator="fft")
    b = solve(tip, 0.7, 0.2, grid=Grid(32, 5.5), operator="dense")
    # The operators agree to 1e-10 (test_bem_operators); the solutions to the Newton
    # tolerance of the iterative inner solve.
    assert a.P0 == pytest.approx(b.P0, rel=1e-7)


def test_grid_convergence_within_error_estimate():
    s = solve(BluntedBerkovich(), 0.5, 0.2, tol=5e-5)
    reference = s.P0
    for cells in (32, 48, 64):
        coarse = solve(BluntedBerkovich(), 0.5, 0.2, grid=Grid(cells, s.half_width))
        assert abs(coarse.P0 - reference) / reference <= coarse.error_estimate + s.error_estimate



def test_auto_estimate_bounds_the_true_error_where_two_grids_fell_short():
    # h/d = 0.5, nu = 0: with the estimate taken against two coarser grids, solve stopped
    # at 96 cells with an estimate of 9.3e-5 and a true error of 1.1e-4
    # (benchmarks/error_estimates.py). The reference: the 256/384/512 grids on the same
    # domain, fitted to P_inf + a n^-2.
    tip = BluntedBerkovich()
    s = solve(tip, 0.5, 0.0, tol=1e-4)
    n = np.array([256.0, 384.0, 512.0])
    values = [solve(tip, 0.5, 0.0, grid=Grid(int(c), s.half_width)).P0 for c in n]
    reference = np.linalg.lstsq(np.column_stack([np.ones(3), n**-2]), values, rcond=None)[0][0]
    true_error = abs(s.P0 - reference) / reference
    assert true_error <= s.error_estimate <= 1e-4

def test_sweep_matches_single_solves_on_its_grid():
    # Continuation (secant predictor, warm starts, fields reused across depths) must give
    # the loads of independent solves on the same grid, to far below its tol.
    from nanoindent_ase.model import solve_sweep

    tip = BluntedBerkovich()
    depths = np.linspace(0.1, 0.6, 6)
    sweep = solve_sweep(tip, depths, 0.3, tol=1e-3)
    grid = Grid(sweep.grids[-1], sweep.half_width)
    for h, P0 in zip(depths, sweep.P0):
        assert P0 == pytest.approx(solve(tip, h, 0.3, grid=grid).P0, rel=2e-6)
    assert np.all(sweep.error_estimate <= 1e-3)


@pytest.mark.parametrize("depths", [[0.5, 0.5, 0.3], [0.3, 0.5, 0.4, 0.4, 0.2], [0.4]])
def test_sweep_takes_repeated_unsorted_and_single_depths(depths):
    from nanoindent_ase.model import solve_sweep

    sweep = solve_sweep(BluntedBerkovich(), depths, 0.3, tol=1e-3)
    grid = Grid(sweep.grids[-1], sweep.half_width)
    for h, P0 in zip(depths, sweep.P0):
        assert P0 == pytest.approx(solve(BluntedBerkovich(), h, 0.3, grid=grid).P0, rel=2e-6)


def test_three_fold_symmetry():
    tip = BluntedBerkovich()
    s = solve(tip, 0.5, 0.1, grid=64)
    x, y = np.meshgrid(s.x, s.y, indexing="ij")
    # Rotating the solution by 120 degrees maps it onto itself (up to interpolation).
    from scipy.interpolate import RegularGridInterpolator

    field = RegularGridInterpolator((s.x, s.y), s.pressure, bounds_error=False, fill_value=0.0)
    c, si = np.cos(2 * np.pi / 3), np.sin(2 * np.pi / 3)
    rotated = field(np.stack([c * x - si * y, si * x + c * y], axis=-1))
    inside = np.hypot(x, y) < 1.8  # well inside the contact, away from its sqrt edge
    scale = s.pressure.max()
    assert np.max(np.abs(rotated[inside] - s.pressure[inside])) < 0.12 * scale
    # The load carried by each 120-degree sector around a face is the same.
    sector = np.floor(((np.arctan2(y, x) + np.pi / 3) % (2 * np.pi)) / (2 * np.pi / 3))
    loads = [s.pressure[sector == k].sum() for k in range(3)]
    assert np.ptp(loads) < 0.01 * np.mean(loads)
    # Mirror symmetry about the face normal (x1 axis) is exact on the grid.
    assert np.allclose(s.pressure, s.pressure[:, ::-1], atol=1e-10 * scale)


def test_orientation_rotates_the_problem_not_the_load():
    a = solve(BluntedBerkovich(orientation=0.0), 0.5, 0.2, grid=64).P0
    b = solve(BluntedBerkovich(orientation=60.0), 0.5, 0.2, grid=64).P0
    assert a == pytest.approx(b, rel=2e-3)


@settings(max_examples=6, deadline=None)
@given(st.floats(0.05, 1.0), st.floats(0.0, 0.45))
def test_td_raises_load_and_load_grows_with_depth(h_over_d, nu):
    tip = BluntedBerkovich()
    no_td = solve(tip, h_over_d, nu, tangential=False, grid=48).P0
    td = solve(tip, h_over_d, nu, grid=48).P0
    deeper = solve(tip, min(1.0, 1.3 * h_over_d), nu, grid=48).P0
    assert td > no_td
    assert deeper >= td - 1e-12


@pytest.mark.parametrize("nu", [0.51, 1.0, -1.0, -2.0, float("nan"), "abc"])
def test_bad_poisson_rejected(nu):
    with pytest.raises(ValueError, match="poisson"):
        solve(BluntedBerkovich(), 0.5, nu)


@pytest.mark.parametrize("h", [0.0, -0.1, float("inf"), float("nan")])
def test_bad_depth_rejected(h):
    with pytest.raises(ValueError, match="h_over_d"):
        solve(BluntedBerkovich(), h, 0.3)


def test_too_coarse_grid_rejected():
    with pytest.raises(ValueError, match="too coarse"):
        solve(Paraboloid(), 0.1, 0.3, grid=Grid(8, 1.0))


def test_truncated_contact_raises():
    # A domain smaller than the contact would return a truncated contact: refuse.
    with pytest.raises(ConvergenceError, match="edge"):
        solve(BluntedBerkovich(), 0.5, 0.3, grid=Grid(32, 3.0))


def test_validity_warning_beyond_cap():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        solve(BluntedBerkovich(), 1.5, 0.3, grid=32)
    assert any("h < d" in str(w.message) for w in caught)
