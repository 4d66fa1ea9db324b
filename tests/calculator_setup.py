"""The crystal and the calculator settings the calculator tests share."""
from __future__ import annotations

from ase.build import bulk

from nanoindent_ase.calculator import IndentationCalculator


def lif_crystal():
    """Rock-salt LiF at its room-temperature lattice constant (4.027 A)."""
    return bulk("LiF", "rocksalt", a=4.027)


def make_calc(**kw) -> IndentationCalculator:
    """An IndentationCalculator on a short, cheap curve unless told otherwise."""
    kw.setdefault("bluntness_nm", 31.7)
    kw.setdefault("max_depth_nm", 25.0)
    kw.setdefault("n_points", 5)
    return IndentationCalculator(**kw)
