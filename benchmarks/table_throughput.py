"""Depth points per second of the table path, against the old per-depth path in one run.

Run: ``python -m benchmarks.table_throughput [--points 200000] [--repeats 5]``.

- ``load_curve(method="table")`` on ``--points`` depths (the public entry point: material
  look-up, validation, P0 model, eq. 17 and its derivative). Target: >= 1e7 points/s.
- the old path as the baseline ratio: the same table and eq. 17, with the length scale
  ``L`` from ``np.vectorize(tip.depth_over_length)`` called three times (what
  ``Tip.length_scale_nm`` did before it was vectorised); its numbers are checked equal.
- the bare table lookup (the same depths, and random (h/d, nu) pairs) and the eq. 7
  formula per P0 evaluation: ``load_curve`` in units of one lookup is the figure that
  machine load cancels from, and single BEM solves
  (tol = 1e-4) for scale.

CPU time (``time.process_time``), variants interleaved, best of ``--repeats``.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from nanoindent_ase import BluntedBerkovich, load_curve, solve
from nanoindent_ase.model.universal import formula_for_name, load_table

D_NM, E_GPA, NU = 31.7, 114.0, 0.2  # LiF-paper
NM2_GPA_TO_MN = 1e-6


def old_path(table, tip, depth):
    """The table path as it was: P0 and its derivative from the table, ``L`` elementwise
    through ``np.vectorize``."""
    def length(x):
        ratio = np.vectorize(lambda r: float(np.sqrt(r / 2.0)))(x / D_NM)
        return x / ratio

    h = depth / D_NM
    P0 = table(h, NU)
    step = 1e-5 * h
    dP0 = (table(h + step, NU) - table(h - step, NU)) / (2 * step)
    L = length(depth)
    load = np.pi * E_GPA * depth * L * P0 * NM2_GPA_TO_MN
    eps = 1e-6 * depth
    d_hl = ((depth + eps) * length(depth + eps) - (depth - eps) * length(depth - eps)) / (2 * eps)
    stiffness = np.pi * E_GPA * NM2_GPA_TO_MN * (d_hl * P0 + depth * L * dP0 * (h / depth))
    return load, stiffness


def cpu(fn, *args):
    start = time.process_time()
    out = fn(*args)
    return time.process_time() - start, out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=200_000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    n = args.points
    depth = np.linspace(25.0 / n, 25.0, n)
    table, tip = load_table("berkovich"), BluntedBerkovich()

    def new():
        return load_curve("LiF-paper", bluntness_nm=D_NM, depth_nm=depth, indenter="paper",
                          method="table")

    curve = new()
    E_GPA_used = curve.reduced_modulus_GPa
    globals()["E_GPA"] = E_GPA_used  # the preset's E* with the paper's indenter
    best = {"new": np.inf, "old": np.inf}
    for _ in range(args.repeats):  # interleaved
        t, curve = cpu(new)
        best["new"] = min(best["new"], t)
        t, (load, stiffness) = cpu(old_path, table, tip, depth)
        best["old"] = min(best["old"], t)
    load_diff = float(np.max(np.abs(curve.load_mN - load) / load))
    stiff_diff = float(np.max(np.abs(curve.stiffness_mN_per_nm - stiffness) / stiffness))

    same = min(cpu(table, depth / D_NM, NU)[0] for _ in range(args.repeats))
    rng = np.random.default_rng(0)
    h, nu = rng.uniform(0.01, 1.0, n), rng.uniform(-0.5, 0.5, n)
    lookup = min(cpu(table, h, nu)[0] for _ in range(args.repeats))
    formula = formula_for_name("berkovich")
    formula_t = min(cpu(formula, h, 0.25)[0] for _ in range(args.repeats))
    bem_t, _ = cpu(lambda: [solve(tip, 0.3 + 0.2 * k, 0.25, tol=1e-4) for k in range(3)])
    bem_rate = 3 / bem_t

    rate_new, rate_old = n / best["new"], n / best["old"]
    print(f"load_curve(method='table'), {n} depths: {rate_new:10.3e} points/s "
          f"(target >= 1e7)")
    print(f"old path (np.vectorize L):              {rate_old:10.3e} points/s")
    print(f"ratio new / old:                        {rate_new / rate_old:10.1f}")
    print(f"load_curve costs {best['new'] / same:.1f} bare table lookups of the same depths "
          f"({n / same:.3e}/s in this run)")
    print(f"same numbers: max rel. difference load {load_diff:.1e}, stiffness {stiff_diff:.1e}")
    print(f"bare table lookup:                      {n / lookup:10.3e} evaluations/s")
    print(f"eq. 7 formula (one nu):                 {n / formula_t:10.3e} evaluations/s")
    print(f"BEM solve to tol=1e-4:                  {bem_rate:10.1f} solves/s "
          f"(table lookup {n / lookup / bem_rate:.1e} x faster)")


if __name__ == "__main__":
    main()
