"""The shared argument checks: each refuses with a message naming the parameter and value."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from nanoindent_ase import validation as v


@pytest.mark.parametrize("value", ["0.3", None, True, np.bool_(False), [0.3], object()])
def test_as_float_refuses_non_numbers_by_name(value):
    with pytest.raises(ValueError, match="poisson must be a number"):
        v.as_float(value, "poisson")


def test_as_float_accepts_numpy_scalars_and_0d_arrays():
    assert v.as_float(np.float32(0.25), "x") == 0.25
    assert v.as_float(np.array(3), "x") == 3.0
    with pytest.raises(ValueError, match="x must be finite"):
        v.as_float(math.nan, "x")


@pytest.mark.parametrize("value, ok", [(2, True), (2.0, True), (np.int64(7), True), (2.5, False),
                                       ("2", False), (True, False)])
def test_as_int(value, ok):
    if ok:
        assert v.as_int(value, "n") == int(value)
    else:
        with pytest.raises(ValueError, match="n must be a whole number"):
            v.as_int(value, "n")


@given(st.floats(min_value=-0.999, max_value=0.5))
def test_poisson_in_range_is_returned(nu):
    assert v.check_poisson(nu) == nu


@pytest.mark.parametrize("nu", [-1.0, 0.51, 1.2, math.inf])
def test_poisson_out_of_range_names_value(nu):
    with pytest.raises(ValueError, match="poisson"):
        v.check_poisson(nu)


def test_incompressible_excluded_on_request():
    assert v.check_poisson(0.5) == 0.5
    with pytest.raises(ValueError, match=r"\(-1, 0.5\)"):
        v.check_poisson(0.5, allow_half=False)


@pytest.mark.parametrize("metres", [30e-9, 5e-7, 1e-4])
def test_lengths_in_metres_are_caught(metres):
    with pytest.raises(ValueError, match="looks like metres"):
        v.check_length_nm(metres, "depth_nm")
    with pytest.raises(ValueError, match="looks like metres"):
        v.check_lengths_nm([metres / 2, metres], "depth_nm")


def test_lengths_positive_and_finite():
    assert v.check_length_nm(None, "d", allow_none=True) is None
    assert v.check_length_nm(0, "d", allow_zero=True) == 0.0
    for bad in (-1.0, 0.0):
        with pytest.raises(ValueError, match="d must be a positive length in nm"):
            v.check_length_nm(bad, "d")
    with pytest.raises(ValueError, match="depth_nm must be finite"):
        v.check_lengths_nm([1.0, math.nan], "depth_nm")
    with pytest.raises(ValueError, match="depth_nm must be numbers of nm"):
        v.check_lengths_nm("30", "depth_nm")
    np.testing.assert_array_equal(v.check_lengths_nm(5, "depth_nm"), [5.0])


@pytest.mark.parametrize("pa, unit", [(1.141e12, "Pa"), (7.2e10, "Pa"), (72_000.0, "MPa")])
def test_moduli_in_pa_are_caught(pa, unit):
    with pytest.raises(ValueError, match=f"looks like {unit}"):
        v.check_modulus_GPa(pa, "E")


def test_moduli_bounds():
    # diamond (1141 GPa) passes, a rigid indenter only on request
    assert v.check_modulus_GPa(1141.0, "E") == 1141.0
    assert v.check_modulus_GPa(math.inf, "E", allow_inf=True) == math.inf
    for bad in (math.inf, math.nan, -1.0, 0.0):
        with pytest.raises(ValueError, match="E must be a"):
            v.check_modulus_GPa(bad, "E")


def test_method_tol_grid_points():
    assert v.check_method("table") == "table"
    with pytest.raises(ValueError, match="unknown method 'fem'; choose one of auto, table"):
        v.check_method("fem")
    for bad in (0, 1, -1e-3, "1e-3"):
        with pytest.raises(ValueError, match="tol"):
            v.check_tol(bad)
    assert v.check_grid_cells(128) == 128
    with pytest.raises(ValueError, match=r"grid = 4096 .* about 10.7 GB"):
        v.check_grid_cells(4096)
    with pytest.raises(ValueError, match="n_points must be at most"):
        v.check_n_points(100_000_000)


@pytest.mark.parametrize("bad", [(0, 0, 0), (1, 0), "001", ("1", "0", "0"), (1, math.nan, 0)])
def test_vectors(bad):
    with pytest.raises(ValueError, match="surface_normal must be a non-zero 3-vector"):
        v.check_vector3(bad, "surface_normal")


@pytest.mark.parametrize("value, expected", [("auto", "auto"), (True, True), (False, False),
                                             (np.True_, True), (np.bool_(False), False)])
def test_check_drift_accepts_auto_and_booleans_as_plain_values(value, expected):
    checked = v.check_drift(value)
    assert checked == expected and type(checked) is type(expected)


@pytest.mark.parametrize("value", ["on", "off", "yes", "AUTO", 1, 0, None, 1.0])
def test_check_drift_refuses_strings_numbers_and_none_by_name(value):
    # "on"/"off" are the CLI's spellings, mapped there: no Python entry point takes them.
    with pytest.raises(ValueError, match=r"^drift must be 'auto', True or False, got ") as info:
        v.check_drift(value)
    assert repr(value) in str(info.value) and "\n" not in str(info.value)


def test_every_drift_entry_point_agrees():
    # Before: OliverPharrOptions refused np.True_ (CurveOptions took it) and
    # correct_thermal_drift took "on"/"off" (CurveOptions and OliverPharrOptions did not).
    from nanoindent_ase.fitting import CurveOptions
    from nanoindent_ase.fitting.prepare import prepare_curve
    from nanoindent_ase.io import MeasuredCurve
    from nanoindent_ase.io.prepare import correct_thermal_drift
    from nanoindent_ase.oliverpharr import OliverPharrOptions

    depth = np.linspace(0.0, 50.0, 200)
    timed = MeasuredCurve(depth, 1e-3 * depth ** 1.5, time_s=np.linspace(0.0, 20.0, 200))
    untimed = MeasuredCurve(depth, 1e-3 * depth ** 1.5)
    accept = [lambda d: CurveOptions(drift=d).drift,
              lambda d: OliverPharrOptions(drift=d).drift,
              lambda d: correct_thermal_drift(timed, d).metadata["drift"].requested]
    for value, plain, record in ((np.True_, True, "on"), (np.False_, False, "off"),
                                 ("auto", "auto", "auto")):
        assert [f(value) for f in accept] == [plain, plain, record]
    refuse = accept + [lambda d: prepare_curve(untimed, drift=d),
                       lambda d: prepare_curve(timed, drift=d)]
    for value in ("on", "off"):
        for entry in refuse:
            with pytest.raises(ValueError, match="drift must be 'auto', True or False"):
                entry(value)


def test_options_mixin_gives_field_names_replace_and_from_dict():
    import dataclasses

    @dataclasses.dataclass(frozen=True)
    class Knobs(v.OptionsMixin):
        width_nm: float = 1.0
        count: int = 2

        def __post_init__(self):
            object.__setattr__(self, "width_nm", v.check_length_nm(self.width_nm, "width_nm"))

    assert Knobs.field_names() == ("width_nm", "count")
    knobs = Knobs().replace(width_nm=3)
    assert knobs == Knobs(3.0, 2) and type(knobs.width_nm) is float
    assert Knobs.from_dict({"count": 5}) == Knobs(1.0, 5)
    with pytest.raises(TypeError, match=r"^Knobs.replace\(\) got unexpected keyword "
                                        r"argument\(s\) widht_nm; valid names: count, width_nm$"):
        knobs.replace(widht_nm=2)
    with pytest.raises(TypeError, match=r"^Knobs.from_dict\(\) got unexpected keyword "):
        Knobs.from_dict({"size": 1})
    with pytest.raises(ValueError, match="^Knobs.from_dict needs a dict of its fields, got list"):
        Knobs.from_dict([1.0, 2])
    with pytest.raises(ValueError, match="width_nm must be a positive length"):
        knobs.replace(width_nm=-1)


def test_both_option_objects_use_the_mixin():
    from nanoindent_ase.fitting import CurveOptions
    from nanoindent_ase.oliverpharr import OliverPharrOptions

    for cls in (CurveOptions, OliverPharrOptions):
        assert issubclass(cls, v.OptionsMixin)
        assert "replace" not in vars(cls) and "field_names" not in vars(cls)
        assert "from_dict" not in vars(cls)
    with pytest.raises(ValueError, match="^CurveOptions.from_dict needs a dict of its fields"):
        CurveOptions.from_dict("drift=False")
