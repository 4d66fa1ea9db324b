"""Reference solvers, kept for the benchmarks and the tests, not used by the library.

- :func:`solve_coarse_to_fine`: a grid sequence on one domain (the library refines on a
  domain fitted to the contact instead, see :mod:`nanoindent_ase.model`);
- :func:`fixed_point_contact`: freeze the TD term, solve the normal problem, repeat (it
  diverges for strong coupling, ``benchmarks/stability.py``);
- :func:`polonsky_keer`: the constrained CG of Polonsky and Keer for the symmetric normal
  problem, which has no energy to descend with TD.

Nothing in the package imports this module; ``nanoindent_ase.bem`` exposes the names
lazily for compatibility.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import replace

import numpy as np

from .grid import Grid, transfer
from .report import ConvergenceError, NewtonReport
from .solvers import residual_and_field, solve_contact

__all__ = ["solve_coarse_to_fine", "fixed_point_contact", "polonsky_keer"]


def _residual(operator, v, rhs, mu):
    return residual_and_field(operator, v, rhs, mu)[0]


def solve_coarse_to_fine(grid, build, *, levels: int = 2, min_cells: int = 16, **options):
    """Solve on successively finer grids, each starting from the coarser solution.

    ``build(grid) -> (operator, rhs)`` discretises the problem on a grid; the coarse
    solutions fix most of the active set, so the finest grid needs one or two Newton
    iterations. Returns ``(v, report)`` of the finest grid, with the iterations of all
    levels summed in ``report.krylov_iterations``.
    """
    sizes = [grid.cells]
    while len(sizes) <= levels and sizes[-1] // 2 >= min_cells:
        sizes.append(sizes[-1] // 2)
    v: np.ndarray | None = None
    previous: Grid | None = None
    krylov = 0
    start = time.perf_counter()
    for cells in reversed(sizes):
        level = Grid(cells, grid.half_width)
        operator, rhs = build(level)
        initial = None if v is None or previous is None else transfer(v, previous, level)
        v, report = solve_contact(operator, rhs, initial=initial, **options)
        krylov += report.krylov_iterations
        previous = level
    return v, replace(report, krylov_iterations=krylov, seconds=time.perf_counter() - start)


def fixed_point_contact(
    normal_operator,
    full_operator,
    rhs: np.ndarray,
    *,
    tol: float = 1e-6,
    max_iterations: int = 200,
    raise_on_failure: bool = True,
) -> tuple[np.ndarray, NewtonReport]:
    """Freeze the tangential displacement, solve the normal problem, repeat.

    Each outer step moves the TD term to the right-hand side and solves the symmetric
    normal contact problem. This is the obvious alternative to the coupled Newton method;
    it is kept to show where it fails (it diverges when the TD coupling is strong, e.g.
    for negative Poisson ratios or large h/d), see ``benchmarks/stability.py``.
    """
    start = time.perf_counter()
    rhs = np.asarray(rhs, dtype=float)
    scale = max(float(np.max(np.abs(rhs))), np.finfo(float).tiny)
    v, _ = solve_contact(normal_operator, rhs)
    history, changes = [], []
    converged = False
    residual = np.inf
    for _ in range(max_iterations):
        pressure = np.maximum(v, 0.0)
        # TD part of K applied to the frozen pressure: (K_full - K_normal) p.
        td_term = full_operator.apply(pressure) - normal_operator.apply(pressure)
        v_new, _ = solve_contact(normal_operator, rhs - td_term, initial=v)
        residual = float(np.max(np.abs(_residual(full_operator, v_new, rhs, 1.0)))) / scale
        changes.append(int(np.count_nonzero((v_new > 0) != (v > 0))))
        history.append(residual)
        v = v_new
        if not np.isfinite(residual) or residual > 1e6:
            break
        if residual < tol:
            converged = True
            break
    report = NewtonReport(
        converged=converged, iterations=len(history), krylov_iterations=0,
        residual=residual, active_changes=tuple(changes), residual_history=tuple(history),
        seconds=time.perf_counter() - start, inner="fixed-point",
        message="" if converged else f"fixed-point iteration stalled at residual {residual:.3g}",
    )
    if not converged and raise_on_failure:
        raise ConvergenceError(report.message, report)
    if not converged:
        warnings.warn(report.message, RuntimeWarning, stacklevel=2)
    return v, report


def polonsky_keer(
    operator,
    rhs: np.ndarray,
    *,
    tol: float = 1e-8,
    max_iterations: int = 2000,
    allow_nonsymmetric: bool = False,
    raise_on_failure: bool = True,
) -> tuple[np.ndarray, NewtonReport]:
    """Constrained conjugate gradient of Polonsky and Keer (Wear 231, 1999), displacement
    controlled: the classical solver of the normal contact problem.

    It minimises a quadratic energy, which exists only for a symmetric ``K``: with TD the
    operator is not symmetric and the method has no energy to descend. It is refused
    there unless ``allow_nonsymmetric=True`` (kept for ``benchmarks/stability.py``, which
    shows how it fails). Returns ``v`` in the convention of :func:`solve_contact`
    (``max(v, 0)`` the pressure, ``min(v, 0)`` minus the gap).
    """
    if not operator.symmetric and not allow_nonsymmetric:
        raise ValueError(
            "Polonsky-Keer CG needs a symmetric operator (no TD); with tangential "
            "displacements use the semismooth Newton method (solve_contact)"
        )
    start = time.perf_counter()
    rhs = np.asarray(rhs, dtype=float)
    scale = max(float(np.max(np.abs(rhs))), np.finfo(float).tiny)
    pressure = np.where(rhs > 0, 1e-3 * scale, 0.0)
    direction = np.zeros_like(rhs)
    previous_norm = 1.0
    restart = True
    history, changes = [], []
    converged = False
    residual = np.inf
    for _ in range(max_iterations):
        gap = operator.apply(pressure) - rhs  # >= 0 off contact, 0 in contact
        contact = pressure > 0
        norm = float(np.sum(gap[contact] ** 2))
        beta = 0.0 if restart else norm / previous_norm
        direction = np.where(contact, gap + beta * direction, 0.0)
        previous_norm = norm
        response = operator.apply(direction)
        denominator = float(np.sum(response[contact] * direction[contact]))
        if denominator == 0.0 or not np.isfinite(denominator):
            break
        step = float(np.sum(gap[contact] * direction[contact])) / denominator
        new_pressure = np.maximum(pressure - step * direction, 0.0)
        # Cells that penetrate without pressure enter the contact (and reset CG).
        entering = (new_pressure == 0) & (gap < 0)
        restart = bool(np.any(entering))
        new_pressure = np.where(entering, new_pressure - step * gap, new_pressure)
        changes.append(int(np.count_nonzero((new_pressure > 0) != contact)))
        pressure = new_pressure
        v = np.where(pressure > 0, pressure, -(operator.apply(pressure) - rhs))
        residual = float(np.max(np.abs(_residual(operator, v, rhs, 1.0)))) / scale
        history.append(residual)
        if not np.isfinite(residual) or residual > 1e8:
            break
        if residual < tol:
            converged = True
            break
    v = np.where(pressure > 0, pressure, -(operator.apply(pressure) - rhs))
    report = NewtonReport(
        converged=converged, iterations=len(history), krylov_iterations=0, residual=residual,
        active_changes=tuple(changes), residual_history=tuple(history),
        seconds=time.perf_counter() - start, inner="polonsky-keer",
        message="" if converged else f"Polonsky-Keer CG stalled at residual {residual:.3g}",
    )
    if not converged and raise_on_failure:
        raise ConvergenceError(report.message, report)
    return v, report
