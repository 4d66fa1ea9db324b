"""LiF and KCl under the paper's blunted Berkovich tip, through ASE and pymatgen.

    python examples/lif_kcl.py [figure.png]

1. Builds the two rocksalt crystals with ``ase.build.bulk`` and as pymatgen ``Structure``
   objects, and attaches an ``IndentationCalculator`` (elastic constants by formula
   look-up: the single-crystal values of the shipped database) to get the reduced
   modulus against the default diamond tip, isotropic and for the (001) cleavage plane.
2. Reproduces the setting of the paper's Figs. 4 and 6 with its isotropic presets
   (``LiF-paper``: 114 GPa, 0.2; ``KCl-paper``: 24.1 GPa, 0.29) and its diamond
   (``indenter="paper"``): load curves with and without TD at d = 31.7 nm (LiF) and
   31.5 nm (KCl) up to 30 nm, the loads at 25 nm, and the modulus bias of eq. 11.
3. Plots the curves log-log with the relative deviation (like Figs. 4/6) to the PNG.
"""

from __future__ import annotations

import sys
import warnings

import numpy as np
from ase.build import bulk
from pymatgen.core import Lattice, Structure
from pymatgen.io.ase import AseAtomsAdaptor

from nanoindent_ase.calculator import IndentationCalculator
from nanoindent_ase.plotting import plot_load_curves, save_figure

#: Lattice parameters (Å) and the paper's bluntness with TD (Table 2, nm).
CRYSTALS = {"LiF": (4.027, ("Li", "F"), 31.7), "KCl": (6.293, ("K", "Cl"), 31.5)}
DEPTH_NM = 25.0


def crystal_moduli():
    print("Reduced modulus with the diamond tip (1141 GPa, 0.07), single-crystal constants")
    for name, (a, species, _) in CRYSTALS.items():
        atoms = bulk(name, "rocksalt", a=a)
        structure = Structure.from_spacegroup("Fm-3m", Lattice.cubic(a), list(species),
                                              [[0, 0, 0], [0.5, 0.5, 0.5]])
        from_pmg = AseAtomsAdaptor.get_atoms(structure)
        for label, crystal, normal in (("ase bulk", atoms, None),
                                       ("pymatgen", from_pmg, None),
                                       ("ase bulk (001)", atoms, (0, 0, 1))):
            crystal.calc = IndentationCalculator(surface_normal=normal)
            m = crystal.calc.get_sample_moduli(crystal)
            print(f"  {name:4s} {label:15s} E = {m.E_GPa:6.1f} GPa  nu = {m.poisson:.3f}  "
                  f"M = {m.indentation_modulus_GPa:6.1f} GPa  E* = "
                  f"{m.reduced_modulus_GPa:6.1f} GPa")


def paper_setting():
    curves = []
    print(f"\nPaper setting (isotropic presets, paper's diamond), loads at h = {DEPTH_NM:g} nm")
    for name, (_, _, d) in CRYSTALS.items():
        calc = IndentationCalculator(elastic=f"{name}-paper", indenter="paper",
                                     bluntness_nm=d, max_depth_nm=30.0, n_points=60)
        pair = {}
        for tangential in (True, False):
            calc.set(tangential=tangential)
            curve = calc.get_load_curve()
            curves.append(curve)
            pair[tangential] = float(np.interp(DEPTH_NM, curve.depth_nm, curve.load_mN))
        calc.set(max_depth_nm=DEPTH_NM, tangential=True)
        bias = calc.get_modulus_bias()
        dev = (pair[True] - pair[False]) / pair[True]
        print(f"  {name}-paper  d = {d} nm  E* = {calc.get_reduced_modulus():.2f} GPa  "
              f"(method {curve.method}, error {curve.error_estimate:.1e})")
        print(f"    P(25 nm) with TD {pair[True]:.4f} mN, without TD {pair[False]:.4f} mN, "
              f"dev = {100 * dev:.2f} %")
        print(f"    E_TD/E_noTD at h_max/d = {bias.max_depth_over_d:.3f}: eq. 11 "
              f"{bias.ratio_eq11:.4f}, stiffness of the curves {bias.ratio_bem:.4f}; "
              f"eq. 12 {bias.ratio_eq12:.4f} -> the no-TD model overestimates E by "
              f"{bias.overestimate_percent:.2f} %")
    return curves


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    path = argv[0] if argv else "lif_kcl.png"
    crystal_moduli()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # E_s/E_i and h/d validity notes do not apply here
        curves = paper_setting()
    fig = plot_load_curves(curves, loglog=True, deviation=True,
                           title="LiF (d = 31.7 nm) and KCl (d = 31.5 nm), refined Berkovich model")
    save_figure(fig, path)
    print(f"\nfigure written to {path}")


if __name__ == "__main__":
    main()
