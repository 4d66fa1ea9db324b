"""The shipped tables against fresh BEM at random points between their nodes.

``python -m benchmarks.tables_accuracy [--n 40] [--tables berkovich-exact,sphere,...]``

For each table: ``n`` random ``(h/d, nu)`` points (log-uniform in ``h/d``, uniform in
``nu``, over the table's range; seeded, so never on the nodes: the distance to the
nearest node is printed), each solved afresh to the table's check tol as the build solves
its checks (``tables_build.converged_solve``: where the refinement cannot meet it, the
largest grid); prints every point's relative error and whether it is below the table's
stored error, and the CPU time of the table evaluation against the BEM solves in the same
run (ratio).
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from nanoindent_ase.model.tables_build import converged_solve
from nanoindent_ase.model.tables_grid import td_eps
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


def _spacing_fraction(nodes: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Distance of each ``x`` to its nearest node, in units of the local node spacing
    (0: on a node, 0.5: midway)."""
    i = np.clip(np.searchsorted(nodes, x) - 1, 0, nodes.size - 2)
    width = nodes[i + 1] - nodes[i]
    return np.minimum(x - nodes[i], nodes[i + 1] - x).clip(0) / width


def node_distance(table, h, nu) -> float:
    """The smallest distance of a point to a node of the table, over all points: for a
    depth table the larger of its fractions in ``ln h/d`` and ``eps``, for a family its
    fraction in ``k``."""
    eps = td_eps(nu)
    if hasattr(table, "log_h"):
        return float(np.min(np.maximum(_spacing_fraction(table.log_h, np.log(h)),
                                       _spacing_fraction(table.eps, eps))))
    return float(np.min(_spacing_fraction(table.k, eps * table.cot_angle)))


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
    print(f"points not on the nodes: nearest {node_distance(table, h, nu):.3f} of the node "
          "spacing")
    print(f"{'h/d':>9} {'nu':>7} {'table':>10} {'BEM':>10} {'rel. error':>10} {'BEM est.':>9}"
          "  below stored")
    errors, bem_seconds = [], 0.0
    for x, p, value in zip(h, nu, values):
        start = time.process_time()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            bem, _, estimate, *_ = converged_solve(tip, float(x), float(p),
                                                   table.errors.check_tol)
        bem_seconds += time.process_time() - start
        error = abs(value - bem) / bem
        errors.append(error)
        print(f"{x:9.4g} {p:7.3f} {value:10.6f} {bem:10.6f} {error:10.2e} "
              f"{estimate:9.1e}  {'yes' if error <= stored else 'NO'}")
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
