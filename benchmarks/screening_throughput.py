"""Screening throughput: crystals per second, database writes included (issue 15).

    python -m benchmarks.screening_throughput [--n 2000] [--repeat 3] [--all]
        [--fresh] [--lock-timeout] [--n-bem 0]

Every variant screens the same random cubic crystals into a fresh ase.db in the main
process (the vectorised table path). Times are CPU seconds of this process
(``time.process_time``; the machine is shared), best of ``--repeat`` runs with the
variants interleaved; wall seconds are printed beside them. The baseline of each variant,
measured in the same run, writes the very rows that variant stored (read back from its
database: the same key-value pairs and data) straight into another fresh ase.db through
its API, 256 rows a transaction, with no computation and no uniqueness guard: the floor
that database writes set. Each variant is printed as crystals per CPU second and as its
ratio to that floor.

The exact blunted Berkovich is screened with ``method="auto"`` when its shipped table's
stored error meets the default ``tol=1e-4`` (auto then takes the table), else with
``method="table"``, and the line says which.

``--fresh`` also times a first screen of the exact tip and one with a surface normal in
a new Python process each, as a user's script sees them: the imports it needs
(``numpy``, ``nanoindent_ase.materials``, ``nanoindent_ase.screening``), building the
crystals, and ``screen()`` with every lazy import it triggers (ase.db; numba where the
Vlassak-Nix batch takes it), a new database file and every row written; best of
``--repeat`` processes each. The interpreter's own start-up is not counted.

``--lock-timeout`` times how long a screen waits on a database that another connection
holds locked before :class:`~nanoindent_ase.screening.DatabaseLockedError`, as a ratio to
the store's ``lock_timeout_s`` (the test of that path checks the error, not the time).
"""

from __future__ import annotations

import argparse
import os
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from nanoindent_ase.materials import ElasticConstants
from nanoindent_ase.model.universal import table_for
from nanoindent_ase.screening import DatabaseLockedError, ScreenStore, screen
from nanoindent_ase.screening.store import WRITE_BATCH
from nanoindent_ase.tips import tip_from_name

SETTINGS = dict(bluntness_nm=100.0, depth_nm=(20.0, 50.0, 80.0))
NORMAL = (1.0, 1.0, 1.0)
DEFAULT_TOL = 1e-4


def random_cubic(n, seed=0):
    """``n`` random stable cubic crystals (C11 50-500 GPa)."""
    rng = np.random.default_rng(seed)
    c11 = rng.uniform(50, 500, n)
    return [ElasticConstants.cubic(a, a * r, c, name=f"r{i}") for i, (a, r, c) in
            enumerate(zip(c11, rng.uniform(0.2, 0.7, n), rng.uniform(20, 200, n)))]


def _fresh(tmp, label):
    db = Path(tmp) / f"{''.join(ch if ch.isalnum() else '_' for ch in label)}.db"
    if db.exists():
        db.unlink()
    return db


def exact_tip_settings() -> tuple[dict, str]:
    """Screen keywords of the exact tip, and which method they take and why."""
    table = table_for(tip_from_name("berkovich-exact"))
    if table is None:
        return {}, "no shipped table"
    error = float(table.error_estimate)
    if error <= DEFAULT_TOL:
        return dict(method="auto"), f"method='auto' (table error {error:.2g} <= tol 1e-4)"
    return dict(method="table"), (f"method='table' (table error {error:.2g} > tol 1e-4: "
                                  "'auto' would run the BEM)")


def variants(everything: bool):
    """(label, screen keyword arguments) of the variants whose table is shipped."""
    exact, note = exact_tip_settings()
    found = [("paper tip (berkovich)", dict(SETTINGS, tip="berkovich")),
             ("paper tip, surface normal (1,1,1)",
              dict(SETTINGS, tip="berkovich", surface_normal=NORMAL))]
    if exact:
        print(f"  exact tip: {note}")
        found += [("exact tip", dict(SETTINGS, tip="berkovich-exact", **exact)),
                  ("exact tip, surface normal (1,1,1)",
                   dict(SETTINGS, tip="berkovich-exact", surface_normal=NORMAL, **exact))]
    else:
        print(f"  (exact tip: {note}, skipped)")
    if everything:
        for name, d in (("sphere", 400.0), ("cone:70.3", None)):
            if table_for(tip_from_name(name)) is not None:
                found.append((f"{name} table", dict(SETTINGS, tip=name, bluntness_nm=d,
                                                    method="table")))
    return found


def screen_cpu(items, db, **kwargs):
    """(CPU s, wall s) of one screen() into ``db``; checks nothing failed."""
    start, wall = time.process_time(), time.perf_counter()
    summary = screen(items, db=db, progress=False, workers=0, **kwargs)
    cpu, wall = time.process_time() - start, time.perf_counter() - wall
    assert summary.n_failed == 0 and summary.n_done == len(items), summary.failures[:3]
    return cpu, wall


def bare_writes(source_db, target_db):
    """CPU seconds to write the rows of ``source_db`` again with ase.db alone."""
    import ase.db
    from ase import Atoms

    rows = [(dict(r.key_value_pairs), dict(r.data))
            for r in ase.db.connect(str(source_db)).select()]
    db = ase.db.connect(str(target_db), use_lock_file=False)
    empty = Atoms()
    start = time.process_time()
    for first in range(0, len(rows), WRITE_BATCH):
        with db:
            for kv, data in rows[first:first + WRITE_BATCH]:
                db.write(empty, key_value_pairs=kv, data=data)
    return time.process_time() - start


# A user's first screen: the imports a script needs, its crystals, one screen() into a new
# database. The interpreter's own start (python -c pass, measured alongside) is not in it.
FRESH = """
import time
start = time.process_time()
import numpy as np
from nanoindent_ase.materials import ElasticConstants
from nanoindent_ase.screening import screen
imported = time.process_time()
rng = np.random.default_rng(0)
c11 = rng.uniform(50, 500, {n})
items = [ElasticConstants.cubic(a, a * r, c, name=f"r{{i}}") for i, (a, r, c) in
         enumerate(zip(c11, rng.uniform(0.2, 0.7, {n}), rng.uniform(20, 200, {n})))]
built = time.process_time()
summary = screen(items, db={db!r}, progress=False, workers=0, **{kwargs!r})
assert summary.n_done == {n}, summary.failures[:3]
print(imported - start, built - imported, time.process_time() - built)
"""


def fresh_process(n, kwargs, db) -> tuple[float, float, float]:
    """CPU seconds of a new interpreter: (imports, building ``n`` crystals, the screen with
    its new database and writes)."""
    if Path(db).exists():
        Path(db).unlink()
    out = subprocess.run([sys.executable, "-c", FRESH.format(n=n, kwargs=kwargs, db=str(db))],
                         capture_output=True, text=True, check=True,
                         cwd=Path(__file__).resolve().parents[1])
    imports, build, run = (float(x) for x in out.stdout.split())
    return imports, build, run


def fresh_variants():
    """(label, screen keywords) of the first-screen variants."""
    exact, _ = exact_tip_settings()
    return [("exact tip", dict(SETTINGS, tip="berkovich-exact", **exact)),
            ("surface normal (1,1,1)", dict(SETTINGS, surface_normal=NORMAL))]


def print_fresh(n, repeat, tmp):
    """Best of ``repeat`` new processes per variant, interleaved."""
    cases = fresh_variants()
    best = {label: (np.inf, 0.0, 0.0, 0.0) for label, _ in cases}
    for _ in range(repeat):
        for label, kwargs in cases:
            parts = fresh_process(n, kwargs, _fresh(tmp, "fresh " + label))
            if sum(parts) < best[label][0]:
                best[label] = (sum(parts), *parts)
    print(f"first screen in a new process, {n} crystals, best of {repeat}, CPU s: "
          "imports (numpy, nanoindent_ase.materials and .screening; what screen() imports "
          "later, ase.db included, is in the screen) + building the ElasticConstants + "
          "screen() (new ase.db file, computation, every row written); the interpreter's "
          "start is not included:")
    for label, (total, imports, build, run) in best.items():
        print(f"  {label:36s} {total:5.2f} s CPU  {n / total:6.0f} crystals/s  "
              f"(imports {imports:.2f} + crystals {build:.2f} + screen {run:.2f})")


def lock_wait(tmp, timeout_s: float) -> float:
    """Wall seconds until a screen gives up on a database held by another connection."""
    db = _fresh(tmp, f"locked{timeout_s}")
    screen(["Cu"], db=db, progress=False, **SETTINGS)
    holder = sqlite3.connect(str(db), isolation_level=None)
    holder.execute("BEGIN EXCLUSIVE")
    try:
        start = time.perf_counter()
        try:
            screen(["KCl"], db=ScreenStore(db, lock_timeout_s=timeout_s), progress=False,
                   **SETTINGS)
        except DatabaseLockedError:
            return time.perf_counter() - start
        raise AssertionError("the locked database was written")
    finally:
        holder.rollback()
        holder.close()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", "--n-table", dest="n", type=int, default=2000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--all", action="store_true", help="also the sphere and cone tables")
    parser.add_argument("--fresh", action="store_true",
                        help="also time a first screen in a new process")
    parser.add_argument("--lock-timeout", action="store_true",
                        help="also time the wait on a locked database")
    parser.add_argument("--n-bem", type=int, default=0,
                        help="also time the BEM (tol 1e-2) serially and on 2 workers")
    args = parser.parse_args()
    print(f"cores: {os.cpu_count()}, load average: "
          f"{', '.join(f'{x:.1f}' for x in os.getloadavg())}")
    items = random_cubic(args.n)
    with tempfile.TemporaryDirectory() as tmp:
        cases = variants(args.all)
        screen(items[:50], db=_fresh(tmp, "warm"), progress=False,  # imports, numba load
               **dict(SETTINGS, surface_normal=NORMAL))
        best = {label: [np.inf, np.inf, np.inf] for label, _ in cases}
        for _ in range(args.repeat):  # interleaved: load changes hit every variant
            for label, kwargs in cases:
                db = _fresh(tmp, label)
                cpu, wall = screen_cpu(items, db, **kwargs)
                bare = bare_writes(db, _fresh(tmp, label + " bare"))
                entry = best[label]
                entry[0], entry[1], entry[2] = min(entry[0], cpu), min(entry[1], wall), \
                    min(entry[2], bare)
        print(f"{args.n} crystals, best of {args.repeat}, CPU time of this process "
              "(baseline: the same rows written by ase.db alone):")
        for label, (cpu, wall, bare) in best.items():
            print(f"  {label:36s} {cpu:5.2f} s CPU  {args.n / cpu:6.0f} crystals/s  "
                  f"{cpu / bare:5.2f}x its baseline ({args.n / bare:5.0f} rows/s)  "
                  f"wall {wall:5.2f} s ({args.n / wall:5.0f}/s)")
        if args.fresh:
            print_fresh(args.n, args.repeat, tmp)
        if args.lock_timeout:
            for timeout in (0.3, 1.0):
                waited = lock_wait(tmp, timeout)
                print(f"  locked database, lock_timeout_s={timeout:g}: refused after "
                      f"{waited:.2f} s wall ({waited / timeout:.2f}x the timeout)")
        if args.n_bem:
            bem = dict(bluntness_nm=100.0, depth_nm=50.0, method="bem", tol=1e-2, n_points=3)
            few = random_cubic(args.n_bem, seed=1)
            for label, workers in (("BEM serial", 0), ("BEM 2 workers", 2)):
                start = time.perf_counter()
                screen(few, db=_fresh(tmp, label), progress=False, workers=workers, **bem)
                wall = time.perf_counter() - start
                print(f"  {label:36s} {wall:6.2f} s wall  {args.n_bem / wall:7.1f} crystals/s")


if __name__ == "__main__":
    main()
