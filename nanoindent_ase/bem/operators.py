"""Discrete integral operators of the contact problem on a square grid.

The operator of eq. 15, discretised at the cell centres ``M``,

    (K U)(M) = sum_N [ G_n(M - N) - t(M) . G_t(M - N) ] U(N),

is a convolution (the normal part ``G_n``, the Boussinesq tangential part ``G_t``)
followed by a row scaling with the TD coupling vector ``t(M)`` that the tip supplies
(``t = c(M) M`` in the paper's kernel). The row scaling is why the operator with TD is not
symmetric.

Two interchangeable implementations give the same numbers to round-off:

- :class:`FFTOperator`: zero-padded FFT convolution (a free, non-periodic half-space),
  O(n^2 log n) per application and O(n^2) memory; its transforms by numpy or FFTW
  (``fft_backend``, see :mod:`.transforms`);
- :class:`DenseOperator`: the assembled matrix, for small grids and direct solves.

Both also give ``K u`` in *parts*: :meth:`FFTOperator.parts` returns the convolutions
``(Gn u, Gx u, Gy u)`` (``(Gn u,)`` without TD), which do not depend on the coupling, and
:meth:`FFTOperator.combine` makes ``K u`` of them. A solver that keeps the parts of its
fields can reuse them for an operator with another coupling on the same grid: the next
depth of a load curve (``parts_reusable``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .grid import Grid, transfer
from .kernels import cell_kernels
from .spectra import (
    isotropic_periodic_inverse,
    isotropic_spectra,
    padded_spectra,
    periodic_inverse_spectrum,
    stacked_spectra,
)
from .transforms import check_fft_backend, thread_transforms

__all__ = ["Grid", "FFTOperator", "DenseOperator", "make_operator", "transfer", "OPERATOR_KINDS",
           "DENSE_MAX_CELLS", "padded_spectra", "periodic_inverse_spectrum"]

#: Largest grid side for which a dense matrix is assembled on request (4096 unknowns).
DENSE_MAX_CELLS = 64

Parts = tuple[np.ndarray, ...]


def _tables(kernels, n: int):
    """Unit-cell tables: the isotropic ones, or those of an anisotropic kernel source."""
    return cell_kernels(n) if kernels is None else kernels.tables(n)


def _check_coupling(grid: Grid, coupling):
    if coupling is None:
        return None
    tx, ty = (np.asarray(c, dtype=float) for c in coupling)
    if tx.shape != (grid.cells, grid.cells) or ty.shape != tx.shape:
        raise ValueError(
            f"coupling fields must have the grid's shape {(grid.cells, grid.cells)}, "
            f"got {tx.shape} and {ty.shape}"
        )
    if not (np.all(np.isfinite(tx)) and np.all(np.isfinite(ty))):
        raise ValueError("coupling fields contain non-finite values")
    if not (np.any(tx) or np.any(ty)):
        return None
    return tx, ty


def _combine(coupling, parts: Parts) -> np.ndarray:
    """``Gn u - tx Gx u - ty Gy u`` from the parts (a new array)."""
    if coupling is None:
        return parts[0].copy()
    tx, ty = coupling
    out = parts[0].copy()
    scratch = tx * parts[1]
    out -= scratch
    np.multiply(ty, parts[2], out=scratch)
    out -= scratch
    return out


@dataclass(frozen=True)
class FFTOperator:
    """``K U`` by zero-padded FFT convolution with exact cell integrals.

    Parameters
    ----------
    grid : Grid
    coupling : (tx, ty) arrays of the grid's shape, or None
        TD coupling vector ``t(M)`` at each collocation point; None (or all zeros) gives
        the symmetric normal-only operator of the model without TD.
    kernels : AnisotropicKernels or None
        Source of the cell tables: None for the isotropic half-space (Boussinesq tables of
        :func:`~.kernels.cell_kernels`, cached per grid size in :mod:`.spectra`), or an
        object with ``tables(n)``, ``spectra(n)`` and ``periodic_inverse(n)`` such as
        :class:`~.anisotropic.AnisotropicKernels` (which caches them itself).
    fft_backend : {"numpy", "pyfftw", "pyfftw-measure"}
        Who computes the transforms (:mod:`.transforms`); the numbers agree to round-off.

    Notes
    -----
    The operator is immutable; its transforms write into scratch buffers that each thread
    keeps per grid size and backend (:func:`~.transforms.thread_transforms`), so
    operators may be shared between threads and a new operator on a known grid size
    allocates nothing.
    """

    grid: Grid
    coupling: tuple[np.ndarray, np.ndarray] | None = None
    kernels: Any = None
    fft_backend: str = "numpy"
    _spectra: tuple = field(init=False, repr=False, compare=False)
    _stack: np.ndarray = field(init=False, repr=False, compare=False)

    #: :meth:`parts` are convolutions, valid for any coupling on the same grid.
    parts_reusable = True

    def __post_init__(self):
        object.__setattr__(self, "coupling", _check_coupling(self.grid, self.coupling))
        object.__setattr__(self, "fft_backend", check_fft_backend(self.fft_backend))
        n = self.grid.cells
        spectra = isotropic_spectra(n) if self.kernels is None else self.kernels.spectra(n)
        object.__setattr__(self, "_spectra", spectra)
        object.__setattr__(self, "_stack", stacked_spectra(spectra))

    def __reduce__(self):
        # The kernel spectra are a cache of the grid size: rebuilt, not pickled.
        return (FFTOperator, (self.grid, self.coupling, self.kernels, self.fft_backend))

    @property
    def symmetric(self) -> bool:
        return self.coupling is None

    def _transforms(self, period: int | None = None):
        """This thread's buffers for the padded convolution, or for the periodic
        preconditioner on ``period`` cells."""
        return thread_transforms(self.grid.cells, period or self._spectra[0][0],
                                 self.fft_backend)

    def apply(self, u: np.ndarray) -> np.ndarray:
        """Return ``K u`` for ``u`` of shape ``(cells, cells)``."""
        return _combine(self.coupling, self.parts(u))

    def parts(self, u: np.ndarray) -> Parts:
        """The convolutions ``K u`` is made of: ``(Gn u, Gx u, Gy u)``, or ``(Gn u,)``
        without TD (one forward transform and one inverse per part)."""
        return self._convolve(u, normal_only=self.coupling is None)

    def combine(self, parts: Parts) -> np.ndarray:
        """``K u`` from :meth:`parts` of ``u`` (with this operator's coupling)."""
        return _combine(self.coupling, parts)

    def apply_parts(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """Return ``(K u, Gx u, Gy u)``, the last two the tangential convolutions (or None).

        ``Gx u`` and ``Gy u`` are what eq. 16 needs for the tangential displacements, so a
        caller that wants both gets them from one forward transform.
        """
        parts = self.parts(u)
        if self.coupling is None:
            return parts[0], None, None
        return self.combine(parts), parts[1], parts[2]

    def convolutions(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(Gn u, Gx u, Gy u)``: the normal and both tangential convolutions of ``u``
        (``w``, ``u`` and ``v`` of eq. 16 up to constants), whatever the coupling."""
        normal, gx, gy = self._convolve(u)
        return normal, gx, gy

    def _convolve(self, u, normal_only=False) -> Parts:
        kernels = self._stack[:1] if normal_only else self._stack
        transforms = self._transforms()
        # Linear convolution of an n-table with a (2n-1)-table: the collocation points sit
        # at indices n-1 ... 2n-2 of the full result. The cell width scales the input.
        start = self.grid.cells - 1
        spectrum_u = transforms.forward(u, self.grid.spacing)
        # One copy for all parts; each part is a contiguous slice of it.
        return tuple(transforms.inverse_cropped(spectrum_u, kernels, start).copy())

    def parts_columns(self, index: np.ndarray, values: np.ndarray,
                      into: Parts | None = None) -> Parts:
        """:meth:`parts` of a ``u`` that is ``values`` on the flat cell ``index`` and zero
        elsewhere, summed column by column from the kernel tables.

        Cheaper than :meth:`parts` for a handful of cells (each costs one table slice of
        ``n^2`` per part): the Newton iteration uses it to correct ``K p`` where a few
        cells enter or leave the contact. ``into``: parts to add the columns to, in place
        (returned), instead of new zero arrays.
        """
        n = self.grid.cells
        tables = _tables(self.kernels, n)
        kernels = (tables.normal,) if self.coupling is None else (
            tables.normal, tables.tangential_x, tables.tangential_y)
        if into is not None and len(into) != len(kernels):
            raise ValueError(f"into must hold {len(kernels)} parts, got {len(into)}")
        sums = tuple(np.zeros((n, n)) for _ in kernels) if into is None else tuple(into)
        h = self.grid.spacing
        for flat, value in zip(np.asarray(index), np.asarray(values, dtype=float)):
            jx, jy = divmod(int(flat), n)
            # Row i of column j is table[i - j + n - 1] (offset collocation minus source).
            window = (slice(n - 1 - jx, 2 * n - 1 - jx), slice(n - 1 - jy, 2 * n - 1 - jy))
            weight = h * value
            for total, table in zip(sums, kernels):
                total += weight * table[window]
        return sums

    def apply_columns(self, index: np.ndarray, values: np.ndarray) -> np.ndarray:
        """``K u`` for a ``u`` that is ``values`` on the flat cell ``index`` and zero
        elsewhere (see :meth:`parts_columns`)."""
        return self.combine(self.parts_columns(index, values))

    def approximate_inverse(self, r: np.ndarray, cells: tuple | None = None) -> np.ndarray:
        """Apply the periodic approximate inverse of the normal part (a preconditioner).

        ``cells``: ``(rows, columns)`` index arrays (as from ``np.unravel_index``): only
        those cells' values, gathered from the transform's buffer without a copy of the
        whole field (what a Krylov solve on the active set needs).
        """
        n = self.grid.cells
        inverse = (isotropic_periodic_inverse(n) if self.kernels is None
                   else self.kernels.periodic_inverse(n))
        # Double precision: numpy's single-precision forward FFT along a strided axis is
        # 5x slower than its double one (numpy 2.4), which outweighs the halved data.
        transforms = self._transforms(period=inverse.shape[0])
        spectrum = transforms.forward(r, 1.0 / self.grid.spacing)
        result = transforms.inverse_cropped(spectrum, inverse[None], 0)[0]
        return result.copy() if cells is None else result[cells]


@dataclass(frozen=True)
class DenseOperator:
    """The assembled matrix of ``K`` (row-major over ``[ix, iy]``), for small grids.

    Its one part is ``K u`` itself (the coupling is assembled in), so its parts are not
    reusable for another coupling (``parts_reusable`` is False).
    """

    grid: Grid
    coupling: tuple[np.ndarray, np.ndarray] | None = None
    kernels: Any = None
    matrix: np.ndarray = field(init=False, repr=False, compare=False)

    parts_reusable = False

    def __post_init__(self):
        n = self.grid.cells
        if n > DENSE_MAX_CELLS:
            raise ValueError(
                f"a dense operator for {n} x {n} cells needs {8 * n**4 / 1e9:.1f} GB; "
                f"use the FFT operator above {DENSE_MAX_CELLS} cells per side"
            )
        object.__setattr__(self, "coupling", _check_coupling(self.grid, self.coupling))
        tables = _tables(self.kernels, n)
        idx = np.arange(n)
        # Offset (collocation minus source) + n - 1 indexes the tables.
        di = idx[:, None] - idx[None, :] + n - 1
        rows = (di[:, None, :, None], di[None, :, None, :])
        h = self.grid.spacing
        matrix = h * tables.normal[rows[0], rows[1]].reshape(n * n, n * n)
        if self.coupling is not None:
            tx, ty = self.coupling
            gx = h * tables.tangential_x[rows[0], rows[1]].reshape(n * n, n * n)
            gy = h * tables.tangential_y[rows[0], rows[1]].reshape(n * n, n * n)
            matrix = matrix - tx.reshape(-1, 1) * gx - ty.reshape(-1, 1) * gy
        matrix.setflags(write=False)
        object.__setattr__(self, "matrix", matrix)

    @property
    def symmetric(self) -> bool:
        return self.coupling is None

    def apply(self, u: np.ndarray) -> np.ndarray:
        n = self.grid.cells
        return (self.matrix @ np.asarray(u, dtype=float).reshape(-1)).reshape(n, n)

    def apply_columns(self, index: np.ndarray, values: np.ndarray) -> np.ndarray:
        """``K u`` for ``u`` equal to ``values`` on the flat cell ``index``, zero elsewhere."""
        n = self.grid.cells
        return (self.matrix[:, np.asarray(index)] @ np.asarray(values, dtype=float)).reshape(n, n)

    def parts(self, u: np.ndarray) -> Parts:
        """``(K u,)``: the dense operator's one part."""
        return (self.apply(u),)

    def parts_columns(self, index: np.ndarray, values: np.ndarray) -> Parts:
        return (self.apply_columns(index, values),)

    def combine(self, parts: Parts) -> np.ndarray:
        return parts[0].copy()


#: The operators :func:`make_operator` builds.
OPERATOR_KINDS = ("fft", "dense")


def make_operator(grid: Grid, coupling=None, kind: str = "fft", kernels=None,
                  fft_backend: str = "numpy"):
    """Build the operator of the requested ``kind`` (``"fft"`` or ``"dense"``) with the
    isotropic tables (``kernels=None``) or an anisotropic kernel source; ``fft_backend``
    chooses the FFT operator's transforms (see :mod:`.transforms`)."""
    if kind == "fft":
        return FFTOperator(grid, coupling, kernels, fft_backend)
    if kind == "dense":
        return DenseOperator(grid, coupling, kernels)
    raise ValueError(f"unknown operator kind {kind!r}; choose 'fft' or 'dense'")
