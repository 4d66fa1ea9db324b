"""Where each solver converges and where it fails, over nu, h/d and grid size.

Run: ``python -m benchmarks.stability [--out DIR] [--quick]``. Writes ``stability.csv``,
``stability.md`` (a table) and ``stability.png`` (a map per solver: converged and
accurate, converged to a wrong load, or failed). Solvers on the blunted Berkovich, paper's
coupling, 48 x 48 cells on a domain fitted to the contact:

- ``newton``: semismooth Newton with damping (the library's solver);
- ``newton-undamped``: the same without backtracking;
- ``fixed-point``: freeze the tangential displacement, solve the normal problem, repeat;
- ``polonsky-keer``: plain constrained CG applied to the non-symmetric TD operator (the
  library refuses this; here it is forced to show the failure).

Then the library's own guards: a grid too coarse for the contact, a contact reaching the
domain edge, and h/d beyond the tip model's validity, each with the error or warning the
library gives.
"""

from __future__ import annotations

import argparse
import csv
import warnings
from pathlib import Path

import numpy as np

from nanoindent_ase import BluntedBerkovich, ConvergenceError, ModelValidityWarning, solve
from nanoindent_ase.bem import FFTOperator, Grid, solve_contact
from nanoindent_ase.bem.reference import fixed_point_contact, polonsky_keer
from nanoindent_ase.model import ContactProblem

TIP = BluntedBerkovich()
SOLVERS = ("newton", "newton-undamped", "fixed-point", "polonsky-keer")


def _run(solver, grid, h_over_d, nu):
    problem = ContactProblem.create(TIP, h_over_d, nu)
    full = FFTOperator(grid, problem.coupling(grid))
    rhs = problem.rhs(grid)
    options = {"raise_on_failure": False}
    if solver == "newton":
        v, report = solve_contact(full, rhs, **options)
    elif solver == "newton-undamped":
        v, report = solve_contact(full, rhs, damping=False, **options)
    elif solver == "fixed-point":
        try:
            v, report = fixed_point_contact(FFTOperator(grid), full, rhs, max_iterations=100,
                                            **options)
        except ConvergenceError as error:  # the inner normal solve itself failed
            return False, 0, np.nan, str(error)
    else:
        v, report = polonsky_keer(full, rhs, allow_nonsymmetric=True, max_iterations=500,
                                  **options)
    P0 = float(np.maximum(v, 0).sum() * grid.cell_area) if np.all(np.isfinite(v)) else np.nan
    return report.converged, report.iterations, P0, report.message


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("benchmarks/out"))
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    args.out.mkdir(parents=True, exist_ok=True)
    nus = (-0.9, -0.5, 0.0, 0.3, 0.5) if args.quick else (-0.9, -0.7, -0.5, -0.25, 0.0, 0.2,
                                                          0.4, 0.5)
    depths = (0.01, 0.1, 1.0, 10.0) if args.quick else (0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0)
    rows = []
    for nu in nus:
        for h in depths:
            try:
                reference = solve(TIP, h, nu, grid=48)
                grid = Grid(48, reference.half_width)
                ref_P0 = reference.P0
            except (ConvergenceError, ValueError) as error:
                rows.append((nu, h, "reference", False, 0, np.nan, "", str(error)))
                continue
            for solver in SOLVERS:
                converged, iterations, P0, message = _run(solver, grid, h, nu)
                # Solvers stop at a 1e-6 residual: a load off by more than 1e-5 is wrong.
                wrong = converged and abs(P0 - ref_P0) > 1e-5 * ref_P0
                status = "failed" if not converged else ("wrong" if wrong else "ok")
                rows.append((nu, h, solver, converged, iterations, P0, status, message))

    guards = []
    for label, call in (
        ("grid too coarse (8 x 8 cells)", lambda: solve(TIP, 0.5, 0.3, grid=Grid(8, 6.0))),
        ("contact reaching the domain edge", lambda: solve(TIP, 0.5, 0.3, grid=Grid(32, 3.0))),
        ("h/d = 3 beyond the paraboloid cap", lambda: solve(TIP, 3.0, 0.3, grid=32)),
        ("Polonsky-Keer on the TD operator", lambda: polonsky_keer(
            FFTOperator(Grid(16, 6.0), (np.ones((16, 16)), np.ones((16, 16)))),
            np.ones((16, 16)))),
    ):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ModelValidityWarning)
            try:
                call()
                outcome = "; ".join(f"{w.category.__name__}: {w.message}" for w in caught) \
                    or "no error"
            except (ValueError, ConvergenceError) as error:
                outcome = f"{type(error).__name__}: {error}"
        guards.append((label, outcome))

    with open(args.out / "stability.csv", "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["poisson", "h_over_d", "solver", "converged", "iterations", "P0",
                         "status", "message"])
        writer.writerows(rows)
    lines = ["| nu | h/d | " + " | ".join(SOLVERS) + " |",
             "|---|---|" + "---|" * len(SOLVERS)]
    for nu in nus:
        for h in depths:
            cells = []
            for solver in SOLVERS:
                match = [r for r in rows if r[0] == nu and r[1] == h and r[2] == solver]
                cells.append(f"{match[0][6]} ({match[0][4]})" if match else "n/a")
            lines.append(f"| {nu:g} | {h:g} | " + " | ".join(cells) + " |")
    lines += ["", "Library guards:", ""] + [f"- {label}: {outcome}" for label, outcome in guards]
    (args.out / "stability.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))

    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure  # no pyplot state, no backend switching

    code = {"ok": 0, "wrong": 1, "failed": 2}
    fig = Figure(figsize=(4.2 * len(SOLVERS), 4))
    axes = fig.subplots(1, len(SOLVERS), sharey=True)
    for ax, solver in zip(axes, SOLVERS):
        image = np.full((len(nus), len(depths)), np.nan)
        for r in rows:
            if r[2] == solver:
                image[nus.index(r[0]), depths.index(r[1])] = code[r[6]]
        ax.imshow(image, cmap=ListedColormap(["tab:green", "tab:orange", "tab:red"]), vmin=0,
                  vmax=2, origin="lower", aspect="auto")
        ax.set_xticks(range(len(depths)), [f"{h:g}" for h in depths])
        ax.set_yticks(range(len(nus)), [f"{n:g}" for n in nus])
        ax.set_xlabel("h / d")
        ax.set_title(solver)
    axes[0].set_ylabel("Poisson ratio ν")
    fig.suptitle("green: converged to the Newton load · orange: converged to a wrong load · "
                 "red: failed (48 x 48 cells)")
    fig.tight_layout()
    fig.savefig(args.out / "stability.png", dpi=110)
    print(f"wrote {args.out}/stability.csv, stability.md, stability.png")


if __name__ == "__main__":
    main()
