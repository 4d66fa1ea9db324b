"""Self-similar tips: ideal (sharp) regular pyramids.

A regular pyramid with ``n`` faces and face angle ``theta`` (axis to face) has the gap
``f = r cos(dphi) cot(theta)``, ``dphi`` the azimuth from the nearest face normal: each
face is the plane ``f = (x cos(phi_k) + y sin(phi_k)) cot(theta)`` with ``phi_k`` its
normal's azimuth, and the gap is the largest of these planes.

Non-dimensionalisation (no length parameter): ``L = h tan(theta)``, the inradius of the
pyramid's cross-section at depth ``h``. Then ``f0 = f/h = r0 cos(dphi)`` and
``h/L = cot(theta)`` do not depend on ``h``: the dimensionless problem, ``P0`` and the
contact area ``A0`` (units of ``L^2``) are universal numbers of the tip and the Poisson
ratio. With ``P = h L P0 / lambda`` and ``lambda = 1/(pi E*)``,

    P = C E* h^2,   C = pi tan(theta) P0,   A = A0 tan(theta)^2 h^2.

The same convention for a cone of half-angle ``psi`` (``L = h tan(psi)``, ``f0 = r0``)
gives Sneddon's ``P0 = 2/pi^2`` without TD (see :mod:`.cone`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..validation import as_float, as_int
from .base import Tip

__all__ = [
    "Pyramid", "SelfSimilarReport", "face_azimuth", "BERKOVICH_FACE_ANGLE_DEG",
    "VICKERS_FACE_ANGLE_DEG", "CUBE_CORNER_FACE_ANGLE_DEG",
]

#: Axis-to-face angles in degrees.
BERKOVICH_FACE_ANGLE_DEG = 65.3
VICKERS_FACE_ANGLE_DEG = 68.0
CUBE_CORNER_FACE_ANGLE_DEG = 35.26


def face_azimuth(x, y, faces: int, orientation_deg: float):
    """Azimuth ``dphi`` from the nearest face normal and that normal's azimuth ``phi_k``.

    The first face normal points at ``orientation_deg`` from the x1 axis, the others
    follow every ``360/faces`` degrees. ``dphi`` lies in ``[-pi/faces, pi/faces)``.
    """
    sector = 2.0 * np.pi / faces
    phi = np.arctan2(y, x) - np.radians(orientation_deg)
    shifted = phi + sector / 2.0
    dphi = shifted % sector - sector / 2.0
    normal = np.floor(shifted / sector) * sector + np.radians(orientation_deg)
    return dphi, normal


class SelfSimilarReport:
    """Mixin: the universal numbers of a self-similar tip for ``nanoindent solve --json``.

    Subclasses define ``tan_length()`` (``L/h``). ``family_report`` returns ``P0``, the
    ``contact_area`` ``A0`` (the solution's, units of ``L^2``; the true projected area of
    the contact region, counted in cells), ``C = P/(E* h^2)``, ``A/h^2``, ``beta_star``
    (BAS factor of the solution's own model, with the true area) and two correction
    factors of the refined model over the model without TD:

    - ``gamma``: stiffness ratio at the same depth, ``S_td / S_notd = P0_td / P0_notd``
      (for a self-similar tip ``S = 2 P / h``). This is what Hay, Bolshakov and Pharr's
      formula reproduces (to 0.1 % for the 70.3 deg cone, see tests/test_tips_solutions.py);
    - ``gamma_equal_area``: the same at equal true contact area,
      ``(P0_td / sqrt(A0_td)) / (P0_notd / sqrt(A0_notd))`` -- smaller, because the
      TD contact region is larger at a given depth.

    The missing model (no-TD for a TD solution, or the reverse) is solved on the same
    number of cells.
    """

    has_length_parameter = False
    length_exponent: float | None = 1.0  # L = h tan(theta)

    def tan_length(self) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def _angle_label(self) -> str:  # pragma: no cover - abstract
        raise NotImplementedError

    def depth_over_length(self, h_over_d):
        return 1.0 / self.tan_length()

    def characteristic_length_nm(self, bluntness_nm):
        return None

    def load_constant(self, P0: float) -> float:
        """``C`` in ``P = C E* h^2`` from ``P0``."""
        return float(np.pi * self.tan_length() * P0)

    def bas_factor(self, P0: float, contact_area: float) -> float:
        """``beta* = S sqrt(pi) / (2 E* sqrt(A))`` with ``S = dP/dh = 2 C E* h``.

        In the plane's units this is ``pi^1.5 P0 / sqrt(A0)`` (1 for Sneddon's cone).
        """
        return float(np.pi ** 1.5 * P0 / np.sqrt(contact_area))

    def family_report(self, solution, *, other=None) -> dict:
        """The universal numbers from ``solution`` and ``other``, the same problem in the
        other model (TD / without TD). Without ``other``, ``solution.counterpart()`` (the
        model layer's solution object solves it; the tips never call the solver)."""
        if other is None:
            other = solution.counterpart()
        td, notd = (solution, other) if solution.tangential else (other, solution)
        gamma = td.P0 / notd.P0
        equal_area = gamma * np.sqrt(notd.contact_area / td.contact_area)
        t = self.tan_length()
        return {
            "P0": float(solution.P0),
            "contact_area": float(solution.contact_area),
            "gamma": float(gamma),
            "gamma_equal_area": float(equal_area),
            "load_constant_C": self.load_constant(solution.P0),
            "contact_area_over_h2": float(solution.contact_area * t * t),
            "beta_star": self.bas_factor(solution.P0, solution.contact_area),
            "length_unit": f"L = h tan({self._angle_label()} deg)",
        }


@dataclass(frozen=True)
class Pyramid(SelfSimilarReport, Tip):
    """Ideal regular pyramid: ``faces`` planar faces at ``face_angle`` (deg) to the axis.

    Plane units: ``L = h tan(face_angle)``, so ``f0 = r0 cos(dphi)`` and the TD coupling
    is ``eps cot(face_angle)`` times the face normal (the gradient has a kink on the
    edges; each point takes its own face's gradient).

    Parameters
    ----------
    faces : int
        Number of faces (3 for Berkovich and cube corner, 4 for Vickers).
    face_angle : float
        Axis-to-face angle in degrees.
    orientation : float
        Azimuth in degrees of the first face normal from the x1 axis.
    """

    faces: int = 3
    face_angle: float = BERKOVICH_FACE_ANGLE_DEG
    orientation: float = 0.0
    name = "pyramid"

    def __post_init__(self):
        object.__setattr__(self, "faces", as_int(self.faces, "faces", minimum=3))
        object.__setattr__(self, "face_angle", as_float(self.face_angle, "face_angle"))
        object.__setattr__(self, "orientation", as_float(self.orientation, "orientation"))
        if not (0.0 < self.face_angle < 90.0):
            raise ValueError(f"face_angle must be between 0 and 90 degrees, got {self.face_angle}")

    @property
    def symmetry_order(self) -> int:  # type: ignore[override]  # from the faces
        return int(self.faces)

    @classmethod
    def berkovich(cls, orientation: float = 0.0) -> "Pyramid":
        return cls(3, BERKOVICH_FACE_ANGLE_DEG, orientation)

    @classmethod
    def vickers(cls, orientation: float = 0.0) -> "Pyramid":
        return cls(4, VICKERS_FACE_ANGLE_DEG, orientation)

    @classmethod
    def cube_corner(cls, orientation: float = 0.0) -> "Pyramid":
        return cls(3, CUBE_CORNER_FACE_ANGLE_DEG, orientation)

    def tan_length(self) -> float:
        return float(np.tan(np.radians(self.face_angle)))

    def _angle_label(self) -> str:
        return f"{self.face_angle:g}"

    def equivalent_cone_angle(self) -> float:
        """Half-angle (deg) of the cone with the same cross-section area at each depth:
        ``pi tan(psi)^2 = n tan(pi/n) tan(theta)^2`` (70.3 deg for Berkovich)."""
        n = self.faces
        return float(np.degrees(np.arctan(
            self.tan_length() * np.sqrt(n * np.tan(np.pi / n) / np.pi))))

    def gap(self, x0, y0, h_over_d=1.0):
        dphi, _ = face_azimuth(x0, y0, self.faces, self.orientation)
        return np.hypot(x0, y0) * np.cos(dphi)

    def gap_gradient(self, x0, y0, h_over_d=1.0):
        _, normal = face_azimuth(x0, y0, self.faces, self.orientation)
        return np.cos(normal) * np.ones_like(x0), np.sin(normal) * np.ones_like(y0)

    def overlap_radius(self, h_over_d=1.0):
        return float(1.0 / np.cos(np.pi / self.faces))  # the edges reach furthest

    def label(self) -> str:
        known = {(3, BERKOVICH_FACE_ANGLE_DEG): "berkovich-ideal",
                 (4, VICKERS_FACE_ANGLE_DEG): "vickers",
                 (3, CUBE_CORNER_FACE_ANGLE_DEG): "cube-corner"}
        return known.get((int(self.faces), float(self.face_angle)),
                         f"pyramid:{self.faces}:{self.face_angle:g}")
