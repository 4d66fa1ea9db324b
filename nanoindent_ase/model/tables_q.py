"""The q-tables: P0 of a tip with a depth-independent gap as a function of one number.

For the paper's tip (and the paraboloid) the right-hand side of eq. 15 does not depend on
the depth, and ``h/d`` and ``nu`` enter only through the TD coupling
``c(M) = sqrt(2 h/d) eps / s(M)``. So P0 is a function of one number,

    q = eps(nu) sqrt(h/d),

and a one-dimensional table of converged BEM values, interpolated by a cubic spline,
covers every Poisson ratio and depth at once. Its stored error is the BEM error of the
nodes plus the interpolation error measured against BEM points between them
(:func:`build_q_table`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.interpolate import CubicSpline

from ..tips import BluntedBerkovich, Paraboloid, Tip
from .tables_grid import td_eps

__all__ = ["UniversalTable", "coupling_strength", "build_q_table", "Q_MAX"]

#: Largest tabulated q = eps sqrt(h/d): eps <= 0.737 for nu >= -0.9 and h/d up to 1.
Q_MAX = 0.75


def coupling_strength(h_over_d, poisson):
    """``q = eps(nu) sqrt(h/d)``, the one number P0 depends on for depth-independent gaps.

    Elementwise on arrays (broadcast); the callers validate ``h/d`` and ``nu``.
    """
    nu = np.asarray(poisson, dtype=float)
    return (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu)) * np.sqrt(np.asarray(h_over_d, dtype=float))


@dataclass(frozen=True)
class UniversalTable:
    """P0 as a cubic spline in ``q = eps sqrt(h/d)`` for one tip.

    Attributes
    ----------
    tip_name : str
    q : ndarray
        Nodes.
    P0 : ndarray
        Converged BEM values at the nodes.
    node_error : float
        Largest relative BEM error estimate of a node.
    interpolation_error : float
        Largest relative difference between the spline and BEM solutions midway between
        nodes.
    tol : float
        The tolerance the nodes were solved to.
    """

    tip_name: str
    q: np.ndarray
    P0: np.ndarray
    node_error: float
    interpolation_error: float
    tol: float

    @property
    def error_estimate(self) -> float:
        """Relative error of an interpolated P0 (node error plus interpolation error)."""
        return self.node_error + self.interpolation_error

    @property
    def P0_half(self) -> float:
        """P0 without TD (q = 0: nu = 0.5, or the model without TD)."""
        return float(self.P0[0])

    def _spline(self):
        return _spline(self.q.tobytes(), self.P0.tobytes())

    #: The q-tables store P0 only (the areas were not kept when they were built).
    has_contact_area = False

    @property
    def h_over_d_range(self) -> tuple[float, float]:
        """Depths covered at every Poisson ratio in :attr:`poisson_range` (q <= q_max at
        eps = 0.75); :meth:`covers` checks q itself, which reaches deeper for nu near 0.5."""
        return 0.0, float((self.q[-1] / 0.75) ** 2)

    @property
    def poisson_range(self) -> tuple[float, float]:
        return -1.0, 0.5

    def _checked(self, h_over_d, poisson):
        h = np.asarray(h_over_d, dtype=float)
        if np.any(~np.isfinite(h)) or np.any(h <= 0):
            raise ValueError(f"h_over_d must be positive and finite, got {h_over_d!r}")
        nu = np.asarray(poisson, dtype=float)
        if np.any(~np.isfinite(nu)) or np.any(nu <= -1) or np.any(nu > 0.5):
            raise ValueError(f"poisson ratio must be in (-1, 0.5], got {poisson!r}")
        return h, nu

    def covers(self, h_over_d, poisson, tangential: bool = True) -> bool:
        """True when every ``(h/d, nu)`` has ``q = eps sqrt(h/d)`` inside the table."""
        try:
            h, nu = self._checked(h_over_d, poisson)
        except ValueError:
            return False
        return (not tangential) or bool(np.all(coupling_strength(h, nu)
                                               <= self.q[-1] * (1 + 1e-12)))

    def _q(self, h, nu):
        q = coupling_strength(h, nu)
        if np.any(q > self.q[-1] * (1 + 1e-12)):
            raise ValueError(
                f"eps(nu) sqrt(h/d) = {float(np.max(q)):.3g} is beyond the table "
                f"(q <= {self.q[-1]:.3g}); use method='bem'"
            )
        return q

    def __call__(self, h_over_d, poisson, tangential: bool = True) -> np.ndarray:
        """Interpolated P0 at depths ``h_over_d`` (broadcast with ``poisson``)."""
        h, nu = self._checked(h_over_d, poisson)
        if not tangential:
            return np.full(np.broadcast(h, nu).shape, self.P0_half)
        return self._spline()(self._q(h, nu))

    def derivative(self, h_over_d, poisson, tangential: bool = True) -> np.ndarray:
        """``dP0/d(h/d) = G'(q) eps / (2 sqrt(h/d))`` from the same spline (0 without TD)."""
        h, nu = self._checked(h_over_d, poisson)
        if not tangential:
            return np.zeros(np.broadcast(h, nu).shape)
        q = self._q(h, nu)
        return self._spline()(q, 1) * td_eps(nu) / (2.0 * np.sqrt(h))

    def check(self, h_over_d, poisson, tangential: bool = True) -> None:
        """Raise the ValueError :meth:`__call__` raises for ``(h/d, nu)`` outside the table
        (or not positive and finite), else nothing. ``q`` grows with ``h/d``: a range of
        depths is checked by its extremes."""
        h, nu = self._checked(h_over_d, poisson)
        if tangential:
            self._q(h, nu)

    def value_and_derivative(self, h_over_d, poisson,
                             tangential: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """``(P0, dP0/d(h/d))`` as :meth:`__call__` and :meth:`derivative` give them, from
        one pass of the checks, one ``eps`` and one ``sqrt(h/d)``."""
        self.check(h_over_d, poisson, tangential)
        return self.value_and_derivative_inside(h_over_d, poisson, tangential)

    def value_and_derivative_inside(self, h_over_d, poisson,
                                    tangential: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`value_and_derivative` without the checks, for depths :meth:`check` has
        passed (a caller evaluating a checked array in blocks)."""
        h = np.asarray(h_over_d, dtype=float)
        nu = np.asarray(poisson, dtype=float)
        if not tangential:
            shape = np.broadcast(h, nu).shape
            return np.full(shape, self.P0_half), np.zeros(shape)
        eps = td_eps(nu)
        root = np.sqrt(h)
        q = eps * root  # coupling_strength(h, nu), its factors kept for the derivative
        spline = self._spline()
        return spline(q), spline(q, 1) * eps / (2.0 * root)

    def contact_area(self, h_over_d, poisson, tangential: bool = True) -> np.ndarray:
        """Not stored in the q-tables: raises ValueError (see :attr:`has_contact_area`)."""
        raise ValueError(f"the {self.tip_name} table stores no contact area; use method='bem'")

    def to_dict(self) -> dict:
        return {
            "tip": self.tip_name, "q": self.q.tolist(), "P0": self.P0.tolist(),
            "node_error": self.node_error, "interpolation_error": self.interpolation_error,
            "tol": self.tol,
            "note": "P0 of eq. 15 as a function of q = eps(nu) sqrt(h/d); rebuilt by "
                    "`nanoindent build-table`",
        }

    @classmethod
    def from_dict(cls, data: dict) -> UniversalTable:
        q = np.asarray(data["q"], dtype=float)
        P0 = np.asarray(data["P0"], dtype=float)
        q.setflags(write=False)
        P0.setflags(write=False)
        return cls(data["tip"], q, P0, float(data["node_error"]),
                   float(data["interpolation_error"]), float(data["tol"]))


@lru_cache(maxsize=8)
def _spline(q_bytes: bytes, p_bytes: bytes) -> CubicSpline:
    return CubicSpline(np.frombuffer(q_bytes), np.frombuffer(p_bytes))


def _tip_by_name(name: str) -> Tip:
    return {"berkovich": BluntedBerkovich(), "paraboloid": Paraboloid()}[name]


def build_q_table(tip_name: str, nodes: int, tol: float, progress: bool) -> UniversalTable:
    """Solve the BEM at ``nodes`` values of q in [0, Q_MAX] and check midpoints.

    Each node is solved at ``nu = 0`` with ``h/d = (q / eps(0))^2 = 4 q^2`` (any pair with
    the same q gives the same problem).
    """
    from . import solve

    tip = _tip_by_name(tip_name)
    q_nodes = np.linspace(0.0, Q_MAX, nodes)
    q_mid = 0.5 * (q_nodes[1:] + q_nodes[:-1])
    jobs = [("node", q) for q in q_nodes] + [("mid", q) for q in q_mid[::2]]
    if progress:
        from tqdm.auto import tqdm

        jobs = tqdm(jobs, desc=f"P0 table ({tip_name})", unit="solve")
    values: dict[str, list[float]] = {"node": [], "mid": []}
    errors = []
    for kind, q in jobs:
        if q == 0.0:
            solution = solve(tip, 0.25, 0.5, tol=tol)  # no TD at all
        else:
            solution = solve(tip, float((q / td_eps(0.0)) ** 2), 0.0, tol=tol)
        values[kind].append(solution.P0)
        errors.append(solution.error_estimate)
    P0 = np.array(values["node"])
    spline = CubicSpline(q_nodes, P0)
    mid = np.array(values["mid"])
    interpolation_error = float(np.max(np.abs(spline(q_mid[::2]) - mid) / mid))
    return UniversalTable(tip_name, q_nodes, P0, float(max(errors)), interpolation_error, tol)
