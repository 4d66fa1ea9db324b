"""Speed of the measured-data path (CPU time, time.process_time, best of several).

1. Read the tungsten workbook (3.5 MB, 14 tests) and fit all 14 tests with TD on the
   paper's tip (table P0): the issue's target is <= 1.5 s in one process.
   Printed separately: reading alone and fitting alone.
2. The folder batch of ../shared/data/instruments (every test of every file, d with TD,
   E* = 100 GPa, nu = 0.3, no figures), printed with its time and its row counts.

Run: python -m benchmarks.fit_speed [--repeats 3] [--no-batch]
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TUNGSTEN = ROOT / "data" / "tungsten" / "Tungsten_TipRadius.xlsx"
INSTRUMENTS = ROOT.parent / "shared" / "data" / "instruments"


def _cpu(fn, repeats):
    best, result = float("inf"), None
    for _ in range(repeats):
        start = time.process_time()
        result = fn()
        best = min(best, time.process_time() - start)
    return best, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-batch", action="store_true")
    args = parser.parse_args()

    from nanoindent_ase.fitting import fit_bluntness
    from nanoindent_ase.io import read_curves

    def fit_all(curves, **kw):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return [fit_bluntness(c, reduced_modulus_GPa=309.1, poisson=0.28, **kw)
                    for c in curves]

    curves = read_curves(TUNGSTEN)
    fit_all(curves[:1])  # imports and table load outside the timing
    # Interleaved variants, best of `repeats` each.
    t_read = t_fit = t_both = float("inf")
    for _ in range(args.repeats):
        t_read = min(t_read, _cpu(lambda: read_curves(TUNGSTEN), 1)[0])
        t_fit = min(t_fit, _cpu(lambda: fit_all(curves), 1)[0])
        t_both = min(t_both, _cpu(lambda: fit_all(read_curves(TUNGSTEN)), 1)[0])
    print(f"tungsten: read {t_read:.2f} s, fit 14 tests with TD {t_fit:.2f} s, "
          f"read + fit {t_both:.2f} s CPU (target 1.5 s; fit/read {t_fit / t_read:.2f}x)")
    if not args.no_batch and INSTRUMENTS.is_dir():
        from nanoindent_ase.fitting.batch import fit_batch

        start_cpu, start_wall = time.process_time(), time.perf_counter()
        result = fit_batch(INSTRUMENTS, reduced_modulus_GPa=100.0, poisson=0.3,
                           models=("td",), progress=False)
        cpu, wall = time.process_time() - start_cpu, time.perf_counter() - start_wall
        s = result.summary
        print(f"instrument folder batch: {s['tests']} rows ({s['reliable']} reliable, "
              f"{s['flagged']} flagged, {s['failed']} failed) in {cpu:.2f} s CPU "
              f"({wall:.2f} s wall), {cpu / max(s['tests'], 1):.3f} s per row")


if __name__ == "__main__":
    main()
