"""``nanoindent table1``: recompute the paper's Table 1 (b, chi for nu = 0 ... 0.4) by BEM."""

from __future__ import annotations

from ..cli import options

__all__ = ["register", "run"]


def run(args) -> None:
    from ..cli.output import emit
    from ..model.table1 import PAPER_TABLE1, table1

    kwargs = {"grid": args.grid, "progress": not args.json}
    if args.h_over_d:
        kwargs["h_over_d"] = tuple(args.h_over_d)
    rows = table1(**kwargs)
    out = [
        {"poisson": r.poisson, "b": r.b, "chi": r.chi, "b_err": r.b_err, "chi_err": r.chi_err,
         "P0_half": r.P0_half}
        for r in rows
    ]
    lines = ["  nu    1e2*b (paper)        10*chi (paper)"]
    nan = float("nan")
    for r in rows:
        pb, _, pc, _ = PAPER_TABLE1.get(r.poisson, (nan, 0, nan, 0))
        lines.append(
            f"  {r.poisson:.1f}  {100 * r.b:5.2f}+-{100 * r.b_err:.2f} ({100 * pb:.2f})"
            f"   {10 * r.chi:5.2f}+-{10 * r.chi_err:.2f} ({10 * pc:.2f})"
        )
    lines.append(f"  P0(nu=0.5) = {rows[0].P0_half:.4f} (paper 1.277)")
    emit(out, args.json, "\n".join(lines))


def register(subparsers) -> None:
    p = subparsers.add_parser("table1", help="recompute the paper's Table 1 (b, chi for "
                                             "nu = 0 ... 0.4)")
    p.add_argument("--grid", type=options.grid(), default=128,
                   help="cells per side of every solve (default 128), auto or paper")
    p.add_argument("--h-over-d", type=options.number("--h-over-d", positive=True), nargs="+",
                   help="depths of the fit (default 0.1 ... 1)")
    p.add_argument("--json", action="store_true", help="print one JSON list")
    p.set_defaults(func=run)
