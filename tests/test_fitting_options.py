"""CurveOptions: the shared preparation and window options of the fits, checked once."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from one_line_errors import raises_one_line

from nanoindent_ase.fitting import CurveOptions
from nanoindent_ase.fitting.options import check_tangential, resolve_curve_options

#: The field names are a contract: issue 12 names several of them as keywords of the fits.
FIELDS = ("drift", "surface_method", "surface_depth_nm", "surface_index", "min_depth_nm",
          "max_depth_nm", "max_load_mN", "start_depth_nm", "end_fraction_before_pop_in",
          "pop_in_noise_factor", "pop_in_min_jump_nm", "max_h_over_d", "elastic_limit",
          "hertz_tolerance")


def test_defaults_are_those_of_the_fits_before_the_object():
    options = CurveOptions()
    assert CurveOptions.field_names() == FIELDS
    assert options.to_dict() == {
        "drift": "auto", "surface_method": "auto", "surface_depth_nm": None,
        "surface_index": None, "min_depth_nm": None, "max_depth_nm": None,
        "max_load_mN": None, "start_depth_nm": None, "end_fraction_before_pop_in": 0.95,
        "pop_in_noise_factor": 10.0, "pop_in_min_jump_nm": 1.0, "max_h_over_d": None,
        "elastic_limit": None, "hertz_tolerance": 0.02}


def test_elastic_limit_follows_the_tip_unless_given():
    from nanoindent_ase.tips import BluntedBerkovich, Paraboloid, Sphere

    options = CurveOptions()
    assert options.elastic_limit_for(Sphere(radius_nm=5323)) == "hertz"
    assert options.elastic_limit_for(Paraboloid()) == "hertz"
    assert options.elastic_limit_for(BluntedBerkovich()) == "pop-in"
    assert options.elastic_limit_for(None) == "pop-in"
    forced = CurveOptions(elastic_limit="pop-in")
    assert forced.elastic_limit_for(Sphere(radius_nm=5323)) == "pop-in"
    assert forced.preparation_keywords(Sphere(radius_nm=5323))["elastic_limit"] == "pop-in"
    with pytest.raises(ValueError, match="elastic_limit must be None, 'pop-in' or 'hertz', "
                                         "got 'yield'"):
        CurveOptions(elastic_limit="yield")
    with pytest.raises(ValueError, match="hertz_tolerance must be in"):
        CurveOptions(hertz_tolerance=2.0)


def test_round_trip_through_json_and_plain_types():
    options = CurveOptions(drift=np.bool_(False), surface_index=np.int64(40),
                           max_load_mN=np.float32(0.5), start_depth_nm=2, max_h_over_d=6)
    data = json.loads(json.dumps(options.to_dict()))
    back = CurveOptions.from_dict(data)
    assert back == options and hash(back) == hash(options)
    assert back.drift is False and type(back.surface_index) is int
    assert type(back.max_load_mN) is float and back.start_depth_nm == 2.0
    with pytest.raises(AttributeError):
        options.drift = True  # frozen


def test_replace_checks_its_values_and_names():
    options = CurveOptions(max_load_mN=0.5)
    moved = options.replace(surface_depth_nm=12.0)
    assert moved.surface_depth_nm == 12.0 and moved.max_load_mN == 0.5
    assert options.surface_depth_nm is None
    raises_one_line(lambda: options.replace(max_load_mN=0), "max_load_mN must be positive, got 0")
    raises_one_line(lambda: options.replace(max_lod_mN=1), "max_lod_mN", TypeError)


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(drift="sometimes"), "drift must be 'auto', True or False, got 'sometimes'"),
    (dict(drift="on"), "drift must be 'auto', True or False, got 'on'"),
    (dict(surface_method="guess"), "unknown surface_method 'guess'"),
    (dict(surface_depth_nm=float("nan")), "surface_depth_nm = nan"),
    (dict(surface_depth_nm="12"), "surface_depth_nm must be a number, got '12'"),
    (dict(surface_index=-1), "surface_index must be at least 0, got -1"),
    (dict(surface_index=2.5), "surface_index must be a whole number, got 2.5"),
    (dict(surface_depth_nm=3.0, surface_index=4), "not both"),
    (dict(min_depth_nm=-1.0), "min_depth_nm must be a positive length in nm, got -1.0"),
    (dict(max_depth_nm=2e-8), "max_depth_nm = 2e-08 looks like metres"),
    (dict(start_depth_nm=True), "start_depth_nm must be a number, got True"),
    (dict(max_load_mN=-1), "max_load_mN must be positive, got -1 (a load in mN)"),
    (dict(end_fraction_before_pop_in=2), "end_fraction_before_pop_in must be in (0, 1], got 2"),
    (dict(end_fraction_before_pop_in=0), "end_fraction_before_pop_in must be in (0, 1], got 0"),
    (dict(pop_in_noise_factor=0), "pop_in_noise_factor must be positive, got 0"),
    (dict(pop_in_min_jump_nm=-0.5), "pop_in_min_jump_nm must be a positive length"),
    (dict(max_h_over_d=0), "max_h_over_d must be positive, got 0"),
])
def test_bad_values_are_refused_on_construction_naming_them(kwargs, fragment):
    raises_one_line(lambda: CurveOptions(**kwargs), fragment)


def test_from_dict_refuses_an_unknown_field():
    raises_one_line(lambda: CurveOptions.from_dict({"drift": False, "window": 3}),
                    "unexpected keyword argument(s) window", TypeError)


def test_resolve_merges_overrides_and_lists_the_valid_names_on_a_typo():
    base = CurveOptions(drift=False)
    assert resolve_curve_options(None, {}, "f") == CurveOptions()
    assert resolve_curve_options(base, {}, "f") is base
    merged = resolve_curve_options(base, {"max_load_mN": 0.5}, "f")
    assert merged == CurveOptions(drift=False, max_load_mN=0.5)
    with pytest.raises(TypeError) as info:
        resolve_curve_options(base, {"max_load": 0.5, "drfit": True}, "fit_thing", ("tip",))
    message = str(info.value)
    assert message.startswith("fit_thing() got unexpected keyword argument(s) drfit, max_load;")
    assert "\n" not in message and all(name in message for name in FIELDS + ("tip",))
    raises_one_line(lambda: resolve_curve_options({"drift": False}, {}, "f"),
                    "options must be a CurveOptions", TypeError)


def test_tangential_and_the_deprecated_model_label():
    assert check_tangential(True) is True and check_tangential(np.bool_(False)) is False
    raises_one_line(lambda: check_tangential("td"), "tangential must be True or False")
    with pytest.warns(DeprecationWarning, match=r"f\(model='no-td'\) is deprecated"):
        assert check_tangential(True, "no-td", "f") is False
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        assert check_tangential(True, "TD") is True
        raises_one_line(lambda: check_tangential(True, "x"), "unknown model 'x'")
        raises_one_line(lambda: check_tangential(False, "td"), "contradicts tangential=False")


def test_the_fits_check_their_curve_options_once_through_curve_options():
    # check_fit_options had its own drift, depth, load and max_h_over_d checks that no
    # caller used (CurveOptions makes them): it keeps only the fits' own arguments.
    import inspect

    from nanoindent_ase.fitting import fit_bluntness, fit_modulus
    from nanoindent_ase.fitting.prepare import check_fit_options

    assert list(inspect.signature(check_fit_options).parameters) == [
        "curve", "p0_model", "modulus_guess_GPa"]
    depth = np.linspace(0.0, 40.0, 100)
    arrays = (depth, 1e-3 * depth ** 1.5)
    for kwargs, fragment in [
            (dict(drift="on"), "drift must be 'auto', True or False, got 'on'"),
            (dict(max_h_over_d=-2), "max_h_over_d must be positive, got -2"),
            (dict(start_depth_nm=-1.0), "start_depth_nm must be a positive length in nm"),
            (dict(max_load_mN=0), "max_load_mN must be positive, got 0 (a load in mN)")]:
        raises_one_line(lambda kw=kwargs: fit_bluntness(
            arrays, reduced_modulus_GPa=100.0, poisson=0.3, **kw), fragment)
        raises_one_line(lambda kw=kwargs: fit_modulus(
            arrays, 100.0, tip="paraboloid", poisson=0.3, **kw), fragment)
    raises_one_line(lambda: fit_modulus(arrays, 100.0, tip="paraboloid", poisson=0.3,
                                        modulus_guess_GPa=2e11), "modulus_guess_GPa")
