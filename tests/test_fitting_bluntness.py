"""fit_bluntness: Table 2 and Fig. 5 of the paper on model-made curves, round trip, inputs."""

import json
import warnings

import numpy as np
import pytest

from nanoindent_ase.fitting import CurveOptions, fit_bluntness, fit_hertz, limit_displacement
from nanoindent_ase.indentation import load_curve, sample_moduli
from nanoindent_ase.io import MeasuredCurve

DEPTHS = np.arange(7.5, 25.01, 2.5)  # the paper's 2.5 nm steps beyond the limit displacement


def _paper_curve(material, d):
    return load_curve(material, bluntness_nm=d, depth_nm=DEPTHS, indenter="paper")


@pytest.mark.parametrize("material, d_td, d_paper", [("LiF-paper", 31.7, 33.4),
                                                     ("KCl-paper", 31.5, 32.9)])
@pytest.mark.parametrize("method", ["global", "pointwise"])
def test_table2_no_td_fit_of_td_curve(material, d_td, d_paper, method):
    c = _paper_curve(material, d_td)
    no_td = fit_bluntness((c.depth_nm, c.load_mN), material, indenter="paper", tangential=False,
                          method=method, contact_nm=0.0)
    assert no_td.d_nm == pytest.approx(d_paper, rel=0.015)
    td = fit_bluntness((c.depth_nm, c.load_mN), material, indenter="paper", tangential=True,
                       method=method, contact_nm=0.0)
    assert td.d_nm == pytest.approx(d_td, rel=1e-3)
    # Fig. 5: without TD d_i grows with depth, with TD it stays flat.
    assert no_td.pointwise.growth > 0.015
    assert np.all(np.diff(no_td.pointwise.d_nm) > 0)
    assert abs(td.pointwise.growth) < 1e-3
    assert np.nanmax(td.pointwise.mismatch) < 0.005 and np.nanmax(no_td.pointwise.mismatch) < 0.005
    assert no_td.contact_err_nm is None and no_td.contact_nm == 0.0


def _synthetic(d=20.0, h0=3.0, noise=0.002, seed=1, n=300, hmax=18.0):
    rng = np.random.default_rng(seed)
    E = sample_moduli("LiF-paper", indenter="paper").reduced_modulus_GPa
    h = np.linspace(0.05, hmax, n)
    P = load_curve("LiF-paper", bluntness_nm=d, depth_nm=h, indenter="paper").load_mN
    pre = np.linspace(-4, 0, 20)[:-1]
    depth = np.concatenate([pre, h]) + h0
    load = np.concatenate([np.zeros(pre.size), P])
    load = load + noise * P.max() * rng.standard_normal(load.size)
    return depth, load, E


def test_round_trip_within_stated_uncertainty():
    depth, load, _ = _synthetic()
    fit = fit_bluntness((depth, load), "LiF-paper", indenter="paper", tangential=True)
    assert abs(fit.d_nm - 20.0) < 3 * fit.d_err_nm
    assert abs(fit.contact_nm - 3.0) < 3 * fit.contact_err_nm
    assert 0 < fit.d_err_nm < 0.5
    assert fit.rms_relative == pytest.approx(0.002, rel=0.2)
    assert fit.residuals_mN.shape == fit.depth_nm.shape
    pw = fit_bluntness((depth, load), "LiF-paper", indenter="paper", method="pointwise")
    assert pw.d_nm == pytest.approx(20.0, rel=0.02)
    assert pw.d_err_nm > 0 and pw.pointwise.depth_nm.size >= 5
    assert pw.global_d_nm == fit.d_nm


def test_round_trip_explicit_modulus_and_fit_modulus():
    depth, load, E = _synthetic(noise=0.0005)
    fit = fit_bluntness(MeasuredCurve(depth, load), reduced_modulus_GPa=E, poisson=0.2,
                        fit_modulus=True)
    assert fit.reduced_modulus_GPa == pytest.approx(E, rel=0.05)
    assert abs(fit.reduced_modulus_GPa - E) < 3 * fit.reduced_modulus_err_GPa
    assert abs(fit.d_nm - 20.0) < 3 * fit.d_err_nm


def test_hertz_radius_of_paraboloid_equivalent():
    # The paper's tip at nu = 0.5 is a paraboloid of R = d (P0/P0_Hertz)^2.
    d = 10.0
    h = np.linspace(0.5, 8, 60)
    P = load_curve("LiF-paper", bluntness_nm=d, depth_nm=h, tangential=False).load_mN
    E = sample_moduli("LiF-paper").reduced_modulus_GPa
    hz = fit_hertz(h, P, E, h0=0.0, fit_contact=False)
    assert hz.radius_nm == pytest.approx(d * (1.28784 / 0.300105) ** 2, rel=2e-3)
    assert hz.er_sqrt_r_GPa_nm05 == pytest.approx(E * np.sqrt(hz.radius_nm))


def test_limit_displacement_finds_plateau():
    h = np.arange(1.0, 11.0)
    d = np.array([60, 45, 36, 33, 31.9, 32.1, 32.0, 31.8, 32.2, 32.0])
    limit, mask = limit_displacement(h, d, tolerance=0.02)
    assert limit == 5.0 and mask.sum() == 6


def test_limit_displacement_on_a_flatter_tip():
    # Loads below the model at small depth (tip flatter there): d_i large at small h.
    c = load_curve("KCl-paper", bluntness_nm=31.5, depth_nm=np.arange(1.0, 25.1, 1.0),
                   indenter="paper")
    bump = 1 - 0.25 * np.exp(-c.depth_nm / 2.0)
    fit = fit_bluntness((c.depth_nm, c.load_mN * bump), "KCl-paper", indenter="paper",
                        contact_nm=0.0, method="pointwise")
    assert 4.0 <= fit.limit_displacement_nm <= 9.0
    assert fit.d_nm == pytest.approx(31.5, rel=0.02)


def test_validity_warning_beyond_cap():
    c = load_curve("LiF-paper", bluntness_nm=5.0, depth_nm=np.linspace(1, 15, 20),
                   indenter="paper", method="table")
    with pytest.warns(Warning, match="h < d"):
        fit = fit_bluntness((c.depth_nm, c.load_mN), "LiF-paper", indenter="paper",
                            contact_nm=0.0)
    assert fit.max_h_over_d > 1 and any("h < d" in w for w in fit.warnings)
    assert fit.d_nm == pytest.approx(5.0, rel=1e-3)


@pytest.mark.parametrize("curve, kwargs, message", [
    ((np.linspace(0, 10, 20), -np.linspace(0, 1, 20)), {}, "positive load"),
    ((np.linspace(0, 10, 20), np.linspace(-1, 1, 20)), {}, "negative loads"),
    ((np.linspace(0, 10, 20), np.linspace(0, 1, 20)), {"min_depth_nm": 50}, "empty"),
    ((np.linspace(0, 10, 20), np.linspace(0, 1, 20)), {"tangential": "td"}, "tangential"),
    ((np.linspace(0, 10, 20), np.linspace(0, 1, 20)), {"method": "lsq"}, "method"),
    ((np.linspace(0, 10, 20), np.linspace(0, 1, 21)), {}, "shape"),
    ("not a curve", {}, "pair of arrays"),
])
def test_bad_input(curve, kwargs, message):
    with pytest.raises(ValueError, match=message):
        fit_bluntness(curve, "W", **kwargs)


def test_missing_moduli_and_pop_in_first():
    h = np.linspace(0, 30, 200)
    with pytest.raises(ValueError, match="poisson"):
        fit_bluntness((h, h ** 1.5), reduced_modulus_GPa=100.0)
    # A burst right at the start: nothing elastic before it.
    depth = np.concatenate([np.linspace(0, 0.2, 3), np.linspace(40, 60, 100)])
    load = np.concatenate([np.linspace(0.0, 0.002, 3), np.linspace(0.003, 1.0, 100)])
    with pytest.raises(ValueError, match="pop-in|empty"):
        fit_bluntness((depth, load), "W")


def test_to_dict_summary_and_report():
    c = _paper_curve("LiF-paper", 31.7)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = fit_bluntness((c.depth_nm, c.load_mN), "LiF-paper", indenter="paper")
    out = fit.to_dict()
    for key in ("d_nm", "d_err_nm", "tangential", "tip", "limit_displacement_nm",
                "residuals_mN", "pointwise", "hertz", "contact_nm"):
        assert key in out
    assert out["tangential"] is True and out["tip"] == "berkovich" and "model" not in out
    back = type(fit).from_dict(json.loads(json.dumps(out)))
    assert back.d_nm == fit.d_nm and back.tangential is True
    assert np.array_equal(back.residuals_mN, fit.residuals_mN)
    assert back.pointwise.d_plateau_nm == fit.pointwise.d_plateau_nm
    # A record written before `tangential` (with model="no-td") still reads.
    legacy = {k: v for k, v in out.items() if k != "tangential"}
    assert type(fit).from_dict({**legacy, "model": "no-td"}).tangential is False
    summary = fit.summary()
    json.dumps(summary, allow_nan=False)
    assert all(not isinstance(v, dict) for v in summary.values())
    assert summary["d_nm"] == fit.d_nm and summary["tangential"] is True
    assert summary["method"] == "global" and summary["points"] == fit.depth_nm.size
    assert summary["d_ci95_low_nm"] < fit.d_nm < summary["d_ci95_high_nm"]
    assert summary["drift_applied"] is None  # plain arrays: no time, no drift record
    text = fit.report()
    assert text.startswith("arrays: td model, berkovich tip, global fit")
    assert f"d = {fit.d_nm:.3f}" in text and str(fit) == text


def test_keyword_overrides_and_options_object():
    depth, load, _ = _synthetic()
    options = CurveOptions(max_depth_nm=12.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        by_keyword = fit_bluntness((depth, load), "LiF-paper", indenter="paper",
                                   max_depth_nm=12.0, min_depth_nm=1.0)
        by_object = fit_bluntness((depth, load), "LiF-paper", indenter="paper",
                                  options=options, min_depth_nm=1.0)
    assert by_object.d_nm == by_keyword.d_nm
    assert by_object.depth_nm.min() >= 1.0 - 0.1 and by_object.depth_nm.max() <= 12.5
    assert options.min_depth_nm is None  # the override made a copy


def test_unknown_keyword_is_a_one_line_type_error_naming_the_valid_ones():
    depth, load, _ = _synthetic()
    with pytest.raises(TypeError) as info:
        fit_bluntness((depth, load), "LiF-paper", max_lod_mN=0.5)
    message = str(info.value)
    assert "\n" not in message and "max_lod_mN" in message
    assert "max_load_mN" in message and "tangential" in message and "d_guess_nm" in message
    with pytest.raises(TypeError, match="options must be a CurveOptions"):
        fit_bluntness((depth, load), "LiF-paper", options={"drift": False})


def test_deprecated_model_keyword_warns_and_still_works():
    depth, load, _ = _synthetic()
    with pytest.warns(DeprecationWarning, match="tangential=False"):
        fit = fit_bluntness((depth, load), "LiF-paper", indenter="paper", model="no-td")
    assert fit.tangential is False
    with pytest.raises(ValueError, match="contradicts"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            fit_bluntness((depth, load), "LiF-paper", tangential=False, model="td")
