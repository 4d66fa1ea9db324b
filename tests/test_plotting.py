"""Paper-style figures: Figure objects, units on every axis, TD filled / no-TD open; saving."""

import os
from pathlib import Path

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


def test_no_pyplot_and_no_backend_switch(curves, tmp_path):
    """Figures come from matplotlib.figure.Figure: pyplot is never imported, the backend
    and the rc settings are the user's before and after."""
    import subprocess
    import sys

    code = (
        "import sys, matplotlib\n"
        "rc = matplotlib.rcParams\n"
        "raw = lambda: {k: dict.__getitem__(rc, k) for k in rc.keys()}  # no backend lookup\n"
        "before = raw()\n"
        "from nanoindent_ase import plotting\n"
        "fig = plotting.plot_load_curves([{'depth_nm': [1, 2, 3], 'load_mN': [1, 3, 5]}])\n"
        f"plotting.save_figure(fig, {str(tmp_path / 'x.png')!r})\n"
        "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported'\n"
        "assert raw() == before, 'rc settings or backend changed'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
    assert (tmp_path / "x.png").stat().st_size > 1000


def test_importing_plotting_is_light():
    import subprocess
    import sys

    code = ("import sys, nanoindent_ase.plotting, nanoindent_ase.plotting.save\n"
            "assert 'matplotlib' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_figure_formats_are_matplotlibs():
    from matplotlib.figure import Figure

    assert set(plotting.figure_formats()) == set(Figure().canvas.get_supported_filetypes())
    assert {"png", "pdf", "svg"} <= set(plotting.figure_formats())
    with pytest.raises(ValueError, match="unknown figure format 'xyz'"):
        plotting.save_figure(Figure(), "out.xyz")


def test_save_figure_is_whole_or_nothing(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    target = tmp_path / "deep" / "f.png"
    fig = Figure()
    fig.subplots().plot([0, 1], [0, 1])
    assert plotting.save_figure(fig, target) == target
    assert target.read_bytes()[:4] == b"\x89PNG"
    umask = os.umask(0o022)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask  # like any file the user writes
    old = target.read_bytes()

    def fail(self, fname, **kwargs):
        Path(fname).write_bytes(b"half")
        raise RuntimeError("renderer died")

    monkeypatch.setattr(Figure, "savefig", fail)
    with pytest.raises(RuntimeError, match="renderer died"):
        plotting.save_figure(fig, target)
    assert target.read_bytes() == old
    assert sorted(p.name for p in target.parent.iterdir()) == ["f.png"]


def test_paper_figures(curves):
    from nanoindent_ase.model.universal import table_for
    from nanoindent_ase.tips import BluntedBerkovich

    table = table_for(BluntedBerkovich())
    h = np.linspace(0.01, 1.0, 50)
    fig = plotting.plot_p0_and_deviation(h, {nu: table(h, nu) for nu in (0.0, 0.5)},
                                         table.P0_half, points={0.0: ([0.5, 1.0], [1.3, 1.33])})
    ax_a, ax_b = fig.axes
    assert len(ax_a.lines) == 3 and len(ax_b.lines) == 2
    # the deviation at nu = 0.5 is zero; at nu = 0, h = d it is eq. 8's 4.7 %
    assert np.allclose(ax_b.lines[1].get_ydata(), 0.0)
    assert ax_b.lines[0].get_ydata()[-1] == pytest.approx(4.67, abs=0.05)
    pairs = {"LiF": (curves[0], curves[1]), "KCl": (curves[2], curves[3])}
    fig = plotting.plot_paper_curves(pairs)
    assert len(fig.axes) == 2  # one panel for both samples, and the deviation axis
    ax, twin = fig.axes
    assert len(ax.lines) == 4 and len(twin.lines) == 2
    # one colour per sample: TD filled and no-TD open in it, and its dashed deviation
    for k in range(2):
        td, no_td = ax.lines[2 * k: 2 * k + 2]
        assert td.get_color() == no_td.get_color() == twin.lines[k].get_color()
        assert no_td.get_markerfacecolor() == "none" != td.get_markerfacecolor()
    assert ax.lines[0].get_color() != ax.lines[2].get_color()
    for line in twin.lines:
        dev = line.get_ydata()
        assert line.get_linestyle() == "--" and 2.0 < dev[-1] < 5.0
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("LiF" in t and "with TD" in t for t in legend), legend
    assert "deviation, KCl" in legend


def test_deformed_surface_figure():
    from nanoindent_ase.model import solve
    from nanoindent_ase.tips import BluntedBerkovich

    tip = BluntedBerkovich()
    td = solve(tip, 0.5, 0.0, grid="paper")
    no_td = solve(tip, 0.5, 0.0, grid="paper", tangential=False)
    fig = plotting.plot_deformed_surface(td, no_td, tip.gap, h_over_d=0.5)
    left = fig.axes[0]
    faces = [line.get_markerfacecolor() for line in left.lines[:2]]
    assert faces[1] == "none" and faces[0] != "none"
    assert "h/d = 0.5" in fig.texts[0].get_text()


def _fake_fit(scale, *, limit, tangential, n=1000):
    depth = np.linspace(-1.0, 30.0, n)
    load = scale * np.clip(depth, 0, None) ** 1.5
    pointwise = {"depth_nm": np.arange(2.5, 30, 2.5), "d_nm": 8.0 + 1 / np.arange(1, 12),
                 "limit_displacement_nm": limit}
    return {"depth_nm": depth, "load_mN": load, "residuals_mN": 0.01 * np.sin(depth),
            "pointwise": pointwise, "tangential": tangential}


def test_evenly_spaced_keeps_the_ends():
    from nanoindent_ase.plotting.measured import evenly_spaced

    assert evenly_spaced(5, 10).tolist() == [0, 1, 2, 3, 4]
    picked = evenly_spaced(1000, 150)
    assert picked[0] == 0 and picked[-1] == 999 and picked.size == 150
    assert np.all(np.diff(picked) > 0)
    with pytest.raises(ValueError, match="at_most"):
        evenly_spaced(10, 1)


def test_measured_fits_draw_what_the_fits_hold(tmp_path):
    td = [_fake_fit(1e-3, limit=5.0, tangential=True),
          _fake_fit(2e-3, limit=7.5, tangential=True)]
    no_td = [_fake_fit(1.1e-3, limit=5.0, tangential=False),
             _fake_fit(2.1e-3, limit=5.0, tangential=False)]
    fig = plotting.plot_measured_fits(no_td[:1] + td + no_td[1:], points_per_test=100)
    assert plotting.save_figure(fig, tmp_path / "w.png").stat().st_size > 10_000
    ax_load, ax_d, ax_residual = fig.axes
    assert _has_unit(ax_residual.get_xlabel()) and _has_unit(ax_load.get_ylabel())
    assert _has_unit(ax_residual.get_ylabel())
    residuals = [line for line in ax_residual.lines if line.get_marker() == "."]
    assert len(residuals) == 4  # a residual series per fit, the stored residuals
    assert np.allclose(residuals[0].get_ydata(),
                       0.01 * np.sin(residuals[0].get_xdata()), atol=1e-12)
    assert _has_unit(ax_d.get_xlabel()) and _has_unit(ax_d.get_ylabel())
    measured = [line for line in ax_load.lines if line.get_marker() == "."]
    models = [line for line in ax_load.lines if line.get_linestyle() == "-"]
    assert len(measured) == 2 and len(models) == 4  # measured once, a model line per fit
    for line in measured + models:
        assert len(line.get_xdata()) == 100
    # the model line is the measured load minus the residual, at the same depths
    first = td[0]
    x, y = models[0].get_xdata(), models[0].get_ydata()
    expected = first["load_mN"] - first["residuals_mN"]
    assert np.allclose(y, np.interp(x, first["depth_nm"], expected), atol=1e-3)
    assert x[0] == -1.0 and x[-1] == 30.0
    points = [line for line in ax_d.lines if line.get_marker() == "o"]
    faces = [line.get_markerfacecolor() for line in points]
    assert "none" not in faces[:2] and faces[2:] == ["none", "none"]  # TD filled, no-TD open
    limits = sorted(line.get_xdata()[0] for line in ax_d.lines if line.get_linestyle() == ":")
    assert limits == [5.0, 5.0, 7.5]  # one line per distinct limit of each model
    legend = [t.get_text() for t in ax_load.get_legend().get_texts()]
    # plain mappings carry no preparation: no surface/window/pop-in markers, h0 at zero
    assert legend == ["measured", "fit with TD", "fit without TD", "h0 (contact)"]
    with pytest.raises(ValueError, match="nothing to plot"):
        plotting.plot_measured_fits([])


def test_plain_log_axis_and_fixed_margins(curves):
    pairs = {"LiF": (curves[0], curves[1]), "KCl": (curves[2], curves[3])}
    fig = plotting.plot_paper_curves(pairs)
    assert fig.get_layout_engine() is None  # margins fixed: drawn once when saved
    assert fig.subplotpars.left == pytest.approx(0.1)
    fig.canvas.draw()
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.xaxis.get_ticklabels() if t.get_text()]
    assert "1" in labels and "10" in labels and all("$" not in t for t in labels)
    assert ax.xaxis.get_minor_locator().__class__.__name__ == "NullLocator"
    # both scales are still logarithmic after the tickers were set
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc")
def test_an_output_that_cannot_be_created_is_named_not_its_temporary_file():
    from nanoindent_ase.plotting.save import atomic_output

    with pytest.raises(OSError) as caught:
        with atomic_output("/proc/nanoindent_x.csv"):
            pass
    assert caught.value.filename == "/proc/nanoindent_x.csv"
    assert ".part" not in str(caught.value)
