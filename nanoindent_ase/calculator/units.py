"""Conversion factors between the package's units (GPa, nm, mN) and ASE's (eV, Å)."""

from __future__ import annotations

from ase import units

__all__ = ["GPA_TO_ASE", "NM_TO_ASE", "MN_TO_ASE", "MN_PER_NM_TO_ASE"]

#: eV/Å^3 per GPa.
GPA_TO_ASE = units.GPa
#: Å per nm.
NM_TO_ASE = units.nm
#: eV/Å per mN: 1 mN = 1e-3 N and 1 N = 1 J/m.
MN_TO_ASE = 1e-3 * units.J / units.m
#: eV/Å^2 per mN/nm.
MN_PER_NM_TO_ASE = MN_TO_ASE / NM_TO_ASE
