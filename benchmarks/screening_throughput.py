"""Screening throughput: crystals per second, database writes included.

    python -m benchmarks.screening_throughput [--n-table 2000] [--repeat 3] [--n-bem 0]

Every variant screens the same random cubic crystals into a fresh ase.db in the main
process (the vectorised table path). Times are CPU seconds of this process
(``time.process_time``; the machine is shared), best of ``--repeat`` runs with the
variants interleaved. The baseline, measured in the same run, is writing the very rows
the paper's tip produces straight into an ase.db through its API (no computation, no
guard): the floor that database writes set. Each variant is printed as crystals per
CPU second and as its ratio to that floor.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from nanoindent_ase.materials import ElasticConstants
from nanoindent_ase.model.universal import table_for
from nanoindent_ase.screening import compute_table_batch, make_settings, screen
from nanoindent_ase.tips import tip_from_name

SETTINGS = dict(bluntness_nm=100.0, depth_nm=(20.0, 50.0, 80.0))


def random_cubic(n, seed=0):
    """``n`` random stable cubic crystals (C11 50-500 GPa)."""
    rng = np.random.default_rng(seed)
    c11 = rng.uniform(50, 500, n)
    return [ElasticConstants.cubic(a, a * r, c, name=f"r{i}") for i, (a, r, c) in
            enumerate(zip(c11, rng.uniform(0.2, 0.7, n), rng.uniform(20, 200, n)))]


def _fresh(tmp, label):
    db = Path(tmp) / f"{label.replace(' ', '_').replace(':', '')}.db"
    if db.exists():
        db.unlink()
    return db


def bare_writes(items, tmp):
    """CPU seconds to write the paper tip's rows for ``items`` with ase.db alone."""
    import ase.db
    from ase import Atoms

    settings = make_settings(**SETTINGS, method="table")
    rows = compute_table_batch([c.voigt_GPa for c in items], [c.name for c in items],
                               settings)
    db = ase.db.connect(str(_fresh(tmp, "bare")), use_lock_file=False)
    empty = Atoms()
    start = time.process_time()
    for first in range(0, len(rows), 512):
        with db:
            for i, (kv, data) in enumerate(rows[first:first + 512], first):
                kv = dict(kv, screen_key=f"k{i}", name=items[i].name, status="ok")
                db.write(empty, key_value_pairs=kv, data=dict(data))
    return time.process_time() - start


def screen_cpu(items, tmp, label, **kwargs):
    """CPU seconds of one screen() into a fresh database; checks nothing failed."""
    db = _fresh(tmp, label)
    start = time.process_time()
    summary = screen(items, db=db, progress=False, **kwargs)
    cpu = time.process_time() - start
    assert summary.n_failed == 0 and summary.n_done == len(items), summary.failures[:3]
    return cpu


def variants():
    """(label, screen keyword arguments) of the variants whose table is shipped."""
    found = [("paper tip (berkovich)", dict(SETTINGS, tip="berkovich")),
             ("paper tip, surface normal (1,1,1)",
              dict(SETTINGS, tip="berkovich", surface_normal=(1.0, 1.0, 1.0)))]
    for name, d in (("berkovich-exact", 100.0), ("sphere", 400.0), ("cone:70.3", None)):
        tip = tip_from_name(name)
        if table_for(tip) is None:
            print(f"  ({name}: no shipped table here, skipped)")
            continue
        found.append((f"{name} table", dict(SETTINGS, tip=name, bluntness_nm=d,
                                            method="table")))
    return found


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-table", type=int, default=2000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--n-bem", type=int, default=0,
                        help="also time the BEM (tol 1e-2) serially and on 2 workers")
    args = parser.parse_args()
    print(f"cores: {os.cpu_count()}, load average: "
          f"{', '.join(f'{x:.1f}' for x in os.getloadavg())}")
    items = random_cubic(args.n_table)
    with tempfile.TemporaryDirectory() as tmp:
        cases = variants()
        best = {"bare ase.db writes (baseline)": float("inf")}
        best.update({label: float("inf") for label, _ in cases})
        for _ in range(args.repeat):  # interleaved: load changes hit every variant
            best["bare ase.db writes (baseline)"] = min(
                best["bare ase.db writes (baseline)"], bare_writes(items, tmp))
            for label, kwargs in cases:
                best[label] = min(best[label], screen_cpu(items, tmp, label, **kwargs))
        floor = best["bare ase.db writes (baseline)"]
        print(f"{args.n_table} crystals, best of {args.repeat}, CPU time of this process:")
        for label, cpu in best.items():
            print(f"  {label:38s} {cpu:6.2f} s  {args.n_table / cpu:7.0f} crystals/s  "
                  f"{cpu / floor:5.2f}x the baseline")
        if args.n_bem:
            bem = dict(bluntness_nm=100.0, depth_nm=50.0, method="bem", tol=1e-2, n_points=3)
            few = random_cubic(args.n_bem, seed=1)
            for label, workers in (("BEM serial", 0), ("BEM 2 workers", 2)):
                start = time.perf_counter()
                screen(few, db=_fresh(tmp, label), progress=False, workers=workers, **bem)
                wall = time.perf_counter() - start
                print(f"  {label:38s} {wall:6.2f} s wall  {args.n_bem / wall:7.1f} crystals/s")


if __name__ == "__main__":
    main()
