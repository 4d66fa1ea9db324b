"""Speed of the measured-data path: read the tungsten workbook, fit its 14 tests.

Issue 12: reading the 3.5 MB workbook and fitting all 14 tests with TD on the paper's tip
in <= 1.5 s in one process. Issue 15: the 14 tests fitted with the exact blunted
Berkovich (its shipped table) in <= 0.2 s after reading, with the d of a BEM-spline fit
within the stated error.

Times are CPU seconds (``time.process_time``), best of ``--repeats``, the variants
interleaved in one process, each also printed as a ratio to a baseline measured in the
same run (the figures to compare on a loaded machine):

- reading: ``read_curves`` against the bare unzip of the workbook's XML parts (``zipfile``
  + ``zlib``, no parsing: any xlsx reader's floor);
- fitting: ``fit_bluntness`` (preparation, Hertz, global fit with profile intervals, window
  and drift checks, pointwise fit) against a plain ``scipy.optimize.least_squares`` Hertz
  fit of ``C = E* sqrt(R)`` and ``h0`` over the same 14 windows (finite differences,
  default tolerances); the exact tip also with one P0 lookup built for the workbook and
  passed to every fit (``p0_model=p0_lookup(...)``, what ``fit_batch`` does) instead of
  one built per fit;
- one model evaluation of a fit (load and stiffness of eq. 17 on a 1000-point window):
  the fits' :class:`~nanoindent_ase.fitting.core.FitModel` against the checked path
  ``model_load_and_stiffness`` (P0 looked up in the model, every argument checked), which
  the fits called at every evaluation before.

Then (unless ``--no-bem``) two tests fitted with the exact tip's P0 from a BEM spline
(solved here, several seconds) against the table fit, and (unless ``--no-batch``) the
folder batch of ../shared/data/instruments with its time.

Run: ``python -m benchmarks.fit_speed [--repeats 5] [--no-bem] [--no-batch]``.
"""

from __future__ import annotations

import argparse
import time
import warnings
import zipfile
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from benchmarks._timing import cpu_of

ROOT = Path(__file__).resolve().parents[1]
TUNGSTEN = ROOT / "data" / "tungsten" / "Tungsten_TipRadius.xlsx"
INSTRUMENTS = ROOT.parent / "shared" / "data" / "instruments"
ER, NU = 309.1, 0.28  # the publisher's E* (GPa) and tungsten's Poisson ratio


def _unzip(path: Path) -> int:
    """Bytes of every XML part of the workbook, decompressed (no parsing)."""
    with zipfile.ZipFile(path) as book:
        return sum(len(book.read(name)) for name in book.namelist() if name.endswith(".xml"))


def _plain_hertz(windows) -> list[float]:
    """``E* sqrt(R)`` and ``h0`` of each window by scipy's least squares, nothing else."""
    out = []
    for depth, load, h0 in windows:
        def residual(x, depth=depth, load=load):
            return 4.0 / 3.0 * 1e-6 * x[0] * np.clip(depth - x[1], 0, None) ** 1.5 - load
        out.append(least_squares(residual, [ER * np.sqrt(180.0), h0]).x[0])
    return out


def _windows(curves):
    from nanoindent_ase.fitting.bluntness import prepare_for_fit
    from nanoindent_ase.fitting.options import CurveOptions

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        prepared = [prepare_for_fit(c, CurveOptions(), None) for c in curves]
    return [(depth, load, h0) for _, depth, load, _, h0, _ in prepared]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-bem", action="store_true", help="skip the BEM-spline check")
    parser.add_argument("--no-batch", action="store_true", help="skip the instrument folder")
    args = parser.parse_args(argv)

    from nanoindent_ase.fitting import fit_bluntness
    from nanoindent_ase.fitting.core import FitModel, model_load_and_stiffness
    from nanoindent_ase.fitting.p0 import fit_p0_model, p0_lookup, resolve_tip
    from nanoindent_ase.io import read_curves

    def fit_all(curves, tip, **keywords):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return [fit_bluntness(c, reduced_modulus_GPa=ER, poisson=NU, tip=tip, **keywords)
                    for c in curves]

    curves = read_curves(TUNGSTEN)
    windows = _windows(curves)
    fit_all(curves[:1], "berkovich")  # imports and table loads outside the timing
    fit_all(curves[:1], "berkovich-exact")
    tip = resolve_tip("berkovich-exact")
    p0 = fit_p0_model(tip, NU, tangential=True)
    fast = FitModel.create(p0, tip)
    h = np.linspace(0.05, 45.0, 1000)

    variants = {
        "read_curves": lambda: read_curves(TUNGSTEN),
        "unzip (baseline)": lambda: _unzip(TUNGSTEN),
        "fit 14, paper tip, TD": lambda: fit_all(curves, "berkovich"),
        "fit 14, exact tip, TD": lambda: fit_all(curves, "berkovich-exact"),
        "fit 14, exact tip, TD, one P0 lookup": lambda: fit_all(
            curves, "berkovich-exact",
            p0_model=p0_lookup(fit_p0_model(tip, NU, tangential=True))),
        "read + fit 14, paper tip, TD": lambda: fit_all(read_curves(TUNGSTEN), "berkovich"),
        "plain Hertz 14 (baseline)": lambda: _plain_hertz(windows),
        "100 evaluations, FitModel": lambda: [fast.load_and_stiffness(h, 8.0, ER)
                                              for _ in range(100)],
        "100 evaluations, checked (baseline)": lambda: [
            model_load_and_stiffness(h, 8.0, ER, p0, tip) for _ in range(100)],
    }
    best = {name: float("inf") for name in variants}
    for _ in range(args.repeats):  # interleaved: a loaded machine slows every variant alike
        for name, fn in variants.items():
            best[name] = min(best[name], cpu_of(fn)[0])
    width = max(len(name) for name in best)
    print(f"CPU seconds, best of {args.repeats}, interleaved in one process:")
    for name, seconds in best.items():
        print(f"  {name:<{width}}  {seconds:7.3f} s")
    read, unzip = best["read_curves"], best["unzip (baseline)"]
    paper, exact = best["fit 14, paper tip, TD"], best["fit 14, exact tip, TD"]
    hertz = best["plain Hertz 14 (baseline)"]
    print(f"reading: {read / unzip:.1f}x the bare unzip")
    print(f"fitting 14 tests: paper tip {paper / hertz:.1f}x, exact tip {exact / hertz:.1f}x "
          "a plain scipy Hertz fit of the same windows")
    print(f"read + fit (paper tip, TD): {best['read + fit 14, paper tip, TD']:.2f} s "
          f"(target 1.5 s); exact tip after reading: {exact:.3f} s, with one P0 lookup "
          f"for the workbook (as fit_batch does) {best['fit 14, exact tip, TD, one P0 lookup']:.3f}"
          " s (target 0.2 s)")
    print("one model evaluation: FitModel "
          f"{best['100 evaluations, checked (baseline)'] / best['100 evaluations, FitModel']:.1f}x"
          " faster than the checked path")
    if not args.no_bem:
        _bem_check(curves, fit_all)
    if not args.no_batch and INSTRUMENTS.is_dir():
        _batch()


def _bem_check(curves, fit_all) -> None:
    """Tests 1 and 4 with the exact tip: P0 from the shipped table against a BEM spline."""
    from nanoindent_ase.model import P0Model

    built, spline = cpu_of(lambda: P0Model.create("berkovich-exact", NU, tangential=True,
                                                  method="spline", h_over_d_max=8.0))
    chosen = [curves[0], curves[3]]
    table = fit_all(chosen, "berkovich-exact")
    bem = fit_all(chosen, "berkovich-exact", p0_model=spline)
    print(f"exact tip, table against a BEM spline (built in {built:.1f} s CPU, stated error "
          f"{spline.error_estimate:.1e}):")
    for a, b in zip(table, bem):
        shift = abs(a.d_nm - b.d_nm)
        print(f"  {a.curve}: d = {a.d_nm:.4f} (table) / {b.d_nm:.4f} (BEM) nm, "
              f"|difference| {shift:.2e} nm = {shift / a.d_err_nm:.2e} of the stated error "
              f"{a.d_err_nm:.3f} nm")


def _batch() -> None:
    from nanoindent_ase.fitting.batch import fit_batch

    start_cpu, start_wall = time.process_time(), time.perf_counter()
    result = fit_batch(INSTRUMENTS, reduced_modulus_GPa=100.0, poisson=0.3,
                       tangential=(True,), figures=False, progress=False)
    cpu, wall = time.process_time() - start_cpu, time.perf_counter() - start_wall
    s = result.summary
    print(f"instrument folder batch (d with TD, E* = 100 GPa, nu = 0.3, no figures): "
          f"{s['tests']} rows ({s['reliable']} reliable, {s['flagged']} flagged, "
          f"{s['failed']} failed) in {cpu:.2f} s CPU ({wall:.2f} s wall), "
          f"{cpu / max(s['tests'], 1):.3f} s per row")


if __name__ == "__main__":
    main()
