"""Cheap models of P0: the shipped tables and the paper's formula (eq. 7).

:func:`table_for` gives the table that serves a tip (or None): the q-tables below for the
paper's tip and the paraboloid, and the tables of :mod:`.tables_grid` for the exact
blunted Berkovich, the sphere, cones and ideal pyramids. :func:`build_table` rebuilds any
of them by BEM (``nanoindent build-table NAME``).

For the paper's tip (and the paraboloid) the right-hand side of eq. 15 does not depend on
the depth, and ``h/d`` and ``nu`` enter only through the TD coupling
``c(M) = sqrt(2 h/d) eps / s(M)``. So P0 is a function of one number,

    q = eps(nu) sqrt(h/d),

and a one-dimensional table of converged BEM values, interpolated by a cubic spline,
covers every Poisson ratio and depth at once. Its stored error is the BEM error of the
nodes plus the interpolation error measured against BEM points between them.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.interpolate import CubicSpline

from ..resources import data_path
from ..tips import BluntedBerkovich, Cone, Paraboloid, Pyramid, Sphere, Tip
from ..validation import check_poisson
from .tables_build import COUPLING_SPECS, DEPTH_SPECS, build_coupling_table, build_depth_table
from .tables_grid import CouplingTable, DepthTable, td_eps

__all__ = [
    "UniversalTable", "build_table", "load_table", "table_for", "coupling_strength",
    "PowerLawFormula", "formula_for", "TABLE_FILES", "Q_MAX", "TABLE_NAMES", "table_name",
    "DepthTable", "CouplingTable",
]

#: Largest tabulated q = eps sqrt(h/d): eps <= 0.737 for nu >= -0.9 and h/d up to 1.
Q_MAX = 0.75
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


def coupling_strength(h_over_d, poisson):
    """``q = eps(nu) sqrt(h/d)``, the one number P0 depends on for depth-independent gaps.

    Elementwise on arrays (broadcast); the callers validate ``h/d`` and ``nu``.
    """
    nu = np.asarray(poisson, dtype=float)
    return (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu)) * np.sqrt(np.asarray(h_over_d, dtype=float))


@dataclass(frozen=True)
class UniversalTable:
    """P0 as a cubic spline in ``q = eps sqrt(h/d)`` for one tip.

    Attributes
    ----------
    tip_name : str
    q : ndarray
        Nodes.
    P0 : ndarray
        Converged BEM values at the nodes.
    node_error : float
        Largest relative BEM error estimate of a node.
    interpolation_error : float
        Largest relative difference between the spline and BEM solutions midway between
        nodes.
    tol : float
        The tolerance the nodes were solved to.
    """

    tip_name: str
    q: np.ndarray
    P0: np.ndarray
    node_error: float
    interpolation_error: float
    tol: float

    @property
    def error_estimate(self) -> float:
        """Relative error of an interpolated P0 (node error plus interpolation error)."""
        return self.node_error + self.interpolation_error

    @property
    def P0_half(self) -> float:
        """P0 without TD (q = 0: nu = 0.5, or the model without TD)."""
        return float(self.P0[0])

    def _spline(self):
        return _spline(self.q.tobytes(), self.P0.tobytes())

    #: The q-tables store P0 only (the areas were not kept when they were built).
    has_contact_area = False

    @property
    def h_over_d_range(self) -> tuple[float, float]:
        """Depths covered at every Poisson ratio in :attr:`poisson_range` (q <= q_max at
        eps = 0.75); :meth:`covers` checks q itself, which reaches deeper for nu near 0.5."""
        return 0.0, float((self.q[-1] / 0.75) ** 2)

    @property
    def poisson_range(self) -> tuple[float, float]:
        return -1.0, 0.5

    def _checked(self, h_over_d, poisson):
        h = np.asarray(h_over_d, dtype=float)
        if np.any(~np.isfinite(h)) or np.any(h <= 0):
            raise ValueError(f"h_over_d must be positive and finite, got {h_over_d!r}")
        nu = np.asarray(poisson, dtype=float)
        if np.any(~np.isfinite(nu)) or np.any(nu <= -1) or np.any(nu > 0.5):
            raise ValueError(f"poisson ratio must be in (-1, 0.5], got {poisson!r}")
        return h, nu

    def covers(self, h_over_d, poisson, tangential: bool = True) -> bool:
        """True when every ``(h/d, nu)`` has ``q = eps sqrt(h/d)`` inside the table."""
        try:
            h, nu = self._checked(h_over_d, poisson)
        except ValueError:
            return False
        return (not tangential) or bool(np.all(coupling_strength(h, nu)
                                               <= self.q[-1] * (1 + 1e-12)))

    def _q(self, h, nu):
        q = coupling_strength(h, nu)
        if np.any(q > self.q[-1] * (1 + 1e-12)):
            raise ValueError(
                f"eps(nu) sqrt(h/d) = {float(np.max(q)):.3g} is beyond the table "
                f"(q <= {self.q[-1]:.3g}); use method='bem'"
            )
        return q

    def __call__(self, h_over_d, poisson, tangential: bool = True) -> np.ndarray:
        """Interpolated P0 at depths ``h_over_d`` (broadcast with ``poisson``)."""
        h, nu = self._checked(h_over_d, poisson)
        if not tangential:
            return np.full(np.broadcast(h, nu).shape, self.P0_half)
        return self._spline()(self._q(h, nu))

    def derivative(self, h_over_d, poisson, tangential: bool = True) -> np.ndarray:
        """``dP0/d(h/d) = G'(q) eps / (2 sqrt(h/d))`` from the same spline (0 without TD)."""
        h, nu = self._checked(h_over_d, poisson)
        if not tangential:
            return np.zeros(np.broadcast(h, nu).shape)
        q = self._q(h, nu)
        return self._spline()(q, 1) * td_eps(nu) / (2.0 * np.sqrt(h))

    def check(self, h_over_d, poisson, tangential: bool = True) -> None:
        """Raise the ValueError :meth:`__call__` raises for ``(h/d, nu)`` outside the table
        (or not positive and finite), else nothing. ``q`` grows with ``h/d``: a range of
        depths is checked by its extremes."""
        h, nu = self._checked(h_over_d, poisson)
        if tangential:
            self._q(h, nu)

    def value_and_derivative(self, h_over_d, poisson,
                             tangential: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """``(P0, dP0/d(h/d))`` as :meth:`__call__` and :meth:`derivative` give them, from
        one pass of the checks, one ``eps`` and one ``sqrt(h/d)``."""
        self.check(h_over_d, poisson, tangential)
        return self.value_and_derivative_inside(h_over_d, poisson, tangential)

    def value_and_derivative_inside(self, h_over_d, poisson,
                                    tangential: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`value_and_derivative` without the checks, for depths :meth:`check` has
        passed (a caller evaluating a checked array in blocks)."""
        h = np.asarray(h_over_d, dtype=float)
        nu = np.asarray(poisson, dtype=float)
        if not tangential:
            shape = np.broadcast(h, nu).shape
            return np.full(shape, self.P0_half), np.zeros(shape)
        eps = td_eps(nu)
        root = np.sqrt(h)
        q = eps * root  # coupling_strength(h, nu), its factors kept for the derivative
        spline = self._spline()
        return spline(q), spline(q, 1) * eps / (2.0 * root)

    def contact_area(self, h_over_d, poisson, tangential: bool = True) -> np.ndarray:
        """Not stored in the q-tables: raises ValueError (see :attr:`has_contact_area`)."""
        raise ValueError(f"the {self.tip_name} table stores no contact area; use method='bem'")

    def to_dict(self) -> dict:
        return {
            "tip": self.tip_name, "q": self.q.tolist(), "P0": self.P0.tolist(),
            "node_error": self.node_error, "interpolation_error": self.interpolation_error,
            "tol": self.tol,
            "note": "P0 of eq. 15 as a function of q = eps(nu) sqrt(h/d); rebuilt by "
                    "`nanoindent build-table`",
        }

    @classmethod
    def from_dict(cls, data: dict) -> UniversalTable:
        q = np.asarray(data["q"], dtype=float)
        P0 = np.asarray(data["P0"], dtype=float)
        q.setflags(write=False)
        P0.setflags(write=False)
        return cls(data["tip"], q, P0, float(data["node_error"]),
                   float(data["interpolation_error"]), float(data["tol"]))


@lru_cache(maxsize=8)
def _spline(q_bytes: bytes, p_bytes: bytes) -> CubicSpline:
    return CubicSpline(np.frombuffer(q_bytes), np.frombuffer(p_bytes))


def _tip_by_name(name: str) -> Tip:
    return {"berkovich": BluntedBerkovich(), "paraboloid": Paraboloid()}[name]


def _build_q_table(tip_name: str, nodes: int, tol: float, progress: bool) -> UniversalTable:
    """Solve the BEM at ``nodes`` values of q in [0, Q_MAX] and check midpoints.

    Each node is solved at ``nu = 0`` with ``h/d = (q / eps(0))^2 = 4 q^2`` (any pair with
    the same q gives the same problem).
    """
    from . import solve

    tip = _tip_by_name(tip_name)
    q_nodes = np.linspace(0.0, Q_MAX, nodes)
    q_mid = 0.5 * (q_nodes[1:] + q_nodes[:-1])
    jobs = [("node", q) for q in q_nodes] + [("mid", q) for q in q_mid[::2]]
    if progress:
        from tqdm.auto import tqdm

        jobs = tqdm(jobs, desc=f"P0 table ({tip_name})", unit="solve")
    values: dict[str, list[float]] = {"node": [], "mid": []}
    errors = []
    for kind, q in jobs:
        if q == 0.0:
            solution = solve(tip, 0.25, 0.5, tol=tol)  # no TD at all
        else:
            solution = solve(tip, float((q / td_eps(0.0)) ** 2), 0.0, tol=tol)
        values[kind].append(solution.P0)
        errors.append(solution.error_estimate)
    P0 = np.array(values["node"])
    spline = CubicSpline(q_nodes, P0)
    mid = np.array(values["mid"])
    interpolation_error = float(np.max(np.abs(spline(q_mid[::2]) - mid) / mid))
    return UniversalTable(tip_name, q_nodes, P0, float(max(errors)), interpolation_error, tol)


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
    return _build_q_table(name, int(nodes or 31), float(tol or 2e-5), progress)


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
