"""Vlassak-Nix indentation modulus: isotropic limit, symmetry, Stroh cross-check, batches."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nanoindent_ase.materials import (
    ElasticConstants,
    indentation_moduli,
    indentation_modulus,
    surface_green_g33,
)
from nanoindent_ase.materials.anisotropic import _surface_basis, barnett_lothe_L

CU = ElasticConstants.cubic(168.4, 121.4, 75.4, name="Cu")  # Zener 3.21
KCL = ElasticConstants.cubic(40.5, 6.9, 6.27, name="KCl")  # Zener 0.37
W = ElasticConstants.cubic(522.4, 204.4, 160.6, name="W")  # Zener 1.01


def _cubic_with_zener(zener, C11=200.0, C12=120.0):
    return ElasticConstants.cubic(C11, C12, 0.5 * zener * (C11 - C12))


# ---------------------------------------------------------------- isotropic limit
@pytest.mark.parametrize("E, nu", [(100.0, 0.3), (24.1, 0.29), (1141.0, 0.07), (70.0, -0.4)])
def test_integral_formalism_reproduces_isotropic_closed_form(E, nu):
    isotropic = ElasticConstants.isotropic(E, nu)
    closed_form = E / (1 - nu**2)
    # The numerical path (not the isotropic shortcut) must give g33 = 2(1-nu^2)/E.
    phi = np.linspace(0.0, np.pi, 7)
    for normal in [(0, 0, 1), (1, 2, 3)]:
        g33 = surface_green_g33(isotropic, normal, phi)
        np.testing.assert_allclose(2.0 / g33, closed_form, rtol=1e-10)
    assert indentation_modulus(isotropic) == pytest.approx(closed_form, rel=1e-12)


def test_isotropic_barnett_lothe_tensor():
    # Flamant: L n = mu/(1-nu) n for an isotropic solid (Ting 1996).
    E, nu = 100.0, 0.3
    mu = E / (2 * (1 + nu))
    L = barnett_lothe_L(ElasticConstants.isotropic(E, nu), [1.0, 0.0, 0.0], [0, 0, 1])
    assert L[2, 2] == pytest.approx(mu / (1 - nu), rel=1e-12)
    assert L[1, 1] == pytest.approx(mu, rel=1e-12)  # antiplane part


def test_tends_continuously_to_isotropic_as_zener_goes_to_one():
    reference = _cubic_with_zener(1.0).plane_strain_modulus
    deviations = []
    for eps in (1e-2, 1e-4, 1e-6):
        for zener in (1 - eps, 1 + eps):
            M = indentation_modulus(_cubic_with_zener(zener), (1, 1, 1))
            deviations.append(abs(M / reference - 1))
    # Deviation shrinks in proportion to |A - 1| and vanishes in the limit.
    assert deviations[-1] < 1e-6
    assert deviations[0] > 10 * deviations[2] > 100 * deviations[4]


# ---------------------------------------------------------------- symmetry
@pytest.mark.parametrize(
    "family",
    [
        [(1, 0, 0), (0, 1, 0), (0, 0, 1), (0, 0, -1)],
        [(1, 1, 0), (1, 0, 1), (0, 1, 1), (1, -1, 0)],
        [(1, 1, 1), (-1, 1, 1), (1, -1, -1), (1, 1, -1)],
    ],
)
def test_invariant_under_cubic_symmetry_of_the_normal(family):
    values = [indentation_modulus(CU, normal) for normal in family]
    np.testing.assert_allclose(values, values[0], rtol=1e-12)


def _random_rotation(quaternion):
    w, x, y, z = np.asarray(quaternion) / np.linalg.norm(quaternion)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


unit_interval = st.floats(-1.0, 1.0, allow_nan=False)


@settings(max_examples=25, deadline=None)
@given(q=st.tuples(unit_interval, unit_interval, unit_interval, unit_interval).filter(
    lambda q: np.linalg.norm(q) > 0.1),
    normal=st.tuples(unit_interval, unit_interval, unit_interval).filter(
    lambda n: np.linalg.norm(n) > 0.1))
def test_invariant_under_rotating_crystal_and_normal_together(q, normal):
    rotation = _random_rotation(q)
    expected = indentation_modulus(CU, normal)
    rotated = indentation_modulus(CU.rotated(rotation), rotation @ np.asarray(normal))
    assert rotated == pytest.approx(expected, rel=1e-9)


def test_g33_has_the_in_plane_symmetry_of_the_surface():
    phi = np.linspace(0.0, np.pi, 13)
    g001 = surface_green_g33(CU, (0, 0, 1), phi)
    np.testing.assert_allclose(surface_green_g33(CU, (0, 0, 1), phi + np.pi / 2), g001, rtol=1e-12)
    g111 = surface_green_g33(CU, (1, 1, 1), phi)
    np.testing.assert_allclose(surface_green_g33(CU, (1, 1, 1), phi + np.pi / 3), g111, rtol=1e-10)
    # Cu (001) is genuinely anisotropic in plane, (111) only weakly (sixfold).
    assert np.ptp(g001) / np.mean(g001) > 1e-2


# ---------------------------------------------------------------- independent check
def _stroh_L(constants, m, n):
    """Barnett-Lothe L from Stroh's sextic eigenvectors, L = -2i B B^T (Ting 1996)."""
    C = constants.tensor_GPa

    def ab(a, b):
        return np.einsum("i,ijkl,l->jk", a, C, b)

    Q, R, T = ab(m, m), ab(m, n), ab(n, n)
    T_inv = np.linalg.inv(T)
    N = np.block([[-T_inv @ R.T, T_inv], [R @ T_inv @ R.T - Q, -R @ T_inv]])
    p, xi = np.linalg.eig(N)
    upper = p.imag > 0
    A, B = xi[:3, upper], xi[3:, upper]
    scale = np.sqrt(2 * np.sum(A * B, axis=0))  # normalise 2 a.b = 1
    L = -2j * (B / scale) @ (B / scale).T
    assert np.max(np.abs(L.imag)) < 1e-9 * np.max(np.abs(L.real))
    return L.real


@pytest.mark.parametrize("constants", [CU, KCL])
@pytest.mark.parametrize("normal", [(0, 0, 1), (1, 1, 1), (1, 2, 5)])
def test_integral_L_matches_stroh_eigenvectors(constants, normal):
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    first, second = _surface_basis(n)
    for phi in (0.0, 0.4, 1.3):
        m = np.cos(phi) * first + np.sin(phi) * second
        np.testing.assert_allclose(
            barnett_lothe_L(constants, m, n), _stroh_L(constants, m, n),
            rtol=1e-10, atol=1e-10 * constants.voigt_GPa.max(),
        )


def test_default_resolution_is_converged():
    for normal in [(0, 0, 1), (1, 1, 0), (1, 1, 1), (1, 2, 3)]:
        coarse = indentation_modulus(CU, normal, n_phi=24, n_omega=24)
        default = indentation_modulus(CU, normal)
        fine = indentation_modulus(CU, normal, n_phi=96, n_omega=96)
        assert abs(default - fine) < 1e-9 * fine
        assert abs(coarse - fine) < 1e-6 * fine


# ---------------------------------------------------------------- physics and figures
def test_tungsten_is_nearly_isotropic():
    reference = W.plane_strain_modulus
    for normal in [(0, 0, 1), (1, 1, 0), (1, 1, 1)]:
        assert indentation_modulus(W, normal) == pytest.approx(reference, rel=5e-3)


def test_orientation_ordering_follows_zener_ratio():
    # Zener > 1 (Cu): <111> is the stiff direction, so M(111) > M(110) > M(100);
    # Zener < 1 (KCl): the reverse.
    cu = [indentation_modulus(CU, n) for n in [(0, 0, 1), (1, 1, 0), (1, 1, 1)]]
    kcl = [indentation_modulus(KCL, n) for n in [(0, 0, 1), (1, 1, 0), (1, 1, 1)]]
    assert cu[0] < cu[1] < cu[2]
    assert kcl[0] > kcl[1] > kcl[2]


def test_indentation_averages_out_most_of_the_anisotropy():
    # Young's modulus of Cu differs by ~2.9x between <111> and <100>; the
    # indentation modulus only by ~13 % (Vlassak & Nix's central finding).
    S = CU.compliance
    young_100 = 1 / S[0, 0]
    young_111 = 1 / (S[0, 0] - 2 * (S[0, 0] - S[0, 1] - S[3, 3] / 2) / 3)
    ratio_young = young_111 / young_100
    ratio_m = indentation_modulus(CU, (1, 1, 1)) / indentation_modulus(CU, (0, 0, 1))
    assert ratio_young > 2.5
    assert 1.0 < ratio_m < 1.2


def test_copper_regression_values():
    # Computed by this implementation (checked against the Stroh formalism
    # above); not literature values, which we could not locate to verify.
    assert indentation_modulus(CU, (0, 0, 1)) == pytest.approx(134.013, abs=2e-3)
    assert indentation_modulus(CU, (1, 1, 0)) == pytest.approx(147.386, abs=2e-3)
    assert indentation_modulus(CU, (1, 1, 1)) == pytest.approx(151.584, abs=2e-3)


# ---------------------------------------------------------------- API
def test_accepts_plain_voigt_arrays_and_validates_them():
    assert indentation_modulus(np.array(CU.voigt_GPa), (1, 1, 1)) == indentation_modulus(
        CU, (1, 1, 1)
    )
    with pytest.raises(ValueError, match="positive definite"):
        indentation_modulus(np.ones((6, 6)))


@pytest.mark.parametrize("normal, message", [((0, 0, 0), "non-zero"), ((1, 2), "3-vector"),
                                             (("a", 1, 1), "3-vector")])
def test_bad_normal_rejected(normal, message):
    with pytest.raises(ValueError, match=message):
        indentation_modulus(CU, normal)


def test_bad_resolution_rejected():
    with pytest.raises(ValueError, match="n_phi"):
        indentation_modulus(CU, n_phi=2)
    with pytest.raises(ValueError, match="n_omega"):
        indentation_modulus(CU, n_omega=3.5)


def _reference_M(constants, normal, n_phi=48, n_omega=48):
    """The old per-call path: the mean of g33 by the direct einsum/solve evaluation."""
    phi = np.pi * np.arange(n_phi) / n_phi
    return 2.0 / np.mean(surface_green_g33(constants, normal, phi, n_omega=n_omega))


_CRYSTALS = [CU, KCL, W, _cubic_with_zener(5.0), ElasticConstants.from_voigt(
    [[59.4, 25.6, 21.4, 0, 0, 0], [25.6, 59.4, 21.4, 0, 0, 0], [21.4, 21.4, 61.6, 0, 0, 0],
     [0, 0, 0, 16.4, 0, 0], [0, 0, 0, 0, 16.4, 0], [0, 0, 0, 0, 0, 16.9]], name="Mg-like")]
_NORMALS = [(0, 0, 1), (1, 1, 1), (1, 2, 3), (0.3, -0.2, 0.9)]


def test_batch_equals_single_call_and_the_old_path():
    crystals = [c for c in _CRYSTALS for _ in _NORMALS]
    normals = [n for _ in _CRYSTALS for n in _NORMALS]
    batch = indentation_moduli(crystals, normals, backend="numpy")
    single = [indentation_modulus(c, n) for c, n in zip(crystals, normals)]
    reference = [_reference_M(c, n) for c, n in zip(crystals, normals)]
    np.testing.assert_allclose(batch, single, rtol=1e-10)
    np.testing.assert_allclose(batch, reference, rtol=1e-10)
    # an odd n_omega takes the unpaired quadrature; same numbers as the old path
    odd = indentation_moduli(crystals[:4], normals[:4], n_omega=31, backend="numpy")
    np.testing.assert_allclose(odd, [_reference_M(c, n, n_omega=31)
                                     for c, n in zip(crystals[:4], normals[:4])], rtol=1e-10)


@pytest.mark.slow
def test_numba_backend_equals_numpy():
    pytest.importorskip("numba")
    crystals = [c for c in _CRYSTALS for _ in _NORMALS] * 4
    normals = [n for _ in _CRYSTALS for n in _NORMALS] * 4
    compiled = indentation_moduli(crystals, normals, backend="numba")
    np.testing.assert_allclose(compiled, indentation_moduli(crystals, normals,
                                                            backend="numpy"), rtol=1e-10)
    np.testing.assert_allclose(compiled[:3], [_reference_M(c, n) for c, n in
                                              zip(crystals[:3], normals[:3])], rtol=1e-10)


def test_batch_broadcasts_crystals_and_normals():
    # one crystal, many normals; many crystals, one normal; arrays of Voigt matrices
    many_normals = indentation_moduli(CU, _NORMALS)
    np.testing.assert_allclose(many_normals, [_reference_M(CU, n) for n in _NORMALS],
                               rtol=1e-10)
    stack = np.stack([c.voigt_GPa for c in _CRYSTALS])
    one_normal = indentation_moduli(stack, (1, 1, 0))
    np.testing.assert_allclose(one_normal, [_reference_M(c, (1, 1, 0)) for c in _CRYSTALS],
                               rtol=1e-10)
    # Cu (111) and (100) against Vlassak-Nix's tabulated trend: (111) stiffer than (100)
    assert many_normals[1] > many_normals[0]
    with pytest.raises(ValueError, match="broadcast"):
        indentation_moduli(_CRYSTALS[:2], _NORMALS[:3])


def test_batch_isotropic_rows_take_the_closed_form():
    iso = ElasticConstants.isotropic(100.0, 0.3)
    values = indentation_moduli([iso, CU, iso], (1, 2, 3))
    assert values[0] == pytest.approx(100.0 / (1 - 0.09), rel=1e-12)
    assert values[2] == values[0]
    assert values[1] == pytest.approx(_reference_M(CU, (1, 2, 3)), rel=1e-10)


@pytest.mark.parametrize("bad, message", [
    (np.stack([CU.voigt_GPa, CU.voigt_GPa * 1e9]), "looks like Pa"),
    (np.stack([CU.voigt_GPa, -CU.voigt_GPa]), r"elastic\[1\]"),
    (np.ones((2, 3, 3)), "shape"),
])
def test_batch_refuses_bad_stacks(bad, message):
    with pytest.raises(ValueError, match=message):
        indentation_moduli(bad)


def test_batch_refuses_bad_normals_and_backend():
    with pytest.raises(ValueError, match=r"normals\[1\]"):
        indentation_moduli(CU, [(0, 0, 1), (0, 0, 0)])
    with pytest.raises(ValueError, match="backend"):
        indentation_moduli(CU, backend="fortran")


def test_backend_for_run_takes_numba_from_the_run_size_on(monkeypatch):
    import nanoindent_ase.materials.anisotropic_batch as batch

    assert batch.backend_for_run(batch.NUMBA_MIN_BATCH - 1) == "auto"
    numba = pytest.importorskip("numba")
    assert numba is not None and batch.backend_for_run(batch.NUMBA_MIN_BATCH) == "numba"
    with pytest.raises(ValueError, match="total_crystals"):
        batch.backend_for_run(-1)
