"""Eq. 15 along many depths by continuation: the cheap way to a BEM load curve."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..bem import ConvergenceError
from ..tips import as_tip, check_h_over_d
from ..validation import check_tol
from .problem import ContactProblem
from .refinement import error_estimate, refine
from .substrate import as_substrate

__all__ = ["SweepResult", "solve_sweep", "predict"]


def predict(known: list, depth: float) -> np.ndarray | None:
    """Initial guess at ``depth`` from up to two solved depths ``[(depth, v), ...]``:
    linear extrapolation in depth, or the nearest solution alone where that would be
    unsafe (one depth known, repeated depths, or a step much longer than the last one,
    as on the coarse grids, solved at a few depths only)."""
    if not known:
        return None
    (h0, v0), (h1, v1) = known[0] if len(known) == 1 else known[-2], known[-1]
    last_step = h1 - h0
    if len(known) == 1 or abs(last_step) <= 1e-12 * max(abs(h1), 1.0) \
            or abs(depth - h1) > 2.0 * abs(last_step):
        return v1
    return v1 + (depth - h1) / last_step * (v1 - v0)


@dataclass(frozen=True)
class SweepResult:
    """P0 along a set of depths from one continuation sweep (see :func:`solve_sweep`)."""

    h_over_d: np.ndarray
    P0: np.ndarray
    error_estimate: np.ndarray
    grids: tuple
    half_width: float
    newton_iterations: int
    seconds: float

    def to_dict(self) -> dict:
        return {"h_over_d": self.h_over_d.tolist(), "P0": self.P0.tolist(),
                "error_estimate": self.error_estimate.tolist(), "grids": list(self.grids),
                "half_width": self.half_width, "newton_iterations": self.newton_iterations,
                "seconds": self.seconds}

    @classmethod
    def from_dict(cls, data: dict) -> SweepResult:
        return cls(np.asarray(data["h_over_d"], dtype=float), np.asarray(data["P0"], dtype=float),
                   np.asarray(data["error_estimate"], dtype=float), tuple(data["grids"]),
                   float(data["half_width"]), int(data["newton_iterations"]),
                   float(data["seconds"]))


def solve_sweep(tip: Any, h_over_d: Any, poisson: float | None = None, *,
                tangential: bool = True, tol: float = 1e-4, operator: str = "fft",
                inner: str = "auto", substrate: Any = None) -> SweepResult:
    """Solve eq. 15 at many depths by continuation: the cheap way to a BEM load curve.

    The grids and the domain are chosen once, at the deepest point (where the contact is
    largest), by the refinement of ``solve(..., grid="auto", tol=tol)``; every other depth
    is then solved on the finest of those grids, starting from a linear extrapolation of
    the two neighbouring depths, so most depths need one Newton iteration. The error is
    estimated on the four finest grids (as in :func:`solve`) at the deepest, middle and
    shallowest depths; the depths between carry the largest of those estimates.

    ``substrate``: a :class:`~.substrate.Substrate` instead of ``poisson`` (a crystal face;
    P0 then scales with its Vlassak-Nix modulus, see :func:`~.refinement.solve`).
    """
    start = time.perf_counter()
    tip = as_tip(tip)
    medium = as_substrate(substrate, poisson)
    h = np.atleast_1d(np.asarray(h_over_d, dtype=float))
    if h.ndim != 1 or h.size == 0 or np.any(~np.isfinite(h)) or np.any(h <= 0):
        raise ValueError("h_over_d must be a 1-D array of positive, finite depths")
    tol = check_tol(tol)
    refusal = tip.depth_limit_error(float(h.max()))
    if refusal:
        raise ValueError(refusal)
    order = np.argsort(h)[::-1]
    deepest = float(check_h_over_d(h[order[0]]))
    problem = ContactProblem.create(tip, deepest, tangential=tangential, operator=operator,
                                    inner=inner, substrate=medium)
    # The refinement at the deepest point (the largest contact) picks the domain and the
    # grids; its last four grids are that depth's solutions and error estimate.
    half_width, coarse = problem.fitted_domain()
    refined, _, _ = refine(problem, tol, half_width, coarse)
    levels = refined[-4:]
    grids = [level.grid for level in levels]
    finest = len(grids) - 1
    # The discretisation error varies slowly with depth: estimate it on all grids at the
    # deepest, the middle and the shallowest depth, and solve only the finest grid at the
    # others.
    checked = {order[len(order) // 2], order[-1]}
    # The last two solutions per grid, with their depths: a secant predictor starts each
    # depth (one Newton iteration fewer than starting from the neighbour alone).
    previous: list = [[(deepest, level.v)] for level in levels]
    # 1 - f0 and its gradient are the same at every depth unless the tip's shape changes
    # with depth (exact caps): computed once per grid then.
    fields = [None if tip.gap_depends_on_depth else problem.tip_fields(g) for g in grids]
    P0 = np.empty_like(h)
    errors = np.full_like(h, np.nan)
    P0[order[0]] = levels[-1].P0
    errors[order[0]] = error_estimate(levels)[1]
    newton = sum(level.report.iterations for level in refined)
    for index in order[1:]:
        depth_problem = problem.at_depth(float(h[index]))
        solved = range(len(grids)) if index in checked else (finest,)
        history = []
        for k in solved:
            initial = predict(previous[k], float(h[index]))
            result = depth_problem.solve_on(grids[k], initial, tol=tol, warm_start=True,
                                            fields=fields[k])
            if result.touches_edge():
                raise ConvergenceError(
                    f"contact reached the domain edge at h/d = {h[index]:g} in a sweep")
            newton += result.report.iterations
            history.append(result)
            previous[k] = (previous[k] + [(float(h[index]), result.v)])[-2:]
        if len(history) > 1:
            _, errors[index] = error_estimate(history)
        P0[index] = history[-1].P0
    # Depths between the checked ones carry the largest estimate found.
    errors[np.isnan(errors)] = np.nanmax(errors)
    return SweepResult(h, P0, errors, tuple(g.cells for g in grids), grids[-1].half_width,
                       newton, time.perf_counter() - start)
