"""Steps on the dimensionless problem: the Hertz check, P0 at nu = 0.5, Table 1, Figs. 2-3.

Where a shipped converged table's stored error is below the comparison's tolerance (and
``from_scratch`` is off), the number comes from the table and its source says so;
otherwise, and for the fields of Fig. 3, the BEM runs.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..model import ModelValidityWarning, solve, td_epsilon
from ..model.table1 import (
    PAPER_P0_HALF,
    PAPER_TABLE1,
    TABLE1_POISSON,
    Table1Row,
    fit_power_law,
    table1,
)
from ..model.universal import table_for
from ..tips import BluntedBerkovich, Paraboloid
from .context import RunContext, table_source

__all__ = ["HERTZ_P0", "POISSONS", "step_hertz", "step_p0_half", "step_table1", "step_fig2",
           "step_fig3"]

#: Hertz: P0 of the paraboloid without TD, 2 sqrt(2) / (3 pi).
HERTZ_P0 = 2 * np.sqrt(2) / (3 * np.pi)
#: Poisson ratios of Fig. 2.
POISSONS = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)
#: Allowed relative error of b in Table 1 (8 % of b) and the share of it a table may use.
_B_TOLERANCE = 0.08
_TABLE_SHARE = 0.25


def _bem_source(solution) -> str:
    return (f"BEM, {solution.cells} x {solution.cells} cells (error estimate "
            f"{solution.error_estimate:.1e})")


def step_hertz(ctx: RunContext) -> None:
    tolerance = 6e-4 * HERTZ_P0
    source = None if ctx.from_scratch else table_source(table_for(Paraboloid()), 6e-4)
    if source:
        ours = float(table_for(Paraboloid())(0.1, 0.5))
    else:
        s = solve(Paraboloid(), 0.1, 0.5, tol=ctx.tol)
        ours, source = s.P0, _bem_source(s)
    ctx.compare("Hertz check P0 (paraboloid, nu = 0.5)", ours, HERTZ_P0, tolerance,
                "exact 2 sqrt(2)/(3 pi)", source)


def step_p0_half(ctx: RunContext) -> None:
    tip = BluntedBerkovich()
    table = table_for(tip)
    source = None if ctx.from_scratch else table_source(table, 0.015)
    if source:
        converged = table.P0_half
    else:
        s = solve(tip, 0.5, 0.5, tol=ctx.tol)
        converged, source = s.P0, _bem_source(s)
    paper_grid = solve(tip, 0.5, 0.5, grid="paper")
    ctx.compare(
        "P0 at nu = 0.5 (converged grid)", converged, PAPER_P0_HALF, 0.015 * PAPER_P0_HALF,
        f"grid-converged; the paper's 32 x 32 grid gives {paper_grid.P0:.4f} here, so the"
        " paper's 1.277 is a coarse-grid value (its node-based rectangle rule differs from"
        " our exact cell integrals)", source)
    ctx.compare("P0 at nu = 0.5 (paper's 32 x 32 grid)", paper_grid.P0, PAPER_P0_HALF,
                0.015 * PAPER_P0_HALF, "same grid as the paper, exact cell integrals",
                "BEM on the paper's grid")


def _table1_from_table(ctx: RunContext, h_over_d) -> tuple[list[Table1Row], str] | None:
    """Table 1 fitted to the shipped table's P0, if its error is small enough for b."""
    table = table_for(BluntedBerkovich())
    if table is None or ctx.from_scratch:
        return None
    h = np.asarray(h_over_d, dtype=float)
    values = {nu: np.asarray(table(h, nu), dtype=float) for nu in TABLE1_POISSON}
    smallest_excess = min(float(np.min(v - table.P0_half)) for v in values.values())
    largest = max(float(np.max(v)) for v in values.values())
    # An absolute P0 error e moves the fitted b by about e / (smallest excess fitted).
    allowed = _TABLE_SHARE * _B_TOLERANCE * smallest_excess / largest
    source = table_source(table, allowed)
    if source is None:
        return None
    rows = []
    for nu, p0 in values.items():
        b, chi, b_err, chi_err = fit_power_law(h, p0, table.P0_half)
        rows.append(Table1Row(float(nu), b, chi, b_err, chi_err, table.P0_half,
                              tuple(float(x) for x in h), tuple(float(x) for x in p0)))
    return rows, source + "; fitted over h/d = " + ", ".join(f"{x:g}" for x in h)


def step_table1(ctx: RunContext) -> None:
    found = _table1_from_table(ctx, ctx.table1_h)
    if found is not None:
        rows, source = found
        why = "converged P0; the paper's h/d set is not given and its grid is 32 x 32"
        ctx.results["table1_from_table"] = True
    else:
        rows = table1(h_over_d=ctx.table1_h, grid=ctx.table1_grid)
        source = (f"BEM, every solve on {ctx.table1_grid} x {ctx.table1_grid} cells (the "
                  "discretisation error largely cancels in the excess fitted)")
        why = ("same-grid BEM fit on a domain fitted to the contact; the paper's h/d set and "
               "grid (32 x 32 on [-6, 6]^2) differ")
        ctx.results["table1_from_table"] = False
    ctx.results["table1"] = rows
    ctx.write_json("table1.json", [r.to_dict() for r in rows])
    for r in rows:
        b, _, chi, _ = PAPER_TABLE1[r.poisson]
        ctx.compare(f"Table 1 b, nu = {r.poisson:.1f}", r.b, b, _B_TOLERANCE * b, why, source)
        ctx.compare(f"Table 1 chi, nu = {r.poisson:.1f}", r.chi, chi, 0.05, why, source)


def _node_points(table) -> dict:
    """The table's BEM nodes as (h/d, P0) per Poisson ratio of Table 1, for h/d <= 1."""
    points = {}
    for nu in TABLE1_POISSON:
        eps = float(td_epsilon(nu))
        h = (np.asarray(table.q) / eps) ** 2
        keep = (h > 0) & (h <= 1.0)
        points[nu] = (h[keep], np.asarray(table.P0)[keep])
    return points


def step_fig2(ctx: RunContext) -> None:
    from ..plotting import plot_p0_and_deviation

    table = table_for(BluntedBerkovich())
    h = np.linspace(0.01, 1.0, 200)
    if not ctx.figures:
        ctx.skip_figure("fig2.png")
    elif ctx.results.get("table1_from_table") and hasattr(table, "q"):
        ctx.notes.append("Fig. 2: the points are the shipped table's BEM nodes.")
        ctx.figure("fig2.png", lambda: plot_p0_and_deviation(
            h, {nu: table(h, nu) for nu in POISSONS}, table.P0_half,
            points=_node_points(table)))
    else:
        points = {r.poisson: (r.h_over_d, r.P0) for r in ctx.results.get("table1", [])}
        ctx.figure("fig2.png", lambda: plot_p0_and_deviation(
            h, {nu: table(h, nu) for nu in POISSONS}, table.P0_half, points=points))
    rows = {r.poisson: r for r in ctx.results.get("table1", [])}
    if ctx.from_scratch and 0.0 in rows and rows[0.0].h_over_d[-1] == 1.0:
        p0_1, p0_half = rows[0.0].P0[-1], rows[0.0].P0_half
        source = f"BEM, {ctx.table1_grid} x {ctx.table1_grid} cells (Table 1's solves)"
    else:
        p0_1, p0_half = float(table(1.0, 0.0)), table.P0_half
        source = table_source(table, 1e-3) or "shipped table"
    ctx.compare("dev at h = d, nu = 0 (eq. 8), per cent", 100 * (p0_1 - p0_half) / p0_1, 4.6,
                0.5, "paper: 'almost 5 %'; 4.6 % is eq. 8 with the paper's b = 0.0617",
                source)


def step_fig3(ctx: RunContext) -> None:
    from ..plotting import plot_deformed_surface

    tip = BluntedBerkovich()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelValidityWarning)
        td = solve(tip, 1.0, 0.0, tol=ctx.tol)
        no_td = solve(tip, 1.0, 0.0, tangential=False, tol=ctx.tol)
    ctx.figure("fig3.png", lambda: plot_deformed_surface(td, no_td, tip.gap, h_over_d=1.0,
                                                         poisson=0.0))
    ctx.compare("max tangential displacement / h at h = d, nu = 0", td.max_tangential_over_h,
                0.21, 0.015, "Hertz-like closed form 2/(3 pi) = 0.212 at the contact edge",
                _bem_source(td))
    ctx.compare("max interpenetration / h, without TD", no_td.max_interpenetration, None, None,
                "strain incompatibility of the model without TD (Fig. 3)", _bem_source(no_td))
    ctx.compare("max interpenetration / h, with TD", td.max_interpenetration, None, None,
                "second-order remainder of the linearised TD term (Appendix A)",
                _bem_source(td))
