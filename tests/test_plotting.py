"""Paper-style figures: Figure objects, units on every axis, TD filled / no-TD open; saving."""

import numpy as np
import pytest
from matplotlib.figure import Figure

from nanoindent_ase import load_curve, plotting


@pytest.fixture(scope="module")
def curves():
    out = []
    for name, d in (("LiF-paper", 31.7), ("KCl-paper", 31.5)):
        for tangential in (True, False):
            out.append(load_curve(name, bluntness_nm=d, depth_nm=30.0, n_points=40,
                                  indenter="paper", tangential=tangential))
    return out


def _has_unit(label):
    return "(" in label and label.rstrip().endswith(")")


def test_load_curves_figure(curves, tmp_path):
    fig = plotting.plot_load_curves(curves)
    assert isinstance(fig, Figure)
    path = plotting.save_figure(fig, tmp_path / "sub" / "fig4.png")
    assert path.is_file() and path.stat().st_size > 10_000
    ax, ax2 = fig.axes
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    for axis_label in (ax.get_xlabel(), ax.get_ylabel(), ax2.get_ylabel()):
        assert _has_unit(axis_label), axis_label
    assert "nm" in ax.get_xlabel() and "mN" in ax.get_ylabel() and "%" in ax2.get_ylabel()
    markers = [line for line in ax.lines if line.get_marker() not in ("None", None, "")]
    filled = [line for line in markers if line.get_markerfacecolor() != "none"]
    open_ = [line for line in markers if line.get_markerfacecolor() == "none"]
    assert len(filled) == 2 and len(open_) == 2
    # TD and no-TD of one sample: same colour and marker, different points.
    assert filled[0].get_markeredgecolor() == open_[0].get_markeredgecolor()
    assert not set(filled[0].get_xdata()) & set(open_[0].get_xdata())
    # dashed deviation, positive, a few per cent at 30 nm
    dev = [line for line in ax2.lines if line.get_linestyle() == "--"]
    assert len(dev) == 2
    assert 2.0 < dev[0].get_ydata()[-1] < 5.0
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("with TD" in t for t in legend) and any("without TD" in t for t in legend)


def test_load_curves_linear_without_deviation(curves, tmp_path):
    fig = plotting.plot_load_curves(
        curves[:1], loglog=False, deviation=False, labels=["refined model"],
        experiments=[{"depth_nm": [1, 10, 30], "load_mN": [0.01, 0.1, 0.6],
                      "label": "measured"}])
    assert plotting.save_figure(fig, tmp_path / "a.pdf").read_bytes()[:4] == b"%PDF"
    assert len(fig.axes) == 1 and fig.axes[0].get_xscale() == "linear"
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert legend == ["refined model", "measured"]


def test_mappings_work_as_curves(tmp_path):
    data = {"depth_nm": np.linspace(1, 30, 10), "load_mN": np.linspace(1, 30, 10) ** 1.5,
            "tangential": False, "material": "X"}
    fig = plotting.plot_load_curves([data])
    assert plotting.save_figure(fig, tmp_path / "m.png").is_file()


def test_load_curve_input_errors(curves, tmp_path):
    with pytest.raises(ValueError, match="nothing to plot"):
        plotting.plot_load_curves([])
    with pytest.raises(ValueError, match="labels"):
        plotting.plot_load_curves(curves, labels=["one"])


def test_bluntness_vs_depth(tmp_path):
    h = np.arange(2.5, 26, 2.5)
    series = [{"depth_nm": h, "bluntness_nm": 31.7 + 5 / h, "tangential": True,
               "label": "LiF, with TD", "group": "LiF"},
              {"depth_nm": h, "bluntness_nm": 33.4 + 0.05 * h, "tangential": False,
               "label": "LiF, without TD", "group": "LiF"}]
    fig = plotting.plot_bluntness_vs_depth(series, limit_depth_nm=5)
    assert plotting.save_figure(fig, tmp_path / "fig5.png").is_file()
    ax = fig.axes[0]
    assert _has_unit(ax.get_xlabel()) and _has_unit(ax.get_ylabel())
    faces = [line.get_markerfacecolor() for line in ax.lines[:2]]
    assert faces[0] != "none" and faces[1] == "none"
    with pytest.raises(ValueError):
        plotting.plot_bluntness_vs_depth([])


def test_p0_vs_h_over_d(tmp_path):
    from nanoindent_ase.model.universal import formula_for, table_for
    from nanoindent_ase.tips import BluntedBerkovich

    tip = BluntedBerkovich()
    table, formula = table_for(tip), formula_for(tip)
    x = np.linspace(0.05, 1.0, 12)
    series = [{"h_over_d": x, "P0": table(x, nu), "label": f"nu = {nu}",
               "fit": lambda h, nu=nu: formula(h, nu)} for nu in (0.0, 0.2, 0.4)]
    fig = plotting.plot_p0_vs_h_over_d(series, reference_P0=table.P0_half)
    assert plotting.save_figure(fig, tmp_path / "fig2a.svg").read_text().lstrip().startswith("<")
    ax = fig.axes[0]
    assert _has_unit(ax.get_xlabel()) and _has_unit(ax.get_ylabel())
    assert len(ax.get_legend().get_texts()) == 4
