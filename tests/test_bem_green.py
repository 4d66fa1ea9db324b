"""Surface Green's tensor of an anisotropic half-space (bem.green) against closed forms."""

import numpy as np
import pytest

from nanoindent_ase.bem.green import SurfaceGreen, surface_frame, voigt_to_tensor


def isotropic_voigt(E, nu):
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    mu = E / (2 * (1 + nu))
    voigt = np.zeros((6, 6))
    voigt[:3, :3] = lam
    voigt[[0, 1, 2], [0, 1, 2]] = lam + 2 * mu
    voigt[[3, 4, 5], [3, 4, 5]] = mu
    return voigt


def cubic_voigt(c11, c12, c44):
    voigt = np.zeros((6, 6))
    voigt[:3, :3] = c12
    voigt[[0, 1, 2], [0, 1, 2]] = c11
    voigt[[3, 4, 5], [3, 4, 5]] = c44
    return voigt


PHI = np.linspace(0.0, 2 * np.pi, 37)


@pytest.mark.parametrize("nu", [0.0, 0.3])
@pytest.mark.parametrize("normal", [(0, 0, 1), (1, 1, 1), (0.3, -0.2, 0.9)])
def test_isotropic_closed_forms(nu, normal):
    E = 100.0
    G = SurfaceGreen(isotropic_voigt(E, nu), normal, azimuth_deg=17.0)(PHI)
    np.testing.assert_allclose(G[:, 2, 2].real, 2 * (1 - nu**2) / E, rtol=1e-13)
    coupling = (1 - 2 * nu) * (1 + nu) / E
    # Boussinesq: the surface moves radially toward the load, u_alpha = i c m_alpha p/|k|.
    np.testing.assert_allclose(G[:, 0, 2], 1j * coupling * np.cos(PHI), atol=1e-14)
    np.testing.assert_allclose(G[:, 1, 2], 1j * coupling * np.sin(PHI), atol=1e-14)
    np.testing.assert_allclose(G, np.conj(np.swapaxes(G, 1, 2)), atol=1e-15)  # Hermitian
    # Tangential-tangential: Cerruti, 2(1+nu)/E [1 - nu m m^T]
    m = np.stack([np.cos(PHI), np.sin(PHI)], axis=1)
    expected = 2 * (1 + nu) / E * (np.eye(2) - nu * m[:, :, None] * m[:, None, :])
    np.testing.assert_allclose(G[:, :2, :2].real, expected, atol=1e-14)


def test_near_isotropic_has_no_eigenvector_breakdown():
    E, nu = 100.0, 0.3
    iso = isotropic_voigt(E, nu)
    c11, c12 = iso[0, 0], iso[0, 1]
    zener = 1 + 1e-9
    near = cubic_voigt(c11, c12, zener * (c11 - c12) / 2)
    G = SurfaceGreen(near, (0, 0, 1))(PHI)
    np.testing.assert_allclose(G[:, 2, 2].real, 2 * (1 - nu**2) / E, rtol=1e-8)
    np.testing.assert_allclose(G[:, 0, 2].imag, (1 - 2 * nu) * (1 + nu) / E * np.cos(PHI),
                               atol=1e-10)


@pytest.mark.parametrize("name", ["Cu", "LiF"])
@pytest.mark.parametrize("normal", [(0, 0, 1), (0, 1, 1), (1, 1, 1)])
def test_vlassak_nix_modulus_agrees_with_materials(name, normal):
    from nanoindent_ase.materials import get_material, indentation_modulus

    crystal = get_material(name)
    green = SurfaceGreen(crystal.voigt_GPa, normal, azimuth_deg=11.0)
    assert green.indentation_modulus_GPa() == pytest.approx(
        indentation_modulus(crystal, normal), rel=1e-9)


def test_cubic_symmetry_of_the_coupling():
    # (001) of a cubic crystal: G(phi + 90 deg) is G(phi) turned by 90 deg.
    G = SurfaceGreen(cubic_voigt(168.4, 121.4, 75.4), (0, 0, 1))
    phi = np.linspace(0, np.pi, 7)
    a, b = G(phi), G(phi + np.pi / 2)
    np.testing.assert_allclose(b[:, 2, 2], a[:, 2, 2], rtol=1e-12)
    np.testing.assert_allclose(b[:, 0, 2], -a[:, 1, 2], atol=1e-15)
    np.testing.assert_allclose(b[:, 1, 2], a[:, 0, 2], atol=1e-15)
    # Anisotropic: the normal part varies with phi
    assert np.ptp(a[:, 2, 2].real) > 1e-4 * a[0, 2, 2].real


def test_surface_frame_convention():
    np.testing.assert_allclose(surface_frame((0, 0, 1)), np.eye(3))
    q = surface_frame((0, 1, 1))
    np.testing.assert_allclose(q[0], [1, 0, 0], atol=1e-15)
    q = surface_frame((1, 1, 1))
    np.testing.assert_allclose(q[0], np.array([2, -1, -1]) / np.sqrt(6))
    np.testing.assert_allclose(q @ q.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(q) == pytest.approx(1.0)
    q = surface_frame((0, 0, 1), 90.0)
    np.testing.assert_allclose(q[0], [0, 1, 0], atol=1e-15)


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="6x6"):
        voigt_to_tensor(np.eye(5))
    with pytest.raises(ValueError, match="positive definite"):
        voigt_to_tensor(-np.eye(6))
    with pytest.raises(ValueError, match="surface_normal"):
        SurfaceGreen(np.eye(6), (0, 0, 0))
