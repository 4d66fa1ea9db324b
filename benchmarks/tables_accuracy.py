"""The shipped tables against fresh BEM at random points between their nodes.

``python -m benchmarks.tables_accuracy [--n 40] [--tables berkovich-exact,sphere,...]``

For each table: ``n`` random ``(h/d, nu)`` points (log-uniform in ``h/d``, uniform in
``nu``, over the table's range; seeded, so never on the nodes), each solved afresh by
``solve(tip, h/d, nu, tol=<the table's check tol>)``; prints every point's relative error
and whether it is below the table's stored error, and the CPU time of the table
evaluation against the BEM solves in the same run (ratio).
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from nanoindent_ase.model import solve
from nanoindent_ase.model.universal import table_for
from nanoindent_ase.tips import BluntedBerkovich, Cone, Pyramid, Sphere

TIPS = {
    "berkovich-exact": BluntedBerkovich(shape="exact"),
    "sphere": Sphere(),
    "cone": Cone(70.3),
    "pyramid3": Pyramid.cube_corner(),
    "pyramid4": Pyramid.vickers(),
}


def points(table, n: int, seed: int):
    rng = np.random.default_rng(seed)
    lo, hi = table.h_over_d_range
    if not np.isfinite(hi):  # self-similar: the depth does not matter
        lo, hi = 0.5, 2.0
    nu_lo, nu_hi = table.poisson_range
    h = np.exp(rng.uniform(np.log(lo), np.log(hi), n))
    nu = rng.uniform(max(nu_lo, -0.5), nu_hi, n)
    return h, nu


def check(name: str, n: int, seed: int) -> dict:
    tip = TIPS[name]
    table = table_for(tip)
    h, nu = points(table, n, seed)
    start = time.process_time()
    for _ in range(100):
        values = table(h, nu)
    table_seconds = (time.process_time() - start) / 100
    stored = table.error_estimate
    print(f"\n{name} ({tip.label()}): stored P0 error {stored:.2e}, range h/d "
          f"{table.h_over_d_range[0]:.3g}..{table.h_over_d_range[1]:.3g}, nu "
          f"{table.poisson_range[0]:.3g}..{table.poisson_range[1]:.3g}; fresh BEM to "
          f"tol={table.errors.check_tol:g}")
    print(f"{'h/d':>9} {'nu':>7} {'table':>10} {'BEM':>10} {'rel. error':>10} {'BEM est.':>9}"
          "  below stored")
    errors, bem_seconds = [], 0.0
    for x, p, value in zip(h, nu, values):
        start = time.process_time()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            bem = solve(tip, float(x), float(p), tol=table.errors.check_tol)
        bem_seconds += time.process_time() - start
        error = abs(value - bem.P0) / bem.P0
        errors.append(error)
        print(f"{x:9.4g} {p:7.3f} {value:10.6f} {bem.P0:10.6f} {error:10.2e} "
              f"{bem.error_estimate:9.1e}  {'yes' if error <= stored else 'NO'}")
    errors = np.array(errors)
    below = int(np.count_nonzero(errors <= stored))
    print(f"{name}: {below}/{n} below the stored error {stored:.2e}; largest "
          f"{errors.max():.2e} ({errors.max() / stored:.2f} of stored), median "
          f"{np.median(errors):.2e}")
    print(f"{name}: CPU time, {n} points: table {table_seconds:.2e} s, BEM {bem_seconds:.1f} s "
          f"(ratio BEM/table {bem_seconds / table_seconds:.2e})")
    return {"table": name, "n": n, "below": below, "largest": float(errors.max()),
            "stored": stored}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=40)
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--tables", default="berkovich-exact",
                        help=f"comma-separated, of {', '.join(TIPS)} (or 'all')")
    args = parser.parse_args(argv)
    names = list(TIPS) if args.tables == "all" else args.tables.split(",")
    results = [check(name.strip(), args.n, args.seed) for name in names]
    ok = all(r["below"] == r["n"] for r in results)
    print("\nall points below the stored errors" if ok else "\nSOME POINTS ABOVE THE STORED ERROR")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
