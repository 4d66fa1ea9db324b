"""Typed facts an instrument file states about a test (:class:`InstrumentInfo`).

The raw header strings stay in ``MeasuredCurve.metadata``; this holds the values a
calculation needs, converted to package units (nm, mN, GPa, s).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields

__all__ = ["InstrumentInfo"]


def _optional_float(value: object, name: str) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a number or None, got {value!r}")
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number or None, got {value!r}") from None
    if not math.isfinite(number):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return number


@dataclass(frozen=True)
class InstrumentInfo:
    """What the file says about the tip, the frame and its own analysis.

    Parameters
    ----------
    area_coefficients_nm : tuple of float, optional
        Tip-area function ``A = sum_i C_i hc^(2^(1-i))`` (``C0 hc^2 + C1 hc + C2 hc^(1/2)
        + ...``) with hc in nm and A in nm^2.
    sample_poisson : float, optional
        The sample Poisson ratio entered on the instrument.
    frame_stiffness_mN_per_nm, frame_compliance_nm_per_mN : float, optional
        The load-frame correction the instrument used (the compliance is its inverse
        when only the stiffness is given; a stiffness of 0 means "none set").
    drift_correction : bool, optional
        The file's own "perform drift correction" flag.
    drift_rate_nm_per_s : float, optional
        The drift rate the instrument measured (its sign as written).
    instrument_modulus_GPa, instrument_hardness_GPa : float, optional
        The instrument's own result for the test (an average over its range).
    tip_radius_nm : float, optional
        A tip radius stated in the file.
    depth_relative_to_surface : bool
        True if the depth column is measured from the surface the instrument found
        (KLA/Agilent "Displacement Into Surface"); False for raw displacement.
    frame_corrected : bool
        True if the depth column already has the frame compliance taken out.
    instrument : str
        Instrument / export family, e.g. ``"KLA/Agilent"``, ``"Hysitron"``.
    """

    area_coefficients_nm: tuple[float, ...] | None = None
    sample_poisson: float | None = None
    frame_stiffness_mN_per_nm: float | None = None
    frame_compliance_nm_per_mN: float | None = None
    drift_correction: bool | None = None
    drift_rate_nm_per_s: float | None = None
    instrument_modulus_GPa: float | None = None
    instrument_hardness_GPa: float | None = None
    tip_radius_nm: float | None = None
    depth_relative_to_surface: bool = False
    frame_corrected: bool = False
    instrument: str = ""

    def __post_init__(self) -> None:
        if self.area_coefficients_nm is not None:
            coefficients = tuple(
                _optional_float(c, f"area_coefficients_nm[{i}]")
                for i, c in enumerate(self.area_coefficients_nm)
            )
            object.__setattr__(self, "area_coefficients_nm", coefficients or None)
        for name in (
            "sample_poisson", "frame_stiffness_mN_per_nm", "frame_compliance_nm_per_mN",
            "drift_rate_nm_per_s", "instrument_modulus_GPa", "instrument_hardness_GPa",
            "tip_radius_nm",
        ):
            object.__setattr__(self, name, _optional_float(getattr(self, name), name))
        if self.sample_poisson is not None and not -1.0 < self.sample_poisson <= 0.5:
            raise ValueError(f"sample_poisson must be in (-1, 0.5], got {self.sample_poisson}")
        if self.drift_correction is not None:
            object.__setattr__(self, "drift_correction", bool(self.drift_correction))
        object.__setattr__(self, "depth_relative_to_surface", bool(self.depth_relative_to_surface))
        object.__setattr__(self, "frame_corrected", bool(self.frame_corrected))

    def area_nm2(self, contact_depth_nm):
        """Projected contact area (nm^2) from the file's area function at depth hc (nm).

        Raises
        ------
        ValueError
            If the file gave no area function.
        """
        import numpy as np

        if self.area_coefficients_nm is None:
            raise ValueError("the file gives no tip-area function (area_coefficients_nm)")
        hc = np.asarray(contact_depth_nm, dtype=float)
        total = np.zeros_like(hc)
        for i, coefficient in enumerate(self.area_coefficients_nm):
            total = total + coefficient * hc ** (2.0 ** (1 - i))
        return total

    def to_dict(self) -> dict[str, object]:
        """Plain-type dictionary (JSON-ready)."""
        data = asdict(self)
        if self.area_coefficients_nm is not None:
            data["area_coefficients_nm"] = list(self.area_coefficients_nm)
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, object]) -> InstrumentInfo:
        """Inverse of :meth:`to_dict`; unknown keys are an error."""
        names = {f.name for f in fields(cls)}
        unknown = set(data) - names
        if unknown:
            raise ValueError(f"unknown InstrumentInfo fields: {sorted(unknown)}")
        values = dict(data)
        if values.get("area_coefficients_nm") is not None:
            values["area_coefficients_nm"] = tuple(values["area_coefficients_nm"])  # type: ignore[arg-type]
        return cls(**values)  # type: ignore[arg-type]
