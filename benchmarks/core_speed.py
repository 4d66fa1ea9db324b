"""Speed and accuracy of one BEM solve (issue: core), against the paper's dense solver.

Run: ``python -m benchmarks.core_speed`` (``--units`` prints only the figures of issue 15
as ratios to one 128 x 128 TD operator application with numpy's transforms, CPU time, best
of several, interleaved: one TD solve to 1e-4 at h/d = 1, nu = 0, a 50-depth TD curve,
and single applications on the small grids 24-64, for each FFT backend installed: numpy,
and with ``.[fftw]`` pyFFTW's estimated and measured plans).
The full run prints, for the blunted Berkovich at h/d = 1,
nu = 0 (with TD) and nu = 0.5, the grid, P0, its error against the finest grid's
Richardson extrapolation, wall time, Newton and Krylov iterations; then the timing of
``solve(..., tol=1e-4)`` and of the paper preset as ratios to the paper's own method
(dense 32 x 32 generalized Newton with direct inner solves), run in the same process, and
the time of a 50-depth TD load curve by continuation.
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

from benchmarks._timing import best_of, cpu_of
from nanoindent_ase import BluntedBerkovich, solve
from nanoindent_ase.bem import FFTOperator, Grid
from nanoindent_ase.model import ContactProblem, solve_sweep

CURVE_DEPTHS = np.linspace(0.02, 1.0, 50)


def _backends() -> list[str]:
    """numpy always; the FFTW backends where pyFFTW is installed (``.[fftw]``)."""
    try:
        import pyfftw  # noqa: F401
    except ImportError:
        return ["numpy"]
    return ["numpy", "pyfftw", "pyfftw-measure"]


def units(repeats: int = 5) -> None:
    """The issue-15 figures in units of one 128^2 TD operator application (numpy's
    transforms: the default backend is the unit for every backend), CPU time, best of
    ``repeats``, all jobs interleaved."""
    warnings.simplefilter("ignore")
    tip = BluntedBerkovich()
    problem = ContactProblem.create(tip, 1.0, 0.0)
    backends = _backends()
    jobs = {}
    for backend in backends:
        for cells in (24, 32, 48, 64, 128):
            grid = Grid(cells, 3.0)
            operator = FFTOperator(grid, problem.coupling(grid), fft_backend=backend)
            field = np.maximum(problem.rhs(grid), 0.0)
            count = int(20 * (128 / cells) ** 2)

            def applications(operator=operator, field=field, count=count):
                for _ in range(count):
                    operator.apply(field)

            jobs[("apply", backend, cells)] = (applications, count)
        jobs[("solve", backend)] = (lambda b=backend: solve(tip, 1.0, 0.0, tol=1e-4,
                                                          fft_backend=b), 1)
        jobs[("curve", backend)] = (lambda b=backend: solve_sweep(
            tip, CURVE_DEPTHS, 0.3, tol=1e-4, fft_backend=b), 1)
    for job, _ in jobs.values():  # warm-up: kernel spectra, buffers, FFTW plans
        job()
    best = dict.fromkeys(jobs, np.inf)
    results = {}
    for _ in range(repeats):  # interleaved, so that machine load hits all alike
        for name, (job, count) in jobs.items():
            seconds, results[name] = cpu_of(job)
            best[name] = min(best[name], seconds / count)
    one = best[("apply", "numpy", 128)]
    print(f"one 128^2 TD operator application (numpy): {1e3 * one:.2f} ms CPU = 1 unit")
    for backend in backends:
        own = best[("apply", backend, 128)]
        small = ", ".join(f"{cells}^2 {1e6 * best[('apply', backend, cells)]:.0f} us"
                          for cells in (24, 32, 48, 64))
        s, curve = results[("solve", backend)], results[("curve", backend)]
        print(f"\n[{backend}] one 128^2 application {own / one:.2f} units; {small}")
        print(f"  TD solve to 1e-4, h/d = 1, nu = 0: {best[('solve', backend)] / one:6.1f} units "
              f"({best[('solve', backend)] / own:5.1f} of its own applications, "
              f"{1e3 * best[('solve', backend)]:.0f} ms; target 55 units, 45 ms), "
              f"P0 = {s.P0:.8f}, grids {s.grids}, {s.iterations} Newton / "
              f"{s.krylov_iterations} Krylov")
        print(f"  50-depth TD curve (nu = 0.3):      {best[('curve', backend)] / one:6.1f} units "
              f"({best[('curve', backend)] / own:5.1f} of its own applications, "
              f"{1e3 * best[('curve', backend)]:.0f} ms; target 600 units), grids "
              f"{curve.grids}, {curve.newton_iterations} Newton, sum P0 = {curve.P0.sum():.8f}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--units", action="store_true",
                        help="only the ratios to one 128^2 operator application")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    if args.units:
        units(args.repeats)
        return
    warnings.simplefilter("ignore")
    tip = BluntedBerkovich()
    for nu in (0.0, 0.5):
        reference = solve(tip, 1.0, nu, tol=1e-5)
        exact = reference.P0_extrapolated
        print(f"\nnu = {nu}: reference P0 = {exact:.6f} (extrapolated from "
              f"{reference.grids[-2:]} cells, half-width {reference.half_width:.3f})")
        print(f"{'grid':>6} {'P0':>10} {'rel.err':>9} {'seconds':>8} {'newton':>6} {'krylov':>6}")
        for cells in (32, 48, 64, 96, 128, 192):
            seconds, s = best_of(lambda c=cells, nu=nu, hw=reference.half_width: solve(
                tip, 1.0, nu, grid=Grid(c, hw)))
            print(f"{cells:>6} {s.P0:>10.6f} {abs(s.P0 - exact) / exact:>9.1e} {seconds:>8.3f} "
                  f"{s.iterations:>6} {s.krylov_iterations:>6}")

    baseline, paper = best_of(lambda: solve(tip, 1.0, 0.0, grid="paper", operator="dense"))
    fft_paper, _ = best_of(lambda: solve(tip, 1.0, 0.0, grid="paper"))
    auto, s = best_of(lambda: solve(tip, 1.0, 0.0, tol=1e-4))
    print("\nbaseline: paper's method, dense 32 x 32 generalized Newton, direct inner solves:"
          f" {baseline:.3f} s (P0 = {paper.P0:.5f}, error estimate {paper.error_estimate:.1e})")
    print(f"paper preset, FFT operator:       {fft_paper:.3f} s  ratio {fft_paper / baseline:.2f}")
    print(f"TD solve to tol=1e-4 (grid auto): {auto:.3f} s  ratio {auto / baseline:.2f}  "
          f"(error estimate {s.error_estimate:.1e}, grids {s.grids})")
    # The whole range, not one point: how deep the refinement must go (96 ... 192 cells)
    # varies from case to case. Each stops at an error estimate <= 1e-4; that the true
    # error is too is checked against converged references in error_estimates.py.
    times, stops = [], []
    for h in (0.05, 0.2, 0.5, 1.0, 2.0, 4.0):
        for nu in (-0.5, 0.0, 0.3):
            seconds, s = best_of(lambda h=h, nu=nu: solve(tip, h, nu, tol=1e-4), repeats=5)
            times.append(seconds)
            stops.append(s.grids[-1])
    times = np.array(times)
    print(f"TD solve to tol=1e-4 over h/d = 0.05 ... 4, nu = -0.5, 0, 0.3 ({times.size} cases):"
          f" median {np.median(times):.3f} s, max {times.max():.3f} s; stopping grids "
          + ", ".join(f"{n}: {stops.count(n)}" for n in sorted(set(stops))))
    depths = np.linspace(0.02, 1.0, 50)
    sweep_time, sweep = best_of(lambda: solve_sweep(tip, depths, 0.3, tol=1e-4), repeats=2)
    paper_curve, _ = best_of(lambda: [solve(tip, h, 0.3, grid="paper", operator="dense")
                                      for h in depths], repeats=1)
    print(f"50-depth TD load curve, BEM sweep to tol=1e-4 (nu = 0.3): {sweep_time:.3f} s "
          f"(error estimate {sweep.error_estimate.max():.1e}, grids {sweep.grids}); "
          f"the paper's method per depth: {paper_curve:.3f} s, ratio "
          f"{sweep_time / paper_curve:.2f}")


if __name__ == "__main__":
    main()
