"""The effect of elastic anisotropy on the refined model, and the isotropic approximation's error.

For each crystal (LiF, KCl, NaCl, MgO, W, Cu, Al, Si), face ((001), (011), (111)), tip
(paraboloid, blunted Berkovich) and depth (h/d = 0.25, 1), four problems are solved on one
grid (``nanoindent_ase.model.anisotropic_P0``): the crystal's kernels with and without TD,
and the isotropic kernels at the Voigt-Reuss-Hill Poisson ratio with and without TD, all
scaled by the face's Vlassak-Nix modulus M. Columns:

- ``noTD/VN``: no-TD load on the crystal over the isotropic no-TD load with modulus M
  (for the paraboloid: over Hertz with M, on the same grid), minus 1: the non-circular
  contact's effect;
- ``TD/noTD`` crystal and ``TD/noTD`` VRH: the refined model's TD factor on the crystal
  and in the isotropic approximation;
- ``model error``: crystal TD load over the approximation's (VN modulus + VRH TD), minus 1.

A second table turns the Berkovich on (001) (and on (011)) by the tip azimuth.

Run: ``PYTHONPATH=. nice python benchmarks/anisotropy_effect.py [--grid 64] [--out PATH]``.
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

from nanoindent_ase.bem import Grid
from nanoindent_ase.materials import get_material
from nanoindent_ase.model import Substrate, anisotropic_P0
from nanoindent_ase.tips import BluntedBerkovich, Paraboloid

MATERIALS = ("LiF", "KCl", "NaCl", "MgO", "W", "Cu", "Al", "Si")
FACES = {"(001)": (0, 0, 1), "(011)": (0, 1, 1), "(111)": (1, 1, 1)}
TIPS = {"paraboloid": Paraboloid(), "berkovich": BluntedBerkovich()}
DEPTHS = (0.25, 1.0)
AZIMUTHS = {"(001)": (0.0, 15.0, 30.0, 45.0, 90.0), "(011)": (0.0, 30.0, 60.0, 90.0, 180.0)}


def zener(voigt):
    return 2 * voigt[3, 3] / (voigt[0, 0] - voigt[0, 1])


def effect_table(grid: int) -> list[str]:
    lines = ["| crystal | Zener | face | tip | h/d | M (GPa) | nu VRH | noTD/VN - 1 | "
             "TD/noTD crystal | TD/noTD VRH | model error | est. error |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name in MATERIALS:
        crystal = get_material(name)
        for face, normal in FACES.items():
            substrate = Substrate.anisotropic(crystal.voigt_GPa, normal)
            for tip_name, tip in TIPS.items():
                for h in DEPTHS:
                    r = anisotropic_P0(None, tip, h, poisson=crystal.poisson_vrh, grid=grid,
                                       substrate=substrate)
                    lines.append(
                        f"| {name} | {zener(crystal.voigt_GPa):.2f} | {face} | {tip_name} | "
                        f"{h:g} | {r.modulus_GPa:.1f} | {r.poisson:.3f} | "
                        f"{r.no_td_effect:+.2e} | {r.P0_td / r.P0_no_td:.5f} | "
                        f"{r.P0_iso_td / r.P0_iso_no_td:.5f} | {r.model_error:+.2e} | "
                        f"{r.error_estimate:.1e} |")
                    print(lines[-1], flush=True)
    return lines


def rotation_table(grid: int, h: float = 0.25) -> list[str]:
    lines = ["| crystal | face | azimuth (deg) | P0 TD | P0 no TD | TD change vs 0 deg | "
             "no-TD change vs 0 deg |", "|---|---|---|---|---|---|---|"]
    tip = BluntedBerkovich()
    for name in MATERIALS:
        crystal = get_material(name)
        for face, azimuths in AZIMUTHS.items():
            base = None
            target = None
            for azimuth in azimuths:
                substrate = Substrate.anisotropic(crystal.voigt_GPa, FACES[face], azimuth)
                if target is None:  # one grid for every azimuth: only the crystal turns
                    first = anisotropic_P0(None, tip, h, poisson=crystal.poisson_vrh,
                                           grid=grid, substrate=substrate)
                    target = Grid(grid, first.half_width * 1.05)
                r = anisotropic_P0(None, tip, h, poisson=crystal.poisson_vrh, grid=target,
                                   substrate=substrate)
                if base is None:
                    base = r
                lines.append(f"| {name} | {face} | {azimuth:g} | {r.P0_td:.6f} | "
                             f"{r.P0_no_td:.6f} | {r.P0_td / base.P0_td - 1:+.2e} | "
                             f"{r.P0_no_td / base.P0_no_td - 1:+.2e} |")
                print(lines[-1], flush=True)
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", type=int, default=64)
    parser.add_argument("--out", default="benchmarks/results/anisotropy_effect.md")
    args = parser.parse_args(argv)
    start = time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # h/d = 1 sits at the paraboloid cap's limit
        effect = effect_table(args.grid)
        rotation = rotation_table(args.grid)
    seconds = time.process_time() - start
    text = "\n".join([
        "# Anisotropy and the refined model (benchmarks/anisotropy_effect.py)", "",
        f"One {args.grid}x{args.grid} grid per row, its domain fitted to the largest of the "
        "four contacts; P0 of all four problems scaled by the face's Vlassak-Nix modulus M. "
        "Tip azimuth 0: the first Berkovich face normal along [100] on (001) and (011), "
        "along [2-1-1] on (111). `est. error` is the largest grid-refinement estimate of the "
        "four P0 (the ratios share the grid, so most of it cancels in them).", "",
        *effect, "", "## The Berkovich turned on the face (h/d = 0.25)", "",
        "Physically P0 repeats every 30 deg on (001) and every 60 deg on (011) (the tip's "
        "three-fold and the face's four- or two-fold symmetry); 90 deg on (001) and 180 deg "
        "on (011) map the grid onto itself, the other angles do not, so their changes "
        "include the discretisation's dependence on the tip's orientation on the grid.", "",
        *rotation, "", f"CPU time: {seconds:.0f} s.", ""])
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text)
    print(f"written {args.out} ({seconds:.0f} s CPU)")


if __name__ == "__main__":
    main()
