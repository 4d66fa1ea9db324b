"""Cheap models of P0: the shipped tables by name and tip, and the paper's formula (eq. 7).

:func:`table_for` gives the table that serves a tip (or None): the q-tables
(:class:`~.tables_q.UniversalTable`) for the paper's tip and the paraboloid, the depth
tables (:class:`~.tables_depth.DepthTable`) for the exact blunted Berkovich and the
sphere, and the self-similar families (:class:`~.tables_coupling.CouplingTable`) for
cones and ideal pyramids. :func:`load_table` reads a shipped table, :func:`build_table`
rebuilds any of them by BEM (``nanoindent build-table NAME``), and
:class:`PowerLawFormula` is eq. 7 fitted to a q-table.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..resources import data_path
from ..tips import BluntedBerkovich, Cone, Paraboloid, Pyramid, Sphere, Tip
from ..validation import check_poisson
from .tables_build import COUPLING_SPECS, DEPTH_SPECS, build_coupling_table, build_depth_table
from .tables_coupling import CouplingTable
from .tables_depth import DepthTable
from .tables_q import Q_MAX, UniversalTable, build_q_table, coupling_strength

__all__ = [
    "UniversalTable", "build_table", "load_table", "table_for", "coupling_strength",
    "PowerLawFormula", "formula_for", "TABLE_FILES", "Q_MAX", "TABLE_NAMES", "table_name",
    "DepthTable", "CouplingTable",
]

#: Shipped tables per table name: the q-tables of this module, the depth tables
#: (:class:`DepthTable`) and the self-similar families (:class:`CouplingTable`).
TABLE_FILES = {
    "berkovich": "p0_table_berkovich.json",
    "paraboloid": "p0_table_paraboloid.json",
    "berkovich-exact": "p0_table_berkovich_exact.json",
    "sphere": "p0_table_sphere.json",
    "cone": "p0_table_cone.json",
    "pyramid3": "p0_table_pyramid3.json",
    "pyramid4": "p0_table_pyramid4.json",
}
#: Table names, in build order.
TABLE_NAMES = tuple(TABLE_FILES)


def build_table(tip_name: str = "berkovich", *, nodes=None, tol: float | None = None,
                check_tol: float | None = None, progress: bool = False, workers: int = 1):
    """Build one shipped table by BEM (what ``nanoindent build-table NAME`` runs).

    Parameters
    ----------
    tip_name : str
        A key of :data:`TABLE_FILES`: ``berkovich``, ``paraboloid`` (q-tables, ``nodes``
        an int, default 31, ``tol`` 2e-5), ``berkovich-exact``, ``sphere``
        (:class:`DepthTable`, ``nodes = (n_h, n_eps)``), ``cone``, ``pyramid3``,
        ``pyramid4`` (:class:`CouplingTable`, ``nodes`` an int).
    nodes, tol, check_tol : optional
        Node counts and BEM tolerances (defaults: each table's shipped build).
    progress : bool
        Show tqdm bars.
    workers : int
        Processes for the BEM solves of the depth and family tables.
    """
    name = table_name(tip_name)
    if name in DEPTH_SPECS:
        if nodes is not None and np.ndim(nodes) != 1:
            raise ValueError(f"the {name} table needs nodes = (n_h, n_eps), got {nodes!r}")
        return build_depth_table(name, nodes=None if nodes is None else tuple(nodes),
                                 tol=tol, check_tol=check_tol, progress=progress,
                                 workers=workers)
    if nodes is not None and np.ndim(nodes) != 0:
        raise ValueError(f"the {name} table needs one node count, got {nodes!r}")
    if name in COUPLING_SPECS:
        return build_coupling_table(name, nodes=nodes, tol=tol, check_tol=check_tol,
                                    progress=progress, workers=workers)
    return build_q_table(name, int(nodes or 31), float(tol or 2e-5), progress)


#: CLI tip names that map onto a table name.
_ALIASES = {"berkovich-ideal": "pyramid3", "cube-corner": "pyramid3", "cubecorner": "pyramid3",
            "vickers": "pyramid4", "hertz": "paraboloid"}


def table_name(name: str) -> str:
    """The table name for a table or CLI tip name (``vickers`` -> ``pyramid4``,
    ``cone:70.3`` -> ``cone``, ``sphere:500`` -> ``sphere``)."""
    key = str(name).strip().lower()
    key = _ALIASES.get(key, key)
    head = key.partition(":")[0].strip()
    if head in ("cone", "sphere", "paraboloid", "hertz"):
        key = _ALIASES.get(head, head)
    if key not in TABLE_FILES:
        raise ValueError(f"no shipped table {name!r}; have {', '.join(TABLE_FILES)}")
    return key


@lru_cache(maxsize=16)
def load_table(tip_name: str = "berkovich"):
    """The shipped table by name (see :data:`TABLE_FILES`; tip names such as ``vickers``
    map to their family). Self-similar tables come unbound: use :func:`table_for`.

    ``load_table.cache_clear()`` drops the loaded tables (e.g. after a rebuild).
    """
    name = table_name(tip_name)
    path = data_path(TABLE_FILES[name])
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(
            f"table {path} is missing; rebuild it with `nanoindent build-table {name}`"
        ) from None
    kind = data.get("kind", "q")
    if kind == "depth":
        return DepthTable.from_dict(data)
    if kind == "coupling":
        return CouplingTable.from_dict(data)
    return UniversalTable.from_dict(data)


def _name_and_cot(tip: Tip) -> tuple[str, float | None] | None:
    if type(tip) not in (BluntedBerkovich, Paraboloid, Sphere, Cone, Pyramid):
        return None  # subclasses may change the geometry: no table serves them exactly
    if isinstance(tip, BluntedBerkovich):
        if tip.face_angle != BluntedBerkovich().face_angle:
            return None  # the orientation is a rotation: any serves
        if tip.shape == "paraboloid" and tip.coupling == "paper":
            return "berkovich", None
        if tip.shape == "exact" and tip.coupling == "exact":
            return "berkovich-exact", None
        return None
    if isinstance(tip, Paraboloid):
        return "paraboloid", None
    if isinstance(tip, Sphere):
        return "sphere", None
    if isinstance(tip, Cone):
        return "cone", 1.0 / tip.tan_length()
    if isinstance(tip, Pyramid) and tip.faces in (3, 4):
        return f"pyramid{int(tip.faces)}", 1.0 / tip.tan_length()
    return None


def table_for(tip: Tip):
    """The shipped table that serves ``tip`` exactly, or None.

    The paper's tip and the paraboloid get their q-table (:class:`UniversalTable`), the
    exact blunted Berkovich (face angle 65.3 deg, exact coupling) and the sphere a
    :class:`DepthTable`, cones and 3- or 4-faced ideal pyramids their family's
    :class:`CouplingTable` bound to the tip's angle. Every table has
    ``covers(h_over_d, poisson)``: outside it, run the BEM.
    """
    found = _name_and_cot(tip)
    if found is None:
        return None
    name, cot = found
    try:
        table = load_table(name)
    except FileNotFoundError:
        return None
    return table if cot is None else table.bind(cot, tip.label())


@dataclass(frozen=True)
class PowerLawFormula:
    """Eq. 7: ``P0(h/d) = P0_half + b(nu) (h/d)^chi(nu)``, b and chi fitted to the table.

    ``b`` and ``chi`` are fitted over ``h/d`` in [0.1, 1] at each tabulated ``nu`` and
    interpolated in ``nu``; ``error_estimate`` is the largest relative difference to the
    table over that range.
    """

    poisson: np.ndarray
    b: np.ndarray
    chi: np.ndarray
    P0_half: float
    error_estimate: float

    def coefficients(self, poisson):
        nu = check_poisson(poisson)
        return (float(np.interp(nu, self.poisson, self.b)),
                float(np.interp(nu, self.poisson, self.chi)))

    def __call__(self, h_over_d, poisson, *, tangential: bool = True):
        h = np.asarray(h_over_d, dtype=float)
        if not tangential:
            return np.full(h.shape, self.P0_half)
        b, chi = self.coefficients(poisson)
        return self.P0_half + b * h**chi


@lru_cache(maxsize=4)
def formula_for_name(tip_name: str) -> PowerLawFormula:
    """Eq. 7 fitted to the q-table ``berkovich`` or ``paraboloid``."""
    from .table1 import fit_power_law

    table = load_table(tip_name)
    if not isinstance(table, UniversalTable):
        raise ValueError(f"eq. 7 is fitted to the q-tables only, not to {tip_name!r}")
    poissons = np.round(np.arange(-0.9, 0.4501, 0.05), 10)
    h = np.linspace(0.1, 1.0, 19)
    bs, chis, worst = [], [], 0.0
    for nu in poissons:
        exact = table(h, nu)
        b, chi, _, _ = fit_power_law(h, exact, table.P0_half)
        bs.append(b)
        chis.append(chi)
        worst = max(worst, float(np.max(np.abs(table.P0_half + b * h**chi - exact) / exact)))
    # nu = 0.5: no TD (b = 0); chi is immaterial, continue it flat.
    poissons = np.append(poissons, 0.5)
    bs.append(0.0)
    chis.append(chis[-1])
    return PowerLawFormula(poissons, np.array(bs), np.array(chis), table.P0_half,
                           worst + table.error_estimate)


def formula_for(tip: Tip) -> PowerLawFormula | None:
    """Eq. 7 fitted to the tip's q-table (the paper's tip, the paraboloid), else None."""
    table = table_for(tip)
    return formula_for_name(table.tip_name) if isinstance(table, UniversalTable) else None
