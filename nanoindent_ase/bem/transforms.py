"""Zero-padded, pruned 2-D real FFTs into reused buffers: the transforms of every operator
application, by numpy's pocketfft (the default) or by planned FFTW transforms (pyFFTW).

The backend is chosen per operator by its ``fft_backend`` argument, never globally:

- ``"numpy"`` (default): ``numpy.fft`` into reused buffers; no dependency beyond numpy.
- ``"pyfftw"``: FFTW plans made with ``FFTW_ESTIMATE`` (no planning time), executed on
  aligned buffers; needs ``pip install nanoindent-ase[fftw]``.
- ``"pyfftw-measure"``: plans made with ``FFTW_MEASURE`` (about 0.1-0.4 s per grid size,
  once per thread), faster where one process solves many problems on the same grids.

All give the same numbers to round-off (1e-15 relative); ``benchmarks/core_speed.py``
measures them against each other.
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np

__all__ = ["FFT_BACKENDS", "KERNELS", "check_fft_backend", "thread_transforms"]

#: Most kernels one inverse transform call takes (the normal and both tangential ones).
KERNELS = 3

#: The FFT backends an operator accepts (see the module docstring).
FFT_BACKENDS = ("numpy", "pyfftw", "pyfftw-measure")
_FFTW_FLAGS = {"pyfftw": "FFTW_ESTIMATE", "pyfftw-measure": "FFTW_MEASURE"}


def check_fft_backend(value: Any, name: str = "fft_backend") -> str:
    """The backend name, or a one-line ValueError naming the value (and the extra to
    install when pyFFTW is missing)."""
    if not isinstance(value, str) or value not in FFT_BACKENDS:
        raise ValueError(f"{name} must be one of {FFT_BACKENDS}, got {value!r}")
    if value != "numpy":
        try:
            import pyfftw  # noqa: F401
        except ImportError:
            raise ValueError(
                f"{name}={value!r} needs pyFFTW: pip install 'nanoindent-ase[fftw]'"
            ) from None
    return value


class _NumpyTransforms:
    """``count x count`` fields on a zero-padded ``size x size`` period by numpy.fft.

    Two savings over ``rfft2(u, s=(size, size))`` and ``irfft2``, with the same numbers:

    - pruning: the forward first pass skips the all-zero padding rows, the inverse second
      pass runs only on the rows that are kept (half the work of each such pass);
    - no fresh temporaries: a new half-megabyte array per transform lands at the top of
      the heap, which glibc returns to the system on free, so every transform paid its
      page faults again. Reused buffers took a 128^2 TD ``apply`` from 2.0 to 0.8 ms.

    Results are views into the buffers, valid until the next call: callers consume them
    at once.
    """

    #: numpy's inverse transforms divide by the period's size themselves.
    normalisation = 1.0

    def __init__(self, count: int, size: int):
        half = size // 2 + 1
        self.count, self.size = count, size
        # Zero padding lives in the buffers (numpy would pad into a fresh array).
        self.padded_input = np.zeros((count, size))
        self.padded_rows = np.zeros((size, half), dtype=complex)
        self.spectrum = np.empty((size, half), dtype=complex)
        # Up to three kernels at once (normal and both tangential): one numpy call per
        # pass for all of them, where the call overhead (about 10 us) dominates on the
        # small grids of a refinement. The column pass runs in place on the product.
        # Sized for one kernel (the preconditioner's) until more are asked for.
        self.product = np.empty((1, size, half), dtype=complex)
        self.real_output = np.empty((1, count, size))

    def forward(self, u: np.ndarray, factor: float) -> np.ndarray:
        """The padded spectrum of ``factor * u`` (a view of an internal buffer)."""
        np.multiply(u, factor * self.normalisation, out=self.padded_input[:, : self.count])
        np.fft.rfft(self.padded_input, axis=1, out=self.padded_rows[: self.count])
        return np.fft.fft(self.padded_rows, axis=0, out=self.spectrum)

    def inverse_cropped(self, spectrum: np.ndarray, kernels: np.ndarray, start: int) -> np.ndarray:
        """``irfft2(spectrum * kernel)[start:start+count, start:start+count]`` for each
        ``kernel`` of the stack ``kernels`` (shape ``(k, size, size // 2 + 1)``, ``k <= 3``):
        shape ``(k, count, count)``, a view."""
        k = kernels.shape[0]
        if self.product.shape[0] < k:
            self.product = np.empty((k, *self.product.shape[1:]), dtype=complex)
            self.real_output = np.empty((k, *self.real_output.shape[1:]))
        product = self.product[:k]
        np.multiply(spectrum, kernels, out=product)
        np.fft.ifft(product, axis=1, out=product)
        rows = product[:, start : start + self.count]
        output = self.real_output[:k]
        np.fft.irfft(rows, n=self.size, axis=2, out=output)
        return output[:, :, start : start + self.count]


class _FFTWTransforms:
    """The same pruned transforms as :class:`_NumpyTransforms`, by FFTW plans on aligned
    buffers (one plan per pass; the inverse second pass is planned per crop offset).

    FFTW's transforms are unnormalised: the forward pass folds ``1/size^2`` into its
    input scaling, so the kernels are shared with the numpy backend.
    """

    def __init__(self, count: int, size: int, flags: str):
        import pyfftw

        half = size // 2 + 1
        self.count, self.size, self.flags = count, size, flags
        self.normalisation = 1.0 / (size * size)
        empty = pyfftw.empty_aligned
        self.padded_input = empty((count, size), dtype="float64")
        self.padded_rows = empty((size, half), dtype="complex128")
        self.spectrum = empty((size, half), dtype="complex128")
        self.product = empty((size, half), dtype="complex128")
        self.columns = empty((size, half), dtype="complex128")
        self.real_output = empty((count, size), dtype="float64")
        self.stacked_output = np.empty((KERNELS, count, count))
        plan = pyfftw.FFTW
        self._rows = plan(self.padded_input, self.padded_rows[:count], axes=(1,),
                          flags=(flags,)).execute
        self._columns = plan(self.padded_rows, self.spectrum, axes=(0,), flags=(flags,)).execute
        self._inverse_columns = plan(self.product, self.columns, axes=(0,),
                                     direction="FFTW_BACKWARD",
                                     flags=(flags, "FFTW_DESTROY_INPUT")).execute
        self._inverse_rows: dict[int, Any] = {}
        # FFTW_MEASURE plans by running transforms on the buffers: zero the padding after.
        self.padded_input[:] = 0.0
        self.padded_rows[:] = 0.0

    def forward(self, u: np.ndarray, factor: float) -> np.ndarray:
        np.multiply(u, factor * self.normalisation, out=self.padded_input[:, : self.count])
        self._rows()
        self._columns()
        return self.spectrum

    def inverse_cropped(self, spectrum: np.ndarray, kernels: np.ndarray, start: int) -> np.ndarray:
        """As :meth:`_NumpyTransforms.inverse_cropped`, kernel by kernel (FFTW's calls
        are cheap), into a stacked output."""
        k = kernels.shape[0]
        output = self.stacked_output[:k]
        for target, kernel in zip(output, kernels):
            target[...] = self._inverse_one(spectrum, kernel, start)
        return output

    def _inverse_one(self, spectrum: np.ndarray, kernel: np.ndarray, start: int) -> np.ndarray:
        import pyfftw

        execute = self._inverse_rows.get(start)
        if execute is None:  # planned before the buffers it may overwrite are filled;
            # c2r destroys its input, which is the product's last use
            execute = self._inverse_rows[start] = pyfftw.FFTW(
                self.columns[start : start + self.count], self.real_output, axes=(1,),
                direction="FFTW_BACKWARD", flags=(self.flags, "FFTW_DESTROY_INPUT")).execute
        np.multiply(spectrum, kernel, out=self.product)
        self._inverse_columns()
        execute()
        return self.real_output[:, start : start + self.count]


_SCRATCH = threading.local()
#: Transform buffer sets kept per thread: two per grid size (the padded convolution and
#: the preconditioner's period), 20 for a refinement from 24 up to 384 cells.
_SCRATCH_SIZES = 24


def thread_transforms(count: int, size: int, backend: str = "numpy"):
    """This thread's buffers (and plans) for ``count``-cell fields on a ``size`` period.

    A cache of scratch memory, not state: results never depend on it. Reusing buffers
    across operators matters because a fresh set costs its page faults again (about 2 ms
    at 192^2), and an FFTW plan its planning, as often as a load curve or a screening run
    builds an operator. The cost: a thread keeps the buffers of its last 24 sizes and
    backends for its life (about 87 MB after a refinement up to 384^2, 27 MB up to 192^2;
    the preconditioner's sets, on its 1.25 n period with one kernel, add a quarter).
    """
    cache = getattr(_SCRATCH, "transforms", None)
    if cache is None:
        cache = _SCRATCH.transforms = {}
    key = (count, size, backend)
    transforms = cache.pop(key, None)
    if transforms is None:
        transforms = (_NumpyTransforms(count, size) if backend == "numpy"
                      else _FFTWTransforms(count, size, _FFTW_FLAGS[backend]))
    cache[key] = transforms  # most recently used last
    while len(cache) > _SCRATCH_SIZES:
        cache.pop(next(iter(cache)))
    return transforms
