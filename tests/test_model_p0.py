"""The one P0 model and eq. 17: methods, ranges, derivatives, broadcasting, analytic loads."""

import warnings

import numpy as np
import pytest

from nanoindent_ase.model import P0Model, evaluate_P0, load_and_stiffness, load_curve_from_modulus
from nanoindent_ase.tips import BluntedBerkovich, Cone, Paraboloid, Pyramid, Sphere
from nanoindent_ase.tips.cone import SNEDDON_P0

HERTZ_P0 = 2 * np.sqrt(2) / (3 * np.pi)  # 0.30011


@pytest.fixture(autouse=True)
def _quiet_validity():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def test_auto_takes_the_table_within_its_range_and_the_bem_beyond():
    tip = BluntedBerkovich()
    table = P0Model.create(tip, 0.3, h_over_d_max=1.0)
    assert table.method == "table" and table.error_estimate < 1e-4
    low, high = table.h_over_d_range
    assert low == 0.0 and high > 1.0
    # q = eps sqrt(h/d) <= 0.75: at nu = 0.3 eps = 2/7, so h/d <= (0.75 * 3.5)^2 = 6.89
    assert high == pytest.approx((0.75 / (0.4 / 1.4)) ** 2)
    beyond = P0Model.create(tip, 0.3, h_over_d_max=10.0)
    assert beyond.method == "bem"
    tight = P0Model.create(tip, 0.3, tol=1e-6)
    assert tight.method == "bem"  # the table's stored error does not meet 1e-6
    assert P0Model.create(Pyramid(faces=6), 0.3).method == "bem"  # no table: a hexagon


def test_table_model_is_the_table_and_its_derivative():
    tip = BluntedBerkovich()
    model = P0Model.create(tip, 0.2, method="table")
    h = np.array([0.1, 0.5, 1.0])
    ev = model.evaluate(h)
    assert np.array_equal(model(h), ev.P0)
    # The paper's Table-1 form near h/d = 0.1...1: P0 rises with depth, slope ~ b chi h^(chi-1)
    assert np.all(np.diff(ev.P0) > 0) and np.all(ev.dP0_dh_over_d > 0)
    step = 1e-4 * h
    numeric = (model(h + step) - model(h - step)) / (2 * step)
    np.testing.assert_allclose(model.derivative(h), numeric, rtol=1e-5)


def test_without_td_the_table_is_one_number():
    model = P0Model.create(BluntedBerkovich(), 0.2, tangential=False)
    assert model.method == "table" and model.h_over_d_range[1] == np.inf
    values = model(np.array([0.1, 2.0, 30.0]))
    assert np.ptp(values) == 0.0
    assert values[0] == pytest.approx(1.2879, rel=5e-4)  # converged P0 at nu = 0.5 (README)


@pytest.mark.slow
def test_bem_model_matches_the_table():
    tip = BluntedBerkovich()
    h = np.array([0.3, 0.6, 0.9])
    bem = P0Model.create(tip, 0.25, method="bem", tol=1e-4).evaluate(h)
    table = P0Model.create(tip, 0.25, method="table").evaluate(h)
    assert bem.method == "bem" and bem.error_estimate <= 1e-4
    np.testing.assert_allclose(bem.P0, table.P0, rtol=2e-4)
    # np.gradient over three coarse depths: the slope's sign and size only
    np.testing.assert_allclose(bem.dP0_dh_over_d, table.dP0_dh_over_d, rtol=0.1)


@pytest.mark.slow
def test_spline_model_against_the_table_and_its_range():
    tip = Paraboloid()
    spline = P0Model.create(tip, 0.0, method="spline", tol=1e-4, h_over_d_max=1.0, nodes=7)
    assert spline.method == "spline" and spline.h_over_d_range == (0.0, 1.0)
    assert spline.nodes_h_over_d.size == 7 and spline.error_estimate < 2e-3
    h = np.array([0.05, 0.4, 0.8])
    table = P0Model.create(tip, 0.0, method="table")
    np.testing.assert_allclose(spline(h), table(h), rtol=spline.error_estimate + 1e-4)
    with pytest.raises(ValueError, match="beyond the P0 spline"):
        spline(np.array([1.5]))
    data = spline.to_dict()
    assert data["method"] == "spline" and len(data["nodes_P0"]) == 7


def test_self_similar_and_depth_free_models_are_constant():
    cone = P0Model.create("cone:70.3", 0.5, method="bem")
    ev = cone.evaluate(np.array([0.5, 1.0, 2.0]))
    np.testing.assert_allclose(ev.P0, SNEDDON_P0, rtol=1e-3)  # nu = 0.5: no TD, Sneddon
    assert np.all(ev.dP0_dh_over_d == 0)


def test_bad_arguments_are_refused_with_their_name():
    tip = BluntedBerkovich()
    with pytest.raises(ValueError, match="tol"):
        P0Model.create(tip, 0.3, tol="1e-3")
    with pytest.raises(ValueError, match="method"):
        P0Model.create(tip, 0.3, method="fast")
    with pytest.raises(ValueError, match="poisson"):
        P0Model.create(tip, 0.7)
    with pytest.raises(ValueError, match="no table"):
        P0Model.create(Pyramid(faces=6), 0.3, method="table")
    with pytest.raises(ValueError, match="beyond the table"):
        P0Model.create(tip, 0.0, method="table")(np.array([10.0]))
    with pytest.raises(ValueError, match="positive"):
        evaluate_P0(tip, [0.5, -1.0], 0.3)


def test_eq17_is_hertz_for_the_paraboloid_without_td():
    depth, radius, modulus = np.array([1.0, 4.0, 9.0]), 100.0, 50.0
    load, stiffness = load_and_stiffness(Paraboloid(), depth, radius, modulus,
                                         (np.full(3, HERTZ_P0), np.zeros(3)))
    hertz = 4.0 / 3.0 * modulus * np.sqrt(radius) * depth ** 1.5 * 1e-6  # mN
    np.testing.assert_allclose(load, hertz, rtol=1e-12)
    np.testing.assert_allclose(stiffness, 2.0 * modulus * np.sqrt(radius * depth) * 1e-6,
                               rtol=1e-9)


def test_eq17_is_sneddon_for_the_cone():
    cone, depth, modulus = Cone(70.3), np.array([5.0, 10.0, 20.0]), 80.0
    load, stiffness = load_and_stiffness(cone, depth, None, modulus,
                                         (np.full(3, SNEDDON_P0), np.zeros(3)))
    sneddon = 2.0 / np.pi * modulus * np.tan(np.radians(70.3)) * depth ** 2 * 1e-6
    np.testing.assert_allclose(load, sneddon, rtol=1e-12)
    np.testing.assert_allclose(stiffness, 2.0 * load / depth, rtol=1e-9)


def test_load_and_stiffness_broadcasts_over_moduli_and_takes_a_model():
    tip = BluntedBerkovich()
    depth = np.linspace(1.0, 25.0, 7)
    moduli = np.array([[50.0], [100.0], [200.0]])
    model = P0Model.create(tip, 0.2, h_over_d_max=1.0)
    load, stiffness = load_and_stiffness(tip, depth, 31.7, moduli, model)
    assert load.shape == stiffness.shape == (3, 7)
    np.testing.assert_allclose(load[2], 4.0 * load[0], rtol=1e-14)
    single = load_curve_from_modulus(100.0, 0.2, bluntness_nm=31.7, depth_nm=depth)
    np.testing.assert_allclose(load[1], single.load_mN, rtol=1e-14)
    np.testing.assert_allclose(stiffness[1], single.stiffness_mN_per_nm, rtol=1e-14)
    # The stiffness is the derivative of the load.
    fine = np.linspace(20.0, 20.002, 3)
    f_load, f_stiff = load_and_stiffness(tip, fine, 31.7, 100.0, model)
    assert f_stiff[1] == pytest.approx((f_load[2] - f_load[0]) / 0.002, rel=1e-6)


def _old_load_curve(tip, modulus, nu, bluntness, depth):
    """The path before the model layer was merged: per-depth np.vectorize for L."""
    def length(x):
        return x / np.vectorize(tip.depth_over_length)(tip.h_over_d(x, bluntness))

    ev = evaluate_P0(tip, tip.h_over_d(depth, bluntness), nu)
    L = length(depth)
    load = np.pi * modulus * depth * L * ev.P0 * 1e-6
    eps = 1e-6 * depth
    d_hl = ((depth + eps) * length(depth + eps) - (depth - eps) * length(depth - eps)) / (2 * eps)
    stiffness = np.pi * modulus * 1e-6 * (
        d_hl * ev.P0 + depth * L * ev.dP0_dh_over_d * tip.h_over_d(depth, bluntness) / depth)
    return load, stiffness


@pytest.mark.parametrize("tip", [BluntedBerkovich(), Paraboloid()])
def test_load_curve_equals_the_old_path(tip):
    depth = np.linspace(0.5, 30.0, 40)
    curve = load_curve_from_modulus(114.0, 0.2, bluntness_nm=31.7, depth_nm=depth, tip=tip,
                                    method="table")
    load, stiffness = _old_load_curve(tip, 114.0, 0.2, 31.7, depth)
    np.testing.assert_array_equal(curve.load_mN, load)
    np.testing.assert_allclose(curve.stiffness_mN_per_nm, stiffness, rtol=1e-9)


@pytest.mark.parametrize("tip", [BluntedBerkovich(), BluntedBerkovich(shape="exact"),
                                 Paraboloid(), Sphere(), Cone(60.0), Pyramid.vickers()])
def test_length_scale_is_vectorised_and_equals_the_scalar_form(tip):
    depth = np.array([[1.0, 2.0], [5.0, 40.0]])
    lengths = tip.length_scale_nm(depth, 100.0)
    assert lengths.shape == depth.shape
    scalar = [d / tip.depth_over_length(float(tip.h_over_d(d, 100.0))) for d in depth.ravel()]
    np.testing.assert_allclose(lengths.ravel(), scalar, rtol=1e-15)
    k = tip.length_exponent
    np.testing.assert_allclose(lengths[1, 1] / lengths[0, 0], 40.0 ** k, rtol=1e-12)


def test_tip_names_accepted_by_the_load_curve():
    curve = load_curve_from_modulus(100.0, 0.5, bluntness_nm=None, depth_nm=20.0,
                                    tip="cone:70.3", n_points=3, method="bem", tol=1e-3)
    assert curve.tip == "cone:70.3"
    np.testing.assert_allclose(curve.P0, SNEDDON_P0, rtol=2e-3)


def test_load_curve_round_trips_through_a_dict():
    from nanoindent_ase.model import LoadCurve

    curve = load_curve_from_modulus(100.0, 0.3, bluntness_nm=30.0, depth_nm=20.0, n_points=5)
    back = LoadCurve.from_dict(curve.to_dict())
    np.testing.assert_array_equal(back.load_mN, curve.load_mN)
    assert back.to_dict() == curve.to_dict()


@pytest.mark.parametrize("tip, poisson, method", [
    (BluntedBerkovich(), 0.2, "table"),                 # the q-table
    (BluntedBerkovich(shape="exact"), 0.3, "table"),    # a depth table (bicubic)
    (Sphere(), 0.1, "table"),                           # a depth table in h/R
    (Cone(70.3), 0.25, "table"),                        # a self-similar family
    (BluntedBerkovich(), 0.2, "formula"),               # eq. 7, no spline derivative
])
def test_value_and_derivative_is_call_and_derivative_in_one_pass(tip, poisson, method):
    model = P0Model.create(tip, poisson, method=method)
    h = np.array([0.02, 0.05, 0.12, 0.2])  # inside every table (the sphere's h/R <= 0.25)
    value, slope = model.value_and_derivative(h)
    assert isinstance(value, np.ndarray) and isinstance(slope, np.ndarray)
    assert value.shape == slope.shape == h.shape
    np.testing.assert_array_equal(value, model(h))
    np.testing.assert_array_equal(slope, model.derivative(h))
    step = 1e-5 * h
    numeric = (model(h + step) - model(h - step)) / (2 * step)
    np.testing.assert_allclose(slope, numeric, rtol=1e-4, atol=1e-9)


def test_value_and_derivative_of_each_table_is_its_call_and_derivative():
    from nanoindent_ase.model.universal import table_for

    h = np.geomspace(0.02, 0.24, 7)
    nu = np.linspace(-0.4, 0.45, 7)
    for tip in (BluntedBerkovich(), BluntedBerkovich(shape="exact"), Sphere(), Cone(70.3),
                Pyramid.vickers()):
        table = table_for(tip)
        for tangential in (True, False):
            value, slope = table.value_and_derivative(h, nu, tangential=tangential)
            np.testing.assert_array_equal(value, table(h, nu, tangential=tangential))
            np.testing.assert_array_equal(slope, table.derivative(h, nu, tangential=tangential))


def test_value_and_derivative_refuses_a_bad_depth_naming_it():
    model = P0Model.create(BluntedBerkovich(), 0.2, method="table")
    for bad in (np.array([0.1, -0.2]), np.array([0.3, np.nan]), np.array([])):
        with pytest.raises(ValueError, match="h_over_d"):
            model.value_and_derivative(bad)
    with pytest.raises(ValueError, match="beyond the table"):
        model.value_and_derivative(np.array([0.5, 80.0]))  # q = eps sqrt(h/d) > 0.75


# load_curve(..., method="table") on 20 000 depths (three blocks), recorded from the
# implementation before the table path ran in blocks (commit e3aa36e): E* = 107.626 GPa
# (LiF-paper with the paper's indenter), nu = 0.2; the values at depths INDICES and the
# sums of all loads and stiffnesses.
E_RECORDED, NU_RECORDED = 107.62631643383926, 0.2
INDICES = [0, 8191, 8192, 12345, 19999]
RECORDED_CURVES = {
    "berkovich": (BluntedBerkovich(), 31.7, (0.01, 25.0), {
        "load_mN": [3.469377267787273e-06, 0.11600091081465214, 0.11602227752170165,
                    0.21552220332746494, 0.44729013534645945],
        "stiffness_mN_per_nm": [0.0005205142642338558, 0.01709881516643848,
                                0.017099886246415345, 0.021118932655869293,
                                0.027125528877290424],
        "P0": [1.2886605997253122, 1.3139229706246525, 1.3139245991290127,
               1.3200283745023378, 1.329126536727229],
        "sums": (3560.7835593543423, 357.9684435267258)}),
    "cone": (Cone(70.3), None, (1.0, 50.0), {
        "load_mN": [0.0002083779355049144, 0.09249913214382433, 0.09252064696502761,
                    0.20345191374463872, 0.5209448387622859],
        "stiffness_mN_per_nm": [0.0004167558710098288, 0.008780610045350239,
                                0.00878163114828936, 0.013022271654459022,
                                0.020837793550491437],
        "P0": [0.22066288319787075] * 5,
        "sums": (3543.8974798936047, 212.54549421501264)}),
    "sphere": (Sphere(500.0), None, (5.0, 120.0), {
        "load_mN": [0.03649298589923406, 1.2682037675849391, 1.2684167391186207,
                    2.2533271096351575, 4.528088384833747],
        "stiffness_mN_per_nm": [0.011006796516461496, 0.037035598820837845,
                                0.03703775250193257, 0.04521744270646927,
                                0.05773859038753237],
        "P0": [0.30527134737133366, 0.3153962604782848, 0.3153970090067084,
               0.31815912082750697, 0.3221622702284178],
        "sums": (37400.36960065614, 781.1423408295454)}),
}


@pytest.mark.parametrize("name", sorted(RECORDED_CURVES))
def test_table_load_curve_is_the_recorded_one(name):
    tip, bluntness, (low, high), recorded = RECORDED_CURVES[name]
    curve = load_curve_from_modulus(E_RECORDED, NU_RECORDED, bluntness_nm=bluntness,
                                    depth_nm=np.linspace(low, high, 20000), tip=tip,
                                    method="table")
    assert curve.method == "table"
    for key in ("load_mN", "stiffness_mN_per_nm", "P0"):
        np.testing.assert_allclose(np.asarray(getattr(curve, key))[INDICES], recorded[key],
                                   rtol=1e-14, atol=0, err_msg=key)
    np.testing.assert_allclose([curve.load_mN.sum(), curve.stiffness_mN_per_nm.sum()],
                               recorded["sums"], rtol=1e-13)


@pytest.mark.parametrize("tip, bluntness, low, high", [
    (BluntedBerkovich(), 31.7, 0.01, 25.0), (BluntedBerkovich(shape="exact"), 20.0, 0.3, 140.0),
    (Sphere(500.0), None, 5.0, 120.0), (Pyramid.vickers(), None, 1.0, 80.0)])
def test_blocked_table_curve_is_the_whole_array_form(tip, bluntness, low, high):
    # One curve from a table model runs in blocks; a (1, n) batch of the same depths with
    # the arrays given runs the whole-array form: the same numbers.
    depth = np.linspace(low, high, 20000)
    model = P0Model.create(tip, 0.3, method="table")
    load, stiffness = load_and_stiffness(tip, depth, bluntness, 150.0, model)
    h = tip.h_over_d(depth, bluntness)
    table_pair = (model._source(h, 0.3)[None, :], model._source.derivative(h, 0.3)[None, :])
    whole = load_and_stiffness(tip, depth[None, :], bluntness, np.array([[150.0]]), table_pair)
    assert whole[0].shape == (1, depth.size)
    np.testing.assert_allclose(load, whole[0][0], rtol=1e-15, atol=0)
    np.testing.assert_allclose(stiffness, whole[1][0], rtol=1e-15, atol=0)


def test_blocked_curve_refuses_depths_beyond_the_table_before_any_block():
    model = P0Model.create(BluntedBerkovich(), 0.2, method="table")
    depth = np.linspace(0.5, 31.7 * 80.0, 20000)  # q = eps sqrt(h/d) beyond 0.75 at the end
    with pytest.raises(ValueError, match="beyond the table"):
        load_and_stiffness(BluntedBerkovich(), depth, 31.7, 100.0, model)
    with pytest.raises(ValueError, match="depth_nm"):
        load_and_stiffness(BluntedBerkovich(), np.array([1.0, np.nan]), 31.7, 100.0, model)
