"""Reading speed of the tungsten workbook (issue 12: read + 14 fits <= 1.5 s in one process).

Times are CPU seconds (``time.process_time``), best of ``--repeats``, the variants
interleaved in one process so that a loaded machine slows them alike; the ratios are
the figures to compare across runs.

Variants:
- ``read_curves``: the whole read (cells, columns, 14 curves with segments and cycles).
- ``cells only``: this package's column-wise xlsx scan of the 14 test sheets, no curves.
- ``segments only``: segment detection of the 14 curves already read.
- ``read via calamine``: the same whole read with python-calamine in place of the
  xlsx scan (``read_curves(path, format="xls")``: the column-wise ``.xls`` reader, which
  calamine lets read ``.xlsx`` too; the same curves, bit for bit).
- ``python-calamine``: the Rust reader (the ``xls`` extra), every sheet to Python
  lists: the baseline, cells only, without curves or segments.

Run: ``python -m benchmarks.read_speed [--repeats 7]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from benchmarks._timing import cpu_of

ROOT = Path(__file__).resolve().parents[1]
TUNGSTEN = ROOT / "data" / "tungsten" / "Tungsten_TipRadius.xlsx"


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args(argv)

    from nanoindent_ase.io import detect_segments, read_curves
    from nanoindent_ase.io.xlsx import XlsxWorkbook

    def cells_only():
        with XlsxWorkbook(TUNGSTEN) as book:
            return [book.read_cells(name) for name in book.sheet_names
                    if name.startswith("Test ")]

    curves = read_curves(TUNGSTEN)

    def segments_only():
        return [detect_segments(curve) for curve in curves]

    variants = {"read_curves": lambda: read_curves(TUNGSTEN), "cells only": cells_only,
                "segments only": segments_only}
    try:
        import python_calamine

        def calamine():
            book = python_calamine.CalamineWorkbook.from_path(str(TUNGSTEN))
            return [book.get_sheet_by_name(name).to_python() for name in book.sheet_names]

        variants["read via calamine"] = lambda: read_curves(TUNGSTEN, format="xls")
        variants["python-calamine"] = calamine
    except ImportError:
        print("python-calamine is not installed (pip install '.[xls]'): no baseline")
    for fn in variants.values():
        fn()  # warm-up: imports, caches of the interpreter
    best = dict.fromkeys(variants, float("inf"))
    for _ in range(args.repeats):
        for name, fn in variants.items():
            best[name] = min(best[name], cpu_of(fn)[0])
    size_mb = TUNGSTEN.stat().st_size / 1e6
    print(f"tungsten workbook ({size_mb:.1f} MB, {len(curves)} tests), CPU s, best of "
          f"{args.repeats} interleaved:")
    base = best.get("python-calamine")
    for name, seconds in best.items():
        ratio = f"  ({seconds / base:.2f} x python-calamine cells only)" if base else ""
        print(f"  {name:18s} {seconds:.3f} s{ratio}")


if __name__ == "__main__":
    main()
