"""Local worker processes for screening that die with their parent.

Each worker of the pool made by :func:`make_pool` runs with one BLAS thread, asks Linux
to kill it when its parent dies (``prctl(PR_SET_PDEATHSIG, SIGKILL)`` through ctypes) and
also watches its parent's pid from a thread (everywhere), so that a SIGKILLed screening
process leaves no workers behind (nor the resource tracker, which exits once the
workers that hold its pipe are gone).
"""

from __future__ import annotations

import concurrent.futures as cf
import ctypes
import os
import signal
import sys
import threading
import time

__all__ = ["make_pool", "THREAD_VARS"]

#: Environment variables that pin BLAS/OpenMP pools to one thread in worker processes.
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
               "NUMEXPR_NUM_THREADS", "VECLIB_MAXIMUM_THREADS")
_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent_pid: int) -> None:
    """Make this worker exit when ``parent_pid`` dies (also by SIGKILL)."""
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass  # the watching thread below still works
    if os.getppid() != parent_pid:  # the parent died before prctl
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True,
                     name="nanoindent-watch-parent").start()


def _watch_parent(parent_pid: int, interval_s: float = 0.5) -> None:
    while True:
        time.sleep(interval_s)
        if os.getppid() != parent_pid:  # re-parented: the parent is gone
            os._exit(1)


def _init_worker(parent_pid: int) -> None:
    for var in THREAD_VARS:
        os.environ[var] = "1"
    _die_with_parent(parent_pid)


def _noop(x):
    return x


def make_pool(workers: int) -> cf.ProcessPoolExecutor:
    """A spawn-context process pool of ``workers`` started workers (see the module doc)."""
    import multiprocessing

    # 'spawn' children read the one-thread BLAS settings at start-up (a forked child has
    # the parent's pools already); the variables are set only while the pool starts.
    saved = {var: os.environ.get(var) for var in THREAD_VARS}
    for var in THREAD_VARS:
        os.environ[var] = "1"
    try:
        pool = cf.ProcessPoolExecutor(max_workers=workers, initializer=_init_worker,
                                      initargs=(os.getpid(),),
                                      mp_context=multiprocessing.get_context("spawn"))
        list(pool.map(_noop, range(workers)))  # start every worker now
    finally:
        for var, value in saved.items():
            if value is None:
                os.environ.pop(var, None)
            else:
                os.environ[var] = value
    return pool
