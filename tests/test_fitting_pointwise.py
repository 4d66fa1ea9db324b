"""Edge cases of the fits' inner pieces: the P0 lookup at its top node, local loads of
degenerate windows, the pointwise fit's tip, the profile fit's Jacobian."""

from __future__ import annotations

import numpy as np
import pytest

from nanoindent_ase.fitting.core import FitModel
from nanoindent_ase.fitting.p0 import fit_p0_model, p0_and_slope, p0_lookup
from nanoindent_ase.fitting.pointwise import _local_load, pointwise_bluntness
from nanoindent_ase.fitting.uncertainty import fit_with_profile
from nanoindent_ase.tips import as_tip

ER, NU = 309.1, 0.28


@pytest.mark.parametrize("tip", ["berkovich", "berkovich-exact"])
def test_p0_lookup_reads_depths_just_below_its_top_node(tip):
    model = fit_p0_model(as_tip(tip), NU, tangential=True)
    lookup = p0_lookup(model)
    # Within rounding below the deepest node, ln(h/d) scaled by the step rounds up to the
    # number of intervals (an index past the table before the fix).
    x = lookup.high * (1.0 - np.array([0.0, 1e-16, 5e-14, 1e-13, 2e-13, 1e-12, 1e-9]))
    P0, slope = lookup.value_and_slope(x)
    P0_ref, slope_ref = p0_and_slope(model, x)
    assert np.max(np.abs(P0 / P0_ref - 1.0)) < 2e-8
    assert np.max(np.abs((slope - slope_ref) * x / P0_ref)) < 1e-6
    assert np.array_equal(lookup.value(x), P0)


def test_local_load_of_a_window_at_one_depth_is_the_interpolated_load():
    # Quantised depths: 10 samples at each of 0, 1, 2, ... nm; a window of +- 0.4 nm
    # holds 10 points at one depth (a singular quadratic fit), one of +- 1.2 nm three
    # depths (a proper fit).
    depth = np.repeat(np.arange(0.0, 30.0), 10)
    load = 1e-3 * depth ** 1.5
    at = np.array([5.0, 12.0, 20.0])
    narrow = _local_load(depth, load, at, 0.4)
    assert np.array_equal(narrow, np.interp(at, depth, load))
    wide = _local_load(depth, load, at, 1.2)
    for h, value in zip(at, wide):
        near = np.abs(depth - h) <= 1.2
        assert value == pytest.approx(np.polyfit(depth[near] - h, load[near], 2)[-1],
                                      rel=1e-12)
    # One plateau in otherwise distinct depths: only its window falls back.
    depth = np.concatenate([np.linspace(0.0, 10.0, 400), np.full(12, 10.3),
                            np.linspace(10.6, 20.0, 400)])
    load = 1e-3 * depth ** 1.5
    at = np.array([5.0, 10.3, 15.0])
    out = _local_load(depth, load, at, 0.2)
    assert np.isfinite(out).all()
    assert out[1] == np.interp(10.3, np.sort(depth), load[np.argsort(depth)])
    near = np.abs(depth - 5.0) <= 0.2
    assert out[0] == pytest.approx(np.polyfit(depth[near] - 5.0, load[near], 2)[-1],
                                   rel=1e-9)


def test_pointwise_fit_of_quantised_depths_runs():
    tip = as_tip("berkovich")
    model = FitModel.create(fit_p0_model(tip, NU, tangential=True), tip)
    depth = np.repeat(np.arange(1.0, 61.0), 8)  # 1 nm quantised depths, 8 samples each
    load = model.load(depth, 8.0, ER)
    # Windows of +- 0.3 nm hold 8 samples at one depth (a numpy LinAlgError before).
    result = pointwise_bluntness(depth, load, ER, model, step_nm=2.5, smoothing_nm=0.3)
    assert result.depth_nm.size == 24 and np.isfinite(result.d_nm).all()
    assert np.nanmedian(result.d_nm) == pytest.approx(8.0, rel=1e-3)


def test_pointwise_fit_refuses_a_tip_other_than_the_fit_models():
    tip = as_tip("berkovich")
    model = FitModel.create(fit_p0_model(tip, NU, tangential=True), tip)
    depth = np.linspace(1.0, 50.0, 40)
    load = model.load(depth, 8.0, ER)
    with pytest.raises(ValueError, match="berkovich.*differs|differs"):
        pointwise_bluntness(depth, load, ER, model, tip=as_tip("berkovich-exact"))
    # The model's own tip, given or not, is accepted.
    given = pointwise_bluntness(depth, load, ER, model, tip=tip)
    implied = pointwise_bluntness(depth, load, ER, model)
    assert np.array_equal(given.d_nm, implied.d_nm)
    assert given.d_plateau_nm == pytest.approx(8.0, rel=1e-6)


def test_profile_fit_requires_the_jacobian():
    t = np.linspace(0.0, 1.0, 20)
    with pytest.raises(TypeError, match="jac"):
        fit_with_profile(lambda x: x[0] + x[1] * t - t, ["a", "b"], [0.0, 0.0],
                         [-1.0, -1.0], [1.0, 1.0], profile=["b"])
