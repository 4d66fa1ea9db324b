"""Hostile input to the model layer: bounded work, fail-fast depths, names in messages."""

import time
import warnings

import numpy as np
import pytest

from nanoindent_ase.bem import ConvergenceError, Grid
from nanoindent_ase.model import P0Model, load_curve_from_modulus, solve, solve_sweep
from nanoindent_ase.tips import BluntedBerkovich, Cone, Pyramid, Sphere, as_tip


@pytest.fixture(autouse=True)
def _quiet_validity():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


@pytest.mark.parametrize("grid", [4096, "4096", Grid(2048, 3.0)])
def test_grid_beyond_the_cap_is_refused_with_an_estimate(grid):
    start = time.process_time()
    with pytest.raises(ValueError, match=r"beyond the cap of 1024.*GB"):
        solve(BluntedBerkovich(), 0.5, 0.3, grid=grid)
    assert time.process_time() - start < 1.0  # refused before any work


@pytest.mark.parametrize("h_over_R", [1.0, 2.0])
def test_sphere_deeper_than_its_radius_fails_fast(h_over_R):
    with pytest.raises(ValueError, match="deeper than its radius"):
        solve(Sphere(), h_over_R, 0.3)
    with pytest.raises(ValueError, match="deeper than its radius"):
        solve_sweep(Sphere(), [0.5, h_over_R], 0.3)
    with pytest.raises(ValueError, match="deeper than its radius"):
        load_curve_from_modulus(100.0, 0.3, bluntness_nm=None, depth_nm=h_over_R * 50.0,
                                tip=Sphere(50.0), n_points=3, method="bem")


def test_out_of_reach_tolerance_stops_on_a_small_grid():
    # A sphere at h/R = 0.5 with TD: the contact nears the equator, the grid-to-grid
    # scatter of P0 stays at 1e-2, and tol=1e-3 would need about 500 cells per side. It
    # ran 3-5 minutes to 384^2 before; now it stops on 96^2 with what it would need.
    with pytest.raises(ConvergenceError, match=r"out of reach.*cells per side"):
        solve(Sphere(), 0.5, 0.3, tol=1e-3)


@pytest.mark.parametrize("call, name", [
    (lambda: solve(BluntedBerkovich(), 0.5, 0.3, tol="1e-3"), "tol"),
    (lambda: solve(BluntedBerkovich(), "0.5", 0.3), "h_over_d"),
    (lambda: solve(BluntedBerkovich(), 0.5, "0.3"), "poisson"),
    (lambda: solve(BluntedBerkovich(), 0.5, 0.3, grid=2.5), "grid"),
    (lambda: Sphere("100"), "radius_nm"),
    (lambda: Cone("70.3"), "half_angle_deg"),
    (lambda: Pyramid(faces=3.5), "faces"),
    (lambda: BluntedBerkovich(face_angle="65.3"), "face_angle"),
    (lambda: load_curve_from_modulus(100.0, 0.3, bluntness_nm=30.0, depth_nm=20.0,
                                     n_points=2.5), "n_points"),
    (lambda: load_curve_from_modulus(1.0e11, 0.3, bluntness_nm=30.0, depth_nm=20.0),
     "reduced_modulus_GPa"),
    (lambda: load_curve_from_modulus(100.0, 0.3, bluntness_nm=30.0, depth_nm=2e-8),
     "depth_nm"),
    (lambda: P0Model.create(BluntedBerkovich(), 0.3, h_over_d_max="2"), "h_over_d_max"),
])
def test_strings_and_bad_numbers_are_refused_with_the_name(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_tip_names_are_accepted_wherever_a_tip_is():
    assert as_tip("cone:70.3") == Cone(70.3)
    assert as_tip(Sphere(100.0)) == Sphere(100.0)
    assert as_tip(None, default=BluntedBerkovich()) == BluntedBerkovich()
    with pytest.raises(ValueError, match="tip must be a Tip"):
        as_tip(70.3)
    with pytest.raises(ValueError, match="unknown tip"):
        as_tip("cone-ish")
    by_name = solve("cone:70.3", 1.0, 0.5, grid=48)
    by_object = solve(Cone(70.3), 1.0, 0.5, grid=48)
    assert by_name.P0 == by_object.P0
    curve = load_curve_from_modulus(100.0, 0.3, bluntness_nm=30.0, depth_nm=20.0,
                                    tip="berkovich", n_points=4)
    reference = load_curve_from_modulus(100.0, 0.3, bluntness_nm=30.0, depth_nm=20.0,
                                        tip=BluntedBerkovich(), n_points=4)
    np.testing.assert_array_equal(curve.load_mN, reference.load_mN)
