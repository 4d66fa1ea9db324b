"""The paper's Table 1: fits of P0(h/d) = P0(nu = 0.5) + b (h/d)^chi for each Poisson ratio."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import curve_fit

from ..tips import BluntedBerkovich, Tip, as_tip
from ..validation import as_float, check_poisson
from .refinement import solve

__all__ = ["Table1Row", "table1", "TABLE1_H_OVER_D", "TABLE1_POISSON", "PAPER_TABLE1"]

#: Depths of the fit: h/d = 0.1, 0.2, ..., 1.0 (the paper's range h < d; its exact set is
#: not given).
TABLE1_H_OVER_D = tuple(np.round(np.linspace(0.1, 1.0, 10), 10))
TABLE1_POISSON = (0.0, 0.1, 0.2, 0.3, 0.4)
#: The paper's Table 1: nu -> (b, b_err, chi, chi_err).
PAPER_TABLE1 = {
    0.0: (0.0617, 0.0008, 0.541, 0.002),
    0.1: (0.0556, 0.0008, 0.537, 0.003),
    0.2: (0.0463, 0.0007, 0.532, 0.003),
    0.3: (0.0338, 0.0005, 0.534, 0.002),
    0.4: (0.0203, 0.0005, 0.500, 0.003),
}
#: The paper's P0 at nu = 0.5 (and for every nu without TD).
PAPER_P0_HALF = 1.277


@dataclass(frozen=True)
class Table1Row:
    """One row of Table 1 (``b``, ``chi`` with their standard errors from the fit)."""

    poisson: float
    b: float
    chi: float
    b_err: float
    chi_err: float
    P0_half: float
    h_over_d: tuple
    P0: tuple

    def to_dict(self) -> dict:
        out = asdict(self)
        out["h_over_d"] = list(self.h_over_d)
        out["P0"] = list(self.P0)
        return out


def fit_power_law(h_over_d, P0, P0_half):
    """Least-squares ``b, chi`` (and standard errors) of ``P0 - P0_half = b (h/d)^chi``."""
    h_over_d = np.asarray(h_over_d, dtype=float)
    excess = np.asarray(P0, dtype=float) - P0_half
    if np.all(excess == 0):
        return 0.0, 0.0, 0.0, 0.0
    # Start from the log-log line, then fit in linear space as the paper did.
    positive = excess > 0
    if np.count_nonzero(positive) < 2:
        raise ValueError(f"P0 - P0(nu = 0.5) is positive at {np.count_nonzero(positive)} of "
                         f"{excess.size} depths: no power law b (h/d)^chi to fit")
    slope, intercept = np.polyfit(np.log(h_over_d[positive]), np.log(excess[positive]), 1)
    try:
        params, cov = curve_fit(lambda x, b, chi: b * x**chi, h_over_d, excess,
                                p0=(np.exp(intercept), slope))
    except (RuntimeError, np.linalg.LinAlgError) as error:
        raise ValueError(f"the power law b (h/d)^chi does not fit P0 - P0(nu = 0.5): "
                         f"{error}") from None
    errors = np.sqrt(np.diag(cov))
    return float(params[0]), float(params[1]), float(errors[0]), float(errors[1])


def table1(
    poissons=TABLE1_POISSON,
    h_over_d=TABLE1_H_OVER_D,
    *,
    tip: Tip | None = None,
    grid=128,
    tol: float = 1e-4,
    progress: bool = False,
) -> list[Table1Row]:
    """Recompute Table 1 by BEM.

    All solves use the same ``grid`` (and the fitted domain it implies) so that the
    discretisation error, largely common to TD and no-TD solutions, cancels in the excess
    ``P0 - P0(nu = 0.5)``; ``grid="auto"`` with ``tol`` refines each point instead.
    """
    tip = as_tip(tip, default=BluntedBerkovich())
    if not tip.has_length_parameter:
        raise ValueError(f"Table 1 fits how P0 changes with h/d; tip {tip.label()} is "
                         "self-similar (P0 does not depend on depth)")
    if isinstance(poissons, (str, bytes)) or isinstance(h_over_d, (str, bytes)):
        raise ValueError(f"poissons and h_over_d must be sequences of numbers, got "
                         f"{poissons!r} and {h_over_d!r}")
    poissons = tuple(check_poisson(nu) for nu in poissons)
    if not poissons:
        raise ValueError("poissons is empty: give at least one Poisson ratio")
    h_over_d = tuple(as_float(h, "h_over_d") for h in h_over_d)
    if len(set(h_over_d)) < 3:
        raise ValueError(f"the fit of b and chi needs at least 3 distinct h/d, got "
                         f"{h_over_d!r}")
    P0_half = solve(tip, h_over_d[-1], 0.5, grid=grid, tol=tol).P0
    jobs = [(nu, h) for nu in poissons for h in h_over_d]
    if progress:
        from tqdm.auto import tqdm

        jobs = tqdm(jobs, desc="Table 1", unit="solve")
    values: dict = {}
    for nu, h in jobs:
        values.setdefault(nu, []).append(solve(tip, h, nu, grid=grid, tol=tol).P0)
    rows = []
    for nu in poissons:
        try:
            b, chi, b_err, chi_err = fit_power_law(h_over_d, values[nu], P0_half)
        except ValueError as error:
            raise ValueError(f"Table 1 at poisson {nu:g}: {error}") from None
        rows.append(Table1Row(float(nu), b, chi, b_err, chi_err, P0_half, h_over_d,
                              tuple(values[nu])))
    return rows
