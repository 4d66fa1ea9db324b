"""Speed of the anisotropic refined model: kernel assembly, and a TD solve against the isotropic.

1. Kernel assembly for one crystal (LiF), orientation ((011), azimuth 10 deg) and grid:
   the Green's tensor series, the exact cell tables, their padded spectra and the
   preconditioner (``AnisotropicKernels`` built afresh each repeat, so nothing is cached).
   Target: <= 0.5 s.
2. A TD solve of the blunted Berkovich at h/d = 0.5 on the same grid, anisotropic kernels
   (already assembled: held by the substrate the user keeps) against the isotropic kernels
   at LiF's VRH Poisson ratio, interleaved. Target: <= 2x.

CPU time (``time.process_time``), best of ``--repeats``; the ratios are against the
baseline measured in the same run.

Run: ``PYTHONPATH=. nice python benchmarks/anisotropy_speed.py [--cells 128] [--repeats 5]``.
"""

from __future__ import annotations

import argparse
import time
import warnings

from nanoindent_ase.bem import Grid
from nanoindent_ase.bem.anisotropic import AnisotropicKernels
from nanoindent_ase.materials import get_material
from nanoindent_ase.model import ContactProblem, Substrate
from nanoindent_ase.tips import BluntedBerkovich


def cpu(fn):
    start = time.process_time()
    out = fn()
    return time.process_time() - start, out


def assemble(voigt, cells):
    kernels = AnisotropicKernels.create(voigt, (0, 1, 1), 10.0)
    kernels.spectra(cells)
    kernels.periodic_inverse(cells)
    return kernels


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, nargs="+", default=[64, 128, 192])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    crystal = get_material("LiF")
    tip = BluntedBerkovich()
    print("| cells | assembly (s) | isotropic TD solve (s) | anisotropic TD solve (s) | "
          "ratio | Newton its iso/aniso | P0 iso | P0 aniso |")
    print("|---|---|---|---|---|---|---|---|")
    for cells in args.cells:
        assembly = min(cpu(lambda c=cells: assemble(crystal.voigt_GPa, c))[0]
                       for _ in range(args.repeats))
        substrate = Substrate.anisotropic(crystal.voigt_GPa, (0, 1, 1), 10.0)
        aniso = ContactProblem.create(tip, 0.5, substrate=substrate)
        iso = ContactProblem.create(tip, 0.5, crystal.poisson_vrh)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            half_width = aniso.fitted_domain()[0]
        grid = Grid(cells, half_width)
        aniso.solve_on(grid)  # warm: the kernels of this grid, the scratch buffers
        iso.solve_on(grid)
        best = {"iso": float("inf"), "aniso": float("inf")}
        results = {}
        for _ in range(args.repeats):  # interleaved
            for key, problem in (("iso", iso), ("aniso", aniso)):
                seconds, results[key] = cpu(lambda p=problem, g=grid: p.solve_on(g))
                best[key] = min(best[key], seconds)
        print(f"| {cells} | {assembly:.3f} | {best['iso']:.3f} | {best['aniso']:.3f} | "
              f"{best['aniso'] / best['iso']:.2f} | {results['iso'].report.iterations}/"
              f"{results['aniso'].report.iterations} | {results['iso'].P0:.5f} | "
              f"{results['aniso'].P0:.5f} |", flush=True)


if __name__ == "__main__":
    main()
