"""Does ``solve(..., grid="auto")`` report an error estimate that bounds its true error?

Run: ``python -m benchmarks.error_estimates [--out DIR] [--quick]``. For the blunted
Berkovich (h/d = 0.05 ... 4, nu = -0.5 ... 0.5) and the paraboloid (Hertz and with TD),
solves every grid of ``AUTO_GRID_SEQUENCE`` on the domain that ``solve`` fits, plus a
reference from the 256 ... 512 grids (least squares in ``P0 = P_inf + a n^-2``; for
Hertz it is within 4e-7 of ``2 sqrt(2) / (3 pi)``). It then replays the refinement with
error estimators that take the largest Richardson estimate against the last ``k``
coarser grids, and reports for ``tol`` = 1e-3 and 1e-4 how often the stopping grid's
true error exceeds ``tol`` or the estimate, and where the refinement stops.

Writes ``error_estimates.csv`` (every case, grid, P0) and ``error_estimates.md`` (the
summary). The library uses ``k = 3``: with ``k = 2`` the estimate fell short of the true
error in 8 of 30 cases (by up to 3.35x) and two stopped above ``tol``.
"""

from __future__ import annotations

import argparse
import csv
import warnings
from pathlib import Path

import numpy as np

from nanoindent_ase import BluntedBerkovich, Paraboloid
from nanoindent_ase.bem import Grid
from nanoindent_ase.model import AUTO_GRID_SEQUENCE, ContactProblem

REFERENCE_GRIDS = (256, 320, 384, 448, 512)
#: The refinement replayed: the library's sequence up to 192 cells (no case went further).
REPLAYED = tuple(c for c in AUTO_GRID_SEQUENCE if c <= 192)


def _cases(quick: bool):
    if quick:
        return [("berkovich", 0.5, 0.0), ("berkovich", 1.0, 0.3), ("paraboloid", 1.0, 0.5)]
    cases = [("berkovich", h, nu) for h in (0.05, 0.2, 0.5, 1.0, 2.0, 4.0)
             for nu in (-0.5, 0.0, 0.3, 0.5)]
    return cases + [("paraboloid", h, nu) for h in (0.3, 1.0) for nu in (0.0, 0.3, 0.5)]


def _grid_values(name, h, nu):
    tip = BluntedBerkovich() if name == "berkovich" else Paraboloid()
    problem = ContactProblem.create(tip, h, nu)
    half_width, coarse = problem.fitted_domain()
    values, previous = {}, coarse
    for cells in sorted(set(REPLAYED) | set(REFERENCE_GRIDS)):
        grid = Grid(cells, half_width)
        previous = problem.solve_on(grid, previous.transferred_to(grid))
        values[cells] = previous.P0
    n = np.array(REFERENCE_GRIDS, dtype=float)
    design = np.column_stack([np.ones_like(n), n**-2])
    reference = np.linalg.lstsq(design, [values[c] for c in REFERENCE_GRIDS], rcond=None)[0][0]
    return half_width, values, float(reference)


def _estimate(values, history, k):
    fine = history[-1]
    estimates = []
    for coarse in history[-1 - k : -1]:
        ratio = (fine / coarse) ** 2
        extrapolated = values[fine] + (values[fine] - values[coarse]) / (ratio - 1.0)
        estimates.append(abs(values[fine] - extrapolated) / abs(extrapolated))
    return max(estimates)


def _replay(values, reference, tol, k):
    history = []
    for cells in REPLAYED:
        history.append(cells)
        if len(history) >= 3:
            estimate = _estimate(values, history, k)
            if estimate <= tol:
                break
    true = abs(values[history[-1]] - reference) / abs(reference)
    return history[-1], estimate, true


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("benchmarks/out"))
    parser.add_argument("--quick", action="store_true", help="three cases only")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    warnings.simplefilter("ignore")

    data = {}
    for name, h, nu in _cases(args.quick):
        data[(name, h, nu)] = _grid_values(name, h, nu)
        print(f"{name:10s} h/d={h:<5g} nu={nu:<5g} reference P0 = {data[(name, h, nu)][2]:.7f}",
              flush=True)
    with open(args.out / "error_estimates.csv", "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["tip", "h_over_d", "poisson", "half_width", "cells", "P0",
                         "reference_P0", "true_relative_error"])
        for (name, h, nu), (half_width, values, reference) in data.items():
            for cells, value in values.items():
                writer.writerow([name, h, nu, half_width, cells, value, reference,
                                 abs(value - reference) / reference])

    lines = ["| tol | k (coarser grids) | stops above tol | estimate < true error | "
             "worst true/estimate | stopping grids |", "|---|---|---|---|---|---|"]
    for tol in (1e-3, 1e-4):
        for k in (1, 2, 3):
            runs = [_replay(values, reference, tol, k)
                    for _, values, reference in data.values()]
            above = sum(true > tol for _, _, true in runs)
            short = sum(true > estimate for _, estimate, true in runs)
            worst = max(true / estimate for _, estimate, true in runs)
            grids = sorted({cells for cells, _, _ in runs})
            lines.append(f"| {tol:g} | {k} | {above}/{len(runs)} | {short}/{len(runs)} | "
                         f"{worst:.2f} | {grids} |")
    table = "\n".join(lines)
    (args.out / "error_estimates.md").write_text(
        "# Error estimates of solve(grid='auto') against converged references\n\n"
        f"{table}\n\nThe library uses k = 3.\n")
    print(table)
    print(f"wrote {args.out / 'error_estimates.csv'} and {args.out / 'error_estimates.md'}")


if __name__ == "__main__":
    main()
