"""Relative error of P0 against wall time for every method: which is best at which accuracy.

Run: ``python -m benchmarks.accuracy_speed [--out DIR]``. Writes ``accuracy_speed.csv`` and
``accuracy_speed.png`` (log-log). The reference is the Richardson extrapolation from the
two finest grids (``solve(..., tol=1e-5)``). Cases: one point (h/d = 0.5, nu = 0.3) with
and without TD, and a 20-point TD load curve (h/d = 0.05 ... 1, nu = 0.3; error = the
largest over the curve). Methods: the paper's dense 32 x 32 generalized Newton, the FFT
solver at several grids, the universal table, the eq. 7 formula, and ContactMechanics
(no TD only) where installed.
"""

from __future__ import annotations

import argparse
import csv
import warnings
from pathlib import Path

import numpy as np

from benchmarks._timing import best_of
from nanoindent_ase import BluntedBerkovich, solve
from nanoindent_ase.bem import Grid
from nanoindent_ase.model import solve_sweep
from nanoindent_ase.model.universal import formula_for_name, load_table

TIP = BluntedBerkovich()
NU = 0.3
H_POINT = 0.5
H_CURVE = np.linspace(0.05, 1.0, 20)
GRIDS = (32, 48, 64, 96, 128, 192)



def _point_rows(tangential):
    case = f"point {'TD' if tangential else 'no-TD'}"
    reference = solve(TIP, H_POINT, NU, tangential=tangential, tol=1e-5).P0_extrapolated
    rows = []
    t, s = best_of(lambda: solve(TIP, H_POINT, NU, tangential=tangential, grid="paper",
                                operator="dense"))
    rows.append((case, "paper dense 32x32", t, abs(s.P0 - reference) / reference))
    hw = solve(TIP, H_POINT, NU, tangential=tangential, grid=32).half_width
    for cells in GRIDS:
        t, s = best_of(lambda c=cells: solve(TIP, H_POINT, NU, tangential=tangential,
                                            grid=Grid(c, hw)))
        rows.append((case, f"fft {cells}", t, abs(s.P0 - reference) / reference))
    for tol in (1e-3, 1e-4):
        t, s = best_of(lambda tl=tol: solve(TIP, H_POINT, NU, tangential=tangential, tol=tl))
        rows.append((case, f"auto tol={tol:g}", t, abs(s.P0 - reference) / reference))
    table = load_table("berkovich")
    t, value = best_of(lambda: table(H_POINT, NU, tangential=tangential), repeats=50)
    rows.append((case, "table", t, abs(float(value) - reference) / reference))
    formula = formula_for_name("berkovich")
    t, value = best_of(lambda: formula(H_POINT, NU, tangential=tangential), repeats=50)
    rows.append((case, "formula", t, abs(float(value) - reference) / reference))
    if not tangential:
        try:
            from benchmarks.contactmechanics_compare import HALF_WIDTH  # noqa: F401
            rows += _contactmechanics_rows(case, reference, hw)
        except ImportError:
            pass
    return rows


def _contactmechanics_rows(case, reference, hw):
    try:
        from ContactMechanics import FreeFFTElasticHalfSpace
        from ContactMechanics.Optimization import constrained_conjugate_gradients
        from SurfaceTopography import Topography
    except ImportError:
        return []
    rows = []
    d, h = 1.0, H_POINT
    length = np.sqrt(2 * h * d)
    for cells in (64, 128):
        size = 2 * hw * length
        x = (np.arange(cells) + 0.5) * size / cells - size / 2
        X, Y = np.meshgrid(x, x, indexing="ij")
        s = TIP.arc_factor(X, Y)
        heights = -(X**2 + Y**2) / (2 * d * s)

        def run(heights=heights, size=size, cells=cells):
            topography = Topography(heights, physical_sizes=(size, size))
            substrate = FreeFFTElasticHalfSpace((cells, cells), young=1.0,
                                                physical_sizes=(size, size))
            result = constrained_conjugate_gradients(substrate, topography, offset=h,
                                                     pentol=1e-10)
            return result.jac.sum() / (np.pi * h * length)

        t, value = best_of(run)
        rows.append((case, f"ContactMechanics {cells}", t, abs(value - reference) / reference))
    return rows


def _curve_rows():
    case = "curve TD"
    reference = solve_sweep(TIP, H_CURVE, NU, tol=1e-5).P0
    rows = []

    def err(values):
        return float(np.max(np.abs(np.asarray(values) - reference) / reference))

    t, values = best_of(lambda: [solve(TIP, h, NU, grid="paper", operator="dense").P0
                                for h in H_CURVE], repeats=1)
    rows.append((case, "paper dense 32x32", t, err(values)))
    for tol in (1e-3, 1e-4):
        t, sweep = best_of(lambda tl=tol: solve_sweep(TIP, H_CURVE, NU, tol=tl), repeats=1)
        rows.append((case, f"sweep tol={tol:g}", t, err(sweep.P0)))
    table = load_table("berkovich")
    t, values = best_of(lambda: table(H_CURVE, NU), repeats=50)
    rows.append((case, "table", t, err(values)))
    formula = formula_for_name("berkovich")
    t, values = best_of(lambda: formula(H_CURVE, NU), repeats=50)
    rows.append((case, "formula", t, err(values)))
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("benchmarks/out"))
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    args.out.mkdir(parents=True, exist_ok=True)
    rows = _point_rows(True) + _point_rows(False) + _curve_rows()
    with open(args.out / "accuracy_speed.csv", "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["case", "method", "seconds", "relative_error"])
        writer.writerows(rows)
    print(f"{'case':<14} {'method':<22} {'seconds':>10} {'rel.error':>10}")
    for case, method, t, e in rows:
        print(f"{case:<14} {method:<22} {t:>10.2e} {e:>10.1e}")

    from matplotlib.figure import Figure  # no pyplot state, no backend switching

    fig = Figure(figsize=(15, 4.8))
    axes = fig.subplots(1, 3, sharey=True)
    for ax, case in zip(axes, ("point TD", "point no-TD", "curve TD")):
        for c, method, t, e in rows:
            if c != case:
                continue
            family = method.split()[0]
            marker = {"paper": "s", "fft": "o", "auto": "D", "table": "*", "formula": "^",
                      "ContactMechanics": "x", "sweep": "D"}.get(family, "o")
            ax.loglog(t, max(e, 1e-9), marker, ms=9 if marker == "*" else 7, label=method)
        ax.set_title(case)
        ax.set_xlabel("wall time (s)")
        ax.axhline(1e-4, color="grey", ls=":", lw=1)
        ax.legend(fontsize=7, ncol=2)
    axes[0].set_ylabel("relative error of P0")
    fig.suptitle(f"Accuracy against speed, blunted Berkovich, nu = {NU} (dotted: 1e-4)")
    fig.tight_layout()
    fig.savefig(args.out / "accuracy_speed.png", dpi=110)
    print(f"wrote {args.out / 'accuracy_speed.csv'} and {args.out / 'accuracy_speed.png'}")


if __name__ == "__main__":
    main()
