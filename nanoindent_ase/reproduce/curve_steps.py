"""Steps on load curves: Figs. 4/6, the modulus bias, Table 2 with Fig. 5, and tungsten."""

from __future__ import annotations

import warnings

import numpy as np

from ..materials import Indenter, get_material
from ..model import ModelValidityWarning, modulus_bias
from ..model.table1 import PAPER_TABLE1
from .context import RunContext

__all__ = ["PAPER_TABLE2", "PAPER_SAMPLES", "QUICK_TUNGSTEN_TESTS", "step_fig4_6", "step_bias",
           "step_table2_fig5", "step_tungsten", "table2_depths_nm"]

#: The paper's Table 2: sample -> (d with TD, d without TD, deviation %).
PAPER_TABLE2 = {"LiF": (31.7, 33.4, 5.1), "KCl": (31.5, 32.9, 4.3)}
#: The paper's isotropic presets of the samples.
PAPER_SAMPLES = {"LiF": "LiF-paper", "KCl": "KCl-paper"}
#: How many of the 14 tungsten tests ``--quick`` reads and fits (the first ones).
QUICK_TUNGSTEN_TESTS = 3


def _method(ctx: RunContext) -> str:
    return "bem" if ctx.from_scratch else "auto"


def _paper_curves(ctx: RunContext) -> dict:
    from ..indentation import load_curve

    depths = np.geomspace(1.0, 30.0, 18)
    curves = {}
    for sample, name in PAPER_SAMPLES.items():
        d = PAPER_TABLE2[sample][0]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ModelValidityWarning)
            curves[sample] = tuple(
                load_curve(name, bluntness_nm=d, depth_nm=depths, indenter=Indenter.paper(),
                           tangential=tangential, method=_method(ctx))
                for tangential in (True, False))
    return curves


def step_fig4_6(ctx: RunContext) -> None:
    from ..plotting import plot_paper_curves

    if not ctx.figures:  # the curves are drawn, not compared: nothing to compute
        ctx.skip_figure("fig4_6.png")
        return
    curves = _paper_curves(ctx)
    methods = sorted({c.method for pair in curves.values() for c in pair})
    ctx.notes.append(f"Figs. 4 and 6: load curves by method {', '.join(methods)}.")
    ctx.figure("fig4_6.png", lambda: plot_paper_curves(curves))


def _interpolated_b(nu: float, b_by_poisson: dict) -> float:
    """b(nu) linear between Table 1's Poisson ratios, with b(0.5) = 0 (no TD effect)."""
    nus = np.array(sorted(b_by_poisson) + [0.5])
    bs = np.array([b_by_poisson[n] for n in sorted(b_by_poisson)] + [0.0])
    return float(np.interp(nu, nus, bs))


def step_bias(ctx: RunContext) -> None:
    paper_b = {nu: row[0] for nu, row in PAPER_TABLE1.items()}
    bem_b = {r.poisson: r.b for r in ctx.results.get("table1", [])}
    rows = []
    for sample, name in PAPER_SAMPLES.items():
        nu = get_material(name).poisson_vrh
        bias = modulus_bias(nu, 1.0, method=_method(ctx))
        row = {"sample": sample, "poisson": nu, **bias.to_dict()}
        if ctx.from_scratch and bem_b:
            eq12 = 1.0 - _interpolated_b(nu, bem_b)
            eq12_source = "eq. 12 with b(nu) of this run's BEM Table 1 (linear in nu)"
            row["ratio_eq12_from_scratch"] = eq12
        else:
            eq12 = bias.ratio_eq12
            eq12_source = "eq. 12 with b(nu) of the shipped table's fit"
        rows.append(row)
        ctx.compare(f"modulus bias E_TD/E_noTD (eq. 12), {sample}", eq12,
                    1 - _interpolated_b(nu, paper_b), 0.005,
                    "eq. 12 with our b(nu) against the paper's b(nu)", eq12_source)
        ctx.compare(f"modulus bias from BEM stiffness, {sample} (h_max = d)", bias.ratio_bem,
                    eq12, 0.02, "direct stiffness ratio vs eq. 12's expansion",
                    f"stiffness of the converged curves (P0 by {bias.method})")
    ctx.write_json("modulus_bias.json", rows)


def table2_depths_nm(quick: bool) -> np.ndarray:
    """Depths of Table 2's curves: the paper's fit range 7.5-25 nm every 0.5 nm (quick: 2.5)."""
    return np.arange(7.5, 25.01, 2.5 if quick else 0.5)


def step_table2_fig5(ctx: RunContext) -> None:
    """Table 2's effect: curves made by the TD model, fitted with and without TD (Fig. 5)."""
    from ..fitting import fit_bluntness
    from ..indentation import load_curve
    from ..plotting import plot_bluntness_vs_depth

    depths = table2_depths_nm(ctx.quick)
    series, rows = [], []
    why = ("pointwise d_i matched within 0.5 % at 7.5-25 nm and averaged over the plateau, "
           "as in the paper; the curve itself is made by our TD model at the paper's d, so "
           "the difference tests the TD effect, not the measurement")
    for sample, name in PAPER_SAMPLES.items():
        d_td, d_no_td, _ = PAPER_TABLE2[sample]
        curve = load_curve(name, bluntness_nm=d_td, depth_nm=depths, indenter=Indenter.paper(),
                           method=_method(ctx))
        fits = {}
        for tangential in (True, False):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ModelValidityWarning)
                fits[tangential] = fit_bluntness((curve.depth_nm, curve.load_mN), name,
                                                 indenter=Indenter.paper(),
                                                 tangential=tangential, method="pointwise",
                                                 fit_contact=False, contact_nm=0.0)
            pw = fits[tangential].pointwise
            series.append({"depth_nm": pw.depth_nm, "bluntness_nm": pw.d_nm,
                           "tangential": tangential, "group": sample,
                           "label": f"{sample}, {'with' if tangential else 'without'} TD"})
        td, no_td = fits[True], fits[False]
        ours_dev = 100 * (no_td.d_nm - td.d_nm) / no_td.d_nm
        growth = no_td.pointwise.growth
        rows.append({"sample": sample, "d_td_nm": td.d_nm, "d_no_td_nm": no_td.d_nm,
                     "deviation_percent": ours_dev, "no_td_pointwise_growth": growth,
                     "td_pointwise_growth": td.pointwise.growth})
        source = (f"pointwise fits to a {curve.method} curve at {depths.size} depths")
        ctx.compare(f"Table 2 d without TD, {sample} (nm)", no_td.d_nm, d_no_td,
                    0.015 * d_no_td, why, source)
        ctx.compare(f"Table 2 deviation, {sample} (%)", ours_dev,
                    100 * (d_no_td - d_td) / d_no_td, 1.0,
                    "the paper's column 'Deviation' is (d_noTD - d_TD)/d_noTD", source)
        ctx.compare(f"Fig. 5 growth of pointwise d without TD over 7.5-25 nm, {sample}",
                    growth, None, None, "grows without TD (paper's Fig. 5)", source)
        ctx.compare(f"Fig. 5 growth of pointwise d with TD over 7.5-25 nm, {sample}",
                    td.pointwise.growth, 0.0, 0.005,
                    "flat with TD: the curve was made by the same model", source)
    ctx.write_json("table2.json", rows)
    ctx.figure("fig5.png", lambda: plot_bluntness_vs_depth(
        series, title="Pointwise bluntness of TD-made curves (Fig. 5)"), dpi=150)


def step_tungsten(ctx: RunContext) -> None:
    """The real tungsten calibration: Hertz radius and the bluntness with and without TD.

    The workbook is read once and each test fitted once per model; the model without TD
    is fitted only to the tests whose TD fit is reliable (the others leave the averages
    either way), and the figure draws what the fits hold.
    """
    from ..fitting import fit_bluntness
    from ..io import read_curves
    from ..plotting import plot_measured_fits
    from ..resources import TUNGSTEN_XLSX, data_path

    # --quick reads only the sheets of the tests it fits.
    tests = [f"Test {k}" for k in range(1, QUICK_TUNGSTEN_TESTS + 1)] if ctx.quick else None
    curves = read_curves(data_path(*TUNGSTEN_XLSX), tests=tests)
    td_fits, no_td_fits = [], []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # h/d ~ 3-4, beyond the cap: noted in the report
        for curve in curves:
            td = fit_bluntness(curve, tangential=True, reduced_modulus_GPa=309.1, poisson=0.28)
            # The same selection as examples/fit_tungsten.py: tests whose TD fit carries no
            # quality flag (test 10 is not elastic, test 11 not Hertz-like).
            if td.reliable:
                td_fits.append(td)
                no_td_fits.append(fit_bluntness(curve, tangential=False,
                                                reduced_modulus_GPa=309.1, poisson=0.28))
    radius = np.array([f.hertz.radius_nm for f in td_fits])
    d = {"td": np.array([f.d_nm for f in td_fits]),
         "no-td": np.array([f.d_nm for f in no_td_fits])}
    rows = [{"curve": f.curve, "hertz_radius_nm": f.hertz.radius_nm, "d_td_nm": f.d_nm,
             "d_no_td_nm": g.d_nm, "limit_displacement_nm": f.limit_displacement_nm,
             "max_h_over_d": f.max_h_over_d} for f, g in zip(td_fits, no_td_fits)]
    ctx.write_json("tungsten.json", rows)
    ctx.figure("fig5_tungsten.png", lambda: plot_measured_fits(td_fits + no_td_fits), dpi=120)
    source = f"fits to {radius.size} measured curves (data/tungsten)"
    ctx.compare("tungsten Hertz-equivalent radius at E* = 309.1 GPa (nm)",
                float(radius.mean()), 178.0, 0.05 * 178.0,
                f"mean over the {radius.size} reliable tests; published by "
                "micromechanics/indentationGUI for the same data", source)
    ctx.compare("tungsten bluntness d with TD (nm)", float(d["td"].mean()), None, None,
                f"paper's cap at h/d up to {max(f.max_h_over_d for f in td_fits):.1f},"
                " beyond its validity (h < d): see the exact tip in the README", source)
    ctx.compare("tungsten bluntness d without TD (nm)", float(d["no-td"].mean()), None, None,
                "without TD the fitted tip is blunter, as the paper found for LiF/KCl", source)
    spread = d["td"].std(ddof=1) if d["td"].size > 1 else 0.0
    ctx.notes.append(
        f"Tungsten: {len(curves)} tests read, {radius.size} reliable fits; d with TD "
        f"{d['td'].mean():.2f} +- {spread:.2f} nm, without TD {d['no-td'].mean():.2f} nm.")
