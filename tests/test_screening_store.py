"""Screening storage: the uniqueness guard, two writers at once, locks, legacy files."""

from __future__ import annotations

import json
import os
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import ase.db
import numpy as np
import pytest

from nanoindent_ase.materials import ElasticConstants
from nanoindent_ase.screening import (
    GUARD_TABLE,
    DatabaseLockedError,
    ScreenStore,
    screen,
)

ROOT = Path(__file__).resolve().parents[1]
D, DEPTH = 100.0, 50.0

# Writes the same random crystals as _cubic(n, seed) below into ``db``; prints the summary.
_WRITER = textwrap.dedent("""
    import json, sys
    import numpy as np
    from nanoindent_ase.materials import ElasticConstants
    from nanoindent_ase.screening import screen
    db, n, seed = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    rng = np.random.default_rng(seed)
    c11 = rng.uniform(50, 500, n)
    items = [ElasticConstants.cubic(a, a * r, c, name=f"r{i}") for i, (a, r, c) in
             enumerate(zip(c11, rng.uniform(0.2, 0.7, n), rng.uniform(20, 200, n)))]
    summary = screen(items, bluntness_nm=100.0, depth_nm=50.0, db=db, progress=False)
    print(json.dumps(summary.to_dict()))
""")


def _cubic(n, seed):
    rng = np.random.default_rng(seed)
    c11 = rng.uniform(50, 500, n)
    return [ElasticConstants.cubic(a, a * r, c, name=f"r{i}") for i, (a, r, c) in
            enumerate(zip(c11, rng.uniform(0.2, 0.7, n), rng.uniform(20, 200, n)))]


def _keys(path):
    db = ase.db.connect(str(path))
    return [row.get("screen_key") for row in
            db.select(include_data=False, columns=["id", "key_value_pairs"])]


def _guard(path):
    with sqlite3.connect(str(path)) as con:
        return dict(con.execute(f"SELECT key, status FROM {GUARD_TABLE}").fetchall())


@pytest.mark.slow
def test_two_processes_at_once_store_every_key_once_and_a_third_run_adds_nothing(tmp_path):
    db, n = tmp_path / "shared.db", 20_000
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    procs = [subprocess.Popen([sys.executable, "-c", _WRITER, str(db), str(n), "5"], env=env,
                              stdout=subprocess.PIPE, text=True) for _ in range(2)]
    outputs = [p.communicate(timeout=600)[0] for p in procs]
    assert [p.returncode for p in procs] == [0, 0]
    first, second = (json.loads(out.strip().splitlines()[-1]) for out in outputs)
    # Serialised chunk by chunk: between them every item written once, the rest skipped.
    assert first["n_done"] + second["n_done"] == n
    assert first["n_skipped"] + second["n_skipped"] == n
    assert first["n_failed"] == second["n_failed"] == 0
    keys = _keys(db)
    assert len(keys) == n and len(set(keys)) == n
    assert len(_guard(db)) == n
    third = screen(_cubic(n, 5), bluntness_nm=D, depth_nm=DEPTH, db=db, progress=False)
    assert (third.n_done, third.n_failed, third.n_skipped) == (0, 0, n)
    assert len(_keys(db)) == n


def test_guard_refuses_a_second_row_for_a_key_and_upserts_failed_rows(tmp_path):
    db = tmp_path / "g.db"
    store = ScreenStore(db).open()
    row = ("kabc", None, {"screen_key": "kabc", "status": "failed", "error": "x"}, {},
           "failed")
    assert store.write([row]) == [True]
    ok = ("kabc", None, {"screen_key": "kabc", "status": "ok"}, {}, "ok")
    assert store.write([ok]) == [True]  # the failed row overwritten in place
    assert store.write([ok]) == [False]  # an ok row stays (resume semantics)
    assert store.write([ok], replace_ok=True) == [True]
    rows = list(ase.db.connect(str(db)).select())
    assert len(rows) == 1 and rows[0].status == "ok"
    assert store.lookup(["kabc", "kother"]) == {"kabc": (rows[0].id, "ok")}
    with sqlite3.connect(str(db)) as con, pytest.raises(sqlite3.IntegrityError):
        con.execute(f"INSERT INTO {GUARD_TABLE} VALUES ('kabc', 99, 'ok')")
    store.close()


def test_locked_database_fails_fast_naming_the_file(tmp_path):
    db = tmp_path / "locked.db"
    screen(["Cu"], bluntness_nm=D, depth_nm=DEPTH, db=db, progress=False)
    holder = sqlite3.connect(str(db), isolation_level=None)
    holder.execute("BEGIN EXCLUSIVE")
    try:
        # How long the wait takes is measured by benchmarks/screening_throughput.py
        # (--lock-timeout); here: the store's own timeout is the one that ran out.
        with pytest.raises(DatabaseLockedError, match="locked") as info:
            screen(["KCl"], bluntness_nm=D, depth_nm=DEPTH, progress=False,
                   db=ScreenStore(db, lock_timeout_s=0.3))
        assert str(db) in str(info.value) and "for more than 0.3 s" in str(info.value)
    finally:
        holder.rollback()
        holder.close()
    again = screen(["KCl"], bluntness_nm=D, depth_nm=DEPTH, db=db, progress=False)
    assert again.n_done == 1


def test_database_written_before_the_guard_is_adopted_without_duplicates(tmp_path):
    """A file of the old layout (rows with screen_key, no guard, a duplicated key)."""
    db = tmp_path / "old.db"
    screen(["Cu", "W"], bluntness_nm=D, depth_nm=DEPTH, db=db, progress=False)
    with sqlite3.connect(str(db)) as con:
        con.execute(f"DROP TABLE {GUARD_TABLE}")
    old = ase.db.connect(str(db))
    first = next(old.select(name="Cu"))
    old.write(first.toatoms(), key_value_pairs=dict(first.key_value_pairs),
              data=dict(first.data))  # the duplicate the old version could write
    with pytest.warns(RuntimeWarning, match="1 rows repeat a screen_key"):
        summary = screen(["Cu", "W", "KCl"], bluntness_nm=D, depth_nm=DEPTH, db=db,
                         progress=False)
    assert (summary.n_done, summary.n_skipped) == (1, 2)
    assert len(_guard(db)) == 3 and len(_keys(db)) == 4  # nothing deleted, nothing added


def test_rows_deleted_outside_screening_are_recomputed(tmp_path):
    db = tmp_path / "d.db"
    screen(["Cu", "W"], bluntness_nm=D, depth_nm=DEPTH, db=db, progress=False)
    handle = ase.db.connect(str(db))
    handle.delete([next(handle.select(name="W")).id])
    summary = screen(["Cu", "W"], bluntness_nm=D, depth_nm=DEPTH, db=db, progress=False)
    assert (summary.n_done, summary.n_skipped) == (1, 1)
    assert sorted(r.name for r in ase.db.connect(str(db)).select()) == ["Cu", "W"]


def test_database_paths_are_checked_before_any_work(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing"):
        screen(["Cu"], bluntness_nm=D, depth_nm=DEPTH, db=tmp_path / "missing" / "s.db",
               progress=False)
    with pytest.raises(ValueError, match="is a folder"):
        screen(["Cu"], bluntness_nm=D, depth_nm=DEPTH, db=tmp_path, progress=False)
    text = tmp_path / "notes.db"
    text.write_text("not a database")
    with pytest.raises(ValueError, match="not an SQLite ase.db"):
        screen(["Cu"], bluntness_nm=D, depth_nm=DEPTH, db=text, progress=False)


def test_storage_uses_no_private_ase_db_tables_outside_the_row_writer():
    """Only ase_rows (checked against ase.db's own write in test_screening_ase_rows) writes
    ase.db's tables by SQL; the rest of screening uses the API and the guard table."""
    sources = [path for path in (ROOT / "nanoindent_ase" / "screening").glob("*.py")
               if path.name != "ase_rows.py"]
    assert len(sources) >= 8
    text = "\n".join(path.read_text() for path in sources)
    for table in ("text_key_values", "number_key_values", "FROM systems", "keys WHERE",
                  "species"):
        assert table not in text
