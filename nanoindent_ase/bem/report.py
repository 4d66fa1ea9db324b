"""What a contact solver reports: its diagnostics, and the error it raises on failure."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ConvergenceError", "NewtonReport"]


class ConvergenceError(RuntimeError):
    """The contact solver did not converge; ``report`` holds its diagnostics."""

    def __init__(self, message: str, report: NewtonReport | None = None):
        super().__init__(message)
        self.report = report


@dataclass(frozen=True)
class NewtonReport:
    """Diagnostics of one non-linear solve.

    Attributes
    ----------
    converged : bool
    iterations : int
        Newton (active-set) iterations.
    krylov_iterations : int
        Inner Krylov iterations summed over the Newton iterations (0 for direct solves).
    residual : float
        Max-norm of ``mu v^- + K v^+ - rhs`` at the returned ``v``, relative to ``max |rhs|``.
    active_changes : tuple of int
        Cells that entered or left contact at each iteration (the convergence history).
    residual_history : tuple of float
    seconds : float
    """

    converged: bool
    iterations: int
    krylov_iterations: int
    residual: float
    active_changes: tuple
    residual_history: tuple
    seconds: float
    inner: str
    message: str = ""
