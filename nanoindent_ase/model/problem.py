"""Eq. 15 discretised: what a tip gives the BEM core on one grid, and one solve there.

A :class:`ContactProblem` is the dimensionless problem of one tip at one depth ``h/d``
with TD strength ``eps = (1 - 2 nu)/(2 (1 - nu))`` (0 without TD). On a
:class:`~nanoindent_ase.bem.Grid` it gives the right-hand side ``1 - f0``, the TD coupling
``t = eps (h/L) grad0 f0``, the operator, and solves there (:meth:`ContactProblem.solve_on`,
a :class:`GridSolution`); :meth:`ContactProblem.fitted_domain` finds a square that holds
the contact. The grid refinement (:mod:`.refinement`) and the sweep over depths
(:mod:`.sweep`) are built from these pieces.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..bem import (
    OPERATOR_KINDS,
    ConvergenceError,
    Grid,
    NewtonReport,
    check_fft_backend,
    make_operator,
    solve_contact_parts,
    transfer,
)
from ..tips import Tip, as_tip, check_h_over_d
from ..validation import as_bool, as_float, check_poisson
from .substrate import as_substrate

__all__ = [
    "ContactProblem", "GridSolution", "ModelValidityWarning", "td_epsilon",
    "newton_tolerances", "COARSE_CELLS",
]

#: Cells per side of the coarse solve that fits the domain to the contact.
COARSE_CELLS = 24

Fields = tuple[np.ndarray, "tuple[np.ndarray, np.ndarray] | None"]


class ModelValidityWarning(UserWarning):
    """The requested state lies outside the model's validity range."""


def td_epsilon(poisson: Any) -> float:
    """``eps = (1 - 2 nu) / (2 (1 - nu))``, the strength of the tangential displacements."""
    nu = check_poisson(poisson)
    return (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu))


def newton_tolerances(tol: float | None) -> dict:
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


def _cold_start(rhs: np.ndarray) -> np.ndarray:
    """A first ``v`` without a neighbouring solution: positive where ``1 - f0 > 0.4``.

    The contact is smaller than the undeformed overlap ``1 - f0 > 0`` (the solver's
    default start): Hertz's has ``f0 < 1/2``, a cone's ``f0 < 2/pi``. Starting between
    the two (with a pressure near Hertz's peak, 0.29) the coarse solve that fits the
    domain needs 3-4 Newton and 8-14 Krylov iterations instead of 5-6 and 19-21, to the
    same contact (blunted Berkovich, exact tip, paraboloid, cone, sphere).
    """
    return 0.6 * (rhs - 0.4)


@dataclass(frozen=True)
class GridSolution:
    """The solution ``v`` of eq. 15 on one grid (``max(v, 0)`` the pressure) and its P0.

    Attributes
    ----------
    grid : Grid
    v : ndarray
    P0 : float
        ``sum max(v, 0) * cell area``.
    report : NewtonReport
    parts : tuple of ndarray or None
        The operator's parts of ``K max(v, 0)`` (:meth:`~nanoindent_ase.bem.FFTOperator.
        parts`: the normal and, with TD, the tangential convolutions of the pressure), which
        the next depth of a sweep and the solution's displacements (eq. 16) reuse.
    """

    grid: Grid
    v: np.ndarray
    P0: float
    report: NewtonReport
    parts: tuple | None = field(default=None, repr=False, compare=False)

    @property
    def contact(self) -> np.ndarray:
        """Cells in contact (``v > 0``)."""
        return self.v > 0

    def touches_edge(self) -> bool:
        """Whether the contact reaches the outermost ring of cells (a truncated contact)."""
        contact = self.contact
        return bool(contact[0].any() or contact[-1].any() or contact[:, 0].any()
                    or contact[:, -1].any())

    def half_extent(self) -> float:
        """Half-width of the smallest centred square that holds the contact cells."""
        contact = self.contact
        x, y = self.grid.mesh()
        if not contact.any():
            raise ConvergenceError(
                "no cell came into contact: the grid does not resolve the tip")
        reach = np.maximum(np.abs(x[contact]), np.abs(y[contact])).max()
        return float(reach + 0.5 * self.grid.spacing)

    def transferred_to(self, grid: Grid) -> np.ndarray:
        """``v`` on another grid (bilinear, in physical coordinates): an initial guess."""
        return transfer(self.v, self.grid, grid)


@dataclass(frozen=True)
class ContactProblem:
    """The dimensionless problem of eq. 15 for one tip and depth, ready to discretise.

    Parameters
    ----------
    tip : Tip
    h_over_d : float
        Depth over the tip's length parameter.
    eps : float
        TD strength ``(1 - 2 nu)/(2 (1 - nu))``; 0 is the model without TD. Use
        :meth:`create` to give a Poisson ratio instead.
    operator : {"fft", "dense"}
    inner : {"auto", "direct", "cg", "gmres", "bicgstab"}
    kernels : AnisotropicKernels or None
        The cell tables of a crystal face (:class:`~nanoindent_ase.bem.anisotropic.
        AnisotropicKernels`, normalised by the Vlassak-Nix modulus), or None for the
        isotropic half-space. Their tangential tables carry the TD strength, so ``eps`` is
        then 1 (TD) or 0 (no TD).
    fft_backend : {"numpy", "pyfftw", "pyfftw-measure"}
        The FFT operator's transforms (:mod:`nanoindent_ase.bem.transforms`): numpy's
        (default) or planned FFTW ones (``pip install nanoindent-ase[fftw]``); the same
        numbers to round-off.
    """

    tip: Tip
    h_over_d: float
    eps: float
    operator: str = "fft"
    inner: str = "auto"
    kernels: Any = None
    fft_backend: str = "numpy"

    def __post_init__(self):
        # Constructed directly (not by create) the fields get the same checks, so a bad
        # value is one line here instead of a failure deep inside the solver.
        if not isinstance(self.tip, Tip):
            raise TypeError(f"ContactProblem needs a Tip, got {self.tip!r} "
                            "(ContactProblem.create takes tip names)")
        object.__setattr__(self, "h_over_d", check_h_over_d(self.h_over_d))
        object.__setattr__(self, "eps", as_float(self.eps, "eps"))
        if self.operator not in OPERATOR_KINDS:
            raise ValueError(f"unknown operator kind {self.operator!r}; choose "
                             f"{' or '.join(map(repr, OPERATOR_KINDS))}")
        object.__setattr__(self, "fft_backend", check_fft_backend(self.fft_backend))

    @classmethod
    def create(cls, tip: Any, h_over_d: Any, poisson: Any = None, *, tangential: bool = True,
               operator: str = "fft", inner: str = "auto",
               substrate: Any = None, fft_backend: str = "numpy") -> ContactProblem:
        """The problem at Poisson ratio ``poisson``, or on ``substrate`` (a
        :class:`~nanoindent_ase.model.substrate.Substrate`); ``tangential=False``: no TD."""
        tangential = as_bool(tangential, "tangential")
        medium = as_substrate(substrate, poisson)
        if medium.is_anisotropic:
            return cls(as_tip(tip), check_h_over_d(h_over_d), 1.0 if tangential else 0.0,
                       operator, inner, medium.kernels, fft_backend)
        eps = td_epsilon(medium.poisson) if tangential else 0.0
        return cls(as_tip(tip), check_h_over_d(h_over_d), eps, operator, inner,
                   fft_backend=fft_backend)

    @property
    def tangential(self) -> bool:
        return self.eps != 0.0

    def at_depth(self, h_over_d: float) -> ContactProblem:
        """The same problem at another depth."""
        return replace(self, h_over_d=float(h_over_d))

    def tip_fields(self, grid: Grid, tangential: bool | None = None) -> Fields:
        """``(1 - f0, grad0 f0 or None)`` at the cell centres: what the tip gives eq. 15.

        ``tangential`` (default: whether this problem has TD) asks for the gradient.
        """
        x, y = grid.mesh()
        if not (self.tangential if tangential is None else tangential):
            return 1.0 - np.asarray(self.tip.gap(x, y, self.h_over_d), dtype=float), None
        f0, (gx, gy) = self.tip.gap_and_gradient(x, y, self.h_over_d)
        rhs = 1.0 - np.asarray(f0, dtype=float)
        return rhs, (np.asarray(gx, dtype=float), np.asarray(gy, dtype=float))

    def rhs(self, grid: Grid) -> np.ndarray:
        """The right-hand side ``1 - f0`` on ``grid``."""
        return self.tip_fields(grid, False)[0]

    def coupling(self, grid: Grid, gradient: tuple[np.ndarray, np.ndarray] | None = None,
                 ) -> tuple[np.ndarray, np.ndarray] | None:
        """The TD coupling vector ``t = eps (h/L) grad0 f0`` on ``grid`` (None without TD).

        ``gradient``: ``grad0 f0`` if already known (from :meth:`tip_fields`).
        """
        if self.eps == 0.0:
            return None
        if gradient is None:
            gradient = self.tip_fields(grid, True)[1]
            assert gradient is not None
        scale = self.eps * self.tip.depth_over_length(self.h_over_d)
        return scale * gradient[0], scale * gradient[1]

    def operator_on(self, grid: Grid, gradient: tuple[np.ndarray, np.ndarray] | None = None):
        """The discrete ``K`` (with the TD coupling) on ``grid``."""
        return make_operator(grid, self.coupling(grid, gradient), self.operator, self.kernels,
                             self.fft_backend)

    def solve_on(self, grid: Grid, initial: np.ndarray | None = None, *,
                 tol: float | None = None, warm_start: bool = False,
                 fields: Fields | None = None, initial_parts: tuple | None = None,
                 operator: Any = None) -> GridSolution:
        """Solve on one grid.

        Parameters
        ----------
        initial : ndarray, optional
            Starting ``v`` on this grid (e.g. :meth:`GridSolution.transferred_to`).
        tol : float, optional
            The requested tolerance on P0; sets the Newton tolerances
            (:func:`newton_tolerances`). None: the solver's defaults.
        warm_start : bool
            ``initial`` is a nearby problem's solution whose active set should hold.
        fields : tuple, optional
            :meth:`tip_fields` on this grid if already known (a sweep reuses them at
            every depth when ``f0`` does not change with depth).
        initial_parts : tuple, optional
            The operator's parts of ``K max(initial, 0)`` (see :attr:`GridSolution.parts`),
            if known: saves the first application of ``K``.
        operator : optional
            :meth:`operator_on` this grid if already built (with ``fields``' gradient).
        """
        if fields is None:
            fields = self.tip_fields(grid)
        rhs, gradient = fields
        if operator is None:
            operator = self.operator_on(grid, gradient)
        inner = "direct" if self.inner == "auto" and self.operator == "dense" else self.inner
        v, report, parts = solve_contact_parts(
            operator, rhs, initial=initial, initial_parts=initial_parts, inner=inner,
            warm_start=warm_start, **newton_tolerances(tol))
        P0 = float(np.maximum(v, 0.0).sum() * grid.cell_area)
        return GridSolution(grid, v, P0, report,
                            parts if getattr(operator, "parts_reusable", False) else None)

    def fitted_domain(self) -> tuple[float, GridSolution]:
        """Half-width of a square that holds the contact with a margin, from a coarse
        solve (returned too: it is the first grid's initial guess).

        The contact is smaller than the undeformed overlap (by about 1/sqrt(2) in radius
        for Hertz), so a domain fitted to it needs half the cells of one fitted to the
        overlap.
        """
        coarse_problem = replace(self, operator="fft", inner="auto")
        half_width = 1.05 * self.tip.overlap_radius(self.h_over_d)
        for _ in range(6):
            grid = Grid(COARSE_CELLS, half_width)
            fields = coarse_problem.tip_fields(grid)
            coarse = coarse_problem.solve_on(grid, _cold_start(fields[0]), tol=1e-4,
                                             fields=fields)
            if not coarse.touches_edge():
                reach = coarse.half_extent()
                # The coarse grid sees the contact's reach to within a cell; finer grids
                # extend it a little along the edges, hence the margin (and the
                # refinement enlarges the domain should a finer grid still reach the edge).
                return min(half_width, 1.06 * reach + 1.5 * coarse.grid.spacing), coarse
            half_width *= 1.3  # TD contacts can spread beyond the undeformed overlap
        raise ConvergenceError(
            f"the contact keeps reaching the domain edge (half-width {half_width:.3g}); "
            "the tip/Poisson ratio combination has no bounded contact here"
        )
