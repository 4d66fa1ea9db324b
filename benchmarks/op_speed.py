"""Speed of the Oliver-Pharr analysis and the calibration on the 16-test fused-silica file.

Run: ``python -m benchmarks.op_speed [--repeats 5]``. CPU time (``time.process_time``),
best of the repeats, variants interleaved. Reading the file is timed apart and not
counted; the issue's targets are OP on every cycle <= 1 s and the calibration <= 2 s.

Variants: ``op`` (default settings: refined gamma of the ideal Berkovich, built inside
the call), ``op, gamma model given`` (the BEM part built once beforehand and passed in),
``op, gamma=1`` (still reports E with the refined gamma, so it builds the model too),
``calibrate`` (CSM and unloadings, refined gamma). Ratios are against the first variant.
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "instruments" / "agilent"
FILE = DATA / "FS_Calibration.xls"


def _cpu(fn):
    start = time.process_time()
    out = fn()
    return time.process_time() - start, out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--file", default=str(FILE))
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    from nanoindent_ase.io import read_curves
    from nanoindent_ase.oliverpharr import GammaModel, calibrate, oliver_pharr

    warnings.simplefilter("ignore")
    read_s, curves = _cpu(lambda: read_curves(args.file))
    model_s, model = _cpu(lambda: GammaModel.create(0.18))
    calibration = calibrate(curves, modulus_GPa=72.0, poisson=0.18)
    variants = {
        "op": lambda: oliver_pharr(curves, poisson=0.18, calibration=calibration),
        "op, gamma model given": lambda: oliver_pharr(curves, poisson=0.18, calibration=calibration,
                                                      gamma_model=model),
        "op, gamma=1": lambda: oliver_pharr(curves, poisson=0.18, calibration=calibration,
                                            gamma=1.0),
        "calibrate": lambda: calibrate(curves, modulus_GPa=72.0, poisson=0.18),
    }
    best = {name: float("inf") for name in variants}
    cycles = 0
    for _ in range(args.repeats):
        for name, fn in variants.items():
            seconds, out = _cpu(fn)
            best[name] = min(best[name], seconds)
            if name == "op":
                cycles, profiles = len(out.cycles), len(out.profiles)
    print(f"file {Path(args.file).name}: {len(curves)} tests read in {read_s:.2f} s CPU "
          f"(not counted); {cycles} cycles, {profiles} CSM profiles")
    print(f"refined-gamma model of the ideal Berkovich at nu 0.18: {model_s:.2f} s CPU")
    base = best["op"]
    for name, seconds in best.items():
        print(f"{name:24s} {seconds:6.3f} s CPU  ({seconds / base:5.2f} x op)  "
              f"best of {args.repeats}")


if __name__ == "__main__":
    main()
