"""FFT spectra of the unit-cell tables: zero padded for the linear convolution of ``K``,
and truncated onto a periodic grid for its approximate inverse (the preconditioner)."""

from __future__ import annotations

import os
from functools import lru_cache

import numpy as np
import scipy.fft

from .kernels import cell_kernels

__all__ = ["padded_spectra", "periodic_inverse_spectrum", "isotropic_spectra",
           "isotropic_periodic_inverse", "stacked_spectra", "preconditioner_period"]

_CPU_WORKERS = max(1, min(2, os.cpu_count() or 1))
#: From this size on, the one-off (cached) kernel spectra use a second scipy FFT thread.
#: The per-application transforms are single-threaded (see :mod:`.transforms`): faster
#: than two scipy threads at every size measured (1.9 against 7.2 ms for a 192^2 TD
#: application), since scipy's fresh temporaries pay their page faults each time.
_THREADED_FFT_SIZE = 384


def _workers(size: int) -> int:
    return _CPU_WORKERS if size >= _THREADED_FFT_SIZE else 1


def padded_spectra(tables) -> tuple[tuple[int, int], np.ndarray, np.ndarray, np.ndarray]:
    """Real FFTs of unit-cell tables (a :class:`~.kernels.CellKernels`), zero padded for
    linear (non-periodic) convolution: ``(shape, normal, tangential_x, tangential_y)``."""
    n = tables.n
    size = scipy.fft.next_fast_len(2 * n - 1, real=True)
    shape = (size, size)
    stack = scipy.fft.rfft2(np.stack((tables.normal, tables.tangential_x, tables.tangential_y)),
                            s=shape, workers=_workers(size))
    stack.setflags(write=False)
    # Slices of one stack: stacked_spectra gives it back without a copy.
    return (shape, stack[0], stack[1], stack[2])


def stacked_spectra(spectra) -> np.ndarray:
    """The three spectra of :func:`padded_spectra` as one ``(3, size, size // 2 + 1)``
    array (what one inverse transform call takes): the stack they are slices of, or a
    new one for spectra made otherwise."""
    parts = spectra[1:]
    base = parts[0].base
    if (isinstance(base, np.ndarray) and base.shape == (len(parts), *parts[0].shape)
            and all(part.base is base and part.strides == base[i].strides
                    and part.__array_interface__ == base[i].__array_interface__
                    for i, part in enumerate(parts))):
        return base
    stack = np.stack(parts)
    stack.setflags(write=False)
    return stack


#: The preconditioner's period over the grid's side: the normal table truncated to offsets
#: within half of it (see :func:`periodic_inverse_spectrum`).
PRECONDITIONER_PERIOD_FACTOR = 1.25


def preconditioner_period(n: int) -> int:
    """Side of the periodic grid of the preconditioner for ``n`` cells: a fast FFT length
    of at least ``1.25 n`` (30 ... 480 for the grids 24 ... 384 of a refinement)."""
    return scipy.fft.next_fast_len(int(np.ceil(PRECONDITIONER_PERIOD_FACTOR * n)), real=True)


def periodic_inverse_spectrum(normal: np.ndarray, n: int) -> np.ndarray:
    """Reciprocal spectrum of a normal table truncated and laid onto a periodic grid.

    The table's offsets within half the period (:func:`preconditioner_period`, about
    ``1.25 n``) are laid onto it; the truncated single-layer table keeps a positive real
    spectrum (its smallest value, at the highest frequency, is the same 0.57 as the whole
    table's wrapped onto ``2 n``), so its reciprocal is a symmetric positive definite
    approximate inverse of ``K``: the preconditioner of the Krylov solves (it turns
    O(sqrt(n)) iterations into a nearly grid-independent count). Over 27 solves and a
    50-depth curve the periods 2 n, 1.5 n, 1.25 n and 1.125 n took 1466, 1471, 1478 and
    1493 Krylov iterations; 1.25 n (the preconditioner 0.5 of its time on 2 n at 128^2 and
    160^2) moved P0 by at most 8.7e-8 relative.
    """
    size = preconditioner_period(n)
    wrapped = np.zeros((size, size))
    offsets = np.arange(-(n - 1), n)
    kept = np.flatnonzero(2 * np.abs(offsets) < size)
    idx = offsets[kept] % size
    wrapped[np.ix_(idx, idx)] = normal[np.ix_(kept, kept)]
    spectrum = scipy.fft.rfft2(wrapped, workers=_workers(size)).real
    inverse = 1.0 / spectrum
    inverse.setflags(write=False)
    return inverse


@lru_cache(maxsize=16)
def isotropic_spectra(n: int) -> tuple[tuple[int, int], np.ndarray, np.ndarray, np.ndarray]:
    """Spectra of the isotropic unit-cell tables (cached: pure in ``n``)."""
    return padded_spectra(cell_kernels(n))


@lru_cache(maxsize=16)
def isotropic_periodic_inverse(n: int) -> np.ndarray:
    """The preconditioner of the isotropic normal table (cached: pure in ``n``)."""
    return periodic_inverse_spectrum(cell_kernels(n).normal, n)
