"""The dimensionless contact problem of eq. 15 for any tip, with its error estimate.

``solve(tip, h_over_d, poisson)`` builds the right-hand side ``1 - f0`` and the TD coupling
``t = eps (h/L) grad0 f0`` from the tip, hands them to the BEM core, refines the grid until
the requested tolerance on ``P0`` is met, and returns a :class:`ContactSolution`.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..bem import ConvergenceError, FFTOperator, Grid, make_operator, solve_contact
from ..bem.operators import transfer
from ..tips import Tip, as_tip, check_h_over_d
from ..validation import check_poisson as _check_poisson
from ..validation import check_tol

__all__ = [
    "ContactSolution", "SurfaceProfile", "solve", "check_poisson", "td_epsilon",
    "ModelValidityWarning", "AUTO_GRID_SEQUENCE", "PAPER_GRID",
]

#: Grids tried by ``grid="auto"`` (cells per side), on a domain fitted to the contact.
AUTO_GRID_SEQUENCE = (32, 48, 64, 96, 128, 160, 192, 256, 384)
#: The paper's Omega0 = [-6, 6]^2 divided into 32 x 32 cells (Appendix B).
PAPER_GRID = Grid(32, 6.0)
#: Fewest cells across the contact diameter that resolve it.
MIN_CELLS_ACROSS = 8
_COARSE_CELLS = 24


class ModelValidityWarning(UserWarning):
    """The requested state lies outside the model's validity range."""


def check_poisson(poisson) -> float:
    """Validate a Poisson ratio, ``-1 < nu <= 0.5``: a thin re-export of
    :func:`nanoindent_ase.validation.check_poisson` for the modules that import it here."""
    return _check_poisson(poisson, "poisson")


def td_epsilon(poisson: float) -> float:
    """``eps = (1 - 2 nu) / (2 (1 - nu))``, the strength of the tangential displacements."""
    nu = check_poisson(poisson)
    return (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu))


@dataclass(frozen=True)
class SurfaceProfile:
    """A cross-section of the deformed surface and of the tip (the paper's Fig. 3).

    Lengths in the plane are dimensionless (units of ``L``), heights in units of ``h``,
    positive into the sample.

    Attributes
    ----------
    axis : {"x1", "x2"}
    coordinate : ndarray
        Undeformed positions along the axis.
    deformed_position : ndarray
        Positions after the tangential displacement, ``x + u``.
    surface_depth : ndarray
        Normal displacement of the surface, ``w / h``.
    tip_depth : ndarray
        Depth of the tip surface at the deformed position, ``1 - f0(x + u)``.
    """

    axis: str
    coordinate: np.ndarray
    deformed_position: np.ndarray
    surface_depth: np.ndarray
    tip_depth: np.ndarray

    @property
    def interpenetration(self) -> np.ndarray:
        """How far the surface lies inside the tip (positive where the solids overlap).

        Depths grow into the sample and the tip fills everything shallower than its
        surface, so the solids overlap where the surface is shallower than the tip.
        """
        return self.tip_depth - self.surface_depth


@dataclass(frozen=True)
class ContactSolution:
    """Solution of the dimensionless problem (eq. 15) at one ``h/d`` and Poisson ratio.

    Attributes
    ----------
    P0 : float
        Dimensionless load, the second line of eq. 15 (``P = h L P0 / lambda``).
    error_estimate : float
        Estimated relative error of ``P0`` from grid refinement.
    P0_extrapolated : float
        Richardson extrapolation of ``P0`` from the two finest grids.
    pressure : ndarray
        ``U^+`` at the cell centres, indexed ``[ix, iy]``.
    x, y : ndarray
        Cell-centre coordinates along each axis.
    contact : ndarray of bool
        Cells in contact.
    contact_area : float
        Dimensionless projected contact area (units of ``L^2``).
    gap : ndarray
        Gap after deformation, ``-U^-`` (units of ``h``).
    u0, w0 : ndarray
        Tangential displacements of eq. 16 (units of ``L``).
    max_tangential_over_h : float
        Largest ``|u| / h`` over the contact.
    profiles : dict of SurfaceProfile
        Deformed-surface profiles along ``"x1"`` and ``"x2"`` (Fig. 3).
    max_interpenetration : float
        Largest depth (units of ``h``) of the deformed surface inside the tip: the strain
        incompatibility that the model without TD shows.
    """

    tip: Tip
    h_over_d: float
    poisson: float
    tangential: bool
    P0: float
    error_estimate: float
    P0_extrapolated: float
    pressure: np.ndarray = field(repr=False)
    x: np.ndarray = field(repr=False)
    y: np.ndarray = field(repr=False)
    contact: np.ndarray = field(repr=False)
    contact_area: float
    gap: np.ndarray = field(repr=False)
    u0: np.ndarray = field(repr=False)
    w0: np.ndarray = field(repr=False)
    max_tangential_over_h: float
    profiles: dict = field(repr=False)
    max_interpenetration: float
    converged: bool
    iterations: int
    krylov_iterations: int
    residual: float
    cells: int
    half_width: float
    grids: tuple
    P0_by_grid: tuple
    seconds: float
    operator: str
    method: str = "bem"

    def counterpart(self) -> ContactSolution:
        """The same problem in the other model (without TD for a TD solution, and the
        reverse), solved on the same number of cells: what a tip's ``family_report``
        compares against."""
        return solve(self.tip, self.h_over_d, self.poisson, tangential=not self.tangential,
                     grid=self.cells)

    @property
    def contact_radius(self) -> float:
        """Radius of the circle with the contact's area (units of ``L``)."""
        return float(np.sqrt(self.contact_area / np.pi))

    def summary(self) -> dict:
        """JSON-clean scalars (what ``nanoindent solve --json`` prints)."""
        return {
            "tip": self.tip.label(),
            "h_over_d": self.h_over_d,
            "poisson": self.poisson,
            "tangential": self.tangential,
            "P0": self.P0,
            "P0_extrapolated": self.P0_extrapolated,
            "error_estimate": self.error_estimate,
            "contact_area": self.contact_area,
            "max_tangential_over_h": self.max_tangential_over_h,
            "max_interpenetration": self.max_interpenetration,
            "iterations": self.iterations,
            "krylov_iterations": self.krylov_iterations,
            "residual": self.residual,
            "converged": self.converged,
            "cells": self.cells,
            "half_width": self.half_width,
            "grids": list(self.grids),
            "P0_by_grid": list(self.P0_by_grid),
            "seconds": self.seconds,
            "method": self.method,
            "operator": self.operator,
        }


@dataclass(frozen=True)
class _GridSolve:
    grid: Grid
    v: np.ndarray
    P0: float
    report: object


def _tip_fields(tip: Tip, grid: Grid, h_over_d: float, tangential: bool):
    """``(1 - f0, grad0 f0 or None)`` at the cell centres: what the tip gives eq. 15."""
    x, y = grid.mesh()
    if not tangential:
        return 1.0 - np.asarray(tip.gap(x, y, h_over_d), dtype=float), None
    f0, (gx, gy) = tip.gap_and_gradient(x, y, h_over_d)
    rhs = 1.0 - np.asarray(f0, dtype=float)
    return rhs, (np.asarray(gx, dtype=float), np.asarray(gy, dtype=float))


def _coupling(tip: Tip, grid: Grid, h_over_d: float, eps: float, gradient=None):
    """The TD coupling vector ``t = eps (h/L) grad0 f0`` (None without TD)."""
    if eps == 0.0:
        return None
    if gradient is None:
        gradient = _tip_fields(tip, grid, h_over_d, True)[1]
    scale = eps * tip.depth_over_length(h_over_d)
    return scale * gradient[0], scale * gradient[1]


def _rhs(tip: Tip, grid: Grid, h_over_d: float) -> np.ndarray:
    return _tip_fields(tip, grid, h_over_d, False)[0]


def _interpolate(previous: _GridSolve, grid: Grid) -> np.ndarray:
    """The previous grid's solution as the initial guess on ``grid``."""
    return transfer(previous.v, previous.grid, grid)


def _touches_edge(contact: np.ndarray) -> bool:
    return bool(contact[0].any() or contact[-1].any() or contact[:, 0].any()
                or contact[:, -1].any())


def _newton_tolerances(tol: float | None) -> dict:
    """Newton and inner tolerances for a requested relative accuracy ``tol`` of ``P0``.

    A Newton residual ``r`` (max-norm, relative) moves ``P0`` by up to about ``r``
    (measured: 2e-5 in a sweep that accepted residuals of 1e-5), so the residual is held
    to 2 % of ``tol`` for 1e-6 <= tol <= 1e-4, and clipped to 2e-8 ... 2e-6 outside
    (tighter than needed for looser tol, at the floor of the inner solve for tighter);
    solving to 1e-8 for ``tol=1e-4`` would buy nothing. None: the solver's defaults.
    """
    if tol is None:
        return {}
    inner_rtol = float(np.clip(1e-2 * tol, 1e-8, 1e-6))
    return {"inner_rtol": inner_rtol, "tol": 2.0 * inner_rtol}


def _solve_on(tip, grid, h_over_d, eps, kind, inner, initial, tol=None,
              warm_start=False, fields=None) -> _GridSolve:
    """One grid. ``fields``: :func:`_tip_fields` if already known (a sweep reuses them
    at every depth when ``f0`` does not change with depth)."""
    if fields is None:
        fields = _tip_fields(tip, grid, h_over_d, eps != 0.0)
    rhs, gradient = fields
    operator = make_operator(grid, _coupling(tip, grid, h_over_d, eps, gradient), kind)
    if inner == "auto" and kind == "dense":
        inner = "direct"
    v, report = solve_contact(operator, rhs, initial=initial, inner=inner,
                              warm_start=warm_start, **_newton_tolerances(tol))
    P0 = float(np.maximum(v, 0.0).sum() * grid.cell_area)
    return _GridSolve(grid, v, P0, report)


def _contact_half_extent(solution: _GridSolve) -> float:
    contact = solution.v > 0
    x, y = solution.grid.mesh()
    if not contact.any():
        raise ConvergenceError("no cell came into contact: the grid does not resolve the tip")
    reach = np.maximum(np.abs(x[contact]), np.abs(y[contact])).max()
    return float(reach + 0.5 * solution.grid.spacing)


def _fitted_domain(tip, h_over_d, eps, kind, inner) -> tuple[float, _GridSolve]:
    """Half-width of a square that holds the contact with a margin, from a coarse solve
    (returned too: it is the first grid's initial guess).

    The contact is smaller than the undeformed overlap (by about 1/sqrt(2) in radius for
    Hertz), so a domain fitted to it needs half the cells of one fitted to the overlap.
    """
    half_width = 1.05 * tip.overlap_radius(h_over_d)
    for _ in range(6):
        coarse = _solve_on(tip, Grid(_COARSE_CELLS, half_width), h_over_d, eps, "fft", "auto",
                           None, tol=1e-4)
        if not _touches_edge(coarse.v > 0):
            reach = _contact_half_extent(coarse)
            # The coarse grid sees the contact's reach to within a cell; finer grids
            # extend it a little along the edges, hence the margin (and _refine enlarges
            # the domain should a finer grid still reach the edge).
            return min(half_width, 1.06 * reach + 1.5 * coarse.grid.spacing), coarse
        half_width *= 1.3  # TD contacts can spread beyond the undeformed overlap
    raise ConvergenceError(
        f"the contact keeps reaching the domain edge (half-width {half_width:.3g}); "
        "the tip/Poisson ratio combination has no bounded contact here"
    )


def _richardson(fine: _GridSolve, coarse: _GridSolve, order: float = 2.0):
    ratio = (fine.grid.cells / coarse.grid.cells) ** order
    extrapolated = fine.P0 + (fine.P0 - coarse.P0) / (ratio - 1.0)
    return extrapolated, abs(fine.P0 - extrapolated) / abs(extrapolated)


def _error_estimate(history: list[_GridSolve]) -> tuple[float, float]:
    """Relative error of the finest P0 and its extrapolation, from up to three coarser grids.

    Piecewise-constant collocation converges as ``O(h^2)`` on average, but the contact
    edge cuts cells differently on each grid: ``P0`` carries a grid-to-grid scatter of
    the same order as the trend (about +-1.5/n^2 for the blunted Berkovich), so one
    Richardson difference can vanish, or be inflated, by chance. The largest estimate
    against each of the three previous grids bounded the true error in 29 of the 30 cases
    of ``benchmarks/error_estimates.py`` (the other short by 1.17x, inside the references'
    own uncertainty), and none stopped above ``tol=1e-4``; against two, it fell short in 8
    (by up to 3.35x) and two stopped above ``tol``.
    """
    fine = history[-1]
    extrapolated, estimate = _richardson(fine, history[-2])
    for coarse in history[-4:-2]:
        estimate = max(estimate, _richardson(fine, coarse)[1])
    return extrapolated, estimate


def _check_resolution(solution: _GridSolve):
    cells_in_contact = int(np.count_nonzero(solution.v > 0))
    across = np.sqrt(4.0 * cells_in_contact / np.pi)
    if across < MIN_CELLS_ACROSS:
        raise ValueError(
            f"grid too coarse to resolve the contact: about {across:.1f} cells across it on "
            f"{solution.grid.cells} x {solution.grid.cells} cells (need at least "
            f"{MIN_CELLS_ACROSS}); use more cells or grid='auto'"
        )


def _parse_grid(grid):
    if isinstance(grid, Grid):
        return grid
    if isinstance(grid, str):
        key = grid.strip().lower()
        if key in ("auto", "paper"):
            return key
        if key.isdigit():
            return int(key)
        raise ValueError(f"grid must be 'auto', 'paper', a cell count or a Grid, got {grid!r}")
    if isinstance(grid, (int, np.integer)) and not isinstance(grid, bool):
        if grid < 4:
            raise ValueError(f"grid needs at least 4 cells per side, got {grid}")
        return int(grid)
    raise ValueError(f"grid must be 'auto', 'paper', a cell count or a Grid, got {grid!r}")


def solve(
    tip: Tip,
    h_over_d: float,
    poisson: float,
    *,
    tangential: bool = True,
    grid="auto",
    tol: float = 1e-4,
    operator: str = "fft",
    inner: str = "auto",
) -> ContactSolution:
    """Solve the dimensionless contact problem (eq. 15).

    Parameters
    ----------
    tip : Tip
        E.g. ``BluntedBerkovich()`` or ``Paraboloid()``.
    h_over_d : float
        Depth over the tip's length parameter (the bluntness ``d``; the radius for a
        paraboloid). Enters only the TD term.
    poisson : float
        Poisson ratio of the sample, ``-1 < nu <= 0.5``.
    tangential : bool
        Couple the tangential displacements (the refined model); False gives the model
        "without TD".
    grid : "auto", "paper", int or Grid
        "auto" refines a domain fitted to the contact until ``error_estimate <= tol``;
        "paper" is the paper's Omega0 = [-6, 6]^2 with 32 x 32 cells; an int is a cell
        count on a fitted domain; a :class:`~nanoindent_ase.bem.Grid` is used as given.
    tol : float
        Relative tolerance on ``P0`` for ``grid="auto"``.
    operator : {"fft", "dense"}
        How the operator is applied (same numbers to round-off).
    inner : {"auto", "direct", "cg", "gmres", "bicgstab"}
        Linear solver inside the Newton iteration.

    Returns
    -------
    ContactSolution

    Raises
    ------
    ValueError
        Invalid Poisson ratio, depth or grid, or a grid too coarse for the contact.
    ConvergenceError
        The Newton iteration did not converge, ``tol`` was not met on the finest grid, or
        the contact reaches the domain edge on a fixed grid.
    """
    start = time.perf_counter()
    tip = as_tip(tip)
    h_over_d = check_h_over_d(h_over_d)
    nu = check_poisson(poisson)
    tol = check_tol(tol)
    refusal = tip.depth_limit_error(h_over_d)
    if refusal:
        raise ValueError(refusal)
    message = tip.validity_warning(h_over_d)
    if message:
        warnings.warn(message, ModelValidityWarning, stacklevel=2)
    eps = td_epsilon(nu) if tangential else 0.0
    spec = _parse_grid(grid)

    history: list[_GridSolve] = []
    if spec == "auto":
        half_width, coarse = _fitted_domain(tip, h_over_d, eps, operator, inner)
        history, extrapolated, estimate = _refine(tip, h_over_d, eps, operator, inner, tol,
                                                  half_width, coarse)
    else:
        if spec == "paper":
            target = PAPER_GRID
        elif isinstance(spec, Grid):
            target = spec
        else:
            target = Grid(spec, _fitted_domain(tip, h_over_d, eps, operator, inner)[0])
        # Two coarser grids on the same domain (n/2 and 3n/4) for the error estimate.
        coarser = sorted({max(4, 2 * round(target.cells / 4)),
                          max(4, 2 * round(3 * target.cells / 8))})
        for cells in coarser + [target.cells]:
            g = Grid(cells, target.half_width)
            initial = _interpolate(history[-1], g) if history else None
            history.append(_solve_on(tip, g, h_over_d, eps, operator, inner, initial))
        if _touches_edge(history[-1].v > 0):
            raise ConvergenceError(
                f"contact reaches the edge of the domain [-{target.half_width:g}, "
                f"{target.half_width:g}]^2 at h/d = {h_over_d:g}: the result would be a "
                "truncated contact; use grid='auto'"
            )
        _check_resolution(history[-1])
        extrapolated, estimate = _error_estimate(history)

    final = history[-1]
    return _build_solution(
        tip, h_over_d, nu, tangential, final, history, extrapolated, estimate,
        time.perf_counter() - start, operator,
    )


def _refine(tip, h_over_d, eps, operator, inner, tol, half_width, coarse):
    """Refine grids on the fitted domain until the error estimate meets ``tol``.

    A contact that reaches the edge of the domain on a finer grid (the coarse fit cut it
    close) enlarges the domain and restarts the sequence; it never returns truncated.
    """
    for _ in range(4):
        history: list[_GridSolve] = []
        estimate = np.inf
        for cells in AUTO_GRID_SEQUENCE:
            g = Grid(cells, half_width)
            if operator == "dense" and cells > 64:
                raise ConvergenceError(
                    f"tol={tol:g} needs more than 64 cells per side; use operator='fft'")
            # Each grid starts from the previous one (the domain fit's coarse solve for the
            # first: transfer works in physical coordinates).
            initial = _interpolate(history[-1] if history else coarse, g)
            history.append(_solve_on(tip, g, h_over_d, eps, operator, inner, initial, tol))
            if _touches_edge(history[-1].v > 0):
                break
            if len(history) >= 3:
                extrapolated, estimate = _error_estimate(history)
                if estimate <= tol:
                    return history, extrapolated, estimate
        else:
            raise ConvergenceError(
                f"tol={tol:g} not met: error estimate {estimate:.3g} on "
                f"{AUTO_GRID_SEQUENCE[-1]} x {AUTO_GRID_SEQUENCE[-1]} cells"
            )
        half_width *= 1.15
    raise ConvergenceError(
        f"the contact keeps reaching the domain edge (half-width {half_width:.3g})")


def _axis_profile(field_values: np.ndarray, axis: int) -> np.ndarray:
    """Values on the line x2 = 0 (axis=0) or x1 = 0 (axis=1) by linear interpolation."""
    n = field_values.shape[0]
    if n % 2 == 0:
        lo, hi = n // 2 - 1, n // 2
        if axis == 0:
            return 0.5 * (field_values[:, lo] + field_values[:, hi])
        return 0.5 * (field_values[lo, :] + field_values[hi, :])
    mid = n // 2
    return field_values[:, mid] if axis == 0 else field_values[mid, :]


def _build_solution(tip, h_over_d, nu, tangential, final, history, extrapolated, estimate,
                    seconds, operator_kind) -> ContactSolution:
    grid = final.grid
    pressure = np.maximum(final.v, 0.0)
    contact = pressure > 0
    x, y = grid.mesh()
    normal_displacement, gx, gy = FFTOperator(grid).convolutions(pressure)  # w/h and eq. 16
    eps_physical = td_epsilon(nu)
    # Tangential displacement exists whether or not the model couples it (eq. 16):
    # u / h = -eps G U, and u / L = (h / L)(u / h).
    u_over_h, w_over_h = -eps_physical * gx, -eps_physical * gy
    ratio = tip.depth_over_length(h_over_d)
    u0, w0 = ratio * u_over_h, ratio * w_over_h
    magnitude = np.hypot(u_over_h, w_over_h)
    max_tangential = float(magnitude[contact].max()) if contact.any() else 0.0
    tip_depth = 1.0 - np.asarray(tip.gap(x + u0, y + w0, h_over_d), dtype=float)
    overlap = tip_depth - normal_displacement  # see SurfaceProfile.interpenetration
    max_interpenetration = float(max(overlap[contact].max(), 0.0)) if contact.any() else 0.0

    profiles = {}
    for axis, name in ((0, "x1"), (1, "x2")):
        coordinate = grid.centres
        shift = _axis_profile(u0 if axis == 0 else w0, axis)
        position = coordinate + shift
        zeros = np.zeros_like(position)
        px, py = (position, zeros) if axis == 0 else (zeros, position)
        profiles[name] = SurfaceProfile(
            axis=name,
            coordinate=coordinate,
            deformed_position=position,
            surface_depth=_axis_profile(normal_displacement, axis),
            tip_depth=1.0 - np.asarray(tip.gap(px, py, h_over_d), dtype=float),
        )
    report = final.report
    for array in (pressure, contact, u0, w0):
        array.setflags(write=False)
    gap = -np.minimum(final.v, 0.0)
    gap.setflags(write=False)
    return ContactSolution(
        tip=tip, h_over_d=h_over_d, poisson=nu, tangential=tangential,
        P0=final.P0, error_estimate=float(estimate), P0_extrapolated=float(extrapolated),
        pressure=pressure, x=grid.centres, y=grid.centres, contact=contact,
        contact_area=float(np.count_nonzero(contact) * grid.cell_area), gap=gap,
        u0=u0, w0=w0, max_tangential_over_h=max_tangential, profiles=profiles,
        max_interpenetration=max_interpenetration, converged=report.converged,
        iterations=report.iterations,
        krylov_iterations=sum(h.report.krylov_iterations for h in history),
        residual=report.residual, cells=grid.cells, half_width=grid.half_width,
        grids=tuple(h.grid.cells for h in history), P0_by_grid=tuple(h.P0 for h in history),
        seconds=seconds, operator=operator_kind,
    )


def _predict(known: list, depth: float):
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


def solve_sweep(tip: Tip, h_over_d, poisson: float, *, tangential: bool = True,
                tol: float = 1e-4, operator: str = "fft", inner: str = "auto") -> SweepResult:
    """Solve eq. 15 at many depths by continuation: the cheap way to a BEM load curve.

    The grids and the domain are chosen once, at the deepest point (where the contact is
    largest), by the refinement of ``solve(..., grid="auto", tol=tol)``; every other depth
    is then solved on the finest of those grids, starting from a linear extrapolation of
    the two neighbouring depths, so most depths need one Newton iteration. The error is
    estimated on the four finest grids (as in :func:`solve`) at the deepest, middle and
    shallowest depths; the depths between carry the largest of those estimates.
    """
    start = time.perf_counter()
    tip = as_tip(tip)
    nu = check_poisson(poisson)
    h = np.atleast_1d(np.asarray(h_over_d, dtype=float))
    if h.ndim != 1 or h.size == 0 or np.any(~np.isfinite(h)) or np.any(h <= 0):
        raise ValueError("h_over_d must be a 1-D array of positive, finite depths")
    tol = check_tol(tol)
    refusal = tip.depth_limit_error(float(h.max()))
    if refusal:
        raise ValueError(refusal)
    eps = td_epsilon(nu) if tangential else 0.0
    order = np.argsort(h)[::-1]
    deepest = float(check_h_over_d(h[order[0]]))
    # The refinement at the deepest point (the largest contact) picks the domain and the
    # grids; its last four grids are that depth's solutions and error estimate.
    half_width, coarse = _fitted_domain(tip, deepest, eps, operator, inner)
    refined, _, _ = _refine(tip, deepest, eps, operator, inner, tol, half_width, coarse)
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
    fields = [None if tip.gap_depends_on_depth else _tip_fields(tip, g, deepest, eps != 0.0)
              for g in grids]
    P0 = np.empty_like(h)
    errors = np.full_like(h, np.nan)
    P0[order[0]] = levels[-1].P0
    errors[order[0]] = _error_estimate(levels)[1]
    newton = sum(level.report.iterations for level in refined)
    for index in order[1:]:
        solved = range(len(grids)) if index in checked else (finest,)
        history = []
        for k in solved:
            initial = _predict(previous[k], float(h[index]))
            result = _solve_on(tip, grids[k], float(h[index]), eps, operator, inner, initial,
                               tol, warm_start=True, fields=fields[k])
            if _touches_edge(result.v > 0):
                raise ConvergenceError(
                    f"contact reached the domain edge at h/d = {h[index]:g} in a sweep")
            newton += result.report.iterations
            history.append(result)
            previous[k] = (previous[k] + [(float(h[index]), result.v)])[-2:]
        if len(history) > 1:
            _, errors[index] = _error_estimate(history)
        P0[index] = history[-1].P0
    # Depths between the checked ones carry the largest estimate found.
    errors[np.isnan(errors)] = np.nanmax(errors)
    return SweepResult(h, P0, errors, tuple(g.cells for g in grids), grids[-1].half_width,
                       newton, time.perf_counter() - start)
