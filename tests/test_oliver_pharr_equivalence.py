"""Oliver-Pharr and calibration: numbers recorded from the keyword-list implementation.

The values below were computed by ``oliver_pharr`` and ``calibrate`` as they were at
commit 5605235 (before the option objects and the ``hf_nm`` -> ``final_depth_nm``
rename), on synthetic cone curves made by the package's own model (fast) and on
``FS_Calibration.xls`` (slow). The new paths (keywords, ``options=``, ``options=`` with
keyword overrides) must give them back. Tolerances: 1e-4 relative (and 1e-6 absolute, for
final depths of a fraction of a nm). The values were recorded on another CPU, where numpy's
vectorised functions differ by a few ulps, and the fits stop at their own tolerances: the
compliance iteration of ``calibrate`` stops once a step is below 1e-6 (1 + C_f) + 1e-4
median(1/S), a relative 2e-5 or more here, so round-off that changes the step it stops at
moves the compliance and the area coefficients by that much (2.4e-5 for the small C1 on
an AVX-512 EPYC). A change of method moves them far more. 1e-3 where a value goes through
the exact blunted Berkovich's table, which was being refined when they were recorded (its
stored error is about 1e-4).
"""

# Recorded rows are kept one a line, at full precision.
# ruff: noqa: E501

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from nanoindent_ase.io import MeasuredCurve
from nanoindent_ase.io.info import InstrumentInfo
from nanoindent_ase.materials import Indenter
from nanoindent_ase.oliverpharr import (
    OliverPharrOptions,
    calibrate,
    ideal_area_function,
    oliver_pharr,
)
from nanoindent_ase.tips import Cone

FS = (Path(__file__).resolve().parents[2] / "shared" / "data" / "instruments" / "agilent"
      / "FS_Calibration.xls")

#: Columns of the recorded rows (CycleResult fields; ``final_depth_nm`` was ``hf_nm``).
KEYS = ("Pmax_mN", "hmax_nm", "hc_nm", "S_mN_per_nm", "m", "final_depth_nm", "area_nm2", "Er_GPa",
        "E_GPa", "H_GPa", "gamma", "E_gamma1_GPa", "E_hbp_GPa", "E_refined_GPa", "E_err_GPa")

#: calibrate() of the four synthetic cones (frame compliance 0.05 nm/mN put in): applied
#: and standard error of the compliance, the iterative one, area coefficients, hc range.
SYN_CAL = (0.04801965333471533, 1.3201662544107153e-06, 0.04985289116215618, [30.343008320025596, 0.8122939379838888], [61.72251795082348, 246.9351274743284])
#: oliver_pharr() of the four cones with that calibration, gamma = 1.
SYN_OP_CAL = [
    (1.8946262084544132, 98.75375201669387, 61.72251795082348, 0.03837219288488249, 1.997285414487578, 0.04625236996014813, 115646.96173261688, 99.99872110489414, 96.75876254109558, 16.382844651249112, 1.0, 96.75876254109558, 88.51878175251836, 88.54814393800999, 0.003329396728248006),
    (7.578504833817653, 197.5150080667755, 123.45255855262616, 0.07674440506153334, 1.9945856916107048, 0.18449687413473165, 462543.9361973874, 100.00349272546755, 96.76337956116241, 16.384399925596643, 1.0, 96.76337956116241, 88.52300558693821, 88.55236917349981, 0.0017747015812922937),
    (17.05163587608972, 296.28376815024484, 185.19010180517392, 0.11511661580547618, 1.9919006982901513, 0.41397211409826024, 1040775.2415494468, 100.0010311459028, 96.76099773677555, 16.383590995789078, 1.0, 96.76099773677555, 88.52082659882868, 88.55018946260746, 0.002137288502993134),
    (30.31401933527061, 395.060032267102, 246.9351274743284, 0.15348880414984836, 1.9892303008459666, 0.7339269010130922, 1850424.9029728535, 99.9967559135017, 96.75686102190424, 16.382193779692845, 1.0, 96.75686102190424, 88.5170421667912, 88.54640377525227, 0.0024873746177823137),
]
#: The 200 nm cone, refined gamma, ideal area, epsilon from m, compliance 0.05 given.
SYN_OP_REFINED = [
    (7.578504833817653, 197.5, 125.72869303982341, 0.07675607048954937, 1.9945856916107048, 0.18449687413473165, 387370.7829248219, 100.01920537829062, 96.77858312403399, 19.56395569277726, 1.0927249091616602, 105.75236845300424, 96.74649176013946, 96.77858312403399, 0.0004278005118088127),
]
#: The 300 nm cone, HBP gamma, d = 30 nm (exact tip), beta 1.05, fit range 0.3-0.9.
SYN_OP_BLUNT = [
    (17.05163587608972, 297.10258179380446, 185.38968481644787, 0.11447851817556458, 1.9914751113329074, 0.46504171775218395, 844178.7039797766, 96.20719832105625, 101.61620896558541, 20.199083198500368, 1.0930873722552419, 112.03055337592053, 101.61620896558541, 102.1128745583282, 0.0005052541366305647),
]
#: calibrate(FS, 72 GPa, 0.18) defaults: as SYN_CAL, plus the number of points.
FS_CAL = (0.04322305805006923, 0.00794840862937282, 0.033531804830346235, [20.23559902069726, 506.1807546250912, -1083.0942967560004], [13.109876837816085, 1366.772606779462], 13660)
#: oliver_pharr(FS, 0.18, that calibration): the first three cycles.
FS_OP = [
    (414.2687046746489, 1925.5415337226425, 1359.1740585835068, 0.5485864604595432, 1.2734336281829186, 964.4370285019065, 38030374.589591585, 70.0169717317329, 72.15445278840149, 10.89310082125851, 1.0889322538025272, 79.02838939238943, 71.87040511863292, 72.15445278840149, 0.09561511542111327),
    (413.8495736784381, 1925.772901232196, 1360.7449381527385, 0.5493306535966612, 1.2754685586484515, 964.7742610555822, 38117606.609636635, 70.03168285560184, 72.17059918274444, 10.857176262840476, 1.0889322538025272, 79.0461769060274, 71.88648408310179, 72.17059918274444, 0.08457834841063416),
    (413.1438236588698, 1926.8915915549846, 1361.35152309973, 0.5478972844320549, 1.2718804269648738, 968.1585617683266, 38151317.418929, 69.81808273247391, 71.93620276061597, 10.829084068637851, 1.0889322538025272, 78.78796097844376, 71.65306636745687, 71.93620276061597, 0.09378192905843671),
]
FS_OP_MEAN_E = 71.30054699695243
#: Median E of profile 0 over hc 100-1000 nm, median H of profile 5 over 30-300 nm.
FS_PROFILES = (72.64190060815287, 11.227641230503489)
#: calibrate(FS, gamma=1, beta=1, compliance_method='iterative', n_terms=4).
FS_CAL_ITERATIVE = (0.02637629722715026, [25.019785637452884, 943.3058065828004, -5584.940522733988, 6123.840964602183])


def _curve(depth, load, name):
    return MeasuredCurve(np.asarray(depth), np.asarray(load), np.arange(len(depth), dtype=float),
                         source=f"synthetic#{name}", name=name,
                         info=InstrumentInfo(depth_relative_to_surface=True, frame_corrected=True))


def _cone(hmax, name, compliance=0.05):
    """Loading by the TD model of a 70.3 deg cone (E* = 100 GPa, nu = 0.18), unloading
    retracing it, with ``compliance * P`` added to the depths."""
    from nanoindent_ase.model import load_curve_from_modulus

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        c = load_curve_from_modulus(100.0, 0.18, bluntness_nm=None, depth_nm=hmax,
                                    tip=Cone(70.3), tangential=True, n_points=80)
    h = np.concatenate([[0.0], c.depth_nm, c.depth_nm[::-1][1:]])
    p = np.concatenate([[0.0], c.load_mN, c.load_mN[::-1][1:]])
    return _curve(h + compliance * p, p, name)


@pytest.fixture(scope="module")
def cones():
    return [_cone(h, f"ref {h:g}") for h in (100.0, 200.0, 300.0, 400.0)]


#: See the module docstring.
REL, ABS = 1e-4, 1e-6


def _check_rows(result, reference, rel=REL):
    assert len(result.cycles) >= len(reference)
    for row, expected in zip(result.cycles, reference):
        assert row.ok, row.error
        got = [getattr(row, key) for key in KEYS]
        assert got == pytest.approx(list(expected), rel=rel, abs=ABS), row.test


def _check_calibration(calibration, reference, rel=REL):
    cf, cf_err, cf_iter, coefficients, depth_range = reference[:5]
    assert calibration.frame_compliance_nm_per_mN == pytest.approx(cf, rel=rel)
    # A standard error from the fit's residuals: on the synthetic cones they are the
    # model's small misfit, differences of nearly equal numbers, which moved by 0.14 %
    # between CPUs; on measured data (FS_Calibration) they are the scatter, stable.
    assert calibration.frame_compliance_err_nm_per_mN == pytest.approx(cf_err, rel=max(rel, 1e-2))
    assert calibration.frame_compliance_iterative_nm_per_mN == pytest.approx(cf_iter, rel=rel)
    assert list(calibration.area_coefficients) == pytest.approx(coefficients, rel=rel)
    assert list(calibration.depth_range_nm) == pytest.approx(depth_range, rel=rel)


SYN_CAL_ARGS = dict(modulus_GPa=100.0 * (1 - 0.18 ** 2), poisson=0.18, n_terms=2)
SYN_CAL_OPTIONS = dict(tip=Cone(70.3), gamma=1.0, indenter=Indenter.rigid())


def test_synthetic_calibration_and_analysis_as_recorded(cones):
    calibration = calibrate(cones, **SYN_CAL_ARGS, **SYN_CAL_OPTIONS)
    _check_calibration(calibration, SYN_CAL)
    result = oliver_pharr(cones, poisson=0.18, calibration=calibration, **SYN_CAL_OPTIONS)
    _check_rows(result, SYN_OP_CAL)


def test_synthetic_refined_and_blunt_analyses_as_recorded(cones):
    refined = oliver_pharr(cones[1], poisson=0.18, gamma="refined", tip=Cone(70.3),
                           indenter=Indenter.rigid(), area=ideal_area_function(Cone(70.3)),
                           epsilon="auto", frame_compliance_nm_per_mN=0.05)
    _check_rows(refined, SYN_OP_REFINED)
    blunt = oliver_pharr(cones[2], poisson=0.18, gamma="hbp", bluntness_nm=30.0, beta=1.05,
                         fit_range=(0.3, 0.9))
    _check_rows(blunt, SYN_OP_BLUNT, rel=1e-3)


@pytest.fixture(scope="module")
def fused_silica():
    if not FS.exists():
        pytest.skip("shared instrument data not present")
    from nanoindent_ase.io import read_curves

    return read_curves(FS)


@pytest.mark.slow
def test_fused_silica_calibration_and_analysis_as_recorded(fused_silica):
    calibration = calibrate(fused_silica, modulus_GPa=72.0, poisson=0.18)
    _check_calibration(calibration, FS_CAL, rel=1e-3)
    assert calibration.n_points == FS_CAL[5]
    result = oliver_pharr(fused_silica, poisson=0.18, calibration=calibration)
    _check_rows(result, FS_OP, rel=1e-3)
    assert result.summary()["E_GPa_mean"] == pytest.approx(FS_OP_MEAN_E, rel=1e-3)
    profiles = (result.profiles[0].median_in(100, 1000),
                result.profiles[5].median_in(30, 300, "H_GPa"))
    assert profiles == pytest.approx(FS_PROFILES, rel=1e-3)
    iterative = calibrate(fused_silica, modulus_GPa=72.0, poisson=0.18, gamma=1.0, beta=1.0,
                          compliance_method="iterative", n_terms=4)
    assert iterative.frame_compliance_nm_per_mN == pytest.approx(FS_CAL_ITERATIVE[0], rel=REL)
    assert list(iterative.area_coefficients) == pytest.approx(FS_CAL_ITERATIVE[1], rel=REL)


def test_the_options_object_gives_the_keyword_paths_numbers(cones):
    options = OliverPharrOptions(**SYN_CAL_OPTIONS)
    calibration = calibrate(cones, **SYN_CAL_ARGS, options=options)
    _check_calibration(calibration, SYN_CAL)
    _check_rows(oliver_pharr(cones, poisson=0.18, calibration=calibration, options=options),
                SYN_OP_CAL)
    # An override of one field on top of an object; the object round-trips through a dict.
    blunt = OliverPharrOptions.from_dict(OliverPharrOptions(
        gamma="hbp", bluntness_nm=30.0, fit_range=(0.3, 0.9)).to_dict())
    _check_rows(oliver_pharr(cones[2], poisson=0.18, options=blunt, beta=1.05), SYN_OP_BLUNT,
                rel=1e-3)
    refined = OliverPharrOptions(tip="cone:70.3", indenter="rigid").replace(epsilon="auto")
    _check_rows(oliver_pharr(cones[1], poisson=0.18, options=refined,
                             area=ideal_area_function(Cone(70.3)),
                             frame_compliance_nm_per_mN=0.05), SYN_OP_REFINED)


def test_unknown_keywords_are_one_line_type_errors_listing_the_valid_names(cones):
    with pytest.raises(TypeError) as raised:
        oliver_pharr(cones[0], poisson=0.18, gama=1.0)
    message = str(raised.value)
    assert "\n" not in message and "oliver_pharr() got unexpected keyword argument(s) gama" \
        in message
    for name in ("gamma", "bluntness_nm", "fit_range", "calibration", "creep_correction"):
        assert name in message
    with pytest.raises(TypeError, match=r"calibrate\(\) got unexpected keyword argument\(s\) "
                                        r"hf_nm; valid names: .*min_depth_nm"):
        calibrate(cones, **SYN_CAL_ARGS, hf_nm=3.0)
    with pytest.raises(TypeError, match="OliverPharrOptions.replace"):
        OliverPharrOptions().replace(poisson=0.2)
    with pytest.raises(TypeError, match="options must be an OliverPharrOptions"):
        oliver_pharr(cones[0], poisson=0.18, options={"gamma": 1.0})


@pytest.mark.parametrize("field, value, fragment", [
    ("gamma", "sharp", "gamma must be 'refined', 'hbp' or a positive number"),
    ("epsilon", 0.3, "epsilon must be between 0.5 and 1"),
    ("beta", 2.0, "beta must be between 0.8 and 1.3, got 2.0"),
    ("fit_range", (0.9, 0.2), "fit_range must satisfy 0 <= low < high <= 1"),
    ("drift", "yes", "drift must be 'auto', True or False, got 'yes'"),
    ("bluntness_nm", 3e-8, "bluntness_nm = 3e-08 looks like metres"),
    ("indenter", "unobtainium", "unobtainium"),
])
def test_options_are_checked_on_construction(field, value, fragment):
    with pytest.raises(ValueError, match=None) as raised:
        OliverPharrOptions(**{field: value})
    assert fragment in str(raised.value) and "\n" not in str(raised.value)
