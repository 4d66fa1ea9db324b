"""The calibration object: a frame compliance and an area function, saved and loaded as JSON.

:func:`nanoindent_ase.oliverpharr.calibrate` (:mod:`.calibration_fit`) makes it from a
reference of known modulus; :func:`nanoindent_ase.oliverpharr.oliver_pharr` applies it.
A saved file is checked on loading: numbers must be numbers and the area function must
rise over the calibrated depths.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import asdict, dataclass

from ..validation import as_float
from ._files import write_atomically
from .area import AreaFunction

__all__ = ["Calibration", "as_calibration"]


@dataclass(frozen=True)
class Calibration:
    """A frame compliance and an area function, with how they were obtained.

    ``area_coefficients`` are ``C0, C1, ...`` in nm units (``A = sum C_i hc^(2^(1-i))``);
    ``depth_range_nm`` is the contact-depth range of the data the area was fitted to.
    """

    frame_compliance_nm_per_mN: float
    frame_compliance_err_nm_per_mN: float
    frame_compliance_fit_nm_per_mN: float
    compliance_method: str
    frame_compliance_stiffness_nm_per_mN: float
    frame_compliance_iterative_nm_per_mN: float
    area_coefficients: tuple[float, ...]
    area_coefficient_errors: tuple[float, ...]
    area_covariance: tuple[tuple[float, ...], ...]
    depth_range_nm: tuple[float, float]
    modulus_GPa: float
    poisson: float
    reduced_modulus_GPa: float
    beta: float
    epsilon: float | str
    gamma: float | str
    tip: str
    bluntness_nm: float | None
    n_points: int
    n_tests: int
    area_rms_relative: float
    warnings: tuple[str, ...] = ()
    points: dict | None = None

    @property
    def area(self) -> AreaFunction:
        """The area function as an :class:`AreaFunction` (source ``"calibration"``)."""
        return AreaFunction(self.area_coefficients, self.area_covariance, source="calibration")

    def summary(self) -> dict:
        """The headline numbers as a flat dict: every scalar field, the calibrated hc range
        (``hc_min_nm``, ``hc_max_nm``), the area coefficients ``area_C0``, ... with their
        errors ``area_C0_err``, ... (nm units), and the number of warnings."""
        out = {k: v for k, v in self.to_dict(points=False).items()
               if not isinstance(v, (list, dict))}
        out["hc_min_nm"], out["hc_max_nm"] = self.depth_range_nm
        for i, (value, error) in enumerate(zip(self.area_coefficients,
                                               self.area_coefficient_errors)):
            out[f"area_C{i}"], out[f"area_C{i}_err"] = value, error
        out["n_warnings"] = len(self.warnings)
        return out

    def report(self) -> str:
        """The calibration as a few lines of text (what ``nanoindent calibrate`` prints)."""
        c = self
        return "\n".join([
            f"frame compliance {c.frame_compliance_nm_per_mN:.4g} +- "
            f"{c.frame_compliance_err_nm_per_mN:.2g} nm/mN applied ({c.compliance_method}; "
            f"stiffness method {c.frame_compliance_stiffness_nm_per_mN:.4g}, iterative "
            f"{c.frame_compliance_iterative_nm_per_mN:.4g})",
            "area coefficients (nm): " + ", ".join(
                f"{v:.5g} +- {e:.2g}"
                for v, e in zip(c.area_coefficients, c.area_coefficient_errors)),
            f"calibrated hc range {c.depth_range_nm[0]:.4g}-{c.depth_range_nm[1]:.4g} nm, "
            f"{c.n_points} points from {c.n_tests} tests, rms {100 * c.area_rms_relative:.2g} %",
            *(f"warning: {w}" for w in c.warnings)])

    def __str__(self) -> str:
        return self.report()

    def to_dict(self, points: bool = True) -> dict:
        """Plain-type dictionary (JSON-ready); ``points=False`` leaves out the saved points."""
        out = asdict(self)
        for key in ("area_coefficients", "area_coefficient_errors", "depth_range_nm", "warnings"):
            out[key] = list(out[key])
        out["area_covariance"] = [list(r) for r in self.area_covariance]
        if not points:
            out.pop("points")
        return out

    @classmethod
    def from_dict(cls, data) -> Calibration:
        """Inverse of :meth:`to_dict`; refuses a non-monotonic area function, and numbers
        that are not numbers (a hand-edited file)."""
        if not isinstance(data, Mapping):
            raise ValueError(f"a calibration must be a dict of its fields, got "
                             f"{type(data).__name__}")
        values = dict(data)
        for key in ("area_coefficients", "area_coefficient_errors", "depth_range_nm", "warnings"):
            if isinstance(values[key], (str, bytes)):
                raise ValueError(f"calibration field {key} must be a list, got {values[key]!r}")
            values[key] = tuple(values[key])
        values["area_covariance"] = tuple(tuple(r) for r in values["area_covariance"])
        for key in _FINITE_FIELDS:
            values[key] = as_float(values[key], f"calibration field {key}")
        for key in _NUMBER_FIELDS:
            # Errors and the alternative compliance may be NaN (not determined); JSON null too.
            values[key] = _NAN if values[key] is None else as_float(
                values[key], f"calibration field {key}", finite=False)
        if len(values["depth_range_nm"]) != 2:
            raise ValueError(f"calibration field depth_range_nm must be (low, high), got "
                             f"{values['depth_range_nm']!r}")
        values["depth_range_nm"] = tuple(
            as_float(v, "calibration field depth_range_nm") for v in values["depth_range_nm"])
        calibration = cls(**values)
        low, high = calibration.depth_range_nm
        calibration.area.check_monotonic(high, "calibrated area function", hc_min_nm=low)
        return calibration

    def to_json(self, path) -> None:
        """Save as JSON (see :meth:`from_json`); written whole or not at all."""
        data = self.to_dict()
        write_atomically(path, lambda handle: json.dump(data, handle, indent=1),
                         what="calibration file")

    @classmethod
    def from_json(cls, path) -> Calibration:
        """Load a calibration saved by :meth:`to_json`.

        Raises
        ------
        OSError
            The file cannot be opened (the message names it).
        ValueError
            It is not a calibration file; the message starts with the path.
        """
        try:
            with open(path, encoding="utf-8") as handle:
                data = json.load(handle)
        except (json.JSONDecodeError, UnicodeDecodeError) as error:
            raise ValueError(f"{path}: not a calibration JSON file ({error})") from None
        try:
            return cls.from_dict(data)
        except (KeyError, TypeError) as error:
            raise ValueError(
                f"{path}: not a calibration file (missing or bad field {error})"
            ) from None
        except ValueError as error:
            raise ValueError(f"{path}: {error}") from None


#: Fields that must be finite numbers in a saved calibration.
_FINITE_FIELDS = ("frame_compliance_nm_per_mN", "modulus_GPa", "poisson",
                  "reduced_modulus_GPa", "beta")
#: Fields that are numbers, NaN allowed.
_NUMBER_FIELDS = ("frame_compliance_err_nm_per_mN", "frame_compliance_fit_nm_per_mN",
                  "frame_compliance_stiffness_nm_per_mN", "frame_compliance_iterative_nm_per_mN",
                  "area_rms_relative")
_NAN = float("nan")


def as_calibration(value) -> Calibration | None:
    """None, a :class:`Calibration`, or a path to one saved by :meth:`Calibration.to_json`."""
    if value is None or isinstance(value, Calibration):
        return value
    if isinstance(value, (str, os.PathLike)):
        return Calibration.from_json(value)
    raise ValueError(f"calibration must be a Calibration or the path of its JSON file, got "
                     f"{type(value).__name__} {value!r}")
