"""Discrete integral operators of the contact problem on a square grid.

The operator of eq. 15, discretised at the cell centres ``M``,

    (K U)(M) = sum_N [ G_n(M - N) - t(M) . G_t(M - N) ] U(N),

is a convolution (the normal part ``G_n``, the Boussinesq tangential part ``G_t``)
followed by a row scaling with the TD coupling vector ``t(M)`` that the tip supplies
(``t = c(M) M`` in the paper's kernel). The row scaling is why the operator with TD is not
symmetric.

Two interchangeable implementations give the same numbers to round-off:

- :class:`FFTOperator`: zero-padded FFT convolution (a free, non-periodic half-space),
  O(n^2 log n) per application and O(n^2) memory;
- :class:`DenseOperator`: the assembled matrix, for small grids and direct solves.
"""

from __future__ import annotations

import os
import threading
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
import scipy.fft

from .kernels import cell_kernels

__all__ = ["Grid", "FFTOperator", "DenseOperator", "make_operator", "transfer",
           "DENSE_MAX_CELLS", "padded_spectra", "periodic_inverse_spectrum"]

#: Largest grid side for which a dense matrix is assembled on request (4096 unknowns).
DENSE_MAX_CELLS = 64
_CPU_WORKERS = max(1, min(2, os.cpu_count() or 1))
#: From this size on, the one-off (cached) kernel spectra use a second scipy FFT thread.
#: The per-application transforms are single-threaded numpy.fft into reused buffers:
#: faster than two scipy threads at every size measured (1.9 against 7.2 ms for a 192^2
#: TD application), since scipy's fresh temporaries pay their page faults each time.
_THREADED_FFT_SIZE = 384


def _workers(size: int) -> int:
    return _CPU_WORKERS if size >= _THREADED_FFT_SIZE else 1


@dataclass(frozen=True)
class Grid:
    """A square grid of ``cells x cells`` equal cells on ``[-half_width, half_width]^2``.

    Coordinates are dimensionless (the tip's length scale, e.g. ``sqrt(2 h d)`` for the
    blunted Berkovich of Appendix B).
    """

    cells: int
    half_width: float

    def __post_init__(self):
        if int(self.cells) != self.cells or self.cells < 2:
            raise ValueError(f"grid needs an integer number of cells >= 2, got {self.cells!r}")
        if not np.isfinite(self.half_width) or self.half_width <= 0:
            raise ValueError(
                f"grid half-width must be positive and finite, got {self.half_width!r}")

    @property
    def spacing(self) -> float:
        """Cell width."""
        return 2.0 * self.half_width / self.cells

    @property
    def cell_area(self) -> float:
        return self.spacing**2

    @property
    def centres(self) -> np.ndarray:
        """Cell-centre coordinates along one axis."""
        return -self.half_width + (np.arange(self.cells) + 0.5) * self.spacing

    def mesh(self) -> tuple[np.ndarray, np.ndarray]:
        """``(x, y)`` arrays of shape ``(cells, cells)``, indexed ``[ix, iy]``."""
        c = self.centres
        return np.meshgrid(c, c, indexing="ij")


def transfer(values: np.ndarray, source: Grid, target: Grid) -> np.ndarray:
    """Bilinear transfer of a cell field between grids (initial guesses).

    Both grids are centred squares, possibly of different sizes; points beyond the
    source take the value at its nearest edge.
    """
    import scipy.ndimage

    index = (target.centres - source.centres[0]) / source.spacing
    ix, iy = np.meshgrid(index, index, indexing="ij")
    return scipy.ndimage.map_coordinates(values, [ix, iy], order=1, mode="nearest")


class _Transforms:
    """Zero-padded 2-D real FFTs of ``count x count`` fields on a ``size x size`` period,
    written into reused buffers (float64).

    Two savings over ``rfft2(u, s=(size, size))`` and ``irfft2``, with the same numbers:

    - pruning: the forward first pass skips the all-zero padding rows, the inverse second
      pass runs only on the rows that are kept (half the work of each such pass);
    - no fresh temporaries: a new half-megabyte array per transform lands at the top of
      the heap, which glibc returns to the system on free, so every transform paid its
      page faults again. Reused buffers took a 128^2 TD ``apply`` from 2.0 to 0.8 ms.

    Results are views into the buffers, valid until the next call: callers consume them
    at once. One instance per thread and size (see ``_thread_transforms``).
    """

    def __init__(self, count: int, size: int):
        dtype, complex_dtype = np.float64, np.complex128
        half = size // 2 + 1
        self.count, self.size = count, size
        # Zero padding lives in the buffers (numpy would pad into a fresh array).
        self.padded_input = np.zeros((count, size), dtype=dtype)
        self.padded_rows = np.zeros((size, half), dtype=complex_dtype)
        self.spectrum = np.empty((size, half), dtype=complex_dtype)
        self.product = np.empty((size, half), dtype=complex_dtype)
        self.columns = np.empty((size, half), dtype=complex_dtype)
        self.real_output = np.empty((count, size), dtype=dtype)

    def forward(self, u: np.ndarray) -> np.ndarray:
        """The padded spectrum of ``u`` (a view of an internal buffer)."""
        self.padded_input[:, : self.count] = u
        np.fft.rfft(self.padded_input, axis=1, out=self.padded_rows[: self.count])
        return np.fft.fft(self.padded_rows, axis=0, out=self.spectrum)

    def inverse_cropped(self, spectrum: np.ndarray, kernel: np.ndarray, start: int) -> np.ndarray:
        """``irfft2(spectrum * kernel)[start:start+count, start:start+count]`` (a view)."""
        np.multiply(spectrum, kernel, out=self.product)
        np.fft.ifft(self.product, axis=0, out=self.columns)
        rows = self.columns[start : start + self.count]
        np.fft.irfft(rows, n=self.size, axis=1, out=self.real_output)
        return self.real_output[:, start : start + self.count]


_SCRATCH = threading.local()
#: Transform buffer sets kept per thread (a refinement sequence uses about a dozen).
_SCRATCH_SIZES = 16


def _thread_transforms(count: int, size: int) -> _Transforms:
    """This thread's buffers for ``count``-cell fields on a ``size`` period.

    A cache of scratch memory, not state: results never depend on it. Reusing buffers
    across operators matters because a fresh set costs its page faults again (about 2 ms
    at 192^2), as often as a load curve or a screening run builds an operator. The cost:
    a thread keeps the buffers of its last 16 sizes for its life (about 50 MB after a
    refinement up to 384^2; 6 MB up to 192^2).
    """
    cache = getattr(_SCRATCH, "transforms", None)
    if cache is None:
        cache = _SCRATCH.transforms = {}
    key = (count, size)
    transforms = cache.pop(key, None)
    if transforms is None:
        transforms = _Transforms(count, size)
    cache[key] = transforms  # most recently used last
    while len(cache) > _SCRATCH_SIZES:
        cache.pop(next(iter(cache)))
    return transforms


def padded_spectra(tables) -> tuple[tuple[int, int], np.ndarray, np.ndarray, np.ndarray]:
    """Real FFTs of unit-cell tables (a :class:`~.kernels.CellKernels`), zero padded for
    linear (non-periodic) convolution: ``(shape, normal, tangential_x, tangential_y)``."""
    n = tables.n
    size = scipy.fft.next_fast_len(2 * n - 1, real=True)
    shape = (size, size)
    spectra = tuple(
        scipy.fft.rfft2(table, s=shape, workers=_workers(size))
        for table in (tables.normal, tables.tangential_x, tables.tangential_y)
    )
    for s in spectra:
        s.setflags(write=False)
    return (shape, *spectra)


def periodic_inverse_spectrum(normal: np.ndarray, n: int) -> np.ndarray:
    """Reciprocal spectrum of a normal table wrapped onto a periodic ``2n`` grid.

    The wrapped single-layer table has a positive real spectrum, so its reciprocal is a
    symmetric positive definite approximate inverse of ``K``: the preconditioner of the
    Krylov solves (it turns O(sqrt(n)) iterations into a nearly grid-independent count).
    """
    size = 2 * n
    wrapped = np.zeros((size, size))
    idx = np.arange(-(n - 1), n) % size
    wrapped[np.ix_(idx, idx)] = normal
    spectrum = scipy.fft.rfft2(wrapped, workers=_workers(size)).real
    inverse = 1.0 / spectrum
    inverse.setflags(write=False)
    return inverse


@lru_cache(maxsize=16)
def _kernel_spectra(n: int) -> tuple[tuple[int, int], np.ndarray, np.ndarray, np.ndarray]:
    """Spectra of the isotropic unit-cell tables (cached: pure in ``n``)."""
    return padded_spectra(cell_kernels(n))


@lru_cache(maxsize=16)
def _periodic_inverse_spectrum(n: int) -> np.ndarray:
    """The preconditioner of the isotropic normal table (cached: pure in ``n``)."""
    return periodic_inverse_spectrum(cell_kernels(n).normal, n)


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
        :func:`~.kernels.cell_kernels`, cached per grid size in this module), or an object
        with ``tables(n)``, ``spectra(n)`` and ``periodic_inverse(n)`` such as
        :class:`~.anisotropic.AnisotropicKernels` (which caches them itself).

    Notes
    -----
    The operator is immutable; its transforms write into scratch buffers that each thread
    keeps per grid size (see ``_thread_transforms``), so operators may be shared between
    threads and a new operator on a known grid size allocates nothing.
    """

    grid: Grid
    coupling: tuple[np.ndarray, np.ndarray] | None = None
    kernels: Any = None
    _spectra: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "coupling", _check_coupling(self.grid, self.coupling))
        n = self.grid.cells
        spectra = _kernel_spectra(n) if self.kernels is None else self.kernels.spectra(n)
        object.__setattr__(self, "_spectra", spectra)

    def __reduce__(self):
        # The kernel spectra are a cache of the grid size: rebuilt, not pickled.
        return (FFTOperator, (self.grid, self.coupling, self.kernels))

    @property
    def symmetric(self) -> bool:
        return self.coupling is None

    def _transforms(self, periodic: bool = False) -> _Transforms:
        """This thread's buffers for the padded convolution or the periodic preconditioner."""
        n = self.grid.cells
        return _thread_transforms(n, 2 * n if periodic else self._spectra[0][0])

    def apply(self, u: np.ndarray) -> np.ndarray:
        """Return ``K u`` for ``u`` of shape ``(cells, cells)``."""
        return self.apply_parts(u)[0]

    def apply_parts(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """Return ``(K u, Gx u, Gy u)``, the last two the tangential convolutions (or None).

        ``Gx u`` and ``Gy u`` are what eq. 16 needs for the tangential displacements, so a
        caller that wants both gets them from one forward transform.
        """
        if self.coupling is None:
            return self._convolve(u, normal_only=True)[0], None, None
        normal, gx, gy = self._convolve(u)
        tx, ty = self.coupling
        return normal - tx * gx - ty * gy, gx, gy

    def convolutions(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(Gn u, Gx u, Gy u)``: the normal and both tangential convolutions of ``u``
        (``w``, ``u`` and ``v`` of eq. 16 up to constants), whatever the coupling."""
        return self._convolve(u)

    def _convolve(self, u, normal_only=False):
        h = self.grid.spacing
        spectra = self._spectra[1:2] if normal_only else self._spectra[1:]
        transforms = self._transforms()
        # Linear convolution of an n-table with a (2n-1)-table: the collocation points sit
        # at indices n-1 ... 2n-2 of the full result.
        start = self.grid.cells - 1
        spectrum_u = transforms.forward(u)
        return tuple(h * transforms.inverse_cropped(spectrum_u, kernel, start)
                     for kernel in spectra)

    def apply_columns(self, index: np.ndarray, values: np.ndarray) -> np.ndarray:
        """``K u`` for a ``u`` that is ``values`` on the flat cell ``index`` and zero
        elsewhere, summed column by column from the kernel tables.

        Cheaper than :meth:`apply` for a handful of cells (each costs three table slices
        of ``n^2``): the Newton iteration uses it to correct ``K p`` where a few cells
        enter or leave the contact.
        """
        n = self.grid.cells
        tables = _tables(self.kernels, n)
        kernels = (tables.normal,) if self.coupling is None else (
            tables.normal, tables.tangential_x, tables.tangential_y)
        sums = [np.zeros((n, n)) for _ in kernels]
        for flat, value in zip(np.asarray(index), np.asarray(values, dtype=float)):
            jx, jy = divmod(int(flat), n)
            # Row i of column j is table[i - j + n - 1] (offset collocation minus source).
            window = (slice(n - 1 - jx, 2 * n - 1 - jx), slice(n - 1 - jy, 2 * n - 1 - jy))
            for total, table in zip(sums, kernels):
                total += value * table[window]
        h = self.grid.spacing
        if self.coupling is None:
            return h * sums[0]
        tx, ty = self.coupling
        return h * (sums[0] - tx * sums[1] - ty * sums[2])

    def approximate_inverse(self, r: np.ndarray) -> np.ndarray:
        """Apply the periodic approximate inverse of the normal part (a preconditioner)."""
        n = self.grid.cells
        inverse = (_periodic_inverse_spectrum(n) if self.kernels is None
                   else self.kernels.periodic_inverse(n))
        # Double precision: numpy's single-precision forward FFT along a strided axis is
        # 5x slower than its double one (numpy 2.4), which outweighs the halved data.
        transforms = self._transforms(periodic=True)
        out = transforms.inverse_cropped(transforms.forward(r), inverse, 0)
        return out / self.grid.spacing


@dataclass(frozen=True)
class DenseOperator:
    """The assembled matrix of ``K`` (row-major over ``[ix, iy]``), for small grids."""

    grid: Grid
    coupling: tuple[np.ndarray, np.ndarray] | None = None
    kernels: Any = None
    matrix: np.ndarray = field(init=False, repr=False, compare=False)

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


def make_operator(grid: Grid, coupling=None, kind: str = "fft", kernels=None):
    """Build the operator of the requested ``kind`` (``"fft"`` or ``"dense"``) with the
    isotropic tables (``kernels=None``) or an anisotropic kernel source."""
    if kind == "fft":
        return FFTOperator(grid, coupling, kernels)
    if kind == "dense":
        return DenseOperator(grid, coupling, kernels)
    raise ValueError(f"unknown operator kind {kind!r}; choose 'fft' or 'dense'")
