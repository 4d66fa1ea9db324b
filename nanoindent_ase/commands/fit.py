"""``nanoindent fit FILE|DIR|GLOB ...``: bluntness (or, with a sphere, the modulus) of every
test, as a table; ``--out DIR`` writes ``fits.csv``, ``fits.json`` and a figure per test."""

from __future__ import annotations

import re

from ..cli import options as cli_options

__all__ = ["register", "run"]

#: ``--drift`` as the fits spell it.
_DRIFT: dict[str, bool | str] = {"auto": "auto", "on": True, "off": False}


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "fit", help="fit the tip bluntness d (TD and no-TD) or, for a sphere, E* to measured "
                    "loading curves: files, folders or globs")
    p.add_argument("inputs", nargs="+", metavar="FILE_DIR_OR_GLOB",
                   help="instrument files (xlsx, xls, hld, TriboScan txt, csv), folders or globs")
    p.add_argument("--material", help="sample material (name or MP JSON), e.g. W")
    p.add_argument("--reduced-modulus", type=cli_options.modulus_GPa("--reduced-modulus"),
                   dest="reduced_modulus",
                   help="reduced modulus E* in GPa (overrides the material's)")
    p.add_argument("--poisson", type=cli_options.poisson(),
                   help="sample Poisson ratio (default the material's, else the file's)")
    p.add_argument("--indenter", default=None, help="indenter preset (default diamond)")
    p.add_argument("--model", choices=("td", "no-td", "both"), default="both")
    p.add_argument("--method", choices=("global", "pointwise"), default="global")
    p.add_argument("--tip", default="berkovich",
                   help="berkovich (paper's cap), berkovich-exact, or sphere:R_nm "
                        "(with --fit-modulus)")
    p.add_argument("--fit-modulus", action="store_true", dest="fit_modulus",
                   help="fit E* (at the sphere's radius, or jointly with d)")
    p.add_argument("--test", action="append", default=None,
                   help="only curves with this name (repeatable), e.g. 'Test 3'")
    p.add_argument("--max-load-mN", "--max-load", type=float, dest="max_load",
                   help="end the elastic window at this load (mN)")
    p.add_argument("--start-depth-nm", type=float, dest="start_depth",
                   help="start the window this far past the surface (nm)")
    p.add_argument("--pop-in-threshold", type=float, dest="pop_in_threshold", default=10.0,
                   help="pop-in step threshold in local noise levels (default 10)")
    p.add_argument("--pop-in-min-nm", type=float, dest="pop_in_min", default=1.0,
                   help="smallest pop-in step (nm, default 1)")
    p.add_argument("--elastic-limit", choices=("auto", "pop-in", "hertz"), default="auto",
                   dest="elastic_limit",
                   help="what ends the elastic window: the first pop-in, or also the end of "
                        "the Hertzian range (yield without a pop-in); auto: hertz for a "
                        "sphere or paraboloid, pop-in otherwise")
    p.add_argument("--surface-method", default="auto", dest="surface_method",
                   choices=("auto", "threshold", "gradient", "extrapolate", "marker"))
    p.add_argument("--surface-depth-nm", type=float, dest="surface_depth",
                   help="the surface depth (nm, file's zero): overrides the detection")
    p.add_argument("--surface-index", type=int, dest="surface_index",
                   help="the surface row: overrides the detection")
    p.add_argument("--drift", choices=("auto", "on", "off"), default="auto",
                   help="thermal drift: auto follows the file's flag (default)")
    p.add_argument("--no-drift", action="store_true", help="same as --drift off")
    p.add_argument("--out", help="folder for fits.csv, fits.json and figures/")
    p.add_argument("--no-figures", action="store_true", help="with --out: no figure per test")
    p.add_argument("--plot", help="write a figure (png/pdf) of the fits (Fig. 5 style)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _collapse(messages) -> list:
    """One line per kind of message (numbers ignored), with how many tests raised it."""
    groups: dict = {}
    for m in messages:
        groups.setdefault(re.sub(r"\d+(\.\d+)?(e[-+]?\d+)?", "#", m), []).append(m)
    return [v[0] if len(v) == 1 else f"{v[0]} (and {len(v) - 1} more like it)"
            for v in groups.values()]


def _fmt(value, spec=".4g", width=10) -> str:
    return f"{'-':>{width}}" if value is None else f"{value:>{width}{spec}}"


def _text(result, args, elapsed) -> str:
    rows = result.rows
    lines = [f"{len(rows)} tests from {', '.join(args.inputs)}, {args.tip} tip "
             f"({elapsed:.2f} s)"]
    lines.append(f"  {'file':<28}{'test':<12}{'surface':>9}{'h0':>9}{'pop-in mN':>10}"
                 f"{'d_td':>9}{'+-':>7}{'d_no-td':>9}{'Hertz R':>9}{'E*':>9}  flags / error")
    for r in rows:
        name = r.file.rsplit("/", 1)[-1][:27]
        lines.append(
            f"  {name:<28}{r.test[:11]:<12}{_fmt(r.surface_nm, '.2f', 9)}"
            f"{_fmt(r.h0_nm, '.2f', 9)}{_fmt(r.pop_in_load_mN, '.3g', 10)}"
            f"{_fmt(r.d_td_nm, '.3f', 9)}{_fmt(r.d_td_err_nm, '.2g', 7)}"
            f"{_fmt(r.d_no_td_nm, '.3f', 9)}{_fmt(r.hertz_radius_nm, '.4g', 9)}"
            f"{_fmt(r.reduced_modulus_GPa, '.4g', 9)}  {r.flags or ''}"
            f"{(' ' + r.error) if r.error else ''}")
    s = result.summary
    lines.append(f"  {s['reliable']} reliable, {s['flagged']} flagged, {s['failed']} failed")
    for key, label, unit in (("d_td_nm", "d with TD", "nm"), ("d_no_td_nm", "d without TD", "nm"),
                             ("hertz_radius_nm", "Hertz R", "nm"),
                             ("reduced_modulus_GPa", "E*", "GPa")):
        st = s.get(key)
        if st:
            extra = ""
            if "between_test_std" in st:
                extra = (f"; per-test error {st['mean_error']:.3g}, between-test "
                         f"{st['between_test_std']:.3g}")
            sem = "" if st["sem"] is None else f", sem {st['sem']:.3g}"
            lines.append(f"  {label}: mean {st['mean']:.4g} {unit}, std {st['std']:.3g}{sem}"
                         f" over {st['n']}{extra}")
    lines += [f"  written: {f}" for f in result.files]
    return "\n".join(lines)


def run(args) -> None:
    import time

    from ..cli.output import check_output_path, emit
    from ..fitting import CurveOptions
    from ..fitting.batch import check_output_dir, fit_batch

    if args.material is None and args.reduced_modulus is None and not args.fit_modulus:
        raise ValueError("give --material, --reduced-modulus (with --poisson) or --fit-modulus")
    if args.material is None and args.poisson is None and not args.fit_modulus \
            and args.reduced_modulus is not None:
        raise ValueError("give --poisson with --reduced-modulus (it sets the TD term)")
    # "is not None": an empty --out or --plot is refused, not silently skipped (an empty
    # --out would be the current folder).
    if args.plot is not None:
        check_output_path(args.plot, "--plot", figure=True)
    if args.out is not None:
        if not args.out.strip():
            raise ValueError("--out: empty path")
        check_output_dir(args.out)
    models = ("td", "no-td") if args.model == "both" else (args.model,)
    drift = "off" if args.no_drift else args.drift
    options = CurveOptions(drift=_DRIFT[drift], max_load_mN=args.max_load,
                           start_depth_nm=args.start_depth, surface_method=args.surface_method,
                           surface_depth_nm=args.surface_depth, surface_index=args.surface_index,
                           pop_in_noise_factor=args.pop_in_threshold,
                           pop_in_min_jump_nm=args.pop_in_min,
                           elastic_limit=None if args.elastic_limit == "auto"
                           else args.elastic_limit)
    from ..tips import as_tip

    tip = as_tip(args.tip, "--tip")
    start = time.perf_counter()
    result = fit_batch(args.inputs, material=args.material,
                       reduced_modulus_GPa=args.reduced_modulus, poisson=args.poisson,
                       indenter=args.indenter, tip=tip,
                       tangential=tuple(m == "td" for m in models), method=args.method,
                       fit_modulus=args.fit_modulus, out=args.out, figures=not args.no_figures,
                       progress=not args.json, tests=args.test, keep_fits=bool(args.plot),
                       options=options)
    elapsed = time.perf_counter() - start
    if args.test and not result.rows:
        raise ValueError(f"no curve named {', '.join(args.test)} in {', '.join(args.inputs)}")
    if not result.rows:
        raise ValueError(f"no test found in {', '.join(args.inputs)}")
    if not any(r.status != "failed" for r in result.rows):
        errors = "; ".join(f"{r.test or r.file}: {r.error}" for r in result.rows[:5])
        raise ValueError(f"no curve could be fitted: {errors}")
    out = {"inputs": args.inputs, "tip": args.tip, "method": args.method, "models": models,
           "drift": drift, "options": options.to_dict(), **result.to_dict(), "seconds": elapsed,
           "warnings": _collapse(f for r in result.rows if r.error for f in [r.error])}
    if args.plot:
        from ..fitting.plots import plot_fits

        by_model = {t: [f[t] for f in result.fits if f.get(t) is not None
                        and hasattr(f[t], "pointwise")] for t in (m == "td" for m in models)}
        plot_fits(by_model, args.plot)
        out["plot"] = str(args.plot)
    emit(out, args.json, _text(result, args, elapsed))
