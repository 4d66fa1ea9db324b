"""``nanoindent build-table [NAME]``: rebuild the shipped P0 tables by BEM.

Names: ``berkovich``, ``paraboloid`` (the q-tables), ``berkovich-exact``, ``sphere``
(P0 over h/d and nu), ``cone``, ``pyramid3``, ``pyramid4`` (self-similar families over
``k = eps cot(angle)``), ``all``; tip names map to their table (``vickers`` ->
``pyramid4``, ``cube-corner`` -> ``pyramid3``, ``cone:70.3`` -> ``cone``).
``--nodes`` is one count (``31``) or ``N_HxN_EPS`` for the depth tables (``22x7``).
"""

from __future__ import annotations

import argparse
import json
import re

_NAMES = ("all", "berkovich", "paraboloid", "berkovich-exact", "sphere", "cone", "pyramid3",
          "pyramid4")


def _nodes(text: str):
    """``"31"`` -> 31, ``"22x7"`` -> (22, 7)."""
    match = re.fullmatch(r"\s*(\d+)\s*(?:[x,]\s*(\d+)\s*)?", str(text))
    if not match:
        raise argparse.ArgumentTypeError(
            f"--nodes must be a count (31) or N_HxN_EPS (22x7), got {text!r}")
    counts = tuple(int(g) for g in match.groups() if g is not None)
    if min(counts) < 4 or max(counts) > 200:
        raise argparse.ArgumentTypeError(f"--nodes counts must be in [4, 200], got {text!r}")
    return counts[0] if len(counts) == 1 else counts


def _workers(text: str) -> int:
    if not re.fullmatch(r"\s*\d+\s*", str(text)) or not 1 <= int(text) <= 64:
        raise argparse.ArgumentTypeError(f"--workers must be a count in [1, 64], got {text!r}")
    return int(text)


def _options(args) -> list[str]:
    """The options that change the table (the reproducible command line)."""
    out = []
    if args.nodes is not None:
        nodes = args.nodes
        out += ["--nodes", "x".join(map(str, nodes)) if isinstance(nodes, tuple) else str(nodes)]
    for option, value in (("--tol", args.tol), ("--check-tol", args.check_tol)):
        if value is not None:
            out += [option, f"{value:g}"]
    return out


def _summary(name, table, path) -> dict:
    errors = getattr(table, "errors", None)
    row = {"table": name, "path": str(path), "error_estimate": table.error_estimate,
           "h_over_d_range": list(table.h_over_d_range)}
    if errors is not None:
        row.update(errors.to_dict())
        row["seconds"] = table.seconds
    else:
        row.update(node_error=table.node_error, interpolation_error=table.interpolation_error)
    return row


def _run(args):
    from ..cli.output import atomic_output, check_output_path, emit
    from ..model.universal import TABLE_FILES, TABLE_NAMES, build_table, table_name
    from ..resources import data_path

    requested = args.name or args.tip or "all"
    names = list(TABLE_NAMES) if requested == "all" else [table_name(requested)]
    if args.nodes is not None and len(names) > 1:
        raise ValueError("--nodes needs one table name, not 'all'")
    out_dir = None if args.out_dir is None else check_output_path(args.out_dir, "--out-dir",
                                                                   folder=True)
    targets = {name: (out_dir / TABLE_FILES[name] if out_dir else data_path(TABLE_FILES[name]))
               for name in names}
    summary = []
    for name in names:
        table = build_table(name, nodes=args.nodes, tol=args.tol, check_tol=args.check_tol,
                            progress=not args.json, workers=args.workers)
        data = table.to_dict()
        data["command"] = " ".join(["nanoindent build-table", name] + _options(args))
        with atomic_output(targets[name]) as tmp:
            tmp.write_text(json.dumps(data, indent=1))
        summary.append(_summary(name, table, targets[name]))
    text = "\n".join(f"{s['table']}: -> {s['path']} (P0 error {s['error_estimate']:.2e})"
                     for s in summary)
    emit(summary, args.json, text)


def register(subparsers):
    from ..cli.options import tol

    p = subparsers.add_parser("build-table", help="rebuild the shipped P0 tables by BEM")
    p.add_argument("name", nargs="?", default=None,
                   help=f"table or tip name ({', '.join(_NAMES)}; default all)")
    p.add_argument("--tip", default=None, help="same as NAME (kept for old scripts)")
    p.add_argument("--nodes", type=_nodes, default=None,
                   help="node count, or N_HxN_EPS for berkovich-exact and sphere "
                        "(default: the shipped build)")
    p.add_argument("--tol", type=tol("--tol"), default=None,
                   help="BEM tolerance of each node (default: the table's)")
    p.add_argument("--check-tol", type=tol("--check-tol"), default=None,
                   help="BEM tolerance of the check points between nodes (default: --tol)")
    p.add_argument("--workers", type=_workers, default=1,
                   help="processes for the BEM solves (default 1)")
    # A str, not a Path: Path("") is ".", and `--out-dir ""` (an unset shell variable)
    # must reach check_output_path's empty check, not the current folder or the package.
    p.add_argument("--out-dir", default=None, help="default: the package data")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_run)
