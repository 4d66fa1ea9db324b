"""Linear solves on the active set of a Newton step: ``K_AA p_A = rhs_A``.

The default is a right-preconditioned restarted GMRES that also returns the whole field
``K p`` (what the next Newton step needs) from the fields of its search directions; dense
LU/Cholesky (``inner="direct"``) and scipy's CG and BiCGStab can be chosen instead.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse.linalg as spla
from scipy.linalg.lapack import dtrtrs

from .operators import DenseOperator, FFTOperator
from .report import ConvergenceError

__all__ = ["restricted_solve"]


def _restricted(field_map, index, shape) -> spla.LinearOperator:
    """A map of whole grid fields seen on the cells ``index`` only: extend by zeros,
    apply, restrict."""
    buffer = np.zeros(int(np.prod(shape)))

    def matvec(values):
        buffer[:] = 0.0
        buffer[index] = values
        return field_map(buffer.reshape(shape)).ravel()[index]

    return spla.LinearOperator((index.size, index.size), matvec=matvec, dtype=float)


def _restriction(operator, index):
    """A map from :meth:`parts` of a field to ``K u`` on the cells ``index`` only (the
    coupling gathered once, not a whole-grid combination per Krylov iteration)."""
    coupling = getattr(operator, "coupling", None)
    if coupling is None or not getattr(operator, "parts_reusable", False):
        return lambda parts: parts[0].ravel()[index]
    tx, ty = (c.ravel()[index] for c in coupling)

    def restrict(parts):
        normal, gx, gy = (part.ravel()[index] for part in parts)
        return normal - tx * gx - ty * gy

    return restrict


def _combination(base, coefficients, fields, in_place: bool):
    """``base + sum_j coefficients[j] * fields[j]``, part by part: written into ``base``
    when ``in_place``, else into new arrays (``base`` then is the caller's, kept intact,
    and not copied first). One scratch array per part for the products.

    numpy, not BLAS ``daxpy``: OpenBLAS threads an axpy of a 160^2 field, and on a
    loaded 2-core machine each call then waited up to 20 ms for its second thread.
    """
    combined = []
    for index, part in enumerate(base):
        scratch = np.empty(part.shape)
        total = part if in_place else None
        for coefficient, field_parts in zip(coefficients, fields):
            np.multiply(field_parts[index], coefficient, out=scratch)
            if total is None:
                total = np.add(part, scratch)
            else:
                total += scratch
        combined.append(part if total is None else total)
    return tuple(combined)


def _solve_upper(matrix, rhs):
    """``matrix^-1 rhs`` for an upper-triangular ``matrix`` (LAPACK's trtrs directly: the
    checking wrapper of scipy.linalg.solve_triangular took 20 us a Krylov restart)."""
    solution, info = dtrtrs(matrix, rhs)
    if info != 0:
        raise np.linalg.LinAlgError(f"singular Hessenberg matrix in GMRES (trtrs info={info})")
    return solution


def _gmres_with_field(apply_parts, restrict, precondition, b, x0, rtol, restart=40,
                      max_restarts=20, x0_parts=None, max_residual=None):
    """Right-preconditioned restarted GMRES for ``(K p)_A = b`` that also returns ``K p``
    over the grid, in parts.

    ``apply_parts(z)`` is the parts (see :meth:`.FFTOperator.parts`) of ``K z`` for ``z``
    on the active cells (zero elsewhere) over the whole grid, ``restrict(parts)`` is
    ``K z`` on the active cells. The inner solve needs only that restriction, but the
    Newton step needs the whole field ``K p`` (the gap off contact): keeping the parts of
    every search direction gives it as a combination of fields already computed, where
    scipy's solvers would need one more application of ``K``. Kept in parts (the normal
    and tangential convolutions), the field also serves an operator with another coupling
    on the same grid: the next depth of a load curve. Right preconditioning makes
    ``rtol`` a bound on the true residual, ``|b - (K p)_A| <= rtol |b|``.

    ``x0_parts``, if given, is the parts of ``K x0`` (the Newton iteration has them from
    its residual), which saves the first application.

    ``max_residual``, if given, is a bound on the residual's largest entry to meet too
    (the Newton test is a max-norm, which the 2-norm bound does not imply): the iteration
    goes on until both hold, or to the end of the cycle in which the 2-norm bound was met
    (a largest entry still above its bound is then the caller's to handle; it is no
    failure). The residual vector comes from the search directions' images already
    computed (``b - sum y_j K z_j``, no application), and only once the 2-norm allows it
    (``|r|_2 <= sqrt(m) max_residual``).

    Returns ``(p, parts of K p, iterations)``; raises ConvergenceError if the restarts
    run out.
    """
    x = np.array(x0, dtype=float)
    # The caller's x0_parts are combined into new arrays (no copy up front).
    own_parts = x0_parts is None
    parts = apply_parts(x) if own_parts else tuple(x0_parts)
    b_norm = float(np.linalg.norm(b)) or 1.0
    target = rtol * b_norm
    iterations = 0
    residual = b - restrict(parts)
    beta = float(np.linalg.norm(residual))
    # The 2-norm at or below which the max-norm bound may hold (|r|_inf >= |r|_2/sqrt(m)).
    max_gate = np.inf if max_residual is None else np.sqrt(b.size) * max_residual

    def met(residual, norm):
        return norm <= target and (max_residual is None or norm <= max_residual
                                   or float(np.abs(residual).max()) <= max_residual)

    for _ in range(max_restarts):
        if met(residual, beta):
            return x, parts, iterations
        basis = [residual / beta]
        directions, fields, images = [], [], []
        hessenberg = np.zeros((restart + 1, restart))
        cosines, sines = np.zeros(restart), np.zeros(restart)
        g = np.zeros(restart + 1)
        g[0] = beta
        for j in range(restart):
            z = precondition(basis[j])
            w_parts = apply_parts(z)
            w = restrict(w_parts)
            directions.append(z)
            fields.append(w_parts)
            if max_residual is not None:
                images.append(w.copy())
            iterations += 1
            for i, v in enumerate(basis):  # modified Gram-Schmidt
                hessenberg[i, j] = w @ v
                w -= hessenberg[i, j] * v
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
            if breakdown:
                break
            if abs(g[j + 1]) <= target:
                if max_residual is None or abs(g[j + 1]) <= max_residual:
                    break
                if abs(g[j + 1]) <= max_gate:
                    y = _solve_upper(hessenberg[: j + 1, : j + 1], g[: j + 1])
                    estimate = residual - np.asarray(images).T @ y
                    if float(np.abs(estimate).max()) <= max_residual:
                        break
            basis.append(w / c)
        k = len(directions)
        y = _solve_upper(hessenberg[:k, :k], g[:k])
        for coefficient, z in zip(y, directions):
            x += coefficient * z
        parts = _combination(parts, y, fields, in_place=own_parts)
        own_parts = True
        residual = b - restrict(parts)
        beta = float(np.linalg.norm(residual))
        if beta <= target and not met(residual, beta):
            # The 2-norm bound holds and a whole cycle did not bring the largest entry
            # under its bound (round-off, or a bound too tight for this system): no
            # restart for it. The bound only saves the caller a Newton iteration.
            return x, parts, iterations
    if met(residual, beta):
        return x, parts, iterations
    bound = "" if max_residual is None else f" and largest entry <= {max_residual:.3g}"
    raise ConvergenceError(
        f"inner gmres solve did not reach rtol={rtol:g}{bound} on {b.size} contact cells "
        f"(relative residual {beta / b_norm:.3g}, largest entry "
        f"{float(np.abs(residual).max()):.3g}, after {iterations} iterations)"
    )


def restricted_solve(operator, active, rhs, guess, inner, rtol, guess_parts=None,
                     max_residual=None):
    """Solve ``K_AA p = rhs_A``; returns ``(p, parts of K p over the grid or None,
    krylov_iterations)`` (parts: see :meth:`.FFTOperator.parts`; None from the direct
    and scipy solvers).

    ``guess`` must vanish off the active set; ``guess_parts`` is the parts of ``K guess``
    if known. ``max_residual``: a bound on the residual's largest entry that the library's
    GMRES meets as well as ``rtol`` (see :func:`_gmres_with_field`); the other solvers
    ignore it.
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

        def apply_parts(values):
            extended[index] = values
            return operator.parts(extended.reshape(rhs.shape))

        if isinstance(operator, FFTOperator):
            cells = np.unravel_index(index, rhs.shape)

            def precondition(values):
                extended[index] = values
                return operator.approximate_inverse(extended.reshape(rhs.shape), cells)
        elif hasattr(operator, "approximate_inverse"):
            def precondition(values):
                extended[index] = values
                return operator.approximate_inverse(extended.reshape(rhs.shape)).ravel()[index]
        else:
            def precondition(values):
                return values
        return _gmres_with_field(apply_parts, _restriction(operator, index), precondition, b,
                                 x0, rtol, x0_parts=guess_parts, max_residual=max_residual)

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
