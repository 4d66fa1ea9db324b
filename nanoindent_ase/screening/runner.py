"""The screening run: items in, chunks to the computation, rows into the store.

* All settings are validated and the database opened (its lock and folder checked)
  before any worker process starts.
* Only the main process writes, in transactions of at most 256 rows
  (:class:`ScreenStore`), so an interrupted run loses at most the rows being written and
  a rerun resumes.
* Worker processes of the local pool (:mod:`.pool`) die with their parent; a worker that
  dies ends the run with :class:`WorkerDiedError`, which says that a rerun resumes.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import time
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..materials.anisotropic_batch import backend_for_run
from ..model.universal import table_for
from ..validation import as_bool, as_int, check_workers
from . import pool
from .compute import run_chunk
from .inputs import ScreenItem, item_key, iter_items
from .settings import ScreenSettings, resolve_settings
from .store import ScreenStore

__all__ = ["screen", "ScreenSummary", "WorkerDiedError"]

#: Most items per chunk (one task; its rows are written 256 a transaction).
MAX_CHUNK = 4000


class WorkerDiedError(BrokenProcessPool):
    """A worker process died mid-run; what was written is kept and a rerun resumes."""


@dataclass(frozen=True)
class ScreenSummary:
    """Counts of one :func:`screen` call.

    Attributes
    ----------
    n_done, n_skipped, n_failed : int
        Rows written ok, items skipped (already done, or written meanwhile by another
        process on the same database, or merged), rows written failed.
    failures : tuple of (label, message)
    seconds : float
    throughput : float
        Processed items per second (done + failed, database writes included).
    db : str or None
    merged : tuple of (item, into)
        Items that had the key of an earlier item of this run (same label, same tensor,
        same settings) and were not written again: ``into`` names the item whose row they
        share. Each is also counted in ``n_skipped``.
    """

    n_done: int
    n_skipped: int
    n_failed: int
    failures: tuple = field(default=())
    seconds: float = 0.0
    throughput: float = 0.0
    db: str | None = None
    merged: tuple = field(default=())

    def summary(self) -> dict:
        """The counts, time and throughput as a flat dict: :meth:`to_dict` with the failure
        and merge lists left out (the merges counted in ``n_merged``) and the throughput's
        unit in its key (``throughput_per_s``)."""
        flat = self.to_dict()
        del flat["failures"]
        flat["n_merged"] = len(flat.pop("merged"))
        flat["throughput_per_s"] = flat.pop("throughput")
        return flat

    def report(self, max_lines: int = 20) -> str:
        """The run as lines of text: counts, then up to ``max_lines`` failures and merges
        (what ``nanoindent screen`` prints)."""
        lines = [f"screened into {self.db}: {self.n_done} done, {self.n_skipped} skipped, "
                 f"{self.n_failed} failed in {self.seconds:.2f} s "
                 f"({self.throughput:.0f} items/s)"]
        lines += [f"  failed: {name}: {message}" for name, message in self.failures[:max_lines]]
        if len(self.failures) > max_lines:
            lines.append(f"  ... and {len(self.failures) - max_lines} more failures")
        lines += [f"  merged: {item} into {into}" for item, into in self.merged[:max_lines]]
        if len(self.merged) > max_lines:
            lines.append(f"  ... and {len(self.merged) - max_lines} more merged items")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()

    def to_dict(self) -> dict:
        """Plain dict (JSON-able)."""
        return {"n_done": self.n_done, "n_skipped": self.n_skipped, "n_failed": self.n_failed,
                "failures": [list(f) for f in self.failures], "seconds": self.seconds,
                "throughput": self.throughput, "db": self.db,
                "merged": [list(m) for m in self.merged]}

    @classmethod
    def from_dict(cls, data: dict) -> "ScreenSummary":
        """Inverse of :meth:`to_dict`."""
        return cls(int(data["n_done"]), int(data["n_skipped"]), int(data["n_failed"]),
                   tuple(tuple(f) for f in data.get("failures", ())),
                   float(data.get("seconds", 0.0)), float(data.get("throughput", 0.0)),
                   data.get("db"), tuple(tuple(m) for m in data.get("merged", ())))


# ---------------------------------------------------------------------- one run
def _message(error: BaseException) -> str:
    return str(error) or type(error).__name__


def _failure_row(item: ScreenItem, key: str, settings: ScreenSettings, message: str):
    kv = _common_kv(item, key, settings.identifier)
    kv["status"] = "failed"
    kv["error"] = _text((str(message) or "unknown error")[:500])
    return key, item.atoms, kv, {"input_kind": item.kind}, "failed"


def _common_kv(item: ScreenItem, key: str, settings_id: str) -> dict:
    kv = {"screen_key": key, "name": _text(item.label), "settings": settings_id}
    if item.source:
        kv["source"] = _text(str(item.source)[:200])
    return kv


def _text(text: str) -> str:
    """ase.db refuses strings that read as numbers or booleans: quote them."""
    try:
        float(text)
    except ValueError:
        if text.lower() not in ("true", "false"):
            return text
    return "'" + text


class _Run:
    """State of one :func:`screen` call (counts, the chunk being filled, futures)."""

    def __init__(self, store, settings, batch, executor, chunk_size, limit, resume, bar,
                 on_chunk, total=None):
        self.store, self.settings, self.batch = store, settings, batch
        self.executor, self.chunk_size, self.limit = executor, chunk_size, limit
        self.resume, self.bar, self.on_chunk = resume, bar, on_chunk
        self.counts = {"done": 0, "skipped": 0, "failed": 0}
        self.failures: list = []
        self.merged: list = []
        self.seen: dict = {}
        self.buffer: list = []
        self.pending: dict = {}
        self.total = total  # items of the run when known in advance
        self.n_sent = 0

    def _moduli_backend(self, n_chunk: int) -> str:
        """The Vlassak-Nix backend of the next chunk, chosen for the whole run when its
        size is known (numba's one-off load pays over all chunks, not over one); for a
        stream of unknown length, numba from the chunk where the run reaches its size."""
        self.n_sent += n_chunk
        if self.settings.surface_normal is None or not self.batch:
            return "auto"
        return backend_for_run(self.n_sent if self.total is None else self.total)

    def add(self, item: ScreenItem) -> None:
        key = item_key(item, self.settings.text)
        first = self.seen.get(key)
        if first is not None:
            self.merged.append((item.describe(), first))
            self._tick(skipped=1)
            return
        self.seen[key] = item.describe()
        self.buffer.append((key, item))
        if len(self.buffer) >= self.chunk_size:
            self.flush()

    def flush(self) -> None:
        buffer, self.buffer = self.buffer, []
        if not buffer:
            return
        known = self.store.lookup(k for k, _ in buffer) if self.resume else {}
        chunk, meta, bad = [], {}, []
        for key, item in buffer:
            if known.get(key, (None, None))[1] == "ok":
                self._tick(skipped=1)
                continue
            meta[key] = item
            if item.constants is None:
                bad.append((key, item.error or "unreadable item"))
            else:
                c = item.constants
                chunk.append((key, c.voigt_GPa.tolist(), c.name, c.zener_ratio))
        if not chunk:
            if bad:
                self.write(bad, meta)
        elif self.executor is None:
            backend = self._moduli_backend(len(chunk))
            self.write(run_chunk(chunk, self.settings, self.batch, backend)[0] + bad, meta)
        else:
            backend = self._moduli_backend(len(chunk))
            try:
                future = self.executor.submit(run_chunk, chunk, self.settings, self.batch,
                                              backend)
            except BrokenProcessPool as error:  # a worker died before this submit
                raise self._died() from error
            self.pending[future] = (chunk, meta, bad)
            self.drain(self.limit)

    def drain(self, limit: int) -> None:
        """Write finished chunks until at most ``limit`` are in flight."""
        while len(self.pending) > limit:
            done, _ = cf.wait(list(self.pending), return_when=cf.FIRST_COMPLETED)
            for future in done:
                chunk, meta, bad = self.pending.pop(future)
                error = future.exception()
                if isinstance(error, BrokenProcessPool):
                    raise self._died() from error
                if error is not None:
                    results = [(c[0], f"{type(error).__name__}: {_message(error)}")
                               for c in chunk]
                else:
                    results = future.result()[0]
                self.write(results + bad, meta)

    def _died(self) -> WorkerDiedError:
        return WorkerDiedError(
            f"a worker process died (killed or out of memory) while screening into "
            f"{self.store.path}; the {self.counts['done']} rows written so far are kept: "
            "rerun to resume")

    def write(self, results: list, meta: dict) -> None:
        settings, rows = self.settings, []
        for key, result in results:
            item = meta[key]
            if isinstance(result, str):
                rows.append(_failure_row(item, key, settings, result))
                continue
            kv, data = result
            kv.update(_common_kv(item, key, settings.identifier))
            kv["status"] = "ok"
            data["voigt_GPa"] = np.asarray(item.constants.voigt_GPa)
            data["input_kind"] = item.kind
            rows.append((key, item.atoms, kv, data, "ok"))
        written = self.store.write(rows, replace_ok=not self.resume)
        n_ok = n_bad = n_not = 0
        for row, was_written in zip(rows, written):
            if not was_written:
                n_not += 1  # another process wrote this key meanwhile
            elif row[4] == "ok":
                n_ok += 1
            else:
                n_bad += 1
                self.failures.append((meta[row[0]].label, row[2]["error"].lstrip("'")))
        self._tick(done=n_ok, failed=n_bad, skipped=n_not)
        if self.on_chunk is not None:
            self.on_chunk(len(rows))

    def _tick(self, done=0, failed=0, skipped=0) -> None:
        self.counts["done"] += done
        self.counts["failed"] += failed
        self.counts["skipped"] += skipped
        if self.bar is not None:
            self.bar.update(done + failed + skipped)
            self.bar.set_postfix(refresh=False, **self.counts)


def _progress_bar(progress: bool, total: int | None):
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(desc="screen", unit="item", total=total, dynamic_ncols=True, smoothing=0.1)


def _count(items: Any) -> int | None:
    if isinstance(items, (list, tuple)) and not any(
            isinstance(x, (str, Path)) and (str(x).lower() == "all" or os.path.exists(str(x)))
            for x in items):
        return len(items)
    return None


#: The keywords of :func:`screen` that are not settings (for the error message).
RUN_KEYWORDS = ("settings", "db", "executor", "resume", "workers", "chunk_size", "progress",
                "on_chunk")


def screen(items, settings: ScreenSettings | None = None, *, db="screen.db", executor=None,
           resume=True, workers=None, chunk_size=None, progress=True, on_chunk=None,
           **overrides) -> ScreenSummary:
    """Screen crystals for the TD effect; results go into the ase.db ``db``.

    Parameters
    ----------
    items : iterable or path
        Material names, ``ElasticConstants``, pymatgen ``ElasticTensor`` / ``Structure``,
        ASE ``Atoms``, MP elasticity documents (dicts, or a JSON / JSON-lines file or a
        folder of them), ase.db rows, an ase.db path, or ``"all"`` (shipped materials).
    settings : ScreenSettings, optional
        What is computed for every item, from :func:`make_settings`. Without it the
        keywords of :func:`make_settings` give it: ``bluntness_nm`` and ``depth_nm``
        (required), ``tip``, ``indenter``, ``method``, ``tol``, ``n_points``,
        ``final_depth_nm``, ``surface_normal``, ``anisotropic``, ``tip_azimuth_deg``;
        with it they override its fields.
    db : str, Path, ase.db SQLite database or ScreenStore
        Where the rows go (a :class:`ScreenStore` sets the lock timeout). Two processes
        may screen into one file at once: each key is written once.
    executor : concurrent.futures.Executor, optional
        Where the chunks run, e.g. ``dask.distributed.Client(...).get_executor()``. Not
        shut down here.
    resume : bool
        Skip items whose key already has an ``ok`` row (failed rows are retried and
        overwritten). ``False`` recomputes and overwrites every item in place.
    workers : int, optional
        Without ``executor``: number of local worker processes (one BLAS thread each;
        default the CPU count). ``workers=0`` computes in the main process, which is the
        default for the table method (vectorised batches, faster than processes).
    chunk_size : int, optional
        Items per task (default 1024 for the table method, 1 otherwise; at most 4000);
        each chunk is written in transactions of at most 256 rows.
    progress : bool
        A tqdm progress bar.
    on_chunk : callable, optional
        Called with the number of rows of each committed chunk.
    **overrides
        Names of :func:`make_settings` (see ``settings``); an unknown name is a one-line
        TypeError listing the valid ones.

    Returns
    -------
    ScreenSummary

    Raises
    ------
    ValueError
        Bad settings (before any work starts).
    TypeError
        An unknown keyword, or neither ``settings`` nor ``bluntness_nm`` and ``depth_nm``.
    DatabaseLockedError
        Another process held the database's write lock beyond the timeout.
    WorkerDiedError
        A worker process died; rerun to resume.
    """
    start = time.perf_counter()
    settings = resolve_settings(settings, overrides, "screen", RUN_KEYWORDS)
    resume, progress = as_bool(resume, "resume"), as_bool(progress, "progress")
    # "auto" takes the vectorised table path whenever the tip has a table that meets tol
    # (items beyond its range fall back to the BEM one by one).
    table = table_for(settings.tip)
    batch = not settings.anisotropic and (settings.method == "table" or (
        settings.method == "auto" and table is not None and table.error_estimate <= settings.tol))
    chunk_size = as_int((1024 if batch else 1) if chunk_size is None else chunk_size,
                        "chunk_size", minimum=1, maximum=MAX_CHUNK)
    if workers is not None:
        workers = check_workers(workers, "workers")
    if db is None:
        raise ValueError("db is required: the path of the ase.db file for the results")
    store = db if isinstance(db, ScreenStore) else ScreenStore(db)
    store.open()
    store.record_settings(settings.identifier, settings.to_dict())
    own_pool = None
    if executor is None:
        if workers is None:
            workers = 0 if batch else (os.cpu_count() or 1)
        if workers > 0:
            own_pool = executor = pool.make_pool(workers)
    limit = 2 * max(1, workers or 2) if executor is not None else 0
    total = _count(items)
    bar = _progress_bar(progress, total)
    run = _Run(store, settings, batch, executor, chunk_size, limit, resume, bar, on_chunk,
               total)
    try:
        for item in iter_items(items):
            run.add(item)
        run.flush()
        run.drain(0)
    finally:
        if own_pool is not None:
            own_pool.shutdown(wait=True, cancel_futures=True)
        if bar is not None:
            bar.close()
        store.close()
    seconds = time.perf_counter() - start
    counts = run.counts
    processed = counts["done"] + counts["failed"]
    return ScreenSummary(counts["done"], counts["skipped"], counts["failed"],
                         tuple(run.failures), seconds,
                         processed / seconds if seconds > 0 else 0.0, str(store.path),
                         tuple(run.merged))
