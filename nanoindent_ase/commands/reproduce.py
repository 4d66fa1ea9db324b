"""``nanoindent reproduce``: the paper's tables and figures and a side-by-side report."""

from __future__ import annotations

__all__ = ["register", "run"]


def run(args) -> None:
    from ..cli.output import check_output_path, emit
    from ..reproduce import reproduce

    out_dir = check_output_path(args.out, "--out", folder=True)
    report = reproduce(out_dir, quick=args.quick, from_scratch=args.from_scratch,
                       figures=args.figures, progress=not args.json)
    failed = [c.quantity for c in report.comparisons if c.within_tolerance is False]
    text = (f"wrote {len(report.files)} files to {report.out_dir} in {report.seconds:.1f} s; "
            f"{len(report.comparisons)} numbers compared with the paper"
            + (f"; outside tolerance: {', '.join(failed)}" if failed else ""))
    emit(report.to_dict(), args.json, text)


def register(subparsers) -> None:
    p = subparsers.add_parser("reproduce", help="reproduce the paper's tables and figures")
    # A str, not a Path: Path("") is ".", so `--out ""` (an unset shell variable) would
    # write into the current folder instead of reaching check_output_path's empty check.
    p.add_argument("--out", default="results", help="output folder")
    p.add_argument("--quick", action="store_true",
                   help="every number of the report at less cost: the same shipped converged "
                        "tables as a full run where their stored error is below the "
                        "comparison's tolerance; Fig. 3's BEM fields to 3e-4 (not 1e-4); "
                        "Table 2 fitted at 8 depths (not 36); 3 of the 14 tungsten tests; "
                        "and no figures (the report lists them; add --figures to draw them); "
                        "with --from-scratch, every BEM solve to 3e-4 and Table 1 at 4 "
                        "depths on 48 x 48 cells")
    p.add_argument("--from-scratch", action="store_true",
                   help="recompute every BEM number instead of using the shipped converged "
                        "tables where their stored error is below the comparison's tolerance")
    drawing = p.add_mutually_exclusive_group()
    drawing.add_argument("--figures", dest="figures", action="store_true", default=None,
                         help="draw the figures with --quick too")
    drawing.add_argument("--no-figures", dest="figures", action="store_false",
                         help="skip drawing the figures (the same numbers and tables; the "
                              "report lists the figures left out)")
    p.add_argument("--json", action="store_true", help="print the report as one JSON object")
    p.set_defaults(func=run)
