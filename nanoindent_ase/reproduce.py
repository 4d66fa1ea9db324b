"""One command reproduces the paper: its tables, figures and a side-by-side report.

``nanoindent reproduce --out DIR [--quick]`` writes Table 1, Figs. 2-6, Table 2, the
modulus bias and ``report.md`` with every number beside the paper's. ``--quick`` uses
coarser grids and fewer points (under 30 s); the full run uses converged grids.
"""

from __future__ import annotations

import json
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .materials import Indenter
from .model.contact import ModelValidityWarning, solve
from .model.curves import modulus_bias
from .model.table1 import PAPER_P0_HALF, PAPER_TABLE1, table1
from .model.universal import load_table
from .tips import BluntedBerkovich, Paraboloid

__all__ = ["reproduce", "Comparison", "ReproductionReport"]

HERTZ_P0 = 2 * np.sqrt(2) / (3 * np.pi)
#: The paper's Table 2: sample -> (d with TD, d without TD, deviation %).
PAPER_TABLE2 = {"LiF": (31.7, 33.4, 5.1), "KCl": (31.5, 32.9, 4.3)}
PAPER_SAMPLES = {"LiF": "LiF-paper", "KCl": "KCl-paper"}
POISSONS = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)


@dataclass(frozen=True)
class Comparison:
    """One reproduced number beside the paper's."""

    quantity: str
    ours: float
    paper: float | None
    tolerance: float | None  # allowed |ours - paper| (absolute), None if not compared
    why: str = ""

    @property
    def difference(self) -> float | None:
        return None if self.paper is None else self.ours - self.paper

    @property
    def within_tolerance(self) -> bool | None:
        if self.paper is None or self.tolerance is None:
            return None
        return bool(abs(self.ours - self.paper) <= self.tolerance)


@dataclass(frozen=True)
class ReproductionReport:
    out_dir: Path
    comparisons: tuple
    files: tuple
    seconds: float
    quick: bool
    notes: tuple = field(default=())

    def to_dict(self) -> dict:
        return {
            "out_dir": str(self.out_dir), "quick": self.quick, "seconds": self.seconds,
            "files": list(self.files),
            "comparisons": [
                {"quantity": c.quantity, "ours": c.ours, "paper": c.paper,
                 "difference": c.difference, "tolerance": c.tolerance,
                 "within_tolerance": c.within_tolerance, "why": c.why}
                for c in self.comparisons
            ],
        }


def _save(ctx, fig, name):
    from .plotting import save_figure

    save_figure(fig, ctx["out"] / name, dpi=110, bbox_inches=None)
    ctx["files"].append(name)


# -- steps --------------------------------------------------------------------------------

def _step_hertz(ctx):
    s = solve(Paraboloid(), 0.1, 0.5, tol=ctx["tol"])
    ctx["comparisons"].append(Comparison(
        "Hertz check P0 (paraboloid, nu = 0.5)", s.P0, HERTZ_P0, 2e-4 * HERTZ_P0 * 3,
        f"exact 2 sqrt(2)/(3 pi); BEM error estimate {s.error_estimate:.1e}"))


def _step_table1(ctx):
    rows = table1(h_over_d=ctx["table1_h"], grid=ctx["table1_grid"])
    ctx["table1"] = rows
    out = ctx["out"] / "table1.json"
    out.write_text(json.dumps([r.to_dict() for r in rows], indent=1))
    ctx["files"].append(out.name)
    why = (f"same-grid BEM fit ({ctx['table1_grid']} cells per side on a domain fitted to the"
           f" contact) over h/d = {', '.join(f'{h:g}' for h in ctx['table1_h'])}; the paper's"
           " h/d set and grid (32 x 32 on [-6, 6]^2) differ")
    for r in rows:
        b, b_err, chi, chi_err = PAPER_TABLE1[r.poisson]
        ctx["comparisons"].append(Comparison(f"Table 1 b, nu = {r.poisson:.1f}", r.b, b,
                                             0.08 * b, why))
        ctx["comparisons"].append(Comparison(f"Table 1 chi, nu = {r.poisson:.1f}", r.chi, chi,
                                             0.05, why))
    converged = solve(BluntedBerkovich(), 0.5, 0.5, tol=ctx["tol"])
    paper_grid = solve(BluntedBerkovich(), 0.5, 0.5, grid="paper")
    ctx["comparisons"].append(Comparison(
        "P0 at nu = 0.5 (converged grid)", converged.P0, PAPER_P0_HALF, 0.015 * PAPER_P0_HALF,
        f"grid-converged (error estimate {converged.error_estimate:.1e}); the paper's 32 x 32"
        f" grid gives {paper_grid.P0:.4f} here, so the paper's 1.277 is a coarse-grid value"
        " (its node-based rectangle rule differs from our exact cell integrals)"))
    ctx["comparisons"].append(Comparison(
        "P0 at nu = 0.5 (paper's 32 x 32 grid)", paper_grid.P0, PAPER_P0_HALF,
        0.015 * PAPER_P0_HALF, "same grid as the paper, exact cell integrals"))


def _step_fig2(ctx):
    from .plotting import plot_p0_and_deviation

    table = load_table("berkovich")
    h = np.linspace(0.01, 1.0, 200)
    points = {r.poisson: (r.h_over_d, r.P0) for r in ctx.get("table1", [])}
    fig = plot_p0_and_deviation(h, {nu: table(h, nu) for nu in POISSONS}, table.P0_half,
                                points=points)
    _save(ctx, fig, "fig2.png")
    dev_1 = float((table(1.0, 0.0) - table.P0_half) / table(1.0, 0.0))
    ctx["comparisons"].append(Comparison(
        "dev at h = d, nu = 0 (eq. 8), per cent", 100 * dev_1, 4.6, 0.5,
        "paper: 'almost 5 %'; 4.6 % is eq. 8 with the paper's b = 0.0617"))


def _step_fig3(ctx):
    from .plotting import plot_deformed_surface

    tip = BluntedBerkovich()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelValidityWarning)
        td = solve(tip, 1.0, 0.0, tol=ctx["tol"])
        no_td = solve(tip, 1.0, 0.0, tangential=False, tol=ctx["tol"])
    _save(ctx, plot_deformed_surface(td, no_td, tip.gap, h_over_d=1.0, poisson=0.0), "fig3.png")
    ctx["comparisons"].append(Comparison(
        "max tangential displacement / h at h = d, nu = 0", td.max_tangential_over_h, 0.21, 0.015,
        "Hertz-like closed form 2/(3 pi) = 0.212 at the contact edge"))
    ctx["comparisons"].append(Comparison(
        "max interpenetration / h, without TD", no_td.max_interpenetration, None, None,
        "strain incompatibility of the model without TD (Fig. 3)"))
    ctx["comparisons"].append(Comparison(
        "max interpenetration / h, with TD", td.max_interpenetration, None, None,
        "second-order remainder of the linearised TD term (Appendix A)"))


def _paper_curves(ctx):
    from .indentation import load_curve

    curves = {}
    depths = np.geomspace(1.0, 30.0, 18)
    for sample, name in PAPER_SAMPLES.items():
        d = PAPER_TABLE2[sample][0]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ModelValidityWarning)
            curves[sample] = {
                tangential: load_curve(name, bluntness_nm=d, depth_nm=depths,
                                       indenter=Indenter.paper(), tangential=tangential)
                for tangential in (True, False)
            }
    return curves


def _step_fig4_6(ctx):
    from .plotting import plot_paper_curves

    curves = ctx.setdefault("curves", _paper_curves(ctx))
    pairs = {sample: (pair[True], pair[False]) for sample, pair in curves.items()}
    _save(ctx, plot_paper_curves(pairs), "fig4_6.png")


def _step_bias(ctx):
    rows = []
    for sample, name in PAPER_SAMPLES.items():
        from .materials import get_material

        nu = get_material(name).poisson_vrh
        bias = modulus_bias(nu, 1.0)
        rows.append({"sample": sample, "poisson": nu, **bias.to_dict()})
        ctx["comparisons"].append(Comparison(
            f"modulus bias E_TD/E_noTD (eq. 12), {sample}", bias.ratio_eq12,
            1 - _paper_b(nu), 0.005, "eq. 12 with our b(nu) against the paper's b(nu)"))
        ctx["comparisons"].append(Comparison(
            f"modulus bias from BEM stiffness, {sample} (h_max = d)", bias.ratio_bem,
            bias.ratio_eq12, 0.02, "direct stiffness ratio vs eq. 12's expansion"))
    path = ctx["out"] / "modulus_bias.json"
    path.write_text(json.dumps(rows, indent=1))
    ctx["files"].append(path.name)


def _paper_b(nu: float) -> float:
    nus = np.array(sorted(PAPER_TABLE1) + [0.5])
    bs = np.array([PAPER_TABLE1[n][0] for n in sorted(PAPER_TABLE1)] + [0.0])
    return float(np.interp(nu, nus, bs))


def _step_table2_fig5(ctx):
    """Table 2's effect: curves made by the TD model, fitted with and without TD (Fig. 5)."""
    from .fitting import fit_bluntness
    from .indentation import load_curve
    from .plotting import plot_bluntness_vs_depth, save_figure

    depths = np.arange(7.5, 25.01, 0.5 if not ctx["quick"] else 2.5)  # the paper's fit range
    series, rows = [], []
    for sample, name in PAPER_SAMPLES.items():
        d_td, d_no_td, _ = PAPER_TABLE2[sample]
        curve = load_curve(name, bluntness_nm=d_td, depth_nm=depths, indenter=Indenter.paper())
        fits = {}
        for model in ("td", "no-td"):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ModelValidityWarning)
                fits[model] = fit_bluntness((curve.depth_nm, curve.load_mN), name,
                                            indenter=Indenter.paper(), model=model,
                                            method="pointwise", fit_contact=False,
                                            contact_nm=0.0)
            pw = fits[model].pointwise
            series.append({"depth_nm": pw.depth_nm, "bluntness_nm": pw.d_nm,
                           "tangential": model == "td", "group": sample,
                           "label": f"{sample}, {'with' if model == 'td' else 'without'} TD"})
        ours_dev = 100 * (fits["no-td"].d_nm - fits["td"].d_nm) / fits["no-td"].d_nm
        growth = fits["no-td"].pointwise.growth
        rows.append({"sample": sample, "d_td_nm": fits["td"].d_nm,
                     "d_no_td_nm": fits["no-td"].d_nm, "deviation_percent": ours_dev,
                     "no_td_pointwise_growth": growth,
                     "td_pointwise_growth": fits["td"].pointwise.growth})
        why = ("pointwise d_i matched within 0.5 % at 7.5-25 nm and averaged over the plateau, "
               "as in the paper; the curve itself is made by our TD model at the paper's d, so "
               "the difference tests the TD effect, not the measurement")
        ctx["comparisons"] += [
            Comparison(f"Table 2 d without TD, {sample} (nm)", fits["no-td"].d_nm, d_no_td,
                       0.015 * d_no_td, why),
            Comparison(f"Table 2 deviation, {sample} (%)", ours_dev,
                       100 * (d_no_td - d_td) / d_no_td, 1.0,
                       "the paper's column 'Deviation' is (d_noTD - d_TD)/d_noTD"),
            Comparison(f"Fig. 5 growth of pointwise d without TD over 7.5-25 nm, {sample}",
                       growth, None, None, "grows without TD (paper's Fig. 5)"),
            Comparison(f"Fig. 5 growth of pointwise d with TD over 7.5-25 nm, {sample}",
                       fits["td"].pointwise.growth, 0.0, 0.005,
                       "flat with TD: the curve was made by the same model"),
        ]
    path = ctx["out"] / "table2.json"
    path.write_text(json.dumps(rows, indent=1))
    ctx["files"].append(path.name)
    fig = plot_bluntness_vs_depth(series, title="Pointwise bluntness of TD-made curves (Fig. 5)")
    save_figure(fig, ctx["out"] / "fig5.png")
    ctx["files"].append("fig5.png")


def _step_tungsten(ctx):
    """The real tungsten calibration: Hertz radius and the bluntness with and without TD."""
    from .fitting import fit_bluntness
    from .fitting.plots import plot_fits
    from .io import read_curves
    from .resources import TUNGSTEN_XLSX, data_path

    curves = read_curves(data_path(*TUNGSTEN_XLSX))
    if ctx["quick"]:
        curves = curves[:3]
    fits = {"td": [], "no-td": []}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # h/d ~ 3-4, beyond the cap: noted in the report
        for curve in curves:
            for model in fits:
                fit = fit_bluntness(curve, reduced_modulus_GPa=309.1, poisson=0.28,
                                    model=model)
                if fit.pop_in_load_mN is not None:  # test 10 has no pop-in: not Hertz-like
                    fits[model].append(fit)
    radius = np.array([f.hertz.radius_nm for f in fits["td"]])
    d = {m: np.array([f.d_nm for f in fs]) for m, fs in fits.items()}
    rows = [{"curve": f.curve, "hertz_radius_nm": f.hertz.radius_nm, "d_td_nm": f.d_nm,
             "d_no_td_nm": g.d_nm, "limit_displacement_nm": f.limit_displacement_nm,
             "max_h_over_d": f.max_h_over_d} for f, g in zip(fits["td"], fits["no-td"])]
    path = ctx["out"] / "tungsten.json"
    path.write_text(json.dumps(rows, indent=1))
    ctx["files"].append(path.name)
    plot_fits(fits, ctx["out"] / "fig5_tungsten.png")
    ctx["files"].append("fig5_tungsten.png")
    ctx["comparisons"] += [
        Comparison("tungsten Hertz-equivalent radius at E* = 309.1 GPa (nm)",
                   float(radius.mean()), 178.0, 0.05 * 178.0,
                   f"mean over {radius.size} tests with a pop-in; published by "
                   "micromechanics/indentationGUI for the same data"),
        Comparison("tungsten bluntness d with TD (nm)", float(d["td"].mean()), None, None,
                   f"paper's cap at h/d up to {max(f.max_h_over_d for f in fits['td']):.1f},"
                   " beyond its validity (h < d): see the exact tip in the README"),
        Comparison("tungsten bluntness d without TD (nm)", float(d["no-td"].mean()), None, None,
                   "without TD the fitted tip is blunter, as the paper found for LiF/KCl"),
    ]
    ctx["notes"].append(
        f"Tungsten: {len(curves)} tests read, {radius.size} with a pop-in fitted; d with TD "
        f"{d['td'].mean():.2f} +- {d['td'].std(ddof=1) if d['td'].size > 1 else 0:.2f} nm, "
        f"without TD {d['no-td'].mean():.2f} nm.")


def _write_report(ctx, seconds):
    lines = [
        "# Reproduction of the refined blunted-Berkovich TD model",
        "",
        f"Generated by `nanoindent reproduce{' --quick' if ctx['quick'] else ''}` in "
        f"{seconds:.1f} s.",
        "",
        "| quantity | ours | paper | difference | within tolerance | why it differs |",
        "|---|---|---|---|---|---|",
    ]
    for c in ctx["comparisons"]:
        paper = "" if c.paper is None else f"{c.paper:.4g}"
        diff = "" if c.difference is None else f"{c.difference:+.3g}"
        ok = {True: "yes", False: "NO", None: ""}[c.within_tolerance]
        lines.append(f"| {c.quantity} | {c.ours:.4g} | {paper} | {diff} | {ok} | {c.why} |")
    lines += ["", "## Figures", ""]
    for name in ctx["files"]:
        if name.endswith(".png"):
            lines += [f"![{name}]({name})", ""]
    lines += ["## Notes", ""] + [f"- {n}" for n in ctx["notes"]]
    path = ctx["out"] / "report.md"
    path.write_text("\n".join(lines) + "\n")
    ctx["files"].append(path.name)


STEPS = (
    ("Hertz check", _step_hertz),
    ("Table 1", _step_table1),
    ("Fig. 2", _step_fig2),
    ("Fig. 3", _step_fig3),
    ("Figs. 4 and 6", _step_fig4_6),
    ("modulus bias", _step_bias),
    ("Table 2 and Fig. 5", _step_table2_fig5),
    ("tungsten", _step_tungsten),
)


def reproduce(out_dir="results", *, quick: bool = False, from_scratch: bool = False,
              progress: bool = True, extra_steps=()) -> ReproductionReport:
    """Run every step and write the files into ``out_dir``."""
    start = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ctx = {
        "out": out, "quick": quick, "files": [], "comparisons": [], "notes": [],
        "tol": 3e-4 if quick else 5e-5,
        "table1_grid": 48 if quick else 128,
        "table1_h": (0.1, 0.3, 0.6, 1.0) if quick else tuple(np.round(np.linspace(0.1, 1, 10), 3)),
    }
    steps = list(STEPS) + list(extra_steps)
    iterator = steps
    if progress:
        from tqdm.auto import tqdm

        iterator = tqdm(steps, desc="reproduce", unit="step")
    import matplotlib

    from .plotting import PAPER_STYLE

    for name, step in iterator:
        if progress:
            iterator.set_postfix_str(name)
        with matplotlib.rc_context(PAPER_STYLE):
            step(ctx)
    _write_report(ctx, time.perf_counter() - start)
    return ReproductionReport(out, tuple(ctx["comparisons"]), tuple(ctx["files"]),
                              time.perf_counter() - start, quick, tuple(ctx["notes"]))


