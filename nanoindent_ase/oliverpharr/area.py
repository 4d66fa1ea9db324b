"""The tip-area function ``A(hc) = sum_i C_i hc^(2^(1-i))`` (hc in nm, A in nm^2).

``C0`` multiplies ``hc^2`` (24.494 for an ideal Berkovich, ``pi tan^2(psi)`` for a cone),
``C1`` is in nm (``2 pi R`` for a paraboloid of radius ``R``), ``C2`` in nm^(3/2), and so
on: the convention of Oliver and Pharr and of the Agilent/KLA and Hysitron software.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..tips import BluntedBerkovich, Cone, Paraboloid, Pyramid, Sphere, Tip

__all__ = [
    "BERKOVICH_C0",
    "AreaFunction",
    "area_exponents",
    "fit_area_function",
    "fit_area_points",
    "ideal_area_function",
]

#: Oliver and Pharr's ideal Berkovich ``C0`` (``3 sqrt(3) tan^2(65.27 deg) = 24.49``).
BERKOVICH_C0 = 24.5


def format_coefficients(coefficients) -> str:
    """``[24.5, 812.3, ...]`` with 6 significant digits (for messages)."""
    return "[" + ", ".join(f"{float(c):.6g}" for c in coefficients) + "]"


def area_exponents(n_terms: int) -> np.ndarray:
    """Exponents ``2, 1, 1/2, 1/4, ...`` of the first ``n_terms`` terms."""
    return 2.0 ** (1 - np.arange(int(n_terms), dtype=float))


@dataclass(frozen=True)
class AreaFunction:
    """An area function with its coefficients and (optionally) their covariance.

    Parameters
    ----------
    coefficients : sequence of float
        ``C0, C1, ...`` in nm units.
    covariance : array, optional
        Covariance of the coefficients (for error propagation).
    source : str
        Where they came from: ``"user"``, ``"calibration"``, ``"file"``, ``"ideal"``.
    """

    coefficients: tuple[float, ...]
    covariance: tuple[tuple[float, ...], ...] | np.ndarray | None = None
    source: str = "user"

    def __post_init__(self) -> None:
        try:
            coefficients = tuple(float(c) for c in self.coefficients)
        except (TypeError, ValueError):
            raise ValueError(
                f"area coefficients must be numbers C0, C1, ... (nm units), got "
                f"{self.coefficients!r}"
            ) from None
        if not coefficients or not all(np.isfinite(coefficients)):
            raise ValueError(f"area coefficients must be finite and not empty, got {coefficients}")
        object.__setattr__(self, "coefficients", coefficients)
        if self.covariance is not None:
            cov = np.asarray(self.covariance, dtype=float)
            if cov.shape != (len(coefficients), len(coefficients)):
                raise ValueError(
                    f"area covariance must be {len(coefficients)} x "
                    f"{len(coefficients)}, got shape {cov.shape}"
                )
            object.__setattr__(self, "covariance", tuple(tuple(row) for row in cov))

    @property
    def errors(self) -> tuple[float, ...] | None:
        """Standard errors of the coefficients (None without a covariance)."""
        if self.covariance is None:
            return None
        return tuple(float(np.sqrt(max(v, 0.0))) for v in np.diag(self.covariance))

    def _powers(self, hc) -> np.ndarray:
        hc = np.clip(np.asarray(hc, dtype=float), 0.0, None)
        return hc[..., None] ** area_exponents(len(self.coefficients))

    def __call__(self, hc_nm) -> np.ndarray:
        """``A(hc)`` in nm^2 (hc below zero taken as zero)."""
        return self._powers(hc_nm) @ np.asarray(self.coefficients)

    def derivative(self, hc_nm) -> np.ndarray:
        """``dA/dhc`` in nm."""
        hc = np.clip(np.asarray(hc_nm, dtype=float), 1e-12, None)
        k = area_exponents(len(self.coefficients))
        return (k * hc[..., None] ** (k - 1.0)) @ np.asarray(self.coefficients)

    def log_slope(self, hc_nm) -> np.ndarray:
        """``d ln A / d ln hc``: 1 for a paraboloid, 2 for a cone or an ideal pyramid."""
        hc = np.asarray(hc_nm, dtype=float)
        return hc * self.derivative(hc) / self(hc)

    def error(self, hc_nm) -> np.ndarray:
        """Standard error of ``A(hc)`` from the coefficients' covariance (0 without one)."""
        if self.covariance is None:
            return np.zeros_like(np.asarray(hc_nm, dtype=float))
        g = self._powers(hc_nm)
        cov = np.asarray(self.covariance)
        return np.sqrt(np.clip(np.einsum("...i,ij,...j->...", g, cov, g), 0.0, None))

    def first_non_monotonic(self, hc_max_nm: float, hc_min_nm: float | None = None,
                            n: int = 400) -> float | None:
        """Smallest ``hc`` in ``[hc_min, hc_max]`` where ``A`` is not positive and rising, or None.

        ``hc_min`` defaults to a tenth of ``hc_max``: an area function must rise over the
        depths where it is used (instrument area functions with a negative ``C2`` turn
        down in the first nanometres, where no contact depth lies).
        """
        low = 0.1 * hc_max_nm if hc_min_nm is None else float(hc_min_nm)
        hc = np.geomspace(max(low, 1e-6), hc_max_nm, n)
        bad = (self.derivative(hc) <= 0) | (self(hc) <= 0)
        return float(hc[np.argmax(bad)]) if np.any(bad) else None

    def check_monotonic(self, hc_max_nm: float, what: str = "area function",
                        hc_min_nm: float | None = None) -> None:
        """Raise ValueError if ``A`` is not positive and increasing on ``[hc_min, hc_max]``."""
        where = self.first_non_monotonic(hc_max_nm, hc_min_nm)
        if where is not None:
            raise ValueError(
                f"{what} {format_coefficients(self.coefficients)} is not monotonic: A(hc) is not "
                f"positive and increasing at hc = {where:.4g} nm "
                f"(checked up to {hc_max_nm:.4g} nm)"
            )

    def to_dict(self) -> dict:
        """Plain-type dictionary (JSON-ready)."""
        return {
            "coefficients": list(self.coefficients),
            "covariance": None if self.covariance is None else [list(r) for r in self.covariance],
            "errors": None if self.errors is None else list(self.errors),
            "source": self.source,
        }

    @classmethod
    def from_dict(cls, data) -> AreaFunction:
        """Inverse of :meth:`to_dict`."""
        return cls(
            tuple(data["coefficients"]), data.get("covariance"), str(data.get("source", "user"))
        )


def ideal_area_function(tip: Tip | None = None, bluntness_nm: float | None = None) -> AreaFunction:
    """The geometric area function of an ideal tip (``source="ideal"``).

    Ideal pyramids: their polygon, ``n tan(pi/n) tan^2(theta) hc^2``. Blunted Berkovich
    (whose faces dominate at depth): ``24.5 hc^2``, plus ``2 pi d hc`` for the paper's cap
    when ``bluntness_nm`` is given (its paraboloid of radius ``d`` meets the faces). Cones:
    ``pi tan^2(psi) hc^2``. Paraboloids and spheres of radius ``R``: ``2 pi R hc`` (the
    sphere's ``- pi hc^2`` is left out: the power series has
    no negative ``C0``).
    """
    tip = tip if tip is not None else Pyramid.berkovich()
    if isinstance(tip, Cone):
        return AreaFunction((np.pi * tip.tan_length() ** 2,), source="ideal")
    if isinstance(tip, Pyramid):
        # The contact of an ideal pyramid is a polygon of area ~ 3 sqrt(3) tan^2 for Berkovich.
        n = tip.symmetry_order
        c0 = n * np.tan(np.pi / n) * (np.tan(np.radians(tip.face_angle))) ** 2 if n else 0.0
        return AreaFunction((float(c0),), source="ideal")
    radius = getattr(tip, "radius_nm", None)
    if isinstance(tip, (Paraboloid, Sphere)):
        radius = radius if radius is not None else bluntness_nm
        if radius is None:
            raise ValueError(f"the area of tip {tip.label()} needs its radius (bluntness_nm)")
        return AreaFunction((0.0, 2.0 * np.pi * float(radius)), source="ideal")
    if isinstance(tip, BluntedBerkovich):
        if bluntness_nm is None:
            return AreaFunction((BERKOVICH_C0,), source="ideal")
        return AreaFunction((BERKOVICH_C0, 2.0 * np.pi * float(bluntness_nm)), source="ideal")
    raise ValueError(f"no ideal area function for tip {tip.label()}; give area coefficients")


def fit_area_function(hc_nm, area_nm2, *, n_terms: int = 3, C0: float | None = None,
                      weights: str = "relative", reject_sigma: float | None = 4.0) -> AreaFunction:
    """Least-squares fit of ``A = sum C_i hc^(2^(1-i))`` to (hc, A) pairs.

    Parameters
    ----------
    hc_nm, area_nm2 : array_like
        Contact depths and areas (from a reference of known modulus).
    n_terms : int
        Number of terms (``C0`` included), 1 to 8.
    C0 : float, optional
        Hold ``C0`` fixed (e.g. :data:`BERKOVICH_C0`); free when None.
    weights : {"relative", "absolute"}
        Minimise relative residuals ``(A_fit - A)/A`` (every depth counts alike; the
        default) or absolute ones (deep points dominate).
    reject_sigma : float or None
        Refit without the points whose residual exceeds this many robust standard
        deviations (1.4826 MAD), until none is left out (at most 10 rounds): near-surface
        stiffness that is noise, not contact, would otherwise steer a relative fit. None
        keeps every point.

    The problem is linear in the coefficients: solved directly, with the covariance from
    the residual scatter of the points kept.
    """
    return fit_area_points(hc_nm, area_nm2, n_terms=n_terms, C0=C0, weights=weights,
                           reject_sigma=reject_sigma)[0]


def fit_area_points(hc_nm, area_nm2, *, n_terms: int = 3, C0: float | None = None,
                    weights: str = "relative",
                    reject_sigma: float | None = 4.0) -> tuple[AreaFunction, np.ndarray]:
    """:func:`fit_area_function` and the mask of the points it kept (over the input)."""
    hc = np.asarray(hc_nm, dtype=float)
    area = np.asarray(area_nm2, dtype=float)
    if not 1 <= int(n_terms) <= 8:
        raise ValueError(f"n_terms must be 1 to 8, got {n_terms!r}")
    if weights not in ("relative", "absolute"):
        raise ValueError(f"weights must be 'relative' or 'absolute', got {weights!r}")
    ok = np.isfinite(hc) & np.isfinite(area) & (hc > 0) & (area > 0)
    hc, area = hc[ok], area[ok]
    free = int(n_terms) - (1 if C0 is not None else 0)
    if hc.size < free + 1:
        raise ValueError(f"an area fit with {free} free terms needs more than {free} points "
                         f"with positive hc and A, got {hc.size}")
    if free == 0 and C0 is not None:
        return AreaFunction((float(C0),), ((0.0,),), source="calibration"), ok
    powers = hc[:, None] ** area_exponents(int(n_terms))
    target = area.copy()
    if C0 is not None:
        target = target - float(C0) * powers[:, 0]
        powers = powers[:, 1:]
    w = 1.0 / area if weights == "relative" else np.ones_like(area)
    a = powers * w[:, None]
    b = target * w
    keep = np.ones(hc.size, dtype=bool)
    for _ in range(10):
        solution, *_ = np.linalg.lstsq(a[keep], b[keep], rcond=None)
        residual = a @ solution - b
        if reject_sigma is None:
            break
        spread = 1.4826 * float(np.median(np.abs(residual[keep] - np.median(residual[keep]))))
        new = np.abs(residual) <= float(reject_sigma) * max(spread, 1e-300)
        if np.array_equal(new, keep) or np.count_nonzero(new) < free + 1:
            break
        keep = new
    dof = max(int(np.count_nonzero(keep)) - free, 1)
    s2 = float(np.sum(residual[keep] ** 2)) / dof
    cov = np.linalg.pinv(a[keep].T @ a[keep]) * s2
    if C0 is not None:
        solution = np.concatenate([[float(C0)], solution])
        full = np.zeros((free + 1, free + 1))
        full[1:, 1:] = cov
        cov = full
    kept = np.zeros(ok.size, dtype=bool)
    kept[np.flatnonzero(ok)[keep]] = True
    return AreaFunction(tuple(float(c) for c in solution), cov, source="calibration"), kept
