"""P0 from the BEM for :class:`~.p0.P0Model`: the values at a set of depths and the
spline through BEM nodes (the ``bem``, ``paper`` and ``spline`` methods)."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from ..tips import Tip
from .problem import ModelValidityWarning
from .refinement import solve
from .sweep import solve_sweep

__all__ = ["bem_values", "bem_spline", "BEMSpline", "depth_free"]


def depth_free(tip: Tip, nu: float, tangential: bool) -> bool:
    """P0 is one number at every depth: no TD (or nu = 0.5, or a self-similar tip) and a
    gap that does not change with depth."""
    return (not tangential or nu == 0.5 or not tip.has_length_parameter) \
        and not tip.gap_depends_on_depth


def bem_values(tip: Tip, h: np.ndarray, nu: float, tangential: bool, method: str,
               tol: float, progress: bool) -> tuple[np.ndarray, float, np.ndarray]:
    """``(P0, error estimate, dP0/d(h/d))`` at the depths ``h`` by BEM: one sweep (or the
    paper's grid per depth, ``method="paper"``), one solve where P0 does not change with
    depth; the derivative by a gradient over the depths, or central differences on the
    same grids where there are too few of them."""
    grid = "paper" if method == "paper" else "auto"
    if depth_free(tip, nu, tangential):
        single = solve(tip, float(h[0]), nu, tangential=tangential, grid=grid, tol=tol)
        return np.full(h.shape, single.P0), single.error_estimate, np.zeros_like(h)
    if method == "paper":
        iterator: Any = h
        if progress:
            from tqdm.auto import tqdm

            iterator = tqdm(h, desc="BEM load curve (paper grid)", unit="depth")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ModelValidityWarning)  # warned once by the caller
            solutions = [solve(tip, float(x), nu, tangential=tangential, grid=grid, tol=tol)
                         for x in iterator]
        values = np.array([s.P0 for s in solutions])
        error = max(s.error_estimate for s in solutions)
    else:
        sweep = solve_sweep(tip, h, nu, tangential=tangential, tol=tol)
        values, error = sweep.P0, float(np.max(sweep.error_estimate))
    if not tip.has_length_parameter:
        derivative = np.zeros_like(values)  # self-similar: P0 does not change with depth
    elif h.size > 2 and (np.all(np.diff(h) > 0) or np.all(np.diff(h) < 0)):
        derivative = np.gradient(values, h, edge_order=2)
    else:
        # Too few depths for a gradient: central differences on the same grids, where the
        # discretisation error is nearly the same at both ends and cancels.
        step = 0.02 * h
        ends = solve_sweep(tip, np.concatenate([h - step, h + step]), nu,
                           tangential=tangential, tol=tol).P0
        derivative = (ends[h.size:] - ends[:h.size]) / (2 * step)
    return values, error, derivative


@dataclass(frozen=True)
class BEMSpline:
    """A cubic spline of P0 in ``sqrt(h/d)`` through BEM nodes, with its error.

    Attributes
    ----------
    error_estimate : float
        The nodes' largest BEM estimate plus the spline's largest relative error at BEM
        points between the nodes.
    nodes_h_over_d, nodes_P0 : ndarray
        The nodes (read-only).
    evaluate : callable
        ``evaluate(h_over_d) -> (P0, dP0/d(h/d))``.
    """

    error_estimate: float
    nodes_h_over_d: np.ndarray = field(repr=False)
    nodes_P0: np.ndarray = field(repr=False)
    evaluate: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] = field(repr=False)


def bem_spline(tip: Tip, nu: float, tangential: bool, tol: float, high: float,
               nodes: int) -> BEMSpline:
    """A cubic spline in ``sqrt(h/d)`` over ``[0, high]`` through ``nodes`` BEM nodes solved
    in one sweep; its error is the BEM estimate plus the spline's largest error at BEM
    points between the nodes."""
    if depth_free(tip, nu, tangential):
        solution = solve(tip, high, nu, tangential=tangential, tol=tol)
        value = float(solution.P0)

        def constant(x):
            return np.full(x.shape, value), np.zeros(x.shape)

        return BEMSpline(float(solution.error_estimate), np.array([high]), np.array([value]),
                         constant)
    t_nodes = np.linspace(0.0, np.sqrt(high), nodes)
    t_nodes[0] = 1e-3 * t_nodes[1]  # h/d -> 0: the sweep needs a positive depth
    t_mid = 0.5 * (t_nodes[1:] + t_nodes[:-1])[1::3]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelValidityWarning)
        sweep = solve_sweep(tip, np.concatenate([t_nodes, t_mid]) ** 2, nu,
                            tangential=tangential, tol=tol)
    P0 = sweep.P0[:nodes]
    spline = CubicSpline(t_nodes, P0)
    slope = spline.derivative()
    mid = sweep.P0[nodes:]
    interpolation = float(np.max(np.abs(spline(t_mid) - mid) / mid)) if mid.size else 0.0
    error = float(np.max(sweep.error_estimate)) + interpolation

    def evaluate(x):
        t = np.sqrt(x)
        return spline(t), slope(t) / (2.0 * t)

    x_nodes = t_nodes ** 2
    for array in (x_nodes, P0):
        array.setflags(write=False)
    return BEMSpline(error, x_nodes, P0, evaluate)
