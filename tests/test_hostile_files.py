"""Bad files, bad paths and bad curves against the public Python API.

Files are made on the fly in ``tmp_path`` and kept small. Each case asserts the exception
type and the path or value in its message, or the failure row a batch records while it
goes on; outputs are checked to be written whole or not at all. Findings in modules owned
by others are ``xfail(strict=True)``.
"""

from __future__ import annotations

import io
import json
import os
import warnings
import zipfile

import numpy as np
import pytest
from one_line_errors import raises_one_line

from nanoindent_ase import (
    Calibration,
    calibrate,
    fit_bluntness,
    fit_modulus,
    load_curve,
    oliver_pharr,
    read_curves,
    screen,
)
from nanoindent_ase.io import CurveReadError, MeasuredCurve
from nanoindent_ase.io.info import InstrumentInfo
from nanoindent_ase.materials import Indenter
from nanoindent_ase.oliverpharr import ideal_area_function
from nanoindent_ase.tips import Cone

NAN = float("nan")
_raises = raises_one_line


def _write(tmp_path, name, data):
    path = tmp_path / name
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return path


# -- read_curves: bad files -------------------------------------------------------------

def _empty_zip():
    buffer = io.BytesIO()
    zipfile.ZipFile(buffer, "w").close()
    return buffer.getvalue()


BAD_FILES = [
    ("empty.csv", b"", "the file is empty"),
    ("header.csv", "depth_nm,load_mN\n", "not a known format"),
    ("one.csv", "depth_nm,load_mN\n1,2\n", "only 1 data rows"),
    ("words.csv", "hello world\nfoo bar\n", "not a known format"),
    ("bytes.csv", bytes(range(256)) * 40, "binary content"),
    ("random.hld", bytes(np.random.default_rng(0).integers(0, 256, 3000, dtype=np.uint8)),
     "binary content"),
    ("text.csv", "depth_nm,load_mN\n1,2\n2,abc\n3,4\n", "non-numeric value 'abc' in line 3"),
    ("ragged.csv", "depth_nm,load_mN\n1,2,3\n2\n3,4\n", "line 3 has 1 fields"),
    ("units.csv", "depth (furlongs),load (stone)\n1,2\n2,3\n3,4\n", "unit 'furlongs'"),
    ("utf16.csv", "depth_nm,load_mN\n1,2\n2,3\n3,4\n".encode("utf-16"), "binary content"),
    ("gzip.csv.gz", b"\x1f\x8b\x08\x00" + bytes(60), "binary content"),
    ("underscore.csv", "depth_nm,load_mN\n1_000,2\n2,3\n3,4\n", "no depth column"),
    ("truncated.xlsx", b"PK\x03\x04" + bytes(200), "broken or truncated"),
    ("empty.xlsx", _empty_zip(), "has no part 'xl/_rels/workbook.xml.rels'"),
    ("garbage.xls", b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1" + bytes(3000), "not a readable .xls"),
    ("bad.json", "{not json", "not a known format"),
]


@pytest.mark.parametrize("name, data, fragment", BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_bad_files_are_one_line_read_errors_naming_the_file(tmp_path, name, data, fragment):
    path = _write(tmp_path, name, data)
    message = _raises(lambda: read_curves(path), fragment, CurveReadError)
    assert name in message


def test_a_huge_comment_header_is_refused_quickly(tmp_path):
    # 200 000 comment lines (22 MB) before the table: refused in one line, not parsed forever.
    path = _write(tmp_path, "header.csv", ("# " + "x" * 108 + "\n") * 200_000
                  + "depth_nm,load_mN\n1,2\n2,3\n3,4\n")
    _raises(lambda: read_curves(path), "header.csv", CurveReadError)


@pytest.mark.parametrize("make, fragment", [
    (lambda d: d / "missing.csv", "missing.csv: no such file"),
    (lambda d: d, "is a directory"),
    (lambda d: "/dev/null", "/dev/null: the file is empty"),
])
def test_bad_paths_are_read_errors_naming_the_path(tmp_path, make, fragment):
    _raises(lambda: read_curves(make(tmp_path)), fragment, CurveReadError)


def test_a_symlink_loop_names_the_path(tmp_path):
    loop = tmp_path / "loop.csv"
    os.symlink(loop, loop)
    _raises(lambda: read_curves(loop), "loop.csv", CurveReadError)


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="root reads files whatever their permissions")
def test_an_unreadable_file_names_the_path(tmp_path):
    path = _write(tmp_path, "locked.csv", "depth_nm,load_mN\n1,2\n2,3\n3,4\n")
    path.chmod(0)
    try:
        with pytest.raises((CurveReadError, OSError), match="locked.csv"):
            read_curves(path)
    finally:
        path.chmod(0o600)


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(format="magic"), "format must be 'auto' or one of"),
    (dict(errors="magic"), "errors must be 'warn', 'raise' or 'collect', got 'magic'"),
])
def test_read_options_are_checked(tmp_path, kwargs, fragment):
    path = _write(tmp_path, "ok.csv", "depth_nm,load_mN\n1,2\n2,3\n3,4\n")
    _raises(lambda: read_curves(path, **kwargs), fragment)


@pytest.mark.parametrize("path", [5, None])
def test_a_path_that_is_not_a_path_is_a_value_error(path):
    _raises(lambda: read_curves(path), repr(path))


def test_a_unit_that_is_not_a_string_is_a_value_error(tmp_path):
    path = _write(tmp_path, "bare.csv", "depth,load\n1,2\n2,3\n3,4\n")
    _raises(lambda: read_curves(path, units={"depth": 5}), "5")


def test_an_unknown_units_key_is_refused(tmp_path):
    path = _write(tmp_path, "bare.csv", "depth,load\n1,2\n2,3\n3,4\n")
    message = _raises(lambda: read_curves(path, units={"deepness": "nm", "load": "mN"}),
                      "'deepness'")
    # the valid keys: the roles and the file's own column names
    assert "depth, load, time" in message and "['depth', 'load']" in message


# -- fits -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def elastic_curve():
    """A W curve made by the model: d = 30 nm, 40 nm deep."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        made = load_curve("W", bluntness_nm=30.0, depth_nm=np.linspace(1, 40, 60))
    return made.depth_nm, made.load_mN


def _curve(depth, load):
    return MeasuredCurve(np.asarray(depth, float), np.asarray(load, float))


def _fit(call):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = call()
    return result, [str(w.message) for w in caught]


@pytest.mark.parametrize("scale, flag, bound", [(1e-3, "d at bound", 0.01),
                                                (1e3, "d at bound", 1e7)])
def test_loads_in_the_wrong_unit_give_a_flagged_bound_never_a_silent_one(elastic_curve, scale,
                                                                         flag, bound):
    depth, load = elastic_curve
    fit, messages = _fit(lambda: fit_bluntness(_curve(depth, load * scale), "W"))
    assert fit.d_nm == pytest.approx(bound, rel=1e-6)
    assert flag in fit.flags
    assert any("check the units" in m for m in messages)


@pytest.mark.parametrize("make, kwargs, fragment", [
    (lambda h, p: (h, 0.1 * h), {}, "not faster than linearly"),
    (lambda h, p: (h, np.abs(np.random.default_rng(0).normal(0, 0.1, h.size))), {},
     "no elastic contact to fit"),
    (lambda h, p: (h, np.zeros_like(h)), {}, "no positive load (max 0 mN)"),
    (lambda h, p: (h, -p), {}, "no positive load"),
    (lambda h, p: (h, p), dict(d_guess_nm=0), "d_guess_nm must be positive and finite, got 0"),
    (lambda h, p: (h, p), dict(d_guess_nm=NAN), "d_guess_nm must be finite"),
    (lambda h, p: (h, p), dict(d_guess_nm="30"), "d_guess_nm must be a number, got '30'"),
    (lambda h, p: (h, p), dict(reduced_modulus_GPa=3e11, poisson=0.28), "looks like Pa"),
    (lambda h, p: (h, p), dict(model="x"), "unknown model 'x'"),
    (lambda h, p: (h, p), dict(surface_index=10**6), "surface_index 1000000 outside"),
    (lambda h, p: (h, p), dict(surface_depth_nm=NAN), "surface_depth_nm = nan"),
    (lambda h, p: (h, p), dict(max_load_mN=-1), "max_load_mN must be positive, got -1"),
    (lambda h, p: (h, p), dict(end_fraction_before_pop_in=2), "got 2"),
])
def test_fit_bluntness_refuses_curves_that_are_not_elastic_and_bad_options(
        elastic_curve, make, kwargs, fragment):
    depth, load = make(*elastic_curve)
    _raises(lambda: fit_bluntness(_curve(depth, load), "W", **kwargs), fragment)


@pytest.mark.parametrize("column", ["depth_nm", "load_mN"])
def test_a_nan_in_a_curve_is_refused_with_its_index(elastic_curve, column):
    depth, load = (np.array(a) for a in elastic_curve)
    (depth if column == "depth_nm" else load)[7] = NAN
    _raises(lambda: _curve(depth, load), f"{column} has a non-finite value at index 7")


def test_fit_bluntness_refuses_a_bad_drift_option(elastic_curve):
    _raises(lambda: fit_bluntness(_curve(*elastic_curve), "W", drift="sometimes"), "drift")


def test_fit_bluntness_refuses_depths_in_metres(elastic_curve):
    depth, load = elastic_curve
    _raises(lambda: fit_bluntness(_curve(depth * 1e-9, load), "W"), "looks like metres")


@pytest.mark.parametrize("guess, fragment", [(0.0, "modulus_guess_GPa"),
                                             (3e11, "looks like Pa"),
                                             (NAN, "modulus_guess_GPa")])
def test_fit_modulus_refuses_a_bad_initial_guess(elastic_curve, guess, fragment):
    _raises(lambda: fit_modulus(_curve(*elastic_curve), 30.0, "W", modulus_guess_GPa=guess),
            fragment)


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(max_h_over_d=0), "max_h_over_d"),
    (dict(max_h_over_d=-1), "max_h_over_d"),
    (dict(min_depth_nm="3"), "min_depth_nm"),
    (dict(p0_model="table"), "p0_model"),
])
def test_fit_bluntness_refuses_bad_limits_and_models(elastic_curve, kwargs, fragment):
    _raises(lambda: fit_bluntness(_curve(*elastic_curve), "W", **kwargs), fragment)


def test_fit_modulus_of_an_absurd_curve_is_flagged_at_its_bound(elastic_curve):
    depth, load = elastic_curve
    fit, messages = _fit(lambda: fit_modulus(_curve(depth, load * 1e6), 30.0, "W"))
    assert fit.reduced_modulus_GPa == pytest.approx(2000.0)
    assert "E* at bound" in fit.flags
    assert any("ended on its bound" in m for m in messages)


# -- Oliver-Pharr and calibration -------------------------------------------------------

E_STAR = 100.0  # GPa, reduced modulus of the synthetic cone curves (rigid indenter)


def _op_curve(depth, load, name):
    return MeasuredCurve(np.asarray(depth, float), np.asarray(load, float),
                         np.arange(len(depth), dtype=float), source=f"synthetic#{name}",
                         name=name,
                         info=InstrumentInfo(depth_relative_to_surface=True, frame_corrected=True))


def _cone(hmax, name, n=60):
    """Loading by the package's model (cone 70.3 deg, nu 0.18), unloading retracing it."""
    from nanoindent_ase.model import load_curve_from_modulus

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        made = load_curve_from_modulus(E_STAR, 0.18, bluntness_nm=None, depth_nm=hmax,
                                       tip=Cone(70.3), n_points=n)
    h = np.concatenate([[0.0], made.depth_nm, made.depth_nm[::-1][1:]])
    p = np.concatenate([[0.0], made.load_mN, made.load_mN[::-1][1:]])
    return _op_curve(h, p, name)


@pytest.fixture(scope="module")
def cone_curve():
    return _cone(200.0, "good")


OP = dict(poisson=0.18, gamma=1.0, tip=Cone(70.3))


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(tip="nonsense"), "unknown tip 'nonsense'"),
    (dict(frame_compliance_nm_per_mN="0.1"), "frame_compliance_nm_per_mN must be a number"),
    (dict(frame_compliance_nm_per_mN=NAN), "frame_compliance_nm_per_mN must be finite"),
    (dict(frame_compliance_nm_per_mN=float("inf")), "got inf"),
    (dict(gamma=True), "gamma must be 'refined', 'hbp' or a positive number, got True"),
    (dict(gamma=0.0), "gamma must be between 0.5 and 2"),
    (dict(beta="1.05"), "beta must be a number, got '1.05'"),
    (dict(beta=NAN), "beta must be finite"),
    (dict(epsilon=2.0), "epsilon must be between 0.5 and 1"),
    (dict(epsilon="pb"), "epsilon must be a number or 'auto'"),
    (dict(fit_range="0.2-0.9"), "fit_range must be two fractions"),
    (dict(fit_range=(NAN, 0.9)), "fit_range must satisfy"),
    (dict(creep_correction="yes"), "creep_correction must be True or False, got 'yes'"),
    (dict(csm="no"), "csm must be True or False, got 'no'"),
    (dict(drift="maybe"), "drift must be 'auto', True or False, got 'maybe'"),
    (dict(gamma_model="x"), "gamma_model must be a GammaModel"),
    (dict(calibration=5), "calibration must be a Calibration or the path of its JSON file"),
    (dict(area=[NAN]), "area coefficients must be finite"),
    (dict(area="24.5"), "area coefficients must be numbers"),
    (dict(area=[]), "not empty"),
    (dict(bluntness_nm=3e-8, gamma="refined", tip=None), "bluntness_nm = 3e-08 looks like metres"),
    (dict(indenter="foo"), "unknown indenter 'foo'"),
    (dict(poisson="0.18"), "poisson must be a number, got '0.18'"),
])
def test_oliver_pharr_refuses_bad_settings_before_the_work(cone_curve, kwargs, fragment):
    args = dict(OP)
    args.update(kwargs)
    _raises(lambda: oliver_pharr(cone_curve, **args), fragment)


@pytest.mark.parametrize("source, fragment", [
    (5, "source must be a path, a MeasuredCurve or a list of them, got int"),
    (None, "got NoneType"),
    ([], "source holds no test to analyse"),
])
def test_oliver_pharr_refuses_sources_that_are_not_sources(source, fragment):
    _raises(lambda: oliver_pharr(source, **OP), fragment)


def test_oliver_pharr_takes_a_tip_name_and_a_calibration_path(cone_curve, tmp_path):
    by_tip = oliver_pharr(cone_curve, **OP)
    by_name = oliver_pharr(cone_curve, **{**OP, "tip": "cone:70.3"})
    assert by_name.cycles[0].E_GPa == pytest.approx(by_tip.cycles[0].E_GPa, rel=1e-12)
    _raises(lambda: oliver_pharr(cone_curve, calibration=tmp_path / "none.json", **OP),
            "none.json", FileNotFoundError)


def test_a_batch_records_every_bad_test_and_file_and_goes_on(cone_curve, tmp_path):
    words = _write(tmp_path, "words.csv", "hello world\nfoo bar\n")
    loading = _op_curve(np.linspace(0, 100, 50), 0.001 * np.linspace(0, 100, 50) ** 2, "loading")
    h = np.concatenate([np.linspace(0, 100, 50), np.linspace(99, 60, 20)])
    rising = _op_curve(h, np.concatenate([0.001 * np.linspace(0, 100, 50) ** 2,
                                          np.linspace(10, 12, 20)]), "rising")
    short = _op_curve(np.concatenate([np.linspace(0, 100, 50), [99.0, 98.0, 97.0, 60.0]]),
                      np.concatenate([0.001 * np.linspace(0, 100, 50) ** 2,
                                      [9.5, 9.0, 8.5, 0.0]]), "short")
    result = oliver_pharr([loading, str(tmp_path / "missing.xls"), cone_curve, words, rising,
                           short], **OP)
    errors = [row.error for row in result.cycles]
    assert len(errors) == 6
    assert errors[0] == "no unloading in this test"
    assert errors[1].count("missing.xls") == 1 and "no such file" in errors[1]
    assert errors[2] is None and result.cycles[2].E_GPa > 0
    assert "words.csv" in errors[3] and "not a known format" in errors[3]
    assert errors[4] == "no unloading in this test"
    assert "unloading too short to fit" in errors[5]
    assert any("5 of 6 cycles could not be analysed" in w for w in result.warnings)


def test_a_non_monotonic_area_is_a_row_error_and_a_negative_compliance_is_warned(cone_curve):
    bad_area = oliver_pharr(cone_curve, area=[-24.5], **OP)
    assert "is not monotonic" in bad_area.cycles[0].error
    negative = oliver_pharr(cone_curve, frame_compliance_nm_per_mN=-0.5, **OP)
    assert negative.cycles[0].ok
    assert any("negative frame compliance -0.5 nm/mN applied" in w for w in negative.warnings)


@pytest.fixture(scope="module")
def references():
    return [_cone(h, f"ref {h:g}") for h in (100.0, 200.0, 300.0)]


CAL = dict(tip=Cone(70.3), gamma=1.0, n_terms=1, indenter=Indenter.rigid(), poisson=0.18,
           modulus_GPa=E_STAR * (1 - 0.18 ** 2))


@pytest.fixture(scope="module")
def calibration(references):
    return calibrate(references, **CAL)


def test_the_calibration_of_model_curves_is_the_ideal_cone(calibration):
    # Reference: no frame compliance, A = pi tan^2(70.3 deg) hc^2 = 24.5 hc^2.
    assert abs(calibration.frame_compliance_nm_per_mN) < 1e-6
    assert calibration.area_coefficients[0] == pytest.approx(
        ideal_area_function(Cone(70.3)).coefficients[0], rel=0.25)


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(modulus_GPa=7.2e10), "modulus_GPa = 7.2e+10 GPa is stiffer than any solid"),
    (dict(modulus_GPa="72"), "modulus_GPa must be a number, got '72'"),
    (dict(n_terms=2.5), "n_terms must be a whole number, got 2.5"),
    (dict(n_terms=0), "n_terms must be at least 1, got 0"),
    (dict(n_terms=50), "n_terms must be 1 to 8, got 50"),
    (dict(C0="24.5"), "C0 must be a number, got '24.5'"),
    (dict(compliance_method="magic"), "compliance_method must be 'stiffness' or 'iterative'"),
    (dict(allow_negative_compliance="no"), "allow_negative_compliance must be True or False"),
    (dict(use_csm="no"), "use_csm must be True or False"),
    (dict(min_depth_nm=-1), "min_depth_nm must be a positive length in nm, got -1"),
    (dict(min_depth_nm=1e-8), "min_depth_nm = 1e-08 looks like metres"),
    (dict(min_depth_nm=1e6), "min_depth_nm = 1e+06 leaves no point"),
    (dict(tip="nonsense"), "unknown tip 'nonsense'"),
])
def test_calibrate_refuses_bad_settings(references, kwargs, fragment):
    _raises(lambda: calibrate(references, **{**CAL, **kwargs}), fragment)


def test_calibrate_refuses_unusable_sources_with_the_reason(references, tmp_path):
    _raises(lambda: calibrate([], **CAL), "no unloading or CSM point could be used")
    _raises(lambda: calibrate([str(tmp_path / "missing.xls")], **CAL), "missing.xls")
    _raises(lambda: calibrate(references[:1], **CAL), "needs at least 3 points, got 1")
    _raises(lambda: calibrate([references[0]] * 3, **CAL),
            "the compliance fit needs tests at different peak loads")


@pytest.mark.parametrize("make, fragment, error", [
    (lambda d: d / "missing" / "c.json", "the folder", FileNotFoundError),
    (lambda d: d, "is a directory", IsADirectoryError),
    (lambda d: 5, "must be a file path, got 5", ValueError),
])
def test_outputs_to_bad_paths_fail_before_writing(calibration, cone_curve, tmp_path, make,
                                                  fragment, error):
    result = oliver_pharr(cone_curve, **OP)
    for write in (calibration.to_json, result.to_json, result.to_csv, result.profiles_to_csv):
        _raises(lambda write=write: write(make(tmp_path)), fragment, error)
    assert list(tmp_path.iterdir()) == []  # nothing written, not even a temporary file


def test_an_output_is_written_whole_or_not_at_all(cone_curve, tmp_path):
    result = oliver_pharr(cone_curve, **OP)
    path = tmp_path / "op.json"
    path.write_text("previous")
    broken = type(result)(result.cycles, result.warnings, result.profiles,
                          {"unserialisable": object()})
    with pytest.raises(TypeError):
        broken.to_json(path)
    assert path.read_text() == "previous"
    assert [p.name for p in tmp_path.iterdir()] == ["op.json"]
    result.to_json(path)
    assert json.loads(path.read_text())["cycles"][0]["test"] == "good"


@pytest.mark.parametrize("content, fragment", [
    (b"{not json", "not a calibration JSON file"),
    (b"", "not a calibration JSON file"),
    (bytes(range(128, 256)) * 3, "not a calibration JSON file"),
    (b"[1, 2, 3]", "a calibration must be a dict of its fields, got list"),
    (b"{}", "missing or bad field 'area_coefficients'"),
])
def test_a_bad_calibration_file_names_its_path(tmp_path, content, fragment):
    path = _write(tmp_path, "calib.json", content)
    message = _raises(lambda: Calibration.from_json(path), fragment)
    assert message.startswith(str(path))


@pytest.mark.parametrize("field, value, fragment", [
    ("frame_compliance_nm_per_mN", "garbage",
     "calibration field frame_compliance_nm_per_mN must be a number, got 'garbage'"),
    ("frame_compliance_nm_per_mN", None, "must be a number, got None"),
    ("beta", "garbage", "calibration field beta must be a number"),
    ("area_coefficients", "garbage", "calibration field area_coefficients must be a list"),
    ("depth_range_nm", [1.0], "depth_range_nm must be (low, high)"),
    ("area_coefficients", [24.5, -20000.0], "not monotonic"),
])
def test_a_hand_edited_calibration_is_refused_with_the_field(calibration, tmp_path, field,
                                                             value, fragment):
    data = calibration.to_dict()
    data[field] = value
    if field == "area_coefficients" and isinstance(value, list):
        data["area_covariance"] = [[0.0] * len(value) for _ in value]
        data["area_coefficient_errors"] = [0.0] * len(value)
    path = _write(tmp_path, "calib.json", json.dumps(data))
    message = _raises(lambda: Calibration.from_json(path), fragment)
    assert message.startswith(str(path))


def test_a_negative_compliance_from_a_calibration_is_warned_when_applied(calibration,
                                                                        cone_curve):
    data = calibration.to_dict()
    data["frame_compliance_nm_per_mN"] = -0.05
    result = oliver_pharr(cone_curve, calibration=Calibration.from_dict(data), **OP)
    assert any("negative frame compliance -0.05 nm/mN of the calibration applied" in w
               for w in result.warnings)


# -- screening --------------------------------------------------------------------------

SCREEN = dict(bluntness_nm=30.0, depth_nm=20.0, progress=False, workers=0)


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(tol=0), "tol must be a relative tolerance in (0, 1), got 0"),
    (dict(surface_normal=(0, 0, 0)), "surface_normal must be a non-zero 3-vector"),
    (dict(bluntness_nm=3e-8), "bluntness_nm = 3e-08 looks like metres"),
    (dict(depth_nm="20"), "depth_nm must be numbers of nm, got '20'"),
    (dict(workers=2.5), "workers must be a whole number, got 2.5"),
    (dict(n_points=1), "n_points must be at least 3, got 1"),
    (dict(method="x"), "unknown method 'x'"),
    (dict(final_depth_nm=50), "final_depth_nm must be in [0, hmax) = [0, 20) nm, got 50"),
    (dict(chunk_size=0), "chunk_size must be at least 1, got 0"),
    (dict(tip="nonsense"), "unknown tip 'nonsense'"),
    (dict(indenter=("x", 1e12, 0.07)), "indenter must be an Indenter, a preset name"),
])
def test_screen_checks_its_settings_before_the_work(tmp_path, kwargs, fragment):
    db = tmp_path / "screen.db"
    _raises(lambda: screen(["LiF"], **{**SCREEN, "db": db, **kwargs}), fragment)
    assert not db.exists()


@pytest.mark.parametrize("make, fragment, error", [
    (lambda d: d / "missing" / "a.db", "missing/a.db does not exist", FileNotFoundError),
    (lambda d: d, "is a folder", ValueError),
    (lambda d: _write(d, "random.db", bytes(range(256)) * 16), "is not an SQLite ase.db",
     ValueError),
    (lambda d: _write(d, "text.db", "hello"), "text.db is not an SQLite ase.db", ValueError),
])
def test_screen_refuses_bad_databases_naming_them(tmp_path, make, fragment, error):
    _raises(lambda: screen(["LiF"], **{**SCREEN, "db": make(tmp_path)}), fragment, error)


def test_screen_records_every_bad_item_and_goes_on(tmp_path):
    items = ["LiF", "Unobtainium", 3.14, NAN, None, np.eye(6) * 1e11]
    summary = screen(items, **{**SCREEN, "db": tmp_path / "screen.db"})
    assert summary.n_done == 1
    assert summary.n_failed == 5
    reasons = " | ".join(reason for _, reason in summary.failures)
    assert "unknown material 'Unobtainium'" in reasons
    assert "looks like Pa" in reasons
    again = screen(items, **{**SCREEN, "db": tmp_path / "screen.db"})
    assert again.n_done == 0 and again.n_skipped == 1


def test_written_files_get_the_users_permissions_not_private_ones(calibration, tmp_path):
    # A temporary file from mkstemp is 0600; the result must follow the umask like any file.
    old = os.umask(0o022)
    try:
        calibration.to_json(tmp_path / "calib.json")
    finally:
        os.umask(old)
    assert (tmp_path / "calib.json").stat().st_mode & 0o777 == 0o644
    assert Calibration.from_json(tmp_path / "calib.json").area_coefficients == \
        calibration.area_coefficients


@pytest.mark.parametrize("option, value, fragment", [
    ("--gamma", "sharp", "gamma must be 'refined', 'hbp' or a positive number"),
    ("--area", "1,2,x", "--area must be comma-separated numbers"),
    ("--fit-range", "0.9,0.2", "fit_range must satisfy"),
])
def test_op_cli_refuses_bad_options_before_creating_its_folder(tmp_path, capsys, option,
                                                               value, fragment):
    from nanoindent_ase.cli import main

    data = _write(tmp_path, "data.csv", "depth_nm,load_mN\n1,2\n2,3\n3,4\n")
    out = tmp_path / "out"
    assert main(["op", str(data), "--poisson", "0.18", option, value, "--out", str(out)]) == 2
    assert fragment in capsys.readouterr().err
    assert not out.exists()


def test_op_cli_refuses_a_bad_calibration_file_before_creating_its_folder(tmp_path, capsys):
    from nanoindent_ase.cli import main

    data = _write(tmp_path, "data.csv", "depth_nm,load_mN\n1,2\n2,3\n3,4\n")
    calib = _write(tmp_path, "calib.json", "{not json")
    out = tmp_path / "out"
    assert main(["op", str(data), "--poisson", "0.18", "--calibration", str(calib), "--out",
                 str(out)]) == 2
    assert f"{calib}: not a calibration JSON file" in capsys.readouterr().err
    assert not out.exists()


INSTRUMENTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "shared",
                           "data", "instruments")


@pytest.mark.skipif(not os.path.isdir(INSTRUMENTS), reason="shared instrument data not present")
@pytest.mark.parametrize("name, fragment", [
    ("hysitron/experiment_c.hld", "truncated"),
    ("agilent/FS_Calibration.xls", "not a readable .xls workbook"),
])
def test_a_truncated_instrument_file_is_one_row_naming_its_path_once(tmp_path, name, fragment):
    data = open(os.path.join(INSTRUMENTS, name), "rb").read()
    cut = _write(tmp_path, "cut_" + os.path.basename(name), data[: len(data) // 2])
    result = oliver_pharr([cut], poisson=0.18, gamma=1.0)
    (row,) = result.cycles
    assert row.error.startswith(f"{cut}: ")
    assert fragment in row.error
    assert row.error.count(cut.name) == 1
