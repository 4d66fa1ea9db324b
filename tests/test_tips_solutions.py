"""Solved tips against closed forms and published values (grids 64-128, a few seconds each).

Measured (grid 128, see the report of issue 4): Sneddon P0 and contact radius within
0.01 % and 0.2 %; ideal Berkovich C = 1.9185 (7.9 % above the 70.3 deg cone's 1.7780,
Vickers 1.8260, +2.7 %) with pincushion contacts reaching 78 % of the edges; beta* with
the true contact area 1.17 (Berkovich) and 1.07 (Vickers), not King's flat-punch 1.034;
gamma at equal depth within 0.07 % (cone) and 0.6 % (Berkovich) of Hay et al.
"""

import warnings

import numpy as np
import pytest

from nanoindent_ase.model import solve
from nanoindent_ase.tips import BluntedBerkovich, Cone, Pyramid, Sphere, hay_gamma
from nanoindent_ase.tips.cone import SNEDDON_CONTACT_RADIUS, SNEDDON_P0
from nanoindent_ase.tips.sphere import segedin_sphere


@pytest.fixture(autouse=True)
def _quiet_validity():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def test_cone_without_td_is_sneddon():
    s = solve(Cone(70.3), 1.0, 0.3, tangential=False, grid=96)
    assert s.P0 == pytest.approx(SNEDDON_P0, rel=1e-3)
    assert s.contact_radius == pytest.approx(SNEDDON_CONTACT_RADIUS, rel=0.01)
    other = solve(Cone(45.0), 1.0, 0.3, tangential=False, grid=64)  # any angle, same P0
    assert other.P0 == pytest.approx(SNEDDON_P0, rel=1e-3)


@pytest.mark.parametrize("nu", [0.0, 0.2, 0.4, 0.5])
def test_cone_gamma_against_hay_bolshakov_pharr(nu):
    tip = Cone(70.3)
    report = tip.family_report(solve(tip, 1.0, nu, grid=64))
    assert report["gamma"] == pytest.approx(hay_gamma(70.3, nu), rel=0.03)
    assert report["gamma"] == pytest.approx(hay_gamma(70.3, nu), rel=3e-3)  # measured: 0.07 %
    assert report["gamma_equal_area"] <= report["gamma"] + 1e-12
    if nu == 0.5:
        assert report["gamma"] == 1.0 and report["gamma_equal_area"] == 1.0


def test_self_similar_family_report_and_depth_independence():
    tip = Pyramid.berkovich()
    a = solve(tip, 1.0, 0.2, grid=64)
    b = solve(tip, 7.0, 0.2, grid=64)  # h_over_d is ignored by self-similar tips
    assert a.P0 == b.P0
    report = tip.family_report(a)
    assert {"P0", "contact_area", "gamma"} <= set(report)
    assert report["load_constant_C"] == pytest.approx(np.pi * np.tan(np.radians(65.3)) * a.P0)
    assert report["gamma"] == pytest.approx(hay_gamma(70.3, 0.2), rel=0.01)


def test_ideal_berkovich_constant_and_bas_factor():
    berk = solve(Pyramid.berkovich(), 1.0, 0.5, grid=96)
    cone = solve(Cone(70.3), 1.0, 0.5, grid=96)
    vick = solve(Pyramid.vickers(), 1.0, 0.5, grid=96)
    c_berk = Pyramid.berkovich().load_constant(berk.P0)
    c_cone = Cone(70.3).load_constant(cone.P0)
    c_vick = Pyramid.vickers().load_constant(vick.P0)
    assert c_cone == pytest.approx(2 * np.tan(np.radians(70.3)) / np.pi, rel=1e-3)
    # The triangle carries 7.9 % more load than its equal-area cone, the square 2.7 %.
    assert c_berk / c_cone == pytest.approx(1.079, abs=0.005)
    assert c_vick / c_cone == pytest.approx(1.027, abs=0.005)
    # BAS factor with the true (pincushion) contact area: well above King's 1.034 for a
    # flat triangular punch; the cell-counted area still shrinks with refinement.
    beta_berk = Pyramid.berkovich().bas_factor(berk.P0, berk.contact_area)
    beta_vick = Pyramid.vickers().bas_factor(vick.P0, vick.contact_area)
    assert 1.14 < beta_berk < 1.19 and 1.05 < beta_vick < 1.09
    assert Cone(70.3).bas_factor(cone.P0, cone.contact_area) == pytest.approx(1.0, abs=0.005)


def test_cube_corner_is_a_scaled_berkovich_without_td():
    a = solve(Pyramid.cube_corner(), 1.0, 0.3, tangential=False, grid=64)
    b = solve(Pyramid.berkovich(), 1.0, 0.3, tangential=False, grid=64)
    assert a.P0 == pytest.approx(b.P0, rel=1e-9)  # same plane problem, L differs
    td = solve(Pyramid.cube_corner(), 1.0, 0.0, grid=64)
    assert 0.18 < td.max_tangential_over_h < 0.21  # steeper faces, more TD


def test_largest_tangential_displacement_vs_galanov():
    s = solve(Cone(70.3), 1.0, 0.0, grid=64)
    # Galanov reports up to ~22 % of h; the 70.3 deg cone at nu = 0 gives 17.6 %.
    assert 0.16 < s.max_tangential_over_h < 0.19
    assert solve(Cone(70.3), 1.0, 0.3, grid=64).max_tangential_over_h < s.max_tangential_over_h


@pytest.mark.parametrize("h", [0.01, 0.2])
def test_sphere_without_td_is_the_exact_sphere_solution(h):
    s = solve(Sphere(), h, 0.5, grid=64)
    P0, a0 = segedin_sphere(h)
    assert s.P0 == pytest.approx(P0, rel=1e-3)
    assert s.contact_radius == pytest.approx(a0, rel=0.02)
    if h == 0.01:
        assert s.P0 == pytest.approx(2 * np.sqrt(2) / (3 * np.pi), rel=2e-3)  # Hertz


def test_exact_blunted_tip_equals_paraboloid_for_shallow_contacts():
    parab, exact = BluntedBerkovich(), BluntedBerkovich(shape="exact", coupling="paper")
    changes = []
    for h in (0.05, 0.2):
        a = solve(parab, h, 0.3, grid=64).P0
        b = solve(exact, h, 0.3, grid=64).P0
        changes.append(b / a - 1)
    # The exact cap is higher by r^2/(4R^2) ~ h/R: P0 drops by about 0.45 % * h/d.
    assert -1e-3 < changes[0] < 0 and -3e-3 < changes[1] < -3e-4
    assert changes[1] / changes[0] == pytest.approx(4.0, rel=0.25)


@pytest.mark.parametrize("tangential", [False, True])
def test_exact_blunted_tip_tends_to_the_ideal_pyramid(tangential):
    """At h >> d, P -> C E* (h + d)^2 (faces shortened by d); within 0.3 % at h/d = 10
    and 0.1 % at 20 (measured 0.12-0.19 % and 0.02-0.03 %); without the offset
    C E* h^2 is 17 % and 9 % low."""
    nu = 0.3
    C = Pyramid.berkovich().load_constant(
        solve(Pyramid.berkovich(), 1.0, nu, tangential=tangential, grid=96).P0)
    for h, tol in ((10.0, 3e-3), (20.0, 1e-3)):
        blunt = solve(BluntedBerkovich(shape="exact"), h, nu, tangential=tangential, grid=96)
        ideal = C * (1 + 1 / h) ** 2 * np.sqrt(h / 2) / np.pi  # same load in blunt units
        assert blunt.P0 == pytest.approx(ideal, rel=tol)


def test_exact_coupling_raises_the_td_part():
    """Benchmark excerpt (benchmarks/tip_coupling.py): with dR/dphi the TD part of P0 is
    about 22 % larger than with the paper's coupling (P0 +0.3 ... +1.0 % at h/d <= 1)."""
    h, nu = 0.5, 0.0
    paper = solve(BluntedBerkovich(), h, nu, grid=64).P0
    exact = solve(BluntedBerkovich(coupling="exact"), h, nu, grid=64).P0
    no_td = solve(BluntedBerkovich(), h, nu, tangential=False, grid=64).P0
    assert (exact - paper) / (paper - no_td) == pytest.approx(0.22, abs=0.02)
