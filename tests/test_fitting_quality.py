"""fitting.quality: the free Hertz exponent and the plastic fraction against exact curves."""

import numpy as np
import pytest

from nanoindent_ase.fitting.quality import free_exponent, plastic_fraction


@pytest.mark.parametrize("n, h0", [(1.5, 3.0), (1.2, 0.0), (2.0, -4.0)])
def test_free_exponent_recovers_a_power_law(n, h0):
    depth = np.linspace(-5.0, 60.0, 400)
    load = 0.7 * np.clip(depth - h0, 0.0, None) ** n
    found_n, found_h0 = free_exponent(depth[depth > h0 + 1], load[depth > h0 + 1], h0 + 0.5)
    assert found_n == pytest.approx(n, abs=1e-6)
    assert found_h0 == pytest.approx(h0, abs=1e-4)


def test_free_exponent_with_noise_is_near_the_hertz_value():
    rng = np.random.default_rng(3)
    depth = np.linspace(0.0, 50.0, 300)
    load = 2.0 * np.clip(depth - 3.0, 0.0, None) ** 1.5 + rng.normal(0.0, 0.5, depth.size)
    n, h0 = free_exponent(depth, load, 2.0)
    assert n == pytest.approx(1.5, abs=0.01) and h0 == pytest.approx(3.0, abs=0.2)


def test_plastic_fraction_of_a_retracing_and_a_plastic_curve():
    h = np.linspace(0.0, 100.0, 101)
    loading = h ** 1.5
    elastic = (np.concatenate([h, h[::-1]]), np.concatenate([loading, loading[::-1]]))
    # Rows are 1 nm apart on a 100 nm loaded depth: the crossings are found to a row (0.01).
    assert plastic_fraction(*elastic, 0.0, 101) == pytest.approx(0.0, abs=0.0101)
    # Unloading along P = Pmax ((h - hf) / (hmax - hf))^1.5 with hf = 60: at P = Pmax / 10,
    # h = 60 + 40 * 0.1^(2/3); loading reaches it at h = 100 * 0.1^(2/3).
    unload_h = np.linspace(100.0, 60.0, 101)
    unload_p = loading[-1] * ((unload_h - 60.0) / 40.0) ** 1.5
    plastic = (np.concatenate([h, unload_h]), np.concatenate([loading, unload_p]))
    expected = (60.0 + 40.0 * 0.1 ** (2 / 3) - 100.0 * 0.1 ** (2 / 3)) / 100.0
    assert plastic_fraction(*plastic, 0.0, 101) == pytest.approx(expected, abs=0.0101)
