"""Blunted tips of the paper: the Berkovich with a smooth cap (eqs. 1, 5) and the
paraboloid of revolution (the Hertz check of Appendix B).

``BluntedBerkovich(shape="exact")`` replaces the paraboloid cap of eq. 5 by the arcs of
eq. 4 on the cap and joins them to the pyramid faces beyond ``r_c``. Tangency (eq. 1):
in the axial plane at azimuth ``phi`` the face is the line ``f = r cot(gamma) - c`` and
the arc ``f = R - sqrt(R^2 - r^2)`` has slope ``cot(gamma)`` at ``r_c = R cos(gamma)``,
where it has risen ``R (1 - sin(gamma))``; so ``c = r_c cot(gamma) - R (1 - sin(gamma))
= R (1 - sin(gamma)) / sin(gamma) = d`` for every azimuth with ``R = d s``. So the faces
are the ideal pyramid's, ``f = f_ideal - d``: the ideal apex lies a distance ``d`` beyond
the rounded tip (the blunting shortens the tip by ``d``), at depth ``h`` the faces cut the
surface where the ideal pyramid's do at ``h + d``, and the join at ``r_c`` is C^1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..validation import as_float, check_length_nm
from .base import Tip, as_ratio, half_root
from .pyramid import BERKOVICH_FACE_ANGLE_DEG, face_azimuth

__all__ = ["BluntedBerkovich", "Paraboloid", "BERKOVICH_FACE_ANGLE_DEG"]

_SHAPES = ("paraboloid", "exact")
_COUPLINGS = ("paper", "exact")


@dataclass(frozen=True)
class BluntedBerkovich(Tip):
    """Berkovich tip blunted by arcs that join the faces smoothly (paper, Fig. 1, eq. 1).

    On the cap the gap is ``f = r^2 / (2 R)`` (eq. 5) with the arc radius
    ``R = d s(phi)``, ``s = sin(gamma) / (1 - sin(gamma))`` and ``gamma`` the angle between
    the axis and the pyramid's generator in the azimuth of the point,
    ``tan(gamma) = tan(face_angle) / cos(dphi)``, ``dphi`` the azimuth from the nearest face
    normal. So ``s`` runs from 9.93 on a face to 38.3 on an edge.

    In the dimensionless plane of Appendix B (``L = sqrt(2 h d)``) the gap is
    ``f0 = r0^2 / s`` and the TD coupling is ``grad0 f0 = 2 M0 / s``: the paper's kernel
    (eq. 3) takes the radial derivative at fixed ``R`` and omits ``dR/dphi``; this class
    keeps that, so it reproduces the paper.

    Parameters
    ----------
    face_angle : float
        Axis-to-face angle in degrees (65.3 for Berkovich).
    orientation : float
        Azimuth in degrees of the first face normal from the x1 axis; the others follow
        at +-120 deg.
    shape : {"paraboloid", "exact"}
        "paraboloid" (default): the paper's eq. 5, valid while ``h < d``. "exact": the
        arcs of eq. 4 on the cap ``r <= r_c(phi)`` joined smoothly (C^1) to the pyramid
        faces, ``f = r cos(dphi) cot(face_angle) - d`` beyond; valid at any depth.
    coupling : {"paper", "exact"}, optional
        The TD coupling vector. "paper": the radial derivative at fixed ``R`` (eq. 3 and
        Appendix A, which omit ``dR/dphi``; on the faces of the exact shape the face
        gradient). "exact": the full gradient of ``f``, including the azimuthal
        derivative of ``R(phi)``. Defaults to "paper" for ``shape="paraboloid"`` (the
        paper's numbers) and "exact" for ``shape="exact"``.
    """

    face_angle: float = BERKOVICH_FACE_ANGLE_DEG
    orientation: float = 0.0
    shape: str = "paraboloid"
    coupling: str | None = None
    symmetry_order = 3
    name = "berkovich"

    @property
    def gap_depends_on_depth(self) -> bool:  # type: ignore[override]  # from the shape
        # The exact arcs (eq. 4) and faces do not scale with the paraboloid's sqrt(2 h d).
        return self.shape == "exact"

    @property
    def hertzian_loading(self) -> bool:  # type: ignore[override]  # from the shape
        # The paper's paraboloid cap (eq. 5) loads as Hertz; the exact shape turns into
        # the pyramid beyond h ~ d.
        return self.shape == "paraboloid"

    def __post_init__(self):
        object.__setattr__(self, "face_angle", as_float(self.face_angle, "face_angle"))
        object.__setattr__(self, "orientation", as_float(self.orientation, "orientation"))
        if not (0.0 < self.face_angle < 90.0):
            raise ValueError(f"face_angle must be between 0 and 90 degrees, got {self.face_angle}")
        if self.shape not in _SHAPES:
            raise ValueError(f"shape must be one of {_SHAPES}, got {self.shape!r}")
        if self.coupling is None:
            object.__setattr__(self, "coupling",
                               "paper" if self.shape == "paraboloid" else "exact")
        if self.coupling not in _COUPLINGS:
            raise ValueError(f"coupling must be one of {_COUPLINGS}, got {self.coupling!r}")

    def arc_factor(self, x0, y0) -> np.ndarray:
        """``s(M) = R(M)/d`` at the points, from the azimuth alone (eq. 1).

        With ``c = cos(dphi)``, ``T = tan(face_angle)`` and ``tan(gamma) = T / c``:
        ``sin(gamma) = T / sqrt(T^2 + c^2)``, so ``s = sin(gamma) / (1 - sin(gamma))
        = T (sqrt(T^2 + c^2) + T) / c^2``, and ``c`` is the largest of the three face
        normals' cosines, ``max_k (n_k . M) / |M|``: no trigonometric function per point
        (a 128^2 grid 1.4 -> 0.2 ms) and no cancellation in ``1 - sin(gamma)`` (the
        arctangent form's values differ from these by its round-off, up to 6e-15
        relative). At the origin, the azimuth 0 (as ``arctan2(0, 0)``).
        """
        x0 = np.asarray(x0, dtype=float)
        y0 = np.asarray(y0, dtype=float)
        normals = np.radians(self.orientation + np.array([0.0, 120.0, 240.0]))
        cosines, sines = np.cos(normals), np.sin(normals)
        reach = np.maximum(np.maximum(x0 * cosines[0] + y0 * sines[0],  # max_k n_k . M
                                      x0 * cosines[1] + y0 * sines[1]),
                           x0 * cosines[2] + y0 * sines[2])
        radius2 = x0 * x0 + y0 * y0
        origin = radius2 == 0.0
        if np.any(origin):
            reach = np.where(origin, cosines.max(), reach)
            radius2 = np.where(origin, 1.0, radius2)
        c2 = reach * reach / radius2  # cos(dphi)^2
        t = np.tan(np.radians(self.face_angle))
        return t * (np.sqrt(c2 + t * t) + t) / c2

    def _azimuthal(self, x0, y0):
        """``dphi``, the face normal's azimuth, ``gamma``, ``s`` and ``ds/dphi``."""
        dphi, normal = face_azimuth(x0, y0, 3, self.orientation)
        t = np.tan(np.radians(self.face_angle))
        sec = 1.0 / np.cos(dphi)
        gamma = np.arctan(t * sec)
        sin_gamma = np.sin(gamma)
        s = sin_gamma / (1.0 - sin_gamma)
        dgamma = t * sec * np.tan(dphi) / (1.0 + (t * sec) ** 2)
        ds = np.cos(gamma) / (1.0 - sin_gamma) ** 2 * dgamma
        return dphi, normal, gamma, s, ds

    def cap_radius(self, x0, y0, h_over_d) -> np.ndarray:
        """``r_c(phi) = R cos(gamma)`` (eq. 1) in plane units ``sqrt(2 h d)``."""
        _, _, gamma, s, _ = self._azimuthal(x0, y0)
        return s * np.cos(gamma) / np.sqrt(2.0 * float(h_over_d))

    def gap(self, x0, y0, h_over_d):
        if self.shape == "paraboloid":
            return (x0 * x0 + y0 * y0) / self.arc_factor(x0, y0)  # eq. 5, Appendix B units
        delta = float(h_over_d)
        dphi, _, gamma, s, _ = self._azimuthal(x0, y0)
        r0 = np.hypot(x0, y0)
        q = np.minimum(r0 * np.sqrt(2.0 * delta) / s, np.cos(gamma))  # r/R on the cap
        cap = s / delta * q * q / (1.0 + np.sqrt(1.0 - q * q))  # eq. 4 over h, no cancellation
        face = (r0 * np.sqrt(2.0 / delta) * np.cos(dphi) / np.tan(np.radians(self.face_angle))
                - 1.0 / delta)
        return np.where(r0 <= s * np.cos(gamma) / np.sqrt(2.0 * delta), cap, face)

    def gap_and_gradient(self, x0, y0, h_over_d):
        if self.shape == "paraboloid" and self.coupling == "paper":
            s = self.arc_factor(x0, y0)  # eq. 5 and the paper's coupling share s(phi)
            return (x0 * x0 + y0 * y0) / s, (2.0 * x0 / s, 2.0 * y0 / s)
        return super().gap_and_gradient(x0, y0, h_over_d)

    def gap_gradient(self, x0, y0, h_over_d):
        if self.shape == "paraboloid":
            s = self.arc_factor(x0, y0)
            gx, gy = 2.0 * x0 / s, 2.0 * y0 / s  # paper's coupling: M/R, no dR/dphi (eq. 3)
            if self.coupling == "paper":
                return gx, gy
            _, _, _, s, ds = self._azimuthal(x0, y0)
            azimuthal = -(x0 * x0 + y0 * y0) * ds / (s * s)  # d f0/d phi of r0^2/s(phi)
            r2 = np.where(x0 * x0 + y0 * y0 > 0, x0 * x0 + y0 * y0, 1.0)
            return gx - azimuthal * y0 / r2, gy + azimuthal * x0 / r2
        delta = float(h_over_d)
        _, normal, gamma, s, ds = self._azimuthal(x0, y0)
        r0 = np.hypot(x0, y0)
        on_cap = r0 <= s * np.cos(gamma) / np.sqrt(2.0 * delta)
        q = np.minimum(r0 * np.sqrt(2.0 * delta) / s, np.cos(gamma))
        root = np.sqrt(1.0 - q * q)
        radial = np.sqrt(2.0 / delta) * q / root  # d f0 / d r0 on the arc
        # (1/r0) d f0/d phi = (1/r0) (d f0/d s) s'(phi), d f0/d s = (1 - 1/root)/delta
        dfds = -q * q / (root * (1.0 + root)) / delta  # (1 - 1/root)/delta, stably
        azimuthal = dfds * ds if self.coupling == "exact" else 0.0
        safe = np.where(r0 > 0, r0, 1.0)
        cx, cy = x0 / safe, y0 / safe
        cap_x = radial * cx - azimuthal * cy / safe
        cap_y = radial * cy + azimuthal * cx / safe
        slope = np.sqrt(2.0 / delta) / np.tan(np.radians(self.face_angle))
        return (np.where(on_cap, cap_x, slope * np.cos(normal)),
                np.where(on_cap, cap_y, slope * np.sin(normal)))

    length_exponent = 0.5  # L = sqrt(2 h d)

    def depth_over_length(self, h_over_d):
        return as_ratio(half_root(h_over_d))  # h / sqrt(2 h d)

    def overlap_radius(self, h_over_d):
        edge = np.radians(self.orientation + 60.0)
        if self.shape == "paraboloid":
            return float(np.sqrt(self.arc_factor(np.cos(edge), np.sin(edge))))
        # The edges reach furthest (largest gamma and R). Depth in units of d:
        delta = float(h_over_d)
        _, _, gamma, s, _ = self._azimuthal(np.cos(edge), np.sin(edge))
        if delta <= np.sin(gamma):  # the arc rises d sin(gamma) up to r_c
            r = np.sqrt(2.0 * s * delta - delta * delta)  # r^2 = 2 R h - h^2, units of d
        else:
            r = (delta + 1.0) * np.tan(gamma)
        return float(r / np.sqrt(2.0 * delta))

    def validity_warning(self, h_over_d):
        if self.shape == "exact":
            return None
        if h_over_d > 1.0:
            return (
                f"h/d = {h_over_d:.3g} > 1: the paraboloid cap of eq. 5 holds only while the "
                "contact stays on the blunted cap (h < d); use shape='exact'"
            )
        return None

    def label(self) -> str:
        base = "berkovich" if self.shape == "paraboloid" else "berkovich-exact"
        default = "paper" if self.shape == "paraboloid" else "exact"
        return base if self.coupling == default else f"{base}(coupling={self.coupling})"


@dataclass(frozen=True)
class Paraboloid(Tip):
    """Paraboloid of revolution ``f = r^2 / (2 R)``: the Hertz problem.

    ``h_over_d`` is the depth over the radius ``R``; in the plane of Appendix B
    (``L = sqrt(2 h R)``) the gap is ``r0^2`` (``s = 1``), and Hertz gives
    ``P0 = 2 sqrt(2) / (3 pi) = 0.30011``.

    Parameters
    ----------
    radius_nm : float, optional
        Tip radius, needed only for physical load curves (it plays the role of ``d``).
    """

    radius_nm: float | None = None
    symmetry_order = 0
    name = "paraboloid"
    hertzian_loading = True
    hertzian_throughout = True

    def __post_init__(self):
        object.__setattr__(self, "radius_nm",
                           check_length_nm(self.radius_nm, "radius_nm", allow_none=True))

    def characteristic_length_nm(self, bluntness_nm):
        return self.radius_nm if self.radius_nm is not None else bluntness_nm

    def gap(self, x0, y0, h_over_d):
        return x0 * x0 + y0 * y0

    def gap_gradient(self, x0, y0, h_over_d):
        return 2.0 * x0, 2.0 * y0

    length_exponent = 0.5  # L = sqrt(2 h d)

    def depth_over_length(self, h_over_d):
        return as_ratio(half_root(h_over_d))

    def overlap_radius(self, h_over_d):
        return 1.0
