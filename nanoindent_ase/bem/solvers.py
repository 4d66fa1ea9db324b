"""Solvers for the discrete non-linear boundary integral equation

    mu v^-(M) + (K v^+)(M) = rhs(M),        v^+ = max(v, 0),  v^- = min(v, 0),

(eq. 2 and its dimensionless form eq. 15, with mu = 1). ``v^+`` is the contact pressure
and ``-mu v^-`` the gap after deformation.

The paper's generalized Newton method is the semismooth Newton method for this piecewise
linear equation. Its Jacobian at ``v`` is the identity (times mu) on the cells out of
contact and ``K`` on the columns of the cells in contact, so one Newton step solves

    K_AA p_A = rhs_A                 on the active set A = {v > 0},
    v_I = (rhs_I - K_IA p_A) / mu    on the rest,

which is the primal-dual active-set iteration: it ends in finitely many steps when the
active set stops changing. The inner linear solve is direct (dense LU) or Krylov: by
default a right-preconditioned GMRES that also returns the whole field ``K p`` (what the
next Newton step needs), for the symmetric operator without TD as for the non-symmetric
one with it; scipy's CG and BiCGStab can be chosen instead.
"""

from __future__ import annotations

import time

import numpy as np

from .krylov import restricted_solve
from .report import ConvergenceError, NewtonReport

__all__ = ["ConvergenceError", "NewtonReport", "solve_contact", "solve_contact_parts",
           "residual_and_field"]


#: Inner tolerance while the active set is still changing (see solve_contact).
_LOOSE_RTOL = 1e-4
#: Up to this many cells, K max(v, 0) is corrected column by column rather than
#: recomputed (a column costs about 1/20 of an FFT application at 128^2 and 192^2).
_SPARSE_CORRECTION = 16
#: The share of the Newton tolerance a tight inner solve holds the residual's largest
#: entry to (a margin for the round-off between its estimate and the Newton residual).
_MAX_NORM_SHARE = 0.9
#: ... but never below round-off (relative to max |rhs|): a tol below it is the Newton
#: test's to miss, not the inner solve's to chase.
_ROUND_OFF = 1e3 * np.finfo(float).eps
#: An active set that changed in at most this fraction of its cells counts as settled:
#: the next inner solve is the tight one (a few changes at the edge seldom repeat).
_SETTLED_FRACTION = 0.01


class _OneAdapter:
    """An operator with only ``apply`` (and maybe ``apply_columns``) seen through the
    parts interface of :class:`~.operators.FFTOperator`: one part, ``K u`` itself."""

    parts_reusable = False

    def __init__(self, operator):
        self._operator = operator
        self.symmetric = operator.symmetric
        self.grid = operator.grid
        if hasattr(operator, "apply_columns"):
            self.parts_columns = lambda index, values: (operator.apply_columns(index, values),)
        if hasattr(operator, "approximate_inverse"):
            self.approximate_inverse = operator.approximate_inverse
        if hasattr(operator, "matrix"):
            self.matrix = operator.matrix

    def apply(self, u):
        return self._operator.apply(u)

    def parts(self, u):
        return (self._operator.apply(u),)

    @staticmethod
    def combine(parts):
        return parts[0].copy()


def _with_parts(operator):
    return operator if hasattr(operator, "parts") else _OneAdapter(operator)


def residual_and_field(operator, v, rhs, mu):
    """``mu v^- + K v^+ - rhs`` and the field ``K v^+`` (the next inner solve starts there)."""
    field = operator.apply(np.maximum(v, 0.0))
    return mu * np.minimum(v, 0.0) + field - rhs, field


def _residual_and_parts(operator, v, rhs, mu):
    """:func:`residual_and_field` with the field in parts."""
    parts = operator.parts(np.maximum(v, 0.0))
    return mu * np.minimum(v, 0.0) + operator.combine(parts) - rhs, parts


def solve_contact(
    operator,
    rhs: np.ndarray,
    *,
    mu: float = 1.0,
    initial: np.ndarray | None = None,
    inner: str = "auto",
    tol: float = 1e-6,
    inner_rtol: float = 1e-8,
    max_iterations: int = 60,
    damping: bool = True,
    raise_on_failure: bool = True,
    warm_start: bool = False,
) -> tuple[np.ndarray, NewtonReport]:
    """Semismooth (generalized) Newton method for ``mu v^- + K v^+ = rhs``.

    Returns ``(v, report)``; :func:`solve_contact_parts` takes and returns the field
    ``K max(v, 0)`` in parts too (what a load curve carries from depth to depth).

    Parameters
    ----------
    operator : FFTOperator or DenseOperator
        The discrete ``K``; anything with ``apply(u)``, ``symmetric`` and ``grid``.
    rhs : ndarray, shape (cells, cells)
        Right-hand side, ``1 - f0`` in eq. 15.
    mu : float
        The positive parameter of eq. 2 (1 in the dimensionless eq. 15).
    initial : ndarray, optional
        Starting ``v`` (e.g. the solution at a neighbouring depth). Defaults to ``rhs``,
        whose active set is the undeformed overlap of tip and surface.
    inner : {"auto", "direct", "cg", "gmres", "bicgstab"}
        Linear solver on the active set; "auto" is the library's GMRES (``"gmres"``),
        which returns ``K p`` with ``p``; "cg" (symmetric ``K`` only) and "bicgstab" are
        scipy's.
    tol : float
        Convergence when the active set repeats and the relative residual (max-norm over
        ``max |rhs|``) is below ``tol``. Set it above ``inner_rtol`` (a 2-norm tolerance);
        where the max-norm still misses ``tol``, the inner tolerance is tightened (see
        below). The defaults give P0 to about 1e-10.
    inner_rtol : float
        Relative tolerance of the final inner solve; earlier Newton iterations, while the
        active set moves, use a looser one. Should the tight solve on a settled active
        set leave the residual above ``tol``, the next one is ten times tighter.
    damping : bool
        Backtrack along the Newton direction (on the residual's max-norm) when the full
        step would return to an active set already visited; this breaks the rare
        active-set cycles of the undamped method.
    raise_on_failure : bool
        Raise :class:`ConvergenceError` (default) instead of returning an unconverged ``v``.
    warm_start : bool
        ``initial`` is the solution of a nearby problem (continuation along a load curve),
        whose active set is expected to hold: the first inner solve is already the tight
        one, so an unchanged active set converges in one iteration.

    Returns
    -------
    v : ndarray
        The solution; ``max(v, 0)`` is the pressure.
    report : NewtonReport
    """
    v, report, _ = solve_contact_parts(
        operator, rhs, mu=mu, initial=initial, inner=inner, tol=tol, inner_rtol=inner_rtol,
        max_iterations=max_iterations, damping=damping, raise_on_failure=raise_on_failure,
        warm_start=warm_start)
    return v, report


def solve_contact_parts(
    operator,
    rhs: np.ndarray,
    *,
    mu: float = 1.0,
    initial: np.ndarray | None = None,
    initial_parts: tuple | None = None,
    inner: str = "auto",
    tol: float = 1e-6,
    inner_rtol: float = 1e-8,
    max_iterations: int = 60,
    damping: bool = True,
    raise_on_failure: bool = True,
    warm_start: bool = False,
) -> tuple[np.ndarray, NewtonReport, tuple]:
    """:func:`solve_contact` that also returns the parts of ``K max(v, 0)``.

    Parameters are those of :func:`solve_contact`, and

    initial_parts : tuple of ndarray, optional
        The parts (:meth:`~.operators.FFTOperator.parts`) of ``K max(initial, 0)``, if
        known: the first inner solve starts from them instead of applying ``K``.

    Returns
    -------
    v : ndarray
    report : NewtonReport
    parts : tuple of ndarray
        The parts of ``K max(v, 0)`` (its normal and tangential convolutions for the FFT
        operator: valid for another coupling on the same grid).
    """
    operator = _with_parts(operator)
    if mu <= 0:
        raise ValueError(f"mu must be positive, got {mu}")
    start = time.perf_counter()
    # C order: the active-set bookkeeping writes through flat views (ravel).
    rhs = np.ascontiguousarray(rhs, dtype=float)
    scale = max(float(np.max(np.abs(rhs))), np.finfo(float).tiny)
    v = rhs.copy() if initial is None else np.array(initial, dtype=float, order="C")
    active = v > 0
    changes, residuals = [], []
    krylov_total = 0
    residual = np.inf
    converged = False
    message = ""
    settled = warm_start and initial is not None  # the active set (nearly) repeated
    if initial_parts is not None and initial is None:
        raise ValueError("initial_parts needs the initial v they belong to")
    # The parts of K max(v, 0) when known: the next inner solve starts from max(v, 0).
    parts = None if initial_parts is None else tuple(initial_parts)
    visited: set = set()  # active sets seen, packed: a repeat is a cycle
    for _ in range(max_iterations):
        # Inexact Newton: while the active set still moves, a loose inner solve decides it
        # as well as a tight one; the tight solve is kept for an active set that has
        # (nearly) settled, so that the last iteration is usually also the tight one.
        tight = settled
        rtol = inner_rtol if tight else max(inner_rtol, _LOOSE_RTOL)
        # The tight solve also holds the residual's largest entry under the Newton test
        # (on a repeated active set it is that test's residual): otherwise a 2-norm that
        # met inner_rtol with one entry above tol cost another Newton iteration.
        p, displacement_parts, krylov = restricted_solve(
            operator, active, rhs, np.maximum(v, 0.0), inner, rtol, guess_parts=parts,
            max_residual=max(_MAX_NORM_SHARE * tol, _ROUND_OFF) * scale if tight else None)
        krylov_total += krylov
        pressure = np.zeros_like(rhs)
        pressure[active] = p  # C order, as the solve's flat index of the active set
        if displacement_parts is None:
            displacement_parts = operator.parts(pressure)
        displacement = operator.combine(displacement_parts)
        gap = rhs - displacement
        if mu != 1.0:
            gap /= mu
        v_new = np.where(active, pressure, gap)
        # The residual needs K max(v_new, 0): K p corrected on the cells where the two
        # differ (negative pressures, gaps that closed), few once the active set settles.
        positive_part = np.maximum(v_new, 0.0)
        correction = positive_part - pressure
        changed_cells = np.flatnonzero(correction.ravel())
        if changed_cells.size == 0:
            parts, field = displacement_parts, displacement
        elif changed_cells.size <= _SPARSE_CORRECTION and hasattr(operator, "parts_columns"):
            columns = operator.parts_columns(changed_cells, correction.ravel()[changed_cells])
            parts = tuple(d + c for d, c in zip(displacement_parts, columns))
            field = operator.combine(parts)
        else:
            parts = operator.parts(positive_part)
            field = operator.combine(parts)
        full = np.minimum(v_new, 0.0)  # mu v^- + K v^+ - rhs, in place
        if mu != 1.0:
            full *= mu
        full += field
        full -= rhs
        new_residual = float(np.abs(full, out=full).max()) / scale
        # The semismooth Newton method is not a descent method for the residual: a full
        # step may raise it while cells cross the contact edge, and backtracking on every
        # rise stalled a 384^2 paraboloid in steps of 1e-3. Backtrack only when the full
        # step would return to an active set already visited: a cycle, which damping
        # breaks.
        visited.add(np.packbits(active).tobytes())
        proposed = v_new > 0
        changed = int(np.count_nonzero(proposed != active))
        if damping and changed and np.packbits(proposed).tobytes() in visited:
            # Shorter steps leave the cycle; take the first that lowers the residual's
            # max-norm, else the best of them.
            best: tuple[np.ndarray, float, tuple] | None = None
            step = 1.0
            while step > 1e-3:
                step *= 0.5
                trial = v + step * (v_new - v)
                trial_full, trial_parts = _residual_and_parts(operator, trial, rhs, mu)
                trial_residual = np.max(np.abs(trial_full)) / scale
                if best is None or trial_residual < best[1]:
                    best = (trial, trial_residual, trial_parts)
                if trial_residual < residual:
                    break
            assert best is not None  # the loop runs at least once
            v_new, new_residual, parts = best
            proposed = v_new > 0
            changed = int(np.count_nonzero(proposed != active))
        new_active = proposed
        changes.append(changed)
        residuals.append(float(new_residual))
        v, residual, active = v_new, new_residual, new_active
        if changed == 0 and residual < tol:
            converged = True
            break
        if changed == 0 and tight:
            # The inner tolerance bounds a 2-norm; the Newton test is a max-norm. A settled
            # active set whose tight solve missed tol gets a tighter one, so the iteration
            # always progresses.
            inner_rtol = max(0.1 * inner_rtol, 1e-14)
        settled = changed <= max(2, _SETTLED_FRACTION * np.count_nonzero(active))
    else:
        message = (
            f"no convergence in {max_iterations} Newton iterations: last residual "
            f"{residual:.3g}, active-set changes {changes[-5:]}"
        )
    report = NewtonReport(
        converged=converged,
        iterations=len(changes),
        krylov_iterations=krylov_total,
        residual=float(residual),
        active_changes=tuple(changes),
        residual_history=tuple(residuals),
        seconds=time.perf_counter() - start,
        inner=inner,
        message=message,
    )
    if not converged and raise_on_failure:
        raise ConvergenceError(message, report)
    assert parts is not None  # every iteration sets them
    return v, report, parts
