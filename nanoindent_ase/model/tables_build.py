"""Building the shipped tables of :mod:`.tables_grid` from converged BEM, and measuring
their errors against fresh BEM solves between the nodes.

What each build does (``nanoindent build-table NAME``):

- solve :func:`~nanoindent_ase.model.solve` with ``grid="auto"`` to ``tol`` at every node
  (a node whose refinement cannot meet ``tol`` takes the largest grid on its fitted
  domain if that is within 2x ``tol``, else is retried at 2x and 4x the tolerance; its
  own estimate is what counts);
- solve again at check points between the nodes (cell centres of the node grid in a
  checkerboard for the 2-D tables, every midpoint for the 1-D ones) to ``check_tol``;
- store ``P0`` error = largest relative deviation table - check + largest error estimate
  of the checks (so it bounds the table's distance to the true P0, not to the checks);
  the contact-area error as the largest relative deviation plus the largest counting
  uncertainty of a check's area (half its edge cells: areas are counted in cells); and
  for depth tables the derivative error from central differences over
  ``+-DERIVATIVE_STEP`` in ``ln(h/d)`` of BEM solves on one fixed grid against the same
  differences of the table, relative to ``P0``, plus what the pair's own errors can do to
  its difference (``check_error / DERIVATIVE_STEP``).
"""

from __future__ import annotations

import math
import os
import time
import warnings
from dataclasses import dataclass

import numpy as np

from ..tips import BluntedBerkovich, Cone, Pyramid, Sphere, Tip
from .tables_coupling import CouplingTable
from .tables_depth import DepthTable
from .tables_grid import TableErrors, poisson_of_eps

__all__ = ["DepthSpec", "CouplingSpec", "DEPTH_SPECS", "COUPLING_SPECS", "build_depth_table",
           "build_coupling_table", "DERIVATIVE_STEP", "converged_solve"]

#: Half-step in ln(h/d) of the central differences that check the derivative.
DERIVATIVE_STEP = 0.2
#: cot of the angle the self-similar nodes are solved with (any angle gives the same
#: problem at the same k = eps cot; cot = 2 keeps eps = k/2 <= 0.5, i.e. nu >= 0).
_SOLVE_COT = 2.0


@dataclass(frozen=True)
class DepthSpec:
    """Defaults of a depth table: the tip, its ``h/d`` range, node counts, ``eps`` range."""

    tip: Tip
    h_range: tuple[float, float]
    nodes: tuple[int, int]
    growth: float
    eps_max: float = 2.0 / 3.0  # nu = -0.5
    tol: float = 5e-5
    #: ``h/d`` band with ``density`` times as many nodes per unit of ``ln(h/d)``.
    dense: tuple[float, float] | None = None
    density: float = 1.0

    def log_nodes(self, n: int, h_range: tuple[float, float]) -> np.ndarray:
        """``n`` nodes in ``ln(h/d)``: uniform, ``density`` times closer in ``dense``."""
        lo, hi = math.log(h_range[0]), math.log(h_range[1])
        if self.dense is None or self.density == 1.0:
            return np.linspace(lo, hi, n)
        a = min(max(math.log(self.dense[0]), lo), hi)
        b = min(max(math.log(self.dense[1]), lo), hi)
        # cumulative node density at lo, a, b, hi (piecewise linear): invert it
        corners = np.array([lo, a, b, hi])
        weight = np.array([0.0, a - lo, (a - lo) + self.density * (b - a),
                           (a - lo) + self.density * (b - a) + (hi - b)])
        nodes = np.interp(np.linspace(0.0, weight[-1], n), weight, corners)
        nodes[0], nodes[-1] = lo, hi
        return nodes


@dataclass(frozen=True)
class CouplingSpec:
    """Defaults of a self-similar family's table: ``k = eps cot(angle)`` in [0, k_max]."""

    faces: int  # 0 for the cone
    k_max: float
    nodes: int
    tol: float

    def tip(self) -> Tip:
        angle = math.degrees(math.atan(1.0 / _SOLVE_COT))
        return Cone(angle) if self.faces == 0 else Pyramid(self.faces, angle)


DEPTH_SPECS = {
    # P0's curvature in ln(h/d) turns where the contact reaches the faces (h/d ~ 0.5-3)
    # and keeps changing on the way to the pyramid (an 18-node uniform build erred by
    # 6.8e-4 at the faces; 31 nodes, three times denser in 0.3-5 only, by 6.7e-5 between
    # the sparse nodes beyond): 2.5 times denser from 0.3 to the end, nodes and checks
    # solved to 4e-5 (about the floor of the 384-cell grid at h/d = 10-50)
    "berkovich-exact": DepthSpec(BluntedBerkovich(shape="exact"), (0.01, 50.0), (55, 5), 0.5,
                                 dense=(0.3, 50.0), density=2.5, tol=4e-5),
    # h/R = 0.36 is where Sphere warns (a/R ~ 0.6); at nu = -0.5 the refinement there
    # does not converge (the TD contact nears the equator), so the table stops at 0.25
    "sphere": DepthSpec(Sphere(), (0.01, 0.25), (10, 7), 0.0),
}
COUPLING_SPECS = {
    # cone:70.3 needs k <= 0.24 at nu = -0.5; k_max = 1 covers half-angles >= 33.7 deg there
    "cone": CouplingSpec(0, 1.0, 21, tol=2e-5),
    # cube corner (35.26 deg) needs k <= 0.943 at nu = -0.5, ideal Berkovich 0.31
    # (the 384-cell grid reaches 4-5e-5 at k = 0.5-1, so tol = 5e-5 with the largest grid
    # as the fallback; 15 nodes erred by 5e-5 between them)
    "pyramid3": CouplingSpec(3, 1.0, 29, tol=5e-5),
    # Vickers (68 deg) needs k <= 0.27 at nu = -0.5 (0.30 at nu -> -1)
    "pyramid4": CouplingSpec(4, 0.5, 11, tol=5e-5),
}


def _cpu() -> float:
    """CPU seconds of this process and of its finished worker processes."""
    times = os.times()
    return time.process_time() + times.children_user + times.children_system


def _area_uncertainty(contact: np.ndarray, half_width: float) -> float:
    """Relative uncertainty of a cell-counted contact area: half the cells on its edge
    (cells in contact with a 4-neighbour out of it), over the area."""
    inside = np.pad(contact, 1)
    edge = contact & ~(inside[:-2, 1:-1] & inside[2:, 1:-1] & inside[1:-1, :-2]
                       & inside[1:-1, 2:])
    count = int(np.count_nonzero(contact))
    return 0.5 * int(np.count_nonzero(edge)) / count if count else math.inf


def converged_solve(tip, h_over_d, poisson, tol, grid="auto"):
    """``(P0, area, error_estimate, grid, area_uncertainty)`` of one converged solve
    (see the module doc).

    Where ``grid="auto"`` cannot meet ``tol`` (near the floor of the largest grid), the
    largest grid on the fitted domain is taken if its estimate is within 2x ``tol``
    (a loosened refinement would stop on a coarser grid, with a larger error), else the
    refinement to 2x and 4x ``tol``."""
    from ..bem import ConvergenceError, Grid
    from . import solve
    from .refinement import AUTO_GRID_SEQUENCE

    attempts = [(grid, tol, False)]
    if grid == "auto":
        attempts += [(AUTO_GRID_SEQUENCE[-1], tol, True), ("auto", 2.0 * tol, False),
                     ("auto", 4.0 * tol, False)]
    last: Exception | None = None
    for where, target, fallback in attempts:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # validity warnings: the range is chosen
                s = solve(tip, float(h_over_d), float(poisson), tangential=True,
                          tol=target, grid=where)
        except ConvergenceError as error:
            if grid != "auto":
                raise
            last = error
            continue
        if fallback and not s.error_estimate <= 2.0 * tol:
            continue
        return (s.P0, s.contact_area, s.error_estimate, Grid(s.cells, s.half_width),
                _area_uncertainty(s.contact, s.half_width))
    assert last is not None
    raise last


def _progress(jobs, desc, progress):
    if not progress:
        return jobs
    from tqdm.auto import tqdm

    return tqdm(jobs, desc=desc, unit="solve")


def _solve_all(tip, points, tol, *, workers: int = 1, progress=False, desc="",
               grids=None) -> list:
    """:func:`converged_solve` at every ``(h_over_d, poisson)`` of ``points``, in order; with
    ``workers > 1`` in that many processes (the solves are independent)."""
    grids = grids if grids is not None else ["auto"] * len(points)
    if workers <= 1:
        return [converged_solve(tip, h, nu, tol, grid)
                for (h, nu), grid in _progress(list(zip(points, grids)), desc, progress)]
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(workers) as pool:
        futures = [pool.submit(converged_solve, tip, h, nu, tol, grid)
                   for (h, nu), grid in zip(points, grids)]
        return [future.result() for future in _progress(futures, desc, progress)]


def build_depth_table(name: str, *, nodes: tuple[int, int] | None = None,
                      tol: float | None = None, check_tol: float | None = None,
                      h_range: tuple[float, float] | None = None,
                      derivative_checks: int = 6, progress: bool = False,
                      workers: int = 1) -> DepthTable:
    """Build a :class:`DepthTable` (``"berkovich-exact"`` or ``"sphere"``) by BEM.

    Parameters
    ----------
    name : str
        Key of :data:`DEPTH_SPECS`.
    nodes : (int, int), optional
        Nodes in ``ln(h/d)`` (log-spaced) and in ``eps`` (uniform from 0).
    tol, check_tol : float, optional
        BEM tolerance of the nodes and of the check points (default: the spec's, and
        ``check_tol = tol``).
    h_range : (float, float), optional
        ``h/d`` range (default: the spec's).
    derivative_checks : int
        Check points (of the checkerboard) that also check the derivative.
    progress : bool
        Show a tqdm bar.
    workers : int
        Processes for the solves (1: in this process).
    """
    if name not in DEPTH_SPECS:
        raise ValueError(f"no depth table {name!r}; have {sorted(DEPTH_SPECS)}")
    spec = DEPTH_SPECS[name]
    n_h, n_eps = nodes or spec.nodes
    if min(n_h, n_eps) < 4:
        raise ValueError(f"a depth table needs >= 4 nodes per axis, got {(n_h, n_eps)}")
    tol = float(tol or spec.tol)
    check_tol = float(check_tol or tol)
    lo, hi = h_range or spec.h_range
    if not (0 < lo < hi):
        raise ValueError(f"h_range must be 0 < lo < hi, got {(lo, hi)}")
    start = _cpu()
    log_h = spec.log_nodes(n_h, (lo, hi))
    eps = np.linspace(0.0, spec.eps_max, n_eps)
    nu = poisson_of_eps(eps)
    P0 = np.empty((n_h, n_eps))
    area = np.empty_like(P0)
    jobs = [(i, j) for i in range(n_h) for j in range(n_eps)]
    solved = _solve_all(spec.tip, [(math.exp(log_h[i]), nu[j]) for i, j in jobs], tol,
                        workers=workers, progress=progress, desc=f"{name} nodes")
    for (i, j), (value, a, *_) in zip(jobs, solved):
        P0[i, j], area[i, j] = value, a
    node_error = max(result[2] for result in solved)
    placeholder = TableErrors(math.nan, math.nan, math.nan, math.nan, node_error, 0, tol,
                              check_tol)
    table = DepthTable(name, spec.tip.label(), log_h, eps, P0, area, spec.growth,
                       placeholder)

    # Check points: cell centres of the node grid, every other one (a checkerboard).
    centres = [(0.5 * (log_h[i] + log_h[i + 1]), 0.5 * (eps[j] + eps[j + 1]))
               for i in range(n_h - 1) for j in range(n_eps - 1) if (i + j) % 2 == 0]
    points = [(math.exp(lh), float(poisson_of_eps(e))) for lh, e in centres]
    checked = _solve_all(spec.tip, points, check_tol, workers=workers, progress=progress,
                         desc=f"{name} checks")
    deviation = area_deviation = check_error = area_uncertainty = 0.0
    for (h, p), (value, a, err, _, a_err) in zip(points, checked):
        deviation = max(deviation, abs(float(table(h, p)) - value) / value)
        area_deviation = max(area_deviation, abs(float(table.contact_area(h, p)) - a) / a)
        check_error = max(check_error, err)
        area_uncertainty = max(area_uncertainty, a_err)
    # The derivative at every stride-th check point, on that check's grid.
    stride = max(1, len(centres) // max(derivative_checks, 1))
    chosen = list(range(0, len(points), stride))[:derivative_checks]
    pairs, grids = [], []
    for index in chosen:
        h, p = points[index]
        down, up = _derivative_stencil(table, h)
        pairs += [(down, p), (up, p)]
        grids += [checked[index][3]] * 2
    solved_pairs = _solve_all(spec.tip, pairs, check_tol, workers=workers, progress=progress,
                              desc=f"{name} derivative", grids=grids)
    derivative_error = 0.0
    for n, index in enumerate(chosen):
        h, p = points[index]
        bem = (solved_pairs[2 * n][0], solved_pairs[2 * n + 1][0])
        derivative_error = max(derivative_error,
                               _derivative_deviation(table, h, p, pairs[2 * n][0],
                                                     pairs[2 * n + 1][0], bem))
    # The BEM pair's own errors (up to check_error each) move its difference by up to
    # 2 check_error over a step of 2 DERIVATIVE_STEP in ln(h/d).
    derivative_error += check_error / DERIVATIVE_STEP
    errors = TableErrors(deviation + check_error, derivative_error,
                         area_deviation + area_uncertainty, deviation, node_error,
                         len(centres), tol, check_tol)
    return DepthTable(name, spec.tip.label(), log_h, eps, P0, area, spec.growth, errors,
                      _cpu() - start)


def _derivative_stencil(table: DepthTable, h: float) -> tuple[float, float]:
    lo, hi = table.h_over_d_range
    return max(h * math.exp(-DERIVATIVE_STEP), lo), min(h * math.exp(DERIVATIVE_STEP), hi)


def _derivative_deviation(table: DepthTable, h, poisson, down, up, bem) -> float:
    """``|D_table - D_bem| / P0`` with ``D`` the central difference of P0 between
    ``down`` and ``up`` over their step in ``ln(h/d)``, i.e. an estimate of
    ``(h/d) dP0/d(h/d)``; the BEM pair ``bem`` is solved on one grid so that its
    discretisation errors largely cancel."""
    step = math.log(up / down)
    tab = [float(table(x, poisson)) for x in (down, up)]
    return abs((tab[1] - tab[0]) - (bem[1] - bem[0])) / step / float(table(h, poisson))


def build_coupling_table(name: str, *, nodes: int | None = None, tol: float | None = None,
                         check_tol: float | None = None, k_max: float | None = None,
                         progress: bool = False, workers: int = 1) -> CouplingTable:
    """Build a :class:`CouplingTable` (``"cone"``, ``"pyramid3"``, ``"pyramid4"``) by BEM.

    Nodes are uniform in ``k = eps cot(angle)`` on ``[0, k_max]``; the check points are
    all midpoints. Solved on a tip with ``cot(angle) = 2`` at ``nu`` with
    ``eps(nu) = k/2``: any angle with the same ``k`` is the same problem.
    """
    if name not in COUPLING_SPECS:
        raise ValueError(f"no self-similar table {name!r}; have {sorted(COUPLING_SPECS)}")
    spec = COUPLING_SPECS[name]
    n = int(nodes or spec.nodes)
    if n < 4:
        raise ValueError(f"a self-similar table needs >= 4 nodes, got {n}")
    tol = float(tol or spec.tol)
    check_tol = float(check_tol or tol)
    k_max = float(k_max or spec.k_max)
    if not (0 < k_max <= 1.4):
        raise ValueError(f"k_max must be in (0, 1.4], got {k_max}")
    tip = spec.tip()
    start = _cpu()
    k = np.linspace(0.0, k_max, n)
    P0 = np.empty(n)
    area = np.empty(n)
    solved = _solve_all(tip, [(1.0, float(poisson_of_eps(x / _SOLVE_COT))) for x in k], tol,
                        workers=workers, progress=progress, desc=f"{name} nodes")
    for i, (value, a, *_) in enumerate(solved):
        P0[i], area[i] = value, a
    node_error = max(result[2] for result in solved)
    placeholder = TableErrors(math.nan, 0.0, math.nan, math.nan, node_error, 0, tol, check_tol)
    table = CouplingTable(name, k, P0, area, placeholder).bind(_SOLVE_COT, tip.label())
    mids = 0.5 * (k[1:] + k[:-1])
    points = [(1.0, float(poisson_of_eps(km / _SOLVE_COT))) for km in mids]
    checked = _solve_all(tip, points, check_tol, workers=workers, progress=progress,
                         desc=f"{name} checks")
    deviation = area_deviation = check_error = area_uncertainty = 0.0
    for (_, p), (value, a, err, _, a_err) in zip(points, checked):
        deviation = max(deviation, abs(float(table(1.0, p)) - value) / value)
        area_deviation = max(area_deviation, abs(float(table.contact_area(1.0, p)) - a) / a)
        check_error = max(check_error, err)
        area_uncertainty = max(area_uncertainty, a_err)
    errors = TableErrors(deviation + check_error, 0.0, area_deviation + area_uncertainty,
                         deviation, node_error, len(mids), tol, check_tol)
    return CouplingTable(name, k, P0, area, errors, _cpu() - start)
