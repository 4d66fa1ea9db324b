"""``nanoindent calibrate FILE... --modulus-GPa 72 --poisson 0.18 --out calib.json``.

Frame compliance and tip-area function from reference tests of known modulus (see
:func:`nanoindent_ase.oliverpharr.calibrate`); with ``--plots`` the 1/S against
1/sqrt(P) plot and the area function beside the JSON.
"""

from __future__ import annotations

from ..cli import options

__all__ = ["register", "run"]


def register(subparsers) -> None:
    """Add the ``calibrate`` subcommand."""
    p = subparsers.add_parser(
        "calibrate", help="frame compliance and area function from a reference (fused silica)")
    p.add_argument("files", nargs="+", metavar="FILE", help="reference instrument files")
    p.add_argument("--modulus-GPa", dest="modulus_GPa", type=options.modulus_GPa("--modulus-GPa"),
                   required=True, help="reference Young's modulus (GPa), e.g. 72")
    p.add_argument("--poisson", type=options.poisson(), required=True,
                   help="reference Poisson ratio, e.g. 0.18")
    p.add_argument("--out", required=True, help="calibration JSON to write")
    p.add_argument("--n-terms", dest="n_terms", type=options.integer("--n-terms", minimum=1,
                   maximum=8), default=3, help="terms of the area function (default 3)")
    p.add_argument("--c0", type=options.number("--c0", positive=True),
                   help="hold C0 at this value (e.g. 24.5); free by default")
    p.add_argument("--gamma", default="refined", help="refined (default), hbp, or a number")
    p.add_argument("--bluntness-nm", dest="bluntness_nm", type=options.length_nm("--bluntness-nm"),
                   help="tip bluntness d for the refined gamma")
    p.add_argument("--compliance-method", dest="compliance_method", default="stiffness",
                   choices=("stiffness", "iterative"), help="which frame compliance is applied")
    p.add_argument("--allow-negative-compliance", action="store_true",
                   help="apply a negative fitted compliance (otherwise reported, 0 used)")
    p.add_argument("--min-depth-nm", dest="min_depth_nm", default=None,
                   type=options.length_nm("--min-depth-nm", allow_zero=True),
                   help="leave out shallower points (default 1 %% of the deepest)")
    p.add_argument("--plots", action="store_true", help="also write the calibration figures")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> None:
    """Calibrate and write the JSON (and figures)."""
    from ..cli.output import atomic_output, check_output_path, emit
    from ..oliverpharr import OliverPharrOptions, calibrate
    from .op import check_files

    check_files(args.files)
    options = OliverPharrOptions(gamma=args.gamma, bluntness_nm=args.bluntness_nm)
    out = check_output_path(args.out, "--out", suffixes=(".json",))
    calibration = calibrate(list(args.files), modulus_GPa=args.modulus_GPa, poisson=args.poisson,
                            options=options, n_terms=args.n_terms, C0=args.c0,
                            compliance_method=args.compliance_method,
                            allow_negative_compliance=args.allow_negative_compliance,
                            min_depth_nm=args.min_depth_nm)
    with atomic_output(out) as tmp:
        calibration.to_json(tmp)
    written = [str(out)]
    if args.plots:
        from ..oliverpharr.plots import area_figure, compliance_figure
        from ..plotting.save import save_figure

        for name, figure in (("compliance", compliance_figure), ("area", area_figure)):
            target = out.with_name(f"{out.stem}_{name}.png")
            save_figure(figure(calibration), target)
            written.append(str(target))
    payload = calibration.to_dict(points=False)
    payload["written"] = written
    emit(payload, args.json, calibration.report() + "\nwrote " + ", ".join(written))
