"""``nanoindent solve``: the dimensionless problem (eq. 15) at one depth."""

from __future__ import annotations

from ..cli import options

__all__ = ["register", "run", "TIP_HELP"]

#: The tip names of :func:`nanoindent_ase.tips.tip_from_name` (kept here so the parser
#: does not import the tips; a test checks it against ``TIP_NAMES``).
TIP_HELP = ("berkovich (the paper's cap, default), berkovich-exact, berkovich-ideal, vickers, "
            "cube-corner, cone:HALF_ANGLE_DEG, sphere, sphere:R_nm, paraboloid, "
            "paraboloid:R_nm")


def run(args) -> None:
    from ..cli.output import emit
    from ..model import solve
    from ..tips import tip_from_name

    tip = tip_from_name(args.tip)
    solution = solve(tip, args.h_over_d, args.poisson, tangential=not args.no_tangential,
                     grid=args.grid, tol=args.tol)
    summary = solution.summary()
    if hasattr(tip, "family_report"):
        summary.update(tip.family_report(solution))
    text = (
        f"{tip.label()}  h/d = {solution.h_over_d:g}  nu = {solution.poisson:g}  "
        f"{'with' if solution.tangential else 'without'} TD\n"
        f"  P0 = {solution.P0:.6f}  (relative error estimate {solution.error_estimate:.1e}, "
        f"extrapolated {solution.P0_extrapolated:.6f})\n"
        f"  max |u|/h = {solution.max_tangential_over_h:.4f}  "
        f"max interpenetration/h = {solution.max_interpenetration:.4f}\n"
        f"  grid {solution.cells} x {solution.cells} on [-{solution.half_width:.3g}, "
        f"{solution.half_width:.3g}]^2, {solution.iterations} Newton iterations, "
        f"{solution.seconds:.3f} s"
    )
    emit(summary, args.json, text)


def register(subparsers) -> None:
    p = subparsers.add_parser("solve", help="solve the dimensionless problem (eq. 15) at one "
                                            "depth")
    p.add_argument("--tip", default="berkovich", help="tip: " + TIP_HELP)
    p.add_argument("--h-over-d", type=options.number("--h-over-d", positive=True),
                   default=1.0,
                   help="depth over the tip's length (bluntness d, radius R); ignored by "
                        "self-similar tips")
    p.add_argument("--poisson", type=options.poisson(), required=True,
                   help="Poisson ratio of the sample")
    p.add_argument("--no-tangential", action="store_true", help="model without TD")
    p.add_argument("--grid", type=options.grid(), default="auto",
                   help="auto, paper or cells per side")
    p.add_argument("--tol", type=options.tol(), default=1e-4,
                   help="relative tolerance on P0 (auto grid)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)
