"""The shipped tables of every tip: analytic references (Segedin's sphere, Sneddon's
cone), the README's pyramid constants, Hay et al.'s gamma, the exact tip's limits, range
checks, and the reductions the tables rely on."""

import math
import warnings

import numpy as np
import pytest

from nanoindent_ase.model import solve
from nanoindent_ase.model.tables_coupling import CouplingTable
from nanoindent_ase.model.tables_depth import DepthTable
from nanoindent_ase.model.tables_grid import td_eps
from nanoindent_ase.model.universal import (
    TABLE_FILES,
    UniversalTable,
    load_table,
    table_for,
    table_name,
)
from nanoindent_ase.tips import BluntedBerkovich, Cone, Paraboloid, Pyramid, Sphere, hay_gamma
from nanoindent_ase.tips.sphere import segedin_sphere

EXACT = BluntedBerkovich(shape="exact")


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def test_every_shipped_tip_has_its_table():
    assert isinstance(table_for(BluntedBerkovich()), UniversalTable)
    assert isinstance(table_for(Paraboloid(radius_nm=200.0)), UniversalTable)
    assert isinstance(table_for(EXACT), DepthTable)
    assert isinstance(table_for(BluntedBerkovich(shape="exact", orientation=30.0)), DepthTable)
    assert isinstance(table_for(Sphere(radius_nm=500.0)), DepthTable)
    for tip in (Cone(70.3), Pyramid.berkovich(), Pyramid.vickers(), Pyramid.cube_corner()):
        table = table_for(tip)
        assert isinstance(table, CouplingTable) and table.bound
        assert table.tip_label == tip.label()
        assert table.poisson_range[0] <= -0.5  # the brief's range, for every shipped angle


def test_tips_without_a_table_get_none():
    assert table_for(BluntedBerkovich(face_angle=70.0)) is None
    assert table_for(BluntedBerkovich(shape="exact", coupling="paper")) is None
    assert table_for(BluntedBerkovich(coupling="exact")) is None
    assert table_for(Pyramid(5, 60.0)) is None


def test_table_names_and_aliases():
    assert table_name("vickers") == "pyramid4"
    assert table_name("cube-corner") == table_name("berkovich-ideal") == "pyramid3"
    assert table_name("cone:70.3") == "cone"
    assert table_name("sphere:500") == "sphere"
    with pytest.raises(ValueError, match="no shipped table"):
        table_name("wedge")
    assert set(TABLE_FILES) >= {"berkovich-exact", "sphere", "cone", "pyramid3", "pyramid4"}


@pytest.mark.parametrize("h_over_R", [0.012, 0.05, 0.13, 0.24])
def test_sphere_without_td_is_segedin(h_over_R):
    table = table_for(Sphere())
    P0, a0 = segedin_sphere(h_over_R)
    assert abs(float(table(h_over_R, 0.2, tangential=False)) - P0) / P0 <= table.error_estimate
    area = float(table.contact_area(h_over_R, 0.2, tangential=False))
    assert abs(area - np.pi * a0 ** 2) / (np.pi * a0 ** 2) <= table.contact_area_error
    # nu = 0.5 with TD is the same problem (eps = 0)
    assert float(table(h_over_R, 0.5)) == pytest.approx(float(table(h_over_R, 0.3, False)))


def test_sphere_with_td_tends_to_the_paraboloid_as_h_over_R_vanishes():
    """At h/R -> 0 the exact cap is the paraboloid (Hertz): the two tables meet."""
    sphere, paraboloid = table_for(Sphere()), table_for(Paraboloid())
    for nu in (-0.4, 0.0, 0.3):
        rel = abs(float(sphere(0.01, nu)) / float(paraboloid(0.01, nu)) - 1)
        assert rel < 0.01 * 2 + sphere.error_estimate  # O(h/R) apart, h/R = 0.01


def test_cone_without_td_is_sneddon():
    table = table_for(Cone(70.3))
    assert abs(float(table(1.0, 0.3, tangential=False)) - 2 / np.pi ** 2) \
        <= table.error_estimate * 2 / np.pi ** 2
    area = float(table.contact_area(3.0, 0.1, tangential=False))
    sneddon = np.pi * (2 / np.pi) ** 2
    assert abs(area - sneddon) / sneddon <= table.contact_area_error


@pytest.mark.parametrize("nu", [0.0, 0.2, 0.3, 0.4])
def test_cone_td_gamma_is_hay_bolshakov_pharr(nu):
    """Hay et al.'s formula for the 70.3 deg cone: within 0.1 % (README: 0.07 %)."""
    table = table_for(Cone(70.3))
    gamma = float(table(1.0, nu)) / float(table(1.0, nu, tangential=False))
    assert gamma == pytest.approx(hay_gamma(70.3, nu), rel=1e-3)


def test_ideal_berkovich_constants_are_the_readmes():
    """C = pi tan(theta) P0: 1.9185 without TD, 2.041 with TD at nu = 0.3 (Larsson's FE
    2.035), measured by BEM on 64-128 cells (README, 'Other tips')."""
    tip = Pyramid.berkovich()
    table = table_for(tip)
    C_notd = tip.load_constant(float(table(1.0, 0.3, tangential=False)))
    C_td = tip.load_constant(float(table(1.0, 0.3)))
    assert C_notd == pytest.approx(1.9185, rel=5e-4)
    assert C_td == pytest.approx(2.041, rel=1e-3)
    assert C_td == pytest.approx(2.035, rel=5e-3)


def test_a_self_similar_p0_depends_on_eps_cot_alone():
    """The reduction behind the family tables: two cones (and two pyramids) with the same
    k = eps cot(angle) are the same problem, on the same grid to round-off."""
    for make in (Cone, lambda a: Pyramid(3, a)):
        a, b = make(70.3), make(55.0)
        nu_a = 0.1
        k = td_eps(nu_a) / math.tan(math.radians(70.3))
        eps_b = k * math.tan(math.radians(55.0))
        nu_b = (1 - 2 * eps_b) / (2 * (1 - eps_b))
        pa = solve(a, 1.0, nu_a, grid=48).P0
        pb = solve(b, 1.0, nu_b, grid=48).P0
        assert pa == pytest.approx(pb, rel=1e-9)


def test_vickers_and_cube_corner_share_nothing_but_their_family():
    vickers, cube = table_for(Pyramid.vickers()), table_for(Pyramid.cube_corner())
    berkovich = table_for(Pyramid.berkovich())
    assert vickers.name == "pyramid4" and cube.name == berkovich.name == "pyramid3"
    # without TD a 3-faced pyramid's P0 is one number, whatever the face angle
    assert float(cube(1.0, 0.2, False)) == float(berkovich(1.0, 0.0, False))
    # the sharper cube corner couples more strongly: larger TD correction
    assert float(cube(1.0, 0.0)) / float(cube(1.0, 0.0, False)) > \
        float(berkovich(1.0, 0.0)) / float(berkovich(1.0, 0.0, False))


def test_exact_tip_meets_the_ideal_pyramid_deep_down():
    """Deep down the exact tip is the ideal pyramid at h + d (README: 0.03 % at h/d = 20):
    P0_exact = tan(theta) P0_pyramid (1 + x)^2 / (sqrt(2) x^1.5), with the same coupling
    k = eps cot(theta) on the faces."""
    exact, pyramid = table_for(EXACT), table_for(Pyramid.berkovich())
    tan = math.tan(math.radians(65.3))
    for x in (20.0, 45.0):
        for nu, td in ((0.3, False), (0.0, True), (-0.4, True)):
            expected = tan * float(pyramid(1.0, nu, td)) * (1 + x) ** 2 / (math.sqrt(2) * x ** 1.5)
            bound = 1e-3 + exact.error_estimate + pyramid.error_estimate
            assert abs(float(exact(x, nu, td)) / expected - 1) <= bound


def test_exact_tip_starts_as_the_paper_cap():
    """At h/d = 0.01 the exact arcs and the paraboloid cap of eq. 5 agree to O(h/d)
    (README: 0.02 % at h/d = 0.05) without TD."""
    exact, cap = table_for(EXACT), table_for(BluntedBerkovich())
    assert float(exact(0.01, 0.0, False)) == pytest.approx(cap.P0_half, rel=5e-4)


def test_exact_table_within_its_stored_error_of_fresh_bem_fast():
    """Three points between the nodes against fresh BEM at the table's check tolerance
    (the 40-point check is the slow test below and benchmarks/tables_accuracy.py)."""
    table = table_for(EXACT)
    for h, nu in ((0.017, 0.21), (0.9, 0.47), (0.23, 0.44)):
        bem = solve(EXACT, h, nu, tol=table.errors.check_tol)
        assert abs(float(table(h, nu)) - bem.P0) / bem.P0 <= table.error_estimate


def _random_points(table, n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = table.h_over_d_range
    nu_lo, nu_hi = table.poisson_range
    h = np.exp(rng.uniform(np.log(lo), np.log(hi), n))
    nu = rng.uniform(nu_lo, nu_hi, n)
    return h, nu


@pytest.mark.slow
def test_exact_table_within_its_stored_error_at_40_random_points():
    from nanoindent_ase.model.tables_build import converged_solve

    table = table_for(EXACT)
    h, nu = _random_points(table, 40, seed=15)
    values = table(h, nu)
    for x, p, value in zip(h, nu, values):
        # solved as the build solves its checks (the 384-cell floor where tol is beyond it)
        bem = converged_solve(EXACT, float(x), float(p), table.errors.check_tol)[0]
        assert abs(value - bem) / bem <= table.error_estimate, (x, p)


@pytest.mark.slow
def test_exact_table_derivative_against_bem_differences():
    """(h/d) dP0/d(h/d) from the spline against central differences of BEM solves on one
    grid, within the stored derivative error."""
    from nanoindent_ase.bem import Grid

    table = table_for(EXACT)
    for x, nu in ((0.07, 0.1), (1.7, -0.3), (12.0, 0.25)):
        ref = solve(EXACT, x, nu, tol=table.errors.check_tol)
        grid = Grid(ref.cells, ref.half_width)
        step = 0.2
        up = solve(EXACT, x * math.exp(step), nu, grid=grid).P0
        down = solve(EXACT, x * math.exp(-step), nu, grid=grid).P0
        fd_bem = (up - down) / (2 * step)
        pair = table(x * math.exp(step), nu) - table(x * math.exp(-step), nu)
        fd_table = float(pair) / (2 * step)
        assert abs(fd_table - fd_bem) / ref.P0 <= table.derivative_error


def test_derivatives_match_the_tables_own_differences():
    cases = [(table_for(EXACT), 2.0, 0.1), (table_for(Sphere()), 0.1, -0.2),
             (load_table("berkovich"), 0.5, 0.0), (load_table("paraboloid"), 0.4, 0.2)]
    for table, x, nu in cases:
        step = 1e-5 * x
        fd = float(table(x + step, nu) - table(x - step, nu)) / (2 * step)
        assert float(table.derivative(x, nu)) == pytest.approx(fd, rel=1e-5, abs=1e-9)
        assert float(table.derivative(x, nu, tangential=False)) == pytest.approx(
            float(table(x + step, nu, False) - table(x - step, nu, False)) / (2 * step),
            abs=1e-6)
    cone = table_for(Cone(70.3))
    assert np.all(cone.derivative(np.array([0.5, 2.0]), 0.2) == 0.0)


def test_range_checks_say_so_and_refuse():
    exact = table_for(EXACT)
    lo, hi = exact.h_over_d_range
    assert lo == pytest.approx(0.01) and hi == pytest.approx(50.0)
    assert exact.poisson_range == pytest.approx((-0.5, 0.5))
    assert exact.covers(np.array([0.02, 30.0]), 0.1)
    assert not exact.covers(80.0, 0.1)
    assert not exact.covers(1.0, -0.7)
    assert exact.covers(1.0, -0.7, tangential=False)  # no TD: every nu is the eps = 0 row
    with pytest.raises(ValueError, match="outside the berkovich-exact table.*method='bem'"):
        exact(80.0, 0.1)
    with pytest.raises(ValueError, match="outside"):
        exact.contact_area(0.001, 0.1)
    with pytest.raises(ValueError, match="poisson"):
        exact(1.0, 0.7)
    assert not exact.covers(1.0, 0.7)
    vickers = table_for(Pyramid.vickers())
    assert vickers.covers(1.0, -0.9)
    cube = table_for(Pyramid.cube_corner())
    assert cube.covers(5.0, -0.5) and not cube.covers(5.0, -0.9)
    with pytest.raises(ValueError, match="outside the pyramid3 table"):
        cube(1.0, -0.9)
    sharp = table_for(Cone(20.0))  # k = eps cot(20) reaches k_max at nu ~ 0.26
    assert sharp.poisson_range[0] > 0.2 and not sharp.covers(1.0, 0.0)
    q_table = load_table("berkovich")
    assert q_table.covers(1.0, -0.9) and not q_table.covers(4.0, -0.5)
    assert not q_table.has_contact_area
    with pytest.raises(ValueError, match="no contact area"):
        q_table.contact_area(0.5, 0.2)


def test_unbound_family_table_refuses_to_answer():
    family = load_table("cone")
    assert not family.bound
    with pytest.raises(ValueError, match="not bound"):
        family(1.0, 0.2)


def test_tables_round_trip_and_broadcast():
    for name in ("berkovich-exact", "sphere", "cone"):
        table = load_table(name)
        again = type(table).from_dict(table.to_dict())
        assert again.errors == table.errors
        if isinstance(table, CouplingTable):
            table, again = table.bind(2.0, "x"), again.bind(2.0, "x")
        h = np.array([[0.05], [0.2]])
        nu = np.array([0.0, 0.25, 0.45])
        assert table(h, nu).shape == (2, 3)
        np.testing.assert_array_equal(table(h, nu), again(h, nu))


def test_stored_errors_are_measured_and_small():
    for name in ("berkovich-exact", "sphere", "cone", "pyramid3", "pyramid4"):
        errors = load_table(name).errors
        assert errors.checks >= 10
        # below the default tol 1e-4, so method="auto" takes every table (issue 15)
        assert 0 < errors.interpolation < errors.P0 < 1e-4
        assert errors.P0 >= errors.interpolation + 0.1 * errors.check_tol
        assert errors.contact_area < 0.08  # a bound for areas counted in cells
    assert load_table("berkovich-exact").errors.derivative < 5e-3


def test_auto_takes_the_exact_tip_and_cube_corner_tables_at_the_default_tol():
    from nanoindent_ase.model import P0Model

    for tip, deepest in ((EXACT, 7.0), (Pyramid.cube_corner(), 1.0)):
        model = P0Model.create(tip, 0.3, h_over_d_max=deepest)  # tol = 1e-4
        assert model.method == "table", tip.label()
        assert model.error_estimate < 1e-4
