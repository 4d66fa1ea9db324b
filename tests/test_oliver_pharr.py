"""Oliver-Pharr analysis on curves made by the package's own model, and on bad input.

References held here: the input modulus of the synthetic curves (100 GPa), Pharr and
Bolshakov's epsilon (0.75 at m = 1.5, 2 (1 - 2/pi) at m = 2), the exact power law.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from nanoindent_ase.io import MeasuredCurve
from nanoindent_ase.io.info import InstrumentInfo
from nanoindent_ase.materials import Indenter
from nanoindent_ase.oliverpharr import (
    AreaFunction,
    Calibration,
    OliverPharrResult,
    calibrate,
    epsilon_from_m,
    fit_area_function,
    fit_unloading,
    ideal_area_function,
    oliver_pharr,
)
from nanoindent_ase.tips import Cone, Paraboloid

E_STAR = 100.0  # GPa, the synthetic curves' reduced modulus (rigid indenter)


def _curve(depth, load, name="synthetic"):
    """A test from depth/load arrays, depths relative to the surface."""
    return MeasuredCurve(np.asarray(depth), np.asarray(load), np.arange(len(depth), dtype=float),
                         source=f"synthetic#{name}", name=name,
                         info=InstrumentInfo(depth_relative_to_surface=True, frame_corrected=True))


def _elastic(tip, radius, nu, hmax, n=120, compliance=0.0, name="synthetic"):
    """Loading by the package's TD model, unloading retracing it (no plasticity)."""
    from nanoindent_ase.model import load_curve_from_modulus

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        c = load_curve_from_modulus(E_STAR, nu, bluntness_nm=radius, depth_nm=hmax, tip=tip,
                                    tangential=True, n_points=n)
    h = np.concatenate([[0.0], c.depth_nm, c.depth_nm[::-1][1:]])
    p = np.concatenate([[0.0], c.load_mN, c.load_mN[::-1][1:]])
    return _curve(h + compliance * p, p, name)


def test_epsilon_of_pharr_bolshakov():
    assert epsilon_from_m(1.5) == pytest.approx(0.75, abs=1e-12)
    assert epsilon_from_m(2.0) == pytest.approx(2 * (1 - 2 / math.pi), abs=1e-12)
    assert epsilon_from_m(1.0) == 1.0


def test_power_law_fit_is_exact_on_a_power_law():
    h = np.linspace(300.0, 200.0, 60)
    p = 0.02 * (h - 150.0) ** 1.35
    fit = fit_unloading(h, p)
    assert fit.m == pytest.approx(1.35, rel=1e-6)
    assert fit.final_depth_nm == pytest.approx(150.0, rel=1e-6)
    assert fit.S_mN_per_nm == pytest.approx(1.35 * 0.02 * 150.0 ** 0.35, rel=1e-6)
    assert fit.fit_range == (0.2, 0.95)


def test_area_function_fit_recovers_coefficients_and_refuses_non_monotonic():
    hc = np.linspace(20, 1500, 80)
    truth = AreaFunction((24.5, 800.0, 3000.0))
    fit = fit_area_function(hc, truth(hc), n_terms=3)
    np.testing.assert_allclose(fit.coefficients, truth.coefficients, rtol=1e-8)
    bad = AreaFunction((24.5, -5000.0))
    with pytest.raises(ValueError, match="not monotonic"):
        bad.check_monotonic(500.0)


@pytest.mark.slow
@pytest.mark.parametrize("nu", [0.2, 0.3])
def test_synthetic_paraboloid_gives_back_its_modulus_with_refined_gamma(nu):
    radius = 100.0
    tip = Paraboloid()
    curve = _elastic(tip, radius, nu, hmax=30.0)
    result = oliver_pharr(curve, poisson=nu, area=ideal_area_function(tip, radius), tip=tip,
                          bluntness_nm=radius, indenter=Indenter.rigid(), epsilon="auto")
    row = result.cycles[0]
    assert row.ok, row.error
    assert row.Er_GPa == pytest.approx(E_STAR, rel=0.005)
    assert row.E_refined_GPa / (1 - nu ** 2) == pytest.approx(E_STAR, rel=0.005)
    # Without the TD correction the modulus is overestimated: the paper's bias.
    assert row.E_gamma1_GPa / (1 - nu ** 2) / E_STAR - 1 > 0.05


@pytest.mark.slow
@pytest.mark.parametrize("nu", [0.2, 0.3])
def test_synthetic_cone_gives_back_its_modulus_with_refined_gamma(nu):
    tip = Cone(70.3)
    curve = _elastic(tip, None, nu, hmax=100.0)
    result = oliver_pharr(curve, poisson=nu, area=ideal_area_function(tip), tip=tip,
                          indenter=Indenter.rigid(), epsilon="auto")
    row = result.cycles[0]
    assert row.ok, row.error
    assert row.m == pytest.approx(2.0, abs=1e-3)
    assert row.Er_GPa == pytest.approx(E_STAR, rel=0.005)
    assert row.E_gamma1_GPa / (1 - nu ** 2) / E_STAR - 1 > 0.05
    # Hay, Bolshakov and Pharr's cone correction agrees with the refined one here.
    assert row.E_hbp_GPa / (1 - nu ** 2) == pytest.approx(E_STAR, rel=0.005)


def _short_unloading():
    h = np.concatenate([np.linspace(0, 100, 50), [99.0, 98.0, 97.0, 60.0]])
    p = np.concatenate([0.001 * np.linspace(0, 100, 50) ** 2, [9.5, 9.0, 8.5, 0.0]])
    return _curve(h, p, "short")


def _no_unloading():
    h = np.linspace(0, 100, 50)
    return _curve(h, 0.001 * h ** 2, "loading only")


def _cone_reference(hmax, name, compliance=0.0):
    return _elastic(Cone(70.3), None, 0.18, hmax=hmax, n=80, compliance=compliance, name=name)


def test_bad_tests_are_rows_with_their_error_and_the_batch_goes_on():
    good = _cone_reference(200.0, "good")
    result = oliver_pharr([_short_unloading(), good, _no_unloading()], poisson=0.18, gamma=1.0,
                          tip=Cone(70.3), area=ideal_area_function(Cone(70.3)))
    by_test = {row.test: row for row in result.cycles}
    assert by_test["good"].ok
    assert "unloading too short to fit" in by_test["short"].error
    assert "no unloading" in by_test["loading only"].error
    assert any("could not be analysed" in w for w in result.warnings)


def test_compliance_above_the_measured_one_is_refused_per_cycle():
    curve = _cone_reference(200.0, "good")
    result = oliver_pharr(curve, poisson=0.18, gamma=1.0, tip=Cone(70.3),
                          frame_compliance_nm_per_mN=1e4, area=ideal_area_function(Cone(70.3)))
    assert "refused for this cycle" in result.cycles[0].error


def test_non_monotonic_area_is_a_row_error():
    curve = _cone_reference(200.0, "good")
    result = oliver_pharr(curve, poisson=0.18, gamma=1.0, tip=Cone(70.3),
                          area=[24.5, -20000.0])
    assert "not monotonic" in result.cycles[0].error


@pytest.mark.slow
def test_negative_compliance_is_warned_and_not_applied(tmp_path):
    # A negative 'compliance' put into the depths: the fit finds it, it is never applied.
    depths = (100.0, 200.0, 300.0, 400.0)
    curves = [_cone_reference(h, f"ref {h:g}", compliance=-0.2) for h in depths]
    calibration = calibrate(curves, modulus_GPa=E_STAR * (1 - 0.18 ** 2), poisson=0.18,
                            tip=Cone(70.3), gamma=1.0, n_terms=1, indenter=Indenter.rigid())
    assert calibration.frame_compliance_fit_nm_per_mN == pytest.approx(-0.2, rel=0.05)
    assert calibration.frame_compliance_nm_per_mN == 0.0
    assert any("negative frame compliance" in w for w in calibration.warnings)
    path = tmp_path / "calib.json"
    calibration.to_json(path)
    again = Calibration.from_json(path)
    assert again.area_coefficients == calibration.area_coefficients
    assert again.frame_compliance_fit_nm_per_mN == calibration.frame_compliance_fit_nm_per_mN
    # A calibration file whose area function turns down where it was calibrated is refused.
    broken = calibration.to_dict()
    broken["area_coefficients"] = [24.5, -20000.0]
    broken["area_covariance"] = [[0.0, 0.0], [0.0, 0.0]]
    broken["area_coefficient_errors"] = [0.0, 0.0]
    with pytest.raises(ValueError, match="not monotonic"):
        Calibration.from_dict(broken)


def test_result_round_trips_and_writes_csv_and_json(tmp_path):
    result = oliver_pharr([_cone_reference(200.0, "good"), _no_unloading()], poisson=0.18,
                          gamma=1.0, tip=Cone(70.3), area=ideal_area_function(Cone(70.3)))
    again = OliverPharrResult.from_dict(result.to_dict())
    assert again.cycles[0].E_GPa == result.cycles[0].E_GPa
    assert again.cycles[1].error == result.cycles[1].error
    result.to_csv(tmp_path / "op.csv")
    result.to_json(tmp_path / "op.json")
    lines = (tmp_path / "op.csv").read_text().splitlines()
    assert lines[0].startswith("file,test,cycle,Pmax_mN")
    assert len(lines) == 3


def test_bad_arguments_are_refused_with_their_name():
    curve = _no_unloading()
    with pytest.raises(ValueError, match="gamma"):
        oliver_pharr(curve, poisson=0.18, gamma="sharp")
    with pytest.raises(ValueError, match="fit_range"):
        oliver_pharr(curve, poisson=0.18, gamma=1.0, fit_range=(0.9, 0.2))
    with pytest.raises(ValueError, match="poisson"):
        oliver_pharr(curve, poisson=0.7, gamma=1.0)


def test_rows_and_fits_saved_with_the_old_hf_nm_name_still_load():
    from nanoindent_ase.oliverpharr import CycleResult, UnloadingFit

    h = np.linspace(300.0, 200.0, 60)
    fit = fit_unloading(h, 0.02 * (h - 150.0) ** 1.35)
    old = fit.to_dict()
    old["hf_nm"], old["hf_err_nm"] = old.pop("final_depth_nm"), old.pop("final_depth_err_nm")
    assert UnloadingFit.from_dict(old) == fit
    row = CycleResult.from_dict({"file": "f", "test": "t", "hf_nm": 150.0})
    assert row.final_depth_nm == 150.0


def test_summary_is_flat_and_report_is_its_text():
    result = oliver_pharr([_cone_reference(200.0, "good"), _no_unloading()], poisson=0.18,
                          gamma=1.0, tip=Cone(70.3), area=ideal_area_function(Cone(70.3)))
    summary = result.summary()
    assert not any(isinstance(v, (dict, list)) for v in summary.values())
    assert (summary["cycles"], summary["analysed"], summary["E_GPa_n"]) == (2, 1, 1)
    assert summary["E_GPa_mean"] == result.cycles[0].E_GPa and summary["E_GPa_std"] == 0.0
    text = result.report()
    assert text.startswith("2 cycles, 1 analysed, 1 failed") and "no unloading" in text
    assert str(result) == text
