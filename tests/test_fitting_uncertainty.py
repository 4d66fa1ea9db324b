"""The profile-interval end search (fitting.uncertainty._crossing) on profiles with known
ends, and against a tightly converged search on tungsten tests.

``excess(v)`` is the profile rise over its threshold minus 1: the end is where it is 0.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from nanoindent_ase.fitting import fit_bluntness, uncertainty

CENTRE = 2.0


def _counted(excess):
    calls = []

    def wrapped(v):
        calls.append(v)
        return excess(v)

    return wrapped, calls


@pytest.mark.parametrize("sign", [-1.0, 1.0])
@pytest.mark.parametrize("guess", [0.3, 0.7, 1.0, 1.6])
def test_quadratic_profile_ends_on_the_second_point(sign, guess):
    # sqrt(rise) is linear in the distance: the secant through the centre is exact.
    width = 0.8
    excess, calls = _counted(lambda v: ((v - CENTRE) / width) ** 2 - 1.0)
    value, is_open = uncertainty._crossing(excess, CENTRE, sign, CENTRE + sign * 50.0,
                                           guess * width)
    assert not is_open
    assert value == pytest.approx(CENTRE + sign * width, abs=1e-12)
    assert len(calls) <= 2


def test_skewed_profile_end_to_second_order():
    # root(t) = t (1 + t) / 2: the end is t = 1 (root = 1); secant steps converge on it.
    excess = lambda v: (((v - CENTRE) * (1.0 + (v - CENTRE)) / 2.0) ** 2) - 1.0  # noqa: E731
    value, is_open = uncertainty._crossing(excess, CENTRE, 1.0, 100.0, 0.5)
    assert not is_open
    assert value == pytest.approx(CENTRE + 1.0, abs=2e-3)


def test_flat_then_steep_profile_converges_on_its_end():
    # As tungsten Test 11 with the exact tip (a second minimum beyond the first): the rise
    # creeps up to t = 2, then climbs steeply; sqrt(rise) = 1 at t = 2.25. The search
    # before this one stopped after 10 points at t = 1.3 and returned it as the end.
    def root(t):
        return 0.4 + 0.01 * t if t < 2.0 else 0.42 + (t - 2.0) * 2.32

    excess, calls = _counted(lambda v: root(v - CENTRE) ** 2 - 1.0)
    value, is_open = uncertainty._crossing(excess, CENTRE, 1.0, 100.0, 0.05)
    assert not is_open
    assert value == pytest.approx(CENTRE + 2.25, abs=2e-3 * 2.25)
    assert len(calls) < uncertainty.CROSSING_EVALUATIONS


def test_step_in_the_profile_is_the_end():
    step = 0.37
    excess = lambda v: -0.5 if v - CENTRE < step else 5.0  # noqa: E731
    value, is_open = uncertainty._crossing(excess, CENTRE, 1.0, 100.0, 0.1)
    assert not is_open
    assert value == pytest.approx(CENTRE + step, rel=1e-6)


@pytest.mark.parametrize("sign", [-1.0, 1.0])
def test_bound_reached_below_the_threshold_is_an_open_end(sign):
    bound = CENTRE + sign * 3.0
    excess = lambda v: 0.25 * ((v - CENTRE) / 3.0) ** 2 - 1.0  # noqa: E731
    assert uncertainty._crossing(excess, CENTRE, sign, bound, 0.5) == (bound, True)


def test_no_end_and_no_bound_is_an_open_end():
    # a flat profile: the previous search returned its last point, 32, as a closed end
    assert uncertainty._crossing(lambda v: -0.5, CENTRE, 1.0, math.inf, 0.1) == (math.inf, True)


def test_rise_jumping_to_infinity_is_the_end():
    excess = lambda v: -0.5 if v - CENTRE < 2.0 else math.inf  # noqa: E731
    value, is_open = uncertainty._crossing(excess, CENTRE, 1.0, 100.0, 0.3)
    assert not is_open and value == pytest.approx(CENTRE + 2.0, rel=1e-6)


def test_a_nan_profile_is_refused_naming_where():
    excess = lambda v: -0.5 if v - CENTRE < 1.0 else math.nan  # noqa: E731
    with pytest.raises(ValueError, match=r"profile is not a number at 3\.\d+"):
        uncertainty._crossing(excess, CENTRE, 1.0, 100.0, 0.3)


def test_a_search_that_cannot_end_raises_with_its_diagnostics(monkeypatch):
    monkeypatch.setattr(uncertainty, "CROSSING_EVALUATIONS", 3)
    skewed = lambda v: ((v - CENTRE) ** 3) - 1.0  # noqa: E731
    with pytest.raises(RuntimeError, match=r"profile interval end not found in 3 "
                                           r"evaluations \(centre 2, side \+1, last tried"):
        uncertainty._crossing(skewed, CENTRE, 1.0, 100.0, 0.01)


@pytest.mark.parametrize("index", [0, 3, 7, 10])
def test_tungsten_ends_match_a_tightly_converged_search(tungsten_curves, index, monkeypatch):
    def fit():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return fit_bluntness(tungsten_curves[index], reduced_modulus_GPa=309.1,
                                 poisson=0.28, tip="berkovich-exact")

    default = fit()
    monkeypatch.setattr(uncertainty, "CROSSING_TOLERANCE", 1e-10)
    tight = fit()
    width = tight.d_ci95_nm[1] - tight.d_ci95_nm[0]
    assert default.d_nm == tight.d_nm
    # Test 11 (index 10) has a flat-then-steep profile: its ends hold to 1 % of the width,
    # the others to 1e-3.
    tolerance = 1e-2 if index == 10 else 1e-3
    assert np.allclose(default.d_ci95_nm, tight.d_ci95_nm, rtol=0, atol=tolerance * width)
    assert tight.d_ci95_nm[0] < tight.d_nm < tight.d_ci95_nm[1]


def test_a_fit_reaching_past_its_p0_model_is_flagged_not_reliable(tungsten_curves):
    # Test 11 with the exact tip lands at d = 0.76 nm, where its window reaches h/d = 50.5,
    # past the table's 50 (P0 held at its last value): not a measurement of d.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = fit_bluntness(tungsten_curves[10], reduced_modulus_GPa=309.1, poisson=0.28,
                            tip="berkovich-exact")
    assert fit.d_nm == pytest.approx(0.7603157834588067, rel=1e-6)
    assert "beyond model" in fit.flags and not fit.reliable
