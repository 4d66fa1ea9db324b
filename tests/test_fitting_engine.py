"""The fit engine's fast path (P0 lookup, eq. 17 without per-call checks, Gauss-Newton
profiles, the vectorised Newey-West sum, the batched local loads) against what it replaced.

References are literals: tungsten fits recorded from e3aa36e (the last commit before the
fast path; ``fit_bluntness(curve, reduced_modulus_GPa=309.1, poisson=0.28, tip=...,
drift=...)`` with TD), and closed forms or the replaced loops written out here.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from nanoindent_ase.fitting import fit_bluntness, fit_modulus
from nanoindent_ase.fitting.core import FitModel, model_load_and_stiffness
from nanoindent_ase.fitting.p0 import fit_p0_model, p0_and_slope, p0_lookup
from nanoindent_ase.fitting.pointwise import _local_load
from nanoindent_ase.fitting.uncertainty import autocorrelation_inflation, fit_with_profile
from nanoindent_ase.tips import as_tip

ER, NU = 309.1, 0.28
#: The fast path reads P0 through a cubic Hermite table (errors below 2e-8 of P0 and 1e-6
#: of its slope): fitted values move by less than 1e-6 of themselves.
RELATIVE = 1e-6
#: The recorded 95 % ends (and the errors, half-width / 1.96) came from a search that
#: stopped once sqrt(rise / threshold) was within 2 % of 1 and kept that point, so they hold
#: to 2 % of each end's distance from the best fit. Since the search interpolates its last
#: step (fitting.uncertainty._crossing) the ends are within ~1e-3 of the interval's width of
#: a tightly converged search (test_fitting_uncertainty.py); against the recording they may
#: move by the old search's 2 %.
PROFILE_END = 0.02


def assert_interval(got, recorded, centre):
    """Each end within PROFILE_END of its recorded distance from the best fit."""
    for end, expected in zip(got, recorded, strict=True):
        assert end == pytest.approx(expected, abs=PROFILE_END * abs(expected - centre))

# (tip, drift, test index): d, d_err, 95 % interval, h0, pointwise d, all in nm (e3aa36e).
RECORDED = {
    ("berkovich", "auto", 0): (7.560283525954923, 0.2309448961111856,
                               (7.107775528822493, 8.013063724522894), 1.7257820800526686,
                               7.545556224299794),
    ("berkovich", "auto", 3): (8.75254346622487, 0.05865966609637553,
                               (8.638327712258638, 8.86826937804672), 1.9076658996351163,
                               8.739037507904797),
    ("berkovich", "auto", 7): (8.259787260086323, 0.270289325646383,
                               (7.730357004644063, 8.789874314654346), 1.6778529605399202,
                               8.28375417825958),
    ("berkovich", "auto", 12): (8.190346520648191, 0.3329112967642427,
                                (7.5381084531277205, 8.843098853877327), 6.1735418123385895,
                                8.174638515144776),
    ("berkovich", True, 0): (8.094981073065261, 0.35282207971238305,
                             (7.403828764483553, 8.78686935051367), 1.8443285827921856,
                             8.066914236727714),
    ("berkovich", True, 3): (9.120865956306174, 0.0603238233259503,
                             (9.003398489561619, 9.239863537109429), 1.986757963503099,
                             9.097928248104285),
    ("berkovich", True, 12): (8.47909608541528, 0.29260941162104365,
                              (7.905786144908566, 9.052795315299408), 6.241230198537033,
                              8.462533443397522),
    # Exact tip: re-recorded on the rebuilt berkovich-exact table (c588091, 2.5x denser
    # beyond h/d = 0.3, stored error 1.17e-4 -> 8.0e-5); d moved by 1e-5 to 3e-4 of
    # itself against the e3aa36e table, far inside each fit's stated d error.
    ("berkovich-exact", "auto", 0): (6.780639817605444, 0.45796523300378456,
                                     (5.87713959702648, 7.672469600038237),
                                     1.3201355699763178, 6.792591398982204),
    ("berkovich-exact", "auto", 3): (8.041080795175814, 0.7207678645113598,
                                     (6.618210376501126, 9.443866484026405),
                                     1.5670396185901698, 8.102608405553589),
    ("berkovich-exact", "auto", 7): (7.059867382178479, 0.7787967897108347,
                                     (5.516652388878933, 8.570211177490616),
                                     1.0158661030488956, 6.982327626170224),
    ("berkovich-exact", "auto", 12): (7.1422252759455365, 1.3692317530265916,
                                      (4.41064174049775, 9.781338548556251),
                                      5.646772201939109, 7.126537229349059),
}
# Test index: E*, its error, 95 % interval (GPa) and h0 (nm) of
# fit_modulus(curve, 8.5, poisson=0.28).
RECORDED_MODULUS = {
    0: (292.7058905522629, 0.9345729485726106, (290.879892581524, 294.54335122177946),
        1.7413183694046643),
    3: (313.3288801094728, 0.9799966690471061, (311.41400916149036, 315.25552551409345),
        1.9031138979619988),
}


@pytest.mark.parametrize("tip, drift, index", sorted(RECORDED, key=str))
def test_tungsten_fits_reproduce_the_recorded_numbers(tungsten_curves, tip, drift, index):
    d, d_err, (lo, hi), h0, pointwise = RECORDED[tip, drift, index]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = fit_bluntness(tungsten_curves[index], reduced_modulus_GPa=ER, poisson=NU,
                            tip=tip, drift=drift)
    assert fit.d_nm == pytest.approx(d, rel=RELATIVE)
    assert fit.d_err_nm == pytest.approx(d_err, rel=PROFILE_END)
    assert_interval(fit.d_ci95_nm, (lo, hi), d)
    assert fit.contact_nm == pytest.approx(h0, rel=RELATIVE)
    assert fit.pointwise_d_nm == pytest.approx(pointwise, rel=RELATIVE)


@pytest.mark.parametrize("index", sorted(RECORDED_MODULUS))
def test_tungsten_modulus_fits_reproduce_the_recorded_numbers(tungsten_curves, index):
    E, E_err, (lo, hi), h0 = RECORDED_MODULUS[index]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = fit_modulus(tungsten_curves[index], 8.5, poisson=NU)
    assert fit.reduced_modulus_GPa == pytest.approx(E, rel=RELATIVE)
    assert fit.reduced_modulus_err_GPa == pytest.approx(E_err, rel=PROFILE_END)
    assert_interval(fit.reduced_modulus_ci95_GPa, (lo, hi), E)
    assert fit.contact_nm == pytest.approx(h0, rel=RELATIVE)


def test_joint_fit_of_a_degenerate_tungsten_test_stays_inside_the_bounds(tungsten_curves):
    # At e3aa36e the unbounded inner profile fit ran E* to 9e36 GPa on Test 1 and the
    # model refused it (ValueError "looks like Pa"); the nuisance steps are now clipped.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = fit_bluntness(tungsten_curves[0], reduced_modulus_GPa=ER, poisson=NU,
                            fit_modulus=True)
    lo, hi = fit.reduced_modulus_ci95_GPa
    assert 1e-3 <= lo < fit.reduced_modulus_GPa < hi <= 2000.0
    assert fit.d_ci95_nm[0] < fit.d_nm < fit.d_ci95_nm[1]


@pytest.mark.parametrize("tip, tangential", [("berkovich", True), ("berkovich", False),
                                             ("berkovich-exact", True),
                                             ("berkovich-exact", False)])
def test_p0_lookup_follows_the_model(tip, tangential):
    model = fit_p0_model(as_tip(tip), NU, tangential=tangential)
    lookup = p0_lookup(model)
    rng = np.random.default_rng(5)
    x = np.exp(rng.uniform(np.log(1e-12), np.log(1e4), 5000))  # inside and outside the range
    P0, slope = lookup.value_and_slope(x)
    P0_ref, slope_ref = p0_and_slope(model, x)
    assert np.max(np.abs(P0 / P0_ref - 1.0)) < 2e-8
    # The slope enters the Jacobian only; what the stiffness sees is x dP0/dx / P0.
    assert np.max(np.abs((slope - slope_ref) * x / P0_ref)) < 1e-6
    # Clipped depths (beyond the model's range) have no slope, as p0_and_slope.
    assert np.array_equal(slope == 0.0, slope_ref == 0.0)


def test_fit_model_is_eq17_of_the_checked_path():
    tip = as_tip("berkovich-exact")
    p0 = fit_p0_model(tip, NU, tangential=True)
    h = np.concatenate([[-1.0, 0.0], np.linspace(0.01, 60.0, 400)])
    load, stiffness = FitModel.create(p0, tip).load_and_stiffness(h, 8.0, ER)
    load_ref, stiffness_ref = model_load_and_stiffness(h, 8.0, ER, p0, tip)
    assert load[:2].tolist() == [0.0, 0.0] and stiffness[:2].tolist() == [0.0, 0.0]
    assert np.allclose(load[2:], load_ref[2:], rtol=2e-8, atol=0)
    assert np.allclose(stiffness[2:], stiffness_ref[2:], rtol=1e-6, atol=0)
    # Without TD the paper's tip is Hertzian (P ~ h^1.5); any blunted tip has one length,
    # P(h; d) = d^2 P(h/d; 1).
    paper = as_tip("berkovich")
    flat = FitModel.create(fit_p0_model(paper, NU, tangential=False), paper)
    P = flat.load(np.array([0.5, 2.0]), 10.0, 100.0)
    assert P[1] / P[0] == pytest.approx(4.0 ** 1.5, rel=1e-12)
    exact = FitModel.create(p0, tip)
    hs = np.array([0.3, 4.0, 30.0])
    assert exact.load(hs, 8.0, ER) == pytest.approx(64.0 * exact.load(hs / 8.0, 1.0, ER),
                                                    rel=1e-12)


def _hac_by_lags(J, r, bandwidth):
    """The Newey-West middle term summed lag by lag (the replaced loop)."""
    n = r.size
    centred = r - r.mean()
    acov = np.array([centred[: n - k] @ centred[k:] / n for k in range(bandwidth + 1)])
    A = np.linalg.pinv(J.T @ J) @ J.T
    middle = acov[0] * (A @ A.T)
    for k in range(1, bandwidth + 1):
        S = A[:, :-k] @ A[:, k:].T
        middle += (1.0 - k / (bandwidth + 1.0)) * acov[k] * (S + S.T)
    return middle * n / (n - J.shape[1])


@pytest.mark.parametrize("n, p, rho", [(600, 2, 0.97), (300, 3, 0.5), (40, 1, 0.0)])
def test_newey_west_sum_equals_the_lag_loop(n, p, rho):
    rng = np.random.default_rng(n)
    J = rng.normal(size=(n, p))
    r = np.zeros(n)
    for t in range(n):
        r[t] = rho * (r[t - 1] if t else 0.0) + rng.normal()
    hac, tau, bandwidth = autocorrelation_inflation(J, r)
    assert 1 <= bandwidth <= n // 4
    assert np.allclose(hac, _hac_by_lags(J, r, bandwidth), rtol=1e-10, atol=0)
    assert np.all(tau >= 1.0)


def test_profile_of_a_linear_model_is_the_t_interval():
    # y = a + b t with independent noise: the profile interval of b is b +- sqrt(chi2 s2
    # (J^T J)^-1_bb) exactly (quadratic sum of squares), whatever the inner minimiser.
    rng = np.random.default_rng(2)
    t = np.linspace(0.0, 1.0, 200)
    y = 1.0 + 2.0 * t + rng.normal(0.0, 0.1, t.size)
    J = np.column_stack([np.ones_like(t), t])

    fit = fit_with_profile(lambda x: J @ x - y, ["a", "b"], [0.0, 0.0], [-10.0, -10.0],
                           [10.0, 10.0], profile=["b"], jac=lambda x: J)
    beta, *_ = np.linalg.lstsq(J, y, rcond=None)
    resid = y - J @ beta
    s2 = resid @ resid / (t.size - 2)
    half = np.sqrt(3.841458820694124 * s2 * fit.inflation[1] * np.linalg.inv(J.T @ J)[1, 1])
    lo, hi = fit.intervals["b"]
    # The crossing is accepted within 2 % of the threshold's square root.
    assert lo == pytest.approx(beta[1] - half, abs=0.02 * half)
    assert hi == pytest.approx(beta[1] + half, abs=0.02 * half)


def _local_load_by_polyfit(depth, load, at, half_width):
    """The replaced loop: np.polyfit of degree 2 per depth."""
    order = np.argsort(depth)
    ds, ls = depth[order], load[order]
    out = np.empty(len(at))
    for i, h in enumerate(at):
        near = np.abs(ds - h) <= half_width
        if np.count_nonzero(near) >= 7:
            out[i] = np.polyfit(ds[near] - h, ls[near], 2)[-1]
        else:
            out[i] = np.interp(h, ds, ls)
    return out


@pytest.mark.parametrize("half_width", [1.25, 0.2, 0.01])
def test_local_loads_equal_a_quadratic_fit_per_depth(half_width):
    rng = np.random.default_rng(9)
    depth = rng.permutation(np.sort(rng.uniform(-2.0, 40.0, 3000)))
    load = np.clip(depth, 0, None) ** 1.5 * 1e-3 + rng.normal(0.0, 1e-4, depth.size)
    at = np.arange(-3.0, 42.0, 2.5)
    assert np.allclose(_local_load(depth, load, at, half_width),
                       _local_load_by_polyfit(depth, load, at, half_width), rtol=1e-9,
                       atol=1e-15)


# FitModel(tip, lookup).load_and_stiffness(h, 7.3, 309.1) at these depths, recorded from
# 1e063c7 (before eq. 17 became one kernel in model/load.py).
FIT_MODEL_DEPTHS_NM = [-1.0, 0.3, 4.0, 17.5, 29.0]
FIT_MODEL_RECORDED = {
    "berkovich": ([0.0, 0.0007897104097231644, 0.03905023087965971, 0.36600865501258,
                   0.7914058648364188],
                  [0.0, 0.00395620558247569, 0.01474922658799528, 0.03185914228661779,
                   0.041767553581062516]),
    "berkovich-exact": ([0.0, 0.0007905735147351956, 0.039140869089368015,
                         0.36731850776414116, 0.8194786287046186],
                        [0.0, 0.003961710211183558, 0.014783565776465042,
                         0.03235908397931066, 0.046410037139056004]),
}


@pytest.mark.parametrize("tip", sorted(FIT_MODEL_RECORDED))
def test_fit_model_reproduces_the_recorded_eq17(tip):
    obj = as_tip(tip)
    model = FitModel.create(fit_p0_model(obj, NU, tangential=True), obj)
    load, stiffness = model.load_and_stiffness(np.array(FIT_MODEL_DEPTHS_NM), 7.3, ER)
    load_ref, stiffness_ref = FIT_MODEL_RECORDED[tip]
    assert load[0] == 0.0 and stiffness[0] == 0.0
    # The load is the same products in the same order; the stiffness's (h/d)/h * h L is
    # now (h/d) L (rounding). The values were recorded on another CPU: numpy's vectorised
    # transcendental functions differ there by a few ulps, which the exact tip's table
    # derivative amplifies to 1.6e-14 on an AVX-512 EPYC (rtol 1e-12 still catches any
    # change of formula).
    assert np.allclose(load, load_ref, rtol=1e-12, atol=0)
    assert np.allclose(stiffness, stiffness_ref, rtol=1e-12, atol=0)
    assert np.array_equal(model.load(np.array(FIT_MODEL_DEPTHS_NM), 7.3, ER), load)
