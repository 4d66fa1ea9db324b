"""The refined model on a crystal face (model.substrate): isotropic limit, Hertz with the
Vlassak-Nix modulus, the contact's symmetry, the tip's rotation, the API."""

import warnings

import numpy as np
import pytest

from nanoindent_ase.bem import Grid
from nanoindent_ase.model import solve
from nanoindent_ase.model.substrate import AnisotropicP0, Substrate, anisotropic_P0
from nanoindent_ase.tips import BluntedBerkovich, Paraboloid

HERTZ_P0 = 4.0 / (3.0 * np.pi * np.sqrt(2.0))  # P = (4/3) M sqrt(R) h^1.5 in eq. 17's form


def cubic_voigt(c11, c12, c44):
    voigt = np.zeros((6, 6))
    voigt[:3, :3] = c12
    voigt[[0, 1, 2], [0, 1, 2]] = c11
    voigt[[3, 4, 5], [3, 4, 5]] = c44
    return voigt


def isotropic_voigt(E, nu):
    lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    return cubic_voigt(lam + 2 * mu, lam, mu)


CU = cubic_voigt(168.4, 121.4, 75.4)  # Zener 3.2
LIF = cubic_voigt(111.2, 42.0, 62.8)  # Zener 1.8


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


@pytest.mark.parametrize("nu", [0.0, 0.3])
@pytest.mark.parametrize("tangential", [False, True])
def test_isotropic_limit_equals_todays_solver(nu, tangential):
    tip = BluntedBerkovich()
    reference = solve(tip, 0.5, nu, tangential=tangential, grid=32)
    grid = Grid(32, reference.half_width)
    today = solve(tip, 0.5, nu, tangential=tangential, grid=grid)
    crystal = Substrate.anisotropic(isotropic_voigt(100.0, nu), (1, 1, 1), 40.0)
    ours = solve(tip, 0.5, tangential=tangential, grid=grid, substrate=crystal)
    assert ours.P0 == pytest.approx(today.P0, rel=1e-6)
    np.testing.assert_allclose(ours.u0, today.u0, atol=1e-9)
    assert crystal.modulus_GPa == pytest.approx(100.0 / (1 - nu**2), rel=1e-12)


@pytest.mark.parametrize("voigt", [CU, LIF], ids=["Cu", "LiF"])
@pytest.mark.parametrize("normal", [(0, 0, 1), (0, 1, 1)])
def test_paraboloid_without_td_is_hertz_with_the_vlassak_nix_modulus(voigt, normal):
    result = anisotropic_P0(voigt, Paraboloid(), 0.25, poisson=0.3, surface_normal=normal,
                            grid=48)
    # Same grid, isotropic kernels: Hertz up to the discretisation.
    assert result.P0_iso_no_td == pytest.approx(HERTZ_P0, rel=2e-3)
    # The crystal's non-circular contact: a fraction of a per cent (measured: up to
    # 1.1e-3 for Cu on (011), 1e-6 on (001), where the four-fold term acts at second
    # order only).
    assert abs(result.no_td_effect) < 3e-3
    assert result.P0_no_td / HERTZ_P0 == pytest.approx(1.0, abs=5e-3)


def _angular_moment(solution, order):
    x, y = np.meshgrid(solution.x, solution.y, indexing="ij")
    theta = np.arctan2(y, x)
    p = solution.pressure
    return float((p * np.cos(order * theta)).sum() / p.sum())


def test_contact_symmetry_follows_the_crystal():
    tip = Paraboloid()
    on_001 = solve(tip, 0.25, tangential=False, grid=48,
                   substrate=Substrate.anisotropic(LIF, (0, 0, 1)))
    on_011 = solve(tip, 0.25, tangential=False, grid=48,
                   substrate=Substrate.anisotropic(LIF, (0, 1, 1)))
    p1, p2 = on_001.pressure, on_011.pressure
    scale = p1.max()
    # (001): four-fold, (011): two-fold and not four-fold.
    assert np.abs(p1 - np.rot90(p1)).max() < 1e-10 * scale
    assert np.abs(p2 - np.rot90(p2, 2)).max() < 1e-10 * scale
    assert np.abs(p2 - np.rot90(p2)).max() > 0.05 * scale
    # (011): elongated along one in-plane axis (a cos 2 theta moment of the pressure; an
    # isotropic solid or (001) has none).
    assert abs(_angular_moment(on_011, 2)) > 0.01
    assert abs(_angular_moment(on_001, 2)) < 1e-12


@pytest.mark.slow
def test_tip_rotation_symmetry():
    tip = BluntedBerkovich()
    first = solve(tip, 0.25, grid=48, substrate=Substrate.anisotropic(LIF, (0, 0, 1)))
    grid = Grid(48, first.half_width * 1.05)

    def P0(normal, azimuth):
        return solve(tip, 0.25, grid=grid,
                     substrate=Substrate.anisotropic(LIF, normal, azimuth)).P0

    assert P0((0, 0, 1), 90.0) == pytest.approx(P0((0, 0, 1), 0.0), rel=1e-12)
    assert P0((0, 1, 1), 180.0) == pytest.approx(P0((0, 1, 1), 0.0), rel=1e-12)
    # Other angles: physically 30 deg (001) or 60 deg (011) periodic; the changes are
    # small but not zero (measured on 64^2 for LiF: up to 3e-5 on (001), 2e-4 on (011)).
    change = P0((0, 1, 1), 30.0) / P0((0, 1, 1), 0.0) - 1.0
    assert 1e-6 < abs(change) < 2e-3


def test_substrate_round_trip_and_refusals():
    crystal = Substrate.anisotropic(LIF, (0, 1, 1), 12.5)
    again = Substrate.from_dict(crystal.to_dict())
    assert again.modulus_GPa == pytest.approx(crystal.modulus_GPa, rel=1e-15)
    assert again.surface_normal == (0.0, 1.0, 1.0) and again.tip_azimuth_deg == 12.5
    assert Substrate.from_dict(Substrate.isotropic(0.25).to_dict()).poisson == 0.25
    with pytest.raises(ValueError, match="surface_normal"):
        Substrate.anisotropic(LIF, (0, 0, 0))
    with pytest.raises(ValueError, match="positive definite"):
        Substrate.anisotropic(-LIF)
    with pytest.raises(ValueError, match="not both"):
        solve(Paraboloid(), 0.25, 0.3, substrate=crystal)
    with pytest.raises(ValueError, match="Poisson ratio or a substrate"):
        solve(Paraboloid(), 0.25)


def test_solution_reports_the_substrate_and_result_round_trips():
    crystal = Substrate.anisotropic(CU, (1, 1, 1))
    solution = solve(Paraboloid(), 0.25, grid=24, substrate=crystal)
    summary = solution.summary()
    assert summary["substrate"]["kind"] == "anisotropic" and summary["poisson"] is None
    assert solution.counterpart().tangential is False
    result = anisotropic_P0(CU, "paraboloid", 0.25, poisson=0.34, grid=24,
                            surface_normal=(1, 1, 1))
    again = AnisotropicP0.from_dict(result.to_dict())
    assert again == result
    assert result.to_dict()["model_error"] == pytest.approx(result.P0_td / result.P0_iso_td - 1)


def test_sweep_on_an_isotropic_crystal_equals_the_isotropic_sweep():
    from nanoindent_ase.model import solve_sweep

    depths = np.array([0.2, 0.6])
    crystal = Substrate.anisotropic(isotropic_voigt(50.0, 0.25), (0, 1, 1), 5.0)
    ours = solve_sweep(BluntedBerkovich(), depths, substrate=crystal, tol=1e-3)
    today = solve_sweep(BluntedBerkovich(), depths, 0.25, tol=1e-3)
    np.testing.assert_allclose(ours.P0, today.P0, rtol=1e-6)
    assert ours.grids == today.grids


def test_substrate_P0_matches_the_isotropic_P0_model():
    from nanoindent_ase.model import P0Model
    from nanoindent_ase.model.substrate import substrate_P0

    depths = np.array([0.2, 0.5, 0.9])
    P0, dP0 = substrate_P0("berkovich", depths, Substrate.isotropic(0.3), tol=1e-3)
    model = P0Model.create("berkovich", 0.3)
    np.testing.assert_allclose(P0, model(depths), rtol=2e-3)
    np.testing.assert_allclose(dP0, model.derivative(depths), rtol=5e-2)
    with pytest.raises(ValueError, match="positive"):
        substrate_P0("berkovich", [-1.0], Substrate.isotropic(0.3))
