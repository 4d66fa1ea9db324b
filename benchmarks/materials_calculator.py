"""The ASE calculator's recomputation rules, timed (issue 14: a rattle cost a 0.57 s solve).

For a BEM-backed curve (exact blunted Berkovich, 20 depths) on LiF, CPU time of
``calc.get_load_curve(atoms)`` after: nothing changed, the positions rattled (ignored by
``check_state``), and the cell strained by 1e-6 (a real change: full recomputation, the
baseline). Interleaved rounds, best of ``--repeats``; prints each as a fraction of the
recomputation.

    python -m benchmarks.materials_calculator [--repeats 3]
"""

from __future__ import annotations

import argparse
import warnings

from ase.build import bulk

from benchmarks._timing import cpu_of
from nanoindent_ase.calculator import IndentationCalculator


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    atoms = bulk("LiF", "rocksalt", a=4.027)
    atoms.calc = IndentationCalculator(bluntness_nm=31.7, max_depth_nm=25.0, n_points=20,
                                       tip="berkovich-exact", method="bem", tol=1e-3)
    warnings.simplefilter("ignore")
    atoms.calc.get_load_curve(atoms)
    best = {"unchanged": float("inf"), "rattled": float("inf"), "cell changed": float("inf")}

    def load_curve_cpu() -> float:
        return cpu_of(lambda: atoms.calc.get_load_curve(atoms))[0]

    for round_ in range(args.repeats):
        best["unchanged"] = min(best["unchanged"], load_curve_cpu())
        atoms.rattle(stdev=0.02, seed=round_)
        best["rattled"] = min(best["rattled"], load_curve_cpu())
        atoms.set_cell(atoms.cell * (1 + 1e-6), scale_atoms=True)
        best["cell changed"] = min(best["cell changed"], load_curve_cpu())
    baseline = best["cell changed"]
    print(f"get_load_curve after a change, CPU time, best of {args.repeats} "
          "(exact blunted Berkovich, BEM, 20 depths)")
    for name, seconds in best.items():
        print(f"{name:<13} {seconds * 1e3:9.2f} ms  {seconds / baseline:8.5f} of a recomputation")


if __name__ == "__main__":
    main()
