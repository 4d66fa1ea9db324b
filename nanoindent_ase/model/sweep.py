"""Eq. 15 along many depths by continuation: the cheap way to a BEM load curve."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..bem import ConvergenceError, Grid, transfer
from ..tips import as_tip, check_h_over_d
from ..validation import check_tol
from .problem import ContactProblem, GridSolution
from .refinement import error_estimate, refine
from .substrate import as_substrate

__all__ = ["SweepResult", "solve_sweep", "predict", "prediction_weights"]

#: Up to this many cells where the predicted pressure differs from the same combination of
#: the known pressures, the predicted field is corrected column by column; beyond, the
#: first inner solve applies K (a column costs 1/20-1/13 of an application at 64-160^2;
#: limits of 6-16 timed alike on the 50-depth curve of benchmarks/core_speed.py, 6-8 %
#: faster than no carried parts).
_CARRIED_CORRECTION = 8
#: Solved depths whose pressures span the least-squares start (see least_squares_start).
_HISTORY = 2
#: Most cells, summed over the known pressures, that are in contact at a known depth but
#: not in the start's contact (and cells the start leaves), whose columns are taken out
#: of the fields (each costs 1/35 of an application at 160^2; beyond this the start
#: would cost about what the one or two Krylov iterations it saves do).
_LEAST_SQUARES_CORRECTION = 64


def prediction_weights(known: list, depth: float) -> tuple[float, ...]:
    """Weights of the last (up to two) solved depths ``[(depth, v, ...), ...]`` in the
    initial guess at ``depth``: ``(1,)`` for the nearest solution alone, ``(-a, 1 + a)``
    for the linear extrapolation ``v1 + a (v1 - v0)``.

    The nearest solution alone is used where extrapolation would be unsafe: one depth
    known, repeated depths, or a step much longer than the last one (as on the coarse
    grids, solved at a few depths only).
    """
    h1 = known[-1][0]
    if len(known) == 1:
        return (1.0,)
    h0 = known[-2][0]
    last_step = h1 - h0
    if abs(last_step) <= 1e-12 * max(abs(h1), 1.0) or abs(depth - h1) > 2.0 * abs(last_step):
        return (1.0,)
    a = (depth - h1) / last_step
    return (-a, 1.0 + a)


def predict(known: list, depth: float) -> np.ndarray | None:
    """Initial guess at ``depth`` from up to two solved depths ``[(depth, v), ...]``:
    linear extrapolation in depth, or the nearest solution alone where that would be
    unsafe (see :func:`prediction_weights`)."""
    if not known:
        return None
    weights = prediction_weights(known, depth)
    recent = known[-len(weights):]
    if len(weights) == 1:
        return recent[-1][1]
    return recent[-1][1] + (weights[1] - 1.0) * (recent[-1][1] - recent[0][1])


def predicted_parts(operator, known: list, depth: float, initial: np.ndarray):
    """The operator's parts of ``K max(initial, 0)`` from the parts the known depths
    carry (``[(depth, v, parts), ...]``, parts of ``K max(v, 0)``), or None.

    The parts are convolutions, linear in the pressure and independent of the coupling,
    so the prediction's weights carry over; where ``max(initial, 0)`` differs from the
    same combination of the known pressures (cells crossing the contact edge), a few
    columns correct them. This saves each depth the application of ``K`` its first inner
    solve would make. ``initial`` must be the prediction itself
    (``predict(known, depth)``), as the sign test below assumes.
    """
    weights = prediction_weights(known, depth)
    recent = known[-len(weights):]
    if not getattr(operator, "parts_reusable", False) \
            or any(entry[2] is None for entry in recent):
        return None
    # Where the known solutions and the prediction all have one sign, max(initial, 0)
    # is the combination of the known pressures (to round-off, or both 0): only cells
    # where the signs differ can cross the contact edge.
    signs = [entry[1] > 0 for entry in recent]
    crossing = initial > 0
    mixed = np.zeros_like(crossing)
    for sign in signs:
        mixed |= sign != crossing
    candidates = np.flatnonzero(mixed.ravel())
    if candidates.size:
        combined = np.zeros(candidates.size)
        for weight, (_, v, _) in zip(weights, recent):
            combined += weight * np.maximum(v.ravel()[candidates], 0.0)
        difference = np.maximum(initial.ravel()[candidates], 0.0) - combined
        # Round-off of the combination is not a difference of the pressures (the scale
        # bounds the combination's largest value).
        bound = sum(abs(weight) * max(float(entry[1].max()), 0.0)
                    for weight, entry in zip(weights, recent))
        kept = np.abs(difference) > 1e-14 * max(bound, 1.0)
        cells, values = candidates[kept], difference[kept]
    else:
        cells, values = candidates, np.zeros(0)
    if cells.size > _CARRIED_CORRECTION:
        return None
    parts = [weights[0] * part for part in recent[0][2]]
    for weight, (_, _, known_parts) in zip(weights[1:], recent[1:]):
        for total, part in zip(parts, known_parts):
            total += weight * part
    if cells.size:
        for total, column in zip(parts, operator.parts_columns(cells, values)):
            total += column
    return tuple(parts)


def _least_squares(columns: list, target: np.ndarray) -> np.ndarray | None:
    """Coefficients of the combination of ``columns`` nearest ``target`` (2-norm), by
    Gram-Schmidt twice (a 2-3 column problem: numpy's SVD-based lstsq cost 0.4 ms a call,
    a third of a start); None if the columns are (numerically) dependent."""
    basis: list[np.ndarray] = []
    triangle = np.zeros((len(columns), len(columns)))
    for j, column in enumerate(columns):
        w = np.array(column, dtype=float)
        for _ in range(2):  # reorthogonalised: consecutive depths are nearly parallel
            for i, q in enumerate(basis):
                overlap = float(q @ w)
                triangle[i, j] += overlap
                w -= overlap * q
        norm = float(np.linalg.norm(w))
        if not norm > 1e-12 * max(float(np.linalg.norm(column)), np.finfo(float).tiny):
            return None
        triangle[j, j] = norm
        basis.append(w / norm)
    projections = np.array([float(q @ target) for q in basis])
    return np.linalg.solve(triangle, projections)


def least_squares_start(operator, known: list, initial: np.ndarray, rhs: np.ndarray):
    """A start on the contact of ``initial`` with the least inner-solve residual among
    the combinations of the last known pressures ``[(depth, v, parts), ...]``, with the
    parts of its field; or None.

    The known parts (convolutions, independent of the coupling) give ``K`` of every
    combination of the known pressures at this depth without applying it, so the
    combination with the least residual ``|rhs - K p|`` on the contact (the inner solve's
    own measure) is a small least-squares problem. Where the known pressures are positive
    on the whole contact (a contact that shrinks with depth, as along a sweep from the
    deepest point) the span holds the linear extrapolation of :func:`predict`, so the
    start is no worse than it. On the 50-depth curve of ``benchmarks/core_speed.py`` it
    left 0.5-3e-6 of ``|rhs|`` where the extrapolation left 4e-6-1e-4, and most depths
    needed one Krylov iteration instead of two (a third known depth lowered the residual
    by a few per cent only, for more columns). Known pressures outside this contact are
    taken out of their fields column by column first; cells of the contact where the
    combination is negative leave it, and their columns come out of the field too. None
    where fewer than two depths carry parts, where their pressures are (numerically)
    dependent, or where too many columns would be needed.
    """
    recent = known[-_HISTORY:]
    if len(recent) < 2 or not getattr(operator, "parts_reusable", False) \
            or any(entry[2] is None for entry in recent):
        return None
    active = initial.ravel() > 0
    index = np.flatnonzero(active)
    if index.size == 0:
        return None
    pressures, known_parts, outside = [], [], []
    for _, v, parts in recent:
        pressure = np.where(active, np.maximum(v.ravel(), 0.0), 0.0)
        cells = np.flatnonzero((v.ravel() > 0) & ~active)
        pressures.append(pressure)
        known_parts.append(parts)
        outside.append(cells)
    if sum(cells.size for cells in outside) > _LEAST_SQUARES_CORRECTION:
        return None
    for j, (cells, (_, v, _)) in enumerate(zip(outside, recent)):
        if cells.size:  # into copies: the known parts stay as they are
            known_parts[j] = operator.parts_columns(
                cells, -v.ravel()[cells], into=tuple(part.copy() for part in known_parts[j]))
    fields = [operator.combine(parts).ravel()[index] for parts in known_parts]
    coefficients = _least_squares(fields, rhs.ravel()[index])
    if coefficients is None:
        return None
    start = coefficients[0] * pressures[0]
    for coefficient, pressure in zip(coefficients[1:], pressures[1:]):
        start += coefficient * pressure
    # Where the combination is negative on the contact (an edge cell the known depths
    # still press, with a negative weight on the older one), the cell leaves the start's
    # contact: its column comes out of the field too.
    leaving = index[start[index] < 0.0]
    if leaving.size + sum(cells.size for cells in outside) > _LEAST_SQUARES_CORRECTION:
        return None
    parts = [coefficients[0] * part for part in known_parts[0]]
    for coefficient, others in zip(coefficients[1:], known_parts[1:]):
        for total, part in zip(parts, others):
            total += coefficient * part
    if leaving.size:
        operator.parts_columns(leaving, -start[leaving], into=parts)
    return np.where(active, start, initial.ravel()).reshape(initial.shape), tuple(parts)


def _coarse_guess(coarse_then: np.ndarray, fine_now: np.ndarray, fine_then: np.ndarray,
                  fine_grid: Grid, coarse_grid: Grid) -> np.ndarray:
    """A coarse grid's initial guess at a depth the finest grid has just been solved at:
    its own solution at an earlier depth plus the finest grid's change since that depth
    (transferred). The coarse and fine solutions differ by the discretisation error, which
    varies slowly with depth, so this is closer than extrapolating the coarse grid's own
    solutions from depths half the curve away: at the two checked depths of the 50-depth
    curve of benchmarks/core_speed.py the coarse grids (64-128) took 51 Krylov and 14
    Newton iterations, not 64 and 19, for three more applications (their first inner
    solves have no carried field); the finest grid's solves, so P0, are unchanged."""
    return coarse_then + transfer(fine_now - fine_then, fine_grid, coarse_grid)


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

    def summary(self) -> dict:
        """Headline numbers (flat, JSON-clean)."""
        return {"depths": int(self.h_over_d.size), "h_over_d_min": float(self.h_over_d.min()),
                "h_over_d_max": float(self.h_over_d.max()), "P0_min": float(self.P0.min()),
                "P0_max": float(self.P0.max()),
                "error_estimate_max": float(self.error_estimate.max()),
                "grids": list(self.grids), "newton_iterations": self.newton_iterations,
                "seconds": self.seconds}

    def report(self) -> str:
        """A human-readable summary."""
        s = self.summary()
        return (f"BEM sweep over {s['depths']} depths, h/d = {s['h_over_d_min']:g} ... "
                f"{s['h_over_d_max']:g}: P0 = {s['P0_min']:.6g} ... {s['P0_max']:.6g}, "
                f"error estimate <= {s['error_estimate_max']:.2g}, grids {s['grids']}, "
                f"{s['newton_iterations']} Newton iterations, {s['seconds']:.3g} s")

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
                inner: str = "auto", substrate: Any = None,
                fft_backend: str = "numpy") -> SweepResult:
    """Solve eq. 15 at many depths by continuation: the cheap way to a BEM load curve.

    The grids and the domain are chosen once, at the deepest point (where the contact is
    largest), by the refinement of ``solve(..., grid="auto", tol=tol)``; every other depth
    is then solved on the finest of those grids, starting from a linear extrapolation of
    the two neighbouring depths, so most depths need one Newton iteration. The error is
    estimated on the four finest grids (as in :func:`solve`) at the deepest, middle and
    shallowest depths; the depths between carry the largest of those estimates.

    ``substrate``: a :class:`~.substrate.Substrate` instead of ``poisson`` (a crystal face;
    P0 then scales with its Vlassak-Nix modulus, see :func:`~.refinement.solve`).
    ``fft_backend``: the FFT operator's transforms, as in :func:`~.refinement.solve`.

    Each depth's first inner solve starts from the combination of the two previous
    depths' pressures with the least residual (:func:`least_squares_start`), or else
    from the extrapolated pressure; its field is made of those depths' normal and
    tangential convolutions (with this depth's TD coupling) rather than a new
    application of the operator.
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
                                    inner=inner, substrate=medium, fft_backend=fft_backend)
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
    # The last two solutions per grid, with their depths and the parts of their fields
    # K max(v, 0): a secant predictor starts each depth (one Newton iteration fewer than
    # starting from the neighbour alone), and the parts give its field without applying K.
    previous: list = [[(deepest, level.v, level.parts)] for level in levels]
    # 1 - f0 and its gradient are the same at every depth unless the tip's shape changes
    # with depth (exact caps): computed once per grid then.
    fields = [None if tip.gap_depends_on_depth else problem.tip_fields(g) for g in grids]
    P0 = np.empty_like(h)
    errors = np.full_like(h, np.nan)
    P0[order[0]] = levels[-1].P0
    errors[order[0]] = error_estimate(levels)[1]
    newton = sum(level.report.iterations for level in refined)
    # The finest solution at the depth each grid was last solved at: a coarse grid at a
    # checked depth starts from its own last solution moved by the finest grid's change
    # since then (see _coarse_guess).
    finest_then = [levels[-1].v] * len(grids)
    for index in order[1:]:
        depth = float(h[index])
        depth_problem = problem.at_depth(depth)
        # The finest grid first: the coarse grids of a checked depth start from it.
        solved = [finest] + (list(range(finest)) if index in checked else [])
        results: dict[int, GridSolution] = {}
        for k in solved:
            if k == finest:
                initial = predict(previous[k], depth)
                assert initial is not None  # every grid knows the deepest solution
            else:
                initial = _coarse_guess(previous[k][-1][1], results[finest].v, finest_then[k],
                                        grids[finest], grids[k])
            depth_fields = fields[k] or depth_problem.tip_fields(grids[k])
            operator = depth_problem.operator_on(grids[k], depth_fields[1])
            carried = None
            if k == finest:
                fitted = least_squares_start(operator, previous[k], initial, depth_fields[0])
                if fitted is not None:
                    initial, carried = fitted
                else:
                    carried = predicted_parts(operator, previous[k], depth, initial)
            # A coarse grid's start (moved by the finest grid's change) misses more cells
            # at the contact edge than the finest grid's own prediction: a loose first
            # inner solve decides them at less cost (42 Krylov iterations on the coarse
            # grids of the 50-depth curve, not 51).
            result = depth_problem.solve_on(
                grids[k], initial, tol=tol, warm_start=(k == finest), fields=depth_fields,
                operator=operator, initial_parts=carried)
            if result.touches_edge():
                raise ConvergenceError(
                    f"contact reached the domain edge at h/d = {h[index]:g} in a sweep")
            newton += result.report.iterations
            results[k] = result
            previous[k] = (previous[k] + [(depth, result.v, result.parts)])[-_HISTORY:]
        for k in results:
            finest_then[k] = results[finest].v
        if len(results) > 1:
            _, errors[index] = error_estimate([results[k] for k in sorted(results)])
        P0[index] = results[finest].P0
    # Depths between the checked ones carry the largest estimate found.
    errors[np.isnan(errors)] = np.nanmax(errors)
    return SweepResult(h, P0, errors, tuple(g.cells for g in grids), grids[-1].half_width,
                       newton, time.perf_counter() - start)
