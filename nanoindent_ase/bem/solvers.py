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
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse.linalg as spla

from .operators import DenseOperator

__all__ = ["ConvergenceError", "NewtonReport", "solve_contact", "solve_coarse_to_fine",
           "fixed_point_contact", "polonsky_keer"]


class ConvergenceError(RuntimeError):
    """The contact solver did not converge; ``report`` holds its diagnostics."""

    def __init__(self, message: str, report: NewtonReport | None = None):
        super().__init__(message)
        self.report = report


@dataclass(frozen=True)
class NewtonReport:
    """Diagnostics of one non-linear solve.

    Attributes
    ----------
    converged : bool
    iterations : int
        Newton (active-set) iterations.
    krylov_iterations : int
        Inner Krylov iterations summed over the Newton iterations (0 for direct solves).
    residual : float
        Max-norm of ``mu v^- + K v^+ - rhs`` at the returned ``v``, relative to max |rhs|.
    active_changes : tuple of int
        Cells that entered or left contact at each iteration (the convergence history).
    residual_history : tuple of float
    seconds : float
    """

    converged: bool
    iterations: int
    krylov_iterations: int
    residual: float
    active_changes: tuple
    residual_history: tuple
    seconds: float
    inner: str
    message: str = ""


#: Inner tolerance while the active set is still changing (see solve_contact).
_LOOSE_RTOL = 1e-4
#: Up to this many cells, K max(v, 0) is corrected column by column rather than
#: recomputed (a column costs about 1/20 of an FFT application at 128^2 and 192^2).
_SPARSE_CORRECTION = 16
#: An active set that changed in at most this fraction of its cells counts as settled:
#: the next inner solve is the tight one (a few changes at the edge seldom repeat).
_SETTLED_FRACTION = 0.01


def _residual(operator, v, rhs, mu):
    return _residual_and_field(operator, v, rhs, mu)[0]


def _residual_and_field(operator, v, rhs, mu):
    """``mu v^- + K v^+ - rhs`` and the field ``K v^+`` (the next inner solve starts there)."""
    field = operator.apply(np.maximum(v, 0.0))
    return mu * np.minimum(v, 0.0) + field - rhs, field


def _restricted(field_map, index, shape) -> spla.LinearOperator:
    """A map of whole grid fields seen on the cells ``index`` only: extend by zeros,
    apply, restrict."""
    buffer = np.zeros(int(np.prod(shape)))

    def matvec(values):
        buffer[:] = 0.0
        buffer[index] = values
        return field_map(buffer.reshape(shape)).ravel()[index]

    return spla.LinearOperator((index.size, index.size), matvec=matvec, dtype=float)


def _gmres_with_field(apply_full, precondition, index, b, x0, rtol, restart=40, max_restarts=20,
                      x0_field=None):
    """Right-preconditioned restarted GMRES for ``(K p)_A = b`` that also returns ``K p``.

    ``apply_full(z)`` is ``K`` applied to ``z`` (on the cells ``index``, zero elsewhere)
    over the whole grid. The inner solve needs only its restriction to the active cells,
    but the Newton step needs the whole field ``K p`` (the gap off contact): keeping the
    field of every search direction gives it as a combination of fields already computed,
    where scipy's solvers would need one more application of ``K``. Right
    preconditioning makes ``rtol`` a bound on the true residual, ``|b - (K p)_A| <=
    rtol |b|``.

    ``x0_field``, if given, is ``K x0`` over the grid (the Newton iteration has it from its
    residual), which saves the first application.

    Returns ``(p, K p as a grid field, iterations)``; raises ConvergenceError if the
    restarts run out.
    """
    x = np.array(x0, dtype=float)
    field = apply_full(x) if x0_field is None else np.array(x0_field, dtype=float)
    b_norm = float(np.linalg.norm(b)) or 1.0
    target = rtol * b_norm
    iterations = 0
    residual = b - field.ravel()[index]
    beta = float(np.linalg.norm(residual))
    for _ in range(max_restarts):
        if beta <= target:
            return x, field, iterations
        basis = [residual / beta]
        directions, fields = [], []
        hessenberg = np.zeros((restart + 1, restart))
        cosines, sines = np.zeros(restart), np.zeros(restart)
        g = np.zeros(restart + 1)
        g[0] = beta
        for j in range(restart):
            z = precondition(basis[j])
            w_field = apply_full(z)
            w = w_field.ravel()[index]
            directions.append(z)
            fields.append(w_field)
            iterations += 1
            for i, v in enumerate(basis):  # modified Gram-Schmidt
                hessenberg[i, j] = w @ v
                w = w - hessenberg[i, j] * v
            hessenberg[j + 1, j] = float(np.linalg.norm(w))
            for i in range(j):  # earlier Givens rotations on the new column
                a, c = hessenberg[i, j], hessenberg[i + 1, j]
                hessenberg[i, j] = cosines[i] * a + sines[i] * c
                hessenberg[i + 1, j] = -sines[i] * a + cosines[i] * c
            a, c = hessenberg[j, j], hessenberg[j + 1, j]
            radius = float(np.hypot(a, c)) or 1.0
            cosines[j], sines[j] = a / radius, c / radius
            hessenberg[j, j], hessenberg[j + 1, j] = radius, 0.0
            g[j + 1] = -sines[j] * g[j]
            g[j] = cosines[j] * g[j]
            breakdown = abs(c) <= 1e-14 * radius
            if abs(g[j + 1]) <= target or breakdown:
                break
            basis.append(w / c)
        k = len(directions)
        y = scipy.linalg.solve_triangular(hessenberg[:k, :k], g[:k], check_finite=False)
        for coefficient, z, w_field in zip(y, directions, fields):
            x += coefficient * z
            field += coefficient * w_field
        residual = b - field.ravel()[index]
        beta = float(np.linalg.norm(residual))
    if beta <= target:
        return x, field, iterations
    raise ConvergenceError(
        f"inner gmres solve did not reach rtol={rtol:g} on {index.size} contact cells "
        f"(relative residual {beta / b_norm:.3g} after {iterations} iterations)"
    )


def _restricted_solve(operator, active, rhs, guess, inner, rtol, guess_field=None):
    """Solve ``K_AA p = rhs_A``; returns ``(p, K p over the grid or None, krylov_iterations)``.

    ``guess`` must vanish off the active set; ``guess_field`` is ``K guess`` if known.
    """
    index = np.flatnonzero(active.ravel())
    m = index.size
    if m == 0:
        return np.zeros(0), None, 0
    if inner == "direct":
        if not isinstance(operator, DenseOperator):
            raise ValueError("inner='direct' needs a dense operator")
        sub = operator.matrix[np.ix_(index, index)]
        if operator.symmetric:
            try:
                factor = scipy.linalg.cho_factor(sub, check_finite=False)
                p = scipy.linalg.cho_solve(factor, rhs.ravel()[index], check_finite=False)
                return p, None, 0
            except np.linalg.LinAlgError:
                pass  # not positive definite after all: fall back to LU
        return scipy.linalg.solve(sub, rhs.ravel()[index], check_finite=False), None, 0

    b = rhs.ravel()[index]
    x0 = guess.ravel()[index] if guess is not None else np.zeros(m)
    method = "gmres" if inner == "auto" else inner
    if method == "gmres":
        extended = np.zeros(rhs.size)

        def apply_full(values):
            extended[index] = values
            return operator.apply(extended.reshape(rhs.shape))

        if hasattr(operator, "approximate_inverse"):
            def precondition(values):
                extended[index] = values
                return operator.approximate_inverse(extended.reshape(rhs.shape)).ravel()[index]
        else:
            def precondition(values):
                return values
        return _gmres_with_field(apply_full, precondition, index, b, x0, rtol,
                                 x0_field=guess_field)

    linear = _restricted(operator.apply, index, rhs.shape)
    preconditioner = None
    if hasattr(operator, "approximate_inverse"):
        preconditioner = _restricted(operator.approximate_inverse, index, rhs.shape)
    counter = [0]

    def count(_):
        counter[0] += 1

    if method == "cg":
        if not operator.symmetric:
            raise ValueError("CG needs a symmetric operator; with TD use 'gmres' or 'bicgstab'")
        p, info = spla.cg(linear, b, x0=x0, rtol=rtol, atol=0.0, maxiter=20 * m, M=preconditioner,
                          callback=count)
    elif method == "bicgstab":
        p, info = spla.bicgstab(linear, b, x0=x0, rtol=rtol, atol=0.0, maxiter=20 * m,
                                M=preconditioner, callback=count)
    else:
        raise ValueError(f"unknown inner solver {inner!r}; choose direct, cg, gmres or bicgstab")
    if info != 0:
        raise ConvergenceError(
            f"inner {method} solve did not reach rtol={rtol:g} on {m} contact cells (info={info})"
        )
    return p, None, counter[0]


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
        max |rhs|) is below ``tol``. Set it above ``inner_rtol`` (a 2-norm tolerance);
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
    field = None  # K max(v, 0) when known: the next inner solve starts from max(v, 0)
    visited: set = set()  # active sets seen, packed: a repeat is a cycle
    for _ in range(max_iterations):
        # Inexact Newton: while the active set still moves, a loose inner solve decides it
        # as well as a tight one; the tight solve is kept for an active set that has
        # (nearly) settled, so that the last iteration is usually also the tight one.
        tight = settled
        rtol = inner_rtol if tight else max(inner_rtol, _LOOSE_RTOL)
        p, displacement, krylov = _restricted_solve(operator, active, rhs, np.maximum(v, 0.0),
                                                    inner, rtol, guess_field=field)
        krylov_total += krylov
        pressure = np.zeros_like(rhs)
        pressure.ravel()[np.flatnonzero(active.ravel())] = p
        if displacement is None:
            displacement = operator.apply(pressure)
        v_new = np.where(active, pressure, (rhs - displacement) / mu)
        # The residual needs K max(v_new, 0): K p corrected on the cells where the two
        # differ (negative pressures, gaps that closed), few once the active set settles.
        positive_part = np.maximum(v_new, 0.0)
        correction = positive_part - pressure
        changed_cells = np.flatnonzero(correction.ravel())
        if changed_cells.size == 0:
            field = displacement
        elif changed_cells.size <= _SPARSE_CORRECTION and hasattr(operator, "apply_columns"):
            field = displacement + operator.apply_columns(changed_cells,
                                                          correction.ravel()[changed_cells])
        else:
            field = operator.apply(positive_part)
        full = mu * np.minimum(v_new, 0.0) + field - rhs
        new_residual = np.max(np.abs(full)) / scale
        # The semismooth Newton method is not a descent method for the residual: a full
        # step may raise it while cells cross the contact edge, and backtracking on every
        # rise stalled a 384^2 paraboloid in steps of 1e-3. Backtrack only when the full
        # step would return to an active set already visited: a cycle, which damping
        # breaks.
        visited.add(np.packbits(active).tobytes())
        proposed = v_new > 0
        if damping and np.any(proposed != active) \
                and np.packbits(proposed).tobytes() in visited:
            # Shorter steps leave the cycle; take the first that lowers the residual's
            # max-norm, else the best of them.
            best = None
            step = 1.0
            while step > 1e-3:
                step *= 0.5
                trial = v + step * (v_new - v)
                trial_full, trial_field = _residual_and_field(operator, trial, rhs, mu)
                trial_residual = np.max(np.abs(trial_full)) / scale
                if best is None or trial_residual < best[1]:
                    best = (trial, trial_residual, trial_field)
                if trial_residual < residual:
                    break
            v_new, new_residual, field = best
        new_active = v_new > 0
        changed = int(np.count_nonzero(new_active != active))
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
    return v, report


def solve_coarse_to_fine(grid, build, *, levels: int = 2, min_cells: int = 16, **options):
    """Solve on successively finer grids, each starting from the coarser solution.

    ``build(grid) -> (operator, rhs)`` discretises the problem on a grid; the coarse
    solutions fix most of the active set, so the finest grid needs one or two Newton
    iterations. Returns ``(v, report)`` of the finest grid, with the iterations of all
    levels summed in ``report.krylov_iterations``.
    """
    from dataclasses import replace

    from .operators import Grid, transfer

    sizes = [grid.cells]
    while len(sizes) <= levels and sizes[-1] // 2 >= min_cells:
        sizes.append(sizes[-1] // 2)
    v = previous = None
    krylov = 0
    start = time.perf_counter()
    for cells in reversed(sizes):
        level = Grid(cells, grid.half_width)
        operator, rhs = build(level)
        initial = None if v is None else transfer(v, previous, level)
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
