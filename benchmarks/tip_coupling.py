"""How much the paper's omission of dR/dphi in the TD coupling changes P0.

The paper's coupling (eq. 3, Appendix A) differentiates the tip ``f = r^2/(2 R(phi))``
radially at fixed ``R``; the exact gradient adds ``-(r^2 / (2 R^2)) dR/dphi`` along the
azimuth. Both shapes of ``BluntedBerkovich`` are run with each coupling at
h/d = 0.25, 0.5, 1 and nu = 0, 0.3 and the relative change of P0 is printed together
with the TD part of the load, ``P0_td - P0_notd``, which is what the coupling affects.

Run: ``PYTHONPATH=. python benchmarks/tip_coupling.py [--grid 96]``.
"""

from __future__ import annotations

import argparse
import warnings

from nanoindent_ase.model import solve
from nanoindent_ase.tips import BluntedBerkovich


def run(grid: int = 96, depths=(0.25, 0.5, 1.0), ratios=(0.0, 0.3)):
    rows = []
    for shape in ("paraboloid", "exact"):
        for nu in ratios:
            for h in depths:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    paper = solve(BluntedBerkovich(shape=shape, coupling="paper"), h, nu,
                                  grid=grid)
                    exact = solve(BluntedBerkovich(shape=shape, coupling="exact"), h, nu,
                                  grid=grid)
                    no_td = solve(BluntedBerkovich(shape=shape), h, nu, tangential=False,
                                  grid=grid)
                change = exact.P0 / paper.P0 - 1.0
                td_part = paper.P0 - no_td.P0
                rows.append({
                    "shape": shape, "poisson": nu, "h_over_d": h, "P0_paper": paper.P0,
                    "P0_exact": exact.P0, "P0_no_td": no_td.P0, "relative_change": change,
                    "change_of_td_part": (exact.P0 - paper.P0) / td_part if td_part else 0.0,
                    "error_estimate": max(paper.error_estimate, exact.error_estimate),
                })
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", type=int, default=96)
    args = parser.parse_args()
    print(f"grid {args.grid}: P0 with the exact gradient over the paper's coupling")
    print("  shape       nu   h/d   P0 paper   P0 exact   change    of TD part  (grid err)")
    for r in run(args.grid):
        print(f"  {r['shape']:<10} {r['poisson']:.1f}  {r['h_over_d']:.2f}  {r['P0_paper']:.5f}"
              f"    {r['P0_exact']:.5f}  {100 * r['relative_change']:+.3f} %  "
              f"{100 * r['change_of_td_part']:+.1f} %     ({100 * r['error_estimate']:.2f} %)")


if __name__ == "__main__":
    main()
