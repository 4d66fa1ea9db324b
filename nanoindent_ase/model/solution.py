"""The solution of eq. 15 at one depth: pressure, displacements, profiles, diagnostics."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..bem import FFTOperator
from ..tips import Tip
from .problem import GridSolution, td_epsilon
from .substrate import Substrate

__all__ = ["ContactSolution", "SurfaceProfile", "build_solution"]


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
    poisson : float or None
        The isotropic substrate's Poisson ratio; None on a crystal (see ``substrate``).
    substrate : Substrate or None
        The crystal face solved on (None for the isotropic half-space). Its P0 is scaled
        by the face's Vlassak-Nix modulus, ``1/lambda = pi M``.
    """

    tip: Tip
    h_over_d: float
    poisson: float | None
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
    substrate: Substrate | None = field(default=None, repr=False, compare=False)

    def counterpart(self) -> ContactSolution:
        """The same problem in the other model (without TD for a TD solution, and the
        reverse), solved on the same number of cells: what a tip's ``family_report``
        compares against."""
        from .refinement import solve  # the solver builds solutions: imported on use

        if self.substrate is not None and self.substrate.is_anisotropic:
            return solve(self.tip, self.h_over_d, tangential=not self.tangential,
                         grid=self.cells, substrate=self.substrate)
        return solve(self.tip, self.h_over_d, self.poisson, tangential=not self.tangential,
                     grid=self.cells)

    @property
    def contact_radius(self) -> float:
        """Radius of the circle with the contact's area (units of ``L``)."""
        return float(np.sqrt(self.contact_area / np.pi))

    def to_dict(self) -> dict:
        """JSON-clean scalars (the fields are left out; see :meth:`summary`)."""
        return self.summary()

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
            **({"substrate": self.substrate.to_dict()}
               if self.substrate is not None and self.substrate.is_anisotropic else {}),
        }


    def report(self) -> str:
        """A human-readable summary of :meth:`summary`."""
        nu = "crystal face" if self.poisson is None else f"nu = {self.poisson:g}"
        model = "with TD" if self.tangential else "without TD"
        status = "converged" if self.converged else "NOT converged"
        return (
            f"{self.tip.label()} at h/d = {self.h_over_d:g}, {nu}, {model}: "
            f"P0 = {self.P0:.8g} (error estimate {self.error_estimate:.2g}, extrapolated "
            f"{self.P0_extrapolated:.8g}), contact area {self.contact_area:.6g}; "
            f"{self.method} on {self.cells} x {self.cells} cells (grids "
            f"{', '.join(map(str, self.grids))}), {status} in {self.iterations} Newton "
            f"iterations, {self.seconds:.3g} s"
        )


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


def build_solution(tip: Tip, h_over_d: float, nu: Any, tangential: bool, final: GridSolution,
                   history: list[GridSolution], extrapolated: float, estimate: float,
                   seconds: float, operator_kind: str) -> ContactSolution:
    """The :class:`ContactSolution` of the finest grid: fields, profiles, diagnostics.

    ``nu``: the Poisson ratio or a :class:`~.substrate.Substrate`.
    """
    substrate = nu if isinstance(nu, Substrate) else Substrate.isotropic(nu)
    kernels = substrate.kernels
    nu = substrate.poisson
    grid = final.grid
    pressure = np.maximum(final.v, 0.0)
    contact = pressure > 0
    x, y = grid.mesh()
    # w/h and eq. 16 (a crystal's tangential tables carry the TD strength themselves): the
    # solver's parts of K max(v, 0) where it kept all three convolutions (a TD solve)
    if final.parts is not None and len(final.parts) == 3:
        normal_displacement, gx, gy = final.parts
    else:
        normal_displacement, gx, gy = FFTOperator(grid, kernels=kernels).convolutions(pressure)
    eps_physical = 1.0 if nu is None else td_epsilon(nu)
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
        substrate=substrate if substrate.is_anisotropic else None,
    )
