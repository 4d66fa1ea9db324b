"""Grid refinement with an error estimate, and ``solve``: eq. 15 at one depth to ``tol``.

``solve(tip, h_over_d, poisson)`` fits a domain to the contact, refines grids on it until
the largest Richardson estimate against each of the three previous grids meets ``tol``
(``grid="auto"``), or solves on a given grid with two coarser ones for the estimate, and
returns a :class:`~nanoindent_ase.model.solution.ContactSolution`.
"""

from __future__ import annotations

import time
import warnings
from typing import Any

import numpy as np

from ..bem import ConvergenceError, Grid
from ..tips import as_tip, check_h_over_d
from ..validation import as_bool, check_grid_cells, check_tol
from .problem import ContactProblem, GridSolution, ModelValidityWarning
from .solution import ContactSolution, build_solution
from .substrate import as_substrate

__all__ = [
    "solve", "refine", "error_estimate", "richardson", "parse_grid", "AUTO_GRID_SEQUENCE",
    "PAPER_GRID", "MIN_CELLS_ACROSS",
]

#: Grids tried by ``grid="auto"`` (cells per side), on a domain fitted to the contact.
AUTO_GRID_SEQUENCE = (32, 48, 64, 96, 128, 160, 192, 256, 384)
#: The paper's Omega0 = [-6, 6]^2 divided into 32 x 32 cells (Appendix B).
PAPER_GRID = Grid(32, 6.0)
#: Fewest cells across the contact diameter that resolve it.
MIN_CELLS_ACROSS = 8
#: The refinement stops when the grid it would need exceeds this multiple of the largest.
_OUT_OF_REACH = 1.25


def richardson(fine: GridSolution, coarse: GridSolution,
               order: float = 2.0) -> tuple[float, float]:
    """``(extrapolated P0, relative error estimate of fine.P0)`` from two grids."""
    ratio = (fine.grid.cells / coarse.grid.cells) ** order
    extrapolated = fine.P0 + (fine.P0 - coarse.P0) / (ratio - 1.0)
    return extrapolated, abs(fine.P0 - extrapolated) / abs(extrapolated)


def error_estimate(history: list[GridSolution]) -> tuple[float, float]:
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
    extrapolated, estimate = richardson(fine, history[-2])
    for coarse in history[-4:-2]:
        estimate = max(estimate, richardson(fine, coarse)[1])
    return extrapolated, estimate


def check_resolution(solution: GridSolution) -> None:
    """Refuse a grid with fewer than :data:`MIN_CELLS_ACROSS` cells across the contact."""
    cells_in_contact = int(np.count_nonzero(solution.contact))
    across = np.sqrt(4.0 * cells_in_contact / np.pi)
    if across < MIN_CELLS_ACROSS:
        raise ValueError(
            f"grid too coarse to resolve the contact: about {across:.1f} cells across it on "
            f"{solution.grid.cells} x {solution.grid.cells} cells (need at least "
            f"{MIN_CELLS_ACROSS}); use more cells or grid='auto'"
        )


def parse_grid(grid: Any) -> str | int | Grid:
    """``"auto"``, ``"paper"``, a cell count (capped, see
    :func:`~nanoindent_ase.validation.check_grid_cells`) or a Grid."""
    if isinstance(grid, Grid):
        check_grid_cells(grid.cells, "grid.cells")
        return grid
    if isinstance(grid, str):
        key = grid.strip().lower()
        if key in ("auto", "paper"):
            return key
        if key.isdigit():
            return check_grid_cells(int(key))
        raise ValueError(f"grid must be 'auto', 'paper', a cell count or a Grid, got {grid!r}")
    if isinstance(grid, (int, np.integer)) and not isinstance(grid, bool):
        if grid < 4:
            raise ValueError(f"grid needs at least 4 cells per side, got {grid}")
        return check_grid_cells(int(grid))
    raise ValueError(f"grid must be 'auto', 'paper', a cell count or a Grid, got {grid!r}")


def refine(problem: ContactProblem, tol: float, half_width: float,
           coarse: GridSolution) -> tuple[list[GridSolution], float, float]:
    """Refine grids on the fitted domain until the error estimate meets ``tol``.

    Returns ``(history, extrapolated P0, estimate)``. A contact that reaches the edge of
    the domain on a finer grid (the coarse fit cut it close) enlarges the domain and
    restarts the sequence; it never returns truncated.
    """
    for _ in range(4):
        history: list[GridSolution] = []
        estimate = np.inf
        strikes = 0
        for cells in AUTO_GRID_SEQUENCE:
            g = Grid(cells, half_width)
            if problem.operator == "dense" and cells > 64:
                raise ConvergenceError(
                    f"tol={tol:g} needs more than 64 cells per side; use operator='fft'")
            # Each grid starts from the previous one (the domain fit's coarse solve for the
            # first: the transfer works in physical coordinates).
            initial = (history[-1] if history else coarse).transferred_to(g)
            history.append(problem.solve_on(g, initial, tol=tol))
            if history[-1].touches_edge():
                break
            if len(history) >= 3:
                extrapolated, estimate = error_estimate(history)
                if estimate <= tol:
                    return history, extrapolated, estimate
                # Out of reach: at the second-order rate the estimate would need more
                # cells than the largest grid, on two grids in a row (one can be inflated
                # by the grid-to-grid scatter). Stop now rather than after minutes on
                # 256^2 and 384^2 (a sphere near its equator, tol far below 1e-5).
                needed = cells * np.sqrt(estimate / tol)
                strikes = strikes + 1 if needed > _OUT_OF_REACH * AUTO_GRID_SEQUENCE[-1] else 0
                if strikes >= 2:
                    raise ConvergenceError(
                        f"tol={tol:g} is out of reach: error estimate {estimate:.3g} on "
                        f"{cells} x {cells} cells, which at the second-order rate needs "
                        f"about {needed:.0f} cells per side, beyond the largest grid "
                        f"({AUTO_GRID_SEQUENCE[-1]}); loosen tol, or see the validity "
                        f"warning of {problem.tip.label()} at h/d = {problem.h_over_d:g}")
        else:
            raise ConvergenceError(
                f"tol={tol:g} not met: error estimate {estimate:.3g} on "
                f"{AUTO_GRID_SEQUENCE[-1]} x {AUTO_GRID_SEQUENCE[-1]} cells"
            )
        half_width *= 1.15
    raise ConvergenceError(
        f"the contact keeps reaching the domain edge (half-width {half_width:.3g})")


def _solve_fixed(problem: ContactProblem, target: Grid) -> tuple[list[GridSolution], float,
                                                                 float]:
    """Solve on ``target`` and two coarser grids on its domain (n/2 and 3n/4)."""
    history: list[GridSolution] = []
    coarser = sorted({max(4, 2 * round(target.cells / 4)),
                      max(4, 2 * round(3 * target.cells / 8))})
    for cells in coarser + [target.cells]:
        g = Grid(cells, target.half_width)
        initial = history[-1].transferred_to(g) if history else None
        history.append(problem.solve_on(g, initial))
    if history[-1].touches_edge():
        raise ConvergenceError(
            f"contact reaches the edge of the domain [-{target.half_width:g}, "
            f"{target.half_width:g}]^2 at h/d = {problem.h_over_d:g}: the result would be a "
            "truncated contact; use grid='auto'"
        )
    check_resolution(history[-1])
    extrapolated, estimate = error_estimate(history)
    return history, extrapolated, estimate


def solve(
    tip: Any,
    h_over_d: float,
    poisson: float | None = None,
    *,
    tangential: bool = True,
    grid: Any = "auto",
    tol: float = 1e-4,
    operator: str = "fft",
    inner: str = "auto",
    substrate: Any = None,
    fft_backend: str = "numpy",
) -> ContactSolution:
    """Solve the dimensionless contact problem (eq. 15).

    Parameters
    ----------
    tip : Tip or str
        E.g. ``BluntedBerkovich()``, ``Paraboloid()`` or a name such as ``"cone:70.3"``.
    h_over_d : float
        Depth over the tip's length parameter (the bluntness ``d``; the radius for a
        paraboloid or sphere). Enters only the TD term (and exact caps).
    poisson : float, optional
        Poisson ratio of the sample, ``-1 < nu <= 0.5`` (or give ``substrate``).
    tangential : bool
        Couple the tangential displacements (the refined model); False gives the model
        "without TD".
    grid : "auto", "paper", int or Grid
        "auto" refines a domain fitted to the contact until ``error_estimate <= tol``;
        "paper" is the paper's Omega0 = [-6, 6]^2 with 32 x 32 cells; an int is a cell
        count on a fitted domain (at most
        :data:`~nanoindent_ase.validation.MAX_GRID_CELLS`); a
        :class:`~nanoindent_ase.bem.Grid` is used as given.
    tol : float
        Relative tolerance on ``P0`` for ``grid="auto"``.
    operator : {"fft", "dense"}
        How the operator is applied (same numbers to round-off).
    inner : {"auto", "direct", "cg", "gmres", "bicgstab"}
        Linear solver inside the Newton iteration.
    substrate : Substrate, optional
        ``Substrate.isotropic(poisson)`` (what ``poisson`` alone gives) or
        ``Substrate.anisotropic(voigt_GPa, surface_normal=(0, 0, 1), tip_azimuth_deg=0)``:
        a crystal face, whose normal and TD coupling kernels come from its surface Green's
        tensor. Its P0 is scaled by the face's Vlassak-Nix modulus ``M``: eq. 17 with
        ``1/lambda = pi M`` (see :mod:`nanoindent_ase.model.substrate`, also for the
        orientation convention). Keep the object to reuse its cached kernels.
    fft_backend : {"numpy", "pyfftw", "pyfftw-measure"}
        Transforms of the FFT operator: numpy's (default) or planned FFTW ones
        (``pip install nanoindent-ase[fftw]``; see :mod:`nanoindent_ase.bem.transforms`).
        The same P0 to round-off.

    Returns
    -------
    ContactSolution

    Raises
    ------
    ValueError
        Invalid Poisson ratio, depth, tolerance or grid, a depth the tip cannot reach (a
        sphere deeper than its radius), or a grid too coarse for the contact.
    ConvergenceError
        The Newton iteration did not converge, ``tol`` was not met on the finest grid, or
        the contact reaches the domain edge on a fixed grid.
    """
    start = time.perf_counter()
    tip = as_tip(tip)
    h_over_d = check_h_over_d(h_over_d)
    medium = as_substrate(substrate, poisson)
    tangential = as_bool(tangential, "tangential")
    tol = check_tol(tol)
    refusal = tip.depth_limit_error(h_over_d)
    if refusal:
        raise ValueError(refusal)
    spec = parse_grid(grid)
    message = tip.validity_warning(h_over_d)
    if message:
        warnings.warn(message, ModelValidityWarning, stacklevel=2)
    problem = ContactProblem.create(tip, h_over_d, tangential=tangential, operator=operator,
                                    inner=inner, substrate=medium, fft_backend=fft_backend)
    if spec == "auto":
        half_width, coarse = problem.fitted_domain()
        history, extrapolated, estimate = refine(problem, tol, half_width, coarse)
    else:
        if spec == "paper":
            target = PAPER_GRID
        elif isinstance(spec, Grid):
            target = spec
        else:
            assert isinstance(spec, int)
            target = Grid(spec, problem.fitted_domain()[0])
        history, extrapolated, estimate = _solve_fixed(problem, target)
    return build_solution(
        tip, h_over_d, medium, tangential, history[-1], history, extrapolated, estimate,
        time.perf_counter() - start, operator,
    )
