"""``nanoindent curve``: the elastic loading curve P(h) of a sample (nm, mN).

A thin layer over :func:`nanoindent_ase.indentation.load_curve`. Output paths (``--csv``,
``--plot``) are checked, and their folders created, before the curve is computed; the
files are written whole or not at all.
"""

from __future__ import annotations

from ..cli import options
from .modulus import add_sample_options, surface_normal

__all__ = ["register", "run"]

_METHODS = ("auto", "table", "formula", "bem", "paper")


def _compute(args, tip):
    """The curve, with model-validity warnings collected as notes."""
    import warnings

    from ..indentation import load_curve
    from ..model import ModelValidityWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        curve = load_curve(args.material, bluntness_nm=args.bluntness_nm,
                           depth_nm=args.max_depth_nm, indenter=args.indenter,
                           tangential=not args.no_tangential, method=args.method, tip=tip,
                           tol=args.tol, n_points=args.n_points,
                           surface_normal=surface_normal(args.normal))
    notes = []
    for w in caught:
        if issubclass(w.category, ModelValidityWarning):
            notes.append(str(w.message))
        else:  # numerical and other warnings stay on stderr
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return curve, list(dict.fromkeys(notes))


def run(args) -> None:
    from ..cli.output import atomic_output, check_output_path, emit
    from ..tips import tip_from_name

    csv = check_output_path(args.csv, "--csv") if args.csv is not None else None
    plot = check_output_path(args.plot, "--plot", figure=True) if args.plot is not None \
        else None
    surface_normal(args.normal)  # refused before the work
    tip = tip_from_name(args.tip)
    if args.bluntness_nm is None and tip.has_length_parameter \
            and tip.characteristic_length_nm(None) is None:
        raise ValueError(f"--bluntness-nm is required for the {tip.label()} tip "
                         "(the paper found 31.7 nm with LiF, 31.5 nm with KCl)")
    curve, notes = _compute(args, tip)
    out = curve.to_dict()
    out["warnings"] = list(dict.fromkeys([*out.get("warnings", []), *notes]))
    if csv is not None:
        with atomic_output(csv) as tmp:
            curve.to_csv(tmp)
        out["csv"] = str(csv)
    if plot is not None:
        from ..plotting import plot_load_curves, save_figure

        save_figure(plot_load_curves([curve], loglog=True, deviation=False), plot)
        out["plot"] = str(plot)
    lines = [
        f"{curve.material} under {curve.indenter} {curve.tip} tip, d = {curve.bluntness_nm} nm, "
        f"{'with' if curve.tangential else 'without'} TD",
        f"  E* = {curve.reduced_modulus_GPa:.4g} GPa, nu = {curve.poisson:.4g}, "
        f"method {curve.method} (relative error {curve.error_estimate:.1e})",
    ]
    if csv is None:  # with --csv the table is in the file
        lines.append("   depth_nm     load_mN   stiffness_mN_per_nm")
        n = len(curve.depth_nm)
        rows = sorted(set(range(0, n, max(1, n // 10))) | {n - 1})
        lines += [f"  {curve.depth_nm[i]:9.4g}  {curve.load_mN[i]:10.5g}  "
                  f"{curve.stiffness_mN_per_nm[i]:12.5g}" for i in rows]
    lines += [f"  {key} written to {out[key]}" for key in ("csv", "plot") if key in out]
    lines += [f"  note: {note}" for note in out["warnings"]]
    emit(out, args.json, "\n".join(lines))


def register(subparsers) -> None:
    p = subparsers.add_parser("curve", help="elastic loading curve P(h) of a sample (nm, mN)")
    add_sample_options(p)
    p.add_argument("--bluntness-nm", type=options.length_nm("--bluntness-nm"),
                   help="tip bluntness d in nm (paper: 31.7 for LiF, 31.5 for KCl)")
    p.add_argument("--max-depth-nm", type=options.length_nm("--max-depth-nm"), required=True,
                   help="deepest point, nm")
    p.add_argument("--n-points", type=options.n_points(), default=50,
                   help="number of depths (at least 2)")
    p.add_argument("--no-tangential", action="store_true",
                   help="model without tangential displacements")
    p.add_argument("--tip", default="berkovich",
                   help="berkovich (paper's cap), berkovich-exact, paraboloid, sphere:R_nm, ...")
    p.add_argument("--method", choices=_METHODS, default="auto",
                   help="how P0 is computed (auto picks the cheapest that meets --tol)")
    p.add_argument("--tol", type=options.tol(), default=1e-4, help="relative tolerance of P0")
    p.add_argument("--csv", metavar="FILE", help="write depth, load, stiffness, P0 to FILE")
    p.add_argument("--plot", metavar="FILE.png", help="log-log plot of the curve")
    p.set_defaults(func=run)
