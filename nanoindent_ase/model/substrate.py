"""The half-space under the tip: isotropic (a Poisson ratio) or an oriented crystal face.

``Substrate.isotropic(poisson)`` is the paper's model. ``Substrate.anisotropic(voigt_GPa,
surface_normal, tip_azimuth_deg)`` is a crystal: the normal and the two TD coupling kernels
come from its surface Green's tensor (:mod:`nanoindent_ase.bem.green`,
:mod:`nanoindent_ase.bem.anisotropic`).

Nondimensionalisation
---------------------
Eq. 15 keeps its form with ``lambda = 1/(pi M)``, ``M = 2/<G_33>_phi`` the Vlassak-Nix
indentation modulus of the face: the load is eq. 17 with ``E/(1 - nu^2)`` replaced by ``M``,
``P = sqrt(2 d) pi M P0 h^(3/2)`` (before the indenter's compliance). For an isotropic
tensor ``M = E/(1 - nu^2)`` and every kernel equals the paper's, so P0 is today's. For a
paraboloid without TD on a crystal, P0 differs from Hertz's only by the non-circular
contact (the normal kernel's angular variation).

Orientation convention
----------------------
``voigt_GPa`` is the stiffness in a Cartesian crystal frame (for a cubic crystal the cube
axes, so ``surface_normal`` equals the Miller indices of the face; for other lattices give
the Cartesian normal in the frame of the matrix). On the face, the reference direction
``e1`` is the projection of the first of [100], [010], [001] least aligned with the normal:
[100] on (001) and on (011), [2 -1 -1]/sqrt(6) on (111); ``e2 = n x e1``. The tip's x1
axis lies at ``tip_azimuth_deg`` from ``e1``, counter-clockwise about the outward normal
(seen from the indenter). A Berkovich tip (``BluntedBerkovich(orientation=0)``) has its
first face normal along x1, so at ``tip_azimuth_deg = 0`` the first face normal points
along [100] on (001) and (011), and along [2 -1 -1] on (111).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..bem.anisotropic import AnisotropicKernels
from ..bem.green import SurfaceGreen
from ..validation import as_float, check_poisson, check_vector3

__all__ = ["Substrate", "as_substrate", "AnisotropicP0", "anisotropic_P0", "substrate_P0"]


@dataclass(frozen=True)
class Substrate:
    """An isotropic or an anisotropic (oriented crystal) half-space.

    Build with :meth:`isotropic` or :meth:`anisotropic`. An anisotropic substrate holds
    its kernels (:attr:`kernels`), which cache the cell tables of every grid served: keep
    the object to reuse them across solves (``kernels.clear_cache()`` frees them).

    Attributes
    ----------
    kind : {"isotropic", "anisotropic"}
    poisson : float or None
        Poisson ratio (isotropic only).
    voigt_GPa : ndarray (6, 6) or None
        Stiffness in the crystal frame (anisotropic only).
    surface_normal : tuple of 3 floats
    tip_azimuth_deg : float
    """

    kind: str
    poisson: float | None = None
    voigt_GPa: np.ndarray | None = field(default=None, repr=False)
    surface_normal: tuple = (0.0, 0.0, 1.0)
    tip_azimuth_deg: float = 0.0
    kernels: AnisotropicKernels | None = field(default=None, init=False, repr=False,
                                               compare=False)

    def __post_init__(self):
        if self.kind == "isotropic":
            object.__setattr__(self, "poisson", check_poisson(self.poisson))
            return
        if self.kind != "anisotropic":
            raise ValueError(f"substrate kind must be 'isotropic' or 'anisotropic', "
                             f"got {self.kind!r}")
        normal = tuple(float(c) for c in check_vector3(self.surface_normal,
                                                        "surface_normal"))
        object.__setattr__(self, "surface_normal", normal)
        azimuth = as_float(self.tip_azimuth_deg, "tip_azimuth_deg")
        object.__setattr__(self, "tip_azimuth_deg", azimuth)
        green = SurfaceGreen(self.voigt_GPa, normal, azimuth)  # validates the matrix
        object.__setattr__(self, "voigt_GPa", green.voigt_GPa)
        object.__setattr__(self, "kernels", AnisotropicKernels(green))

    @classmethod
    def isotropic(cls, poisson: Any) -> Substrate:
        """The paper's isotropic half-space with Poisson ratio ``poisson``."""
        return cls("isotropic", poisson=poisson)

    @classmethod
    def anisotropic(cls, voigt_GPa: Any, surface_normal: Any = (0.0, 0.0, 1.0),
                    tip_azimuth_deg: Any = 0.0) -> Substrate:
        """A crystal face: 6x6 Voigt stiffness (GPa, crystal frame), outward normal in the
        crystal frame, tip azimuth in degrees (see the module's orientation convention)."""
        return cls("anisotropic", voigt_GPa=voigt_GPa, surface_normal=surface_normal,
                   tip_azimuth_deg=tip_azimuth_deg)

    @property
    def is_anisotropic(self) -> bool:
        return self.kind == "anisotropic"

    @property
    def modulus_GPa(self) -> float | None:
        """Vlassak-Nix indentation modulus of the face (the load scale), or None."""
        return None if self.kernels is None else self.kernels.modulus_GPa

    def rotated(self, tip_azimuth_deg: Any) -> Substrate:
        """The same face with the tip at another azimuth."""
        if not self.is_anisotropic:
            return self
        return Substrate.anisotropic(self.voigt_GPa, self.surface_normal, tip_azimuth_deg)

    def to_dict(self) -> dict:
        """JSON-clean description (the kernels are rebuilt on loading)."""
        if not self.is_anisotropic:
            return {"kind": "isotropic", "poisson": self.poisson}
        assert self.voigt_GPa is not None
        return {"kind": "anisotropic", "voigt_GPa": self.voigt_GPa.tolist(),
                "surface_normal": list(self.surface_normal),
                "tip_azimuth_deg": self.tip_azimuth_deg,
                "modulus_GPa": self.modulus_GPa}

    @classmethod
    def from_dict(cls, data: dict) -> Substrate:
        if data.get("kind") == "isotropic":
            return cls.isotropic(data["poisson"])
        if data.get("kind") == "anisotropic":
            return cls.anisotropic(data["voigt_GPa"], data["surface_normal"],
                                   data["tip_azimuth_deg"])
        raise ValueError(f"substrate dict needs kind 'isotropic' or 'anisotropic', "
                         f"got {data.get('kind')!r}")


def as_substrate(substrate: Any, poisson: Any = None) -> Substrate:
    """A Substrate from ``substrate`` (a Substrate, or None for ``isotropic(poisson)``)."""
    if substrate is None:
        if poisson is None:
            raise ValueError("give a Poisson ratio or a substrate")
        return Substrate.isotropic(poisson)
    if not isinstance(substrate, Substrate):
        raise ValueError(f"substrate must be a Substrate (Substrate.isotropic or "
                         f"Substrate.anisotropic), got {type(substrate).__name__}")
    if poisson is not None and substrate.is_anisotropic:
        raise ValueError("give either a Poisson ratio or an anisotropic substrate, not both")
    if poisson is not None and check_poisson(poisson) != substrate.poisson:
        raise ValueError(f"poisson={poisson!r} contradicts the substrate's "
                         f"{substrate.poisson!r}")
    return substrate


@dataclass(frozen=True)
class AnisotropicP0:
    """P0 of a tip on a crystal face by the refined model, against the isotropic
    approximation (the face's Vlassak-Nix modulus for the load, the isotropic Poisson
    ratio ``poisson`` for the TD term), on one grid.

    All P0 share the scale ``1/lambda = pi M`` (eq. 17 with ``E/(1 - nu^2) -> M``), so their
    ratios are ratios of loads at equal depth.

    Attributes
    ----------
    P0_td, P0_no_td : float
        Anisotropic kernels, with and without TD.
    P0_iso_td, P0_iso_no_td : float
        Isotropic kernels at ``poisson``, with and without TD.
    model_error : float
        ``P0_td / P0_iso_td - 1``: the error of the isotropic approximation (VN modulus
        plus the isotropic TD term), the difference results report.
    no_td_effect : float
        ``P0_no_td / P0_iso_no_td - 1``: the non-circular contact's effect alone.
    error_estimate : float
        Largest grid-refinement estimate of the four solutions (each P0; in the ratios
        the discretisation errors largely cancel, since all four share the grid).
    """

    modulus_GPa: float
    poisson: float
    surface_normal: tuple
    tip_azimuth_deg: float
    tip: str
    h_over_d: float
    P0_td: float
    P0_no_td: float
    P0_iso_td: float
    P0_iso_no_td: float
    error_estimate: float
    cells: int
    half_width: float

    @property
    def model_error(self) -> float:
        return self.P0_td / self.P0_iso_td - 1.0

    @property
    def no_td_effect(self) -> float:
        return self.P0_no_td / self.P0_iso_no_td - 1.0

    def to_dict(self) -> dict:
        data = {name: getattr(self, name) for name in self.__dataclass_fields__}
        data["surface_normal"] = list(self.surface_normal)
        data["model_error"] = self.model_error
        data["no_td_effect"] = self.no_td_effect
        return data

    @classmethod
    def from_dict(cls, data: dict) -> AnisotropicP0:
        values = {name: data[name] for name in cls.__dataclass_fields__}
        values["surface_normal"] = tuple(values["surface_normal"])
        return cls(**values)


def anisotropic_P0(voigt_GPa: Any, tip: Any = "berkovich", h_over_d: float = 1.0, *,
                   poisson: float, surface_normal: Any = (0.0, 0.0, 1.0),
                   tip_azimuth_deg: float = 0.0, grid: Any = 64,
                   substrate: Substrate | None = None) -> AnisotropicP0:
    """P0 with and without TD on a crystal face, and the isotropic approximation's.

    Parameters
    ----------
    voigt_GPa : array_like (6, 6)
        Stiffness in the crystal frame (GPa); ignored when ``substrate`` is given.
    tip : Tip or str
    h_over_d : float
    poisson : float
        The isotropic approximation's Poisson ratio (e.g. the Voigt-Reuss-Hill one).
    surface_normal, tip_azimuth_deg :
        The face and the tip's azimuth (see the module's orientation convention).
    grid : int or Grid
        Cells per side of the one grid all four problems are solved on (its domain fitted
        to the largest of their contacts), or a Grid.
    substrate : Substrate, optional
        An anisotropic substrate already built (reuses its cached kernels).

    Returns
    -------
    AnisotropicP0
    """
    from ..bem import Grid
    from ..tips import as_tip
    from .problem import ContactProblem
    from .refinement import _solve_fixed, parse_grid

    medium = substrate if substrate is not None else Substrate.anisotropic(
        voigt_GPa, surface_normal, tip_azimuth_deg)
    if not medium.is_anisotropic:
        raise ValueError("anisotropic_P0 needs an anisotropic substrate")
    nu = check_poisson(poisson)
    tip = as_tip(tip)
    spec = parse_grid(grid)
    problems = [ContactProblem.create(tip, h_over_d, tangential=td, substrate=s)
                for s in (medium, Substrate.isotropic(nu)) for td in (True, False)]
    if isinstance(spec, Grid):
        target = spec
    elif isinstance(spec, int):
        target = Grid(spec, max(p.fitted_domain()[0] for p in problems))
    else:
        raise ValueError(f"grid must be a cell count or a Grid, got {grid!r}")
    results = [_solve_fixed(p, target) for p in problems]
    P0 = [history[-1].P0 for history, _, _ in results]
    return AnisotropicP0(
        modulus_GPa=float(medium.modulus_GPa or 0.0), poisson=nu,
        surface_normal=medium.surface_normal, tip_azimuth_deg=medium.tip_azimuth_deg,
        tip=tip.label(), h_over_d=float(h_over_d), P0_td=P0[0], P0_no_td=P0[1],
        P0_iso_td=P0[2], P0_iso_no_td=P0[3],
        error_estimate=float(max(estimate for _, _, estimate in results)),
        cells=target.cells, half_width=target.half_width)


def substrate_P0(tip: Any, h_over_d: Any, substrate: Substrate, *, tangential: bool = True,
                 tol: float = 1e-4, nodes: int = 9) -> tuple[np.ndarray, np.ndarray]:
    """``(P0, dP0/d(h/d))`` at the depths ``h_over_d`` on ``substrate``, ready for
    :func:`~nanoindent_ase.model.load_and_stiffness` (``p0=`` arrays).

    One continuation sweep (:func:`~nanoindent_ase.model.solve_sweep`) over ``nodes``
    depths spaced geometrically from the shallowest to the deepest requested, a cubic
    spline in ``ln(h/d)`` through them (a single depth: a central difference of +-1 %).
    On a crystal, the load is eq. 17 with ``1/lambda = pi E*`` and the reduced modulus
    ``1/E* = 1/M + (1 - nu_i^2)/E_i``, ``M = substrate.modulus_GPa``.
    """
    from scipy.interpolate import CubicSpline

    from .sweep import solve_sweep

    h = np.asarray(h_over_d, dtype=float)
    flat = h.ravel()
    if flat.size == 0 or not np.all(np.isfinite(flat)) or np.any(flat <= 0):
        raise ValueError("h_over_d must hold positive, finite depths")
    lo, hi = float(flat.min()), float(flat.max())
    if hi <= lo * (1 + 1e-9):
        grid_h = np.array([lo / 1.01, lo, lo * 1.01])
    else:
        grid_h = np.geomspace(lo, hi, max(int(nodes), 4))
    sweep = solve_sweep(tip, grid_h, tangential=tangential, tol=tol, substrate=substrate)
    spline = CubicSpline(np.log(grid_h), sweep.P0)
    log_h = np.log(flat)
    P0 = spline(log_h).reshape(h.shape)
    dP0 = (spline(log_h, 1) / flat).reshape(h.shape)
    return P0, dP0
