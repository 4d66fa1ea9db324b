"""fit_modulus: E* at a known bluntness, round trip and the no-TD overestimate."""

import json

import numpy as np
import pytest

from nanoindent_ase.fitting import CurveOptions, fit_modulus
from nanoindent_ase.indentation import load_curve, sample_moduli


def _curve(noise=0.001, seed=2, h0=1.5):
    rng = np.random.default_rng(seed)
    h = np.linspace(0.1, 25, 250)
    c = load_curve("KCl-paper", bluntness_nm=31.5, depth_nm=h, indenter="paper")
    load = c.load_mN + noise * c.load_mN.max() * rng.standard_normal(h.size)
    return h + h0, load


def test_round_trip_modulus_and_contact():
    depth, load = _curve()
    E = sample_moduli("KCl-paper", indenter="paper").reduced_modulus_GPa
    fit = fit_modulus((depth, load), 31.5, "KCl-paper", indenter="paper")
    assert abs(fit.reduced_modulus_GPa - E) < 3 * fit.reduced_modulus_err_GPa
    assert abs(fit.contact_nm - 1.5) < 3 * fit.contact_err_nm
    assert fit.sample_modulus_GPa == pytest.approx(24.1, rel=0.02)
    assert np.median(fit.pointwise_modulus_GPa[-50:]) == pytest.approx(E, rel=0.01)


def test_no_td_overestimates_modulus():
    depth, load = _curve(noise=0.0)
    td = fit_modulus((depth, load), 31.5, poisson=0.29, contact_nm=1.5)
    no_td = fit_modulus((depth, load), 31.5, poisson=0.29, contact_nm=1.5, tangential=False)
    assert no_td.reduced_modulus_GPa > 1.01 * td.reduced_modulus_GPa
    assert td.tangential is True and no_td.tangential is False


def test_bad_bluntness():
    depth, load = _curve()
    with pytest.raises(ValueError, match="bluntness"):
        fit_modulus((depth, load), -1.0, "KCl-paper")


def test_summary_report_and_round_trip():
    depth, load = _curve()
    fit = fit_modulus((depth, load), 31.5, "KCl-paper", indenter="paper",
                      options=CurveOptions(max_depth_nm=20.0))
    summary = fit.summary()
    json.dumps(summary, allow_nan=False)
    assert summary["reduced_modulus_GPa"] == fit.reduced_modulus_GPa
    assert summary["bluntness_nm"] == 31.5 and summary["tangential"] is True
    assert summary["reduced_modulus_ci95_low_GPa"] < fit.reduced_modulus_GPa
    assert "d_nm" not in summary
    assert fit.report().startswith("arrays: td model, berkovich tip, E* fit")
    assert f"E* = {fit.reduced_modulus_GPa:.4g}" in fit.report()
    back = type(fit).from_dict(json.loads(json.dumps(fit.to_dict())))
    assert back.reduced_modulus_GPa == fit.reduced_modulus_GPa
    assert np.array_equal(back.pointwise_modulus_GPa, fit.pointwise_modulus_GPa)
    assert float(np.max(fit.depth_nm)) <= 20.0 + 1.0


def test_unknown_keyword_names_the_valid_ones():
    depth, load = _curve()
    with pytest.raises(TypeError, match="modulus_guess_GPa.*surface_depth_nm|surface_depth_nm"):
        fit_modulus((depth, load), 31.5, "KCl-paper", surface_dept_nm=3.0)


def test_pointwise_moduli_come_from_the_fits_own_model(monkeypatch):
    # fit_modulus evaluated eq. 17 again through the checked model_load (a second P0
    # lookup) for the pointwise E*_i; only the start guess needs it now.
    import nanoindent_ase.fitting.modulus as modulus

    calls = []
    checked = modulus.model_load

    def counting(*args, **kwargs):
        calls.append(len(args[0]))
        return checked(*args, **kwargs)

    monkeypatch.setattr(modulus, "model_load", counting)
    depth, load = _curve(noise=0.0)
    fit = fit_modulus((depth, load), 31.5, poisson=0.29, contact_nm=1.5)
    assert len(calls) == 1
    # Noise-free model data: past the first points every pointwise E*_i is the E* the
    # curve was made with.
    E = sample_moduli("KCl-paper", indenter="paper").reduced_modulus_GPa
    assert np.allclose(fit.pointwise_modulus_GPa[10:], E, rtol=2e-3)
