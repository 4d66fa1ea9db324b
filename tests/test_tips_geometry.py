"""Tip geometry without solves: names, gradients, the C^1 join of the exact blunted tip."""

import re
import warnings

import numpy as np
import pytest

from nanoindent_ase.tips import BluntedBerkovich, Cone, Paraboloid, Pyramid, Sphere, tip_from_name

RNG = np.random.default_rng(4)
X = RNG.uniform(-3.0, 3.0, 400)
Y = RNG.uniform(-3.0, 3.0, 400)


@pytest.mark.parametrize("name, expected", [
    ("berkovich", BluntedBerkovich()),
    ("berkovich-exact", BluntedBerkovich(shape="exact")),
    ("berkovich-ideal", Pyramid.berkovich()),
    ("vickers", Pyramid(4, 68.0)),
    ("cube-corner", Pyramid(3, 35.26)),
    ("cone:70.3", Cone(70.3)),
    (" Cone: 42 ", Cone(42.0)),
    ("sphere:250", Sphere(250.0)),
    ("paraboloid", Paraboloid()),
    ("paraboloid:80", Paraboloid(80.0)),
])
def test_names(name, expected):
    assert tip_from_name(name) == expected


@pytest.mark.parametrize("name", ["spoon", "cone", "cone:abc", "cone:95", "sphere:-3"])
def test_bad_names_list_the_choices(name):
    with pytest.raises(ValueError, match="choose one of: berkovich, berkovich-exact"):
        tip_from_name(name)


def test_default_berkovich_is_the_paper():
    tip = BluntedBerkovich()
    assert tip.shape == "paraboloid" and tip.coupling == "paper"
    s = tip.arc_factor(X, Y)
    assert np.array_equal(tip.gap(X, Y, 0.5), (X * X + Y * Y) / s)
    gx, gy = tip.gap_gradient(X, Y, 0.5)
    assert np.array_equal(gx, 2 * X / s) and np.array_equal(gy, 2 * Y / s)
    assert tip.label() == "berkovich"
    assert tip.validity_warning(1.5) is not None
    assert BluntedBerkovich(shape="exact").validity_warning(20.0) is None


def _numeric_gradient(tip, h, step=1e-6):
    fx = (tip.gap(X + step, Y, h) - tip.gap(X - step, Y, h)) / (2 * step)
    fy = (tip.gap(X, Y + step, h) - tip.gap(X, Y - step, h)) / (2 * step)
    return fx, fy


@pytest.mark.parametrize("tip, h", [
    (BluntedBerkovich(shape="exact"), 0.3), (BluntedBerkovich(shape="exact"), 3.0),
    (BluntedBerkovich(coupling="exact"), 0.5), (Pyramid.vickers(), 1.0),
    (Pyramid.berkovich(orientation=10.0), 1.0), (Cone(60.0), 1.0), (Sphere(), 0.2),
])
def test_exact_couplings_are_the_gradient(tip, h):
    fx, fy = _numeric_gradient(tip, h)
    gx, gy = tip.gap_gradient(X, Y, h)
    near_kink = np.zeros_like(X, dtype=bool)
    if isinstance(tip, Sphere):  # the slope is capped near the equator r0 = sqrt(2.5)
        near_kink = np.hypot(X, Y) > 0.95 / np.sqrt(2 * h)
    if isinstance(tip, Pyramid):  # the edges
        n = tip.faces
        phi = np.arctan2(Y, X) - np.radians(tip.orientation) + np.pi / n
        near_kink = np.abs(((phi + 1e-4) % (2 * np.pi / n)) - 1e-4) < 1e-3
    ok = ~near_kink
    assert np.allclose(gx[ok], fx[ok], atol=1e-6) and np.allclose(gy[ok], fy[ok], atol=1e-6)


def test_paper_coupling_omits_only_the_azimuthal_derivative():
    paper, exact = BluntedBerkovich(), BluntedBerkovich(coupling="exact")
    px, py = paper.gap_gradient(X, Y, 0.5)
    ex, ey = exact.gap_gradient(X, Y, 0.5)
    r = np.hypot(X, Y)
    radial = lambda gx, gy: (gx * X + gy * Y) / r  # noqa: E731
    assert np.allclose(radial(px, py), radial(ex, ey))
    assert np.max(np.hypot(ex - px, ey - py)) > 0.01 * np.max(np.hypot(px, py))


@pytest.mark.parametrize("h", [0.2, 0.9, 3.0])
def test_exact_blunted_tip_joins_the_faces_smoothly(h):
    tip = BluntedBerkovich(shape="exact")
    phi = np.radians(np.linspace(-179.0, 179.0, 73))
    rc = tip.cap_radius(np.cos(phi), np.sin(phi), h)
    inner, outer = [(rc * k * np.cos(phi), rc * k * np.sin(phi)) for k in (1 - 1e-9, 1 + 1e-9)]
    assert np.allclose(tip.gap(*inner, h), tip.gap(*outer, h), atol=1e-7)
    gi, go = tip.gap_gradient(*inner, h), tip.gap_gradient(*outer, h)
    assert np.allclose(gi[0], go[0], atol=1e-6) and np.allclose(gi[1], go[1], atol=1e-6)


def test_exact_blunted_faces_are_the_ideal_pyramid_shortened_by_d():
    d, h = 1.0, 2.5  # units of d
    blunt, ideal = BluntedBerkovich(shape="exact"), Pyramid.berkovich()
    length_blunt = np.sqrt(2 * h * d)
    length_ideal = h * np.tan(np.radians(65.3))
    x, y = 4 * X, 4 * Y  # physical, units of d
    f_blunt = h * blunt.gap(x / length_blunt, y / length_blunt, h)
    f_ideal = h * ideal.gap(x / length_ideal, y / length_ideal, 1.0)
    beyond = np.hypot(x, y) > blunt.cap_radius(x, y, h) * length_blunt
    assert beyond.any() and (~beyond).any()
    assert np.allclose(f_blunt[beyond], f_ideal[beyond] - d)
    # On the cap the rounded tip lies between the continued faces and the ideal pyramid
    # through its apex; the ideal apex is d beyond the rounded one.
    assert np.all(f_blunt[~beyond] >= f_ideal[~beyond] - d - 1e-12)
    assert np.all(f_blunt[~beyond] <= f_ideal[~beyond] + 1e-12)
    assert blunt.gap(np.array(0.0), np.array(0.0), h) == 0.0


def test_exact_cap_tends_to_the_paraboloid():
    exact, parab = BluntedBerkovich(shape="exact"), BluntedBerkovich()
    r = np.hypot(X, Y)
    for h in (1e-2, 1e-3):
        cap = r < exact.cap_radius(X, Y, h)
        rel = exact.gap(X, Y, h)[cap] / parab.gap(X, Y, h)[cap] - 1
        # f = r^2/(2R) (1 + r^2/(4 R^2) + ...) with r^2/R^2 = 2 (h/d) r0^2 / s^2: the
        # relative excess is O(h/R), not O((h/R)^2), at a fixed point of the plane.
        bound = (h / 2) * r[cap] ** 2 / parab.arc_factor(X, Y)[cap] ** 2
        assert np.all(rel >= 0) and np.all(rel <= 1.01 * bound + 1e-12)
        assert np.all(rel >= 0.99 * bound - 1e-12)


@pytest.mark.parametrize("tip", [Pyramid.berkovich(), Pyramid.vickers(), Pyramid.cube_corner(),
                                 Cone(70.3), BluntedBerkovich(shape="exact"), Sphere()])
def test_overlap_radius_bounds_the_overlap(tip):
    for h in (0.3, 0.9, 4.0) if tip.has_length_parameter else (1.0,):
        if isinstance(tip, Sphere) and h > 1:
            continue
        rho = tip.overlap_radius(h)
        phi = np.linspace(0, 2 * np.pi, 721)
        f = tip.gap(rho * np.cos(phi), rho * np.sin(phi), h)
        assert np.min(f) == pytest.approx(1.0, abs=1e-9)
        assert np.all(tip.gap(1.01 * rho * np.cos(phi), 1.01 * rho * np.sin(phi), h) > 1.0)


def test_self_similar_tips_have_no_length():
    for tip in (Pyramid.berkovich(), Cone(70.3)):
        assert not tip.has_length_parameter
        assert tip.characteristic_length_nm(30.0) is None
        assert np.all(tip.h_over_d([5.0, 50.0], None) == 1.0)
    assert Pyramid.berkovich().equivalent_cone_angle() == pytest.approx(70.3, abs=0.05)
    assert Pyramid.vickers().equivalent_cone_angle() == pytest.approx(70.3, abs=0.05)
    assert Pyramid.cube_corner().equivalent_cone_angle() == pytest.approx(42.28, abs=0.01)


def test_sphere_geometry_and_warning():
    tip = Sphere(100.0)
    assert tip.characteristic_length_nm(None) == 100.0
    r0 = np.linspace(0, 1.5, 50)
    f = tip.gap(r0, 0 * r0, 0.1)
    exact = (1 - np.sqrt(np.clip(1 - 0.2 * r0 ** 2, 0, None))) / 0.1
    assert np.allclose(f[r0 <= np.sqrt(5)], exact[r0 <= np.sqrt(5)])
    assert tip.validity_warning(0.05) is None
    assert "equator" in tip.validity_warning(0.5)
    beyond = tip.gap(np.array([3.0]), np.array([0.0]), 0.1)  # r > R: the wall
    assert np.isfinite(beyond).all() and beyond[0] > 10
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.isfinite(tip.gap_gradient(np.array([3.0]), np.array([0.0]), 0.1)[0]).all()


@pytest.mark.parametrize("tip", [
    BluntedBerkovich(), BluntedBerkovich(coupling="exact"), BluntedBerkovich(shape="exact"),
    BluntedBerkovich(orientation=17.0), Paraboloid(), Pyramid.vickers(), Cone(60.0), Sphere(),
])
def test_gap_and_gradient_together_equal_the_separate_methods(tip):
    f0, (gx, gy) = tip.gap_and_gradient(X, Y, 0.4)
    assert np.array_equal(f0, tip.gap(X, Y, 0.4))
    ex, ey = tip.gap_gradient(X, Y, 0.4)
    assert np.array_equal(gx, ex) and np.array_equal(gy, ey)


def test_hertzian_loading_and_throughout_say_what_the_fits_need():
    # The fits asked the label ("berkovich...", "sphere...") and disagreed on the ideal
    # pyramid "berkovich-ideal" and on cones: the tips say it themselves now.
    expected = {  # tip: (hertzian_loading, hertzian_throughout)
        BluntedBerkovich(): (True, False),  # the paper's paraboloid cap, for h < d
        BluntedBerkovich(shape="exact"): (False, False),  # turns into the pyramid
        Paraboloid(): (True, True), Paraboloid(radius_nm=500.0): (True, True),
        Sphere(): (True, True), Sphere(radius_nm=5323.0): (True, True),
        Pyramid.berkovich(): (False, False), Cone(70.3): (False, False),
    }
    for tip, flags in expected.items():
        assert (tip.hertzian_loading, tip.hertzian_throughout) == flags, tip.label()
    for name in ("berkovich-ideal", "vickers", "cube-corner", "cone:42"):
        tip = tip_from_name(name)
        assert not tip.hertzian_loading and not tip.hertzian_throughout, name


@pytest.mark.parametrize("name, says", [
    ("sphere:", "give the parameter, e.g. sphere:250"),
    ("cone: ", "give the parameter, e.g. cone:70.3"),
    ("paraboloid:", "give the parameter"),
    ("berkovich:", "'berkovich' takes no parameter"),
    (":", "no tip name"),
])
def test_a_tip_name_ending_in_a_colon_is_refused_not_read_without_its_parameter(name, says):
    # 'sphere:' was read as plain 'sphere' (the paper's radius), the radius meant dropped.
    with pytest.raises(ValueError, match=re.escape(says)) as caught:
        tip_from_name(name)
    assert "\n" not in str(caught.value)
