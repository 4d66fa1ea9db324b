"""The APIs added this session under hostile input: option objects, screening settings, the
FFT backend, the new CLI flags and ``read_curves(units=...)``.

The rule (the brief): a bad value gets one clear line naming the value or the path
(ValueError/TypeError/OSError; the CLI one line on stderr and exit 2), never a traceback
from deep inside numpy/scipy/sqlite, never a silently wrong number. Findings in modules
owned by others are ``xfail(strict=True)`` so they fail the moment they are fixed.
"""

from __future__ import annotations

import math
import sys
import warnings

import numpy as np
import pytest
from one_line_errors import cli_fails_in_one_line, raises_one_line

from nanoindent_ase import BluntedBerkovich, CurveOptions, load_curve, solve
from nanoindent_ase.fitting import fit_bluntness, fit_modulus
from nanoindent_ase.fitting.batch import fit_batch
from nanoindent_ase.io import MeasuredCurve, read_curves
from nanoindent_ase.model import ContactProblem
from nanoindent_ase.oliverpharr.options import OliverPharrOptions
from nanoindent_ase.screening import ScreenSettings, make_settings, screen

NAN = float("nan")
INF = math.inf
_raises = raises_one_line


# -- CurveOptions -----------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, fragment", [
    (dict(drift="on"), "drift must be 'auto', True or False, got 'on'"),
    (dict(drift=1), "got 1"),
    (dict(drift=None), "got None"),
    (dict(surface_method="AUTO"), "unknown surface_method 'AUTO'"),
    (dict(surface_method=None), "unknown surface_method None"),
    (dict(surface_depth_nm=NAN), "surface_depth_nm = nan"),
    (dict(surface_depth_nm=INF), "surface_depth_nm = inf"),
    (dict(surface_depth_nm="3"), "surface_depth_nm must be a number, got '3'"),
    (dict(surface_depth_nm=True), "surface_depth_nm must be a number, got True"),
    (dict(surface_depth_nm=np.array([1.0, 2.0])), "surface_depth_nm must be a number"),
    (dict(surface_depth_nm=5.0, surface_index=3), "not both"),
    (dict(surface_index=-1), "surface_index must be at least 0, got -1"),
    (dict(surface_index=2.5), "surface_index must be a whole number, got 2.5"),
    (dict(surface_index="3"), "got '3'"),
    (dict(surface_index=True), "got True"),
    (dict(surface_index=NAN), "surface_index must be a whole number"),
    (dict(min_depth_nm=NAN), "min_depth_nm must be finite, got nan"),
    (dict(min_depth_nm=-1), "min_depth_nm must be a positive length in nm, got -1"),
    (dict(max_depth_nm=INF), "max_depth_nm must be finite, got inf"),
    (dict(max_depth_nm=1e-6), "max_depth_nm = 1e-06 looks like metres"),
    (dict(min_depth_nm=30, max_depth_nm=5), "min_depth_nm = 30 must be below max_depth_nm = 5"),
    (dict(min_depth_nm=5, max_depth_nm=5), "must be below max_depth_nm = 5"),
    (dict(max_load_mN=0), "max_load_mN must be positive, got 0"),
    (dict(max_load_mN=-1), "got -1"),
    (dict(max_load_mN=NAN), "max_load_mN must be finite"),
    (dict(max_load_mN=INF), "max_load_mN must be finite"),
    (dict(max_load_mN="1"), "max_load_mN must be a number, got '1'"),
    (dict(start_depth_nm=-1), "start_depth_nm must be a positive length in nm"),
    (dict(end_fraction_before_pop_in=0), "end_fraction_before_pop_in must be in (0, 1], got 0"),
    (dict(end_fraction_before_pop_in=1.5), "got 1.5"),
    (dict(end_fraction_before_pop_in=None), "end_fraction_before_pop_in must be a number"),
    (dict(pop_in_noise_factor=0), "pop_in_noise_factor must be positive, got 0"),
    (dict(pop_in_noise_factor=INF), "pop_in_noise_factor must be finite"),
    (dict(pop_in_min_jump_nm=-1), "pop_in_min_jump_nm must be a positive length"),
    (dict(pop_in_min_jump_nm=None), "pop_in_min_jump_nm is required"),
    (dict(max_h_over_d=0), "max_h_over_d must be positive, got 0"),
    (dict(max_h_over_d=NAN), "max_h_over_d must be finite"),
    (dict(elastic_limit="Hertz"), "elastic_limit must be None, 'pop-in' or 'hertz', got 'Hertz'"),
    (dict(elastic_limit="auto"), "got 'auto'"),  # the CLI's word, not the API's
    (dict(elastic_limit=5), "got 5"),
    (dict(hertz_tolerance=0), "hertz_tolerance must be in (0, 0.5)"),
    (dict(hertz_tolerance=0.5), "got 0.5"),
    (dict(hertz_tolerance=NAN), "hertz_tolerance must be finite"),
    (dict(hertz_tolerance="0.1"), "hertz_tolerance must be a number, got '0.1'"),
])
def test_curve_options_refuse_bad_fields(kwargs, fragment):
    _raises(lambda: CurveOptions(**kwargs), fragment)
    # replace and from_dict check the same way as the constructor
    _raises(lambda: CurveOptions().replace(**kwargs), fragment)
    _raises(lambda: CurveOptions.from_dict(kwargs), fragment)


def test_curve_options_take_numpy_scalars_as_plain_numbers():
    options = CurveOptions(max_load_mN=np.float32(0.5), surface_index=np.int64(3),
                           drift=np.bool_(False), hertz_tolerance=np.float64(0.1))
    assert options.max_load_mN == 0.5 and type(options.max_load_mN) is float
    assert options.surface_index == 3 and type(options.surface_index) is int
    assert options.drift is False
    assert CurveOptions.from_dict(options.to_dict()) == options


@pytest.mark.parametrize("data, fragment, error", [
    (None, "needs a dict of its fields, got NoneType", ValueError),
    ([("drift", True)], "got list", ValueError),
    ("drift", "got str", ValueError),
    ({"dirft": True}, "unexpected keyword argument(s) dirft; valid names: drift", TypeError),
    ({1: 2}, "unexpected keyword argument(s) 1; valid names", TypeError),
    ({None: 2, "drift": True}, "argument(s) None", TypeError),
])
def test_curve_options_from_dict_refuses_what_is_not_its_fields(data, fragment, error):
    _raises(lambda: CurveOptions.from_dict(data), fragment, error)


def test_curve_options_replace_names_a_misspelt_field():
    _raises(lambda: CurveOptions().replace(max_load=1.0),
            "CurveOptions.replace() got unexpected keyword argument(s) max_load", TypeError)


@pytest.fixture(scope="module")
def elastic_curve():
    """A W curve made by the model: d = 30 nm, 40 nm deep."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        made = load_curve("W", bluntness_nm=30.0, depth_nm=np.linspace(1, 40, 60))
    return MeasuredCurve(made.depth_nm, made.load_mN)


@pytest.mark.parametrize("fit", ["fit_bluntness", "fit_modulus"])
@pytest.mark.parametrize("kwargs, fragment, error", [
    (dict(max_load=1.0), "got unexpected keyword argument(s) max_load", TypeError),
    (dict(options={"drift": False}), "options must be a CurveOptions, got {'drift': False}",
     TypeError),
    (dict(options=CurveOptions(drift=False), drift="x"), "drift must be 'auto'", ValueError),
    (dict(min_depth_nm=30.0, max_depth_nm=5.0), "must be below max_depth_nm", ValueError),
    (dict(elastic_limit="yield"), "elastic_limit must be None", ValueError),
])
def test_the_fits_refuse_bad_overrides(elastic_curve, fit, kwargs, fragment, error):
    def call():
        if fit == "fit_bluntness":
            return fit_bluntness(elastic_curve, "W", **kwargs)
        return fit_modulus(elastic_curve, 30.0, "W", **kwargs)
    message = _raises(call, fragment, error)
    assert fit in message or error is ValueError


def test_fit_batch_refuses_a_bad_override_before_reading_any_file(tmp_path):
    missing = str(tmp_path / "never_read.csv")
    _raises(lambda: fit_batch([missing], material="W", progress=False, max_load=1.0),
            "fit_batch() got unexpected keyword argument(s) max_load", TypeError)
    _raises(lambda: fit_batch([missing], material="W", progress=False, hertz_tolerance=2),
            "hertz_tolerance must be in (0, 0.5)")


def test_fit_modulus_refuses_a_bluntness_that_contradicts_the_sphere(elastic_curve):
    _raises(lambda: fit_modulus(elastic_curve, 30.0, "W", tip="sphere:500"),
            "contradicts tip sphere:500")


# -- OliverPharrOptions -----------------------------------------------------------------

@pytest.mark.parametrize("kwargs, fragment", [
    (dict(gamma="x"), "gamma must be 'refined', 'hbp' or a positive number, got 'x'"),
    (dict(gamma=NAN), "gamma must be between 0.5 and 2"),
    (dict(gamma=None), "got None"),
    (dict(bluntness_nm=NAN), "bluntness_nm must be finite, got nan"),
    (dict(bluntness_nm="30"), "bluntness_nm must be a number, got '30'"),
    (dict(tip=5), "tip must be a Tip"),
    (dict(tip="cone"), "tip 'cone' needs a half-angle"),
    (dict(tip="sphere:500", bluntness_nm=30.0),
     "bluntness_nm=30.0 contradicts tip sphere:500, which carries its own length 500 nm"),
    (dict(indenter="unobtainium"), "unknown indenter 'unobtainium'"),
    (dict(indenter={"name": "x", "E_GPa": NAN, "poisson": 0.07}), "E_GPa"),
    (dict(beta=INF), "beta must be finite"),
    (dict(epsilon=None), "epsilon must be a number, got None"),
    (dict(epsilon=0.4), "epsilon must be between 0.5 and 1"),
    (dict(fit_range=(0.9, 0.2)), "fit_range must satisfy 0 <= low < high <= 1"),
    (dict(fit_range=(0.2, 0.9, 1.0)), "fit_range must be two fractions of Pmax"),
    (dict(fit_range=None), "fit_range must be two fractions of Pmax, got None"),
    (dict(fit_range=("0.2", "0.9")), "fit_range must be a number, got '0.2'"),
    (dict(fit_range=(False, True)), "fit_range must be a number, got False"),
    (dict(drift="on"), "drift must be 'auto', True or False, got 'on'"),
])
def test_oliver_pharr_options_refuse_bad_fields(kwargs, fragment):
    _raises(lambda: OliverPharrOptions(**kwargs), fragment)
    _raises(lambda: OliverPharrOptions.from_dict(kwargs), fragment)


def test_oliver_pharr_options_keep_a_consistent_radius_and_round_trip():
    options = OliverPharrOptions(tip="sphere:500", bluntness_nm=500.0,
                                 fit_range=np.array([0.2, 0.9]))
    assert options.fit_range == (0.2, 0.9)
    assert OliverPharrOptions.from_dict(options.to_dict()) == options
    _raises(lambda: OliverPharrOptions.from_dict({"gama": 1.0}),
            "OliverPharrOptions.from_dict() got unexpected keyword argument(s) gama", TypeError)


@pytest.mark.parametrize("function", ["oliver_pharr", "calibrate"])
def test_oliver_pharr_and_calibrate_refuse_a_dict_for_options_and_a_misspelt_name(function):
    import nanoindent_ase as package

    call = getattr(package, function)
    extra = dict(modulus_GPa=72.0) if function == "calibrate" else {}
    _raises(lambda: call([], poisson=0.18, options={"gamma": 1.0}, **extra),
            f"{function}() options must be an OliverPharrOptions", TypeError)
    _raises(lambda: call([], poisson=0.18, gama=1.0, **extra),
            f"{function}() got unexpected keyword argument(s) gama", TypeError)


# -- screening settings -----------------------------------------------------------------

BASE = dict(bluntness_nm=30.0, depth_nm=[10.0, 20.0])


@pytest.mark.parametrize("kwargs, fragment, error", [
    (dict(final_depth_nm=-1), "final_depth_nm must be in [0, hmax) = [0, 20) nm, got -1",
     ValueError),
    (dict(final_depth_nm=20), "got 20", ValueError),
    (dict(final_depth_nm=NAN), "final_depth_nm must be finite", ValueError),
    (dict(final_depth_nm="5"), "final_depth_nm must be a number, got '5'", ValueError),
    (dict(hf_nm=-1), "hf_nm must be in [0, hmax)", ValueError),
    (dict(hf_nm=5, final_depth_nm=0), "got final_depth_nm=0 and its old name hf_nm=5",
     TypeError),
    (dict(tol=0), "tol must be a relative tolerance in (0, 1), got 0", ValueError),
    (dict(tol="1e-3"), "tol must be a number, got '1e-3'", ValueError),
    (dict(n_points=2), "n_points must be at least 3, got 2", ValueError),
    (dict(n_points=2.5), "n_points must be a whole number, got 2.5", ValueError),
    (dict(n_points=True), "got True", ValueError),
    (dict(n_points=10 ** 9), "n_points must be at most 10000000", ValueError),
    (dict(surface_normal=(0, 0, 0)), "surface_normal must be a non-zero 3-vector", ValueError),
    (dict(surface_normal="001"), "got '001'", ValueError),
    (dict(surface_normal=(NAN, 0, 1)), "surface_normal must be a non-zero 3-vector",
     ValueError),
    (dict(tip="nonsense"), "unknown tip 'nonsense'", ValueError),
    (dict(tip=5), "tip must be a Tip or a tip name, got 5", ValueError),
    (dict(tip="sphere:500"), "bluntness_nm=30.0 contradicts tip sphere:500", ValueError),
    (dict(depth_nm=[10, -1]), "depth_nm must be positive lengths in nm, got min -1.0",
     ValueError),
])
def test_make_settings_refuses_bad_values(kwargs, fragment, error):
    _raises(lambda: make_settings(**{**BASE, **kwargs}), fragment, error)


def test_a_sphere_screen_takes_the_tip_radius_as_its_length():
    # before: bluntness_nm=30 with sphere:500 was kept, and the rows' depth validity and
    # the eq.-8 formula used h/30 while the load used h/500
    from_tip = make_settings(tip="sphere:500", bluntness_nm=None, depth_nm=[10.0, 20.0])
    given = make_settings(tip="sphere:500", bluntness_nm=500.0, depth_nm=[10.0, 20.0])
    assert from_tip.bluntness_nm == 500.0
    assert from_tip.fingerprint() == given.fingerprint()


@pytest.mark.parametrize("overrides, fragment, error", [
    (dict(final_depth_nm=-1), "final_depth_nm must be in [0, hmax)", ValueError),
    (dict(hf_nm=5, final_depth_nm=1), "and its old name hf_nm=5", TypeError),
    (dict(tol=0), "tol must be a relative tolerance", ValueError),
    (dict(n_points=1), "n_points must be at least 3", ValueError),
    (dict(surface_normal=(0, 0, 0)), "non-zero 3-vector", ValueError),
    (dict(tip="x"), "unknown tip 'x'", ValueError),
    (dict(nope=1), "screen() got unexpected keyword argument(s) nope", TypeError),
])
def test_screen_refuses_bad_overrides_before_opening_the_database(tmp_path, overrides,
                                                                  fragment, error):
    db = tmp_path / "never.db"
    _raises(lambda: screen(["W"], make_settings(**BASE), db=str(db), **overrides), fragment,
            error)
    assert not db.exists()


@pytest.mark.parametrize("data, fragment", [
    ({"v": 2}, "screening settings of schema version 2 lack d, h, curve"),
    ({"v": 3}, "screening settings of schema version 3; this version reads 2"),
    ([1], "screening settings must be a dict, got list"),
])
def test_screen_settings_from_dict_refuses_broken_metadata(data, fragment):
    _raises(lambda: ScreenSettings.from_dict(data), fragment)


def test_screen_settings_from_dict_names_a_key_that_is_not_a_string():
    _raises(lambda: ScreenSettings.from_dict({1: 2}),
            "ScreenSettings.from_dict() got unexpected keyword argument(s) 1", TypeError)


# -- FFT backend ------------------------------------------------------------------------

@pytest.mark.parametrize("backend", ["NUMPY", " numpy", "fftw", "", None, 5, ["numpy"]])
def test_a_bad_fft_backend_is_named(backend):
    fragment = f"fft_backend must be one of ('numpy', 'pyfftw', 'pyfftw-measure'), got {backend!r}"
    _raises(lambda: solve(BluntedBerkovich(), 1.0, 0.3, grid=8, fft_backend=backend), fragment)
    _raises(lambda: ContactProblem(BluntedBerkovich(), 1.0, 0.2, fft_backend=backend), fragment)


@pytest.mark.parametrize("backend", ["pyfftw", "pyfftw-measure"])
def test_pyfftw_missing_names_the_extra_to_install(monkeypatch, backend):
    monkeypatch.setitem(sys.modules, "pyfftw", None)  # import pyfftw raises ImportError
    fragment = f"fft_backend={backend!r} needs pyFFTW: pip install 'nanoindent-ase[fftw]'"
    _raises(lambda: solve(BluntedBerkovich(), 1.0, 0.3, grid=8, fft_backend=backend), fragment)
    _raises(lambda: ContactProblem.create(BluntedBerkovich(), 1.0, 0.3, fft_backend=backend),
            fragment)


@pytest.mark.parametrize("args, kwargs, fragment", [
    ((BluntedBerkovich(), 1.0, NAN), {}, "eps"),
    ((BluntedBerkovich(), -1.0, 0.2), {}, "h_over_d"),
    ((BluntedBerkovich(), 1.0, 0.2), dict(operator="magic"), "magic"),
])
def test_contact_problem_checks_every_field(args, kwargs, fragment):
    _raises(lambda: ContactProblem(*args, **kwargs), fragment)


# -- CLI --------------------------------------------------------------------------------

_fails = cli_fails_in_one_line


@pytest.fixture
def curve_file(tmp_path):
    path = tmp_path / "c.csv"
    path.write_text("depth_nm,load_mN\n" + "".join(f"{h},{0.004 * h ** 1.5:.6f}\n"
                                                   for h in range(1, 30)))
    return path


@pytest.mark.parametrize("extra, fragments", [
    (["--elastic-limit", "x"], ["--elastic-limit", "invalid choice: 'x'"]),
    (["--elastic-limit", "Hertz"], ["invalid choice: 'Hertz'"]),
    (["--hertz-tolerance", "0.7"], ["unrecognized arguments: --hertz-tolerance"]),
    (["--max-load-mN", "nan"], ["max_load_mN must be finite, got nan"]),
    (["--pop-in-threshold", "-1"], ["pop_in_noise_factor must be positive, got -1.0"]),
    (["--surface-index", "-3"], ["surface_index must be at least 0, got -3"]),
    (["--surface-depth-nm", "inf"], ["surface_depth_nm = inf"]),
    (["--surface-depth-nm", "5", "--surface-index", "2"], ["not both"]),
])
def test_fit_cli_refuses_bad_window_options(capsys, curve_file, extra, fragments):
    _fails(capsys, ["fit", curve_file, "--material", "W", *extra], *fragments)


@pytest.fixture
def names_file(tmp_path):
    path = tmp_path / "names.txt"
    path.write_text("W\n")
    return path


@pytest.mark.parametrize("extra, fragments", [
    (["--final-depth-nm", "-1"], ["--final-depth-nm must be at least 0, got -1"]),
    (["--final-depth-nm", "nan"], ["--final-depth-nm must be a number, got 'nan'"]),
    (["--final-depth-nm", "50"], ["final_depth_nm must be in [0, hmax) = [0, 50) nm"]),
    (["--hf-nm", "5", "--final-depth-nm", "5"], ["--final-depth-nm and --hf-nm"]),
    (["--hf-nm", "-5"], ["--hf-nm must be at least 0"]),
    (["--tip", "sphere:500", "--bluntness-nm", "30"], ["contradicts tip sphere:500"]),
])
def test_screen_cli_refuses_bad_depths_before_any_database(capsys, tmp_path, names_file,
                                                            extra, fragments):
    db = tmp_path / "never.db"
    _fails(capsys, ["screen", names_file, "--db", db, *extra], *fragments)
    assert not db.exists()


def test_screen_cli_takes_a_sphere_radius_without_bluntness(monkeypatch, capsys, tmp_path,
                                                           names_file):
    import nanoindent_ase.screening as screening

    seen = {}

    def stop(items, settings, **kwargs):
        seen["settings"] = settings
        raise ValueError("stopped before the work")

    monkeypatch.setattr(screening, "screen", stop)
    _fails(capsys, ["screen", names_file, "--db", tmp_path / "s.db", "--tip", "sphere:500"],
           "stopped before the work")
    assert seen["settings"].bluntness_nm == 500.0
    _fails(capsys, ["screen", names_file, "--db", tmp_path / "s.db"], "stopped")
    assert seen["settings"].bluntness_nm == 100.0  # the default d of tips without a radius


def test_reproduce_refuses_an_out_folder_under_a_file(capsys, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    _fails(capsys, ["reproduce", "--no-figures", "--out", blocker / "sub"], str(blocker),
           "is a file, not a folder")
    _fails(capsys, ["reproduce", "--no-figures", "--out", blocker], "exists and is not a folder")


# -- read_curves(units=...) -------------------------------------------------------------

@pytest.fixture
def bare_csv(tmp_path):
    path = tmp_path / "bare.csv"
    path.write_text("Displacement,Force\n1,2\n2,3\n3,4\n")
    return path


@pytest.mark.parametrize("units, fragment", [
    ("nm", "units must be a mapping like {'depth': 'nm', 'load': 'mN'}, got 'nm'"),
    (["nm"], "got ['nm']"),
    ({5: "nm"}, "units: keys must be column roles or names, got 5"),
    ({None: "nm"}, "got None"),
    ({"depth": None, "load": "mN"}, "units['depth'] must be a unit name such as 'nm', got None"),
    ({"depth": b"nm", "load": "mN"}, "got b'nm'"),
    ({"depth": "furlong", "load": "mN"}, "unit 'furlong', which is not a depth unit"),
    ({"depth": "mN", "load": "nm"}, "unit 'mN', which is not a depth unit"),
    ({"depth": "nm"}, "column 'Force' (line 1 field 2) has no unit"),
])
def test_read_curves_refuses_odd_units(bare_csv, units, fragment):
    _raises(lambda: read_curves(bare_csv, units=units), fragment)


def test_read_curves_takes_units_by_role_and_by_column_name(bare_csv):
    by_role = read_curves(bare_csv, units={"depth": "um", "load": "uN"})[0]
    by_name = read_curves(bare_csv, units={"Displacement": "um", "Force": "uN"})[0]
    np.testing.assert_allclose(by_role.depth_nm, [1000.0, 2000.0, 3000.0])
    np.testing.assert_allclose(by_role.load_mN, [0.002, 0.003, 0.004])
    np.testing.assert_allclose(by_name.depth_nm, by_role.depth_nm)


def test_read_curves_matches_a_units_key_like_a_header(bare_csv):
    """Keys are matched as headers are (case, spaces and punctuation aside): 'depth ' is
    the depth role, as 'Depth' or 'DEPTH' would be."""
    (curve,) = read_curves(bare_csv, units={"depth ": "um", "load": "mN"})
    assert curve.depth_nm[0] == pytest.approx(1000.0)


def test_load_curve_refuses_a_bluntness_that_contradicts_the_sphere():
    from nanoindent_ase import load_curve

    _raises(lambda: load_curve("W", bluntness_nm=30.0, depth_nm=10.0, tip="sphere:500"),
            "bluntness_nm=30.0 contradicts tip sphere:500")
    same = load_curve("W", bluntness_nm=500.0, depth_nm=10.0, tip="sphere:500", n_points=3)
    own = load_curve("W", bluntness_nm=None, depth_nm=10.0, tip="sphere:500", n_points=3)
    assert np.array_equal(same.load_mN, own.load_mN)
