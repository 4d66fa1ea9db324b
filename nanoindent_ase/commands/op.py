"""``nanoindent op FILE... --out DIR``: Oliver-Pharr modulus and hardness of every cycle.

Writes ``op.csv`` (one row per cycle, failures as rows with their error), ``op.json``
(rows, CSM profiles, warnings, settings), ``op_profiles.csv`` where the files have CSM
stiffness, and figures (``unloading_<test>.png`` for each test with ``--plots``, and
``E_H.png``). Output paths are checked before the work.
"""

from __future__ import annotations

from ..cli import options

__all__ = ["register", "run"]

#: ``--drift`` choices as the ``drift`` option.
_DRIFT: dict[str, bool | str] = {"off": False, "auto": "auto", "on": True}


def register(subparsers) -> None:
    """Add the ``op`` subcommand."""
    p = subparsers.add_parser(
        "op", help="Oliver-Pharr E and H of every unloading cycle (and CSM profiles)")
    p.add_argument("files", nargs="+", metavar="FILE", help="instrument files")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--poisson", type=options.poisson(), required=True,
                   help="sample Poisson ratio")
    p.add_argument("--calibration", help="calibration JSON from 'nanoindent calibrate'")
    p.add_argument("--area", help="area coefficients C0,C1,... (nm units), e.g. 24.5,500")
    p.add_argument("--frame-compliance", dest="frame_compliance",
                   type=options.number("--frame-compliance"), help="frame compliance (nm/mN)")
    p.add_argument("--gamma", default="refined",
                   help="refined (the package's model, default), hbp, or a number (1 = none)")
    p.add_argument("--bluntness-nm", dest="bluntness_nm", type=options.length_nm("--bluntness-nm"),
                   help="tip bluntness d: refined gamma of the blunted Berkovich at hc/d")
    p.add_argument("--epsilon", default="0.75", help="0.75 or auto (Pharr-Bolshakov from m)")
    p.add_argument("--fit-range", dest="fit_range", default="0.2,0.95",
                   help="fitted fraction of Pmax, low,high (default 0.2,0.95)")
    p.add_argument("--creep-correction", action="store_true",
                   help="apply the Feng-Ngan creep term to 1/S (it is flagged either way)")
    p.add_argument("--drift", choices=("off", "auto", "on"), default="off",
                   help="thermal drift: off (file depths, default), auto (file flag), on")
    p.add_argument("--plots", action="store_true", help="also write a figure per test")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _floats(text: str, option: str) -> list[float]:
    try:
        values = [float(x) for x in str(text).split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"{option} must be comma-separated numbers, got {text!r}") from None
    if not values:
        raise ValueError(f"{option} must be comma-separated numbers, got {text!r}")
    return values


def check_files(paths) -> None:
    """Every FILE exists and is a file (a folder is named as one: op takes files)."""
    import os

    for path in paths:
        if os.path.isdir(path):
            raise ValueError(f"FILE {path}: is a folder; give the instrument files in it "
                             f"(e.g. {os.path.join(path, '*')})")
        if not os.path.isfile(path):
            raise ValueError(f"FILE {path}: no such file")


def parse_gamma(text: str):
    """``refined``, ``hbp`` or a number, checked."""
    from ..oliverpharr.gamma import check_gamma

    return check_gamma(text)


def run(args) -> None:
    """Run the analysis and write the outputs."""
    from ..cli.output import atomic_output, check_output_path, emit
    from ..oliverpharr import Calibration, OliverPharrOptions, oliver_pharr
    from ..oliverpharr.unloading import check_fit_range

    check_files(args.files)
    epsilon = args.epsilon if args.epsilon.strip().lower() == "auto" else _floats(
        args.epsilon, "--epsilon")[0]
    options = OliverPharrOptions(
        gamma=parse_gamma(args.gamma), bluntness_nm=args.bluntness_nm, epsilon=epsilon,
        fit_range=check_fit_range(_floats(args.fit_range, "--fit-range")),
        drift=_DRIFT[args.drift])
    area = _floats(args.area, "--area") if args.area else None
    calibration = Calibration.from_json(args.calibration) if args.calibration else None
    # The folder is created only once every option is known to be good.
    out = check_output_path(args.out, "--out", folder=True)
    result = oliver_pharr(list(args.files), poisson=args.poisson, options=options,
                          calibration=calibration, area=area,
                          frame_compliance_nm_per_mN=args.frame_compliance,
                          creep_correction=args.creep_correction)
    written = []
    for name, write in (("op.csv", result.to_csv), ("op.json", result.to_json)):
        with atomic_output(out / name) as tmp:
            write(tmp)
        written.append(str(out / name))
    if result.profiles:
        with atomic_output(out / "op_profiles.csv") as tmp:
            result.profiles_to_csv(tmp)
        written.append(str(out / "op_profiles.csv"))
    written += _figures(result, out, args, options.fit_range)
    summary = result.summary()
    payload = {"summary": summary, "warnings": list(result.warnings), "written": written,
               "cycles": [c.to_dict() for c in result.cycles]}
    emit(payload, args.json, result.report() + "\nwrote " + ", ".join(written))
    if not summary["analysed"]:
        # Every row is a failure: say so with a non-zero exit, as screening does.
        raise ValueError(f"no cycle of {len(args.files)} file(s) could be analysed; "
                         f"the reasons are the rows of {out / 'op.csv'}")


def _figures(result, out, args, fit_range) -> list[str]:
    import os
    from pathlib import Path

    from ..io import read_curves
    from ..oliverpharr.plots import modulus_hardness_figure, unloading_figure
    from ..plotting.save import save_figure

    written = []
    fig = modulus_hardness_figure(result)
    save_figure(fig, out / "E_H.png")
    written.append(str(out / "E_H.png"))
    if args.plots:
        used: set[str] = set()
        for path in dict.fromkeys(os.path.realpath(p) for p in args.files):
            try:
                curves = read_curves(path)
            except (OSError, ValueError):
                continue
            for curve in curves:
                target = out / _figure_name(curve.name, Path(path).stem, used)
                save_figure(unloading_figure(curve, fit_range=fit_range), target)
                written.append(str(target))
    return written


def _figure_name(test: str, stem: str, used: set[str]) -> str:
    """``unloading_<test>.png``, with the file's stem (then a number) where that name is
    taken: two files' "Test 1" must not overwrite each other's figure."""
    def safe(text: str) -> str:
        return "".join(ch if ch.isalnum() else "_" for ch in text)

    from ..plotting.save import unique_name

    name = f"unloading_{safe(test)}"
    if name.lower() in used:
        name = f"unloading_{safe(stem)}_{safe(test)}"
    return unique_name(name, used)
