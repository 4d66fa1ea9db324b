"""The ``nanoindent`` command line: a thin layer over the Python API.

Every command prints a human-readable summary, or one JSON object/list with ``--json``.
Errors in the input end the program with a one-line message and exit code 2, never a
traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings

import numpy as np

__all__ = ["main", "build_parser"]


def _jsonable(value):
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if np.isfinite(v) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def _emit(obj, as_json: bool, text: str | None = None):
    if as_json:
        print(json.dumps(_jsonable(obj), indent=None))
    else:
        print(text if text is not None else json.dumps(_jsonable(obj), indent=2))


def _grid_arg(value: str):
    key = value.strip().lower()
    if key in ("auto", "paper"):
        return key
    try:
        return int(key)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--grid must be auto, paper or a number of cells, got {value!r}") from None


# -- commands ---------------------------------------------------------------------------

def _cmd_solve(args):
    from .model.contact import solve
    from .tips import tip_from_name

    tip = tip_from_name(args.tip)
    solution = solve(tip, args.h_over_d, args.poisson, tangential=not args.no_tangential,
                     grid=args.grid, tol=args.tol)
    summary = solution.summary()
    summary.update(tip.family_report(solution) if hasattr(tip, "family_report") else {})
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
    _emit(summary, args.json, text)


def _cmd_table1(args):
    from .model.table1 import PAPER_TABLE1, table1

    h_set = tuple(args.h_over_d) if args.h_over_d else None
    kwargs = {"grid": args.grid, "progress": not args.json}
    if h_set:
        kwargs["h_over_d"] = h_set
    rows = table1(**kwargs)
    out = [
        {"poisson": r.poisson, "b": r.b, "chi": r.chi, "b_err": r.b_err, "chi_err": r.chi_err,
         "P0_half": r.P0_half}
        for r in rows
    ]
    lines = ["  nu    1e2*b (paper)        10*chi (paper)"]
    for r in rows:
        pb, _, pc, _ = PAPER_TABLE1.get(r.poisson, (np.nan, 0, np.nan, 0))
        lines.append(
            f"  {r.poisson:.1f}  {100 * r.b:5.2f}+-{100 * r.b_err:.2f} ({100 * pb:.2f})"
            f"   {10 * r.chi:5.2f}+-{10 * r.chi_err:.2f} ({10 * pc:.2f})"
        )
    lines.append(f"  P0(nu=0.5) = {rows[0].P0_half:.4f} (paper 1.277)")
    _emit(out, args.json, "\n".join(lines))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="nanoindent",
        description="Elastic nanoindentation with tangential surface displacements (BEM).",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("solve", help="solve the dimensionless problem (eq. 15) at one depth")
    from .tips import TIP_NAMES

    p.add_argument("--tip", default="berkovich", help="tip: " + ", ".join(TIP_NAMES))
    p.add_argument("--h-over-d", type=float, default=1.0,
                   help="depth over the tip's length (bluntness d, radius R); ignored by "
                        "self-similar tips")
    p.add_argument("--poisson", type=float, required=True, help="Poisson ratio of the sample")
    p.add_argument("--no-tangential", action="store_true", help="model without TD")
    p.add_argument("--grid", type=_grid_arg, default="auto", help="auto, paper or cells per side")
    p.add_argument("--tol", type=float, default=1e-4, help="relative tolerance on P0 (auto grid)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_solve)

    p = sub.add_parser("table1", help="recompute the paper's Table 1 (b, chi for nu = 0 ... 0.4)")
    p.add_argument("--grid", type=_grid_arg, default=128)
    p.add_argument("--h-over-d", type=float, nargs="+", help="depths of the fit (default 0.1..1)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_table1)

    import importlib

    from .commands import COMMAND_MODULES

    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(f".commands.{name}", __package__)
        except ModuleNotFoundError as error:
            if error.name != f"{__package__}.commands.{name}":
                raise
            continue  # command not built yet
        module.register(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    from .bem import ConvergenceError

    try:
        with warnings.catch_warnings():
            if getattr(args, "json", False):
                # Keep stdout pure JSON; warnings still go to stderr.
                warnings.simplefilter("default")
            args.func(args)
    except (ValueError, KeyError, FileNotFoundError, ConvergenceError) as error:
        message = error.args[0] if isinstance(error, KeyError) and error.args else error
        print(f"nanoindent {args.command}: error: {message}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
