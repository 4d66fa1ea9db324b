"""fitting.plots: the fit figures draw the stored fit (data, fit, residuals, markers)."""

import warnings

import numpy as np
import pytest

from nanoindent_ase.fitting import fit_bluntness
from nanoindent_ase.fitting.plots import plot_fits, plot_test
from nanoindent_ase.io import read_curves
from nanoindent_ase.resources import TUNGSTEN_XLSX, data_path


@pytest.fixture(scope="module")
def tungsten():
    curve = read_curves(data_path(*TUNGSTEN_XLSX))[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # h/d beyond the cap, as in examples/fit_tungsten.py
        fits = {t: fit_bluntness(curve, tangential=t, reduced_modulus_GPa=309.1, poisson=0.28)
                for t in (True, False)}
    return curve, fits


def _by_marker(ax, marker):
    return [line for line in ax.lines if line.get_marker() == marker]


def test_plot_fits_shows_data_fit_residuals_and_the_preparation(tungsten, tmp_path):
    curve, fits = tungsten
    fig = plot_fits({True: [fits[True]], False: [fits[False]]}, tmp_path / "fits.png")
    assert (tmp_path / "fits.png").stat().st_size > 10_000
    ax_load, ax_d, ax_residual = fig.axes
    legend = [t.get_text() for t in ax_load.get_legend().get_texts()]
    assert legend == ["measured", "surface", "window", "pop-in", "fit with TD",
                      "fit without TD", "h0 (contact)"]
    td = fits[True]
    h0 = td.contact_nm
    prep = td.preparation
    (surface,) = _by_marker(ax_load, "s")
    assert surface.get_xdata()[0] == pytest.approx(prep.surface.depth_nm - h0)
    (window,) = _by_marker(ax_load, "|")
    assert np.allclose(window.get_xdata(), [prep.window["start_depth_nm"] - h0,
                                            prep.window["end_depth_nm"] - h0])
    # the window is the fitted range: its ends are those of the fit's depths
    assert np.allclose(window.get_xdata(), [td.depth_nm.min(), td.depth_nm.max()])
    (pop,) = _by_marker(ax_load, "v")
    assert pop.get_xdata()[0] == pytest.approx(prep.pop_ins[0].depth_nm - h0)
    assert pop.get_ydata()[0] == pytest.approx(prep.pop_ins[0].load_mN)
    (zero,) = [line for line in ax_load.lines if line.get_label() == "h0 (contact)"]
    assert zero.get_xdata()[0] == 0.0
    fit_lines = [line for line in ax_load.lines if line.get_linestyle() == "-"]
    assert [line.get_color() for line in fit_lines] == ["k", "tab:red"]
    model = td.load_mN - td.residuals_mN
    x, y = fit_lines[0].get_xdata(), fit_lines[0].get_ydata()
    order = np.argsort(td.depth_nm)
    assert np.allclose(y, np.interp(x, td.depth_nm[order], model[order]), atol=1e-9)
    assert len(_by_marker(ax_residual, ".")) == 2
    assert [len(line.get_xdata()) for line in _by_marker(ax_d, "o")] == [
        len(fits[t].pointwise.depth_nm) for t in (True, False)]
    with pytest.raises(TypeError, match="'td'"):
        plot_fits({"td": [td]})


def test_plot_test_draws_the_stored_fit_in_file_depths(tungsten):
    curve, fits = tungsten
    fig = plot_test(curve, {"td": fits[True], "no-td": fits[False]}, title="test 1")
    ax, ax_residual = fig.axes
    assert ax.get_title() == "test 1"
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend == ["measured", "surface (threshold)", "window", "pop-in", "fit td",
                      "fit no-td"]
    td = fits[True]
    (fit_line,) = [line for line in ax.lines if line.get_label() == "fit td"]
    order = np.argsort(td.depth_nm)
    assert np.allclose(fit_line.get_xdata(), td.depth_nm[order] + td.contact_nm)
    assert np.allclose(fit_line.get_ydata(), (td.load_mN - td.residuals_mN)[order])
    dotted = [line.get_xdata()[0] for line in ax.lines if line.get_linestyle() == ":"]
    assert dotted == pytest.approx([td.contact_nm, fits[False].contact_nm])
    assert len(ax.patches) == 1  # the window span
    assert len(_by_marker(ax_residual, ".")) == 2
