"""No-TD normal contact at 128 x 128 cells: our semismooth Newton against ContactMechanics.

Run: ``python -m benchmarks.contactmechanics_compare`` (needs the optional benchmark
dependency: ``pip install ".[bench]"``). Both codes solve the Hertz problem (paraboloid,
free non-periodic half-space by zero-padded FFT) on the same 128 x 128 grid in the same
process; the baseline is ContactMechanics' constrained conjugate gradient (Polonsky-Keer).
Printed: best-of-3 wall times, their ratio, and each load against Hertz's.
"""

from __future__ import annotations

import numpy as np

from benchmarks._timing import best_of
from nanoindent_ase.bem import FFTOperator, Grid, solve_contact
from nanoindent_ase.bem.reference import solve_coarse_to_fine

CELLS = 128
HALF_WIDTH = 0.9  # in units of sqrt(2 h R): the contact radius is 0.707
HERTZ_P0 = 2 * np.sqrt(2) / (3 * np.pi)



def ours():
    grid = Grid(CELLS, HALF_WIDTH)
    x, y = grid.mesh()
    operator = FFTOperator(grid)
    v, report = solve_contact(operator, 1.0 - (x * x + y * y))
    return float(np.maximum(v, 0).sum() * grid.cell_area), report


def ours_coarse_to_fine():
    def build(grid):
        x, y = grid.mesh()
        return FFTOperator(grid), 1.0 - (x * x + y * y)

    grid = Grid(CELLS, HALF_WIDTH)
    v, report = solve_coarse_to_fine(grid, build, levels=2)
    return float(np.maximum(v, 0).sum() * grid.cell_area), report


def theirs(pentol=1e-10):
    from ContactMechanics import FreeFFTElasticHalfSpace
    from ContactMechanics.Optimization import constrained_conjugate_gradients
    from SurfaceTopography import Topography

    # Physical units: R = 1, depth 0.01, E* = 1; L = sqrt(2 h R).
    radius, depth = 1.0, 0.01
    length = np.sqrt(2 * depth * radius)
    size = 2 * HALF_WIDTH * length
    x = (np.arange(CELLS) + 0.5) * size / CELLS - size / 2
    X, Y = np.meshgrid(x, x, indexing="ij")
    topography = Topography(-(X**2 + Y**2) / (2 * radius), physical_sizes=(size, size))
    substrate = FreeFFTElasticHalfSpace((CELLS, CELLS), young=1.0, physical_sizes=(size, size))
    result = constrained_conjugate_gradients(substrate, topography, offset=depth, pentol=pentol)
    # P = h L P0 / lambda with lambda = 1/(pi E*): P0 = P / (pi h L).
    return float(result.jac.sum() / (np.pi * depth * length)), result


def main():
    ours()  # warm the kernel caches, as ContactMechanics builds its own per call
    t_ours, (p_ours, report) = best_of(ours)
    print(f"nanoindent_ase semismooth Newton: {t_ours:.3f} s  P0 = {p_ours:.6f} "
          f"(Hertz {HERTZ_P0:.6f}, rel. diff {abs(p_ours / HERTZ_P0 - 1):.1e}), "
          f"{report.iterations} Newton / {report.krylov_iterations} inner GMRES iterations")
    ours_coarse_to_fine()
    t_c2f, (p_c2f, report) = best_of(ours_coarse_to_fine)
    print(f"nanoindent_ase coarse-to-fine:    {t_c2f:.3f} s  P0 = {p_c2f:.6f} "
          f"(rel. diff {abs(p_c2f / HERTZ_P0 - 1):.1e}), {report.iterations} Newton iterations "
          f"on the finest grid")
    try:
        runs = []
        # pentol is an absolute penetration (depth 0.01 here): 1e-8 matches our 1e-6
        # relative residual, 1e-10 is ContactMechanics' tighter setting.
        for pentol in (1e-8, 1e-10):
            t, (p_cm, result) = best_of(lambda tol=pentol: theirs(tol))
            runs.append(t)
            print(f"ContactMechanics constrained CG (pentol {pentol:g}): {t:.3f} s  "
                  f"P0 = {p_cm:.6f} (rel. diff {abs(p_cm / HERTZ_P0 - 1):.1e}), "
                  f"{result.nit} iterations")
    except ImportError:
        print("ContactMechanics is not installed: pip install '.[bench]'")
        return
    t_cm = min(runs)  # the baseline is ContactMechanics' faster run
    print(f"time ratio ours / ContactMechanics = {t_ours / t_cm:.2f} (plain), "
          f"{t_c2f / t_cm:.2f} (coarse-to-fine)  (target <= 0.5)")


if __name__ == "__main__":
    main()
