"""Tip geometries: each gives the BEM core a gap and its gradient on the plane of eq. 15.

Plane units per family (``P = h L P0 / lambda``, ``lambda = 1/(pi E*)``):

- blunted Berkovich (either shape): ``L = sqrt(2 h d)`` (Appendix B); ``h_over_d = h/d``;
- sphere and paraboloid: ``L = sqrt(2 h R)``; ``h_over_d = h/R`` (Hertz ``P0 = 0.30011``);
- cone of half-angle ``psi``: ``L = h tan(psi)`` (Sneddon ``P0 = 2/pi^2``);
- ideal pyramid with face angle ``theta``: ``L = h tan(theta)``.

Self-similar tips (cones, ideal pyramids) have no length parameter: ``P0`` and the contact
area ``A0`` (units of ``L^2``) are universal, ``P = C E* h^2`` with ``C = pi tan P0``.
"""

from .base import Tip, check_h_over_d
from .blunted import BERKOVICH_FACE_ANGLE_DEG, BluntedBerkovich, Paraboloid
from .cone import Cone, hay_gamma
from .names import TIP_NAMES, as_tip, tip_from_name
from .pyramid import Pyramid
from .sphere import Sphere

__all__ = ["Tip", "check_h_over_d", "BluntedBerkovich", "Paraboloid", "BERKOVICH_FACE_ANGLE_DEG",
           "Pyramid", "Cone", "Sphere", "hay_gamma", "tip_from_name", "as_tip", "TIP_NAMES"]
