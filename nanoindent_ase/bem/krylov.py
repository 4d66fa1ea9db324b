"""Linear solves on the active set of a Newton step: ``K_AA p_A = rhs_A``.

The default is a right-preconditioned restarted GMRES that also returns the whole field
``K p`` (what the next Newton step needs) from the fields of its search directions; dense
LU/Cholesky (``inner="direct"``) and scipy's CG and BiCGStab can be chosen instead.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse.linalg as spla

from .operators import DenseOperator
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


def restricted_solve(operator, active, rhs, guess, inner, rtol, guess_field=None):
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
