"""The boundary element core: exact cell kernels, operators and contact solvers.

It knows nothing of tips or materials: it solves ``mu v^- + K v^+ = rhs`` for a gap and a
TD coupling field given on a square grid. The reference solvers of the benchmarks
(:mod:`.reference`: Polonsky-Keer, the fixed point, coarse-to-fine) are not imported by
the library; their names here load that module on first use.
"""

from __future__ import annotations

from typing import Any

from .grid import Grid, transfer
from .kernels import CellKernels, cell_kernels
from .operators import OPERATOR_KINDS, DenseOperator, FFTOperator, make_operator
from .report import ConvergenceError, NewtonReport
from .solvers import solve_contact, solve_contact_parts
from .transforms import FFT_BACKENDS, check_fft_backend

__all__ = [
    "CellKernels", "cell_kernels", "Grid", "FFTOperator", "DenseOperator", "make_operator",
    "OPERATOR_KINDS",
    "transfer", "ConvergenceError", "NewtonReport", "solve_contact", "solve_contact_parts",
    "FFT_BACKENDS", "check_fft_backend", "fixed_point_contact",
    "polonsky_keer", "solve_coarse_to_fine",
]

_REFERENCE = ("fixed_point_contact", "polonsky_keer", "solve_coarse_to_fine")


def __getattr__(name: str) -> Any:
    if name in _REFERENCE:
        from . import reference

        return getattr(reference, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
