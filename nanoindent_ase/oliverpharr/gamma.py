"""The correction factor gamma of ``Er = sqrt(pi) S / (2 beta gamma sqrt(A))``.

Three choices, reported side by side for every cycle:

- ``1.0``: Oliver and Pharr's original analysis (Sneddon's half-space, no tangential
  displacements, TD);
- ``"hbp"``: Hay, Bolshakov and Pharr's cone correction (:func:`nanoindent_ase.tips.hay_gamma`),
  for the tip's equivalent cone;
- ``"refined"``: from this package's model of the actual tip. For a tip with a length
  (blunted Berkovich of bluntness ``d``, paraboloid, sphere) the model's elastic load
  and stiffness with and without TD are computed over depth; the Oliver-Pharr analysis of
  either curve gives a contact depth ``hc = h - eps P / S`` and the factor

      gamma(hc) = [S_TD / sqrt(A(hc_TD))] / [S_noTD / sqrt(A(hc_noTD))]

  at the same elastic depth ``h``, taken at the measured ``hc`` (= ``hc_TD``). With an
  area function ``A ~ hc^k`` near ``hc`` (``k`` its log slope) the area ratio is
  ``(hc_noTD / hc_TD)^k``. It is the factor that makes the analysis of the TD model's
  own elastic curve return its modulus; where ``hc >> d`` it tends to the sharp tip's
  value. For self-similar tips (cones, ideal pyramids) ``P/S = h/2`` with and without TD,
  and gamma is the ratio of the two stiffnesses (the package's TD correction).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ..model import ModelValidityWarning, evaluate_P0, load_curve_from_modulus
from ..tips import BluntedBerkovich, Cone, Pyramid, Tip, as_tip, hay_gamma
from ..validation import check_poisson

__all__ = ["GAMMA_CHOICES", "GammaModel", "check_gamma", "hbp_gamma", "sharp_tip"]

#: The named choices of ``gamma`` (a positive number is also accepted).
GAMMA_CHOICES = ("refined", "hbp")
#: Beyond this h/d the blunted tip's gamma is taken as its deepest node's (within
#: 0.03 % of the ideal pyramid's at h + d there, see the README).
H_OVER_D_MAX = 20.0
#: Shallowest node (in h/d) of a tip with a length.
H_OVER_D_MIN = 0.02


def check_gamma(gamma) -> str | float:
    """``"refined"``, ``"hbp"`` or a positive number; ValueError otherwise (True too)."""
    if isinstance(gamma, (bool, np.bool_)):
        raise ValueError(f"gamma must be 'refined', 'hbp' or a positive number, got {gamma!r}")
    if isinstance(gamma, str):
        key = gamma.strip().lower()
        if key in GAMMA_CHOICES:
            return key
        try:
            gamma = float(key)
        except ValueError:
            raise ValueError(
                f"gamma must be 'refined', 'hbp' or a positive number, got {gamma!r}"
            ) from None
    try:
        value = float(gamma)
    except (TypeError, ValueError):
        raise ValueError(
            f"gamma must be 'refined', 'hbp' or a positive number, got {gamma!r}"
        ) from None
    if not (np.isfinite(value) and 0.5 < value < 2.0):
        raise ValueError(f"gamma must be between 0.5 and 2 (1 = no correction), got {value!r}")
    return value


def sharp_tip(tip: Tip | None, bluntness_nm: float | None) -> Tip:
    """The tip the refined gamma is computed for.

    No tip and no bluntness: the ideal Berkovich pyramid. No tip and a bluntness: the
    exact blunted Berkovich (spherical cap joined to the faces, any depth).
    """
    if tip is not None:
        return as_tip(tip)
    return Pyramid.berkovich() if bluntness_nm is None else BluntedBerkovich(shape="exact")


def hbp_gamma(tip: Tip, poisson: float) -> float:
    """Hay-Bolshakov-Pharr gamma for ``tip``'s equivalent cone (NaN for spheres/paraboloids)."""
    if isinstance(tip, Cone):
        return hay_gamma(tip.half_angle_deg, poisson)
    if isinstance(tip, Pyramid):
        return hay_gamma(tip.equivalent_cone_angle(), poisson)
    if isinstance(tip, BluntedBerkovich):
        return hay_gamma(70.3, poisson)
    return float("nan")


def _tip_length(tip: Tip, bluntness_nm: float | None) -> float | None:
    if not tip.has_length_parameter:
        return None
    length = tip.characteristic_length_nm(bluntness_nm)
    if length is None:
        raise ValueError(f"the refined gamma of tip {tip.label()} needs bluntness_nm (its d or R)")
    return float(length)


@dataclass(frozen=True, eq=False)
class GammaModel:
    """The refined gamma of one tip at one sample Poisson ratio.

    Build it with :meth:`create` (it runs the BEM, about 0.2-2 s) and reuse it: the
    analysis of many files at one Poisson ratio needs one model.

    Attributes
    ----------
    tip : str
        Tip label.
    poisson : float
        Sample Poisson ratio.
    length_nm : float or None
        ``d`` (or ``R``) of a tip with a length; None for self-similar tips.
    depth_nm, load_td, stiffness_td, load_notd, stiffness_notd : tuple of float
        Model curves at unit reduced modulus (1 GPa) over the elastic depth nodes (empty
        for self-similar tips).
    constant : float or None
        gamma of a self-similar tip.
    method : str
        How P0 was evaluated ("table", "bem", ...).
    error_estimate : float
        The model's relative error estimate on P0 (the ratio's error is of this order).
    notes : tuple of str
        Validity notes of the model (e.g. the paper's cap beyond ``h = d``).
    """

    tip: str
    poisson: float
    length_nm: float | None
    depth_nm: tuple[float, ...]
    load_td: tuple[float, ...]
    stiffness_td: tuple[float, ...]
    load_notd: tuple[float, ...]
    stiffness_notd: tuple[float, ...]
    constant: float | None
    method: str
    error_estimate: float
    notes: tuple[str, ...] = ()

    @classmethod
    def create(
        cls,
        poisson: float,
        *,
        tip: Tip | None = None,
        bluntness_nm: float | None = None,
        hc_max_nm: float | None = None,
        n_nodes: int = 14,
        tol: float = 1e-3,
    ) -> GammaModel:
        """Compute the model for ``tip`` (see :func:`sharp_tip`) at ``poisson``.

        Parameters
        ----------
        hc_max_nm : float, optional
            Deepest contact depth to cover (tips with a length); the nodes run to
            ``2.2 hc_max / d`` (elastic depth), at most :data:`H_OVER_D_MAX`.
        n_nodes : int
            Log-spaced elastic depths of the sweep.
        tol : float
            BEM tolerance on P0 (the ratio of two solutions on the same grids is more
            accurate than either).
        """
        nu = check_poisson(poisson, "poisson")
        tip = sharp_tip(tip, bluntness_nm)
        length = _tip_length(tip, bluntness_nm)
        notes: list[str] = []
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ModelValidityWarning)
            if length is None:
                td = evaluate_P0(tip, [1.0], nu, tangential=True, method="auto", tol=tol)
                no = evaluate_P0(tip, [1.0], nu, tangential=False, method="auto", tol=tol)
                ratio = float(td.P0[0] / no.P0[0])
                model = cls(
                    tip.label(),
                    nu,
                    None,
                    (),
                    (),
                    (),
                    (),
                    (),
                    ratio,
                    td.method,
                    float(max(td.error_estimate, no.error_estimate)),
                )
            else:
                top = (
                    H_OVER_D_MAX
                    if hc_max_nm is None
                    else float(np.clip(2.2 * float(hc_max_nm) / length, 1.0, H_OVER_D_MAX))
                )
                depth = length * np.geomspace(H_OVER_D_MIN, top, int(n_nodes))
                curves = [
                    load_curve_from_modulus(
                        1.0,
                        nu,
                        bluntness_nm=length,
                        depth_nm=depth,
                        tip=tip,
                        tangential=tg,
                        tol=tol,
                    )
                    for tg in (True, False)
                ]
                model = cls(
                    tip.label(),
                    nu,
                    length,
                    tuple(depth),
                    tuple(curves[0].load_mN),
                    tuple(curves[0].stiffness_mN_per_nm),
                    tuple(curves[1].load_mN),
                    tuple(curves[1].stiffness_mN_per_nm),
                    None,
                    curves[0].method,
                    float(max(c.error_estimate for c in curves)),
                )
        notes = sorted(
            {str(w.message) for w in caught if issubclass(w.category, ModelValidityWarning)}
        )
        if notes:
            object.__setattr__(model, "notes", tuple(notes))
        return model

    def gamma(self, hc_nm, *, epsilon: float = 0.75, area_log_slope=1.0) -> np.ndarray:
        """gamma at measured contact depths ``hc_nm``.

        Parameters
        ----------
        epsilon : float
            The epsilon of the analysis (the model's hc is computed with it).
        area_log_slope : float or array
            ``d ln A / d ln hc`` of the area function in use at ``hc`` (1 for a
            paraboloid, 2 for a pyramid; see :meth:`AreaFunction.log_slope`).
        """
        hc = np.asarray(hc_nm, dtype=float)
        if self.constant is not None:
            return np.full(hc.shape, self.constant)
        h = np.asarray(self.depth_nm)
        hc_td = h - epsilon * np.asarray(self.load_td) / np.asarray(self.stiffness_td)
        hc_no = h - epsilon * np.asarray(self.load_notd) / np.asarray(self.stiffness_notd)
        s_ratio = np.asarray(self.stiffness_td) / np.asarray(self.stiffness_notd)
        # Elastic depth at which the TD model has the measured hc, then the factor there.
        x = np.log(np.clip(hc, hc_td[0], hc_td[-1]))
        h_at = np.exp(np.interp(x, np.log(hc_td), np.log(h)))
        ratio = np.exp(np.interp(np.log(h_at), np.log(h), np.log(s_ratio)))
        hc_td_at = np.exp(np.interp(np.log(h_at), np.log(h), np.log(hc_td)))
        hc_no_at = np.exp(np.interp(np.log(h_at), np.log(h), np.log(hc_no)))
        k = np.asarray(area_log_slope, dtype=float)
        return ratio * (hc_no_at / hc_td_at) ** (0.5 * k)

    def covers(self, hc_nm) -> np.ndarray:
        """Whether ``hc_nm`` lies inside the model's nodes (outside, the end value is used)."""
        hc = np.asarray(hc_nm, dtype=float)
        if self.constant is not None:
            return np.ones(hc.shape, dtype=bool)
        h = np.asarray(self.depth_nm)
        hc_td = h - 0.75 * np.asarray(self.load_td) / np.asarray(self.stiffness_td)
        return (hc >= hc_td[0]) & (hc <= hc_td[-1])

    def to_dict(self) -> dict:
        """Plain-type dictionary (JSON-ready)."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}

    @classmethod
    def from_dict(cls, data) -> GammaModel:
        """Inverse of :meth:`to_dict`."""
        values = dict(data)
        for key in ("depth_nm", "load_td", "stiffness_td", "load_notd", "stiffness_notd", "notes"):
            values[key] = tuple(values.get(key, ()))
        return cls(**values)
