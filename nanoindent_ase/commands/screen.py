"""``nanoindent screen``: screen many crystals for the TD effect into an ase.db.

Options and output paths (``--db``, ``--csv``; their folders are created) are checked and
every setting validated before any work starts. The exit code is 2 when every item
failed (the summary is still printed), when the database is locked by another writer
beyond ``--lock-timeout-s``, or when a worker process died (a rerun resumes).
"""

from __future__ import annotations

import argparse

from ..cli import options

__all__ = ["register", "run"]

_METHODS = ("auto", "table", "formula", "bem", "paper")
#: --bluntness-nm when not given (tips without their own radius).
_DEFAULT_BLUNTNESS_NM = 100.0


def run(args) -> None:
    """Run ``nanoindent screen`` with the parsed arguments."""
    from pathlib import Path

    from ..cli.output import check_output_path, emit
    from ..screening import ScreenStore, make_settings, screen, to_csv
    from .modulus import surface_normal

    if args.input.strip().lower() != "all" and not Path(args.input).exists():
        raise FileNotFoundError(f"no such input: {args.input} (give a file, a folder or 'all')")
    final_depth_nm = args.final_depth_nm
    if args.hf_nm is not None:
        if final_depth_nm is not None:
            raise ValueError("--final-depth-nm and --hf-nm (its old name) were both given; "
                             "give --final-depth-nm only")
        final_depth_nm = args.hf_nm
    db = check_output_path(args.db, "--db")
    csv = check_output_path(args.csv, "--csv") if args.csv is not None else None
    # Every setting is checked before a scheduler or pool starts.
    bluntness_nm = args.bluntness_nm
    if bluntness_nm is None:  # the default d, unless the tip carries its radius
        from ..tips import as_tip

        own = as_tip(args.tip, "--tip").characteristic_length_nm(None)
        bluntness_nm = _DEFAULT_BLUNTNESS_NM if own is None else None
    settings = make_settings(bluntness_nm=bluntness_nm, depth_nm=args.depth_nm,
                             tip=args.tip, indenter=args.indenter, method=args.method,
                             tol=args.tol, n_points=args.n_points,
                             final_depth_nm=final_depth_nm,
                             surface_normal=surface_normal(args.normal))
    store = ScreenStore(db, lock_timeout_s=args.lock_timeout_s).open()
    client = executor = None
    if args.scheduler:
        from dask.distributed import Client

        client = Client(args.scheduler)
        executor = client.get_executor()
    try:
        summary = screen(args.input, settings, db=store, executor=executor,
                         workers=args.workers, resume=not args.no_resume,
                         progress=not args.json)
    finally:
        if client is not None:
            client.close()
    out = summary.to_dict()
    if csv is not None:
        out["csv"] = str(to_csv(store, csv))
    emit(out, args.json, summary.report() + (f"\n  CSV: {csv}" if csv else ""))
    if summary.n_failed and not (summary.n_done or summary.n_skipped):
        name, message = summary.failures[0]
        raise ValueError(f"every item failed ({summary.n_failed}); the first: {name}: "
                         f"{message}")


def _workers(text: str) -> int:
    """``--workers``: 0 or more local processes, capped (``1e6`` would hang spawning them)."""
    value = options.parse_number(text, "--workers")
    try:
        from ..validation import check_workers

        return check_workers(value, "--workers")
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def register(subparsers) -> None:
    """Add the ``screen`` subcommand."""
    p = subparsers.add_parser(
        "screen", help="screen many crystals for the TD effect (resumable, into an ase.db)")
    p.add_argument("input", help='a file of material names, "all", an MP JSON/JSONL file or '
                                 "folder of them, or an ase.db")
    p.add_argument("--db", default="screen.db", help="ase.db SQLite file of the results "
                   "(two screens may write one file at once; each item is stored once)")
    p.add_argument("--workers", type=_workers, default=None,
                   help="local worker processes (0: main process; default: main process for "
                        "the table method, else the CPU count)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://...)")
    p.add_argument("--csv", default=None, help="also export the database to this CSV")
    p.add_argument("--bluntness-nm", type=options.length_nm("--bluntness-nm"), default=None,
                   help=f"tip bluntness d (nm; default {_DEFAULT_BLUNTNESS_NM:g}, or the radius "
                        "of a tip that carries it, e.g. sphere:500)")
    p.add_argument("--depth-nm", type=options.length_nm("--depth-nm"), nargs="+",
                   default=[50.0], help="depths (nm); the largest is h_max")
    p.add_argument("--final-depth-nm", dest="final_depth_nm", default=None,
                   type=options.number("--final-depth-nm", minimum=0.0),
                   help="final (residual) depth of the unloading (nm) for the modulus bias "
                        "(default 0)")
    # The flag's name before issue 14, kept working and out of --help.
    p.add_argument("--hf-nm", dest="hf_nm", default=None, help=argparse.SUPPRESS,
                   type=options.number("--hf-nm", minimum=0.0))
    p.add_argument("--n-points", type=options.n_points("--n-points", minimum=3), default=12,
                   help="depths of the stored curves")
    p.add_argument("--normal", type=options.number("--normal"), nargs=3, default=None,
                   metavar=("H", "K", "L"),
                   help="surface normal: anisotropic indentation modulus (Vlassak-Nix)")
    p.add_argument("--tip", default="berkovich")
    p.add_argument("--indenter", default="diamond")
    p.add_argument("--method", default="auto", choices=_METHODS)
    p.add_argument("--tol", type=options.tol("--tol"), default=1e-4)
    p.add_argument("--lock-timeout-s", type=options.number("--lock-timeout-s", minimum=0.0),
                   default=15.0, help="how long to wait for another writer of --db (s)")
    p.add_argument("--no-resume", action="store_true", help="recompute items already done")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=run)
